//! The speed-against-accuracy chart: for each scene, view, shell count (and with/without fins
//! where the core bakes them), the image error against the reference, the frame time and the
//! file size. The reference is the ray-marched volume (`crate::raymarch`) for the demo sphere
//! and the converged shell render (`ChartConfig::reference_shells`, drawn instanced) for the
//! Fox; the knee is found on FLIP.

use std::path::Path;

use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Gpu, Offscreen};

use crate::csv::{rows_of, Record, Table};
use crate::metrics::{self, ImageError};
use crate::plot::{self, Marker, Panel, Series};
use crate::raymarch;
use crate::scene::{self, Scene};

/// What one chart run measures.
#[derive(Debug, Clone)]
pub struct ChartConfig {
    pub shells: Vec<u32>,
    pub reference_shells: u32,
    pub size: u32,
    /// Frames averaged per timing.
    pub frames: u32,
    /// Supersampling of every compared image, per axis: the shells are rendered `k` times
    /// larger and box-filtered in linear light to `size`, the ray-march takes the same `k x k`
    /// sample points per pixel. Frame times are of `size`-px frames (what a viewer pays).
    pub supersample: u32,
    pub fins: Vec<bool>,
    /// The ray-march of the scenes that are an exact sphere.
    pub march: raymarch::March,
    /// Very high shell counts (besides `reference_shells`) drawn instanced and compared with
    /// the ray-marched volume: what the shells converge to.
    pub convergence_shells: Vec<u32>,
    /// Also compare them with the volume without each ray's far half (a second ray-march).
    pub near_half: bool,
}

/// What a row's error is measured against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reference {
    /// The ray-marched continuous volume (`crate::raymarch`): the demo sphere.
    RayMarch,
    /// The converged shell render (`ChartConfig::reference_shells` shells, instanced).
    Shells,
}

impl Reference {
    pub fn name(self) -> &'static str {
        match self {
            Reference::RayMarch => "raymarch",
            Reference::Shells => "shells",
        }
    }
}

impl std::str::FromStr for Reference {
    type Err = String;
    fn from_str(s: &str) -> Result<Reference, String> {
        match s {
            "raymarch" => Ok(Reference::RayMarch),
            "shells" => Ok(Reference::Shells),
            o => Err(format!(
                "unknown reference `{o}` (expected raymarch or shells)"
            )),
        }
    }
}

/// One measured point.
#[derive(Debug, Clone)]
pub struct Row {
    pub scene: String,
    pub view: String,
    pub fins: bool,
    pub shells: u32,
    /// What `error` is against.
    pub reference: Reference,
    pub error: ImageError,
    pub frame_ms: f64,
    pub file_bytes: usize,
    pub vertices: usize,
    pub fur_triangles: usize,
    /// `--shells auto` for this view's camera and render height.
    pub auto_shells: u32,
    /// The fur's on-screen length in this view that `auto` went by (pixels).
    pub fur_px: f32,
}

impl Record for Row {
    const COLUMNS: &'static [&'static str] = &[
        "scene",
        "view",
        "fins",
        "shells",
        "reference",
        "flip",
        "dssim",
        "rmse",
        "frame_ms",
        "file_bytes",
        "vertices",
        "fur_triangles",
        "auto_shells",
        "fur_px",
    ];
    fn fields(&self) -> Vec<String> {
        vec![
            self.scene.clone(),
            self.view.clone(),
            self.fins.to_string(),
            self.shells.to_string(),
            self.reference.name().to_string(),
            format!("{:.6}", self.error.flip),
            format!("{:.6}", self.error.dssim),
            format!("{:.6}", self.error.rmse),
            format!("{:.3}", self.frame_ms),
            self.file_bytes.to_string(),
            self.vertices.to_string(),
            self.fur_triangles.to_string(),
            self.auto_shells.to_string(),
            format!("{:.2}", self.fur_px),
        ]
    }
}

