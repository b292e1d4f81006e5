//! `furbake bake`'s command line: the arguments and their parsers.

use std::path::PathBuf;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use furbake_core::bake::auto::DEFAULT_MAX_GAP_PX;
use furbake_core::params::{UvMode, ViewAssumption};
use furbake_core::NoiseKind;

#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    furbake bake                                 demo sphere into baked/demo_sphere.glb (as furbake demo)\n  \
    furbake bake fox.glb -o fox_fur.glb --length-rel 0.02 --shells 24\n  \
    furbake bake cube.obj --uv box -o cube_fur.gltf  (.gltf + .bin + .png)\n  \
    furbake bake fox.glb --budget 500K           the most shells under 500 000 bytes\n\n\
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
    /// Comb the fur (bake time; `_FUR` and the shells carry it, so stock viewers show it):
    /// `down`, `up` or X,Y,Z (a direction in the scene's space), `color` (a tangent-space flow
    /// map in COLOR_0's RG), `morph:K` (morph target K's displacements point where the fur
    /// should: blend-shape styling), or a flow map image (tangent-space RG at the mesh UVs: R
    /// towards +U, G towards the top of the image, 0.5 neutral).
    #[arg(long, value_name = "SOURCE", allow_hyphen_values = true)]
    pub comb: Option<String>,
    /// How flat the combed fur lies: 0 upright, 1 the most the shells allow (75° from
    /// upright; never closer than 10° to the skin).
    #[arg(long, requires = "comb", default_value_t = furbake_core::params::DEFAULT_COMB_STRENGTH)]
    pub comb_strength: f32,
    /// Draw the strands together into clumps (strands noise): 0 none, 1 the most; the fur
    /// reads as wet or coarse.
    #[arg(
        long,
        value_name = "AMOUNT",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub clump: f32,
    #[arg(long, value_name = "SIZE", value_parser = furbake_core::byte_size::parse,
        conflicts_with_all = ["shells", "target_px", "view"], help = budget_help())]
    pub budget: Option<u64>,
    /// KHR_mesh_quantization: 16/8-bit positions, normals, UVs (about half the bytes per vertex).
    #[arg(long)]
    pub quantize: bool,
    /// EXT_meshopt_compression: the fur's vertex and index data compressed (lossless; a few
    /// times smaller, more with --quantize). Readers need a meshopt decoder (three.js:
    /// MeshoptDecoder).
    #[arg(long)]
    pub compress: bool,
    /// Strand width in mesh units: the fur gets UVs of its own so a strand is this wide
    /// everywhere, whatever the input's UV layout (default 0.003 of the bounding-box diagonal).
    #[arg(long, conflicts_with_all = ["strand_width_rel", "input_uvs_for_fur"])]
    pub strand_width: Option<f32>,
    /// Strand width as a fraction of the bounding-box diagonal.
    #[arg(long, conflicts_with = "input_uvs_for_fur")]
    pub strand_width_rel: Option<f32>,
    /// Lay the fur noise on the input's own UVs (TEXCOORD_0), as format version 1 did:
    /// strand size then follows the UV layout.
    #[arg(long)]
    pub input_uvs_for_fur: bool,
    /// Total fur length in mesh units.
    #[arg(long, conflicts_with = "length_rel")]
    pub length: Option<f32>,
    /// Total fur length as a fraction of the bounding-box diagonal (default 0.03).
    #[arg(long)]
    pub length_rel: Option<f32>,
    /// Fur density: scales the alpha fit.
    #[arg(long, default_value_t = 1.0)]
    pub density: f32,
    /// The shell count the look is authored at: each shell gets its slab's opacity of that
    /// look, so another --shells changes the sampling, not the look.
    #[arg(long, default_value_t = furbake_core::format::DEFAULT_REFERENCE_SHELLS)]
    pub reference_shells: u32,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Noise kind: strands (round, tapering strands; the default: it reads as fur on real
    /// models) or classic (the technique's per-texel noise).
    #[arg(long, value_parser = PossibleValuesParser::new(NoiseKind::names())
        .map(|s| NoiseKind::from_name(&s).expect("a possible value")))]
    pub noise: Option<NoiseKind>,
    /// Noise texture size in pixels (64..=4096). Default: the smallest power of two that
    /// gives each strand 4 texels (512 at the default frequency), at most 1024.
    #[arg(long)]
    pub noise_size: Option<u32>,
    /// Noise features (strands) across the texture: one texture repeat is this many strand
    /// widths wide.
    #[arg(long, default_value_t = furbake_core::format::DEFAULT_NOISE_FREQUENCY)]
    pub noise_frequency: f32,
    /// Generate UVs when the input has none (or replace them): box or sphere projection.
    #[arg(long, value_parser = PossibleValuesParser::new(["box", "sphere"])
        .map(|s| if s == "box" { UvMode::Box } else { UvMode::Sphere }))]
    pub uv: Option<UvMode>,
    /// Grow fur only on this mesh (by name or #INDEX; repeatable). glTF: the others are
    /// carried without fur. OBJ: bake only this object.
    #[arg(long)]
    pub mesh: Vec<String>,
    /// Grow fur only on primitives with this material (by name or #INDEX; repeatable).
    #[arg(long)]
    pub material: Vec<String>,
    /// Grow no fur on this mesh or material (by name or #INDEX; repeatable); it is carried
    /// unchanged.
    #[arg(long)]
    pub exclude: Vec<String>,
    /// The fur's colour for every part, instead of each skin material's: `#RRGGBB` (sRGB) or
    /// `R,G,B` (linear, each in [0, 1]).
    #[arg(long, value_parser = parse_colour)]
    pub fur_colour: Option<[f32; 3]>,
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

/// `--budget`'s help, with the sizes it takes from their one source.
fn budget_help() -> String {
    format!(
        "Bake the most shells (1..=256) whose output fits SIZE, with the leanest encoding \
         (--quantize --compress, implied): the whole GLB, or a .gltf and the files beside it. \
         SIZE: {}. Reports the count chosen and the FLIP the study charts for it. Not with \
         --shells (the budget chooses the count); refused when even 1 shell is over SIZE.",
        furbake_core::byte_size::SYNTAX
    )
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

fn parse_colour(s: &str) -> Result<[f32; 3], String> {
    let bad = || format!("--fur-colour takes #RRGGBB or R,G,B (linear, in [0, 1]), got '{s}'");
    if let Some(hex) = s.strip_prefix('#') {
        if hex.len() != 6 {
            return Err(bad());
        }
        let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map_err(|_| bad());
        let srgb = |c: u8| furbake_core::technique::srgb_to_linear(c as f32 / 255.0);
        return Ok([srgb(byte(0)?), srgb(byte(2)?), srgb(byte(4)?)]);
    }
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [r, g, b] if [r, g, b].iter().all(|c| (0.0..=1.0).contains(c)) => Ok([r, g, b]),
        _ => Err(bad()),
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

    /// `--output`, or its default: `baked/demo_sphere.glb` for the demo, `<stem>_fur.glb`.
    pub fn output_path(&self) -> PathBuf {
        self.output.clone().unwrap_or_else(|| match &self.input {
            None => PathBuf::from("baked").join(format!("{}.glb", furbake_core::demo::DEMO_NAME)),
            Some(p) => PathBuf::from(format!(
                "{}_fur.glb",
                p.file_stem().map_or("out".into(), |s| s.to_string_lossy())
            )),
        })
    }
}
