//! Bytes against accuracy per encoding: each scene baked at the chart's shell counts as float,
//! quantized (`--quantize`), compressed (`--compress`) and both, each bake read back through the
//! viewer's reader and rendered from the chart's views, and compared with the chart's reference
//! (`chart::reference_images`). Every encoding is rendered, compressed-only too: its decode is
//! meant to equal float's bit for bit, and the test of the CSV checks that it draws so.

use std::path::{Path, PathBuf};

use furbake_core::{BakeParams, Shells};
use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Gpu, Offscreen};

use crate::chart::{self, ChartConfig, Reference};
use crate::csv::{rows_of, Record, Table};
use crate::metrics::{self, ImageError};
use crate::plot::{self, Marker, Panel, Series};
use crate::scene::{self, Scene};

/// The count the write-ups quote (the lean bench's, `docs/bench_lean.csv`).
pub const QUOTED_SHELLS: u32 = 32;

/// How a bake's buffers are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    Float,
    Quantized,
    Compressed,
    QuantizedCompressed,
}

impl Encoding {
    pub const ALL: [Encoding; 4] = [
        Encoding::Float,
        Encoding::Quantized,
        Encoding::Compressed,
        Encoding::QuantizedCompressed,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Encoding::Float => "float",
            Encoding::Quantized => "quantized",
            Encoding::Compressed => "compressed",
            Encoding::QuantizedCompressed => "quantized+compressed",
        }
    }

    /// The bake flags: (`--quantize`, `--compress`).
    pub fn flags(self) -> (bool, bool) {
        match self {
            Encoding::Float => (false, false),
            Encoding::Quantized => (true, false),
            Encoding::Compressed => (false, true),
            Encoding::QuantizedCompressed => (true, true),
        }
    }
}

impl std::str::FromStr for Encoding {
    type Err = String;
    fn from_str(s: &str) -> Result<Encoding, String> {
        Encoding::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| format!("unknown encoding `{s}`"))
    }
}

/// One bake of one encoding seen from one view.
#[derive(Debug, Clone)]
pub struct Row {
    pub scene: String,
    pub view: String,
    pub encoding: Encoding,
    pub shells: u32,
    pub reference: Reference,
    pub error: ImageError,
    /// The GLB's size.
    pub file_bytes: usize,
    /// The fur's decoded vertex and index bytes (`scene::Baked::fur_gpu_bytes`); the skin's,
    /// the same few kilobytes in every encoding, are not counted.
    pub gpu_bytes: usize,
    pub fur_vertices: usize,
}

impl Record for Row {
    const COLUMNS: &'static [&'static str] = &[
        "scene",
        "view",
        "encoding",
        "shells",
        "reference",
        "flip",
        "dssim",
        "rmse",
        "file_bytes",
        "gpu_bytes",
        "fur_vertices",
    ];
    fn fields(&self) -> Vec<String> {
        vec![
            self.scene.clone(),
            self.view.clone(),
            self.encoding.name().to_string(),
            self.shells.to_string(),
            self.reference.name().to_string(),
            format!("{:.6}", self.error.flip),
            format!("{:.6}", self.error.dssim),
            format!("{:.6}", self.error.rmse),
            self.file_bytes.to_string(),
            self.gpu_bytes.to_string(),
            self.fur_vertices.to_string(),
        ]
    }
}

impl Row {
    /// The rows of `study_encodings.csv`, read back (`error.pixels` is 0: not in the file).
    pub fn from_table(t: &Table) -> anyhow::Result<Vec<Row>> {
        // The columns read as they are named, then the image error's.
        #[rustfmt::skip]
        let rows = rows_of!(t, Row { scene, view, encoding, shells, reference, file_bytes, gpu_bytes, fur_vertices }; |r| { error: ImageError::from_row(t, r)? });
        rows
    }
}

/// Bakes `sc` at `shells` shells in `encoding` (no fins: the chart's plain curves).
pub fn bake(sc: &Scene, shells: u32, encoding: Encoding) -> anyhow::Result<scene::Baked> {
    let (quantize, compress) = encoding.flags();
    let params = BakeParams {
        shells: Shells::Fixed(shells),
        quantize,
        compress,
        ..sc.params.clone()
    };
    scene::bake_mesh(&sc.mesh, &params)
}

