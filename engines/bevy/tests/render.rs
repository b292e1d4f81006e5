//! FurPlugin's pictures against `furbake view`'s, headless on lavapipe.
//!
//! Every test renders with this crate's `screenshot` example (built by `cargo test`) and, for
//! the reference, with the root workspace's `furbake` binary (`target/debug/furbake`, built by
//! the root `cargo test`; built here when missing; `FURBAKE_BIN` overrides).
//!
//! Metrics (both images the same size, same camera convention and parameters):
//! - the object mask: pixels further than 12/255 from the background colour; `IoU` of two
//!   masks is |A and B| / |A or B|;
//! - colour: the mean sRGB colour of each image's object pixels, and the RMSE of RGB over the
//!   pixels both masks cover.
//! Thresholds are stated where they are used. Bevy's PBR is not the viewer's lighting model
//! (Burley diffuse, one-colour ambient light instead of the sky's SH, Hill's ACES fit), so
//! colours agree loosely; silhouettes, which carry the shells' displacement, agree tightly.
//!
//! Without a GPU adapter the tests skip with a note, except under FURBAKE_REQUIRE_GPU=1,
//! where they fail. Without the shared Fox the Fox tests skip, except under
//! FURBAKE_REQUIRE_ASSETS=1.

use std::path::{Path, PathBuf};
use std::process::Command;

use image::RgbaImage;

const SIZE: &str = "320x240";

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn repo_root() -> PathBuf {
    crate_dir().join("../..")
}

fn required(var: &str) -> bool {
    std::env::var(var).as_deref() == Ok("1")
}

fn out_dir(name: &str) -> PathBuf {
    let d = crate_dir().join("target/test-renders").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// This crate's `screenshot` example, beside the test binary (target/debug/examples).
fn screenshot_bin() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let debug = exe.parent().and_then(|d| d.parent()).unwrap();
    let bin = debug.join("examples/screenshot");
    assert!(
        bin.is_file(),
        "{} is missing: run the tests with `cargo test --manifest-path engines/bevy/Cargo.toml` (it builds the examples)",
        bin.display()
    );
    bin
}

/// The root workspace's furbake binary.
fn furbake_bin() -> PathBuf {
    if let Ok(p) = std::env::var("FURBAKE_BIN") {
        return PathBuf::from(p);
    }
    let bin = repo_root().join("target/debug/furbake");
    if !bin.is_file() {
        let status = Command::new(env!("CARGO"))
            .args(["build", "--bin", "furbake", "--manifest-path"])
            .arg(repo_root().join("Cargo.toml"))
            .status()
            .expect("run cargo to build furbake");
        assert!(status.success(), "building the furbake binary failed");
    }
    bin
}

fn gpu_missing(stderr: &str) -> bool {
    let s = stderr.to_ascii_lowercase();
    s.contains("unable to find a gpu")
        || s.contains("no suitable adapter")
        || s.contains("no gpu adapter")
        || s.contains("adapter") && s.contains("not found")
}

/// Runs a renderer; None (a noted skip) when there is no GPU adapter, unless
/// FURBAKE_REQUIRE_GPU=1.
fn render(what: &str, mut cmd: Command, png: &Path) -> Option<RgbaImage> {
    let _ = std::fs::remove_file(png);
    let out = cmd.output().unwrap_or_else(|e| panic!("run {what}: {e}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        if gpu_missing(&stderr) && !required("FURBAKE_REQUIRE_GPU") {
            eprintln!("SKIPPED {what}: no GPU adapter: {stderr}");
            return None;
        }
        panic!("{what} failed ({}):\n{stderr}", out.status);
    }
    Some(
        image::open(png)
            .unwrap_or_else(|e| panic!("{what}: {}: {e}\n{stderr}", png.display()))
            .to_rgba8(),
    )
}

fn bevy(glb: &Path, png: &Path, extra: &[&str]) -> Option<RgbaImage> {
    let mut c = Command::new(screenshot_bin());
    c.arg(glb).arg(png).args(["--size", SIZE]).args(extra);
    render("furbake-bevy screenshot", c, png)
}

/// The viewer under a uniform sky of Bevy's ambient light (the preview's `AMBIENT`): both
/// renderers then light the fur with the same constant ambient and the same sun, and the
/// pictures differ only by the port.
fn viewer(glb: &Path, png: &Path, extra: &[&str]) -> Option<RgbaImage> {
    let a = furbake_bevy::preview::AMBIENT;
    let mut c = Command::new(furbake_bin());
    c.arg("view")
        .arg(glb)
        .arg("--screenshot")
        .arg(png)
        .args(["--size", SIZE])
        .args(["--sky", &format!("{},{},{}", a.x, a.y, a.z)])
        .args(extra);
    render("furbake view --screenshot", c, png)
}

/// The viewer's clear colour (linear 0.02, 0.02, 0.025) in sRGB bytes.
const BACKGROUND: [f64; 3] = [39.0, 39.0, 44.0];

fn mask(img: &RgbaImage) -> Vec<bool> {
    img.pixels()
        .map(|p| (0..3).any(|c| (p[c] as f64 - BACKGROUND[c]).abs() > 12.0))
        .collect()
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let both = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let any = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    both as f64 / any.max(1) as f64
}

fn mean_colour(img: &RgbaImage, m: &[bool]) -> [f64; 3] {
    let mut s = [0.0f64; 3];
    let mut n = 0.0f64;
    for (p, &inside) in img.pixels().zip(m) {
        if inside {
            for c in 0..3 {
                s[c] += p[c] as f64;
            }
            n += 1.0;
        }
    }
    s.map(|x| x / n.max(1.0))
}

/// RMSE of RGB (0..1) over the pixels both masks cover.
fn overlap_rmse(a: &RgbaImage, b: &RgbaImage, ma: &[bool], mb: &[bool]) -> f64 {
    let (mut s, mut n) = (0.0f64, 0.0f64);
    for ((p, q), (x, y)) in a.pixels().zip(b.pixels()).zip(ma.iter().zip(mb)) {
        if *x && *y {
            for c in 0..3 {
                s += ((p[c] as f64 - q[c] as f64) / 255.0).powi(2);
            }
            n += 3.0;
        }
    }
    (s / n.max(1.0)).sqrt()
}

/// Mean image row (0 = top) of a mask's pixels.
fn centroid_row(m: &[bool], width: usize) -> f64 {
    let (mut s, mut n) = (0.0f64, 0.0f64);
    for (i, &x) in m.iter().enumerate() {
        if x {
            s += (i / width) as f64;
            n += 1.0;
        }
    }
    s / n.max(1.0)
}

#[derive(Debug)]
struct Agreement {
    iou: f64,
    overlap_rmse: f64,
    bevy_mean: [f64; 3],
    viewer_mean: [f64; 3],
}

impl Agreement {
    fn of(b: &RgbaImage, v: &RgbaImage) -> Self {
        assert_eq!(b.dimensions(), v.dimensions());
        let (mb, mv) = (mask(b), mask(v));
        Agreement {
            iou: iou(&mb, &mv),
            overlap_rmse: overlap_rmse(b, v, &mb, &mv),
            bevy_mean: mean_colour(b, &mb),
            viewer_mean: mean_colour(v, &mv),
        }
    }

