//! `furbake bake`: load → prepare → noise → shells → write, with a progress bar.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use furbake_core::{bake, demo, load, noise, params::UvMode, prepare, write, BakeParams, Length};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    furbake bake                                 demo sphere into baked/demo_sphere.glb\n  \
    furbake bake fox.glb -o fox_fur.glb --length-rel 0.02 --shells 24\n  \
    furbake bake cube.obj --uv box -o cube_fur.gltf  (.gltf + .bin + .png)\n\n\
    An existing output file is replaced (atomically); the input (and any buffer file it uses)\n\
    is never written. An interrupted bake (Ctrl-C, SIGTERM, SIGHUP) leaves no partial or\n\
    temporary file; after a SIGKILL, a later bake into that folder removes the orphaned\n\
    .furbake-<pid>-*.tmp file once it is a minute old (Linux).")]
pub struct BakeArgs {
    /// Input mesh (.glb, .gltf or .obj). Omitted: the built-in demo sphere.
    pub input: Option<PathBuf>,
    /// Output file: .glb (default) or .gltf (+ .bin + .png beside it).
    /// Default: baked/<name>.glb for the demo, <input stem>_fur.glb in the current folder otherwise.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Number of fur shells above the skin (1..=256), or `auto` (needs --target-px or --view):
    /// the fewest shells whose on-screen spacing stays under --max-gap-px.
    #[arg(long, default_value = "32")]
    pub shells: String,
    /// For --shells auto: the fur's on-screen length in pixels.
    #[arg(long, conflicts_with = "view")]
    pub target_px: Option<f32>,
    /// For --shells auto: the view to assume, DISTANCE,FOV_DEG,HEIGHT_PX (camera distance in mesh
    /// units, vertical field of view, image height); the fur is seen side-on.
    #[arg(long, value_parser = parse_view)]
    pub view: Option<furbake_core::bake::auto::ViewAssumption>,
    /// For --shells auto: largest on-screen gap between shells that still reads as fur.
    #[arg(long, default_value_t = furbake_core::bake::auto::DEFAULT_MAX_GAP_PX)]
    pub max_gap_px: f32,
    /// Add fins along the mesh edges, shown near silhouettes (FORMAT.md, "Fins").
    #[arg(long)]
    pub fins: bool,
    /// Add levels of detail: index lists over every 2nd, 4th, … shell (FORMAT.md).
    #[arg(long)]
    pub lods: bool,
    /// Keep the full length where the surface is concave (by default the fur is shortened
    /// there so the shells do not fold).
    #[arg(long)]
    pub no_shortening: bool,
    /// Fur length mask: a greyscale image sampled at the mesh UVs (black: bald), or `color` for
    /// the input's COLOR_0. Zero length grows no fur: those triangles get no shells.
    #[arg(long)]
    pub length_mask: Option<String>,
    /// Fur density mask: an image sampled at the UVs, or `color` for COLOR_0 (in `_FUR_MASK`).
    #[arg(long)]
    pub density_mask: Option<String>,
    /// KHR_mesh_quantization: 16/8-bit positions, normals, UVs (about half the bytes per vertex).
    #[arg(long)]
    pub quantize: bool,
    /// Total fur length in mesh units.
    #[arg(long, conflicts_with = "length_rel")]
    pub length: Option<f32>,
    /// Total fur length as a fraction of the bounding-box diagonal (default 0.03).
    #[arg(long)]
    pub length_rel: Option<f32>,
    /// Fur density: scales the alpha fit.
    #[arg(long, default_value_t = 1.0)]
    pub density: f32,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Noise kind: classic (the technique's) or strands (round, tapering strands).
    #[arg(long, default_value = "classic", value_parser = ["classic", "strands"])]
    pub noise: String,
    /// Noise texture size in pixels (64..=4096).
    #[arg(long, default_value_t = 512)]
    pub noise_size: u32,
    /// Noise features across the texture (more: thinner strands).
    #[arg(long, default_value_t = 128.0)]
    pub noise_frequency: f32,
    /// Generate UVs when the input has none (or replace them): box or sphere projection.
    #[arg(long, value_parser = ["box", "sphere"])]
    pub uv: Option<String>,
    /// Bake only the mesh (glTF) or object (OBJ) with this name.
    #[arg(long)]
    pub mesh: Option<String>,
    /// Let external buffer/image URIs point outside the input's folder.
    #[arg(long)]
    pub allow_outside: bool,
    /// Refuse a bake whose output (or input file, or loaded mesh) would exceed this many MiB;
    /// the refusal states the estimate.
    #[arg(long, default_value_t = 2048)]
    pub max_output: u64,
    /// No progress bar, no summary.
    #[arg(short, long)]
    pub quiet: bool,
    /// Print a machine-readable summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

impl BakeArgs {
    /// Parse bake arguments from words, as `furbake bake WORDS...` would.
    pub fn parse_from<'a>(words: impl IntoIterator<Item = &'a str>) -> BakeArgs {
        #[derive(clap::Parser)]
        struct Wrapper {
            #[command(flatten)]
            bake: BakeArgs,
        }
        <Wrapper as clap::Parser>::parse_from(words).bake
    }

    fn params(&self, source: String) -> anyhow::Result<BakeParams> {
        let length = match (self.length, self.length_rel) {
            (Some(l), _) => Length::Absolute(l),
            (None, Some(r)) => Length::Relative(r),
            (None, None) => Length::default(),
        };
        let uv = match self.uv.as_deref() {
            Some("box") => UvMode::Box,
            Some("sphere") => UvMode::Sphere,
            _ => UvMode::Input,
        };
        let mask =
            |m: &Option<String>| -> anyhow::Result<Option<furbake_core::bake::masks::MaskSource>> {
                Ok(match m.as_deref() {
                    None => None,
                    Some("color") => Some(furbake_core::bake::masks::MaskSource::VertexColor),
                    Some(path) => Some(furbake_core::bake::masks::MaskSource::from_image(
                        Path::new(path),
                    )?),
                })
            };
        Ok(BakeParams {
            length_mask: mask(&self.length_mask)?,
            density_mask: mask(&self.density_mask)?,
            shells: 0, // resolved once the mesh is known (--shells auto)
            fins: self.fins,
            lods: self.lods,
            concave_shortening: !self.no_shortening,
            length,
            density: self.density,
            seed: self.seed,
            noise_kind: noise::NoiseKind::from_name(&self.noise).expect("clap checked the kind"),
            noise_size: self.noise_size,
            noise_frequency: self.noise_frequency,
            uv,
            source,
            max_output_bytes: self.max_output.saturating_mul(1 << 20),
            ..BakeParams::default()
        })
    }
}

fn parse_view(s: &str) -> Result<furbake_core::bake::auto::ViewAssumption, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    match v[..] {
        [distance, fov, height] if distance > 0.0 && fov > 0.0 && fov < 180.0 && height >= 1.0 => {
            Ok(furbake_core::bake::auto::ViewAssumption {
                distance,
                vertical_fov_deg: fov,
                resolution_px: height as u32,
            })
        }
        _ => Err("expected DISTANCE,FOV_DEG,HEIGHT_PX with positive values, e.g. 3,45,1080".into()),
    }
}

