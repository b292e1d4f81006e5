//! Regression tests of the study: the chart's convergence, and one per stability sweep
//! (docs/study.md). GPU tests skip without an adapter unless `FURBAKE_REQUIRE_GPU=1`.

use furbake_core::demo;
use furbake_study::csv::Table;
use furbake_study::{chart, scene, stability};
use furbake_viewer::testing::gpu_or_skip;

#[test]
fn shell_renders_converge_to_the_reference_and_the_reference_path_is_the_bake() {
    let Some(gpu) = gpu_or_skip("convergence") else {
        return;
    };
    let scenes = vec![scene::sphere_scene()];
    let cfg = chart::ChartConfig {
        shells: vec![2, 8, 32],
        reference_shells: 256,
        size: 64,
        frames: 1,
        fins: vec![false],
    };
    let r = chart::measure(gpu, &scenes, &cfg, None, &mut |_| {}).unwrap();
    assert_eq!(r.rows.len(), 9);
    for view in ["front", "grazing", "silhouette"] {
        let e: Vec<f32> = [2, 8, 32]
            .iter()
            .map(|&n| {
                r.rows
                    .iter()
                    .find(|x| x.view == view && x.shells == n)
                    .unwrap()
                    .error
                    .dssim
            })
            .collect();
        assert!(
            e[0] > e[1] && e[1] > e[2],
            "{view}: error must fall with N: {e:?}"
        );
    }
    // The instanced reference path draws exactly what the merged bake draws at the same N.
    for c in &r.checks {
        assert!(c.error.rmse < 1e-3, "{c:?}");
    }
    // File size grows with N.
    let size = |n: u32| r.rows.iter().find(|x| x.shells == n).unwrap().file_bytes;
    assert!(size(2) < size(8) && size(8) < size(32));
    // The CSV reads back: one row per measurement, every column filled, the same figures.
    let csv = Table::parse(&chart::table(&r).to_csv()).unwrap();
    assert_eq!(csv.rows.len(), r.rows.len());
    let back = chart::Row::from_table(&csv).unwrap();
    for (a, b) in r.rows.iter().zip(&back) {
        assert_eq!(
            (&a.scene, &a.view, a.fins, a.shells),
            (&b.scene, &b.view, b.fins, b.shells)
        );
        assert!(
            (a.error.dssim - b.error.dssim).abs() < 1e-6,
            "{a:?} vs {b:?}"
        );
        assert_eq!(a.file_bytes, b.file_bytes);
        assert_eq!(a.auto_shells, b.auto_shells);
        assert!(
            b.auto_shells >= furbake_core::bake::auto::MIN_AUTO_SHELLS,
            "{b:?}"
        );
        assert!(b.fur_px > 0.0, "{b:?}");
    }
}

#[test]
fn knee_of_a_decreasing_curve() {
    let pts: Vec<(f64, f64)> = [
        (1.0, 0.8),
        (2.0, 0.5),
        (3.0, 0.2),
        (4.0, 0.15),
        (5.0, 0.12),
        (6.0, 0.11),
    ]
    .to_vec();
    assert_eq!(chart::knee(&pts), Some(2));
}

#[test]
fn grazing_views_separate_the_shells_and_more_shells_help() {
    let Some(gpu) = gpu_or_skip("grazing") else {
        return;
    };
    let rows =
        stability::grazing_sweep(gpu, &scene::sphere_scene(), &[0.0, 85.0], &[8, 64], 256, 64)
            .unwrap();
    let e = |a: f32, n: u32| {
        rows.iter()
            .find(|r| r.angle_deg == a && r.shells == n)
            .unwrap()
            .error
            .dssim
    };
    assert!(e(85.0, 8) > e(0.0, 8), "grazing is worse: {rows:?}");
    assert!(
        e(85.0, 64) < e(85.0, 8),
        "more shells close the gaps: {rows:?}"
    );
}

#[test]
fn concave_folds_start_at_the_concave_radius() {
    let rows = stability::curvature_sweep(None, 32).unwrap();
    for r in &rows {
        if r.length_ratio < 0.99 {
            assert_eq!(r.tip_flipped_fraction, 0.0, "{r:?}");
        }
        if r.length_ratio >= 1.05 {
            assert!(r.tip_flipped_fraction > 0.0, "{r:?}");
            let inv = r.inversion_length.unwrap();
            assert!(
                (inv - 0.7).abs() < 0.05,
                "inverts at the concave radius: {r:?}"
            );
        }
    }
    // Monotone: longer fur folds more.
    let f: Vec<f32> = rows.iter().map(|r| r.tip_flipped_fraction).collect();
    assert!(f.windows(2).all(|w| w[1] >= w[0]), "{f:?}");
}

#[test]
fn extreme_motion_keeps_tips_outside_and_strands_bounded() {
    for r in stability::motion_sweep(0.1) {
        assert!(r.all_finite, "{r:?}");
        // No penetration at any value tried.
        assert!(r.min_height_fraction > 0.0, "{r:?}");
        if !r.preserve {
            assert!(r.max_stretch <= 3.0 + 1e-3, "{r:?}");
            // The 0.1 floor holds to f32 precision up to gravity 30x length.
            if r.gravity_over_length <= 30.0 {
                assert!(r.min_height_fraction >= 0.1 - 1e-3, "{r:?}");
            }
        } else {
            assert!((r.max_stretch - 1.0).abs() < 1e-3, "{r:?}");
        }
    }
}

#[test]
fn extreme_motion_render_stays_inside_the_bound() {
    let Some(gpu) = gpu_or_skip("motion render") else {
        return;
    };
    let (worst, covered) = stability::motion_render_check(gpu, 64, 1e8, 1e6).unwrap();
    assert!(covered > 100, "the sphere is drawn");
    assert!(worst <= 1.0, "fur reaches {worst} of the bound radius");
}

#[test]
fn shells_never_tear_at_hard_edges_seams_or_soups() {
    let meshes = vec![
        ("cube".to_string(), demo::cube(0.5)),
        ("sphere".to_string(), demo::sphere(1.0, 16, 8)),
        (
            "soup".to_string(),
            stability::soup(&demo::sphere(1.0, 16, 8)),
        ),
    ];
    let rows = stability::seam_sweep(&meshes, 4).unwrap();
    for r in &rows {
        assert!(r.gap_furbake <= 1e-6, "{r:?}");
        assert!(r.split_groups > 0, "{r:?}");
    }
    let naive_cube = rows
        .iter()
        .filter(|r| r.mesh == "cube")
        .map(|r| r.gap_naive)
        .fold(0.0, f32::max);
    assert!(
        naive_cube > 0.5,
        "the naive extrusion tears the cube: {naive_cube}"
    );
}

#[test]
fn degenerate_input_is_a_clear_error_or_a_finite_bake() {
    let rows = stability::degenerate_cases();
    for r in &rows {
        assert!(
            r.output_sound,
            "NaN or non-unit vector in the output: {r:?}"
        );
        let is_err = r.outcome.is_err();
        let expect_err = r.case.contains("NaN position")
            || r.case.contains("Inf position")
            || r.case.contains("NaN UV")
            || r.case.contains("NaN normal")
            || r.case.contains("one point")
            || r.case == "N = 0"
            || r.case == "N = 257";
        assert_eq!(is_err, expect_err, "{r:?}");
        if let Err(m) = &r.outcome {
            assert!(
                m.contains("vertex") || m.contains("shells") || m.contains("area"),
                "clear message: {m}"
            );
        }
    }
}