impl Row {
    /// The rows of a chart CSV (as [`table`] writes it), read back. The compared region's
    /// size is not in the file (`error.pixels` is 0).
    pub fn from_table(t: &Table) -> anyhow::Result<Vec<Row>> {
        // The columns read as they are named, then the image error's.
        #[rustfmt::skip]
        let rows = rows_of!(t, Row { scene, view, fins, shells, reference, frame_ms, file_bytes, vertices, fur_triangles, auto_shells, fur_px }; |r| { error: ImageError::from_row(t, r)? });
        rows
    }
}

/// Per scene and view: the reference against the merged path at the largest charted count
/// drawn instanced (sanity: the reference path draws the same field).
#[derive(Debug, Clone)]
pub struct PathCheck {
    pub scene: String,
    pub view: String,
    pub shells: u32,
    pub error: ImageError,
}

/// Per view of an exact sphere: the converged shell render (`shells`, instanced) against the
/// ray-marched volume, i.e. how close the shells' limit is to the independent reference.
#[derive(Debug, Clone)]
pub struct ConvergenceCheck {
    pub scene: String,
    pub view: String,
    pub shells: u32,
    pub error: ImageError,
    /// Against the volume without the far half of each ray (`March::far_side` off), when
    /// `ChartConfig::near_half` asked for it.
    pub near_half: Option<ImageError>,
}

pub struct ChartResult {
    pub rows: Vec<Row>,
    pub checks: Vec<PathCheck>,
    pub converged: Vec<ConvergenceCheck>,
    pub reference_ms: Vec<(String, String, f64)>,
    pub reference_shells: u32,
    pub device: String,
}

/// Puts another mesh in the offscreen target (pipelines and targets are kept).
pub fn swap_mesh(off: &mut Offscreen, m: &furbake_viewer::ViewMesh) -> anyhow::Result<()> {
    off.mesh = off.renderer.upload(&off.gpu, m)?;
    Ok(())
}

/// The images a scene's rows are compared with, one per view, made as [`measure`] makes them
/// (without its convergence checks): the ray-marched volume of `base` for an exact sphere, else
/// `base` drawn instanced with `cfg.reference_shells` shells. `off` renders at `cfg.size *
/// cfg.supersample` and holds another mesh afterwards.
pub fn reference_images(
    off: &mut Offscreen,
    sc: &Scene,
    base: &furbake_viewer::ViewMesh,
    views: &[scene::View],
    cfg: &ChartConfig,
) -> anyhow::Result<(Reference, Vec<image::RgbaImage>)> {
    let ss = cfg.supersample.max(1);
    match sc.exact_sphere {
        Some((c, r)) => {
            let vol = raymarch::SphereVolume::of_bake(base, c, r)?;
            let march = raymarch::March {
                samples_per_axis: ss,
                ..cfg.march
            };
            let imgs = views
                .iter()
                .map(|v| {
                    let s = scene::settings(base, v.camera);
                    raymarch::render(&vol, &s, cfg.size, cfg.size, march)
                })
                .collect();
            Ok((Reference::RayMarch, imgs))
        }
        None => {
            let m = scene::reference_mesh(base, cfg.reference_shells);
            swap_mesh(off, &m)?;
            let still = FrameMotion::default();
            let mut imgs = Vec::new();
            for v in views {
                let s = scene::settings(&m, v.camera);
                let img = off.render(&s, &still, FurDraw::Instanced)?.0;
                imgs.push(metrics::downsample(&img, ss));
            }
            Ok((Reference::Shells, imgs))
        }
    }
}