    /// CIE 1976 ΔE between the two objects' mean colours (sRGB bytes, D65): a per-channel
    /// ratio overstates a difference in a dark channel (the Fox's blue), ΔE weighs it as seen.
    fn mean_colour_delta_e(&self) -> f64 {
        let (a, b) = (lab(self.bevy_mean), lab(self.viewer_mean));
        (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
    }

    /// The stated thresholds that this pair fails: silhouettes (IoU >= 0.95), the objects' mean
    /// colours (ΔE76 <= 6: "the same colour at a glance"), and RGB RMSE over the shared pixels
    /// <= 0.10. `demo_sphere_agreement_catches_a_wrong_render` shows each can fail.
    fn failures(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.iou >= 0.95) {
            out.push(format!("silhouettes differ: IoU {:.3} < 0.95", self.iou));
        }
        let de = self.mean_colour_delta_e();
        if !(de <= 6.0) {
            out.push(format!("mean colours differ by ΔE {de:.2} > 6"));
        }
        if !(self.overlap_rmse <= 0.10) {
            out.push(format!(
                "colours differ: RMSE {:.3} > 0.10",
                self.overlap_rmse
            ));
        }
        out
    }

    fn assert_agrees(&self, case: &str) {
        eprintln!(
            "{case}: {self:?}, mean colour ΔE {:.2}",
            self.mean_colour_delta_e()
        );
        let failures = self.failures();
        assert!(failures.is_empty(), "{case}: {failures:?} ({self:?})");
    }
}

