//! furbake's speed-against-accuracy study (`furbake study`): shell count against image error,
//! frame time and file size on fixed scenes, and the sweeps where shells fail. See
//! docs/study.md for the method and the results.
//!
//! The library takes a plain [`StudyOptions`]; the command line that fills it is the binary's
//! (`src/study_cmd.rs`).

pub mod auto;
pub mod chart;
pub mod csv;
pub mod encodings;
pub mod lod_switch;
pub mod look;
pub mod metrics;
pub mod plot;
pub mod quoted;
pub mod raymarch;
pub mod scene;
pub mod stability;

use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::Context;

/// The shell count of the `--lods` bake whose level switches the study measures.
pub const LOD_SWITCH_SHELLS: u32 = 32;

/// Which part of the study to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    All,
    Chart,
    /// Bytes against FLIP per encoding (`encodings`).
    Encodings,
    Stability,
}

impl Part {
    fn chart(self) -> bool {
        matches!(self, Part::All | Part::Chart)
    }

    fn encodings(self) -> bool {
        matches!(self, Part::All | Part::Encodings)
    }

    fn stability(self) -> bool {
        matches!(self, Part::All | Part::Stability)
    }
}

impl std::fmt::Display for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Part::All => "all",
            Part::Chart => "chart",
            Part::Encodings => "encodings",
            Part::Stability => "stability",
        })
    }
}

impl FromStr for Part {
    type Err = String;
    fn from_str(s: &str) -> Result<Part, String> {
        match s {
            "all" => Ok(Part::All),
            "chart" => Ok(Part::Chart),
            "encodings" => Ok(Part::Encodings),
            "stability" => Ok(Part::Stability),
            other => Err(format!(
                "unknown part `{other}` (expected all, chart, encodings or stability)"
            )),
        }
    }
}

/// A scene of the chart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneName {
    /// The demo sphere (`furbake demo`).
    Sphere,
    /// The shared Fox (read from `../shared/assets`, never copied into the repository).
    Fox,
}

impl std::fmt::Display for SceneName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SceneName::Sphere => "sphere",
            SceneName::Fox => "fox",
        })
    }
}

impl FromStr for SceneName {
    type Err = String;
    fn from_str(s: &str) -> Result<SceneName, String> {
        match s {
            "sphere" => Ok(SceneName::Sphere),
            "fox" => Ok(SceneName::Fox),
            other => Err(format!("unknown scene `{other}` (expected sphere or fox)")),
        }
    }
}

/// Everything one study run needs.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Folder for the CSVs, figures and tables.
    pub out: PathBuf,
    pub part: Part,
    /// Render size (square), pixels.
    pub size: u32,
    /// Shell counts charted.
    pub shells: Vec<u32>,
    /// Shells of the reference render (drawn instanced, see docs/study.md).
    pub reference_shells: u32,
    /// Frames averaged per frame-time figure.
    pub frames: u32,
    /// Supersampling per axis of the compared images (`chart::ChartConfig::supersample`).
    pub supersample: u32,
    pub scenes: Vec<SceneName>,
    /// The Fox; `None`: `../shared/assets/Fox.glb` beside the current folder.
    pub fox: Option<PathBuf>,
    /// Also save the renders of a few counts under `out/renders`.
    pub save_renders: bool,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            out: PathBuf::from("docs"),
            part: Part::All,
            size: 256,
            shells: vec![2, 4, 8, 16, 32, 64, 128],
            reference_shells: 1024,
            frames: 3,
            supersample: 2,
            scenes: vec![SceneName::Sphere, SceneName::Fox],
            fox: None,
            save_renders: false,
        }
    }
}

impl StudyOptions {
    fn fox_path(&self) -> PathBuf {
        self.fox
            .clone()
            .unwrap_or_else(|| scene::fox_path(Path::new(".")))
    }
}