/// Resolve `--shells`: a number, or `auto` from the fur's on-screen length.
fn resolve_shells(args: &BakeArgs, length: f32) -> anyhow::Result<(u32, Option<String>)> {
    if args.shells != "auto" {
        let n = args.shells.parse::<u32>().map_err(|_| {
            anyhow::anyhow!(
                "--shells must be a number in 1..=256 or `auto`, got '{}'",
                args.shells
            )
        })?;
        return Ok((n, None));
    }
    let (fur_px, assumed) = match (args.target_px, args.view) {
        (Some(px), _) if px.is_finite() && px > 0.0 => (px, format!("--target-px {px}")),
        (Some(px), _) => bail!("--target-px must be positive, got {px}"),
        (None, Some(v)) => (
            v.pixels(length),
            format!(
                "fur {length:.4} units seen side-on from {} units, {}° vertical fov, {} px high",
                v.distance, v.vertical_fov_deg, v.resolution_px
            ),
        ),
        (None, None) => bail!("--shells auto needs --target-px P (the fur's on-screen length) or --view DISTANCE,FOV_DEG,HEIGHT_PX"),
    };
    let choice = furbake_core::bake::auto::auto_shells(fur_px, args.max_gap_px);
    Ok((
        choice.shells,
        Some(format!(
            "--shells auto chose {} ({}; assuming {assumed})",
            choice.shells, choice.reason
        )),
    ))
}

fn default_output(input: Option<&Path>, name: &str) -> PathBuf {
    match input {
        None => PathBuf::from("baked").join(format!("{name}.glb")),
        Some(p) => {
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "out".into());
            PathBuf::from(format!("{stem}_fur.glb"))
        }
    }
}

/// Every file a bake to `output` writes: the file itself, and for `.gltf` its `.bin` and `.png`.
fn output_files(output: &Path) -> Vec<PathBuf> {
    let mut files = vec![output.to_path_buf()];
    let is_gltf = output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
    if is_gltf {
        files.push(output.with_extension("bin"));
        files.push(output.with_extension("png"));
    }
    files
}

