//! Helpers shared by the integration tests: run the binary, validate with Khronos' validator.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shared Fox, beside the checkout (never copied into the repository).
pub fn shared_fox() -> PathBuf {
    repo_root().join("../shared/assets/Fox.glb")
}

/// The shared Fox, or `None` (with a note) when it is missing; a missing Fox fails the test
/// when `FURBAKE_REQUIRE_ASSETS=1` (CI sets it).
pub fn fox_or_skip(test: &str) -> Option<PathBuf> {
    let fox = shared_fox();
    if fox.is_file() {
        return Some(fox);
    }
    assert!(
        std::env::var("FURBAKE_REQUIRE_ASSETS").as_deref() != Ok("1"),
        "{test}: FURBAKE_REQUIRE_ASSETS=1 but {} is missing",
        fox.display()
    );
    eprintln!("SKIPPED {test}: no {}", fox.display());
    None
}

/// Prints past the test harness's output capture (a direct write to stderr is not captured),
/// so a skip shows in a plain `cargo test`.
pub fn note(msg: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{msg}");
}

/// `None`, with a note that the `what` test cannot run for `why` (`bash SETUP` installs what it
/// needs); a panic instead where `FURBAKE_REQUIRE_STOCK=1` (CI) forbids the skip.
pub fn browser_unavailable<T>(what: &str, why: &str, setup: &str) -> Option<T> {
    if std::env::var("FURBAKE_REQUIRE_STOCK").as_deref() == Ok("1") {
        panic!("{what} test cannot run: {why} (FURBAKE_REQUIRE_STOCK=1; run `bash {setup}`)");
    }
    note(&format!(
        "SKIPPED {what} test: {why} (run `bash {setup}`; FURBAKE_REQUIRE_STOCK=1 makes this a failure)"
    ));
    None
}

/// The first `name` on PATH.
pub fn on_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// What the browser tests (the three.js port, the stock viewer) run on.
pub struct Browser {
    pub node: PathBuf,
    pub chromium: PathBuf,
}

/// Node (`FURBAKE_NODE`, else on PATH) and Chromium (`FURBAKE_CHROMIUM`, else Debian's, else
/// on PATH), or [`browser_unavailable`] for the `what` test.
pub fn browser(what: &str, setup: &str) -> Option<Browser> {
    let chromium = std::env::var_os("FURBAKE_CHROMIUM")
        .map(PathBuf::from)
        .or_else(|| Some(PathBuf::from("/usr/bin/chromium")).filter(|p| p.is_file()))
        .or_else(|| on_path("chromium"));
    let Some(chromium) = chromium.filter(|p| p.is_file()) else {
        return browser_unavailable(what, "no Chromium (apt-get install chromium)", setup);
    };
    let node = std::env::var_os("FURBAKE_NODE")
        .map(PathBuf::from)
        .or_else(|| on_path("node"));
    let Some(node) = node else {
        return browser_unavailable(what, "no node on PATH", setup);
    };
    Some(Browser { node, chromium })
}

pub fn furbake(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_furbake"))
        .args(args)
        .output()
        .expect("run furbake")
}

/// Run furbake and require success; returns stdout.
pub fn furbake_ok(args: &[&str]) -> String {
    let out = furbake(args);
    assert!(
        out.status.success(),
        "furbake {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 stdout")
}

