//! The look does not change with the shell count (issue 12): each shell has its slab's opacity
//! (`technique::slab_alpha`, `reference_shells` = 32) and `strands` shells are tested at their
//! slab's centre. On the demo sphere and the shared Fox, front view, both noise kinds, the fur
//! coverage and the mean colour of N = 8 … 128 are held against N = 128: within 5 % for
//! N >= 16. GPU tests skip without an adapter unless `FURBAKE_REQUIRE_GPU=1`; the Fox part
//! skips without the shared assets unless `FURBAKE_REQUIRE_ASSETS=1`.

use furbake_core::NoiseKind;
use furbake_study::look::{self, Look};
use furbake_study::{chart, metrics, scene};
use furbake_viewer::testing::gpu_or_skip;
use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Offscreen};

const COUNTS: [u32; 5] = [8, 16, 32, 64, 128];
const SIZE: u32 = 128;

/// Renders `sc` with each count, front view, and checks coverage and colour against N = 128.
fn check_scene(sc: &scene::Scene, gpu: furbake_viewer::Gpu) {
    let largest = *COUNTS.last().unwrap();
    let base = scene::bake_scene(sc, largest, false).unwrap();
    let front = scene::views(&base.view)[0].camera;
    let mut off = Offscreen::new(gpu, &base.view, SIZE, SIZE, BlendMode::Blend).unwrap();
    let still = FrameMotion::default();
    let s = scene::settings(&base.view, front);
    let bg = metrics::background_srgb(s.clear_colour);
    let (skin, _) = off.render(&s, &still, FurDraw::SkinOnly).unwrap();
    let mut looks = Vec::new();
    let mut images = Vec::new();
    for &n in &COUNTS {
        let b = scene::bake_scene(sc, n, false).unwrap();
        chart::swap_mesh(&mut off, &b.view).unwrap();
        let s = scene::settings(&b.view, front);
        images.push(off.render(&s, &still, FurDraw::Merged).unwrap().0);
    }
    let mask = look::object_mask(&skin, images.last().unwrap(), bg);
    for img in &images {
        looks.push(look::look(img, &skin, &mask));
    }
    let reference: Look = *looks.last().unwrap();
    let cov_ref = reference.coverage;
    assert!(
        cov_ref > 0.2,
        "{}: the fur must cover the object ({cov_ref})",
        sc.name
    );
    let kind = sc.params.noise_kind.name();
    let mut failures = Vec::new();
    for (&n, l) in COUNTS.iter().zip(&looks) {
        let cov = l.coverage;
        let (dc, dm) = l.against(&reference);
        // Printed for the README's table (cargo test -- --nocapture).
        eprintln!(
            "| {} | {kind} | {n} | {:.3} | {:+.1} % | {:.1} % |",
            sc.name,
            cov,
            100.0 * (cov - cov_ref) / cov_ref,
            100.0 * dm
        );
        if n >= look::MIN_SHELLS && (dc > look::TOLERANCE || dm > look::TOLERANCE) {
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
