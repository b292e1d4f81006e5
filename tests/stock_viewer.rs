//! Stock-viewer test: a glTF renderer that is not ours (three.js's stock `GLTFLoader` and
//! `MeshStandardMaterial`, no custom shader, in headless Chromium on SwiftShader) must show
//! strands, not stacked opaque sheets (FORMAT.md, "Stock-viewer fallback"), in each part's own
//! colour (FORMAT.md v2 "Colour": COLOR_0 carries it; the fur material's factor is white).
//!
//! Each case bakes with the binary into a temp dir and renders four images with
//! `tests/stock/render.mjs` (512 px, orthographic camera, pure blue background, no antialiasing):
//!
//! - `stock`: the file as any three.js app shows it;
//! - `skin`: the fur primitive hidden: gives the skin silhouette;
//! - `opaque`: control: the fur material forced to alphaMode OPAQUE, every shell a solid sheet;
//! - `nofade`: control: COLOR_0 ignored, as if the bake had no per-shell alpha fade.
//!
//! The **band** is the ring of pixels outside the skin silhouette within the fur length
//! (`length * px_per_unit`, from `render.json`) of it, measured with an exact Euclidean distance
//! transform of the skin mask, so it works for the sphere and for the Fox alike. Only fur can
//! cover a band pixel. The band is cut into three equal bins by distance from the skin (root,
//! middle, tip). "Shows strands" ([`shows_strands`]) means: the band is partially covered (neither
//! ~0 % nor ~100 %), the coverage falls from bin to bin (strands taper and thin out), and the tip
//! bin is sparse. On top, the stock render's coverage falls pixel by pixel from the skin, reaches a
//! minimum fraction of the fur length, is fur-coloured and stays inside the outer shell. The
//! OPAQUE control must cover the whole band out to the outer shell, and both controls must fail
//! the predicate, so the test can fail. Every tolerance is a named constant below, with its reason;
//! each test prints its measured statistics (`-- --nocapture`).
//!
//! Colour: the demo's fur has its material's hue and turns grey without vertex colours; the
//! Fox's fur alone (mode `only:fox_material`) shows its texture's pale chest and tail tip, which
//! a one-colour bake (`--fur-colour`, the control) lacks; the fur of each of the shared alien's
//! materials, alone, has that material's hue (or stays grey), and the one-colour control turns
//! the crystal fur orange.
//!
//! `--compress` (EXT_meshopt_compression): with three's MeshoptDecoder registered, as a three.js
//! app registers it, the compressed sphere draws as the plain bake, pixel for pixel.
//!
//! Needs Chromium and node + three (`bash tests/stock/setup.sh`). Without them each test prints
//! why and passes (skips), unless `FURBAKE_REQUIRE_STOCK=1`, where it fails. Set
//! `FURBAKE_STOCK_OUT=DIR` to keep the renders (DIR/<case>/<mode>.png, render.json).
//! Run: `FURBAKE_REQUIRE_STOCK=1 cargo test --test stock_viewer -- --nocapture`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

use common::colour::{
    assert_fur_colour, hue_distance, hue_saturation, linear_to_srgb8, material_factors,
    pale_and_orange, MAX_HUE_ERROR,
};
use common::{repo_root, Browser};

/// One Chromium at a time: SwiftShader is CPU-bound and the CI machine has 2 cores.
static CHROMIUM: Mutex<()> = Mutex::new(());

/// A band pixel counts as covered when a channel differs from the background by more than this
/// (the background is exact: no antialiasing, nothing blends over it but fur).
const COVER_TOLERANCE: i32 = 24;

/// Band pixels closer than this (px) to the fur's outer radius are left out: the outer shell's
/// rasterised silhouette is within ~1 px of `length * px_per_unit`, and the skin and shell
/// tessellations are polygons, not circles.
const OUTER_SLACK_PX: f64 = 1.5;

/// Colour tolerance (8-bit) of the base-hue test.
const HUE_TOLERANCE: i32 = 8;

/// A covered pixel is "fur-coloured" unless its blue exceeds both red and green by more than
/// this (8-bit): the background is pure blue, and no shipped material is blue-dominated.
const BLUE_MARGIN: i32 = 32;

/// Coverage that still counts as "fur visible here" for the reach statistic.
const REACH_COVERAGE: f64 = 0.05;

/// Tolerances of the strands predicate (measured values are printed by every test and recorded
/// in `tests/stock/README.md`).
struct Tolerances {
    /// Band coverage must lie in this range: above it the band is "filled" (sheets), below it
    /// the fur is invisible.
    overall: (f64, f64),
    /// Root-bin coverage minus tip-bin coverage must be at least this (taper).
    min_taper: f64,
    /// Each bin's coverage must not exceed the previous bin's by more than this (noise).
    monotone_slack: f64,
    /// Tip-bin coverage must stay below this.
    max_tip: f64,
    /// The OPAQUE control must cover at least this fraction of the band.
    control_min: f64,
    /// The stock render's visible reach (fraction of the fur length) must be at least this.
    min_reach: f64,
}

/// The per-pixel coverage profile may rise by this much from one pixel to the next (noise).
const PROFILE_SLACK: f64 = 0.05;

const SPHERE: Tolerances = Tolerances {
    overall: (0.05, 0.85),
    min_taper: 0.15,
    monotone_slack: 0.0,
    max_tip: 0.6,
    control_min: 0.97,
    min_reach: 0.15,
};

/// The Fox: thin legs, ears and tail, concave regions whose band is partly covered by nearby fur,
/// and shells that do not cover the whole ring at sharp features: looser bounds.
const FOX: Tolerances = Tolerances {
    min_taper: 0.10,
    monotone_slack: 0.02,
    max_tip: 0.7,
    control_min: 0.85,
    ..SPHERE
};

/// The shared alien: boxes, whose shells cannot cover the ring round a corner (the OPAQUE
/// control covers ~0.7 of the band) and whose fur, without the COLOR_0 fade, still thins toward
/// the outer shell there: the tip and overall bounds tighter than the Fox's, the control's lower.
const ALIEN: Tolerances = Tolerances {
    overall: (0.05, 0.6),
    max_tip: 0.25,
    control_min: 0.6,
    ..FOX
};