/// `furbake bake INPUT -o OUT FLAGS…`, required to succeed; returns stdout.
pub fn bake_file(input: &Path, out: &Path, flags: &[&str]) -> String {
    let mut args = vec!["bake", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(flags);
    furbake_ok(&args)
}

#[derive(Debug, serde::Deserialize)]
pub struct ValidatorReport {
    pub file: String,
    pub errors: u32,
    pub warnings: u32,
    pub messages: Vec<serde_json::Value>,
}

/// Validate files with the Khronos glTF validator (`tests/validator`, installed by
/// `tests/setup.sh`). Panics when the validator is not installed: the tests need it.
pub fn validate(files: &[&Path]) -> Vec<ValidatorReport> {
    let script = repo_root().join("tests/validator/validate.mjs");
    let module = repo_root().join("tests/validator/node_modules/gltf-validator");
    assert!(
        module.exists(),
        "the Khronos glTF validator is not installed: run `bash tests/setup.sh` (npm ci in tests/validator)"
    );
    let out = Command::new("node")
        .arg(&script)
        .args(files)
        .output()
        .expect("node is needed for the glTF validator: run `bash tests/setup.sh`");
    assert!(
        out.status.success(),
        "validator failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("validator JSON line"))
        .collect()
}

/// Assert 0 errors and 0 warnings for every file.
pub fn assert_valid(files: &[&Path]) {
    let reports = validate(files);
    assert_eq!(reports.len(), files.len());
    for r in reports {
        assert!(
            r.errors == 0 && r.warnings == 0,
            "{}: {} errors, {} warnings: {:#?}",
            r.file,
            r.errors,
            r.warnings,
            r.messages
        );
    }
}

/// Render `glb` with `furbake view --screenshot` at `size` into `png`. `None` only when there
/// is no GPU adapter (the caller skips), which is a failure when FURBAKE_REQUIRE_GPU=1; any
/// other failed render panics with the viewer's error.
pub fn render_or_skip(glb: &Path, png: &Path, size: &str) -> Option<image::RgbaImage> {
    render_with(glb, png, size, &[])
}

/// [`render_or_skip`] with more `furbake view` arguments (`--set name=value`, …).
pub fn render_with(glb: &Path, png: &Path, size: &str, extra: &[&str]) -> Option<image::RgbaImage> {
    let mut args = vec![
        "view",
        glb.to_str().unwrap(),
        "--screenshot",
        png.to_str().unwrap(),
        "--size",
        size,
    ];
    args.extend_from_slice(extra);
    let o = furbake(&args);
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        // Only a missing adapter skips (the viewer's ViewerError::NoAdapter message); any
        // other failure of `furbake view` is a failure of the test.
        assert!(
            err.contains("no GPU adapter found"),
            "furbake {args:?} failed: {err}"
        );
        assert!(
            std::env::var("FURBAKE_REQUIRE_GPU").as_deref() != Ok("1"),
            "no render with FURBAKE_REQUIRE_GPU=1: {err}"
        );
        eprintln!("SKIPPED a GPU render: {err}");
        return None;
    }
    Some(
        image::open(png)
            .expect("the screenshot is a PNG")
            .to_rgba8(),
    )
}

/// Root-mean-square difference of two same-size images' RGB, in [0, 1].
pub fn rmse(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let d: f64 = a
        .pixels()
        .zip(b.pixels())
        .map(|(p, q)| {
            (0..3)
                .map(|c| (p[c] as f64 - q[c] as f64).powi(2))
                .sum::<f64>()
        })
        .sum();
    (d / (3.0 * a.pixels().len() as f64)).sqrt() / 255.0
}
/// The shared assets (`../shared/assets/`): the Fox (skinned, animated, textured), the alien
/// (6 meshes, 18 primitives, 5 materials), the speeder (a `.gltf` with an external `.bin`) and the
/// alligator (an OBJ scan without UVs or normals).
#[allow(dead_code)]
pub const SHARED_ASSETS: [&str; 4] = [
    "Fox.glb",
    "alien.glb",
    "speeder/craft_speederD.gltf",
    "alligator.obj",
];

/// A shared asset (`../shared/assets/NAME`), or `None` (with a note) when it is missing; a
/// missing one fails the test when `FURBAKE_REQUIRE_ASSETS=1` (CI sets it).
pub fn shared(name: &str) -> Option<PathBuf> {
    let p = repo_root().join("../shared/assets").join(name);
    if p.exists() {
        return Some(p);
    }
    assert!(
        std::env::var("FURBAKE_REQUIRE_ASSETS").as_deref() != Ok("1"),
        "FURBAKE_REQUIRE_ASSETS=1 but {} is missing",
        p.display()
    );
    eprintln!("SKIPPED: no {}", p.display());
    None
}

/// Validator codes of errors and warnings.
pub fn problem_codes(file: &Path) -> Vec<String> {
    validate(&[file])
        .into_iter()
        .flat_map(|r| r.messages)
        .filter(|m| m["severity"].as_u64() <= Some(1))
        .filter_map(|m| m["code"].as_str().map(String::from))
        .collect()
}

/// The output of a glTF input, checked as a user needs it: the format rules hold, nothing of
/// the input is lost (`inspect::kept`), and the validator finds nothing the input did not have.
pub fn assert_whole(input: &Path, out: &Path, name: &str) {
    let report = furbake_core::inspect::check(out).unwrap();
    assert!(report.problems.is_empty(), "{name}: {:?}", report.problems);
    let lost = furbake_core::inspect::kept(input, out).unwrap();
    assert!(lost.is_empty(), "{name} lost: {lost:?}");
    let before = problem_codes(input);
    let new: Vec<_> = problem_codes(out)
        .into_iter()
        .filter(|c| !before.contains(c))
        .collect();
    assert!(new.is_empty(), "{name}: new validator problems {new:?}");
}

pub mod colour;
pub mod scene;

/// A picture's object: the pixels where a channel differs from the top-left corner's (the
/// clear colour) by more than `tolerance` (sRGB bytes).
pub fn object_mask(img: &image::RgbaImage, tolerance: i32) -> Vec<bool> {
    let bg = *img.get_pixel(0, 0);
    img.pixels()
        .map(|p| (0..3).any(|c| (p[c] as i32 - bg[c] as i32).abs() > tolerance))
        .collect()
}

/// Intersection over union of two masks (1 when both are empty).
pub fn iou(a: &[bool], b: &[bool]) -> f64 {
    assert_eq!(a.len(), b.len(), "same size");
    let both = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let either = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    if either == 0 {
        1.0
    } else {
        both as f64 / either as f64
    }
}

/// The groomed case of the ports' comparisons (`furbake bake` flags): the strands fur combed
/// sideways, along +X, at strength 0.8.
pub const COMBED_SIDEWAYS: [&str; 6] = [
    "--noise",
    "strands",
    "--comb",
    "1,0,0",
    "--comb-strength",
    "0.8",
];

/// The groomed case's run-time part, as `furbake view --set` values: a steady wind down (glTF
/// −Y) of `strength` scene units at the tips, and half the length.
pub fn groom_settings(strength: f64) -> [String; 4] {
    [
        "wind_direction=0,-1,0".to_string(),
        format!("wind_strength={strength}"),
        "wind_gust_hz=0".to_string(),
        "growth=0.5".to_string(),
    ]
}

/// `extras.furbake` of the file's first mesh.
pub fn fur_extras(model: &Path) -> serde_json::Value {
    let gltf = gltf::Gltf::open(model).expect("a baked glTF");
    let mesh = gltf.meshes().next().expect("a mesh");
    let raw = mesh.extras().as_ref().expect("mesh extras");
    let v: serde_json::Value = serde_json::from_str(raw.get()).expect("extras JSON");
    v["furbake"].clone()
}
