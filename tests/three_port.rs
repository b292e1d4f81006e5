//! The three.js port (`engines/three/furbake.js`, shown by `engines/three/viewer.html`) in headless
//! Chromium (Debian's, WebGL 2 on SwiftShader), against furbake's own viewer (`furbake view
//! --screenshot`, wgpu on lavapipe) at the same camera, size and parameters.
//!
//! - **Agreement** ([`agreement`]): luminance (Rec. 709 luma of the sRGB bytes, in [0, 1]) RMSE
//!   over the object's box (the union of both images' non-background pixels, 4 px margin),
//!   per pixel and over 4 × 4 blocks (the block figure ignores where exactly a strand's pixels
//!   fall, which two rasterisers never agree on). Both must stay under [`MAX_PIXEL_RMSE`] /
//!   [`MAX_BLOCK_RMSE`]; a control (the port with a different parameter) must exceed them, so
//!   the comparison can fail.
//! - **Gravity** moves the fur down and **motion** makes it lag opposite the motion: the centroid
//!   of the fringe (pixels the fur covers outside the skin-only render's silhouette) moves.
//! - **The Fox's Walk** changes the picture, the fur follows the legs (the fringe stays within
//!   the fur's reach of the posed skin, and the walking frame agrees with `furbake view
//!   --animation Walk` at the same time).
//! - **Each part's own colour** (FORMAT.md v2 "Colour"): the Fox's fur follows its texture
//!   (per-block whiteness of the fur alone correlates with the skin's under it; a one-colour
//!   bake is the control); each of the shared alien's materials gives its parts' fur its hue
//!   (mean hue of that fur alone against the material's; a `base_colour` override is the
//!   control), and the alien's picture and mean colour are `furbake view`'s, also under strong
//!   gravity (scene units: its parts' nodes are scaled). A generated textured, multi-material,
//!   morphing scene (`tests/common/scene.rs`): each part's fur in its material's colour, the fur
//!   following the morph target, the quantised bake drawing as the float one.
//! - **`--compress`** (EXT_meshopt_compression, vertices numbered by vertex): the sphere draws as
//!   its plain bake, at level 0 and at a coarse level of detail.
//! - **One draw call per fur primitive** (`renderer.info.render.calls`, with and without the
//!   fur; the alien: 18 skins + 18 fur primitives), and **no console message** at all (WebGL
//!   errors and warnings, shader logs, page errors) and `gl.getError() == NO_ERROR` after
//!   every frame.
//!
//! Needs node, Chromium, `npm ci` in engines/three and tests/three (`bash tests/three/setup.sh`).
//! Without them each test prints why and passes, unless `FURBAKE_REQUIRE_STOCK=1` (CI), where it
//! fails. The Fox and alien tests need `../shared/assets/Fox.glb` and `alien.glb` (required by
//! `FURBAKE_REQUIRE_ASSETS=1`).
//! `FURBAKE_THREE_OUT=DIR` keeps every picture (DIR/<case>/...). Run:
//! `FURBAKE_REQUIRE_STOCK=1 cargo test --test three_port -- --nocapture`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

use common::colour::{
    assert_fur_colour, hue_distance, hue_saturation, linear_to_srgb8, material_factors,
    MAX_HUE_ERROR,
};
use common::{
    fur_extras as extras, furbake_ok, groom_settings, render_with, repo_root, shared, Browser,
    COMBED_SIDEWAYS,
};
use furbake_study::look;

/// One Chromium at a time: SwiftShader is CPU-bound and CI has 2 cores.
static CHROMIUM: Mutex<()> = Mutex::new(());

/// Per-pixel luminance RMSE over the object's box the port may differ from `furbake view` by.
/// Strands are about a pixel wide at these sizes since the fur has UVs of its own (one strand
/// width in mesh units), so SwiftShader's and lavapipe's rasterisation differ pixel by pixel:
/// measured 0.035–0.052; the block RMSE below is the tighter check, and the density control
/// stays at 0.19 / 0.16.
const MAX_PIXEL_RMSE: f64 = 0.06;
/// The same over 4 × 4 blocks.
const MAX_BLOCK_RMSE: f64 = 0.025;
/// A pixel is the object's when a channel differs from the clear colour by more than this.
const BACKGROUND_TOLERANCE: i32 = 6;

const SIZE: (u32, u32) = (512, 384);

// ---- tools -------------------------------------------------------------------------------

/// What the port's tests run on: node and Chromium.
type Tools = Browser;

fn tools() -> Option<Tools> {
    const WHAT: &str = "three.js port";
    const SETUP: &str = "tests/three/setup.sh";
    let browser = common::browser(WHAT, SETUP)?;
    let root = repo_root();
    for (what, p) in [
        (
            "three.js",
            "engines/three/node_modules/three/build/three.module.js",
        ),
        (
            "lil-gui",
            "engines/three/node_modules/lil-gui/dist/lil-gui.esm.js",
        ),
        (
            "puppeteer-core",
            "tests/three/node_modules/puppeteer-core/package.json",
        ),
    ] {
        if !root.join(p).is_file() {
            let why = format!("{what} is not installed ({p})");
            return common::browser_unavailable(WHAT, &why, SETUP);
        }
    }
    Some(browser)
}

// ---- running the port --------------------------------------------------------------------

/// One picture of the port: viewer.html's query and a script run in the page before the frame
/// (`v` is `window.furbakeViewer`).
#[derive(Clone)]
struct Shot {
    name: String,
    query: Vec<(&'static str, String)>,
    script: String,
    /// The page's size in CSS px (puppeteer's default: 800 × 600).
    viewport: Option<(u32, u32)>,
}

fn shot(name: &str, query: &[(&'static str, &str)], script: &str) -> Shot {
    Shot {
        name: name.to_string(),
        query: query.iter().map(|(k, v)| (*k, v.to_string())).collect(),
        script: script.to_string(),
        viewport: None,
    }
}

struct Port {
    dir: PathBuf,
    result: serde_json::Value,
}

impl Port {
    fn image(&self, name: &str) -> image::RgbaImage {
        image::open(self.dir.join(format!("{name}.png")))
            .unwrap_or_else(|e| panic!("{name}.png: {e}"))
            .to_rgba8()
    }
    fn shot(&self, name: &str) -> &serde_json::Value {
        &self.result["shots"][name]
    }
    fn calls(&self, name: &str) -> u64 {
        self.shot(name)["frame"]["calls"]
            .as_u64()
            .expect("draw calls")
    }
}

fn run_port(tools: &Tools, model: &Path, shots: &[Shot], dir: &Path) -> Port {
    run_port_allowing(tools, model, shots, dir, |_| false)
}

/// [`run_port`], letting through the console lines `allowed` accepts.
fn run_port_allowing(
    tools: &Tools,
    model: &Path,
    shots: &[Shot],
    dir: &Path,
    allowed: impl Fn(&serde_json::Value) -> bool,
) -> Port {
    let plan = serde_json::json!({
        "shots": shots.iter().map(|s| {
            let mut q = serde_json::Map::new();
            for (k, v) in &s.query {
                let e = q.entry(k.to_string()).or_insert_with(|| serde_json::json!([]));
                e.as_array_mut().unwrap().push(serde_json::json!(v));
            }
            let viewport = s.viewport.map(|(width, height)| serde_json::json!({ "width": width, "height": height }));
            serde_json::json!({ "name": s.name, "model": model, "query": q, "script": s.script, "viewport": viewport })
        }).collect::<Vec<_>>()
    });
    let plan_path = dir.join("plan.json");
    std::fs::write(&plan_path, serde_json::to_string_pretty(&plan).unwrap()).unwrap();
    let _one = CHROMIUM.lock().unwrap_or_else(|e| e.into_inner());
    let out = Command::new(&tools.node)
        .arg(repo_root().join("tests/three/run.mjs"))
        .arg(&plan_path)
        .arg("--out")
        .arg(dir)
        .arg("--chromium")
        .arg(&tools.chromium)
        .output()
        .expect("run node");
    assert!(
        out.status.success(),
        "tests/three/run.mjs failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let result: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("result.json")).unwrap()).unwrap();
    let port = Port {
        dir: dir.to_path_buf(),
        result,
    };
    // No WebGL error or warning, no shader log, no page error, in any shot.
    for s in shots {
        let r = port.shot(&s.name);
        assert_eq!(r["glError"], 0, "{}: gl.getError() after the frame", s.name);
        let console: Vec<_> = r["console"]
            .as_array()
            .expect("console list")
            .iter()
            .filter(|l| !allowed(l))
            .collect();
        assert!(
            console.is_empty(),
            "{}: the console is not clean: {console:#?}",
            s.name
        );
    }
    port
}

/// A test's working folder; its pictures are copied to `FURBAKE_THREE_OUT` when it ends,
/// passed or failed.
struct Case {
    name: &'static str,
    tmp: tempfile::TempDir,
}

impl Case {
    fn dir(&self) -> &Path {
        self.tmp.path()
    }
}

impl Drop for Case {
    fn drop(&mut self) {
        keep(self.name, self.tmp.path());
    }
}

/// The tools and a fresh folder for the case `name`, or `None` (the test skips) without the
/// tools.
fn start(name: &'static str) -> Option<(Tools, Case)> {
    let tools = tools()?;
    let tmp = tempfile::tempdir().unwrap();
    Some((tools, Case { name, tmp }))
}

/// `furbake bake ARGS --quiet -o DIR/NAME`; the baked file.
fn bake(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut all = vec!["bake"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--quiet", "-o", out.to_str().unwrap()]);
    furbake_ok(&all);
    out
}

fn keep(case: &str, dir: &Path) {
    let Some(out) = std::env::var_os("FURBAKE_THREE_OUT") else {
        return;
    };
    let dest = PathBuf::from(out).join(case);
    std::fs::create_dir_all(&dest).unwrap();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        if e.path().is_dir() {
            keep(
                &format!("{case}/{}", e.file_name().to_string_lossy()),
                &e.path(),
            );
        } else {
            std::fs::copy(e.path(), dest.join(e.file_name())).unwrap();
        }
    }
}

fn size_arg() -> String {
    format!("{}x{}", SIZE.0, SIZE.1)
}

/// `furbake view --screenshot` of `model` with extra arguments; None without a GPU (skip).
fn view(model: &Path, dir: &Path, name: &str, extra: &[&str]) -> Option<image::RgbaImage> {
    render_with(
        model,
        &dir.join(format!("view_{name}.png")),
        &size_arg(),
        extra,
    )
}

/// The level of detail `furbake view` chooses for a frame (its "LOD k (...)" line).
fn view_level(model: &Path, dir: &Path, extra: &[&str]) -> u64 {
    let png = dir.join("view_level.png");
    let mut args = vec![
        "view",
        model.to_str().unwrap(),
        "--screenshot",
        png.to_str().unwrap(),
    ];
    let size = size_arg();
    args.extend_from_slice(&["--size", &size]);
    args.extend_from_slice(extra);
    let out = furbake_ok(&args);
    let line = out
        .lines()
        .find(|l| l.starts_with("LOD "))
        .unwrap_or_else(|| panic!("no LOD line in {out}"));
    line[4..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .expect("LOD number")
}

// ---- measures ----------------------------------------------------------------------------

fn luma(p: &image::Rgba<u8>) -> f64 {
    (0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64) / 255.0
}

/// The clear colour: both renderers clear to (0.02, 0.02, 0.025) linear; read it off a corner.
fn is_object(img: &image::RgbaImage, x: u32, y: u32) -> bool {
    let bg = img.get_pixel(0, 0);
    let p = img.get_pixel(x, y);
    (0..3).any(|c| (p[c] as i32 - bg[c] as i32).abs() > BACKGROUND_TOLERANCE)
}

fn mask(img: &image::RgbaImage) -> Vec<bool> {
    let (w, h) = img.dimensions();
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| is_object(img, x, y))
        .collect()
}

#[derive(Debug, Clone, Copy)]
struct Agreement {
    pixel: f64,
    block: f64,
    /// The box compared: x0, y0, x1, y1 (exclusive).
    bbox: (u32, u32, u32, u32),
}

/// Luminance RMSE of `a` against `b` over the union of their objects' boxes (4 px margin), per
/// pixel and over 4 × 4 block means.
fn agreement(a: &image::RgbaImage, b: &image::RgbaImage) -> Agreement {
    assert_eq!(a.dimensions(), b.dimensions(), "same size");
    let (w, h) = a.dimensions();
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if is_object(a, x, y) || is_object(b, x, y) {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x + 1);
                y1 = y1.max(y + 1);
            }
        }
    }
    assert!(x1 > x0 && y1 > y0, "both pictures are empty");
    let (x0, y0) = (x0.saturating_sub(4), y0.saturating_sub(4));
    let (x1, y1) = ((x1 + 4).min(w), (y1 + 4).min(h));
    let mut sum = 0.0;
    let mut n = 0.0;
    for y in y0..y1 {
        for x in x0..x1 {
            let d = luma(a.get_pixel(x, y)) - luma(b.get_pixel(x, y));
            sum += d * d;
            n += 1.0;
        }
    }
    let pixel = (sum / n).sqrt();
    let (mut bsum, mut bn) = (0.0, 0.0);
    for by in (y0..y1.saturating_sub(3)).step_by(4) {
        for bx in (x0..x1.saturating_sub(3)).step_by(4) {
            let mean = |img: &image::RgbaImage| {
                let mut s = 0.0;
                for y in by..by + 4 {
                    for x in bx..bx + 4 {
                        s += luma(img.get_pixel(x, y));
                    }
                }
                s / 16.0
            };
            let d = mean(a) - mean(b);
            bsum += d * d;
            bn += 1.0;
        }
    }
    Agreement {
        pixel,
        block: (bsum / bn).sqrt(),
        bbox: (x0, y0, x1, y1),
    }
}

fn assert_agrees(case: &str, port: &image::RgbaImage, view: &image::RgbaImage) -> Agreement {
    let a = agreement(port, view);
    println!(
        "{case}: luminance RMSE {:.4} per pixel, {:.4} per 4x4 block (box {:?})",
        a.pixel, a.block, a.bbox
    );
    assert!(
        a.pixel <= MAX_PIXEL_RMSE && a.block <= MAX_BLOCK_RMSE,
        "{case}: the three.js port and furbake view differ: {a:?} (max {MAX_PIXEL_RMSE} / {MAX_BLOCK_RMSE})"
    );
    a
}

/// The port's picture `name` against `furbake view` of `model` with `args` (kept beside it as
/// `view_NAME.png`), held to the agreement thresholds; the viewer's picture.
fn assert_matches_view(
    case: &str,
    port: &Port,
    name: &str,
    model: &Path,
    args: &[&str],
) -> image::RgbaImage {
    let v = view(model, &port.dir, name, args)
        .expect("furbake view renders (it did for the first view)");
    assert_agrees(case, &port.image(name), &v);
    v
}

fn assert_differs(case: &str, port: &image::RgbaImage, view: &image::RgbaImage) {
    let a = agreement(port, view);
    println!(
        "{case} (control): luminance RMSE {:.4} per pixel, {:.4} per block",
        a.pixel, a.block
    );
    assert!(
        a.pixel > MAX_PIXEL_RMSE || a.block > MAX_BLOCK_RMSE,
        "{case}: the control is within the agreement thresholds ({a:?}): the comparison cannot fail"
    );
}

/// Centroid (x, y in pixels, y down) and count of the fringe: pixels the fur render covers that
/// the skin-only render does not.
fn fringe(fur: &image::RgbaImage, skin: &image::RgbaImage) -> (f64, f64, usize) {
    let (w, _) = fur.dimensions();
    let (mf, ms) = (mask(fur), mask(skin));
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (i, (&f, &s)) in mf.iter().zip(&ms).enumerate() {
        if f && !s {
            sx += (i as u32 % w) as f64;
            sy += (i as u32 / w) as f64;
            n += 1;
        }
    }
    assert!(n > 0, "no fringe: the fur covers nothing outside the skin");
    (sx / n as f64, sy / n as f64, n)
}

/// Fraction of fringe pixels within `reach` px of the skin-only silhouette.
fn fringe_within(fur: &image::RgbaImage, skin: &image::RgbaImage, reach: i32) -> f64 {
    let (w, h) = fur.dimensions();
    let (mf, ms) = (mask(fur), mask(skin));
    // Chessboard distance transform by dilation, `reach` rounds.
    let mut near = ms.clone();
    for _ in 0..reach {
        let prev = near.clone();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                if prev[(y * w as i32 + x) as usize] {
                    continue;
                }
                let hit = (-1..=1).any(|dy| {
                    (-1..=1).any(|dx| {
                        let (nx, ny) = (x + dx, y + dy);
                        nx >= 0
                            && ny >= 0
                            && nx < w as i32
                            && ny < h as i32
                            && prev[(ny * w as i32 + nx) as usize]
                    })
                });
                if hit {
                    near[(y * w as i32 + x) as usize] = true;
                }
            }
        }
    }
    let (mut inside, mut all) = (0usize, 0usize);
    for i in 0..mf.len() {
        if mf[i] && !ms[i] {
            all += 1;
            if near[i] {
                inside += 1;
            }
        }
    }
    inside as f64 / all.max(1) as f64
}