/// CIELAB (D65) of an sRGB byte colour.
fn lab(c: [f64; 3]) -> [f64; 3] {
    let lin = |u: f64| {
        let u = u / 255.0;
        if u <= 0.04045 {
            u / 12.92
        } else {
            ((u + 0.055) / 1.055).powf(2.4)
        }
    };
    let [r, g, b] = c.map(lin);
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    let f = |t: f64| {
        if t > 216.0 / 24389.0 {
            t.cbrt()
        } else {
            (24389.0 / 27.0 * t + 16.0) / 116.0
        }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

fn demo_sphere() -> PathBuf {
    repo_root().join("baked/demo_sphere.glb")
}

fn compare(case: &str, glb: &Path, extra: &[&str]) -> Option<(RgbaImage, RgbaImage, Agreement)> {
    let dir = out_dir(case);
    let b = bevy(glb, &dir.join("bevy.png"), extra)?;
    let v = viewer(glb, &dir.join("viewer.png"), extra)?;
    let a = Agreement::of(&b, &v);
    Some((b, v, a))
}

#[test]
fn demo_sphere_matches_the_viewer() {
    for (case, camera) in [("sphere_front", "30,15"), ("sphere_backlit", "220,10")] {
        let Some((.., a)) = compare(case, &demo_sphere(), &["--camera", camera]) else {
            return;
        };
        a.assert_agrees(case);
    }
}

/// The controls of the agreement limits: Bevy renders that a user would call wrong, each
/// compared with the viewer's right one, fail the limits (which, and by how much, is printed:
/// the limits are justified by these as much as by the passing cases). Half the density and no
/// fur at all (the skin unchanged) against the demo sphere; a blue `--fur-colour` bake against
/// the file's own colour.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[test]
fn demo_sphere_agreement_catches_a_wrong_render() {
    let dir = out_dir("controls");
    let camera = ["--camera", "30,15"];
    let Some(right) = viewer(&demo_sphere(), &dir.join("viewer.png"), &camera) else {
        return;
    };
    let blue = dir.join("blue.glb");
    let o = Command::new(furbake_bin())
        .args(["bake", "--fur-colour", "#3060ff", "--quiet", "-o"])
        .arg(&blue)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (case, glb, set, must_fail) in [
        ("half density", demo_sphere(), "density=0.5", "RMSE"),
        ("the skin unchanged", demo_sphere(), "density=0", "IoU"),
        ("another fur colour", blue, "density=1", "ΔE"),
    ] {
        let png = dir.join(format!("{}.png", case.replace(' ', "_")));
        let wrong = bevy(&glb, &png, &[&camera[..], &["--set", set]].concat()).unwrap();
        let a = Agreement::of(&wrong, &right);
        let failures = a.failures();
        eprintln!(
            "control {case}: {failures:?} ({a:?}, ΔE {:.2})",
            a.mean_colour_delta_e()
        );
        assert!(
            failures.iter().any(|f| f.contains(must_fail)),
            "control {case}: a wrong render passes the {must_fail} limit: {failures:?} ({a:?})"
        );
    }
}

/// The first fur primitive's length in its mesh's units (extras.furbake.primitives[0].length).
fn fur_length(glb: &Path) -> f64 {
    let doc = glb_json(glb);
    doc["meshes"][0]["extras"]["furbake"]["primitives"][0]["length"]
        .as_f64()
        .expect("extras.furbake.primitives[0].length")
}

fn glb_json(glb: &Path) -> serde_json::Value {
    let bytes = std::fs::read(glb).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).unwrap()
}

#[test]
fn gravity_moves_the_fur_down() {
    let glb = demo_sphere();
    let g = format!("gravity_force={}", 1.5 * fur_length(&glb));
    let camera = ["--camera", "0,0"];
    let dir = out_dir("gravity");
    let Some(still) = bevy(
        &glb,
        &dir.join("bevy_g0.png"),
        &[&camera[..], &["--set", "gravity_force=0"]].concat(),
    ) else {
        return;
    };
    let heavy = bevy(
        &glb,
        &dir.join("bevy_g.png"),
        &[&camera[..], &["--set", &g]].concat(),
    )
    .unwrap();
    let w = still.width() as usize;
    let (m0, m1) = (mask(&still), mask(&heavy));
    let (c0, c1) = (centroid_row(&m0, w), centroid_row(&m1, w));
    // The viewer with the same two settings: how far its fur's mass moves.
    let v_still = viewer(
        &glb,
        &dir.join("viewer_g0.png"),
        &[&camera[..], &["--set", "gravity_force=0"]].concat(),
    )
    .unwrap();
    let v = viewer(
        &glb,
        &dir.join("viewer_g.png"),
        &[&camera[..], &["--set", &g]].concat(),
    )
    .unwrap();
    let viewer_shift = centroid_row(&mask(&v), w) - centroid_row(&mask(&v_still), w);
    eprintln!(
        "gravity: centroid row moves {:.2} px in Bevy, {viewer_shift:.2} px in the viewer",
        c1 - c0
    );
    // Rows grow downwards: the fur's mass moves down (the sphere's fur is ~6 px long), and as
    // far as in the viewer, within a third.
    assert!(
        c1 > c0 + 0.2,
        "gravity did not move the fur down: centroid row {c0:.2} -> {c1:.2}"
    );
    assert!(
        ((c1 - c0) - viewer_shift).abs() <= viewer_shift / 3.0,
        "gravity moved the fur {:.2} px in Bevy, {viewer_shift:.2} px in the viewer",
        c1 - c0
    );
    // The top of the silhouette recedes, the bottom extends.
    let rows = |m: &[bool]| {
        let r: Vec<usize> = m
            .iter()
            .enumerate()
            .filter(|(_, x)| **x)
            .map(|(i, _)| i / w)
            .collect();
        (*r.iter().min().unwrap(), *r.iter().max().unwrap())
    };
    let ((top0, bottom0), (top1, bottom1)) = (rows(&m0), rows(&m1));
    assert!(
        top1 >= top0 && bottom1 >= bottom0,
        "top {top0} -> {top1}, bottom {bottom0} -> {bottom1}"
    );
    assert!(top1 > top0 || bottom1 > bottom0, "silhouette unchanged");
    // And the viewer's picture with the same gravity agrees with this one.
    Agreement::of(&heavy, &v).assert_agrees("gravity");
}

/// A shared asset (../shared/assets/NAME) baked with furbake and `args`, once per test run
/// (into target/test-renders/OUT), or None (skip) without the asset.
fn baked_shared(name: &str, out: &str, args: &[&str]) -> Option<PathBuf> {
    let input = repo_root().join("../shared/assets").join(name);
    if !input.is_file() {
        assert!(
            !required("FURBAKE_REQUIRE_ASSETS"),
            "FURBAKE_REQUIRE_ASSETS=1 but {} is missing",
            input.display()
        );
        eprintln!("SKIPPED a test: no {}", input.display());
        return None;
    }
    static BAKED: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    let mut baked = BAKED.lock().unwrap();
    let out = out_dir("baked").join(out);
    if !baked.contains(&out.display().to_string()) {
        let o = Command::new(furbake_bin())
            .arg("bake")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .args(args)
            .arg("--quiet")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "baking {name} failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        baked.push(out.display().to_string());
    }
    Some(out)
}

/// The shared Fox, with fur 2 % of its size.
fn baked_fox() -> Option<PathBuf> {
    baked_shared("Fox.glb", "fox_fur.glb", &["--length-rel", "0.02"])
}

/// The shared alien (6 meshes, 18 primitives, 5 materials), baked with no flags.
fn baked_alien() -> Option<PathBuf> {
    baked_shared("alien.glb", "alien_fur.glb", &[])
}

#[test]
fn alien_furs_take_their_materials_colours_as_in_the_viewer() {
    let Some(alien) = baked_alien() else { return };
    let Some((.., a)) = compare("alien", &alien, &["--camera", "30,15"]) else {
        return;
    };
    a.assert_agrees("alien");
}

/// The demo sphere baked with `--fur-colour`: the fur takes that colour, not the material's.
#[test]
fn fur_colour_override_changes_the_fur_colour() {
    let dir = out_dir("fur_colour");
    let blue = dir.join("blue.glb");
    let o = Command::new(furbake_bin())
        .args(["bake", "-o"])
        .arg(&blue)
        .args(["--fur-colour", "#3060ff", "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let Some(b) = bevy(&blue, &dir.join("bevy.png"), &["--camera", "30,15"]) else {
        return;
    };
    let v = viewer(&blue, &dir.join("viewer.png"), &["--camera", "30,15"]).unwrap();
    let a = Agreement::of(&b, &v);
    let [r, _, bl] = a.bevy_mean;
    assert!(
        bl > r + 20.0,
        "the fur is not blue: mean colour {:?}",
        a.bevy_mean
    );
    a.assert_agrees("fur colour override");
}

#[test]
fn fox_walk_matches_the_viewer_and_its_fur_follows_the_legs() {
    let Some(fox) = baked_fox() else { return };
    // From the side, where the legs swing across the picture.
    let at = |t: &str| ["--camera", "90,5", "--animation", "Walk", "--time", t].map(String::from);
    let args = |t: &str| at(t).to_vec();
    let mut renders = Vec::new();
    for t in ["0.0", "0.35"] {
        let a = args(t);
        let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
        let Some((b, v, agreement)) = compare(&format!("fox_walk_{t}"), &fox, &a) else {
            return;
        };
        agreement.assert_agrees(&format!("fox Walk at {t} s"));
        renders.push((mask(&b), mask(&v)));
    }
    // The legs moved between the two times (the viewer's own pictures differ), and Bevy's fur
    // moved with them: at each time it matches the viewer at that time better than the other
    // time's pose does.
    let (b0, v0) = &renders[0];
    let (b1, v1) = &renders[1];
    let moved = iou(v0, v1);
    assert!(
        moved < 0.97,
        "the Walk poses barely differ (IoU {moved:.3}): pick other times"
    );
    let same_time = iou(b1, v1);
    let other_time = iou(b0, v1);
    assert!(
        same_time > other_time + 0.5 * (1.0 - moved),
        "the fur does not follow the legs: IoU with the viewer at 0.35 s {same_time:.3}, \
         with the 0 s pose {other_time:.3}"
    );
    assert!(
        iou(b0, v0) > iou(b1, v0),
        "at 0 s the pose matches the viewer's 0 s pose best"
    );
}

/// The fur primitive's index count in the file (glTF accessor of meshes[*].primitives[fur]).
fn fur_index_counts(glb: &Path) -> Vec<u64> {
    let doc = glb_json(glb);
    let mut counts = Vec::new();
    for mesh in doc["meshes"].as_array().unwrap() {
        let Some(records) = mesh["extras"]["furbake"]["primitives"].as_array() else {
            continue;
        };
        for record in records {
            let fur = record["fur"].as_u64().unwrap() as usize;
            let acc = mesh["primitives"][fur]["indices"].as_u64().unwrap();
            counts.push(doc["accessors"][acc as usize]["count"].as_u64().unwrap());
        }
    }
    counts
}

fn assert_one_draw_per_fur_primitive(case: &str, glb: &Path, extra: &[&str]) {
    let dir = out_dir(case);
    let report = dir.join("report.json");
    let _ = std::fs::remove_file(&report);
    let args = [extra, &["--report", report.to_str().unwrap()]].concat();
    if bevy(glb, &dir.join("bevy.png"), &args).is_none() {
        return;
    }
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let prims = r["fur_primitives"].as_array().unwrap();
    let expected = fur_index_counts(glb);
    assert_eq!(
        prims.len(),
        expected.len(),
        "{case}: one fur entity per fur primitive: {r}"
    );
    for p in prims {
        assert_eq!(p["draw_calls"], 1, "{case}: {p}");
        assert_eq!(p["instances"], 1, "{case}: {p}");
        let n = p["indices"].as_u64().unwrap();
        assert!(
            expected.contains(&n),
            "{case}: the draw covers {n} indices, the file's fur has {expected:?}"
        );
    }
}

#[test]
fn one_draw_call_per_fur_primitive() {
    assert_one_draw_per_fur_primitive("draws_sphere", &demo_sphere(), &[]);
    if let Some(alien) = baked_alien() {
        assert_one_draw_per_fur_primitive("draws_alien", &alien, &[]);
    }
    if let Some(fox) = baked_fox() {
        assert_one_draw_per_fur_primitive(
            "draws_fox",
            &fox,
            &["--animation", "Walk", "--time", "0.2"],
        );
    }
}

#[test]
fn screenshot_refuses_bad_input_clearly() {
    let dir = out_dir("bad");
    let run = |args: &[&str]| {
        let o = Command::new(screenshot_bin()).args(args).output().unwrap();
        assert!(!o.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let png = dir.join("x.png");
    let png = png.to_str().unwrap();
    let e = run(&["/no/such.glb", png]);
    assert!(
        e.contains("/no/such.glb") && e.contains("no such file"),
        "{e}"
    );
    let glb = demo_sphere();
    let glb = glb.to_str().unwrap();
    let e = run(&[glb, png, "--set", "gravity=1"]);
    assert!(
        e.contains("unknown shader parameter `gravity`") && e.contains("gravity_force"),
        "{e}"
    );
    let e = run(&[glb, png, "--size", "0x10"]);
    assert!(e.contains("--size"), "{e}");
    let e = run(&[glb, png, "--convert-coordinates", "sideways"]);
    assert!(
        e.contains("--convert-coordinates") && e.contains("sideways"),
        "{e}"
    );
    let e = run(&[glb, &dir.join("x.jpg").to_string_lossy()]);
    assert!(e.contains(".png"), "{e}");
    assert!(!Path::new(png).exists(), "nothing written on bad input");
}

/// The core's generated scene (`demo::placements_scene`: mesh `shared` on two nodes, the
/// second mirrored; mesh `instanced` on one node with three `EXT_mesh_gpu_instancing`
/// instances), baked: Bevy shows each of the five spheres with its fur, as the viewer does
/// (crates/furbake-viewer/tests/placements.rs). Bevy's own loader ignores the extension and
/// would draw the instanced mesh once, at its node (the middle of the lower row).
#[test]
fn every_node_and_instance_is_drawn_with_its_fur() {
    use furbake_core::demo::{placements_scene, PLACED_CENTRES, PLACED_RADIUS};
    let dir = out_dir("placements");
    let input = dir.join("placements.glb");
    std::fs::write(&input, placements_scene()).unwrap();
    let glb = dir.join("placements_fur.glb");
    let o = Command::new(furbake_bin())
        .arg("bake")
        .arg(&input)
        .arg("-o")
        .arg(&glb)
        .args(["--length-rel", "0.05", "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // From +Z at a fixed distance, aimed at the scene's centre (the origin: the spheres lie
    // symmetric about it), no gravity: each sphere's fur rings it evenly.
    let distance = 8.0f32;
    let args = [
        "--camera",
        &format!("0,0,{distance}"),
        "--set",
        "gravity_force=0",
    ];
    let report = dir.join("report.json");
    let _ = std::fs::remove_file(&report);
    let with_report = [&args[..], &["--report", report.to_str().unwrap()]].concat();
    let Some(b) = bevy(&glb, &dir.join("bevy.png"), &with_report) else {
        return;
    };
    let v = viewer(&glb, &dir.join("viewer.png"), &args).unwrap();
    let (w, h) = (b.width() as f32, b.height() as f32);
    // The preview's camera (the viewer's convention): world point to pixel.
    let fov = furbake_bevy::preview::Orbit::framing(Default::default(), 1.0)
        .fov_y_deg
        .to_radians();
    let focal = h * 0.5 / (fov * 0.5).tan();
    let px_per_unit = focal / distance;
    let to_px = |c: [f32; 3]| {
        let s = focal / (distance - c[2]);
        (w * 0.5 + c[0] * s, h * 0.5 - c[1] * s)
    };
    let fur_length = fur_length(&glb) as f32;
    // Per sphere: the share of object pixels inside half its radius (its skin), and within
    // the ring from 1.1 radii to the fur's mid-length (only fur reaches there).
    let shares = |img: &RgbaImage| -> Vec<(f64, f64)> {
        let m = mask(img);
        PLACED_CENTRES
            .iter()
            .map(|&c| {
                let (cx, cy) = to_px(c);
                let (mut core, mut core_in, mut ring, mut ring_in) = (0, 0, 0, 0);
                for (i, &inside) in m.iter().enumerate() {
                    let (x, y) = ((i % w as usize) as f32 + 0.5, (i / w as usize) as f32 + 0.5);
                    let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt() / px_per_unit;
                    if d < 0.5 * PLACED_RADIUS {
                        core += 1;
                        core_in += inside as usize;
                    } else if d > 1.1 * PLACED_RADIUS && d < PLACED_RADIUS + 0.5 * fur_length {
                        ring += 1;
                        ring_in += inside as usize;
                    }
                }
                assert!(core > 20 && ring > 20, "{c:?}: too few pixels to judge");
                (core_in as f64 / core as f64, ring_in as f64 / ring as f64)
            })
            .collect()
    };
    let (bs, vs) = (shares(&b), shares(&v));
    eprintln!(
        "(skin, fur ring) coverage at each placement: Bevy {bs:.2?}, viewer {vs:.2?} \
         (fur length {fur_length:.3}, {px_per_unit:.1} px per unit)"
    );
    for ((c, (skin, fur)), (_, v_fur)) in PLACED_CENTRES.iter().zip(&bs).zip(&vs) {
        assert!(
            *skin > 0.95,
            "{c:?}: no sphere drawn: skin coverage {skin:.2}"
        );
        assert!(
            *fur > 0.15 && *fur > 0.5 * v_fur,
            "{c:?}: no fur drawn: {fur:.2} of the ring covered (the viewer: {v_fur:.2})"
        );
    }
    // And one fur entity per placement (two nodes of `shared`, three instances).
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let furs = r["fur_primitives"].as_array().unwrap();
    assert_eq!(furs.len(), PLACED_CENTRES.len(), "{r}");
    let silhouettes = iou(&mask(&b), &mask(&v));
    eprintln!("placements: silhouette IoU with the viewer {silhouettes:.3}");
    assert!(
        silhouettes >= 0.9,
        "silhouettes differ from the viewer's: IoU {silhouettes:.3}"
    );
}

/// A white-material sphere coloured by `COLOR_0` (green above the equator, blue below), as a
/// GLB: its fur carries the colour as `COLOR_1` (FORMAT.md), which the fur shader multiplies
/// into the fur colour as the viewer's does.
fn vertex_coloured_sphere() -> Vec<u8> {
    let ball = furbake_core::demo::sphere(1.0, 48, 24);
    let colours: Vec<[f32; 3]> = ball
        .positions
        .iter()
        .map(|p| {
            if p.y >= 0.0 {
                [0.1, 0.6, 0.1]
            } else {
                [0.1, 0.2, 0.7]
            }
        })
        .collect();
    furbake_core::demo::vertex_coloured_glb(&ball, &colours)
}

#[test]
fn a_vertex_coloured_skin_grows_fur_of_its_colours_as_in_the_viewer() {
    let dir = out_dir("vertex_colour");
    let input = dir.join("sphere.glb");
    std::fs::write(&input, vertex_coloured_sphere()).unwrap();
    let glb = dir.join("sphere_fur.glb");
    let o = Command::new(furbake_bin())
        .arg("bake")
        .arg(&input)
        .arg("-o")
        .arg(&glb)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let Some((b, _, a)) = compare("vertex_colour", &glb, &["--camera", "30,0"]) else {
        return;
    };
    // Above the middle row the fur is green, below it blue (white fur, which a shader that
    // ignores COLOR_1 draws on a white material, is neither).
    let m = mask(&b);
    let w = b.width() as usize;
    let half = |top: bool| {
        let rows: Vec<bool> = m
            .iter()
            .enumerate()
            .map(|(i, &x)| x && ((i / w) < b.height() as usize / 2) == top)
            .collect();
        mean_colour(&b, &rows)
    };
    let (above, below) = (half(true), half(false));
    eprintln!("vertex colours: mean above {above:.0?}, below {below:.0?}");
    assert!(
        above[1] > above[0] + 20.0 && above[1] > above[2] + 20.0,
        "the upper fur is not green: {above:.0?}"
    );
    assert!(
        below[2] > below[0] + 20.0 && below[2] > below[1] + 10.0,
        "the lower fur is not blue: {below:.0?}"
    );
    a.assert_agrees("vertex colours");
}

/// RGB RMSE (0..1) over every pixel of two pictures of one size.
fn image_rmse(a: &RgbaImage, b: &RgbaImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: f64 = a
        .pixels()
        .zip(b.pixels())
        .flat_map(|(p, q)| (0..3).map(move |c| ((p[c] as f64 - q[c] as f64) / 255.0).powi(2)))
        .sum();
    (sum / (a.width() * a.height() * 3) as f64).sqrt()
}

/// The demo sphere baked (8 shells) with `args`, in the case's folder.
fn baked_demo(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    baked_demo_at(dir, name, &[&["--shells", "8"], args].concat())
}

/// `furbake bake ARGS` of the demo sphere into `dir/name`, at the shell count ARGS give (the
/// default 32 without one).
fn baked_demo_at(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let o = Command::new(furbake_bin())
        .args(["bake", "--quiet", "-o"])
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// `--compress` files (EXT_meshopt_compression, required; Bevy's glTF crate refuses them)
/// load through the plugin's loader (`src/loader.rs`) and draw as the plain bake does: alone
/// (lossless) like the plain bake, with `--quantize` like the `--quantize` bake. The control,
/// another noise seed, must differ by more than either.
#[test]
fn compressed_files_draw_like_the_plain_bake() {
    let dir = out_dir("compressed");
    let shot = |glb: &Path, name: &str| bevy(glb, &dir.join(name), &["--camera", "30,15"]);
    let plain = baked_demo(&dir, "plain.glb", &[]);
    let Some(plain_png) = shot(&plain, "plain.png") else {
        return;
    };
    let compressed = shot(&baked_demo(&dir, "c.glb", &["--compress"]), "c.png").unwrap();
    let quantized = shot(&baked_demo(&dir, "q.glb", &["--quantize"]), "q.png").unwrap();
    let both = baked_demo(&dir, "qc.glb", &["--quantize", "--compress"]);
    let both = shot(&both, "qc.png").unwrap();
    let control = shot(&baked_demo(&dir, "seed.glb", &["--seed", "7"]), "seed.png").unwrap();
    let (c, q, qc, other) = (
        image_rmse(&plain_png, &compressed),
        image_rmse(&plain_png, &quantized),
        image_rmse(&quantized, &both),
        image_rmse(&plain_png, &control),
    );
    eprintln!("RMSE: compressed {c:.4}, quantized {q:.4}, quantized+compressed {qc:.4}, control {other:.4}");
    let fur = mask(&plain_png).iter().filter(|&&m| m).count();
    assert!(fur > 1000, "the sphere covers only {fur} pixels");
    assert!(
        c <= 0.005,
        "--compress draws unlike the plain bake: RMSE {c:.4}"
    );
    assert!(
        qc <= 0.015,
        "--quantize --compress draws unlike --quantize: RMSE {qc:.4}"
    );
    assert!(
        q <= 0.02,
        "--quantize draws unlike the plain bake: RMSE {q:.4}"
    );
    assert!(
        other > 2.0 * c.max(qc).max(q) && other > 0.01,
        "the control (another seed) differs too little to tell: RMSE {other:.4}"
    );
}

/// The drawn index count of each fur entity, from the screenshot example's `--report`.
fn drawn_indices(case: &str, glb: &Path, extra: &[&str]) -> Option<Vec<u64>> {
    let dir = out_dir(case);
    let report = dir.join("report.json");
    let _ = std::fs::remove_file(&report);
    let args = [extra, &["--report", report.to_str().unwrap()]].concat();
    bevy(glb, &dir.join("bevy.png"), &args)?;
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    Some(
        r["fur_primitives"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["indices"].as_u64().unwrap())
            .collect(),
    )
}

/// A sphere baked with `--lods` draws the level of detail the technique's rule
/// (`furbake_technique::lod`, the viewer's) picks for its size on screen: level 0 framed as
/// the viewer frames it, and the coarsest level (its own, shorter index list) from a camera
/// at which the sphere is half the coarsest level's threshold high. The expected levels come
/// from the rule on the file's own numbers; that they differ is part of the test.
#[test]
fn levels_of_detail_switch_with_the_on_screen_size() {
    use furbake_technique::{lod, scene};
    let glb = out_dir("baked").join("sphere_lods.glb");
    let o = Command::new(furbake_bin())
        .args(["bake", "--lods", "--quiet", "-o"])
        .arg(&glb)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc = glb_json(&glb);
    let mesh = &doc["meshes"][0];
    let record = &mesh["extras"]["furbake"]["primitives"][0];
    let fur = &mesh["primitives"][record["fur"].as_u64().unwrap() as usize];
    let position = &doc["accessors"][fur["attributes"]["POSITION"].as_u64().unwrap() as usize];
    let corner = |k: &str| -> Vec<f64> {
        position[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (lo, hi) = (corner("min"), corner("max"));
    let radius = (0..3).map(|i| (hi[i] - lo[i]).powi(2)).sum::<f64>().sqrt() as f32 * 0.5;
    let length = record["length"].as_f64().unwrap() as f32;
    let lods = record["lods"].as_array().unwrap();
    assert!(lods.len() >= 3, "--lods gives several levels: {record}");
    let shells: Vec<u32> = lods
        .iter()
        .map(|l| l["shells"].as_u64().unwrap() as u32)
        .collect();
    let counts: Vec<u64> = lods
        .iter()
        .map(|l| {
            doc["accessors"][l["accessor"].as_u64().unwrap() as usize]["count"]
                .as_u64()
                .unwrap()
        })
        .collect();
    let thresholds = lod::thresholds_px(shells.iter().copied(), radius, length);
    let height = 768; // the screenshot example's default size is 1024 x 768
    let framed = scene::CAMERA_DISTANCE_RADII * radius;
    let far_px = thresholds.last().unwrap() * 0.5;
    let far = lod::distance_for_sphere_px(scene::CAMERA_FOV_Y_DEG, radius, height, far_px);
    let expect = |distance: f32| {
        let px = lod::sphere_px(distance, radius, scene::CAMERA_FOV_Y_DEG, height);
        lod::select_level(&thresholds, px, None)
    };
    let (near_level, far_level) = (expect(framed), expect(far));
    assert_eq!(
        (near_level, far_level),
        (0, lods.len() - 1),
        "{thresholds:?}"
    );
    let at = |case: &str, d: f32| drawn_indices(case, &glb, &["--camera", &format!("30,15,{d}")]);
    let Some(near_drawn) = at("lod_near", framed) else {
        return;
    };
    let far_drawn = at("lod_far", far).unwrap();
    assert_eq!(
        near_drawn,
        vec![counts[near_level]],
        "framed: level {near_level}"
    );
    assert_eq!(
        far_drawn,
        vec![counts[far_level]],
        "{far:.1} away ({far_px:.1} px): level {far_level} of {counts:?}"
    );
    assert!(counts[far_level] < counts[0] / 4);
}

/// Pixels whose RGB differs by more than 6 (summed over the channels).
fn differing(a: &RgbaImage, b: &RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| {
            (0..3)
                .map(|c| (p[c] as i32 - q[c] as i32).abs())
                .sum::<i32>()
                > 6
        })
        .count()
}

#[test]
fn wind_sways_with_time_as_the_reference_and_growth_zero_hides_the_fur() {
    // The committed demo sphere predates the wind and growth rows: it reads their defaults.
    let glb = demo_sphere();
    let strength = 1.5 * fur_length(&glb);
    // A steady wind blowing down (no gusts: phase 0) is gravity's offset with
    // g = strength * wind_gust(0), by the CPU reference.
    let g = strength * furbake_technique::reference::wind_gust(0.0) as f64;
    let dir = out_dir("wind");
    let calm = ["--camera", "0,0", "--set", "gravity_force=0"];
    let s = format!("wind_strength={strength}");
    let steady = [
        &calm[..],
        &[
            "--set",
            "wind_direction=0,-1,0",
            "--set",
            &s,
            "--set",
            "wind_gust_hz=0",
        ],
    ]
    .concat();
    let gusty = [
        &calm[..],
        &[
            "--set",
            "wind_direction=1,0,0",
            "--set",
            &s,
            "--set",
            "wind_gust_hz=0.5",
        ],
        &["--set", "wind_turbulence_scale=0.5"],
    ]
    .concat();
    let shot = |name: &str, args: &[&str], time: &str| {
        bevy(
            &glb,
            &dir.join(format!("{name}.png")),
            &[args, &["--time", time]].concat(),
        )
    };
    let Some(still) = shot("calm", &calm, "0") else {
        return;
    };
    let still_later = shot("calm_later", &calm, "1.4").unwrap();
    let blown = shot("steady", &steady, "1.7").unwrap();
    let gravity = format!("gravity_force={g}");
    let equivalent = shot("gravity", &["--camera", "0,0", "--set", &gravity], "0").unwrap();
    let gust_0 = shot("gust_0", &gusty, "0").unwrap();
    // 1.4 s: the gust factor 0.816 at 0 s falls to 0.419 (the viewer's picture test).
    let gust_later = shot("gust_later", &gusty, "1.4").unwrap();
    let bare = shot(
        "grown_0",
        &[&calm[..], &["--set", "growth=0"]].concat(),
        "0",
    )
    .unwrap();
    let viewer_bare = viewer(
        &glb,
        &dir.join("viewer_grown_0.png"),
        &[&calm[..], &["--set", "growth=0"]].concat(),
    )
    .unwrap();
    let (moved, vs_reference, swayed) = (
        differing(&still, &blown),
        differing(&blown, &equivalent),
        differing(&gust_0, &gust_later),
    );
    eprintln!(
        "wind: {moved} px moved, {vs_reference} px off the reference's gravity, {swayed} px swayed"
    );
    // The wind moves the fur as far as the reference's gravity (up to pixels on an edge: under
    // 1 % of those it moves), and changes the picture with time only when it blows.
    assert!(moved > 20, "{moved}");
    assert!(vs_reference * 100 < moved, "{vs_reference} of {moved}");
    assert!(swayed > 10, "{swayed}");
    assert_eq!(
        differing(&still, &still_later),
        0,
        "calm fur is the same at every time"
    );
    // Growth 0: no fur at all, the silhouette of the viewer's bare skin (the skins' colours
    // are their own: Bevy's StandardMaterial, the viewer's root-shadowed skin).
    let count = |m: &[bool]| m.iter().filter(|x| **x).count();
    let bare_iou = iou(&mask(&bare), &mask(&viewer_bare));
    eprintln!("growth 0: IoU with the viewer's bare skin {bare_iou:.4}");
    assert!(count(&mask(&bare)) < count(&mask(&still)));
    assert!(bare_iou >= 0.99, "{bare_iou}");
}

/// The viewer's sphere (radius 1, from `furbake_core::demo`) as a GLB. `grow` is how far its
/// surface moves out, as a fraction of the radius: with `morph`, as a morph target (each
/// position's displacement `grow` × itself, so the normals stay) with the weights animation
/// `grow` (weight 0 at 0 s, 1 at 1 s, 0 at 2 s, linear); without, baked into the positions.
/// `furbake view` does not apply morph targets: the second is its picture of the first at
/// weight `grow / GROW`.
fn growing_sphere(grow: f32, morph: bool) -> Vec<u8> {
    use furbake_core::format::Attribute;
    let ball = furbake_core::demo::sphere(1.0, 48, 24);
    let n = ball.positions.len();
    let scale = if morph { 1.0 } else { 1.0 + grow };
    let positions: Vec<[f32; 3]> = ball
        .positions
        .iter()
        .map(|p| p.to_array().map(|c| c * scale))
        .collect();
    let normals: Vec<[f32; 3]> = ball
        .normals
        .as_ref()
        .unwrap()
        .iter()
        .map(|v| v.to_array())
        .collect();
    let uvs: Vec<[f32; 2]> = ball
        .uvs
        .as_ref()
        .unwrap()
        .iter()
        .map(|v| v.to_array())
        .collect();
    let displacement: Vec<[f32; 3]> = ball
        .positions
        .iter()
        .map(|p| p.to_array().map(|c| c * grow))
        .collect();
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push = |floats: Vec<f32>| {
        views.push(serde_json::json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": 4 * floats.len()}));
        bin.extend(floats.iter().flat_map(|f| f.to_le_bytes()));
        views.len() - 1
    };
    let flat3 = |v: &[[f32; 3]]| v.iter().flatten().copied().collect::<Vec<f32>>();
    let p = push(flat3(&positions));
    let nn = push(flat3(&normals));
    let t = push(uvs.iter().flatten().copied().collect());
    let d = push(flat3(&displacement));
    let times = push(vec![0.0, 1.0, 2.0]);
    let weights = push(vec![0.0, 1.0, 0.0]);
    let indices_view = views.len();
    views.push(serde_json::json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": 4 * ball.indices.len()}));
    bin.extend(ball.indices.iter().flat_map(|i| i.to_le_bytes()));
    let bound = |v: &[[f32; 3]], max: bool| {
        (0..3)
            .map(|c| {
                let it = v.iter().map(|p| p[c]);
                if max {
                    it.fold(f32::MIN, f32::max)
                } else {
                    it.fold(f32::MAX, f32::min)
                }
            })
            .collect::<Vec<f32>>()
    };
    let vec3 = |view: usize, v: &[[f32; 3]]| {
        serde_json::json!({"bufferView": view, "componentType": 5126, "count": n, "type": "VEC3",
                           "min": bound(v, false), "max": bound(v, true)})
    };
    let scalars = |view: usize, v: [f32; 3]| {
        let (lo, hi) = (
            v.iter().copied().fold(f32::MAX, f32::min),
            v.iter().copied().fold(f32::MIN, f32::max),
        );
        serde_json::json!({"bufferView": view, "componentType": 5126, "count": 3, "type": "SCALAR",
                           "min": [lo], "max": [hi]})
    };
    let accessors = serde_json::json!([
        vec3(p, &positions),
        {"bufferView": nn, "componentType": 5126, "count": n, "type": "VEC3"},
        {"bufferView": t, "componentType": 5126, "count": n, "type": "VEC2"},
        vec3(d, &displacement),
        scalars(times, [0.0, 1.0, 2.0]),
        scalars(weights, [0.0, 1.0, 0.0]),
        {"bufferView": indices_view, "componentType": 5125, "count": ball.indices.len(), "type": "SCALAR"},
    ]);
    let mut primitive = serde_json::json!({"attributes": {
        Attribute::Position.name(): 0, Attribute::Normal.name(): 1, Attribute::Texcoord0.name(): 2},
        "indices": 6, "material": 0});
    let mut mesh = serde_json::json!({"name": "ball", "primitives": []});
    let mut json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "furbake-bevy tests"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "ball", "mesh": 0}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.5, 0.3, 1.0]}}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    if morph {
        primitive["targets"] = serde_json::json!([{Attribute::Position.name(): 3}]);
        mesh["weights"] = serde_json::json!([0.0]);
        json["animations"] = serde_json::json!([{"name": "grow",
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
            "samplers": [{"input": 4, "output": 5, "interpolation": "LINEAR"}]}]);
    }
    mesh["primitives"] = serde_json::json!([primitive]);
    json["meshes"] = serde_json::json!([mesh]);
    furbake_core::format::glb_container(&serde_json::to_vec(&json).unwrap(), bin)
}

/// Bakes `glb` (bytes) as `name` in `dir`, with an absolute fur length (the same on the
/// morphing and the grown sphere).
fn baked_bytes(dir: &Path, name: &str, glb: &[u8]) -> PathBuf {
    let input = dir.join(format!("{name}.in.glb"));
    std::fs::write(&input, glb).unwrap();
    let out = dir.join(format!("{name}.glb"));
    let o = Command::new(furbake_bin())
        .arg("bake")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .args(["--length", "0.08", "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// A baked file with a morph target and a weights clip (the baker keeps both; the fur
/// carries the skin's target): the `screenshot` example plays the clip at `--time`, and the
/// skin and its fur take the morphed shape there. `furbake view` does not apply morph
/// targets, so its reference is the same sphere with the morph baked into its positions
/// (`growing_sphere`), from the same camera (an explicit distance: both frame the origin).
/// The controls, against the viewer's weight-1 picture: the weight-0 and weight-½ pictures
/// fail the silhouette limit; the morphed skin without its fur (what fur left on the
/// unmorphed skin, inside the morphed one, would show) fails the colour limits.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[test]
fn a_morph_weights_clip_moves_the_fur_with_the_skin() {
    const GROW: f32 = 0.3;
    let dir = out_dir("morph");
    let morphing = baked_bytes(&dir, "morphing", &growing_sphere(GROW, true));
    let camera = ["--camera", "30,15,5", "--set", "gravity_force=0"];
    let at = |t: &str, extra: &[&str]| {
        let png = dir.join(format!("bevy_{t}{}.png", extra.len()));
        let args = [&camera[..], &["--animation", "grow", "--time", t], extra].concat();
        bevy(&morphing, &png, &args)
    };
    let Some(half) = at("0.5", &[]) else {
        return;
    };
    let full = at("1", &[]).unwrap();
    let rest = at("0", &[]).unwrap();
    let bare = at("1", &["--set", "growth=0"]).unwrap();
    let reference = |weight: f32| {
        let glb = baked_bytes(
            &dir,
            &format!("grown_{weight}"),
            &growing_sphere(weight * GROW, false),
        );
        viewer(&glb, &dir.join(format!("viewer_{weight}.png")), &camera).unwrap()
    };
    let (v_half, v_full) = (reference(0.5), reference(1.0));
    Agreement::of(&half, &v_half).assert_agrees("morph weight 0.5 (0.5 s)");
    Agreement::of(&full, &v_full).assert_agrees("morph weight 1 (1 s)");
    for (case, wrong, must_fail) in [
        ("weight 0 (0 s)", &rest, "IoU"),
        ("weight 0.5 (0.5 s)", &half, "IoU"),
        ("weight 1 without its fur", &bare, "ΔE"),
    ] {
        let a = Agreement::of(wrong, &v_full);
        let failures = a.failures();
        eprintln!(
            "control {case} against the viewer's weight 1: {failures:?} ({a:?}, ΔE {:.2})",
            a.mean_colour_delta_e()
        );
        assert!(
            failures.iter().any(|f| f.contains(must_fail)),
            "control {case}: passes the {must_fail} limit against weight 1: {a:?}"
        );
    }
}

/// Bevy's glTF coordinate conversion (`GltfConvertCoordinates`, the `screenshot` example's
/// `--convert-coordinates`): `meshes` turns the mesh data (the skins', skinned bind poses
/// included, and the fur's positions, normals and `_FUR` directions by the plugin) and turns
/// each mesh entity back, so the picture is unchanged; `scene` and `both` turn the whole
/// scene half a turn about +Y, so the shared Fox (skinned, walking) looks from azimuth A as
/// the viewer's unconverted Fox from A + 180° with the sun turned as much. The fur stays on
/// the turned skin (silhouettes, colours) and droops down with the file's gravity (a world
/// direction; a half turn about +Y keeps it). The control: the unconverted Fox against that
/// turned view fails.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[test]
fn convert_coordinates_keeps_the_fur_on_the_turned_skin() {
    use furbake_bevy::preview::{SUN_AZIMUTH_DEG, SUN_ELEVATION_DEG};
    let Some(fox) = baked_fox() else { return };
    let dir = out_dir("convert_coordinates");
    let pose = ["--animation", "Walk", "--time", "0.35"];
    let shot = |mode: Option<&str>| {
        let name = mode.unwrap_or("none");
        let mut args = [&["--camera", "60,10"][..], &pose[..]].concat();
        if let Some(m) = mode {
            args.extend(["--convert-coordinates", m]);
        }
        bevy(&fox, &dir.join(format!("bevy_{name}.png")), &args)
    };
    let Some(plain) = shot(None) else {
        return;
    };
    let (meshes, scene, both) = (
        shot(Some("meshes")).unwrap(),
        shot(Some("scene")).unwrap(),
        shot(Some("both")).unwrap(),
    );
    let light = format!("{},{SUN_ELEVATION_DEG}", SUN_AZIMUTH_DEG + 180.0);
    let turned = viewer(
        &fox,
        &dir.join("viewer_turned.png"),
        &[&["--camera", "240,10", "--light", &light][..], &pose[..]].concat(),
    )
    .unwrap();
    let (same, scene_as_both, moved) = (
        image_rmse(&plain, &meshes),
        image_rmse(&scene, &both),
        image_rmse(&plain, &both),
    );
    eprintln!(
        "convert_coordinates RMSE: meshes vs none {same:.4}, scene vs both {scene_as_both:.4}, \
         both vs none {moved:.4}"
    );
    assert!(
        same <= 0.005,
        "rotate_meshes changed the picture: RMSE {same:.4}"
    );
    assert!(
        scene_as_both <= 0.005,
        "scene and both differ: RMSE {scene_as_both:.4}"
    );
    assert!(
        moved > 0.05,
        "the turned scene looks unturned: RMSE {moved:.4}"
    );
    Agreement::of(&both, &turned).assert_agrees("converted Fox against the viewer's turned view");
    let control = Agreement::of(&plain, &turned);
    let failures = control.failures();
    eprintln!("control unconverted against the turned view: {failures:?} ({control:?})");
    assert!(
        failures.iter().any(|f| f.contains("IoU")),
        "the unconverted Fox passes against the turned view: {control:?}"
    );
}

/// Groomed fur: combed sideways at bake time (`_FUR` and `POSITION`), then a steady wind down
/// and half the length at run time, agrees with the viewer. Controls: Bevy's picture of the
/// combed file calm and at full length, and of the uncombed file with the same run-time groom,
/// each fail the limits against the viewer's groomed picture.
#[test]
fn combed_windy_half_grown_fur_matches_the_viewer() {
    let dir = out_dir("groomed");
    let comb = [
        "--noise",
        "strands",
        "--comb",
        "1,0,0",
        "--comb-strength",
        "0.8",
    ];
    // At the default 32 shells (baked_demo's 8 would test the sub-slabs, not the groom).
    let combed = baked_demo_at(&dir, "combed.glb", &comb);
    let wind = format!("wind_strength={}", fur_length(&combed));
    let groom = [
        "--camera",
        "0,0",
        "--set",
        "wind_direction=0,-1,0",
        "--set",
        &wind,
        "--set",
        "wind_gust_hz=0",
        "--set",
        "growth=0.5",
    ];
    let Some((_, right, a)) = compare("groomed", &combed, &groom) else {
        return;
    };
    a.assert_agrees("combed, steady wind, growth 0.5");
    let upright = baked_demo_at(&dir, "upright.glb", &["--noise", "strands"]);
    for (case, glb, args) in [
        (
            "combed, calm, full length",
            &combed,
            &["--camera", "0,0"][..],
        ),
        ("uncombed, the same run-time groom", &upright, &groom[..]),
    ] {
        let png = dir.join(format!("{}.png", case.replace([' ', ','], "_")));
        let wrong = bevy(glb, &png, args).unwrap();
        let a = Agreement::of(&wrong, &right);
        let failures = a.failures();
        eprintln!("control {case}: {failures:?} ({a:?})");
        assert!(
            !failures.is_empty(),
            "control {case}: a wrong render passes the limits ({a:?})"
        );
    }
}

/// README "The look does not change with the shell count", in Bevy: the demo sphere at 16 and
/// 128 shells, both noise kinds, front view, its fur's coverage (the share of the object's
/// pixels where the fur changes the bare skin's picture, by more than 12 summed over RGB) and
/// its mean colour (relative distance) within 5 %, measured as `furbake_study::look` does for
/// the viewer and the three.js port (this workspace does not depend on the study). The
/// control, 16 shells authored as a 16-shell look, is outside.
#[test]
fn looks_the_same_at_16_shells_as_at_128() {
    let dir = out_dir("shell_count_look");
    let changed = |a: &image::Rgba<u8>, b: &image::Rgba<u8>| {
        (0..3)
            .map(|c| (a[c] as i32 - b[c] as i32).abs())
            .sum::<i32>()
            > 12
    };
    // The bare skin (growth 0) is the same picture for every file: drawn once.
    let mut skin: Option<RgbaImage> = None;
    for kind in ["classic", "strands"] {
        let mut renders = Vec::new();
        for (name, shells, reference) in [
            ("16", "16", "32"),
            ("128", "128", "32"),
            ("control", "16", "16"),
        ] {
            let glb = dir.join(format!("{kind}_{name}.glb"));
            let o = Command::new(furbake_bin())
                .args([
                    "bake",
                    "--noise",
                    kind,
                    "--shells",
                    shells,
                    "--reference-shells",
                    reference,
                ])
                .args(["--quiet", "-o"])
                .arg(&glb)
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let png = |what: &str| dir.join(format!("{kind}_{name}_{what}.png"));
            let Some(fur) = bevy(&glb, &png("fur"), &["--camera", "0,0"]) else {
                return;
            };
            if skin.is_none() {
                skin = bevy(
                    &glb,
                    &png("skin"),
                    &["--camera", "0,0", "--set", "growth=0"],
                );
            }
            renders.push(fur);
        }
        let skin = skin.as_ref().expect("the bare skin's picture");
        let object: Vec<bool> = mask(skin)
            .iter()
            .zip(mask(&renders[1]))
            .map(|(a, b)| *a || b)
            .collect();
        let look = |fur: &RgbaImage| {
            let covered = fur
                .pixels()
                .zip(skin.pixels())
                .zip(&object)
                .filter(|((f, s), &o)| o && changed(f, s))
                .count();
            let n = object.iter().filter(|&&o| o).count().max(1);
            (covered as f64 / n as f64, mean_colour(fur, &object))
        };
        let looks: Vec<(f64, [f64; 3])> = renders.iter().map(look).collect();
        let against = |i: usize| {
            let ((c, m), (c0, m0)) = (looks[i], looks[1]);
            let d = (0..3).map(|k| (m[k] - m0[k]).powi(2)).sum::<f64>().sqrt();
            let n = m0.iter().map(|v| v * v).sum::<f64>().sqrt();
            ((c - c0) / c0, d / n)
        };
        let ((dc, dm), (cc, cm)) = (against(0), against(2));
        eprintln!(
            "{kind}, 16 shells against 128: coverage {:+.1} %, mean colour {:.1} % off; control {:+.1} %, {:.1} %",
            100.0 * dc, 100.0 * dm, 100.0 * cc, 100.0 * cm
        );
        assert!(looks[1].0 > 0.2, "{kind}: the fur covers the sphere");
        assert!(
            dc.abs() <= 0.05 && dm <= 0.05,
            "{kind}: the look changes with the shell count"
        );
        assert!(
            cc.abs() > 0.05 || cm > 0.05,
            "{kind}: the control passes: the measure cannot fail"
        );
    }
}