/// Refuse to write over the input, whichever way the two paths are spelled.
fn refuse_overwriting_input(input: &Path, output: &Path) -> anyhow::Result<()> {
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => input == output,
    };
    if same {
        bail!(
            "{}: the output path is the input {}; furbake never overwrites its input",
            output.display(),
            input.display()
        );
    }
    Ok(())
}

pub fn run(args: &BakeArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let bar = if args.quiet || args.json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(5)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{pos}/{len}] {msg} ({elapsed})")
            .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(120));

    bar.set_message("loading");
    // The input and every file it pulled in (external buffers): none may be written.
    let mut inputs: Vec<PathBuf> = Vec::new();
    let (mesh, mut warnings, source) = match &args.input {
        None => (demo::default_demo(), Vec::new(), "demo:sphere".to_string()),
        Some(path) => {
            let loaded = load::load(
                path,
                &load::LoadOptions {
                    mesh_name: args.mesh.clone(),
                    allow_outside: args.allow_outside,
                    max_bytes: args.max_output.saturating_mul(1 << 20),
                },
            )?;
            inputs.push(path.clone());
            inputs.extend(loaded.external_files);
            (loaded.mesh, loaded.warnings, path.display().to_string())
        }
    };
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(args.input.as_deref(), &mesh.name));
    for input in &inputs {
        for out in output_files(&output) {
            refuse_overwriting_input(input, &out)?;
        }
    }
    for w in &warnings {
        bar.suspend(|| eprintln!("warning: {source}: {w}"));
    }
    let mut params = args.params(source.clone())?;
    bar.inc(1);

    bar.set_message("preparing the base mesh (normals, UVs, meshopt, weld)");
    let prepared = prepare::prepare(mesh, params.uv, &source)?;
    let length = bake::resolve_length(params.length, &prepared.mesh)?;
    let (shells, auto_note) = resolve_shells(args, length)?;
    params.shells = shells;
    if let Some(note) = &auto_note {
        if !args.quiet {
            bar.suspend(|| eprintln!("{note}"));
        }
    }
    // Fur longer than a concave radius folds the shells: say where and how much.
    if let Some(w) = bake::fold_warning(&prepared, length, &params)? {
        bar.suspend(|| eprintln!("warning: {source}: {w}"));
        warnings.push(w);
    }
    bar.inc(1);

    bar.set_message("generating the noise texture");
    let texture = noise::generate(
        params.noise_kind,
        params.noise_size,
        params.noise_frequency,
        params.seed,
    )?;
    bar.inc(1);

    bar.set_message(format!("baking {} shells", params.shells));
    let mut asset = bake::bake_prepared(&prepared, length, texture, &params)?;
    let float_bytes_per_vertex = bake::quantize::bytes_per_vertex(&asset.layout);
    if args.quantize {
        asset = bake::quantize::quantize(&asset);
        if !args.quiet && !args.json {
            let q = bake::quantize::bytes_per_vertex(&asset.layout);
            bar.suspend(|| {
                eprintln!("quantized: {q} bytes per shell vertex (float: {float_bytes_per_vertex})")
            });
        }
    }
    bar.inc(1);

    bar.set_message(format!("writing {}", output.display()));
    if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the output folder", dir.display()))?;
    }
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let written = match ext.as_deref() {
        Some("gltf") => write::write_gltf(&asset, &output)?,
        Some("glb") | None => {
            write::write_glb(&asset, &output)?;
            vec![output.clone()]
        }
        Some(other) => bail!(
            "{}: unknown output type '.{other}' (use .glb or .gltf)",
            output.display()
        ),
    };
    bar.inc(1);
    bar.finish_and_clear();

    let bytes: u64 = written
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    let summary = serde_json::json!({
        "output": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "source": source,
        "shells": params.shells,
        "length": length,
        "base_vertices": asset.layout.base_vertices,
        "vertices": asset.layout.vertex_count,
        "triangles": asset.triangle_count(),
        "bytes": bytes,
        "warnings": warnings,
        "shells_auto": auto_note,
        "fins": asset.layout.fins,
        "bytes_per_vertex": bake::quantize::bytes_per_vertex(&asset.layout),
        "float_bytes_per_vertex": float_bytes_per_vertex,
        "lods": asset.extras.lods.len(),
        "seconds": started.elapsed().as_secs_f64(),
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else if !args.quiet {
        eprintln!(
            "baked {} shells × {} vertices = {} vertices, {} triangles, {} bytes → {} ({:.2} s)",
            params.shells,
            asset.layout.base_vertices,
            asset.layout.vertex_count,
            asset.triangle_count(),
            bytes,
            output.display(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(ExitCode::SUCCESS)
}