// ---- the demo sphere ---------------------------------------------------------------------

const SKIN_ONLY: &str = "v.showFur(false);";

/// Hides everything but the fur primitives (skins, and lines or points a file carries).
const FUR_ALONE: &str = "const fur = new Set(v.state.fur.meshes);
    v.state.root.traverse((o) => { if ((o.isMesh || o.isLine || o.isPoints) && !fur.has(o)) o.visible = false; });";

/// The interactive page (test=0): after a few frames, the names of the panel's controls.
const PANEL: &str = "await new Promise((r) => setTimeout(r, 1500));
    return [...document.querySelectorAll('.lil-controller .lil-name')].map((e) => e.textContent);";

/// Drops the model on the page as a file (drag and drop) and waits for it to replace the first.
const DROP: &str = "const first = v.state.gltf;
    const blob = await (await fetch(new URLSearchParams(location.search).get('file'))).blob();
    const data = new DataTransfer();
    data.items.add(new File([blob], 'dropped.glb'));
    window.dispatchEvent(new DragEvent('drop', { dataTransfer: data }));
    for (let i = 0; i < 200 && (v.state.gltf === first || !v.state.fur || v.state.fur.meshes[0].parent === null); i++)
      await new Promise((r) => setTimeout(r, 50));
    return { replaced: v.state.gltf !== first, furPrimitives: v.state.fur.materials.length };";

/// The panel has a control for every FORMAT.md shader parameter and the view options.
fn assert_panel(port: &Port, more: &[&str]) {
    let names: Vec<String> = port.shot("interactive")["value"]
        .as_array()
        .expect("panel names")
        .iter()
        .map(|v| v.as_str().unwrap_or_default().to_string())
        .collect();
    println!("panel: {names:?}");
    let params = [
        "density",
        "gravity_force",
        "movement_scale",
        "x",
        "sss_distortion",
        "sss_intensity",
        "shadow_colour",
        "shadow_range",
        "base_colour",
        "specular_strength",
        "specular_shift",
        "roughness",
        // The wind and growth sliders (wind_direction is a folder of x / y / z).
        "wind_strength",
        "wind_gust_hz",
        "wind_turbulence_scale",
        "growth",
        "fur colour",
        "blend",
        "fins",
        "lod",
        "motion path",
        "exposure",
    ];
    for p in params.iter().chain(more) {
        assert!(
            names.iter().any(|n| n == p),
            "the panel has no `{p}` control: {names:?}"
        );
    }
}