pub fn load_scenes(names: &[SceneName], fox: &Path) -> anyhow::Result<Vec<scene::Scene>> {
    names
        .iter()
        .map(|n| match n {
            SceneName::Sphere => Ok(scene::sphere_scene()),
            SceneName::Fox => scene::fox_scene(fox),
        })
        .collect()
}

/// Runs the study and writes its outputs under `options.out`.
pub fn run(options: &StudyOptions) -> anyhow::Result<()> {
    let out = &options.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let started = std::time::Instant::now();
    let mut log = |m: &str| eprintln!("[{:6.1} s] {m}", started.elapsed().as_secs_f64());
    let cfg = chart::ChartConfig {
        shells: options.shells.clone(),
        reference_shells: options.reference_shells,
        size: options.size,
        frames: options.frames,
        supersample: options.supersample,
        fins: vec![false, true],
        march: raymarch::March::default(),
        convergence_shells: vec![256],
        near_half: true,
    };
    if options.part.chart() {
        let scenes = load_scenes(&options.scenes, &options.fox_path())?;
        let gpu = furbake_viewer::Gpu::headless()?;
        let renders = out.join("renders");
        if options.save_renders {
            std::fs::create_dir_all(&renders)?;
        }
        let result = chart::measure(
            gpu,
            &scenes,
            &cfg,
            options.save_renders.then_some(renders.as_path()),
            &mut log,
        )?;
        log(&format!("device {}", result.device));
        for c in &result.checks {
            log(&format!(
                "check {} {}: merged vs instanced at N={}: FLIP {:.5} 1-SSIM {:.5} RMSE {:.5}",
                c.scene, c.view, c.shells, c.error.flip, c.error.dssim, c.error.rmse
            ));
        }
        for c in &result.converged {
            log(&format!(
                "converged {} {}: N={} shells vs the ray-marched volume: FLIP {:.5} 1-SSIM {:.5} \
                 RMSE {:.5}; vs its near half: FLIP {}",
                c.scene,
                c.view,
                c.shells,
                c.error.flip,
                c.error.dssim,
                c.error.rmse,
                c.near_half.map_or("-".into(), |e| format!("{:.5}", e.flip))
            ));
        }
        for (s, v, k, a) in &chart::knees(&result.rows).per_view {
            log(&format!(
                "knee {s} {v}: N={k}; --shells auto for this view: {a}"
            ));
        }
        for f in chart::write_outputs(&result, &scenes, out)? {
            log(&format!("wrote {}", f.display()));
        }
        // The viewer's LOD switches, on the demo sphere at the chart's size.
        let switches = lod_switch::switches(
            furbake_viewer::Gpu::headless()?,
            &scene::sphere_scene(),
            LOD_SWITCH_SHELLS,
            options.size,
            options.supersample,
        )?;
        for w in &switches {
            log(&format!(
                "lod switch {} {} -> {} shells at {:.0} px: FLIP {:.4}",
                w.direction, w.finer_shells, w.coarser_shells, w.sphere_px, w.error.flip
            ));
        }
        let mut written = Vec::new();
        csv::write(
            &out.join("lod_switch.csv"),
            &csv::Table::of(&switches),
            &mut written,
        )?;
        for f in written {
            log(&format!("wrote {}", f.display()));
        }
    }
    if options.part.encodings() {
        let scenes = load_scenes(&options.scenes, &options.fox_path())?;
        let gpu = furbake_viewer::Gpu::headless()?;
        let device = gpu.describe();
        let rows = encodings::measure(gpu, &scenes, &cfg, &mut log)?;
        for f in encodings::write_outputs(&rows, &device, out)? {
            log(&format!("wrote {}", f.display()));
        }
    }
    if options.part.stability() {
        // The sweeps that can use the Fox do so when it is there, and skip it otherwise.
        let fox = scene::fox_scene(&options.fox_path()).ok();
        let ctx = stability::Context {
            size: options.size.min(256),
            fox,
        };
        for f in stability::run_all(out, &ctx, &mut log)? {
            log(&format!("wrote {}", f.display()));
        }
    }
    Ok(())
}