struct Tools {
    node: PathBuf,
    chromium: PathBuf,
    script: PathBuf,
}

fn tools() -> Option<Tools> {
    const WHAT: &str = "stock-viewer";
    const SETUP: &str = "tests/stock/setup.sh";
    let Browser { node, chromium } = common::browser(WHAT, SETUP)?;
    let stock = repo_root().join("tests/stock");
    if !stock
        .join("node_modules/three/build/three.module.js")
        .is_file()
    {
        let why = "three.js is not installed in tests/stock (npm ci there)";
        return common::browser_unavailable(WHAT, why, SETUP);
    }
    Some(Tools {
        node,
        chromium,
        script: stock.join("render.mjs"),
    })
}

fn bake(out: &Path, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_furbake"))
        .arg("bake")
        .args(args)
        .arg("-o")
        .arg(out)
        .arg("-q")
        .output()
        .expect("run furbake");
    assert!(
        o.status.success(),
        "furbake bake {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The render modes the test asks for (see `tests/stock/viewer.js`).
const MODES: [&str; 4] = ["stock", "skin", "opaque", "nofade"];

struct Render {
    info: serde_json::Value,
    /// The clear colour (render.json `background`), sRGB.
    background: [i32; 3],
    /// The modes rendered and their images, in order.
    modes: Vec<String>,
    images: Vec<image::RgbaImage>,
}

impl Render {
    fn image(&self, mode: &str) -> &image::RgbaImage {
        &self.images[self
            .modes
            .iter()
            .position(|m| m == mode)
            .unwrap_or_else(|| panic!("mode {mode} was not rendered"))]
    }

    /// Whether `p` shows something: a channel is off the background by more than
    /// [`COVER_TOLERANCE`].
    fn covers(&self, p: &image::Rgba<u8>) -> bool {
        (0..3).any(|c| (p.0[c] as i32 - self.background[c]).abs() > COVER_TOLERANCE)
    }
}

/// The file name `render.mjs` writes a mode's picture to.
fn mode_file(mode: &str) -> String {
    let stem: String = mode
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{stem}.png")
}

/// Render size in pixels: 512, or `FURBAKE_STOCK_SIZE` (the tolerances are set at 512).
fn render_size() -> u32 {
    std::env::var("FURBAKE_STOCK_SIZE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(512)
}

/// Renders `modes` with `tests/stock/render.mjs` (`MODES` for the strands check; `only:NAME`
/// shows the fur of the parts whose skin material is NAME, alone).
fn render_modes(
    tools: &Tools,
    glb: &Path,
    dir: &Path,
    view: &str,
    size: u32,
    modes: &[&str],
) -> Render {
    let _one = CHROMIUM.lock().unwrap_or_else(|e| e.into_inner());
    let o = Command::new(&tools.node)
        .arg(&tools.script)
        .arg(glb)
        .args(["--out".as_ref(), dir.as_os_str()])
        .args([
            "--size",
            &size.to_string(),
            "--modes",
            &modes.join(","),
            "--view",
            view,
        ])
        .arg("--chromium")
        .arg(&tools.chromium)
        .output()
        .expect("run node tests/stock/render.mjs");
    assert!(
        o.status.success(),
        "render.mjs failed ({}):\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let info: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("render.json")).expect("render.json"))
            .expect("render.json is JSON");
    let images = modes
        .iter()
        .map(|m| {
            image::open(dir.join(mode_file(m)))
                .expect("render PNG")
                .to_rgba8()
        })
        .collect();
    let bg = info["background"]
        .as_array()
        .expect("render.json background");
    let background = [0, 1, 2].map(|c| bg[c].as_i64().expect("a background byte") as i32);
    Render {
        info,
        background,
        modes: modes.iter().map(|m| m.to_string()).collect(),
        images,
    }
}

/// Exact squared Euclidean distance transform (Felzenszwalb & Huttenlocher) of `seed` pixels.
fn distance_sq(w: usize, h: usize, seed: &[bool]) -> Vec<f64> {
    const INF: f64 = 1e20;
    fn pass(f: &[f64], d: &mut [f64]) {
        let n = f.len();
        let mut v = vec![0usize; n];
        let mut z = vec![0f64; n + 1];
        let mut k = 0usize;
        z[0] = f64::NEG_INFINITY;
        z[1] = f64::INFINITY;
        let sep = |p: usize, q: usize| {
            ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64))
        };
        for q in 1..n {
            let mut s = sep(v[k], q);
            while s <= z[k] {
                k -= 1; // z[0] = -inf stops this at k = 0
                s = sep(v[k], q);
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
        k = 0;
        for (q, dq) in d.iter_mut().enumerate() {
            while z[k + 1] < q as f64 {
                k += 1;
            }
            let p = v[k];
            *dq = (q as f64 - p as f64).powi(2) + f[p];
        }
    }
    let mut g: Vec<f64> = seed.iter().map(|&s| if s { 0.0 } else { INF }).collect();
    let mut col = vec![0f64; h];
    let mut out = vec![0f64; h];
    for x in 0..w {
        for y in 0..h {
            col[y] = g[y * w + x];
        }
        pass(&col, &mut out);
        for y in 0..h {
            g[y * w + x] = out[y];
        }
    }
    let mut row = vec![0f64; w];
    let mut res = vec![0f64; w];
    for y in 0..h {
        row.copy_from_slice(&g[y * w..(y + 1) * w]);
        pass(&row, &mut res);
        g[y * w..(y + 1) * w].copy_from_slice(&res);
    }
    g
}

/// How one render covers the fur band.
#[derive(Debug)]
struct Coverage {
    /// Covered fraction of the band.
    overall: f64,
    /// Covered fraction per bin: root, middle, tip third of the band.
    bins: [f64; 3],
    /// Covered fraction per whole pixel of distance from the skin (index = floor(distance);
    /// index 0 is empty: a pixel outside the skin is at least 1 px from it).
    profile: Vec<f64>,
    /// Visible reach: the largest profile distance with coverage >= `REACH_COVERAGE`, as a
    /// fraction of the fur length.
    reach: f64,
    /// Farthest covered pixel from the skin (px).
    farthest_px: f64,
    /// Fraction of the pixels farther than `length + 3 px` from the skin that are covered
    /// (must be ~0: nothing outside the outer shell).
    outside: f64,
    /// Of the covered band pixels, the fraction that is fur-coloured: not blue-dominated (blue
    /// at most [`BLUE_MARGIN`] above both red and green), i.e. not the background's hue.
    fur_coloured: f64,
    /// Of the covered band pixels, the fraction with the base colour's hue (`[0.8, 0.5, 0.3]`,
    /// orange-brown): `r >= g >= b` within `HUE_TOLERANCE`.
    base_hue: f64,
    /// Mean sRGB colour (0..255) of the covered band pixels.
    mean_rgb: [f64; 3],
}

#[derive(Debug)]
struct BandStats {
    /// Fur length in pixels (`length * world scale * px_per_unit`).
    length_px: f64,
    /// Band pixels (outside the skin, within `length_px - OUTER_SLACK_PX` of it).
    band_pixels: usize,
    /// The file as three.js shows it.
    stock: Coverage,
    /// Control: fur alphaMode forced OPAQUE (stacked sheets).
    opaque: Coverage,
    /// Control: COLOR_0 ignored (no per-shell alpha fade).
    nofade: Coverage,
}

fn band_stats(r: &Render) -> BandStats {
    let length_px = r.info["fur_length_px"]
        .as_f64()
        .expect("render.json fur_length_px");
    let skin_img = r.image("skin");
    let (w, h) = (skin_img.width() as usize, skin_img.height() as usize);
    let covered =
        |img: &image::RgbaImage| -> Vec<bool> { img.pixels().map(|p| r.covers(p)).collect() };
    let skin = covered(skin_img);
    assert!(skin.iter().any(|&s| s), "the skin render is empty");
    assert!(
        !skin[0] && !skin[w - 1] && !skin[(h - 1) * w],
        "the skin touches the image corners: framing is wrong"
    );
    let dist: Vec<f64> = distance_sq(w, h, &skin)
        .into_iter()
        .map(f64::sqrt)
        .collect();
    let limit = length_px - OUTER_SLACK_PX;
    let nprof = length_px.ceil() as usize + 4;
    let bin_of = |d: f64| ((d / limit * 3.0) as usize).min(2);
    let (mut band, mut bins_n, mut prof_n, mut far_n) =
        (0usize, [0usize; 3], vec![0usize; nprof], 0usize);
    for i in 0..w * h {
        if skin[i] {
            continue;
        }
        prof_n[(dist[i] as usize).min(nprof - 1)] += 1;
        if dist[i] > length_px + 3.0 {
            far_n += 1;
        } else if dist[i] <= limit {
            band += 1;
            bins_n[bin_of(dist[i])] += 1;
        }
    }
    assert!(
        band > 100,
        "the fur band has only {band} pixels: framing or fur length is wrong"
    );
    let frac = |a: usize, n: usize| if n == 0 { 0.0 } else { a as f64 / n as f64 };
    let coverage = |mode: &str| -> Coverage {
        let img = r.image(mode);
        let cov = covered(img);
        let px = img.as_raw();
        let (mut c, mut bins, mut prof, mut far, mut farthest, mut fur, mut hue) = (
            0usize,
            [0usize; 3],
            vec![0usize; nprof],
            0usize,
            0f64,
            0usize,
            0usize,
        );
        let mut sum = [0f64; 3];
        for i in 0..w * h {
            if skin[i] || !cov[i] {
                continue;
            }
            let d = dist[i];
            farthest = farthest.max(d);
            prof[(d as usize).min(nprof - 1)] += 1;
            if d > length_px + 3.0 {
                far += 1;
            } else if d <= limit {
                c += 1;
                bins[bin_of(d)] += 1;
                let (r_, g_, b_) = (px[i * 4] as i32, px[i * 4 + 1] as i32, px[i * 4 + 2] as i32);
                fur += (b_ <= r_.max(g_) + BLUE_MARGIN) as usize;
                hue += (r_ + HUE_TOLERANCE >= g_ && g_ + HUE_TOLERANCE >= b_) as usize;
                for (k, v) in [r_, g_, b_].into_iter().enumerate() {
                    sum[k] += v as f64;
                }
            }
        }
        let profile: Vec<f64> = (0..nprof).map(|p| frac(prof[p], prof_n[p])).collect();
        let reach = (1..nprof)
            .filter(|&p| profile[p] >= REACH_COVERAGE)
            .max()
            .unwrap_or(0) as f64
            / length_px;
        Coverage {
            overall: frac(c, band),
            bins: [0, 1, 2].map(|b| frac(bins[b], bins_n[b])),
            profile,
            reach,
            farthest_px: farthest,
            outside: frac(far, far_n),
            fur_coloured: frac(fur, c),
            base_hue: frac(hue, c),
            mean_rgb: sum.map(|v| v / c.max(1) as f64),
        }
    };
    BandStats {
        length_px,
        band_pixels: band,
        stock: coverage("stock"),
        opaque: coverage("opaque"),
        nofade: coverage("nofade"),
    }
}

/// The strands predicate on one render's band coverage: overall coverage and its three bins.
fn shows_strands(c: &Coverage, t: &Tolerances) -> Result<(), String> {
    let (overall, bins) = (c.overall, c.bins);
    if !(overall >= t.overall.0 && overall <= t.overall.1) {
        return Err(format!(
            "band coverage {overall:.3} outside {:?} (0: no fur; ~1: solid sheets)",
            t.overall
        ));
    }
    if bins[1] > bins[0] + t.monotone_slack || bins[2] > bins[1] + t.monotone_slack {
        return Err(format!(
            "coverage does not fall with distance from the skin: {bins:.3?}"
        ));
    }
    if bins[0] - bins[2] < t.min_taper {
        return Err(format!(
            "no taper: root {:.3} - tip {:.3} < {}",
            bins[0], bins[2], t.min_taper
        ));
    }
    if bins[2] > t.max_tip {
        return Err(format!(
            "tip bin {:.3} > {} (tips should be sparse)",
            bins[2], t.max_tip
        ));
    }
    Ok(())
}

fn keep_modes(case: &str, dir: &Path, modes: &[&str]) {
    if let Some(out) = std::env::var_os("FURBAKE_STOCK_OUT") {
        let dst = PathBuf::from(out).join(case);
        std::fs::create_dir_all(&dst).expect("create FURBAKE_STOCK_OUT");
        for m in modes {
            std::fs::copy(dir.join(mode_file(m)), dst.join(mode_file(m))).expect("copy render");
        }
        std::fs::copy(dir.join("render.json"), dst.join("render.json")).expect("copy render.json");
    }
}

/// Bakes, renders (the `extra` modes too) and checks a case against `t`; the statistics and
/// the render.
fn check(
    case: &str,
    tools: &Tools,
    input: Option<&Path>,
    bake_args: &[&str],
    view: &str,
    t: &Tolerances,
    extra: &[&str],
) -> (BandStats, Render) {
    let tmp = tempfile::tempdir().expect("temp dir");
    let glb = tmp.path().join(format!("{case}.glb"));
    let mut args: Vec<&str> = Vec::new();
    let input_s;
    if let Some(p) = input {
        input_s = p.to_string_lossy().into_owned();
        args.push(&input_s);
    }
    args.extend_from_slice(bake_args);
    bake(&glb, &args);
    let dir = tmp.path().join("render");
    let size = render_size();
    let modes: Vec<&str> = MODES.iter().chain(extra).copied().collect();
    let r = render_modes(tools, &glb, &dir, view, size, &modes);
    keep_modes(case, &dir, &modes);

    // The renderer is stock: the loader's own materials, MASK as alphaTest, COLOR_0 as vertex colours.
    for m in r.info["fur_materials"].as_array().expect("fur_materials") {
        assert_eq!(
            m["type"], "MeshStandardMaterial",
            "{case}: fur material is not stock: {m}"
        );
        assert_eq!(m["isShaderMaterial"], false, "{case}: {m}");
        assert_eq!(
            m["vertexColors"], true,
            "{case}: COLOR_0 not used as vertex colours: {m}"
        );
        assert_eq!(
            m["hasMap"], true,
            "{case}: noise texture not used as baseColor map: {m}"
        );
        assert!(
            m["alphaTest"].as_f64().unwrap() > 0.0,
            "{case}: fur not alpha-tested (MASK): {m}"
        );
        assert_eq!(m["transparent"], false, "{case}: {m}");
        // FORMAT.md v2 "Colour": the fur's colour is COLOR_0's; its material factor is white.
        let colour: Vec<f64> = m["colour"]
            .as_array()
            .expect("colour")
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(
            colour,
            [1.0, 1.0, 1.0],
            "{case}: the fur material's base colour factor is not white: {m}"
        );
    }
    assert_eq!(r.info["gl"]["webgl2"], true, "{case}: {}", r.info["gl"]);

    let s = band_stats(&r);
    let line = |name: &str, c: &Coverage| {
        println!(
            "stock_viewer {case} {name:>6}: band coverage {:.3}, bins [root, mid, tip] {:.3?}, visible reach {:.2} of \
             the length, farthest {:.1} px, outside {:.4}, fur-coloured {:.3}, base hue {:.3}, mean sRGB {:.0?}",
            c.overall, c.bins, c.reach, c.farthest_px, c.outside, c.fur_coloured, c.base_hue, c.mean_rgb
        );
        println!(
            "stock_viewer {case} {name:>6}: coverage per px from the skin (1, 2, ...) {:.2?}",
            &c.profile[1..]
        );
    };
    println!(
        "stock_viewer {case}: {size} px, view {view}, fur length {:.1} px, band {} px, render {} ms",
        s.length_px, s.band_pixels, r.info["wall_ms"]
    );
    line("stock", &s.stock);
    line("opaque", &s.opaque);
    line("nofade", &s.nofade);

    // The OPAQUE control covers the whole band (stacked sheets) out to the outer shell...
    assert!(
        s.opaque.overall >= t.control_min,
        "{case}: OPAQUE control covers only {:.3} of the band: {s:?}",
        s.opaque.overall
    );
    assert!(
        (s.opaque.farthest_px - s.length_px).abs() <= 3.0,
        "{case}: OPAQUE control reaches {:.1} px, the fur length is {:.1} px",
        s.opaque.farthest_px,
        s.length_px
    );
    // ...and, like the control without the COLOR_0 fade, is not mistaken for strands: the
    // predicate can fail.
    for (name, c) in [("OPAQUE", &s.opaque), ("no-fade", &s.nofade)] {
        assert!(
            shows_strands(c, t).is_err(),
            "{case}: the strands predicate accepts the {name} control: {s:?}"
        );
    }
    // The stock render shows strands: partial coverage, falling with the distance from the skin,
    // visible over a fair part of the length, nowhere outside the outer shell, in fur colours.
    if let Err(e) = shows_strands(&s.stock, t) {
        panic!("{case}: the stock render does not show strands: {e}\n{s:?}");
    }
    let reach_px = (s.stock.reach * s.length_px).round() as usize;
    for p in 1..reach_px {
        assert!(
            s.stock.profile[p + 1] <= s.stock.profile[p] + PROFILE_SLACK,
            "{case}: stock coverage rises from {p} px to {} px from the skin: {:.2?}",
            p + 1,
            s.stock.profile
        );
    }
    assert!(
        s.stock.reach >= t.min_reach,
        "{case}: fur visible only to {:.2} of its length (< {}): {s:?}",
        s.stock.reach,
        t.min_reach
    );
    assert!(
        s.stock.outside < 0.001,
        "{case}: the stock render covers pixels outside the fur: {s:?}"
    );
    assert!(
        s.stock.fur_coloured > 0.95,
        "{case}: covered band pixels are not fur-coloured: {s:?}"
    );
    (s, r)
}

#[test]
fn stock_threejs_demo_sphere_classic_shows_strands() {
    let Some(tools) = tools() else { return };
    check(
        "demo_classic",
        &tools,
        None,
        &["--noise", "classic"],
        "front",
        &SPHERE,
        &[],
    );
}

#[test]
fn stock_threejs_demo_sphere_strands_shows_strands() {
    let Some(tools) = tools() else { return };
    check(
        "demo_strands",
        &tools,
        None,
        &["--noise", "strands"],
        "front",
        &SPHERE,
        &[],
    );
}

#[test]
fn stock_threejs_fox_shows_strands() {
    let Some(fox) = common::fox_or_skip("stock_threejs_fox_shows_strands") else {
        return;
    };
    let Some(tools) = tools() else { return };
    check(
        "fox",
        &tools,
        Some(&fox),
        &["--length-rel", "0.02"],
        "side",
        &FOX,
        &[],
    );
}

/// Mean sRGB colour and count of every pixel of `img` that is not the background.
fn mean_covered(r: &Render, mode: &str) -> ([f64; 3], usize) {
    let (mut sum, mut n) = ([0f64; 3], 0usize);
    for p in r.image(mode).pixels() {
        if r.covers(p) {
            for (s, &v) in sum.iter_mut().zip(&p.0[..3]) {
                *s += v as f64;
            }
            n += 1;
        }
    }
    (sum.map(|v| v / n.max(1) as f64), n)
}

/// Every pixel of `img` that is not the background, sRGB.
fn covered_pixels(img: &image::RgbaImage, r: &Render) -> Vec<[i32; 3]> {
    img.pixels()
        .filter(|p| r.covers(p))
        .map(|p| [p.0[0] as i32, p.0[1] as i32, p.0[2] as i32])
        .collect()
}

/// A stock viewer multiplies the noise texture's RGB into the base colour, so the texture must
/// be grey (FORMAT.md) or the fur changes hue. This failed while strands noise stored data in RGB.
/// The demo's material is the default base colour, and with version 2 the fur's colour is
/// COLOR_0's (its material factor is white): without vertex colours the fur is grey.
#[test]
fn stock_threejs_fur_has_the_base_colour_hue() {
    let Some(tools) = tools() else { return };
    // The demo's skin material: the technique's default base colour (linear 0.8, 0.5, 0.3).
    let (want_hue, _) = hue_saturation(linear_to_srgb8([0.8, 0.5, 0.3]));
    for (case, kind) in [("hue_classic", "classic"), ("hue_strands", "strands")] {
        let (s, _) = check(
            case,
            &tools,
            None,
            &["--noise", kind],
            "front",
            &SPHERE,
            &[],
        );
        assert!(
            s.stock.base_hue > 0.95,
            "{case}: only {:.3} of the fur has the base colour's hue",
            s.stock.base_hue
        );
        let (hue, sat) = hue_saturation(s.stock.mean_rgb);
        let (_, grey) = hue_saturation(s.nofade.mean_rgb);
        println!(
            "{case}: mean fur hue {hue:.0} deg (material {want_hue:.0}), saturation {sat:.2}; without COLOR_0 {grey:.2}"
        );
        assert!(
            hue_distance(hue, want_hue) < MAX_HUE_ERROR && sat > 0.25,
            "{case}: the fur is not the material's colour: hue {hue:.0} vs {want_hue:.0}, saturation {sat:.2}"
        );
        assert!(
            grey < 0.1,
            "{case}: without COLOR_0 the fur still has colour (saturation {grey:.2}): the colour is not COLOR_0's"
        );
    }
}

/// The Fox's fur takes its texture's colours through COLOR_0: its white chest and tail tip show
/// as pale fur beside the orange (the fur alone, its skin hidden); a bake with one
/// `--fur-colour` (the control) has none.
#[test]
fn stock_threejs_fox_fur_has_the_texture_colours() {
    let Some(fox) = common::fox_or_skip("stock_threejs_fox_fur_has_the_texture_colours") else {
        return;
    };
    let Some(tools) = tools() else { return };
    const FUR_ALONE: &str = "only:fox_material";
    let (_, r) = check(
        "fox_texture",
        &tools,
        Some(&fox),
        &["--length-rel", "0.02"],
        "side",
        &FOX,
        &[FUR_ALONE],
    );
    let (pale, orange) = pale_and_orange(&covered_pixels(r.image(FUR_ALONE), &r));
    let tmp = tempfile::tempdir().expect("temp dir");
    let glb = tmp.path().join("fox_one_colour.glb");
    bake(
        &glb,
        &[
            fox.to_str().unwrap(),
            "--length-rel",
            "0.02",
            "--fur-colour",
            "0.8,0.5,0.3",
        ],
    );
    let dir = tmp.path().join("render");
    let c = render_modes(&tools, &glb, &dir, "side", render_size(), &[FUR_ALONE]);
    keep_modes("fox_one_colour", &dir, &[FUR_ALONE]);
    let (c_pale, c_orange) = pale_and_orange(&covered_pixels(c.image(FUR_ALONE), &c));
    println!(
        "Fox fur alone: pale {pale:.3}, orange {orange:.3}; control (--fur-colour): pale {c_pale:.3}, orange {c_orange:.3}"
    );
    assert!(
        pale > 0.03 && orange > 0.3,
        "the Fox's fur does not show its texture's colours (pale {pale:.3}, orange {orange:.3})"
    );
    assert!(
        c_pale < pale / 4.0,
        "the control with one fur colour shows as much pale fur ({c_pale:.3} vs {pale:.3}): the measure cannot fail"
    );
}

/// Each of the shared alien's 18 surfaces has its own fur primitive, coloured by COLOR_0 from
/// its own material: the fur of each material's parts, alone, has that material's hue
/// (crystal green, metalRed orange) or stays grey (metal, metalDark, dark), and a bake with one
/// `--fur-colour` (the control) turns the crystal fur orange.
#[test]
fn stock_threejs_alien_parts_show_their_materials_colours() {
    let Some(alien) = common::shared("alien.glb") else {
        return;
    };
    let Some(tools) = tools() else { return };
    let gltf = gltf::Gltf::open(&alien).expect("alien.glb");
    let materials = material_factors(&alien);
    let surfaces: usize = gltf
        .meshes()
        .map(|m| {
            m.primitives()
                .filter(|p| p.mode() == gltf::mesh::Mode::Triangles)
                .count()
        })
        .sum();
    let only: Vec<String> = materials.iter().map(|(n, _)| format!("only:{n}")).collect();
    let only_refs: Vec<&str> = only.iter().map(|s| s.as_str()).collect();
    let (_, r) = check(
        "alien",
        &tools,
        Some(&alien),
        &[],
        "front",
        &ALIEN,
        &only_refs,
    );
    let parts = r.info["fur_parts"].as_array().expect("fur_parts");
    assert_eq!(
        parts.len(),
        surfaces,
        "one fur primitive per surface: {parts:?}"
    );
    let luma = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let mut lumas = Vec::new();
    for (name, factor) in &materials {
        let fur = mean_covered(&r, &format!("only:{name}"));
        lumas.push((name.clone(), luma(fur.0), luma(*factor)));
        let want = linear_to_srgb8(*factor);
        assert_fur_colour(&format!("alien {name}"), fur, want, |s| 0.5 * s);
    }
    // The grey materials' fur keeps their order of lightness (metalDark is lighter than dark).
    let of = |n: &str| {
        lumas
            .iter()
            .find(|l| l.0 == n)
            .map(|l| l.1)
            .expect("material")
    };
    assert!(
        of("metalDark") > of("dark") + 5.0,
        "metalDark's fur is not lighter than dark's: {lumas:?}"
    );
    // Control: one fur colour for every part.
    let tmp = tempfile::tempdir().expect("temp dir");
    let glb = tmp.path().join("alien_one_colour.glb");
    bake(
        &glb,
        &[alien.to_str().unwrap(), "--fur-colour", "0.8,0.5,0.3"],
    );
    let dir = tmp.path().join("render");
    let c = render_modes(
        &tools,
        &glb,
        &dir,
        "front",
        render_size(),
        &["stock", "only:crystal"],
    );
    let (mean, _) = mean_covered(&c, "only:crystal");
    let (hue, _) = hue_saturation(mean);
    let crystal = materials
        .iter()
        .find(|(n, _)| n == "crystal")
        .expect("a crystal material");
    let (want_hue, _) = hue_saturation(linear_to_srgb8(crystal.1));
    println!("alien crystal with --fur-colour (control): mean sRGB {mean:.0?}, hue {hue:.0}");
    assert!(
        hue_distance(hue, want_hue) > 3.0 * MAX_HUE_ERROR,
        "the control with one fur colour still has crystal's hue: the measure cannot fail"
    );
}

/// `tests/common/scene.rs`'s generated scene (an external red texture, a blue factor, a green
/// data-URI texture), baked with no flags: in a stock viewer each part's fur, alone, has its
/// material's colour (COLOR_0 sampled from the texture or the factor).
#[test]
fn stock_threejs_generated_scene_fur_takes_each_material() {
    let Some(tools) = tools() else { return };
    let tmp = tempfile::tempdir().expect("temp dir");
    let input = common::scene::write_textured_scene(tmp.path());
    let glb = tmp.path().join("scene_fur.glb");
    bake(&glb, &[input.to_str().unwrap()]);
    let modes = ["only:red", "only:blue", "only:green"];
    let dir = tmp.path().join("render");
    let r = render_modes(&tools, &glb, &dir, "front", render_size(), &modes);
    keep_modes("scene", &dir, &modes);
    for (name, want) in common::scene::material_srgb() {
        let fur = mean_covered(&r, &format!("only:{name}"));
        assert_fur_colour(&format!("stock scene {name}"), fur, want, |_| 0.2);
    }
}

#[test]
fn distance_transform_is_exact() {
    // A single seed: every distance is the Euclidean one.
    let (w, h) = (9, 7);
    let mut seed = vec![false; w * h];
    seed[3 * w + 4] = true;
    seed[0] = true;
    let d = distance_sq(w, h, &seed);
    for y in 0..h {
        for x in 0..w {
            let a =
                ((x as f64 - 4.0).powi(2) + (y as f64 - 3.0).powi(2)).min((x * x + y * y) as f64);
            assert_eq!(d[y * w + x], a, "({x}, {y})");
        }
    }
}

#[test]
fn strands_predicate_rejects_sheets_and_nothing() {
    let c = |overall: f64, bins: [f64; 3]| Coverage {
        overall,
        bins,
        profile: vec![],
        reach: 0.0,
        farthest_px: 0.0,
        outside: 0.0,
        fur_coloured: 1.0,
        base_hue: 1.0,
        mean_rgb: [0.0; 3],
    };
    assert!(shows_strands(&c(0.4, [0.7, 0.4, 0.1]), &SPHERE).is_ok());
    for (overall, bins, why) in [
        (1.0, [1.0, 1.0, 1.0], "solid sheets"),
        (0.0, [0.0, 0.0, 0.0], "no fur"),
        (0.4, [0.4, 0.4, 0.4], "no taper"),
        (0.4, [0.3, 0.4, 0.1], "not monotone"),
    ] {
        assert!(shows_strands(&c(overall, bins), &SPHERE).is_err(), "{why}");
    }
}

/// Issue 21: "the fur's colour is what the surface shows". Each of `common::scene`'s four
/// surfaces is baked (no flags) and rendered bare (`skin`) and with its fur (`stock`); the fur's
/// pixels are those the fur changes (by more than [`COVER_TOLERANCE`]).
/// A fur pixel over the bare surface: the fur render's and the bare render's sRGB, and where.
type OverSkin = ([i32; 3], [i32; 3], (u32, u32));

struct FurOverSkin {
    /// (fur render, bare render) sRGB of every pixel the fur changes where the bare surface
    /// shows (is not the background), and of the fur pixels over the background.
    over_skin: Vec<OverSkin>,
    over_background: Vec<[i32; 3]>,
    skin: image::RgbaImage,
    fur: image::RgbaImage,
}

fn fur_over_skin(surface: common::scene::Surface) -> Option<FurOverSkin> {
    let tools = tools()?;
    let tmp = tempfile::tempdir().expect("temp dir");
    let input = common::scene::write_surface(tmp.path(), surface);
    let glb = tmp.path().join("fur.glb");
    bake(&glb, &[input.to_str().unwrap()]);
    let modes = ["skin", "stock"];
    let dir = tmp.path().join("render");
    let r = render_modes(&tools, &glb, &dir, "front", 256, &modes);
    keep_modes(&format!("{surface:?}"), &dir, &modes);
    let (skin, fur) = (r.image("skin"), r.image("stock"));
    let rgb = |p: &image::Rgba<u8>| [p[0] as i32, p[1] as i32, p[2] as i32];
    let differs = |a: [i32; 3], b: [i32; 3]| (0..3).any(|c| (a[c] - b[c]).abs() > COVER_TOLERANCE);
    let background = [0, 0, 255];
    let mut out = FurOverSkin {
        over_skin: Vec::new(),
        over_background: Vec::new(),
        skin: skin.clone(),
        fur: fur.clone(),
    };
    for (x, y, f) in fur.enumerate_pixels() {
        let (f, s) = (rgb(f), rgb(skin.get_pixel(x, y)));
        if !differs(f, s) {
            continue;
        }
        if differs(s, background) {
            out.over_skin.push((f, s, (x, y)));
        } else {
            out.over_background.push(f);
        }
    }
    Some(out)
}

/// Chromaticity (r, g) / (r + g + b) of an sRGB colour.
fn chromaticity(c: [i32; 3]) -> [f64; 2] {
    let sum = (c[0] + c[1] + c[2]).max(1) as f64;
    [c[0] as f64 / sum, c[1] as f64 / sum]
}

/// Mean distance in chromaticity between the fur and the bare surface under it, per pixel.
fn mean_chromaticity_error(px: &[OverSkin]) -> f64 {
    let d: f64 = px
        .iter()
        .map(|(f, s, _)| {
            let (a, b) = (chromaticity(*f), chromaticity(*s));
            (a[0] - b[0]).hypot(a[1] - b[1])
        })
        .sum();
    d / px.len().max(1) as f64
}

/// Fur over a surface whose colour differs by part is, per pixel, the colour of the part under
/// it. Measured on SwiftShader: see the printed errors. The tolerance: a uniform fur colour
/// over these surfaces is off by 0.2 and more.
const MAX_CHROMATICITY_ERROR: f64 = 0.08;

#[test]
fn stock_threejs_colour_0_box_fur_has_each_face_colour() {
    let Some(r) = fur_over_skin(common::scene::Surface::ColourBox) else {
        return;
    };
    let e = mean_chromaticity_error(&r.over_skin);
    println!(
        "COLOR_0 box: {} fur px over the skin, chromaticity error {e:.3}",
        r.over_skin.len()
    );
    assert!(r.over_skin.len() > 2000, "{} fur px", r.over_skin.len());
    assert!(
        e < MAX_CHROMATICITY_ERROR,
        "the fur is not its face's colour: {e:.3}"
    );
}

#[test]
fn stock_threejs_texture_transformed_quad_fur_follows_the_transform() {
    let Some(r) = fur_over_skin(common::scene::Surface::TransformedQuad) else {
        return;
    };
    let e = mean_chromaticity_error(&r.over_skin);
    // The bare quad shows blue on its left (the transform) and red on its right.
    let left: Vec<_> = r.over_skin.iter().filter(|p| p.2 .0 < 128).collect();
    let blue_left = left.iter().filter(|(_, s, _)| s[2] > s[0]).count();
    println!(
        "transformed quad: {} fur px over the skin, chromaticity error {e:.3}; bare left half blue: {blue_left} of {}",
        r.over_skin.len(),
        left.len()
    );
    assert!(
        blue_left * 10 > left.len() * 9,
        "the bare quad is not transformed"
    );
    assert!(r.over_skin.len() > 2000, "{} fur px", r.over_skin.len());
    // Per pixel, the fur is of the half under it: blue over blue, red over red. (The mean
    // chromaticity error is no measure here: the inner shells are dark, and three.js's neutral
    // specular dominates a dark albedo, so it is 0.2 even with every pixel's hue right; an
    // untransformed texture swaps the halves and a uniform colour matches one half only.)
    let same_half = r
        .over_skin
        .iter()
        .filter(|(f, s, _)| (f[2] > f[0]) == (s[2] > s[0]))
        .count();
    println!(
        "transformed quad: {same_half} of {} fur px of the half under them",
        r.over_skin.len()
    );
    assert!(
        same_half * 100 > r.over_skin.len() * 97,
        "the fur ignores the transform: {same_half} of {} fur px of the half under them",
        r.over_skin.len()
    );
}

#[test]
fn stock_threejs_cut_out_plane_grows_no_fur_in_its_hole() {
    let Some(r) = fur_over_skin(common::scene::Surface::CutOutPlane) else {
        return;
    };
    // The hole is where the bare plane shows the background inside its square; the fur over
    // the background elsewhere is its edge. Count fur over the background well inside the
    // hole: the plane spans the frame's middle (orthographic, framed on the fur's bounds).
    let skin_px: Vec<(u32, u32)> = r.over_skin.iter().map(|p| p.2).collect();
    assert!(
        skin_px.len() > 1000,
        "{} fur px over the plane",
        skin_px.len()
    );
    let (skin, fur) = (&r.skin, &r.fur);
    let is_bg = |p: &image::Rgba<u8>| p[0] < 24 && p[1] < 24 && p[2] > 231;
    // The bare plane's square, in pixels, and the hole's centre and radius in pixels.
    let covered: Vec<(u32, u32)> = skin
        .enumerate_pixels()
        .filter(|(_, _, p)| !is_bg(p))
        .map(|(x, y, _)| (x, y))
        .collect();
    let (x0, x1) = (
        covered.iter().map(|p| p.0).min().unwrap() as f32,
        covered.iter().map(|p| p.0).max().unwrap() as f32,
    );
    let (y0, y1) = (
        covered.iter().map(|p| p.1).min().unwrap() as f32,
        covered.iter().map(|p| p.1).max().unwrap() as f32,
    );
    let centre = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    // Well inside the hole: 70 % of its radius.
    let radius = 0.7 * common::scene::HOLE_RADIUS * (x1 - x0);
    let inside: Vec<(u32, u32)> = skin
        .enumerate_pixels()
        .map(|(x, y, _)| (x, y))
        .filter(|&(x, y)| (x as f32 - centre.0).hypot(y as f32 - centre.1) < radius)
        .collect();
    let hole_bare = inside
        .iter()
        .filter(|&&(x, y)| is_bg(skin.get_pixel(x, y)))
        .count();
    let hole_fur = inside
        .iter()
        .filter(|&&(x, y)| !is_bg(fur.get_pixel(x, y)))
        .count();
    println!(
        "cut-out plane: {} px well inside the hole, {hole_bare} bare background, {hole_fur} covered with fur",
        inside.len()
    );
    assert!(
        hole_bare * 10 > inside.len() * 9,
        "the bare plane has no hole there"
    );
    assert!(
        hole_fur * 50 < inside.len(),
        "fur grows over the cut-out: {hole_fur} of {} px",
        inside.len()
    );
}

#[test]
fn stock_threejs_white_sphere_has_neutral_fur() {
    let Some(r) = fur_over_skin(common::scene::Surface::WhiteSphere) else {
        return;
    };
    let px: Vec<[i32; 3]> = r
        .over_skin
        .iter()
        .map(|p| p.0)
        .chain(r.over_background)
        .collect();
    let n = px.len().max(1) as f64;
    let mean = [0, 1, 2].map(|c| px.iter().map(|p| p[c] as f64).sum::<f64>() / n / 255.0);
    let chroma =
        mean.iter().cloned().fold(0.0, f64::max) - mean.iter().cloned().fold(1.0, f64::min);
    println!(
        "white sphere: {} fur px, mean sRGB {mean:.3?}, chroma {chroma:.3}",
        px.len()
    );
    assert!(px.len() > 2000, "{} fur px", px.len());
    assert!(
        chroma < 0.03,
        "a white material's fur is tinted: chroma {chroma:.3}"
    );
}

/// The glTF JSON of a GLB file.
fn glb_json(path: &Path) -> serde_json::Value {
    let bytes = std::fs::read(path).expect("read GLB");
    assert_eq!(&bytes[..4], b"glTF", "{} is not a GLB", path.display());
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).expect("GLB JSON chunk")
}

/// Pixels where a channel of `a` and `b` differs by more than [`COVER_TOLERANCE`].
fn differing_pixels(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    assert_eq!(a.dimensions(), b.dimensions());
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| (p[c] as i32 - q[c] as i32).abs() > COVER_TOLERANCE))
        .count()
}

/// A compressed bake's pixels may differ from the plain bake's on at most this fraction of
/// the fur's pixels (those its render covers beyond the skin-only one). Decoding gives back the
/// plain bake's vertices and triangles, renumbered and a triangle's corners maybe rotated
/// (FORMAT.md "Compressed files"), so only a rasteriser's tie-breaks can differ (measured: 0).
const MAX_COMPRESSED_DIFF: f64 = 0.01;

/// `bake --compress` (EXT_meshopt_compression, required) in stock three.js with its own
/// MeshoptDecoder registered (tests/stock/viewer.js), as a three.js app reads it: the demo
/// sphere with fins, quantized (so the positions go through the EXPONENTIAL filter too), draws
/// as the plain quantized bake does, pixel for pixel within
/// [`MAX_COMPRESSED_DIFF`] of the fur's pixels. Control: another noise seed, plain, differs on
/// many times that, so the comparison can fail. (Without the decoder GLTFLoader refuses the
/// file and render.mjs fails.) Small: 256 px, 16 shells, the stock and skin modes.
#[test]
fn stock_threejs_draws_a_compressed_bake_as_the_plain_one() {
    let Some(tools) = tools() else { return };
    let tmp = tempfile::tempdir().expect("temp dir");
    let common = ["--shells", "16", "--fins", "--quantize"];
    let cases: [(&str, &[&str]); 3] = [
        ("plain", &[]),
        ("compressed", &["--compress"]),
        ("other_seed", &["--seed", "7"]),
    ];
    let modes = ["stock", "skin"];
    let mut renders = Vec::new();
    for (name, extra) in cases {
        let glb = tmp.path().join(format!("{name}.glb"));
        let args: Vec<&str> = common.iter().chain(extra).copied().collect();
        bake(&glb, &args);
        let json = glb_json(&glb);
        let required = json["extensionsRequired"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        assert_eq!(
            required
                .iter()
                .any(|e| e == furbake_core::format::EXT_MESHOPT_COMPRESSION),
            name == "compressed",
            "{name}: extensionsRequired {required:?}"
        );
        let dir = tmp.path().join(name);
        let r = render_modes(&tools, &glb, &dir, "front", 256, &modes);
        keep_modes(&format!("compress_{name}"), &dir, &modes);
        renders.push(r);
    }
    let (plain, compressed, other) = (&renders[0], &renders[1], &renders[2]);
    let fur_px = differing_pixels(plain.image("stock"), plain.image("skin"));
    let compressed_fur_px = differing_pixels(compressed.image("stock"), compressed.image("skin"));
    let diff = differing_pixels(plain.image("stock"), compressed.image("stock"));
    let control = differing_pixels(plain.image("stock"), other.image("stock"));
    println!(
        "stock_viewer compress: fur {fur_px} px (compressed {compressed_fur_px}); compressed vs plain \
         {diff} px differ, other seed vs plain {control} px"
    );
    assert!(
        fur_px > 1000,
        "the plain bake shows little fur: {fur_px} px"
    );
    // The same framing: the filtered positions (quantized, FORMAT.md "Compressed files") move
    // the bounds by at most 1/32768 of the extent.
    let (x, y) = (&plain.info["camera"], &compressed.info["camera"]);
    let close = |a: &serde_json::Value, b: &serde_json::Value| {
        (a.as_f64().unwrap() - b.as_f64().unwrap()).abs()
            <= 1e-4 * a.as_f64().unwrap().abs().max(1.0)
    };
    assert!(
        x["type"] == y["type"]
            && close(&x["half_extent"], &y["half_extent"])
            && close(&x["px_per_unit"], &y["px_per_unit"])
            && ["center", "dir", "up", "right"].iter().all(|k| {
                x[k].as_array()
                    .unwrap()
                    .iter()
                    .zip(y[k].as_array().unwrap())
                    .all(|(a, b)| close(a, b))
            }),
        "the compressed bake frames differently (its bounds differ): {x} vs {y}"
    );
    let limit = (MAX_COMPRESSED_DIFF * fur_px as f64).ceil() as usize;
    assert!(
        diff <= limit,
        "the compressed bake draws differently: {diff} px differ (at most {limit} of {fur_px} fur px)"
    );
    assert!(
        control > 10 * limit.max(1),
        "the control (another seed) differs on only {control} px: the comparison cannot fail"
    );
}