#[test]
fn three_port_demo_sphere_matches_the_viewer_and_moves() {
    let Some((tools, case)) = start("demo_sphere") else {
        return;
    };
    let dir = case.dir();
    let model = bake(
        dir,
        "demo_strands.glb",
        &["--noise", "strands", "--fins", "--lods"],
    );
    let classic = bake(dir, "demo_classic.glb", &[]);
    let length = extras(&model)["length"]
        .as_f64()
        .expect("extras.furbake.length");
    // Strong gravity: twice the fur length at the tips.
    let g = format!("{}", 2.0 * length);
    let gravity_script = format!("v.setParam('gravity_force', {g});");

    let base = |cam: &'static str| -> Vec<(&'static str, &str)> {
        vec![("camera", cam), ("skin", "furbake"), ("animation", "none")]
    };
    let mut shots = vec![
        shot("match", &base("30,15"), ""),
        shot("match_keep", &[("camera", "30,15")], ""),
        shot("skin_only", &base("0,0"), SKIN_ONLY),
        shot("front", &base("0,0"), ""),
        shot("nogravity", &base("0,0"), "v.setParam('gravity_force', 0);"),
        shot("gravity", &base("0,0"), &gravity_script),
        shot(
            "control_density",
            &base("30,15"),
            "v.setParam('density', 0.5);",
        ),
        shot(
            "moving",
            &[
                ("camera", "0,0"),
                ("skin", "furbake"),
                ("motion", "demo"),
                ("time", "1"),
            ],
            "",
        ),
        shot(
            "moving_skin",
            &[
                ("camera", "0,0"),
                ("skin", "furbake"),
                ("motion", "demo"),
                ("time", "1"),
            ],
            SKIN_ONLY,
        ),
        shot(
            "alpha_test",
            &[
                ("camera", "30,15"),
                ("skin", "furbake"),
                ("blend", "alpha-test"),
            ],
            "",
        ),
        shot(
            "a2c",
            &[("camera", "30,15"), ("skin", "furbake"), ("blend", "a2c")],
            "",
        ),
        shot(
            "fins_only",
            &[("camera", "30,15"), ("skin", "furbake"), ("fins", "only")],
            "",
        ),
        shot(
            "lod0",
            &[("camera", "30,15"), ("skin", "furbake"), ("lod", "0")],
            "",
        ),
        shot(
            "lod2",
            &[("camera", "30,15"), ("skin", "furbake"), ("lod", "2")],
            "",
        ),
    ];
    shots.push(shot("interactive", &[("test", "0")], PANEL));
    shots.push(shot("dropped", &base("30,15"), DROP));
    for s in &mut shots {
        s.query.push(("size", size_arg()));
    }
    let port = run_port(&tools, &model, &shots, dir);
    assert_panel(&port, &[]);
    let dropped = &port.shot("dropped")["value"];
    assert_eq!(
        dropped["replaced"], true,
        "a dropped file replaces the model: {dropped}"
    );
    assert_eq!(
        dropped["furPrimitives"], 1,
        "the dropped file gets its fur: {dropped}"
    );
    // Masks (_FUR_MASK) and KHR_mesh_quantization (normalised attributes, the node's scale).
    let mask = dir.join("mask.png");
    furbake_ok(&[
        "noise",
        "-o",
        mask.to_str().unwrap(),
        "--size",
        "64",
        "--kind",
        "classic",
        "--seed",
        "3",
        "--frequency",
        "4",
    ]);
    let mask = mask.to_str().unwrap();
    let masked = bake(
        dir,
        "demo_masked_quantized.glb",
        &[
            "--noise",
            "strands",
            "--quantize",
            "--length-mask",
            mask,
            "--density-mask",
            mask,
        ],
    );
    let mut mshots = vec![shot("masked", &base("30,15"), "")];
    mshots[0].query.push(("size", size_arg()));
    let mdir = dir.join("masked");
    std::fs::create_dir_all(&mdir).unwrap();
    let mport = run_port(&tools, &masked, &mshots, &mdir);
    let mut cshots = vec![shot("classic", &base("30,15"), "")];
    cshots[0].query.push(("size", size_arg()));
    let cdir = dir.join("classic");
    std::fs::create_dir_all(&cdir).unwrap();
    let cport = run_port(&tools, &classic, &cshots, &cdir);

    // One draw call per fur primitive: skin + fur = 2, skin alone = 1, at every level.
    assert_eq!(port.calls("match"), 2, "skin + one fur draw");
    assert_eq!(
        port.calls("skin_only"),
        1,
        "the fur primitive is exactly one draw call"
    );
    assert_eq!(
        port.calls("lod2"),
        2,
        "a level of detail is still one draw call"
    );
    let tris = |n: &str| port.shot(n)["frame"]["triangles"].as_u64().unwrap();
    assert!(
        tris("lod2") < tris("lod0") / 2,
        "level 2 draws fewer triangles: {} vs {}",
        tris("lod2"),
        tris("lod0")
    );
    // Chosen by on-screen size, the same level as furbake view's.
    let level = port.shot("match")["describe"]["levels"][0]
        .as_u64()
        .unwrap();
    println!(
        "level of detail at {}: three.js {level}, triangles {} (level 0: {})",
        size_arg(),
        tris("match"),
        tris("lod0")
    );
    assert_eq!(
        level,
        view_level(&model, dir, &["--camera", "30,15"]),
        "the port picks the viewer's level of detail"
    );

    let Some(v_match) = view(&model, dir, "match", &["--camera", "30,15"]) else {
        return;
    };
    assert_agrees("demo strands, camera 30,15", &port.image("match"), &v_match);
    let keep_skin = agreement(&port.image("match_keep"), &v_match);
    println!(
        "demo strands with skin 'keep' (three's own skin material): RMSE {:.4} / {:.4}",
        keep_skin.pixel, keep_skin.block
    );
    assert_differs(
        "density 0.5 vs the viewer's 1",
        &port.image("control_density"),
        &v_match,
    );
    assert_matches_view(
        "demo classic, camera 30,15",
        &cport,
        "classic",
        &classic,
        &["--camera", "30,15"],
    );
    assert_matches_view(
        "demo strands, masks, quantised",
        &mport,
        "masked",
        &masked,
        &["--camera", "30,15"],
    );
    assert_matches_view(
        "demo strands, alpha test",
        &port,
        "alpha_test",
        &model,
        &["--camera", "30,15", "--blend", "alpha-test"],
    );
    // Alpha to coverage draws (one call) but is not held to the thresholds: Chromium's
    // multisampled canvas resolves in sRGB bytes, the viewer's target in linear light
    // (measured 0.089 / 0.048).
    assert_eq!(port.calls("a2c"), 2, "alpha to coverage: one fur draw");
    let v_a2c = view(&model, dir, "a2c", &["--camera", "30,15", "--blend", "a2c"]).unwrap();
    let a2c = agreement(&port.image("a2c"), &v_a2c);
    println!(
        "demo strands, alpha to coverage (not asserted): {:.4} / {:.4}",
        a2c.pixel, a2c.block
    );
    let v_fins = assert_matches_view(
        "demo strands, fins only",
        &port,
        "fins_only",
        &model,
        &["--camera", "30,15", "--fins", "only"],
    );
    // The fins stand at the silhouette: most magenta is in the outer ring, in both.
    let ring = |img: &image::RgbaImage| {
        let (w, h) = img.dimensions();
        let (mut outer, mut all) = (0usize, 0usize);
        for (x, y, p) in img.enumerate_pixels() {
            if p[0] > 150 && p[2] > 150 && p[1] < 100 {
                all += 1;
                let (dx, dy) = (x as f64 - w as f64 / 2.0, y as f64 - h as f64 / 2.0);
                if (dx * dx + dy * dy).sqrt() > 90.0 {
                    outer += 1;
                }
            }
        }
        (outer, all)
    };
    let ((po, pa), (vo, va)) = (ring(&port.image("fins_only")), ring(&v_fins));
    println!("fins only: magenta pixels (outside r = 90 px / all): three.js {po} / {pa}, furbake view {vo} / {va}");
    assert!(
        pa > 500 && po as f64 > 0.7 * pa as f64,
        "the port's fins show at the silhouette: {po} / {pa}"
    );
    // Both blend in linear light (the page's sRGB drawing buffer): measured 4510 against 4544;
    // blending the canvas's sRGB bytes, 34 % fewer faint fin pixels passed the magenta test.
    assert!(
        (po as f64 - vo as f64).abs() < 0.1 * vo as f64,
        "as many silhouette fins as the viewer: {po} vs {vo}"
    );
    assert_matches_view(
        "demo strands, level 0",
        &port,
        "lod0",
        &model,
        &["--camera", "30,15", "--lod", "0"],
    );
    assert_matches_view(
        "demo strands, level 2",
        &port,
        "lod2",
        &model,
        &["--camera", "30,15", "--lod", "2"],
    );
    assert_matches_view(
        "demo strands, camera 0,0",
        &port,
        "front",
        &model,
        &["--camera", "0,0"],
    );
    let set_g = format!("gravity_force={g}");
    assert_matches_view(
        "demo strands, gravity_force 2 x length",
        &port,
        "gravity",
        &model,
        &["--camera", "0,0", "--set", &set_g],
    );
    assert_matches_view(
        "demo strands, demo motion at 1 s",
        &port,
        "moving",
        &model,
        &["--camera", "0,0", "--motion", "demo", "--time", "1"],
    );

    // Gravity moves the fur down (screen y grows downwards).
    let skin = port.image("skin_only");
    let (nx, ny, nn) = fringe(&port.image("nogravity"), &skin);
    let (fx, fy, n) = fringe(&port.image("front"), &skin);
    let (gx, gy, gn) = fringe(&port.image("gravity"), &skin);
    println!("fringe centroid: no gravity ({nx:.1}, {ny:.1}) n={nn}; file's gravity ({fx:.1}, {fy:.1}) n={n}; 2 x length ({gx:.1}, {gy:.1}) n={gn}");
    assert!(
        fy >= ny,
        "the file's gravity does not lift the fur: y {ny:.1} -> {fy:.1}"
    );
    assert!(
        gy > ny + 3.0,
        "gravity moves the fur down: fringe centroid y {ny:.1} -> {gy:.1}"
    );
    assert!(
        (gx - nx).abs() < 2.0,
        "gravity does not move the fur sideways: x {nx:.1} -> {gx:.1}"
    );
    // The demo path at t = 1 s moves up and to the right (+x, +y): the fur lags left and down.
    let (mx, my, mn) = fringe(&port.image("moving"), &port.image("moving_skin"));
    println!("fringe centroid moving ({mx:.1}, {my:.1}) n={mn}");
    assert!(
        mx < fx - 3.0,
        "the fur lags opposite the motion (left): x {fx:.1} -> {mx:.1}"
    );
    assert!(
        my > fy + 3.0,
        "the fur lags opposite the motion (down): y {fy:.1} -> {my:.1}"
    );
}

// ---- the Fox -----------------------------------------------------------------------------

