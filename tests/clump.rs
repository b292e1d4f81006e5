//! Clumps (`--clump`, issue 25): a clumped bake carries the clumped strands noise, records its
//! amount, passes the validator and the format rules; an amount outside [0, 1], or clumps of
//! the noise that has no strands, are refused naming the flag.

mod common;

use common::*;
use furbake_core::inspect;
use furbake_core::noise::{self, NoiseKind};

fn stderr_of(args: &[&str]) -> String {
    let out = furbake(args);
    assert!(!out.status.success(), "furbake {args:?} should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn a_clumped_bake_carries_its_clumps_and_validates() {
    let dir = tempfile::tempdir().unwrap();
    let (clumped, plain) = (dir.path().join("clumped.glb"), dir.path().join("plain.glb"));
    for (out, extra) in [(&clumped, &["--clump", "0.8"][..]), (&plain, &[][..])] {
        let mut args = vec![
            "bake",
            "--quiet",
            "--shells",
            "16",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        furbake_ok(&args);
    }
    assert_valid(&[&clumped]);
    let report = inspect::check(&clumped).expect("inspect");
    assert!(report.problems.is_empty(), "{:?}", report.problems);
    let (c, p) = (
        inspect::read_baked(&clumped).unwrap(),
        inspect::read_baked(&plain).unwrap(),
    );
    assert_eq!(c.extras.clump, 0.8, "the file records its clump");
    assert_eq!(report.clump, 0.8);
    let text = furbake_ok(&["inspect", clumped.to_str().unwrap()]);
    assert!(text.contains("clump 0.8"), "inspect says the clump: {text}");
    let text = furbake_ok(&["inspect", plain.to_str().unwrap()]);
    assert!(
        !text.contains("clump"),
        "and only when there is one: {text}"
    );
    assert_eq!(p.extras.clump, 0.0);
    // The texture the file carries is the clumped strands noise of its own parameters, and
    // not the unclumped one.
    let x = &c.extras;
    let expected = noise::generate(
        NoiseKind::Strands,
        x.noise_size,
        x.noise_frequency,
        x.seed,
        0.8,
    )
    .unwrap();
    assert!(c.noise == expected, "the carried noise is the clumped one");
    assert!(c.noise != p.noise, "clumps change the carried noise");
}

#[test]
fn clumps_out_of_range_or_without_strands_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.glb");
    let out = out.to_str().unwrap();
    for amount in ["1.5", "-0.1", "NaN"] {
        let err = stderr_of(&["bake", "--quiet", "-o", out, "--clump", amount]);
        assert!(err.contains("--clump must be in [0, 1]"), "{amount}: {err}");
    }
    let err = stderr_of(&[
        "bake", "--quiet", "-o", out, "--noise", "classic", "--clump", "0.5",
    ]);
    assert!(err.contains("--clump") && err.contains("classic"), "{err}");
    assert!(
        !std::path::Path::new(out).exists(),
        "a refusal writes nothing"
    );
    // `furbake noise` refuses it the same way.
    let png = dir.path().join("n.png");
    let png = png.to_str().unwrap();
    let err = stderr_of(&["noise", "-o", png, "--kind", "strands", "--clump", "1.5"]);
    assert!(err.contains("--clump must be in [0, 1]"), "{err}");
    let err = stderr_of(&["noise", "-o", png, "--kind", "classic", "--clump", "0.5"]);
    assert!(err.contains("--clump"), "{err}");
    // And makes the clumped texture when asked.
    furbake_ok(&[
        "noise",
        "-o",
        png,
        "--kind",
        "strands",
        "--size",
        "128",
        "--frequency",
        "32",
        "--clump",
        "0.8",
    ]);
    let written = image::open(png).unwrap().to_rgba8();
    let expected = noise::generate(NoiseKind::Strands, 128, 32.0, 1, 0.8).unwrap();
    assert_eq!(written.as_raw(), &expected.rgba);
}
