//! `furbake demo`: the main job on its built-in default.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

use crate::{bake_cmd, view_cmd};

#[derive(clap::Args)]
pub struct DemoArgs {
    /// Folder for the baked demo and its preview.
    #[arg(long, default_value = "baked")]
    pub out_dir: PathBuf,
    /// Preview size, WIDTHxHEIGHT.
    #[arg(long, default_value = "800x600")]
    pub size: String,
}

/// The main job on its built-in default: bake the demo sphere as a bare `furbake bake` does
/// (the same file), then render it offscreen.
pub fn run(args: &DemoArgs) -> anyhow::Result<ExitCode> {
    let name = furbake_core::demo::DEMO_NAME;
    let glb = args.out_dir.join(format!("{name}.glb"));
    let png = args.out_dir.join(format!("{name}.png"));
    let bake = bake_cmd::BakeArgs::parse_from(["bake", "-o", &glb.to_string_lossy()]);
    bake_cmd::run(&bake)?;
    #[derive(Parser)]
    struct ViewCli {
        #[command(flatten)]
        view: view_cmd::ViewArgs,
    }
    let view = ViewCli::parse_from([
        "view",
        &glb.to_string_lossy(),
        "--screenshot",
        &png.to_string_lossy(),
        "--size",
        &args.size,
        "--camera",
        "30,15",
    ]);
    view_cmd::run(&view.view)?;
    eprintln!("preview → {}", png.display());
    Ok(ExitCode::SUCCESS)
}
