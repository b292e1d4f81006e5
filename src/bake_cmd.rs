//! `furbake bake`: arguments → [`BakeParams`], then `pipeline::run` with a progress bar, then
//! `write::write` and the summary.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use furbake_core::bake::{auto::DEFAULT_MAX_GAP_PX, quantize::bytes_per_vertex};
use furbake_core::params::{AutoTarget, FurOnScreen, MaskSource, Shells, UvMode, ViewAssumption};
use furbake_core::pipeline::{self, Input, Progress, Stage};
use furbake_core::{demo, write, BakeParams, Length, NoiseKind};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    furbake bake                                 demo sphere into baked/demo_sphere.glb (as furbake demo)\n  \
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
    #[arg(long, default_value = "32", value_parser = parse_shells)]
    pub shells: ShellsArg,
    /// For --shells auto: the fur's on-screen length in pixels.
    #[arg(long, conflicts_with = "view")]
    pub target_px: Option<f32>,
    /// For --shells auto: the view to assume, DISTANCE,FOV_DEG,HEIGHT_PX (camera distance in mesh
    /// units, vertical field of view, image height); the fur is seen side-on.
    #[arg(long, value_parser = parse_view)]
    pub view: Option<ViewAssumption>,
    /// For --shells auto: largest on-screen gap between shells that still reads as fur.
    #[arg(long, default_value_t = DEFAULT_MAX_GAP_PX)]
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
    /// Noise kind: classic (the technique's) or strands (round, tapering strands). Default:
    /// classic, or strands for the demo sphere (the same file as `furbake demo`).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(NoiseKind::names()))]
    pub noise: Option<String>,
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

/// `--shells`: a count, or `auto`.
#[derive(Debug, Clone, Copy)]
pub enum ShellsArg {
    Fixed(u32),
    Auto,
}

fn parse_shells(s: &str) -> Result<ShellsArg, String> {
    match s {
        "auto" => Ok(ShellsArg::Auto),
        n => n
            .parse()
            .map(ShellsArg::Fixed)
            .map_err(|_| format!("--shells must be a number in 1..=256 or `auto`, got '{s}'")),
    }
}

fn parse_view(s: &str) -> Result<ViewAssumption, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    match v[..] {
        [distance, fov, height] if distance > 0.0 && fov > 0.0 && fov < 180.0 && height >= 1.0 => {
            Ok(ViewAssumption {
                distance,
                vertical_fov_deg: fov,
                resolution_px: height as u32,
            })
        }
        _ => Err("expected DISTANCE,FOV_DEG,HEIGHT_PX with positive values, e.g. 3,45,1080".into()),
    }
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

    /// The bake's parameters, checked before anything is loaded (masks are read last).
    fn params(&self, output: &Path) -> anyhow::Result<BakeParams> {
        let fur = match (self.target_px, self.view) {
            (Some(px), _) => Some(FurOnScreen::Pixels(px)),
            (None, Some(v)) => Some(FurOnScreen::View(v)),
            (None, None) => None,
        };
        let shells = match (self.shells, fur) {
            (ShellsArg::Fixed(n), _) => Shells::Fixed(n),
            (ShellsArg::Auto, Some(fur)) => Shells::Auto(AutoTarget { fur, max_gap_px: self.max_gap_px }),
            (ShellsArg::Auto, None) => anyhow::bail!("--shells auto needs --target-px P (the fur's on-screen length) or --view DISTANCE,FOV_DEG,HEIGHT_PX"),
        };
        let noise_kind = match (&self.noise, &self.input) {
            (Some(name), _) => NoiseKind::from_name(name).expect("clap checked the kind"),
            (None, None) => demo::DEMO_NOISE,
            (None, Some(_)) => NoiseKind::default(),
        };
        let mut params = BakeParams {
            shells,
            noise_kind,
            fins: self.fins,
            lods: self.lods,
            concave_shortening: !self.no_shortening,
            quantize: self.quantize,
            length: match (self.length, self.length_rel) {
                (Some(l), _) => Length::Absolute(l),
                (None, Some(r)) => Length::Relative(r),
                (None, None) => Length::default(),
            },
            density: self.density,
            seed: self.seed,
            noise_size: self.noise_size,
            noise_frequency: self.noise_frequency,
            uv: match self.uv.as_deref() {
                Some("box") => UvMode::Box,
                Some("sphere") => UvMode::Sphere,
                _ => UvMode::Input,
            },
            mesh_name: self.mesh.clone(),
            allow_outside: self.allow_outside,
            max_output_bytes: self.max_output.saturating_mul(1 << 20),
            output: Some(output.to_path_buf()),
            ..BakeParams::default()
        };
        params.check()?;
        write::output_files(output)?; // an unknown extension is refused before the load
        let mask = |m: &Option<String>| -> anyhow::Result<Option<MaskSource>> {
            Ok(match m.as_deref() {
                None => None,
                Some("color") => Some(MaskSource::VertexColor),
                Some(path) => Some(MaskSource::from_image(Path::new(path))?),
            })
        };
        params.length_mask = mask(&self.length_mask)?;
        params.density_mask = mask(&self.density_mask)?;
        Ok(params)
    }
}