/// Renders every scene at every count and compares with the reference. `images`: where to
/// save the renders (a few, for the write-up), or `None`.
pub fn measure(
    gpu: Gpu,
    scenes: &[Scene],
    cfg: &ChartConfig,
    images: Option<&Path>,
    log: &mut dyn FnMut(&str),
) -> anyhow::Result<ChartResult> {
    let device = gpu.describe();
    let still = FrameMotion::default();
    let mut rows = Vec::new();
    let mut checks = Vec::new();
    let mut converged = Vec::new();
    let mut reference_ms = Vec::new();
    // One offscreen target for everything; meshes are swapped in.
    let first = scene::bake_scene(&scenes[0], 1, false)?;
    let ss = cfg.supersample.max(1);
    let big = cfg.size * ss;
    let mut off = Offscreen::new(gpu, &first.view, big, big, BlendMode::Blend)?;
    // Frame times at the display size: a second device when the images are supersampled.
    let mut timer = if ss > 1 {
        Some(Offscreen::new(
            Gpu::headless()?,
            &first.view,
            cfg.size,
            cfg.size,
            BlendMode::Blend,
        )?)
    } else {
        None
    };
    let march = raymarch::March {
        samples_per_axis: ss,
        ..cfg.march
    };
    for sc in scenes {
        let largest = *cfg.shells.iter().max().unwrap_or(&1);
        let base = scene::bake_scene(sc, largest, false)?;
        let views = scene::views(&base.view);
        let volume = sc
            .exact_sphere
            .map(|(c, r)| raymarch::SphereVolume::of_bake(&base.view, c, r))
            .transpose()?;
        let kind = if volume.is_some() {
            Reference::RayMarch
        } else {
            Reference::Shells
        };
        // The converged shell render at the reference count; for an exact sphere also at each
        // of `convergence_shells`, all compared with the volume below.
        let mut very_high = vec![cfg.reference_shells];
        if volume.is_some() {
            for n in &cfg.convergence_shells {
                if !very_high.contains(n) {
                    very_high.push(*n);
                }
            }
        }
        let mut shell_refs: Vec<(u32, Vec<image::RgbaImage>)> = Vec::new();
        for &n in &very_high {
            let m = scene::reference_mesh(&base.view, n);
            swap_mesh(&mut off, &m)?;
            let mut imgs = Vec::new();
            for v in &views {
                let s = scene::settings(&m, v.camera);
                let t = std::time::Instant::now();
                let img = metrics::downsample(&off.render(&s, &still, FurDraw::Instanced)?.0, ss);
                let ms = t.elapsed().as_secs_f64() * 1e3;
                if n == cfg.reference_shells {
                    reference_ms.push((sc.name.clone(), v.name.to_string(), ms));
                }
                log(&format!(
                    "{} {}: shell render ({n} shells, instanced) {ms:.0} ms",
                    sc.name, v.name
                ));
                if let Some(dir) = images {
                    img.save(dir.join(format!("{}_{}_shells{n}.png", sc.name, v.name)))?;
                }
                imgs.push(img);
            }
            shell_refs.push((n, imgs));
        }
        let refs: Vec<image::RgbaImage> = match &volume {
            None => shell_refs.swap_remove(0).1,
            Some(vol) => {
                let mut refs = Vec::new();
                for (vi, v) in views.iter().enumerate() {
                    let s = scene::settings(&base.view, v.camera);
                    let bg = metrics::background_srgb(s.clear_colour);
                    let t = std::time::Instant::now();
                    let img = raymarch::render(vol, &s, cfg.size, cfg.size, march);
                    log(&format!(
                        "{} {}: ray-marched volume ({} steps per fur length) {:.0} ms",
                        sc.name,
                        v.name,
                        march.steps_per_length,
                        t.elapsed().as_secs_f64() * 1e3
                    ));
                    // The volume without the ray's far half (past its closest approach to the
                    // centre): the shells, drawn unsorted with depth writes, show little of it.
                    let near = cfg.near_half.then(|| {
                        raymarch::render(
                            vol,
                            &s,
                            cfg.size,
                            cfg.size,
                            raymarch::March {
                                far_side: false,
                                ..march
                            },
                        )
                    });
                    for (n, imgs) in &shell_refs {
                        converged.push(ConvergenceCheck {
                            scene: sc.name.clone(),
                            view: v.name.to_string(),
                            shells: *n,
                            error: metrics::compare(&imgs[vi], &img, bg),
                            near_half: near.as_ref().map(|n| metrics::compare(&imgs[vi], n, bg)),
                        });
                    }
                    if let Some(dir) = images {
                        img.save(dir.join(format!("{}_{}_raymarch.png", sc.name, v.name)))?;
                    }
                    refs.push(img);
                }
                refs
            }
        };
        // Sanity: the instanced path at the largest count equals the merged bake.
        let same = scene::reference_mesh(&base.view, largest);
        swap_mesh(&mut off, &same)?;
        let mut instanced = Vec::new();
        for v in &views {
            let s = scene::settings(&same, v.camera);
            instanced.push(metrics::downsample(
                &off.render(&s, &still, FurDraw::Instanced)?.0,
                ss,
            ));
        }
        for &fins in &cfg.fins {
            for &n in &cfg.shells {
                let b = scene::bake_scene(sc, n, fins)?;
                swap_mesh(&mut off, &b.view)?;
                if let Some(t) = timer.as_mut() {
                    swap_mesh(t, &b.view)?;
                }
                for (vi, v) in views.iter().enumerate() {
                    let s = scene::settings(&b.view, v.camera);
                    let bg = metrics::background_srgb(s.clear_colour);
                    let img = metrics::downsample(&off.render(&s, &still, FurDraw::Merged)?.0, ss);
                    let frame = timer.as_mut().unwrap_or(&mut off).time_frames(
                        &s,
                        &still,
                        FurDraw::Merged,
                        cfg.frames,
                    )?;
                    let error = metrics::compare(&img, &refs[vi], bg);
                    if n == largest && !fins {
                        checks.push(PathCheck {
                            scene: sc.name.clone(),
                            view: v.name.to_string(),
                            shells: n,
                            error: metrics::compare(&img, &instanced[vi], bg),
                        });
                    }
                    if let Some(dir) = images {
                        if [2, 8, 32, 128].contains(&n) {
                            let tag = if fins { "_fins" } else { "" };
                            img.save(dir.join(format!("{}_{}_{n}{tag}.png", sc.name, v.name)))?;
                        }
                    }
                    log(&format!(
                        "{} {} fins={} N={n}: FLIP {:.4} 1-SSIM {:.4} RMSE {:.4} frame {:.1} ms, \
                         {} bytes",
                        sc.name,
                        v.name,
                        fins,
                        error.flip,
                        error.dssim,
                        error.rmse,
                        frame.as_secs_f64() * 1e3,
                        b.file_bytes
                    ));
                    let auto =
                        crate::auto::auto_for_view(b.view.extras.length, &v.camera, cfg.size);
                    rows.push(Row {
                        scene: sc.name.clone(),
                        view: v.name.to_string(),
                        fins,
                        shells: n,
                        reference: kind,
                        error,
                        frame_ms: frame.as_secs_f64() * 1e3,
                        file_bytes: b.file_bytes,
                        vertices: b.view.positions.len(),
                        fur_triangles: b.view.fur_indices().len() / 3,
                        auto_shells: auto.shells,
                        fur_px: auto.fur_px,
                    });
                }
            }
        }
    }
    Ok(ChartResult {
        rows,
        checks,
        converged,
        reference_ms,
        reference_shells: cfg.reference_shells,
        device,
    })
}

