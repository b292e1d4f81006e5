//! `furbake view` end to end, offscreen: screenshot and turntable files, and bad input as
//! errors that name the problem.

mod common;

use furbake_viewer::{BlendMode, MotionMode, ViewOptions};

/// A small screenshot with most options away from their defaults.
fn args(file: &str, out: &std::path::Path) -> ViewOptions {
    ViewOptions {
        time: 1.0,
        camera: Some((20.0, 10.0, None)),
        set: vec![
            "gravity_force=0.01".into(),
            "base_colour=0.3,0.3,0.9".into(),
        ],
        motion: MotionMode::Demo,
        blend: BlendMode::A2c,
        preserve_length: true,
        ..ViewOptions::screenshot(file, out, (96, 64))
    }
}

#[test]
fn screenshot_and_turntable_write_pngs_of_the_requested_size() {
    if common::gpu_or_skip("screenshot_and_turntable_write_pngs_of_the_requested_size").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shot.png");
    furbake_viewer::run(&args("demo:sphere", &out)).unwrap();
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (96, 64));

    let mut a = args("demo:sphere", &dir.path().join("turn.png"));
    a.turntable = Some(3);
    a.blend = BlendMode::AlphaTest;
    furbake_viewer::run(&a).unwrap();
    let frames: Vec<_> = (0..3)
        .map(|i| dir.path().join(format!("turn_{i:03}.png")))
        .collect();
    for f in &frames {
        assert!(f.exists(), "{}", f.display());
    }
    // The camera moved: frames differ.
    assert_ne!(
        std::fs::read(&frames[0]).unwrap(),
        std::fs::read(&frames[1]).unwrap()
    );
}

#[test]
fn a_baked_file_round_trips_through_the_core() {
    if common::gpu_or_skip("a_baked_file_round_trips_through_the_core").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("cube.glb");
    let mesh = furbake_core::demo::cube(1.0);
    let params = furbake_core::BakeParams {
        shells: furbake_core::Shells::Fixed(8),
        source: "demo:cube".into(),
        ..Default::default()
    };
    let asset = furbake_core::bake(&mesh, &params).unwrap();
    furbake_core::write::write_glb(&asset, &glb).unwrap();
    let out = dir.path().join("cube.png");
    furbake_viewer::run(&args(glb.to_str().unwrap(), &out)).unwrap();
    assert!(out.exists());
    // Re-bake from extras.source (the window's R key) gives the same layout.
    let m = furbake_viewer::source::load_source(&glb).unwrap();
    let again = furbake_viewer::source::reload(&glb, &m).unwrap();
    assert_eq!(again.positions.len(), m.positions.len());
    assert_eq!(again.extras.shells, 8);
}

#[test]
fn bad_input_is_an_error_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let e = furbake_viewer::run(&args("/no/such/file.glb", &out)).unwrap_err();
    assert!(format!("{e:#}").contains("/no/such/file.glb"), "{e:#}");
    let bogus = dir.path().join("bogus.glb");
    std::fs::write(&bogus, b"not a glb").unwrap();
    let e = furbake_viewer::run(&args(bogus.to_str().unwrap(), &out)).unwrap_err();
    assert!(format!("{e:#}").contains("bogus.glb"), "{e:#}");
    let e = furbake_viewer::run(&args("demo:teapot", &out)).unwrap_err();
    assert!(format!("{e:#}").contains("unknown demo mesh"), "{e:#}");
    let mut a = args("demo:sphere", &out);
    a.set = vec!["gravity=1".into()];
    let e = furbake_viewer::run(&a).unwrap_err();
    assert!(
        format!("{e:#}").contains("unknown shader parameter `gravity`"),
        "{e:#}"
    );
}