/// The progress bar: a step per stage, warnings and notes printed above it.
struct Bar {
    bar: ProgressBar,
    source: String,
    quiet: bool,
    started: bool,
}

impl Bar {
    fn step(&mut self, message: String) {
        if std::mem::replace(&mut self.started, true) {
            self.bar.inc(1)
        }
        self.bar.set_message(message);
    }
}

impl Progress for Bar {
    fn stage(&mut self, stage: Stage) {
        self.step(stage.describe());
    }
    fn warning(&mut self, message: &str) {
        self.bar
            .suspend(|| eprintln!("warning: {}: {message}", self.source));
    }
    fn note(&mut self, message: &str) {
        if !self.quiet {
            self.bar.suspend(|| eprintln!("{message}"))
        }
    }
}

pub fn run(args: &BakeArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let output = args.output.clone().unwrap_or_else(|| match &args.input {
        None => PathBuf::from("baked").join(format!("{}.glb", demo::DEMO_NAME)),
        Some(p) => PathBuf::from(format!(
            "{}_fur.glb",
            p.file_stem().map_or("out".into(), |s| s.to_string_lossy())
        )),
    });
    let params = args.params(&output)?;
    let input = args.input.clone().map_or(Input::Demo, Input::File);
    let bar = if args.quiet || args.json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(Stage::COUNT + 1)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{pos}/{len}] {msg} ({elapsed})")
            .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(120));
    let source = args
        .input
        .as_ref()
        .map_or(demo::DEMO_SOURCE.into(), |p| p.display().to_string());
    let mut progress = Bar {
        bar,
        source,
        quiet: args.quiet,
        started: false,
    };
    let baked = pipeline::run(input, &params, &mut progress)?;
    progress.step(format!("writing {}", output.display()));
    let written = write::write(&output, &baked.asset)?;
    progress.bar.finish_and_clear();

    let asset = &baked.asset;
    let bytes: u64 = written
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    let (shells, seconds) = (asset.extras.shells, started.elapsed().as_secs_f64());
    if args.json {
        let summary = serde_json::json!({
            "output": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "source": asset.extras.source, "shells": shells, "length": asset.extras.length,
            "base_vertices": asset.layout.base_vertices, "vertices": asset.layout.vertex_count,
            "triangles": asset.triangle_count(), "bytes": bytes, "warnings": baked.warnings,
            "shells_auto": baked.shells_auto, "fins": asset.layout.fins,
            "bytes_per_vertex": bytes_per_vertex(&asset.layout),
            "float_bytes_per_vertex": baked.float_bytes_per_vertex,
            "lods": asset.extras.lods.len(), "seconds": seconds,
        });
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else if !args.quiet {
        eprintln!(
            "baked {shells} shells × {} vertices = {} vertices, {} triangles, {bytes} bytes → {} ({seconds:.2} s)",
            asset.layout.base_vertices, asset.layout.vertex_count, asset.triangle_count(), output.display(),
        );
    }
    Ok(ExitCode::SUCCESS)
}