/// Every scene at every count of `cfg.shells` in every encoding, from the chart's views, against
/// the chart's reference (`cfg.reference_shells`, `cfg.march`, `cfg.size`, `cfg.supersample`;
/// the rest of `cfg` is the chart's alone).
pub fn measure(
    gpu: Gpu,
    scenes: &[Scene],
    cfg: &ChartConfig,
    log: &mut dyn FnMut(&str),
) -> anyhow::Result<Vec<Row>> {
    let still = FrameMotion::default();
    let ss = cfg.supersample.max(1);
    let largest = *cfg.shells.iter().max().unwrap_or(&1);
    let mut off: Option<Offscreen> = None;
    let mut gpu = Some(gpu);
    let mut rows = Vec::new();
    for sc in scenes {
        // The views and the reference come from the float bake at the largest count, as the
        // chart's do, so that every encoding is seen by the same cameras.
        let base = scene::bake_scene(sc, largest, false)?;
        let views = scene::views(&base.view);
        let off = match (&mut off, gpu.take()) {
            (Some(o), _) => o,
            (slot, Some(g)) => slot.insert(Offscreen::new(
                g,
                &base.view,
                cfg.size * ss,
                cfg.size * ss,
                BlendMode::Blend,
            )?),
            (None, None) => unreachable!("the GPU is taken only to make the target"),
        };
        let t = std::time::Instant::now();
        let (reference, refs) = chart::reference_images(off, sc, &base.view, &views, cfg)?;
        log(&format!(
            "{}: {} reference {:.0} ms",
            sc.name,
            reference.name(),
            t.elapsed().as_secs_f64() * 1e3
        ));
        for &n in &cfg.shells {
            for encoding in Encoding::ALL {
                let b = bake(sc, n, encoding)?;
                chart::swap_mesh(off, &b.view)?;
                for (vi, v) in views.iter().enumerate() {
                    let s = scene::settings(&b.view, v.camera);
                    let bg = metrics::background_srgb(s.clear_colour);
                    let img = metrics::downsample(&off.render(&s, &still, FurDraw::Merged)?.0, ss);
                    let error = metrics::compare(&img, &refs[vi], bg);
                    log(&format!(
                        "{} {} {} N={n}: FLIP {:.4} file {} bytes, fur GPU {} bytes",
                        sc.name,
                        v.name,
                        encoding.name(),
                        error.flip,
                        b.file_bytes,
                        b.fur_gpu_bytes
                    ));
                    rows.push(Row {
                        scene: sc.name.clone(),
                        view: v.name.to_string(),
                        encoding,
                        shells: n,
                        reference,
                        error,
                        file_bytes: b.file_bytes,
                        gpu_bytes: b.fur_gpu_bytes,
                        fur_vertices: b.fur_vertices,
                    });
                }
            }
        }
    }
    Ok(rows)
}

/// One point of a curve: a scene's bake in one encoding at one count, its FLIP the mean over
/// the views.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub shells: u32,
    pub flip: f64,
    pub file_bytes: usize,
    pub gpu_bytes: usize,
}

/// `scene`'s curve in `encoding`, by shell count.
pub fn curve(rows: &[Row], scene: &str, encoding: Encoding) -> Vec<Point> {
    let ours = rows
        .iter()
        .filter(|r| r.scene == scene && r.encoding == encoding);
    chart::shell_counts(ours.map(|r| r.shells))
        .into_iter()
        .map(|n| {
            let at: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scene == scene && r.encoding == encoding && r.shells == n)
                .collect();
            Point {
                shells: n,
                flip: at.iter().map(|r| r.error.flip as f64).sum::<f64>() / at.len() as f64,
                file_bytes: at[0].file_bytes,
                gpu_bytes: at[0].gpu_bytes,
            }
        })
        .collect()
}

/// The scenes of `rows`, in order of appearance.
pub fn scenes(rows: &[Row]) -> Vec<String> {
    let mut s: Vec<String> = Vec::new();
    for r in rows {
        if !s.contains(&r.scene) {
            s.push(r.scene.clone());
        }
    }
    s
}

/// Writes `study_encodings.csv` and `bytes_vs_flip.{svg,png}` under `out`: one panel per scene,
/// FLIP (mean over the views) across, bytes up (log), one colour per encoding, the file's bytes
/// solid and the fur's GPU bytes dashed (float's and quantized's only: compression does not
/// change them).
pub fn write_outputs(rows: &[Row], device: &str, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    crate::csv::write(
        &out.join("study_encodings.csv"),
        &Table::of(rows),
        &mut written,
    )?;
    let mut panels = Vec::new();
    for sc in scenes(rows) {
        let against = match rows.iter().find(|r| r.scene == sc).map(|r| r.reference) {
            Some(Reference::RayMarch) => "the ray-marched volume",
            _ => "the converged shell render",
        };
        let mut p = Panel {
            title: format!("{sc} (FLIP vs {against})"),
            x_label: "FLIP (mean of the views, sRGB)".into(),
            y_label: "MiB (solid: file, dashed: fur on the GPU)".into(),
            log_x: true,
            log_y: true,
            ..Panel::default()
        };
        let mib = |b: usize| b as f64 / (1 << 20) as f64;
        for (ci, e) in Encoding::ALL.into_iter().enumerate() {
            let c = curve(rows, &sc, e);
            p.series.push(Series {
                label: format!("{} file", e.name()),
                points: c
                    .iter()
                    .map(|q| (q.flip.max(1e-5), mib(q.file_bytes)))
                    .collect(),
                colour: ci,
                dashed: false,
            });
            // Compression leaves the decoded bytes as they are: one GPU curve per vertex
            // format, or the compressed one would hide under the uncompressed one.
            let gpu_label = match e {
                Encoding::Float => Some("float GPU (= compressed)"),
                Encoding::Quantized => Some("quantized GPU (= quantized+compressed)"),
                _ => None,
            };
            if let Some(label) = gpu_label {
                p.series.push(Series {
                    label: label.into(),
                    points: c
                        .iter()
                        .map(|q| (q.flip.max(1e-5), mib(q.gpu_bytes)))
                        .collect(),
                    colour: ci,
                    dashed: true,
                });
            }
            // The shell counts, once per panel, on the leanest file curve.
            if e == Encoding::QuantizedCompressed {
                for q in &c {
                    p.markers.push(Marker {
                        x: q.flip.max(1e-5),
                        y: mib(q.file_bytes),
                        label: format!(" N={}", q.shells),
                        triangle: false,
                    });
                }
            }
        }
        panels.push(p);
    }
    let title = format!("furbake: bytes against FLIP per encoding — {device}");
    written.extend(plot::write_figure(
        &out.join("bytes_vs_flip"),
        &title,
        &panels,
        2,
    )?);
    Ok(written)
}
