//! `furbake inspect`: a baked file's summary and its check against FORMAT.md (and, with its
//! input, what it keeps of it).

use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct InspectArgs {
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

pub fn run(args: &InspectArgs) -> anyhow::Result<ExitCode> {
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
        let clump = if report.clump > 0.0 {
            format!(", clump {}", report.clump)
        } else {
            String::new()
        };
        println!(
            "  shells          {} (length {}, noise {} {} px{clump})",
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
        match &report.comb {
            Some(c) => println!(
                "  comb            {}, strength {} (the fur leans {:.1}° from the normal on average)",
                c.source, c.strength, report.mean_lean_deg
            ),
            None => println!(
                "  comb            none (the fur leans {:.1}° from the normal on average)",
                report.mean_lean_deg
            ),
        }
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