#[test]
fn three_port_fox_walks_with_its_fur_and_matches_the_viewer() {
    let Some((tools, case)) = start("fox") else {
        return;
    };
    let Some(fox) = shared("Fox.glb") else { return };
    let dir = case.dir();
    // Two bakes: the Fox's own colours (its texture, at TEXCOORD_3) and one fur colour for
    // every part (`--fur-colour`, the technique's default base colour).
    let fox_args = [
        fox.to_str().unwrap(),
        "--length-rel",
        "0.02",
        "--shells",
        "24",
    ];
    let model = bake(dir, "fox_fur.glb", &fox_args);
    let one_colour = bake(
        dir,
        "fox_fur_one_colour.glb",
        &[&fox_args[..], &["--fur-colour", "0.8,0.5,0.3"]].concat(),
    );
    let cam = "90,10";
    let q = |anim: &'static str, time: &'static str| -> Vec<(&'static str, &'static str)> {
        vec![
            ("camera", cam),
            ("skin", "furbake"),
            ("animation", anim),
            ("time", time),
        ]
    };
    const NO_LAG: &str = "v.setParam('movement_scale', 0);";
    let mut shots = vec![
        shot("rest", &q("none", "0"), ""),
        shot("rest_skin", &q("none", "0"), SKIN_ONLY),
        shot("walk", &q("Walk", "0.35"), NO_LAG),
        shot("walk_skin", &q("Walk", "0.35"), SKIN_ONLY),
        shot("walk_late", &q("Walk", "0.7"), NO_LAG),
        shot("walk_lag", &q("Walk", "0.35"), ""),
        shot("fur_alone", &q("none", "0"), FUR_ALONE),
    ];
    shots.push(shot("interactive", &[("test", "0")], PANEL));
    for s in &mut shots {
        s.query.push(("size", size_arg()));
    }
    let port = run_port(&tools, &model, &shots, dir);
    // The control: one fur colour for the whole Fox (`--fur-colour`).
    let mut cshots = vec![
        shot("rest", &q("none", "0"), ""),
        shot("walk", &q("Walk", "0.35"), NO_LAG),
        shot("fur_alone", &q("none", "0"), FUR_ALONE),
    ];
    for s in &mut cshots {
        s.query.push(("size", size_arg()));
    }
    let cdir = dir.join("one_colour");
    std::fs::create_dir_all(&cdir).unwrap();
    let cport = run_port(&tools, &one_colour, &cshots, &cdir);
    // The Fox's fur takes its texture's colours (FORMAT.md v2 "Colour"): where the skin under
    // it is white (chest, tail tip) or dark (legs) so is the fur; the one-colour bake (the
    // control) follows it much less.
    let d = &port.shot("rest")["describe"]["meshes"][0];
    assert_eq!(
        (d["colour"].as_str(), d["skinMaterial"].as_str()),
        (Some("material"), Some("fox_material")),
        "the Fox's fur takes its skin material's colour: {d}"
    );
    assert_eq!(
        cport.shot("rest")["describe"]["meshes"][0]["colour"],
        "base_colour",
        "--fur-colour: the fur takes base_colour"
    );
    // The skin is the input's own primitive and material in both bakes: the same texture.
    let skin = port.image("rest_skin");
    let (r, blocks) = whiteness_correlation(&port.image("fur_alone"), &skin);
    let (c_r, _) = whiteness_correlation(&cport.image("fur_alone"), &skin);
    println!(
        "Fox fur alone vs its skin's texture: whiteness correlation {r:.3} over {blocks} blocks; one fur colour (control) {c_r:.3}"
    );
    assert!(
        r >= MIN_TEXTURE_CORRELATION,
        "the Fox's fur does not follow its texture's colours: r = {r:.3}"
    );
    assert!(
        c_r < MIN_TEXTURE_CORRELATION,
        "the one-colour control follows the texture as much (r = {c_r:.3}): the measure cannot fail"
    );
    // The same geometry whatever the colour: the textured bake covers the one-colour's pixels.
    for name in ["rest", "walk"] {
        let iou = mask_iou(&port.image(name), &cport.image(name));
        println!("Fox {name}: textured vs one colour, mask IoU {iou:.3}");
        assert!(
            iou >= MIN_MASK_IOU,
            "Fox {name}: the colour changed the coverage: IoU {iou:.3}"
        );
    }
    assert_panel(&port, &["animation"]);
    let meshes = port.shot("rest")["describe"]["meshes"]
        .as_array()
        .unwrap()
        .clone();
    assert!(
        meshes.iter().all(|m| m["skinned"] == true),
        "the Fox's fur is a SkinnedMesh: {meshes:?}"
    );
    assert_eq!(port.calls("rest"), 2, "skin + one fur draw");
    assert_eq!(
        port.calls("rest_skin"),
        1,
        "the fur primitive is exactly one draw call"
    );
    assert_eq!(
        port.calls("walk"),
        2,
        "skinned and walking: still one fur draw"
    );

    let Some(v_rest) = view(
        &model,
        dir,
        "rest",
        &["--camera", cam, "--animation", "none"],
    ) else {
        return;
    };
    assert_agrees("Fox rest pose", &port.image("rest"), &v_rest);
    // furbake view draws the fur in the Fox's texture colours too: the same mean colour.
    let colour_gap = mean_colour_gap(&port.image("rest"), &v_rest);
    println!("Fox rest pose: mean sRGB colour gap to furbake view {colour_gap:.2?}");
    assert!(
        colour_gap.iter().all(|d| d.abs() <= MAX_MEAN_COLOUR_GAP),
        "the port's Fox is not furbake view's colour: {colour_gap:.2?}"
    );
    assert_matches_view(
        "Fox rest pose, one fur colour (--fur-colour)",
        &cport,
        "rest",
        &one_colour,
        &["--camera", cam, "--animation", "none"],
    );
    let v_walk = assert_matches_view(
        "Fox Walk at 0.35 s (no lag)",
        &port,
        "walk",
        &model,
        &[
            "--camera",
            cam,
            "--animation",
            "Walk",
            "--time",
            "0.35",
            "--set",
            "movement_scale=0",
        ],
    );
    let v_lag = assert_matches_view(
        "Fox Walk at 0.35 s with the joints' lag",
        &port,
        "walk_lag",
        &model,
        &["--camera", cam, "--animation", "Walk", "--time", "0.35"],
    );

    // The joints' lag bends the walking fur, in the port as in the viewer.
    let lag_port = agreement(&port.image("walk_lag"), &port.image("walk"));
    let lag_view = agreement(&v_lag, &v_walk);
    println!(
        "Walk with lag vs without: three.js {:.4} / {:.4}, furbake view {:.4} / {:.4}",
        lag_port.pixel, lag_port.block, lag_view.pixel, lag_view.block
    );
    assert!(
        lag_port.pixel > 0.002,
        "the joints' lag changes nothing in the port"
    );
    // The Walk changes the picture.
    let (rest, walk, late) = (
        port.image("rest"),
        port.image("walk"),
        port.image("walk_late"),
    );
    let change = agreement(&walk, &rest);
    let change_late = agreement(&walk, &late);
    println!(
        "Walk 0.35 s vs rest: {:.4} / {:.4}; vs Walk 0.7 s: {:.4} / {:.4}",
        change.pixel, change.block, change_late.pixel, change_late.block
    );
    assert!(
        change.block > MAX_BLOCK_RMSE && change_late.block > MAX_BLOCK_RMSE,
        "the Walk changes the picture"
    );
    // The fur follows the legs: nearly all of it stays within its reach of the posed skin,
    // and clearly less of it near the rest pose's skin.
    let length = extras(&model)["length"].as_f64().unwrap();
    let radius = port.shot("rest")["describe"]["frame"]["radius"]
        .as_f64()
        .unwrap();
    let px_per_unit = SIZE.1 as f64 / (2.0 * 2.8 * radius * (20f64).to_radians().tan());
    let reach = (length * px_per_unit).ceil() as i32 + 3;
    let posed = fringe_within(&walk, &port.image("walk_skin"), reach);
    let unposed = fringe_within(&walk, &port.image("rest_skin"), reach);
    println!("Fox fur length {:.2} px; fringe within {reach} px of the walking skin {posed:.3}, of the rest skin {unposed:.3}", length * px_per_unit);
    assert!(
        posed >= 0.97,
        "the fur follows the walking skin: {posed:.3} of the fringe within {reach} px"
    );
    assert!(
        unposed < posed - 0.05,
        "the control (rest skin) must not explain the walking fur: {unposed:.3}"
    );
}

// ---- a later format ----------------------------------------------------------------------