/// A step of a FLIP curve that rises by less than this still counts as falling: the curve has
/// reached its floor (the sphere's silhouette view with fins rises by 0.002 from 64 to 128
/// shells against the volume, which the converged 1024-shell render itself misses by 0.10
/// there: docs/study.md).
pub const FLAT_FLIP: f32 = 0.0025;

/// Whether a curve's FLIP (sorted by N) falls at every step from `from` shells on (rising by
/// less than [`FLAT_FLIP`] counts as falling).
pub fn falls_from(curve: &[&Row], from: u32) -> bool {
    curve
        .windows(2)
        .filter(|w| w[0].shells >= from)
        .all(|w| w[1].error.flip < w[0].error.flip + FLAT_FLIP)
}

/// Each shell count of `shells` once, smallest first.
pub fn shell_counts(shells: impl Iterator<Item = u32>) -> Vec<u32> {
    let mut counts: Vec<u32> = shells.collect();
    counts.sort();
    counts.dedup();
    counts
}

/// The smallest charted N from which every curve (each scene, view and fin setting) falls.
pub fn falling_from(rows: &[Row]) -> Option<u32> {
    let counts = shell_counts(rows.iter().map(|r| r.shells));
    let mut keys: Vec<(&str, &str, bool)> = Vec::new();
    for r in rows {
        let k = (r.scene.as_str(), r.view.as_str(), r.fins);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let curves: Vec<Vec<&Row>> = keys
        .iter()
        .map(|&(sc, v, f)| {
            let mut c: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scene == sc && r.view == v && r.fins == f)
                .collect();
            c.sort_by_key(|r| r.shells);
            c
        })
        .collect();
    counts
        .into_iter()
        .find(|&n| curves.iter().all(|c| falls_from(c, n)))
}

