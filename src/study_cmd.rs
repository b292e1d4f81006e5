//! `furbake study`: the command line of the study. It fills a `furbake_study::StudyOptions`;
//! the study itself is the library's.

use std::path::PathBuf;
use std::process::ExitCode;

use furbake_study::{Part, SceneName, StudyOptions};

/// The defaults are the library's.
fn defaults() -> StudyOptions {
    StudyOptions::default()
}

/// `furbake study`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
    furbake study                          the chart and every sweep into docs/\n  \
    furbake study --part chart --size 128  the chart only, smaller renders")]
pub struct StudyArgs {
    /// Folder for the CSVs and figures.
    #[arg(long, default_value_os_t = defaults().out)]
    pub out: PathBuf,
    /// What to run: all, chart, encodings or stability.
    #[arg(long, default_value_t = defaults().part)]
    pub part: Part,
    /// Render size (square), pixels.
    #[arg(long, default_value_t = defaults().size)]
    pub size: u32,
    /// Shell counts charted.
    #[arg(long, value_delimiter = ',', default_values_t = defaults().shells)]
    pub shells: Vec<u32>,
    /// Shells of the reference render (drawn instanced, see docs/study.md).
    #[arg(long, default_value_t = defaults().reference_shells)]
    pub reference_shells: u32,
    /// Frames averaged per frame-time figure.
    #[arg(long, default_value_t = defaults().frames)]
    pub frames: u32,
    /// Supersampling per axis of the compared images (renders K times larger, box-filtered).
    #[arg(long, default_value_t = defaults().supersample)]
    pub supersample: u32,
    /// Scenes: sphere, fox.
    #[arg(long, value_delimiter = ',', default_values_t = defaults().scenes)]
    pub scenes: Vec<SceneName>,
    /// The Fox (default: ../shared/assets/Fox.glb beside the current folder).
    #[arg(long)]
    pub fox: Option<PathBuf>,
    /// Also save the renders of a few counts under OUT/renders.
    #[arg(long)]
    pub save_renders: bool,
}

impl StudyArgs {
    pub fn options(&self) -> StudyOptions {
        StudyOptions {
            out: self.out.clone(),
            part: self.part,
            size: self.size,
            shells: self.shells.clone(),
            reference_shells: self.reference_shells,
            frames: self.frames,
            supersample: self.supersample,
            scenes: self.scenes.clone(),
            fox: self.fox.clone(),
            save_renders: self.save_renders,
        }
    }
}

pub fn run(args: &StudyArgs) -> anyhow::Result<ExitCode> {
    furbake_study::run(&args.options())?;
    Ok(ExitCode::SUCCESS)
}
