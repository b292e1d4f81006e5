//! `furbake decompress`: a `--compress` file (or any meshopt-compressed glTF) as the plain GLB
//! it encodes, for readers without a meshopt decoder (Blender's glTF importer). The core's
//! `load` does the work; the fur keeps its by-vertex numbering, which its
//! record states.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use furbake_core::load::decompress;

#[derive(clap::Args)]
#[command(after_help = "Example:\n  furbake decompress fox_fur.glb -o fox_fur_plain.glb")]
pub struct DecompressArgs {
    /// A glTF or GLB with EXT_meshopt_compression or KHR_meshopt_compression buffer views.
    input: PathBuf,
    /// The plain GLB to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Largest output, in MiB.
    #[arg(long, default_value_t = furbake_core::params::DEFAULT_MAX_OUTPUT_BYTES >> 20)]
    max_output: u64,
}

pub fn run(args: &DecompressArgs) -> anyhow::Result<ExitCode> {
    let (input, output) = (&args.input, &args.output);
    if !output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
    {
        bail!("{}: the output is a GLB: name it .glb", output.display());
    }
    furbake_core::write::refuse_overwriting_inputs(std::slice::from_ref(input), output)?;
    let max_bytes = args.max_output.saturating_mul(1 << 20);
    let meta =
        std::fs::metadata(input).with_context(|| format!("{}: cannot read", input.display()))?;
    if !meta.is_file() {
        bail!("{}: not a regular file", input.display());
    }
    if meta.len() > max_bytes {
        bail!(
            "{}: {} MiB, over the limit of {} MiB (--max-output)",
            input.display(),
            meta.len() >> 20,
            args.max_output
        );
    }
    let bytes =
        std::fs::read(input).with_context(|| format!("{}: cannot read", input.display()))?;
    let base = input.parent().unwrap_or(std::path::Path::new("."));
    let plain = decompress(&bytes, input, Some(base), max_bytes)?;
    if let std::borrow::Cow::Borrowed(_) = plain {
        bail!(
            "{}: uses no meshopt compression: nothing to decompress",
            input.display()
        );
    }
    furbake_core::write::write_atomically(output, &plain)?;
    eprintln!(
        "{}: {:.2} MiB → {}: {:.2} MiB",
        input.display(),
        bytes.len() as f64 / (1 << 20) as f64,
        output.display(),
        plain.len() as f64 / (1 << 20) as f64
    );
    Ok(ExitCode::SUCCESS)
}