/// Kneedle (Satopaa et al. 2011) on a decreasing curve: the point furthest above the chord
/// from the first to the last point, x and y both normalised to [0, 1]. The chart uses
/// x = shells (linear: frame time and file size are linear in N, so this is the point of
/// diminishing returns per unit of cost). Returns the index of the knee.
pub fn knee(points: &[(f64, f64)]) -> Option<usize> {
    // Only the falling part counts: start at the largest error (sparse shells can be so
    // transparent that the first counts err less than the next).
    let start = (0..points.len()).max_by(|&a, &b| points[a].1.total_cmp(&points[b].1))?;
    let pts = &points[start..];
    if pts.len() < 3 {
        return None;
    }
    let (x0, x1) = (pts[0].0, pts[pts.len() - 1].0);
    let ymax = pts[0].1;
    let ymin = pts.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    if x1 <= x0 || ymax <= ymin {
        return None;
    }
    (0..pts.len())
        .max_by(|&a, &b| {
            let d = |i: usize| {
                let xn = (pts[i].0 - x0) / (x1 - x0);
                let yn = (ymax - pts[i].1) / (ymax - ymin);
                yn - xn
            };
            d(a).total_cmp(&d(b))
        })
        .map(|i| i + start)
}

/// The mean FLIP over views per shell count, for one scene.
pub fn mean_curve(rows: &[Row], scene: &str, fins: bool) -> Vec<(u32, f64)> {
    let ours = rows.iter().filter(|r| r.scene == scene && r.fins == fins);
    shell_counts(ours.map(|r| r.shells))
        .into_iter()
        .map(|n| {
            let e: Vec<f64> = rows
                .iter()
                .filter(|r| r.scene == scene && r.fins == fins && r.shells == n)
                .map(|r| r.error.flip as f64)
                .collect();
            (n, e.iter().sum::<f64>() / e.len().max(1) as f64)
        })
        .collect()
}

/// The chart's CSV (`study_chart.csv`).
pub fn table(result: &ChartResult) -> Table {
    Table::of(&result.rows)
}

/// The knee of each (scene, view) FLIP curve without fins, and `--shells auto` for that view.
pub struct Knees {
    /// (scene, view, knee N, auto N)
    pub per_view: Vec<(String, String, u32, u32)>,
}

