//! The look does not change with the shell count (issue 12): each shell has its slab's opacity
//! (`technique::slab_alpha`, `reference_shells` = 32) and `strands` shells are tested at their
//! slab's centre. On the demo sphere and the shared Fox, front view, both noise kinds, the fur
//! coverage and the mean colour of N = 8 … 128 are held against N = 128: within 5 % for
//! N >= 16. GPU tests skip without an adapter unless `FURBAKE_REQUIRE_GPU=1`; the Fox part
//! skips without the shared assets unless `FURBAKE_REQUIRE_ASSETS=1`.

use furbake_core::NoiseKind;
use furbake_study::{chart, metrics, scene};
use furbake_viewer::testing::gpu_or_skip;
use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Offscreen};
use image::RgbaImage;

const COUNTS: [u32; 5] = [8, 16, 32, 64, 128];
const SIZE: u32 = 128;

/// Summed RGB difference (0..765) above which a pixel counts as changed.
const CHANGED: i32 = 12;

fn diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> i32 {
    (0..3).map(|c| (a[c] as i32 - b[c] as i32).abs()).sum()
}

/// (fur coverage, mean colour) of `img`: coverage is the share of the object's pixels (`mask`)
/// where the fur changes the skin-only render; the mean is over the same pixels, in sRGB 0..1.
fn look(img: &RgbaImage, skin: &RgbaImage, mask: &[bool]) -> (f64, [f64; 3]) {
    let (mut covered, mut count, mut sum) = (0usize, 0usize, [0f64; 3]);
    for ((i, p), s) in img.pixels().enumerate().zip(skin.pixels()) {
        if !mask[i] {
            continue;
        }
        count += 1;
        covered += (diff(p, s) > CHANGED) as usize;
        for c in 0..3 {
            sum[c] += p[c] as f64 / 255.0;
        }
    }
    let n = count.max(1) as f64;
    (covered as f64 / n, sum.map(|s| s / n))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-9)
}

/// Relative distance of two colours: |a - b| / |b|.
fn rel_colour(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d: f64 = (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>().sqrt();
    let n: f64 = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    d / n.max(1e-9)
}

/// Renders `sc` with each count, front view, and checks coverage and colour against N = 128.
fn check_scene(sc: &scene::Scene, gpu: furbake_viewer::Gpu) {
    let largest = *COUNTS.last().unwrap();
    let base = scene::bake_scene(sc, largest, false).unwrap();
    let front = scene::views(&base.view)[0].camera;
    let mut off = Offscreen::new(gpu, &base.view, SIZE, SIZE, BlendMode::Blend).unwrap();
    let still = FrameMotion::default();
    let s = scene::settings(&base.view, front);
    let bg = metrics::background_srgb(s.clear_colour);
    let bg = image::Rgba([bg[0], bg[1], bg[2], 255]);
    let (skin, _) = off.render(&s, &still, FurDraw::SkinOnly).unwrap();
    let mut looks = Vec::new();
    let mut images = Vec::new();
    for &n in &COUNTS {
        let b = scene::bake_scene(sc, n, false).unwrap();
        chart::swap_mesh(&mut off, &b.view).unwrap();
        let s = scene::settings(&b.view, front);
        images.push(off.render(&s, &still, FurDraw::Merged).unwrap().0);
    }
    // The object's pixels: anything off the background in the skin or the densest render.
    let last = images.last().unwrap();
    let mask: Vec<bool> = skin
        .pixels()
        .zip(last.pixels())
        .map(|(a, b)| diff(a, &bg) > CHANGED || diff(b, &bg) > CHANGED)
        .collect();
    for img in &images {
        looks.push(look(img, &skin, &mask));
    }
    let (cov_ref, col_ref) = *looks.last().unwrap();
    assert!(
        cov_ref > 0.2,
        "{}: the fur must cover the object ({cov_ref})",
        sc.name
    );
    let kind = sc.params.noise_kind.name();
    let mut failures = Vec::new();
    for (&n, &(cov, col)) in COUNTS.iter().zip(&looks) {
        let (dc, dm) = (rel(cov, cov_ref), rel_colour(col, col_ref));
        // Printed for the README's table (cargo test -- --nocapture).
        eprintln!(
            "| {} | {kind} | {n} | {:.3} | {:+.1} % | {:.1} % |",
            sc.name,
            cov,
            100.0 * (cov - cov_ref) / cov_ref,
            100.0 * dm
        );
        if n >= 16 && (dc > 0.05 || dm > 0.05) {
            failures.push(format!(
                "N = {n}: coverage {cov:.3} vs {cov_ref:.3} ({:.1} %), mean colour {:.1} % off",
                100.0 * dc,
                100.0 * dm
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} ({kind}): the look changes with N: {failures:?}",
        sc.name
    );
}

fn with_kind(mut sc: scene::Scene, kind: NoiseKind) -> scene::Scene {
    sc.params.noise_kind = kind;
    sc
}

#[test]
fn the_sphere_looks_the_same_at_every_shell_count() {
    for kind in NoiseKind::ALL {
        let Some(gpu) = gpu_or_skip("the_sphere_looks_the_same_at_every_shell_count") else {
            return;
        };
        check_scene(&with_kind(scene::sphere_scene(), kind), gpu);
    }
}

#[test]
fn the_fox_looks_the_same_at_every_shell_count() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets/Fox.glb");
    if !path.is_file() {
        if std::env::var("FURBAKE_REQUIRE_ASSETS").as_deref() == Ok("1") {
            panic!("FURBAKE_REQUIRE_ASSETS=1 but {} is missing", path.display());
        }
        eprintln!(
            "SKIPPED the_fox_looks_the_same_at_every_shell_count: no {}",
            path.display()
        );
        return;
    }
    for kind in NoiseKind::ALL {
        let Some(gpu) = gpu_or_skip("the_fox_looks_the_same_at_every_shell_count") else {
            return;
        };
        check_scene(&with_kind(scene::fox_scene(&path).unwrap(), kind), gpu);
    }
}
