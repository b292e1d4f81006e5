//! `furbake`: a thin command line over the bake core and the viewer.

mod bake_args;
mod bake_cmd;
mod decompress_cmd;
mod study_cmd;
mod view_cmd;

use std::path::PathBuf;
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
    Noise(NoiseArgs),
    /// Summarise a baked file and check it against FORMAT.md (exit code 1 on a breach).
    Inspect(InspectArgs),
    /// Preview a baked file with the fur shader: in a window, or offscreen with --screenshot.
    View(view_cmd::ViewArgs),
    /// Bake the built-in demo into baked/ and write a preview PNG beside it.
    Demo(DemoArgs),
    /// Shell count against image error, frame time and file size; the sweeps where shells fail.
    Study(study_cmd::StudyArgs),
    /// Decode a --compress file's meshopt views into a plain GLB (for Blender's importer).
    Decompress(decompress_cmd::DecompressArgs),
}

#[derive(clap::Args)]
struct DemoArgs {
    /// Folder for the baked demo and its preview.
    #[arg(long, default_value = "baked")]
    out_dir: PathBuf,
    /// Preview size, WIDTHxHEIGHT.
    #[arg(long, default_value = "800x600")]
    size: String,
}

#[derive(clap::Args)]
#[command(after_help = "Example:\n  furbake noise -o noise.png --size 512 --kind strands --seed 7")]
struct NoiseArgs {
    /// Output PNG.
    #[arg(short, long)]
    output: PathBuf,
    /// Width and height in pixels (64..=4096). Default: as `furbake bake` picks it, the
    /// smallest power of two giving each feature 4 texels, at most 1024.
    #[arg(long)]
    size: Option<u32>,
    /// `classic` (the technique's noise map) or `strands` (cellular, round strands).
    #[arg(long, default_value = "classic",
          value_parser = clap::builder::PossibleValuesParser::new(furbake_core::NoiseKind::names()))]
    kind: String,
    #[arg(long, default_value_t = 1)]
    seed: u32,
    /// Noise features (strands or cells) across the texture.
    #[arg(long, default_value_t = furbake_core::format::DEFAULT_NOISE_FREQUENCY)]
    frequency: f32,
}

#[derive(clap::Args)]
struct InspectArgs {
    file: PathBuf,
    /// The glTF/GLB the file was baked from: also check that the file keeps all of it (every
    /// node, mesh, primitive, material, texture, image and animation, byte for byte). Without
    /// it, the input the file records (`extras.furbake.source`) is checked when it is a glTF
    /// that exists.
    #[arg(long)]
    input: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Ctrl-C, SIGTERM, SIGHUP: remove the temporary file being written, if any, and exit 130.
    // A handler that cannot be installed only loses that cleanup.
    let _ = ctrlc::set_handler(|| furbake_core::write::cleanup_and_exit(130));
    let result = match cli.command {
        Command::Bake(args) => bake_cmd::run(&args),
        Command::Noise(args) => noise(&args),
        Command::Inspect(args) => inspect(&args),
        Command::View(args) => view_cmd::run(&args),
        Command::Demo(args) => demo(&args),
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

fn noise(args: &NoiseArgs) -> anyhow::Result<ExitCode> {
    let kind = furbake_core::NoiseKind::from_name(&args.kind).expect("clap checked the kind");
    let size = args
        .size
        .unwrap_or_else(|| furbake_core::noise::default_size(args.frequency));
    let texture = furbake_core::noise::generate(kind, size, args.frequency, args.seed)?;
    furbake_core::write::write_atomically(&args.output, &texture.to_png())?;
    Ok(ExitCode::SUCCESS)
}

fn inspect(args: &InspectArgs) -> anyhow::Result<ExitCode> {
    let mut report = furbake_core::inspect::check(&args.file)?;
    let recorded = || {
        let source = PathBuf::from(&report.source);
        let gltf = source
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"));
        (gltf && source.is_file()).then_some(source)
    };
    let input = args.input.clone().or_else(recorded);
    if let Some(input) = &input {
        let lost = furbake_core::inspect::kept(input, &args.file)?;
        report.problems.extend(
            lost.into_iter()
                .map(|l| format!("not kept from {}: {l}", input.display())),
        );
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("{}", report.file);
        println!("  format version  {}", report.format_version);
        println!(
            "  shells          {} (length {}, noise {} {} px)",
            report.shells, report.length, report.noise_kind, report.noise_size
        );
        println!(
            "  vertices        {} ({} per shell)",
            report.vertices, report.base_vertices
        );
        println!(
            "  triangles       {} ({} fur)",
            report.triangles, report.fur_triangles
        );
        println!("  bytes           {}", report.bytes);
        println!(
            "  layer range     {} ..= {}",
            report.layer_min, report.layer_max
        );
        println!("  attributes      {}", report.attributes.join(", "));
        println!(
            "  size budget     {:.1} bytes per vertex{}",
            report.bytes_per_vertex,
            if report.quantized {
                " (KHR_mesh_quantization)"
            } else {
                ""
            }
        );
        for (name, bytes) in &report.size_budget {
            println!(
                "    {name:<16} {bytes:>12} bytes ({:.1} %)",
                100.0 * *bytes as f64 / report.bytes.max(1) as f64
            );
        }
        if report.problems.is_empty() {
            println!("  format contract ok");
            if let Some(input) = &input {
                println!("  keeps everything of {}", input.display());
            }
        } else {
            for p in &report.problems {
                println!("  PROBLEM: {p}");
            }
        }
    }
    Ok(if report.problems.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The main job on its built-in default: bake the demo sphere as a bare `furbake bake` does
/// (the same file), then render it offscreen.
fn demo(args: &DemoArgs) -> anyhow::Result<ExitCode> {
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