/// Each (scene, view) of the chart once, in the chart's order, with its rows without fins,
/// fewest shells first.
fn curves_without_fins(rows: &[Row]) -> Vec<(String, String, Vec<&Row>)> {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows {
        let k = (r.scene.clone(), r.view.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|(sc, v)| {
            let mut rs: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scene == sc && r.view == v && !r.fins)
                .collect();
            rs.sort_by_key(|r| r.shells);
            (sc, v, rs)
        })
        .collect()
}

pub fn knees(rows: &[Row]) -> Knees {
    let per_view = curves_without_fins(rows)
        .into_iter()
        .filter_map(|(sc, v, rs)| {
            let pts: Vec<(f64, f64)> = rs
                .iter()
                .map(|r| (r.shells as f64, r.error.flip as f64))
                .collect();
            let k = knee(&pts)?;
            Some((sc, v, rs[k].shells, rs[0].auto_shells))
        })
        .collect();
    Knees { per_view }
}

/// The shell count each charted bake is authored at (`--reference-shells`' default, N_ref):
/// below it a strands shell integrates its slab along the view ray, so the look is the
/// authored one at any N, and above it the shells sample the volume finer than authored.
pub const AUTHORED_SHELLS: u32 = furbake_core::format::DEFAULT_REFERENCE_SHELLS;

/// How far above the authored count's FLIP a view's `--shells auto` may sit: `auto` reaches the
/// authored look when its error is within this factor of [`AUTHORED_SHELLS`]' in that view.
/// Where `auto` rests on its minimum of half the authored count the study measures up to 1.13x
/// (the Fox's silhouette close-up; docs/study.md); a quarter of it is 1.24x to 1.44x, which this
/// limit refuses in every view.
pub const AUTO_FLIP_OVER_AUTHORED: f64 = 1.15;

/// A curve's FLIP at `n` shells (sorted by N), interpolated linearly in log N between the
/// charted counts (`auto` picks counts the chart does not draw); `None` outside the chart.
pub fn flip_at(curve: &[&Row], n: u32) -> Option<f64> {
    let x = (n as f64).ln();
    curve.windows(2).find_map(|w| {
        let (a, b) = (w[0].shells, w[1].shells);
        if n < a || n > b {
            return None;
        }
        let (xa, xb) = ((a as f64).ln(), (b as f64).ln());
        let t = if xb > xa { (x - xa) / (xb - xa) } else { 0.0 };
        Some(w[0].error.flip as f64 + t * (w[1].error.flip as f64 - w[0].error.flip as f64))
    })
}

/// `--shells auto` against the authored count, per (scene, view) without fins.
pub struct AutoLook {
    /// (scene, view, auto N, FLIP at auto / FLIP at [`AUTHORED_SHELLS`])
    pub per_view: Vec<(String, String, u32, f64)>,
}

/// How close each view's `--shells auto` comes to the authored look (FLIP against the chart's
/// reference, as a ratio to [`AUTHORED_SHELLS`]'), or, with `fixed`, a fixed count in every view
/// (the control that shows the limit can fail).
pub fn auto_look(rows: &[Row], fixed: Option<u32>) -> AutoLook {
    let per_view = curves_without_fins(rows)
        .into_iter()
        .filter_map(|(sc, v, rs)| {
            let n = fixed.unwrap_or(rs.first()?.auto_shells);
            let ratio = flip_at(&rs, n)? / flip_at(&rs, AUTHORED_SHELLS)?;
            Some((sc, v, n, ratio))
        })
        .collect();
    AutoLook { per_view }
}

