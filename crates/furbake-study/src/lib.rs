//! furbake's speed-against-accuracy study (`furbake study`): shell count against image error,
//! frame time and file size on fixed scenes, and the sweeps where shells fail. See
//! docs/study.md for the method and the results.

pub mod auto;
pub mod chart;
pub mod metrics;
pub mod plot;
pub mod scene;
pub mod stability;

use std::path::PathBuf;

use anyhow::Context;

/// `furbake study`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
    furbake study                          the chart and every sweep into docs/\n  \
    furbake study --part chart --size 128  the chart only, smaller renders")]
pub struct StudyArgs {
    /// Folder for the CSVs and figures.
    #[arg(long, default_value = "docs")]
    pub out: PathBuf,
    /// What to run: chart, stability or all.
    #[arg(long, default_value = "all", value_parser = ["all", "chart", "stability"])]
    pub part: String,
    /// Render size (square), pixels.
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Shell counts charted.
    #[arg(long, value_delimiter = ',', default_value = "2,4,8,16,32,64,128")]
    pub shells: Vec<u32>,
    /// Shells of the reference render (drawn instanced, see docs/study.md).
    #[arg(long, default_value_t = 1024)]
    pub reference_shells: u32,
    /// Frames averaged per frame-time figure.
    #[arg(long, default_value_t = 3)]
    pub frames: u32,
    /// Scenes: sphere, fox.
    #[arg(long, value_delimiter = ',', default_value = "sphere,fox")]
    pub scenes: Vec<String>,
    /// The Fox (default: ../shared/assets/Fox.glb beside the current folder).
    #[arg(long)]
    pub fox: Option<PathBuf>,
    /// Also save the renders of a few counts under OUT/renders.
    #[arg(long)]
    pub save_renders: bool,
}

pub fn load_scenes(
    names: &[String],
    fox: Option<&std::path::Path>,
) -> anyhow::Result<Vec<scene::Scene>> {
    names
        .iter()
        .map(|n| match n.as_str() {
            "sphere" => Ok(scene::sphere_scene()),
            "fox" => {
                let path = fox
                    .map(PathBuf::from)
                    .unwrap_or_else(|| scene::fox_path(std::path::Path::new(".")));
                scene::fox_scene(&path)
            }
            other => anyhow::bail!("unknown scene `{other}` (expected sphere or fox)"),
        })
        .collect()
}

/// Runs the study and writes its outputs under `args.out`.
pub fn run(args: &StudyArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let started = std::time::Instant::now();
    let mut log = |m: &str| eprintln!("[{:6.1} s] {m}", started.elapsed().as_secs_f64());
    if args.part == "all" || args.part == "chart" {
        let scenes = load_scenes(&args.scenes, args.fox.as_deref())?;
        let gpu = furbake_viewer::Gpu::headless()?;
        let fins = if scene::FINS_IN_CORE {
            vec![false, true]
        } else {
            vec![false]
        };
        let cfg = chart::ChartConfig {
            shells: args.shells.clone(),
            reference_shells: args.reference_shells,
            size: args.size,
            frames: args.frames,
            fins,
        };
        let renders = args.out.join("renders");
        if args.save_renders {
            std::fs::create_dir_all(&renders)?;
        }
        let result = chart::measure(
            gpu,
            &scenes,
            &cfg,
            args.save_renders.then_some(renders.as_path()),
            &mut log,
        )?;
        for c in &result.checks {
            log(&format!(
                "check {} {}: merged vs instanced at N={}: 1-SSIM {:.5} RMSE {:.5}",
                c.scene, c.view, c.shells, c.error.dssim, c.error.rmse
            ));
        }
        for (s, v, k, a) in &chart::knees(&result, &scenes).per_view {
            log(&format!(
                "knee {s} {v}: N={k}; --shells auto for this view: {a}"
            ));
        }
        for f in chart::write_outputs(&result, &scenes, &args.out)? {
            log(&format!("wrote {}", f.display()));
        }
    }
    if args.part == "all" || args.part == "stability" {
        for f in stability::run_all(&args.out, args.size.min(256), &mut log)? {
            log(&format!("wrote {}", f.display()));
        }
    }
    Ok(())
}
