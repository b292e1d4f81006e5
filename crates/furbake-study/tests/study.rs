//! Regression tests of the study: the chart's convergence, and one per stability sweep
//! (docs/study.md). GPU tests skip without an adapter unless `FURBAKE_REQUIRE_GPU=1`.

use furbake_core::demo;
use furbake_study::csv::Table;
use furbake_study::{chart, scene, stability};
use furbake_viewer::testing::gpu_or_skip;

/// The shell count the demo is authored at (`--reference-shells`' default).
const REFERENCE_SHELLS: u32 = furbake_core::format::DEFAULT_REFERENCE_SHELLS;
/// How far above the reference count's FLIP a count below it may be. Measured at 64 px: at
/// most 1.50x (grazing, 2 shells, fins); with each slab's column read at one texel, as before
/// the view-ray column, 2.1-2.9x.
const BELOW_REFERENCE_FLIP: f32 = 1.7;

/// The chart on the demo sphere, small (64 px): against the ray-marched volume, with and
/// without fins, in every view, the error falls with every doubling of N from the reference
/// count (32) up, and below it stays within [`BELOW_REFERENCE_FLIP`] of the reference count's
/// (a strands shell integrates its slab along the view ray: docs/technique.md "A shell stands
/// for its slab"), and 128 shells are the closest; the 1024-shell render converges to the
/// volume (within the stated FLIP, and closer than 32 shells by a factor); the instanced
/// reference path draws the bake.
#[test]
fn shell_renders_converge_to_the_ray_marched_volume() {
    let Some(gpu) = gpu_or_skip("convergence") else {
        return;
    };
    let scenes = vec![scene::sphere_scene()];
    let counts = vec![2, 4, 8, 16, 32, 64, 128];
    let cfg = chart::ChartConfig {
        shells: counts.clone(),
        reference_shells: 1024,
        size: 64,
        frames: 1,
        supersample: 2,
        fins: vec![false, true],
        march: furbake_study::raymarch::March {
            steps_per_length: 512,
            ..Default::default()
        },
        convergence_shells: vec![],
        near_half: false,
    };
    let r = chart::measure(gpu, &scenes, &cfg, None, &mut |_| {}).unwrap();
    assert_eq!(r.rows.len(), 3 * 2 * counts.len());
    let flip = |view: &str, fins: bool, n: u32| {
        r.rows
            .iter()
            .find(|x| x.view == view && x.fins == fins && x.shells == n)
            .unwrap()
            .error
            .flip
    };
    for view in ["front", "grazing", "silhouette"] {
        for fins in [false, true] {
            let e: Vec<f32> = counts.iter().map(|&n| flip(view, fins, n)).collect();
            eprintln!("{view} fins={fins}: FLIP {e:?}");
            let at = |n: u32| e[counts.iter().position(|&c| c == n).unwrap()];
            let reference = at(REFERENCE_SHELLS);
            let (below, above): (Vec<_>, Vec<_>) =
                counts.iter().partition(|&&n| n < REFERENCE_SHELLS);
            let above: Vec<f32> = above.iter().map(|&&n| at(n)).collect();
            assert!(
                above.windows(2).all(|w| w[1] < w[0]),
                "{view}, fins {fins}: FLIP against the volume must fall with N from {REFERENCE_SHELLS} up: {e:?}"
            );
            for &&n in &below {
                assert!(
                    at(n) <= BELOW_REFERENCE_FLIP * reference,
                    "{view}, fins {fins}: {n} shells are {:.2} x the error of {REFERENCE_SHELLS}: {e:?}",
                    at(n) / reference
                );
            }
            assert!(
                e[..e.len() - 1].iter().all(|&x| x > *e.last().unwrap()),
                "{view}, fins {fins}: 128 shells must be the closest: {e:?}"
            );
        }
    }
    // What very many shells converge to: the volume, up to the mesh's 64 x 32 tessellation, the
    // far side of the silhouette and the 8-bit blending (docs/study.md, "Reference").
    assert_eq!(r.converged.len(), 3);
    for c in &r.converged {
        eprintln!(
            "{} 1024 shells vs the volume: FLIP {}",
            c.view, c.error.flip
        );
        let limit = CONVERGED_FLIP;
        assert!(c.error.flip < limit, "{c:?}: over {limit}");
        let n32 = flip(&c.view, false, REFERENCE_SHELLS);
        assert!(
            c.error.flip < 0.85 * n32,
            "{c:?}: 1024 shells must be closer to the volume than {REFERENCE_SHELLS} ({n32})"
        );
    }
    // The instanced reference path draws exactly what the merged bake draws at the same N.
    for c in &r.checks {
        assert!(c.error.rmse < 1e-3, "{c:?}");
    }
    // File size grows with N.
    let size = |n: u32| r.rows.iter().find(|x| x.shells == n).unwrap().file_bytes;
    assert!(size(4) < size(8) && size(8) < size(32));
    // The CSV reads back: one row per measurement, every column filled, the same figures.
    let csv = Table::parse(&chart::table(&r).to_csv()).unwrap();
    assert_eq!(csv.rows.len(), r.rows.len());
    let back = chart::Row::from_table(&csv).unwrap();
    for (a, b) in r.rows.iter().zip(&back) {
        assert_eq!(
            (&a.scene, &a.view, a.fins, a.shells, a.reference),
            (&b.scene, &b.view, b.fins, b.shells, b.reference)
        );
        assert_eq!(b.reference, chart::Reference::RayMarch);
        assert!((a.error.flip - b.error.flip).abs() < 1e-6, "{a:?} vs {b:?}");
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

/// The most FLIP (64 px, every view) a 1024-shell render of the demo sphere may have against
/// the ray-marched volume.
const CONVERGED_FLIP: f32 = 0.2;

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

/// The viewer's switch between two adjacent levels of detail (by on-screen size, with its
/// hysteresis) is invisible at the distance where it happens: FLIP between the two levels'
/// renders there stays under 0.05, for every switch of a 32-shell `--lods` bake of the demo
/// sphere, shrinking and growing.
#[test]
fn lod_switches_are_invisible_at_the_switch_distance() {
    let Some(gpu) = gpu_or_skip("lod switches") else {
        return;
    };
    let rows = furbake_study::lod_switch::switches(
        gpu,
        &scene::sphere_scene(),
        furbake_study::LOD_SWITCH_SHELLS,
        128,
        2,
    )
    .unwrap();
    assert!(rows.len() >= 4, "32 / 16 / 8 / ... levels: {rows:?}");
    for r in &rows {
        eprintln!(
            "{} {} -> {} shells at {:.0} px (fur {:.1} px): FLIP {:.4}",
            r.direction, r.finer_shells, r.coarser_shells, r.sphere_px, r.fur_px, r.error.flip
        );
    }
    for r in &rows {
        assert!(r.error.flip < 0.05, "a visible switch: {r:?}");
        assert!(r.error.pixels > 0, "the sphere is in view: {r:?}");
    }
}
