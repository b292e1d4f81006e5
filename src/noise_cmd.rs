//! `furbake noise`: a fur noise texture on its own.

use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
#[command(after_help = "Example:\n  furbake noise -o noise.png --size 512 --kind strands --seed 7")]
pub struct NoiseArgs {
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
    /// Draw the strands together into clumps (`strands` only): 0 none, 1 the most.
    #[arg(
        long,
        value_name = "AMOUNT",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    clump: f32,
}

pub fn run(args: &NoiseArgs) -> anyhow::Result<ExitCode> {
    let kind = furbake_core::NoiseKind::from_name(&args.kind).expect("clap checked the kind");
    let size = args
        .size
        .unwrap_or_else(|| furbake_core::noise::default_size(args.frequency));
    let texture = furbake_core::noise::generate(kind, size, args.frequency, args.seed, args.clump)?;
    furbake_core::write::write_atomically(&args.output, &texture.to_png())?;
    Ok(ExitCode::SUCCESS)
}