/// Writes the CSV and the three figures under `out`.
pub fn write_outputs(
    result: &ChartResult,
    scenes: &[Scene],
    out: &Path,
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    crate::csv::write(&out.join("study_chart.csv"), &table(result), &mut written)?;
    let knees = knees(&result.rows);
    let views: Vec<String> = {
        let mut v: Vec<String> = result.rows.iter().map(|r| r.view.clone()).collect();
        v.dedup();
        let mut seen = Vec::new();
        for x in v {
            if !seen.contains(&x) {
                seen.push(x);
            }
        }
        seen
    };
    type Axis = (&'static str, &'static str, fn(&Row) -> f64);
    let axes: [Axis; 3] = [
        ("error_vs_shells", "shells N", |r| r.shells as f64),
        (
            "error_vs_frame_time",
            "frame time (ms, lavapipe: CPU)",
            |r| r.frame_ms,
        ),
        ("error_vs_file_size", "GLB size (MiB)", |r| {
            r.file_bytes as f64 / (1 << 20) as f64
        }),
    ];
    for (stem, xlabel, xf) in axes {
        let mut panels = Vec::new();
        for sc in scenes {
            let against = if sc.exact_sphere.is_some() {
                "the ray-marched volume".to_string()
            } else {
                format!("the {}-shell render", result.reference_shells)
            };
            let mut p = Panel {
                title: format!("{} (FLIP vs {against})", sc.name),
                x_label: xlabel.into(),
                y_label: "FLIP (mean, sRGB)".into(),
                log_x: true,
                log_y: true,
                ..Panel::default()
            };
            for (vi, v) in views.iter().enumerate() {
                for fins in [false, true] {
                    let mut pts: Vec<(f64, f64)> = result
                        .rows
                        .iter()
                        .filter(|r| r.scene == sc.name && &r.view == v && r.fins == fins)
                        .map(|r| (xf(r), (r.error.flip as f64).max(1e-5)))
                        .collect();
                    if pts.is_empty() {
                        continue;
                    }
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    p.series.push(Series {
                        label: format!("{v}{}", if fins { " + fins" } else { "" }),
                        points: pts,
                        colour: vi,
                        dashed: fins,
                    });
                }
            }
            for (_, v, kn, auto) in knees.per_view.iter().filter(|k| k.0 == sc.name) {
                let at = |n: u32| -> Option<(f64, f64)> {
                    let r = result
                        .rows
                        .iter()
                        .find(|r| r.scene == sc.name && &r.view == v && !r.fins && r.shells == n)?;
                    Some((xf(r), (r.error.flip as f64).max(1e-5)))
                };
                if let Some((x, y)) = at(*kn) {
                    p.markers.push(Marker {
                        x,
                        y,
                        label: format!(" knee {kn}"),
                        triangle: false,
                    });
                }
                // auto may fall between charted counts: interpolate on log2(N).
                let mut rs: Vec<&Row> = result
                    .rows
                    .iter()
                    .filter(|r| r.scene == sc.name && &r.view == v && !r.fins)
                    .collect();
                rs.sort_by_key(|r| r.shells);
                let a = (*auto as f64).log2();
                if let Some(w) = rs
                    .windows(2)
                    .find(|w| (w[0].shells as f64).log2() <= a && a <= (w[1].shells as f64).log2())
                {
                    let (a0, a1) = ((w[0].shells as f64).log2(), (w[1].shells as f64).log2());
                    let t = if a1 > a0 { (a - a0) / (a1 - a0) } else { 0.0 };
                    let lerp = |u: f64, v: f64| u + (v - u) * t;
                    let (x0, x1) = (xf(w[0]), xf(w[1]));
                    let x = if p.log_x {
                        10f64.powf(lerp(x0.log10(), x1.log10()))
                    } else {
                        lerp(x0, x1)
                    };
                    let y = 10f64.powf(lerp(
                        (w[0].error.flip as f64).max(1e-5).log10(),
                        (w[1].error.flip as f64).max(1e-5).log10(),
                    ));
                    p.markers.push(Marker {
                        x,
                        y,
                        label: format!(" auto {auto}"),
                        triangle: true,
                    });
                }
            }
            panels.push(p);
        }
        let title = format!("furbake: shell count against FLIP — {}", result.device);
        written.extend(plot::write_figure(&out.join(stem), &title, &panels, 2)?);
    }
    Ok(written)
}