/// Rewrites a GLB's JSON chunk (the binary chunk unchanged).
fn rewrite_glb(src: &Path, dst: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let b = std::fs::read(src).unwrap();
    let u32_at = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let mut json: serde_json::Value = serde_json::from_slice(&b[20..20 + json_len]).unwrap();
    edit(&mut json);
    let mut text = serde_json::to_vec(&json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let bin = &b[20 + json_len..];
    let total = 12 + 8 + text.len() + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(bin);
    std::fs::write(dst, out).unwrap();
}

/// A file that says it is a later format version (with keys this module does not know) is
/// drawn by this version's rules, with one note saying so; dispose() gives every primitive its
/// own material back.
#[test]
fn three_port_reads_a_later_format_with_a_note() {
    let Some((tools, case)) = start("format_later") else {
        return;
    };
    const LATER: u32 = furbake_core::FORMAT_VERSION + 1;
    let dir = case.dir();
    let v2 = bake(dir, "v2.glb", &["--noise", "strands"]);
    let v3 = dir.join("v3.glb");
    rewrite_glb(&v2, &v3, |j| {
        let later = |f: &mut serde_json::Value| {
            f["format_version"] = serde_json::json!(LATER);
            f["a_later_key"] = serde_json::json!({ "unknown": true });
        };
        for m in j["meshes"].as_array_mut().unwrap() {
            later(&mut m["extras"]["furbake"]);
        }
        for m in j["materials"].as_array_mut().unwrap() {
            if m["extras"]["furbake"].is_object() {
                later(&mut m["extras"]["furbake"]);
            }
        }
    });
    let mut shots = vec![
        shot("v2", &[("camera", "30,15"), ("skin", "furbake")], ""),
        shot(
            "disposed",
            &[("camera", "30,15"), ("skin", "furbake")],
            "v.state.fur.dispose();
             const kinds = [];
             v.state.root.traverse((o) => { if (o.isMesh) kinds.push([o.material.name, !!o.material.isFurbakeMaterial]); });
             return kinds;",
        ),
    ];
    for s in &mut shots {
        s.query.push(("size", size_arg()));
    }
    let v2dir = dir.join("v2");
    std::fs::create_dir_all(&v2dir).unwrap();
    let port2 = run_port(&tools, &v2, &shots[..1], &v2dir);
    let notes = std::sync::atomic::AtomicUsize::new(0);
    let port = run_port_allowing(&tools, &v3, &shots, dir, |line| {
        let note = line["type"] == "info"
            && line["text"]
                .as_str()
                .unwrap_or("")
                .contains(&format!("format_version {LATER} is newer"));
        if note {
            notes.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        note
    });
    assert_eq!(
        notes.load(std::sync::atomic::Ordering::Relaxed),
        2,
        "one note per page that loads the later file"
    );
    assert_eq!(port.calls("v2"), 2, "skin + one fur draw");
    let same = agreement(&port.image("v2"), &port2.image("v2"));
    println!(
        "format_version {LATER} vs {}: RMSE {:.4} / {:.4}",
        furbake_core::FORMAT_VERSION,
        same.pixel,
        same.block
    );
    assert!(
        same.pixel < 1e-3,
        "the later file draws differently: {same:?}"
    );
    // dispose() gives every primitive its own material back.
    let kinds = &port.shot("disposed")["value"];
    println!("after dispose: {kinds}");
    let kinds = kinds.as_array().unwrap();
    assert_eq!(kinds.len(), 2, "{kinds:?}");
    assert!(
        kinds.iter().all(|k| k[1] == false),
        "a furbake material is left after dispose: {kinds:?}"
    );
}

// ---- many surfaces: the alien ------------------------------------------------------------

/// Pearson correlation, over 8 × 8 blocks at least half covered in both, of the blocks' mean
/// whiteness (smallest channel over largest) in `fur` and in `skin`: whether the fur's colour
/// follows the skin texture under it (white chest, orange back, dark legs). Whiteness hardly
/// changes with the light's strength, so shading alone correlates little.
fn whiteness_correlation(fur: &image::RgbaImage, skin: &image::RgbaImage) -> (f64, usize) {
    let block = |img: &image::RgbaImage, bx: u32, by: u32| -> Option<f64> {
        let (mut s, mut n) = (0.0, 0);
        for y in by..by + 8 {
            for x in bx..bx + 8 {
                if is_object(img, x, y) {
                    let p = img.get_pixel(x, y);
                    let (max, min) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
                    s += min as f64 / (max.max(1)) as f64;
                    n += 1;
                }
            }
        }
        (n >= 32).then(|| s / n as f64)
    };
    let (w, h) = fur.dimensions();
    let mut pairs = Vec::new();
    for by in (0..h - 7).step_by(8) {
        for bx in (0..w - 7).step_by(8) {
            if let (Some(a), Some(b)) = (block(fur, bx, by), block(skin, bx, by)) {
                pairs.push((a, b));
            }
        }
    }
    let n = pairs.len() as f64;
    let (ma, mb) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / n,
        pairs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let cov: f64 = pairs.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum();
    let va: f64 = pairs.iter().map(|p| (p.0 - ma).powi(2)).sum();
    let vb: f64 = pairs.iter().map(|p| (p.1 - mb).powi(2)).sum();
    (cov / (va * vb).sqrt().max(1e-12), pairs.len())
}

/// The fur's whiteness must follow its skin texture's at least this much (Pearson r over
/// blocks; measured 0.55 for the Fox's texture, 0.21 for one fur colour).
const MIN_TEXTURE_CORRELATION: f64 = 0.4;

/// How far (sRGB bytes, per channel) the mean colour of the port's picture may be from furbake
/// view's over the object's box (measured within 1 on the alien and the Fox: the colours are the
/// materials', the differences the rasterisers' strand pixels).
const MAX_MEAN_COLOUR_GAP: f64 = 3.0;

/// Mean sRGB colour of `a` minus that of `b`, per channel, over the union of their objects' box.
fn mean_colour_gap(a: &image::RgbaImage, b: &image::RgbaImage) -> [f64; 3] {
    let box_ = agreement(a, b).bbox;
    let mean = |img: &image::RgbaImage| {
        let mut s = [0f64; 3];
        for y in box_.1..box_.3 {
            for x in box_.0..box_.2 {
                let p = img.get_pixel(x, y);
                for c in 0..3 {
                    s[c] += p[c] as f64;
                }
            }
        }
        let n = ((box_.2 - box_.0) * (box_.3 - box_.1)) as f64;
        s.map(|v| v / n)
    };
    let (ma, mb) = (mean(a), mean(b));
    [ma[0] - mb[0], ma[1] - mb[1], ma[2] - mb[2]]
}

/// Mean sRGB colour and count of the object's pixels.
fn mean_object(img: &image::RgbaImage) -> ([f64; 3], usize) {
    let (mut s, mut n) = ([0f64; 3], 0usize);
    for (x, y, p) in img.enumerate_pixels() {
        if is_object(img, x, y) {
            for c in 0..3 {
                s[c] += p[c] as f64;
            }
            n += 1;
        }
    }
    (s.map(|v| v / n.max(1) as f64), n)
}

/// Intersection over union of two pictures' object masks.
fn mask_iou(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    common::iou(&mask(a), &mask(b))
}

/// A saturated material's fur keeps at least this fraction of its saturation (the sky's
/// ambient, the back-light translucency, the specular and the tone curve wash it out: crystal
/// keeps 0.52 of it, metalRed 0.86); grey would keep none.
const MIN_SATURATION_KEPT: f64 = 0.4;

/// The silhouettes of the port and `furbake view` overlap at least this much (intersection
/// over union of the object masks).
const MIN_MASK_IOU: f64 = 0.9;

/// Shows only the fur of the parts whose skin material is `name` (everything else hidden).
fn only_fur_of(name: &str) -> String {
    format!(
        "{FUR_ALONE}
         for (const p of v.state.fur.parts) p.mesh.visible = !!p.skinMaterial && p.skinMaterial.name === {name:?};"
    )
}

/// The shared alien (6 meshes, 18 surfaces, 5 materials, node transforms): one fur primitive
/// per surface found and drawn in one call each; each part's fur in its own material's colour
/// (the crystal head green, metalRed orange, the metals grey), a `base_colour` override turning
/// it orange (the control); the picture agrees with furbake view's, also under strong gravity
/// (scene units: the head's node is scaled 0.26).
#[test]
fn three_port_alien_draws_every_surface_in_its_own_colour() {
    let Some((tools, case)) = start("alien") else {
        return;
    };
    let Some(alien) = shared("alien.glb") else {
        return;
    };
    let dir = case.dir();
    let model = bake(dir, "alien_fur.glb", &[alien.to_str().unwrap()]);
    let gltf = gltf::Gltf::open(&model).expect("the baked alien");
    let fur_primitives: usize = gltf
        .meshes()
        .map(|m| {
            let raw = m.extras().as_ref().expect("mesh extras");
            let v: serde_json::Value = serde_json::from_str(raw.get()).unwrap();
            v["furbake"]["primitives"].as_array().map_or(0, |p| p.len())
        })
        .sum();
    let input = gltf::Gltf::open(&alien).expect("alien.glb");
    let surfaces: usize = input.meshes().map(|m| m.primitives().count()).sum();
    assert_eq!(fur_primitives, surfaces, "one fur primitive per surface");
    let materials = material_factors(&alien);

    let q = [
        ("camera", "30,15"),
        ("skin", "furbake"),
        ("animation", "none"),
    ];
    // Strong gravity, in scene units (FORMAT.md v2): the head's node is scaled 0.26, the arms'
    // 0.86, and their fur must droop as far as the body's.
    let length = extras(&model)["length"]
        .as_f64()
        .expect("extras.furbake.length");
    let g = format!("{}", 2.0 * length);
    let gravity_script = format!("v.setParam('gravity_force', {g});");
    let only: Vec<(String, String)> = materials
        .iter()
        .map(|(n, _)| (format!("only_{n}"), only_fur_of(n)))
        .collect();
    let mut shots = vec![
        shot("alien", &q, ""),
        shot(
            "alien_keep",
            &[("camera", "30,15"), ("animation", "none")],
            "",
        ),
        shot("skin_only", &q, SKIN_ONLY),
        shot("fur_only", &q, FUR_ALONE),
        shot("gravity", &q, &gravity_script),
        shot(
            "crystal_override",
            &q,
            &format!(
                "v.setParam('base_colour', [0.8, 0.5, 0.3]); {}",
                only_fur_of("crystal")
            ),
        ),
        shot(
            "crystal_restored",
            &q,
            &format!(
                "v.setParam('base_colour', [0.8, 0.5, 0.3]); v.state.fur.setColourSource('material'); {}",
                only_fur_of("crystal")
            ),
        ),
    ];
    for (name, script) in &only {
        shots.push(shot(name, &q, script));
    }
    for s in &mut shots {
        s.query.push(("size", size_arg()));
    }
    let port = run_port(&tools, &model, &shots, dir);
    let d = &port.shot("alien")["describe"];
    assert_eq!(
        d["furPrimitives"].as_u64(),
        Some(surfaces as u64),
        "every fur primitive found: {d}"
    );
    let colours: Vec<&str> = d["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["colour"].as_str().unwrap_or(""))
        .collect();
    assert!(
        colours.iter().all(|c| *c == "material"),
        "every part's fur takes its material's colour: {colours:?}"
    );
    // One draw call per primitive: every skin and every fur primitive once.
    let n = surfaces as u64;
    assert_eq!(
        port.calls("alien"),
        2 * n,
        "each skin + one draw per fur primitive"
    );
    assert_eq!(
        port.calls("alien_keep"),
        2 * n,
        "skins kept as loaded: the same draws"
    );
    assert_eq!(port.calls("skin_only"), n, "the skins alone");
    assert_eq!(port.calls("fur_only"), n, "one draw per fur primitive");

    // Each part's fur has its own material's colour.
    for ((name, factor), (shot_name, _)) in materials.iter().zip(&only) {
        let fur = mean_object(&port.image(shot_name));
        let want = linear_to_srgb8(*factor);
        assert_fur_colour(&format!("alien {name}"), fur, want, |s| {
            MIN_SATURATION_KEPT * s
        });
    }
    let crystal = materials
        .iter()
        .find(|(n, _)| n == "crystal")
        .expect("a crystal material");
    let (want_hue, _) = hue_saturation(linear_to_srgb8(crystal.1));
    let (mean, _) = mean_object(&port.image("crystal_override"));
    let (hue, _) = hue_saturation(mean);
    println!("alien crystal with base_colour set (control): mean sRGB {mean:.0?}, hue {hue:.0}");
    assert!(
        hue_distance(hue, want_hue) > 3.0 * MAX_HUE_ERROR,
        "the control (base_colour set) still has crystal's hue: the measure cannot fail"
    );

    // setColourSource('material') gives the parts their own colours back.
    let back = mean_colour_gap(&port.image("crystal_restored"), &port.image("only_crystal"));
    println!("alien crystal fur, material colour restored: mean sRGB gap {back:.2?}");
    assert!(
        back.iter().all(|d| d.abs() < 0.5),
        "setColourSource('material') does not restore the material's colour: {back:.2?}"
    );

    // Against furbake view: the same silhouette, picture and colour.
    let Some(v_alien) = view(&model, dir, "alien", &["--camera", "30,15"]) else {
        return;
    };
    let iou = mask_iou(&port.image("alien"), &v_alien);
    println!("alien vs furbake view: mask IoU {iou:.3}");
    assert!(
        iou >= MIN_MASK_IOU,
        "the port's alien and furbake view's cover different pixels: IoU {iou:.3}"
    );
    assert_agrees("alien, camera 30,15", &port.image("alien"), &v_alien);
    let colour_gap = mean_colour_gap(&port.image("alien"), &v_alien);
    println!("alien: mean sRGB colour gap to furbake view {colour_gap:.2?}");
    assert!(
        colour_gap.iter().all(|d| d.abs() <= MAX_MEAN_COLOUR_GAP),
        "the port's alien is not furbake view's colour: {colour_gap:.2?}"
    );
    let set_g = format!("gravity_force={g}");
    // Without the scene-unit gravity (each part's own node scale on it) this measured
    // 0.100 / 0.033.
    assert_matches_view(
        "alien, gravity_force 2 x length (scene units)",
        &port,
        "gravity",
        &model,
        &["--camera", "30,15", "--set", &set_g],
    );
    // The control: one colour for every part is far from furbake view's.
    let c = mean_colour_gap(&port.image("crystal_override"), &port.image("only_crystal"));
    println!("alien crystal fur, base_colour set vs its material (control): mean sRGB gap {c:.2?}");
    assert!(
        c.iter().any(|d| d.abs() > 4.0 * MAX_MEAN_COLOUR_GAP),
        "the colour gap cannot fail: {c:.2?}"
    );
}

// ---- a generated textured, multi-material, morphing scene --------------------------------

/// The topmost row of the object in `img` (pixels from the top).
fn top_row(img: &image::RgbaImage) -> u32 {
    let (w, h) = img.dimensions();
    (0..h)
        .find(|&y| (0..w).any(|x| is_object(img, x, y)))
        .expect("an object in the picture")
}

/// `tests/common/scene.rs`'s scene (three materials: an external red texture, a blue factor, a
/// green data-URI texture with MASK; a morph target with a weights animation; a lines
/// primitive, a camera, a light), baked with no flags, as GLB and quantised: every surface's
/// fur in its own material's colour (texture or factor), one draw per primitive, the fur
/// following the morph target, and the quantised file drawing as the float one.
#[test]
fn three_port_generated_scene_fur_takes_each_material_and_follows_the_morph() {
    let Some((tools, case)) = start("scene") else {
        return;
    };
    let dir = case.dir();
    let input = common::scene::write_textured_scene(dir);
    let input = input.to_str().unwrap();
    let model = bake(dir, "scene_fur.glb", &[input]);
    let quantized = bake(dir, "scene_fur_q.glb", &[input, "--quantize"]);
    let q = [
        ("camera", "20,20"),
        ("skin", "furbake"),
        ("animation", "none"),
    ];
    let grow = |t: &'static str| -> Vec<(&'static str, &'static str)> {
        vec![
            ("camera", "20,20"),
            ("skin", "furbake"),
            ("animation", "grow"),
            ("time", t),
        ]
    };
    let mut shots = vec![
        shot("scene", &q, ""),
        shot("fur_alone", &q, FUR_ALONE),
        shot("only_red", &q, &only_fur_of("red")),
        shot("only_blue", &q, &only_fur_of("blue")),
        shot("only_green", &q, &only_fur_of("green")),
        shot("grow0_fur", &grow("0"), &only_fur_of("blue")),
        shot("grow1_fur", &grow("0.9"), &only_fur_of("blue")),
        shot(
            "grow0_skin",
            &grow("0"),
            "for (const p of v.state.fur.parts) { p.mesh.visible = false; if (p.skin) p.skin.visible = p.skinMaterial.name === 'blue'; }
             v.state.root.traverse((o) => { if (o.isLine) o.visible = false; }); for (const p of v.state.fur.parts) if (p.skin && p.skinMaterial.name !== 'blue') p.skin.visible = false;",
        ),
        shot(
            "grow1_skin",
            &grow("0.9"),
            "for (const p of v.state.fur.parts) { p.mesh.visible = false; if (p.skin) p.skin.visible = p.skinMaterial.name === 'blue'; }
             v.state.root.traverse((o) => { if (o.isLine) o.visible = false; });",
        ),
    ];
    for s in &mut shots {
        s.query.push(("size", size_arg()));
    }
    let port = run_port(&tools, &model, &shots, dir);
    let d = &port.shot("scene")["describe"];
    assert_eq!(
        d["furPrimitives"], 3,
        "three surfaces, three fur primitives: {d}"
    );
    // 3 skins + the carried lines + 3 fur primitives; the fur alone: 3.
    assert_eq!(port.calls("scene"), 7, "one draw per primitive");
    assert_eq!(port.calls("fur_alone"), 3, "one draw per fur primitive");

    // Each part's fur has its material's colour: red texture (white factor), blue factor,
    // green texture.
    for (name, want) in common::scene::material_srgb() {
        let fur = mean_object(&port.image(&format!("only_{name}")));
        assert_fur_colour(&format!("scene {name}"), fur, want, |_| 0.2);
    }

    // The morph target lifts the blue box's top (weight 0 -> 0.9; at 1 s the clip loops back
    // to 0): its fur rises with it.
    let (s0, s1) = (
        top_row(&port.image("grow0_skin")),
        top_row(&port.image("grow1_skin")),
    );
    let (f0, f1) = (
        top_row(&port.image("grow0_fur")),
        top_row(&port.image("grow1_fur")),
    );
    println!("morph weight 0 -> 0.9: the blue skin's top row {s0} -> {s1}, its fur's {f0} -> {f1}");
    assert!(
        s1 + 10 <= s0,
        "the morph target does not lift the skin: {s0} -> {s1}"
    );
    assert!(
        (f0 as i64 - f1 as i64 - (s0 as i64 - s1 as i64)).abs() <= 3,
        "the fur does not follow the morph target: skin {s0} -> {s1}, fur {f0} -> {f1}"
    );
    assert!(
        f1 < s1,
        "the fur stands above the morphed skin: fur {f1}, skin {s1}"
    );

    // KHR_mesh_quantization: the same picture.
    let qdir = dir.join("quantized");
    std::fs::create_dir_all(&qdir).unwrap();
    let qport = run_port(&tools, &quantized, &shots[..1], &qdir);
    let a = agreement(&qport.image("scene"), &port.image("scene"));
    println!(
        "scene quantised vs float: luminance RMSE {:.4} per pixel, {:.4} per block",
        a.pixel, a.block
    );
    assert!(
        a.pixel <= MAX_PIXEL_RMSE && a.block <= MAX_BLOCK_RMSE,
        "the quantised scene draws differently: {a:?}"
    );
}

/// The connected groups (4-neighbour) of `mask`'s pixels, largest first, as pixel lists.
fn blobs(mask: &[bool], w: u32) -> Vec<Vec<(u32, u32)>> {
    let mut seen = vec![false; mask.len()];
    let mut out = Vec::new();
    for start in 0..mask.len() {
        if !mask[start] || seen[start] {
            continue;
        }
        let (mut stack, mut blob) = (vec![start], Vec::new());
        seen[start] = true;
        while let Some(i) = stack.pop() {
            let (x, y) = ((i as u32) % w, (i as u32) / w);
            blob.push((x, y));
            let mut visit = |j: usize| {
                if mask[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < w {
                visit(i + 1);
            }
            if i >= w as usize {
                visit(i - w as usize);
            }
            if i + (w as usize) < mask.len() {
                visit(i + w as usize);
            }
        }
        out.push(blob);
    }
    out.sort_by_key(|b| std::cmp::Reverse(b.len()));
    out
}

/// The placements of `picture` (its five largest separate objects) with the pixels of each
/// that `skin_only` does not cover (its fur): panics naming `who` unless all five are there
/// with fur.
fn assert_five_furry_placements(
    who: &str,
    picture: &image::RgbaImage,
    skin_only: &image::RgbaImage,
) {
    let w = picture.width();
    let (all, skin) = (mask(picture), mask(skin_only));
    let found = blobs(&all, w);
    let sizes: Vec<usize> = found.iter().map(Vec::len).take(8).collect();
    let fur: Vec<usize> = found
        .iter()
        .take(furbake_core::demo::PLACED_CENTRES.len())
        .map(|b| {
            b.iter()
                .filter(|&&(x, y)| !skin[(y * w + x) as usize])
                .count()
        })
        .collect();
    println!("{who}: objects of {sizes:?} px; fur outside the skin in the five largest: {fur:?}");
    assert!(
        found.len() >= 5 && found[4].len() > 200,
        "{who}: not five placements drawn: objects of {sizes:?} px"
    );
    assert!(
        fur.iter().all(|&f| f > 50),
        "{who}: a placement without fur: {fur:?} px of fur"
    );
}

#[test]
fn three_port_draws_every_node_and_instance_with_its_fur() {
    let Some((tools, case)) = start("placements") else {
        return;
    };
    let dir = case.dir();
    let input = dir.join("placements.glb");
    std::fs::write(&input, furbake_core::demo::placements_scene()).unwrap();
    let model = bake(dir, "placements_fur.glb", &[input.to_str().unwrap()]);
    let size = size_arg();
    let q = [("camera", "0,0"), ("size", size.as_str())];
    let shots = [shot("scene", &q, ""), shot("skin", &q, SKIN_ONLY)];
    let port = run_port(&tools, &model, &shots, dir);
    assert_five_furry_placements("three.js", &port.image("scene"), &port.image("skin"));
    // The mesh of two nodes is two fur draws; the instanced one is one (an InstancedMesh).
    let fur_draws = port.calls("scene") - port.calls("skin");
    assert_eq!(fur_draws, 3, "one fur draw per node");
    // furbake's own viewer, at the same camera: the same five placements with fur.
    if let (Some(fur), Some(skin)) = (
        view(&model, dir, "placements", &["--camera", "0,0"]),
        view(
            &model,
            dir,
            "placements_skin",
            &["--camera", "0,0", "--set", "density=0"],
        ),
    ) {
        assert_five_furry_placements("furbake view", &fur, &skin);
    }
}

/// `bake --compress` (EXT_meshopt_compression, required; FORMAT.md "Compressed files") in the
/// port as viewer.js loads it (GLTFLoader with three's MeshoptDecoder): the demo sphere with
/// fins and levels of detail, whose vertices are numbered by vertex, draws as the plain bake
/// does, at level 0 and at a coarser level (its index list a compressed accessor the port
/// fetches itself), with the same draw calls; control: the plain bake at half the density
/// differs beyond the thresholds. Small: 256 × 192, 16 shells.
#[test]
fn three_port_draws_a_compressed_bake_as_the_plain_one() {
    let Some((tools, case)) = start("compressed") else {
        return;
    };
    let dir = case.dir();
    let args = ["--fins", "--lods", "--shells", "16"];
    let plain = bake(dir, "plain.glb", &args);
    let compressed = bake(
        dir,
        "compressed.glb",
        &[&args[..], &["--compress"]].concat(),
    );
    // The plain file's extras (the same: `gltf` refuses a file that requires meshopt).
    let lods = extras(&plain)["primitives"][0]["lods"].clone();
    let coarse = lods
        .as_array()
        .and_then(|l| l.iter().filter_map(|l| l["level"].as_u64()).max())
        .filter(|&l| l > 0)
        .unwrap_or_else(|| panic!("no coarser level of detail in {lods}"))
        .to_string();
    let q = |lod: &str| -> Vec<(&'static str, String)> {
        vec![
            ("camera", "30,15".into()),
            ("skin", "furbake".into()),
            ("animation", "none".into()),
            ("size", "256x192".into()),
            ("lod", lod.to_string()),
        ]
    };
    let make = |name: &str, lod: &str, script: &str| Shot {
        name: name.into(),
        query: q(lod),
        script: script.into(),
        viewport: None,
    };
    let shots = vec![make("level0", "0", ""), make("coarse", &coarse, "")];
    let pdir = dir.join("plain");
    let cdir = dir.join("compressed");
    std::fs::create_dir_all(&pdir).unwrap();
    std::fs::create_dir_all(&cdir).unwrap();
    let mut pshots = shots.clone();
    pshots.push(make("control_density", "0", "v.setParam('density', 0.5);"));
    let p = run_port(&tools, &plain, &pshots, &pdir);
    let c = run_port(&tools, &compressed, &shots, &cdir);
    for s in &shots {
        let a = agreement(&c.image(&s.name), &p.image(&s.name));
        println!(
            "compressed vs plain, {}: luminance RMSE {:.4} per pixel, {:.4} per block",
            s.name, a.pixel, a.block
        );
        assert!(
            a.pixel <= MAX_PIXEL_RMSE && a.block <= MAX_BLOCK_RMSE,
            "{}: the compressed bake draws differently: {a:?}",
            s.name
        );
        assert_eq!(c.calls(&s.name), p.calls(&s.name), "{}: draw calls", s.name);
    }
    // The coarse level is drawn (fewer shells: another picture), from the compressed accessor.
    assert_differs(
        "compressed level 0 vs its coarse level",
        &c.image("level0"),
        &c.image("coarse"),
    );
    assert_differs(
        "plain at half density",
        &p.image("control_density"),
        &p.image("level0"),
    );
}

/// The interactive page: the panel starts closed on a narrow page (600 and 800 px) and open on a
/// wide one (1400 px); open, it covers the page's right edge and the model is framed in the part
/// it leaves free: centred there, and no pixel of it under the panel, also on a tall 800 px page
/// (800 × 1100), where the model framed for the page's height is wider than that part: the
/// control, that view shifted but not zoomed out, has the model under the panel; closed again,
/// the model is back in the centre. Pixels are counted in the page (the interactive page draws
/// every frame: one picture each, 8 shells, keeps it cheap on SwiftShader).
#[test]
fn three_port_panel_starts_closed_on_a_narrow_page_and_frames_the_model_beside_it() {
    let Some((tools, case)) = start("panel") else {
        return;
    };
    let dir = case.dir();
    let model = bake(dir, "demo.glb", &["--shells", "8"]);
    // `x()`: the model centre's page x; `pixels()`: the model's pixels (a channel off the
    // clear colour by more than 6) left of and under the panel, in a fresh frame.
    const HELPERS: &str = "await new Promise((r) => setTimeout(r, 300));
        const g = v.state.gui;
        const x = () => {
          v.camera.updateMatrixWorld();
          const c = v.state.frame.centre.clone().project(v.camera);
          return (c.x + 1) / 2 * window.innerWidth;
        };
        const left = () => g.domElement.getBoundingClientRect().left;
        const pixels = () => {
          v.render();
          const gl = v.renderer.getContext();
          const [w, h] = [gl.drawingBufferWidth, gl.drawingBufferHeight];
          const px = new Uint8Array(w * h * 4);
          gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
          const edge = left() * w / window.innerWidth;
          let [free, under] = [0, 0];
          for (let i = 0; i < w * h; i++) {
            let object = false;
            for (let c = 0; c < 3; c++) if (Math.abs(px[i * 4 + c] - px[c]) > 6) object = true;
            if (object) { if (i % w < edge) free++; else under++; }
          }
          return { free, under };
        };
        const started = { closed: g._closed, x: x() };";
    let open = format!(
        "{HELPERS}
        g.open();
        const open = {{ x: x(), left: left(), ...pixels() }};
        v.camera.zoom = 1; v.camera.updateProjectionMatrix();
        const control = pixels();
        g.close();
        return {{ width: window.innerWidth, started, open, control, again: x() }};"
    );
    let stay = format!(
        "{HELPERS}
        return {{ width: window.innerWidth, started, open: {{ x: x(), left: left(), ...pixels() }} }};"
    );
    let page = |name: &str, size: (u32, u32), script: &str| Shot {
        viewport: Some(size),
        ..shot(name, &[("test", "0")], script)
    };
    let shots = [
        page("w600", (600, 500), &stay),
        page("w800", (800, 600), &open),
        page("w800_tall", (800, 1100), &open),
        page("w1400", (1400, 900), &stay),
    ];
    let port = run_port(&tools, &model, &shots, dir);
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    let value = |name: &str| {
        let v = port.shot(name)["value"].clone();
        println!("panel {name}: {v}");
        v
    };
    for (name, closed) in [
        ("w600", true),
        ("w800", true),
        ("w800_tall", true),
        ("w1400", false),
    ] {
        let v = value(name);
        assert_eq!(
            v["started"]["closed"], closed,
            "{name}: the panel starts closed: {closed}: {v}"
        );
        let width = f(&v["width"]);
        if closed {
            assert!(
                (f(&v["started"]["x"]) - width / 2.0).abs() < 2.0,
                "{name}: closed, the model is in the page's centre: {v}"
            );
        }
        if name == "w600" {
            continue;
        }
        let o = &v["open"];
        let left = f(&o["left"]);
        assert!(
            left < width - 100.0,
            "{name}: the open panel is not on the page: {v}"
        );
        assert!(
            (f(&o["x"]) - left / 2.0).abs() < 2.0,
            "{name}: the model is not centred beside the open panel: {v}"
        );
        assert!(f(&o["free"]) > 20_000.0, "{name}: the model shows: {v}");
        assert_eq!(
            f(&o["under"]),
            0.0,
            "{name}: the model lies under the panel: {v}"
        );
        if closed {
            assert!(
                (f(&v["again"]) - width / 2.0).abs() < 2.0,
                "{name}: closed again, the model is back in the centre: {v}"
            );
        }
    }
    let tall = value("w800_tall");
    assert!(
        f(&tall["control"]["under"]) > 500.0,
        "control: shifted but not zoomed out, the model does not reach under the panel: {tall}: the check cannot fail"
    );
}

/// A skin texture shifted half a repeat by `KHR_texture_transform` (left half red, right half
/// blue, shown blue on the left): the port's fur is, pixel by pixel, of the half under it.
/// TEXCOORD_3 holds the skin's UV with the transform already applied (FORMAT.md), so the port
/// must not apply the texture's transform again: applied twice, the shift is a whole repeat and
/// the fur shows the halves swapped.
#[test]
fn three_port_fur_over_a_transformed_texture_is_the_colour_under_it() {
    let Some((tools, case)) = start("transformed_texture") else {
        return;
    };
    let dir = case.dir();
    let input = common::scene::write_surface(dir, common::scene::Surface::TransformedQuad);
    let model = bake(dir, "quad_fur.glb", &[input.to_str().unwrap()]);
    let q = [("camera", "0,0"), ("size", "256x256")];
    let port = run_port(
        &tools,
        &model,
        &[shot("fur", &q, ""), shot("skin", &q, SKIN_ONLY)],
        dir,
    );
    let (fur, skin) = (port.image("fur"), port.image("skin"));
    let rgb = |p: &image::Rgba<u8>| [p[0] as i32, p[1] as i32, p[2] as i32];
    let coloured = |c: [i32; 3]| (c[0] - c[2]).abs() > 40;
    let (mut over, mut same, mut left, mut blue_left) = (0usize, 0usize, 0usize, 0usize);
    for (x, y, f) in fur.enumerate_pixels() {
        let (f, s) = (rgb(f), rgb(skin.get_pixel(x, y)));
        if !coloured(s) || !coloured(f) || f == s {
            continue;
        }
        over += 1;
        if (f[2] > f[0]) == (s[2] > s[0]) {
            same += 1;
        }
        if x < fur.width() / 2 {
            left += 1;
            blue_left += (s[2] > s[0]) as usize;
        }
    }
    println!("transformed texture: {same} of {over} fur px of the half under them; bare left half blue: {blue_left} of {left}");
    assert!(over > 2000, "{over} fur px over the quad");
    assert!(
        blue_left * 10 > left * 9,
        "the bare quad is not transformed"
    );
    assert!(
        same * 100 > over * 97,
        "the fur is not the colour under it: {same} of {over} px"
    );
}

/// The scene of the shadow test: a white ground under the model, the viewer's sun casting a
/// shadow map onto it, the camera above; `cast` says which meshes cast (`'all'`, `'skin'`,
/// `'none'`) and `stock` drops the port's shadow materials (three's own depth materials cast the
/// fur's shells as they are in the file: undisplaced, opaque).
fn shadow_scene(cast: &str, stock: bool, then: &str) -> String {
    format!(
        "const T = v.THREE, r = v.state.frame.radius, c = v.state.frame.centre;
    v.renderer.shadowMap.enabled = true;
    const sun = v.scene.children.find((o) => o.isDirectionalLight);
    sun.castShadow = true;
    Object.assign(sun.shadow.camera, {{ left: -2 * r, right: 2 * r, top: 2 * r, bottom: -2 * r, near: 0.01, far: 16 * r }});
    sun.shadow.camera.updateProjectionMatrix();
    sun.shadow.mapSize.set(1024, 1024);
    const ground = new T.Mesh(new T.PlaneGeometry(12 * r, 12 * r), new T.MeshStandardMaterial({{ color: 0xffffff, roughness: 1 }}));
    ground.rotation.x = -Math.PI / 2;
    ground.position.set(c.x, c.y - 0.6 * r, c.z);
    ground.receiveShadow = true;
    v.scene.add(ground);
    const fur = new Set(v.state.fur.meshes);
    v.state.root.traverse((o) => {{ if (o.isMesh) {{ o.castShadow = '{cast}' === 'all' || ('{cast}' === 'skin' && !fur.has(o)); o.receiveShadow = false; }} }});
    if ({stock}) for (const m of fur) {{ m.customDepthMaterial = undefined; m.customDistanceMaterial = undefined; }}
    v.setCamera(0, 70, 5 * r);
    {then}"
    )
}

/// The pixels a shadow darkens on the ground the model covers in none of the `lit` frames (the
/// same frames without any shadow): a tenth darker than the first. The shadow is lit by the sky
/// alone: measured 0.75 of the sunlit ground.
fn shadow_mask(img: &image::RgbaImage, lit: &[image::RgbaImage]) -> Vec<bool> {
    img.enumerate_pixels()
        .map(|(x, y, s)| {
            let ground = lit.iter().all(|l| luma(l.get_pixel(x, y)) > 0.85);
            ground && luma(s) < 0.9 * luma(lit[0].get_pixel(x, y))
        })
        .collect()
}

/// How many pixels are in one mask and not the other.
fn mask_changes(a: &[bool], b: &[bool]) -> usize {
    a.iter().zip(b).filter(|(x, y)| x != y).count()
}

fn count(mask: &[bool]) -> usize {
    mask.iter().filter(|&&b| b).count()
}

/// The fur casts its own shadow, displaced and covered as it is drawn (issue 24): three's shadow
/// map gets the port's depth material, with the fur's motion and coverage. Against three's own
/// depth material (the control, which casts the file's shells undisplaced and opaque):
/// - with the density at 0 (no fur drawn) the port's shadow is the bare skin's, the stock one
///   is still the fur's outline;
/// - strong gravity moves the port's shadow, not the stock one;
/// - the fur's shadow reaches past the skin's.
///
/// Measured (SwiftShader, 384 px): shadow pixels skin 7056, fur 7511, fur at density 0 7073
/// (stock 8671); gravity at 8 fur lengths changes 161 of the port's shadow pixels and none of
/// the stock one's.
#[test]
fn three_port_fur_casts_its_displaced_shadow() {
    let Some((tools, case)) = start("fur_shadow") else {
        return;
    };
    let dir = case.dir();
    let model = dir.join("demo.glb");
    furbake_ok(&["bake", "--quiet", "-o", model.to_str().unwrap()]);
    let length = extras(&model)["length"].as_f64().unwrap();
    let q = [
        ("light", "180,50"),
        ("skin", "furbake"),
        ("animation", "none"),
        ("size", "384x384"),
    ];
    let gravity = format!("v.setParam('gravity_force', {});", 8.0 * length);
    let bare = "v.setParam('density', 0);";
    let plan = [
        ("lit", shadow_scene("none", false, "")),
        ("lit_gravity", shadow_scene("none", false, &gravity)),
        ("skin", shadow_scene("skin", false, "")),
        ("fur", shadow_scene("all", false, "")),
        ("fur_bare", shadow_scene("all", false, bare)),
        ("fur_gravity", shadow_scene("all", false, &gravity)),
        ("stock", shadow_scene("all", true, "")),
        ("stock_bare", shadow_scene("all", true, bare)),
        ("stock_gravity", shadow_scene("all", true, &gravity)),
    ];
    let shots: Vec<Shot> = plan.iter().map(|(n, s)| shot(n, &q, s)).collect();
    let port = run_port(&tools, &model, &shots, dir);
    let lit = [port.image("lit"), port.image("lit_gravity")];
    let m = |name: &str| shadow_mask(&port.image(name), &lit);
    let (skin, fur, fur_bare, fur_gravity) = (m("skin"), m("fur"), m("fur_bare"), m("fur_gravity"));
    let (stock, stock_bare, stock_gravity) = (m("stock"), m("stock_bare"), m("stock_gravity"));
    let n = |x: &[bool]| count(x) as f64;
    println!(
        "shadow px: skin {}, fur {}, fur bare {}, stock {}, stock bare {}; changed by gravity: port {}, stock {}",
        n(&skin), n(&fur), n(&fur_bare), n(&stock), n(&stock_bare),
        mask_changes(&fur, &fur_gravity), mask_changes(&stock, &stock_gravity)
    );
    assert!(n(&skin) > 2000.0, "the skin casts a shadow on the ground");
    assert!(
        n(&fur) > n(&skin) * 1.03,
        "the fur's shadow reaches past the skin's"
    );
    assert!(
        (n(&fur_bare) - n(&skin)).abs() < n(&skin) * 0.01,
        "no fur drawn, no fur shadow: {} against the skin's {}",
        n(&fur_bare),
        n(&skin)
    );
    assert!(
        n(&stock_bare) > n(&skin) * 1.03,
        "control: three's own depth material casts the invisible fur's shells"
    );
    assert!(
        mask_changes(&fur, &fur_gravity) as f64 > 0.01 * n(&fur),
        "strong gravity moves the fur's shadow"
    );
    assert!(
        (mask_changes(&stock, &stock_gravity) as f64) < 0.002 * n(&stock),
        "control: the stock shadow does not follow the displacement"
    );
}

/// Pixels whose RGB differs by more than `threshold` (summed over the channels).
fn differing(a: &image::RgbaImage, b: &image::RgbaImage, threshold: i32) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| {
            (0..3)
                .map(|c| (p[c] as i32 - q[c] as i32).abs())
                .sum::<i32>()
                > threshold
        })
        .count()
}

#[test]
fn three_port_wind_sways_with_time_as_the_reference_and_growth_zero_is_the_bare_skin() {
    let Some((tools, case)) = start("wind_growth") else {
        return;
    };
    let dir = case.dir();
    let model = dir.join("demo_strands.glb");
    furbake_ok(&[
        "bake",
        "--noise",
        "strands",
        "--quiet",
        "-o",
        model.to_str().unwrap(),
    ]);
    let length = extras(&model)["length"]
        .as_f64()
        .expect("extras.furbake.length");
    // A steady wind blowing down (no gusts: phase 0) is gravity's offset with
    // g = strength * wind_gust(0), by the CPU reference.
    let strength = 1.5 * length;
    let g = strength * furbake_core::technique::wind_gust(0.0) as f64;
    let still = "v.setParam('gravity_force', 0);";
    let steady = format!(
        "{still} v.setParam('wind_direction', [0, -1, 0]); v.setParam('wind_strength', {strength}); \
         v.setParam('wind_gust_hz', 0); v.state.fur.setTime(1.7);"
    );
    let gusty = |t: f32| {
        format!(
            "{still} v.setParam('wind_direction', [1, 0, 0]); v.setParam('wind_strength', {strength}); \
             v.setParam('wind_gust_hz', 0.5); v.setParam('wind_turbulence_scale', 0.5); \
             v.state.fur.setTime({t});"
        )
    };
    let base: Vec<(&'static str, &str)> = vec![
        ("camera", "0,0"),
        ("skin", "furbake"),
        ("animation", "none"),
    ];
    let mut shots = vec![
        shot("calm", &base, still),
        shot(
            "calm_later",
            &base,
            &format!("{still} v.state.fur.setTime(1.4);"),
        ),
        shot("steady", &base, &steady),
        shot(
            "gravity",
            &base,
            &format!("v.setParam('gravity_force', {g});"),
        ),
        // 1.4 s: the gust factor 0.816 at 0 s falls to 0.419 (the viewer's picture test).
        shot("gust_0", &base, &gusty(0.0)),
        shot("gust_later", &base, &gusty(1.4)),
        shot("gust_0_again", &base, &gusty(0.0)),
        shot(
            "grown_0",
            &base,
            &format!("{still} v.setParam('growth', 0);"),
        ),
        shot("skin_only", &base, SKIN_ONLY),
    ];
    for s in &mut shots {
        s.query.push(("size", size_arg()));
    }
    let port = run_port(&tools, &model, &shots, dir);
    let img = |n: &str| port.image(n);
    let moved = differing(&img("calm"), &img("steady"), 6);
    let vs_reference = differing(&img("steady"), &img("gravity"), 6);
    let swayed = differing(&img("gust_0"), &img("gust_later"), 6);
    println!(
        "wind vs none: {moved} px; vs the reference's gravity: {vs_reference} px; gust 0 s vs 1.4 s: {swayed} px"
    );
    // The wind moves the fur as far as the reference's gravity: the pictures differ only
    // where a pixel's coverage sits on an edge, since a GPU's sin may be off by 2^-11
    // (measured: 12 px, against 28602 px moved; held to under 0.5 % of the moved pixels).
    // And it changes with time only when it blows.
    assert!(moved > 100, "{moved}");
    assert!(vs_reference * 200 < moved, "{vs_reference} of {moved}");
    assert!(swayed > 50, "{swayed}");
    assert_eq!(differing(&img("calm"), &img("calm_later"), 0), 0, "calm");
    assert_eq!(
        differing(&img("gust_0"), &img("gust_0_again"), 0),
        0,
        "deterministic"
    );
    assert_eq!(
        differing(&img("grown_0"), &img("skin_only"), 0),
        0,
        "growth 0: bare skin"
    );
}

#[test]
fn three_port_combed_windy_half_grown_fur_matches_the_viewer() {
    let Some((tools, case)) = start("groomed") else {
        return;
    };
    let dir = case.dir();
    // Combed sideways at bake time (the file's `_FUR` and `POSITION`), then a steady wind down
    // and half the length at run time (shader parameters), so every part of the groom shows
    // in a front view.
    let combed = bake(dir, "combed.glb", &COMBED_SIDEWAYS);
    let upright = bake(dir, "upright.glb", &["--noise", "strands"]);
    let length = extras(&combed)["length"]
        .as_f64()
        .expect("extras.furbake.length");
    let strength = length;
    let script = format!(
        "v.setParam('wind_direction', [0, -1, 0]); v.setParam('wind_strength', {strength}); \
         v.setParam('wind_gust_hz', 0); v.setParam('growth', 0.5);"
    );
    let size = size_arg();
    let base: Vec<(&'static str, &str)> = vec![
        ("camera", "0,0"),
        ("skin", "furbake"),
        ("animation", "none"),
        ("size", &size),
    ];
    let shots = [shot("groomed", &base, &script), shot("calm", &base, "")];
    let port = run_port(&tools, &combed, &shots, dir);
    let groom = groom_settings(strength);
    let mut args = vec!["--camera", "0,0"];
    for s in &groom {
        args.extend(["--set", s.as_str()]);
    }
    let v = assert_matches_view(
        "combed, steady wind, growth 0.5",
        &port,
        "groomed",
        &combed,
        &args,
    );
    // Controls, each outside the thresholds: the port's combed file calm and at full length,
    // and the same run-time groom on the uncombed file.
    assert_differs("combed, calm, full length", &port.image("calm"), &v);
    let upright_view = view(&upright, dir, "upright", &args).expect("furbake view renders");
    assert_differs("uncombed", &upright_view, &v);
}

/// Linear light of a byte (sRGB decode).
fn srgb_to_linear(b: u8) -> f64 {
    let x = b as f64 / 255.0;
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// The light the fins add outside the skin: the sum, over pixels farther than 2 px from the
/// skin-only render's silhouette, of each pixel's linear luminance above the clear colour's.
fn light_outside(img: &image::RgbaImage, skin: &image::RgbaImage) -> f64 {
    let (w, h) = img.dimensions();
    let m = mask(skin);
    let at = |x: i32, y: i32| {
        x >= 0 && y >= 0 && x < w as i32 && y < h as i32 && m[(y * w as i32 + x) as usize]
    };
    let near =
        |x: u32, y: u32| (-2..=2).any(|dy| (-2..=2).any(|dx| at(x as i32 + dx, y as i32 + dy)));
    let lum = |p: &image::Rgba<u8>| {
        0.2126 * srgb_to_linear(p[0])
            + 0.7152 * srgb_to_linear(p[1])
            + 0.0722 * srgb_to_linear(p[2])
    };
    let bg = lum(img.get_pixel(0, 0));
    img.enumerate_pixels()
        .filter(|(x, y, _)| !near(*x, *y))
        .map(|(_, _, p)| (lum(p) - bg).max(0.0))
        .sum()
}

/// Fins blend in linear light, as in `furbake view`: the light the fins-only view adds outside
/// the skin is the viewer's within 10 %. The control is three.js's default canvas
/// (`blending=srgb`), which blends the shader's sRGB bytes: a faint fin fragment of alpha a
/// shows about a^2.2 of its light, and the fins come out far fainter.
#[test]
fn three_port_fins_blend_in_linear_light_as_in_the_viewer() {
    let Some((tools, case)) = start("fins_linear") else {
        return;
    };
    let dir = case.dir();
    let model = bake(dir, "fins.glb", &["--noise", "strands", "--fins"]);
    let q = |extra: &[(&'static str, &'static str)]| {
        let mut v = vec![
            ("camera", "30,15"),
            ("skin", "furbake"),
            ("fins", "only"),
            ("size", "512x384"),
        ];
        v.extend_from_slice(extra);
        v
    };
    let shots = [
        shot("fins", &q(&[]), ""),
        shot("fins_srgb", &q(&[("blending", "srgb")]), ""),
        shot("skin", &q(&[]), SKIN_ONLY),
    ];
    let port = run_port(&tools, &model, &shots, dir);
    assert_eq!(
        port.shot("fins")["describe"]["linearBlending"],
        true,
        "Chromium gives the page an sRGB drawing buffer"
    );
    assert_eq!(port.shot("fins_srgb")["describe"]["linearBlending"], false);
    let Some(v) = view(
        &model,
        dir,
        "fins",
        &["--camera", "30,15", "--fins", "only"],
    ) else {
        return;
    };
    let skin = port.image("skin");
    let viewer = light_outside(&v, &skin);
    let linear = light_outside(&port.image("fins"), &skin) / viewer;
    let srgb = light_outside(&port.image("fins_srgb"), &skin) / viewer;
    println!(
        "fins' light outside the skin against furbake view's ({viewer:.1}): linear blending {linear:.3}, sRGB bytes (control) {srgb:.3}"
    );
    assert!(viewer > 20.0, "the viewer's fins show: {viewer}");
    assert!(
        (linear - 1.0).abs() < 0.1,
        "the port's fins carry the viewer's light: {linear:.3} of it"
    );
    assert!(
        (srgb - 1.0).abs() >= 0.1,
        "control: blending sRGB bytes passes the fin check ({srgb:.3}): the check cannot fail"
    );
    assert_agrees("fins only, linear blending", &port.image("fins"), &v);
}

#[test]
fn three_port_looks_at_16_shells_as_the_viewer_does() {
    // README "The look does not change with the shell count", in the port: a whole-object
    // front view of the demo sphere at 16 and 128 shells, both noise kinds, the fur's coverage
    // and mean colour measured as the viewer's study test does (`furbake_study::look`), in the
    // port and in `furbake view` (its skin alone: growth 0).
    let Some((tools, case)) = start("shell_count_look") else {
        return;
    };
    let dir = case.dir();
    let size = "128x128";
    let q: Vec<(&'static str, &str)> = vec![
        ("camera", "0,0"),
        ("skin", "furbake"),
        ("animation", "none"),
        ("size", size),
    ];
    let looks_of = |renders: &[(image::RgbaImage, image::RgbaImage)]| {
        let (densest, skin) = &renders[1];
        let bg = skin.get_pixel(0, 0);
        let mask = look::object_mask(skin, densest, [bg[0], bg[1], bg[2]]);
        let looks: Vec<look::Look> = renders
            .iter()
            .map(|(f, s)| look::look(f, s, &mask))
            .collect();
        assert!(looks[1].coverage > 0.2, "the fur covers the sphere");
        looks
    };
    for kind in ["classic", "strands"] {
        let (mut port, mut viewer) = (Vec::new(), Vec::new());
        // The last is the control: 16 shells authored as a 16-shell look, each shell at the
        // full alpha of the fit, as before the slab opacity.
        for (name, n, reference) in [
            ("16", "16", "32"),
            ("128", "128", "32"),
            ("control", "16", "16"),
        ] {
            let args = [
                "--noise",
                kind,
                "--shells",
                n,
                "--reference-shells",
                reference,
            ];
            let model = bake(dir, &format!("{kind}_{name}.glb"), &args);
            let shots = [shot("fur", &q, ""), shot("skin", &q, SKIN_ONLY)];
            let sub = dir.join(format!("{kind}_{name}"));
            std::fs::create_dir_all(&sub).unwrap();
            let p = run_port(&tools, &model, &shots, &sub);
            port.push((p.image("fur"), p.image("skin")));
            let v = |what: &str, extra: &[&str]| {
                let png = sub.join(format!("view_{what}.png"));
                render_with(&model, &png, size, &[&["--camera", "0,0"], extra].concat())
                    .expect("furbake view renders")
            };
            viewer.push((v("fur", &[]), v("skin", &["--set", "growth=0"])));
        }
        let (port, viewer) = (looks_of(&port), looks_of(&viewer));
        let change = |l: &[look::Look], i: usize| {
            let (dc, dm) = l[i].against(&l[1]);
            (dc * (l[i].coverage - l[1].coverage).signum(), dm)
        };
        let ((pc, pm), (vc, vm)) = (change(&port, 0), change(&viewer, 0));
        println!(
            "{kind}, 16 shells against 128: the port's coverage {:+.1} %, mean colour {:.1} % off; \
             the viewer's {:+.1} %, {:.1} %",
            100.0 * pc, 100.0 * pm, 100.0 * vc, 100.0 * vm
        );
        // The port changes with the shell count as the viewer does (to 2.5 points: two
        // rasterisers' strand edges), and the classic look holds to the study's tolerance.
        assert!(
            (pc - vc).abs() < 0.025 && (pm - vm).abs() < 0.025,
            "{kind}: port and viewer differ"
        );
        if kind == "classic" {
            assert!(
                pc.abs() <= look::TOLERANCE && pm <= look::TOLERANCE,
                "{kind}: the look changes"
            );
        }
        let (cc, cm) = change(&port, 2);
        println!(
            "{kind} control: coverage {:+.1} %, mean colour {:.1} % off",
            100.0 * cc,
            100.0 * cm
        );
        assert!(
            cc.abs() > look::TOLERANCE || cm > look::TOLERANCE,
            "{kind}: the control is within the tolerance: the measure cannot fail"
        );
    }
}
