//! `furbake`: a thin command line over the bake core and the viewer.

mod bake_args;
mod bake_cmd;
mod decompress_cmd;
mod demo_cmd;
mod inspect_cmd;
mod noise_cmd;
mod study_cmd;
mod view_cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "furbake",
    version,
    about = "Bake shell fur into one merged glTF vertex buffer, and preview it",
    after_help = "Examples:\n  \
        furbake bake                                   bake the built-in demo sphere into baked/\n  \
        furbake bake fox.glb -o fox_fur.glb --shells 24 --length-rel 0.02\n  \
        furbake bake scan.obj --uv sphere --noise strands -o scan_fur.gltf\n  \
        furbake noise -o noise.png --size 512 --kind strands --seed 7\n  \
        furbake inspect fox_fur.glb --json"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Bake a mesh (GLB, glTF or OBJ) into a fur GLB; with no input, the built-in demo sphere.
    Bake(bake_cmd::BakeArgs),
    /// Write a fur noise texture on its own.
    Noise(noise_cmd::NoiseArgs),
    /// Summarise a baked file and check it against FORMAT.md (exit code 1 on a breach).
    Inspect(inspect_cmd::InspectArgs),
    /// Preview a baked file with the fur shader: in a window, or offscreen with --screenshot.
    View(view_cmd::ViewArgs),
    /// Bake the built-in demo into baked/ and write a preview PNG beside it.
    Demo(demo_cmd::DemoArgs),
    /// Shell count against image error, frame time and file size; the sweeps where shells fail.
    Study(study_cmd::StudyArgs),
    /// Decode a --compress file's meshopt views into a plain GLB (for Blender's importer).
    Decompress(decompress_cmd::DecompressArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Ctrl-C, SIGTERM, SIGHUP: remove the temporary file being written, if any, and exit 130.
    // A handler that cannot be installed only loses that cleanup.
    let _ = ctrlc::set_handler(|| furbake_core::write::cleanup_and_exit(130));
    let result = match cli.command {
        Command::Bake(args) => bake_cmd::run(&args),
        Command::Noise(args) => noise_cmd::run(&args),
        Command::Inspect(args) => inspect_cmd::run(&args),
        Command::View(args) => view_cmd::run(&args),
        Command::Demo(args) => demo_cmd::run(&args),
        Command::Study(args) => study_cmd::run(&args),
        Command::Decompress(args) => decompress_cmd::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", report(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each cause once: the core's messages already end with their
/// cause ("x.glb: cannot read: No such file or directory"), which the chain would repeat.
fn report(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !out.contains(&cause) {
            out = format!("{out}: {cause}");
        }
    }
    out
}
