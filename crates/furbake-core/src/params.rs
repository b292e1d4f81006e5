//! Everything a bake needs to know, in [`BakeParams`], and its check ([`BakeParams::check`]),
//! which runs before any expensive work. The format's records (`extras.furbake`) are in
//! [`crate::format`].

use std::path::Path;

use crate::error::{Error, Result};
use crate::format::{NoiseKind, MAX_SHELLS, MAX_TEXTURE_SIZE, NOISE_MAX_SIZE, NOISE_MIN_SIZE};

// The format's records, where older code imports them from.
pub use crate::format::{
    ExtrasRoot, FinInfo, FurExtras, LodLevel, PrimitiveIndices, ShaderDefaults, FORMAT_VERSION,
};

/// Total fur length: absolute (mesh units) or relative to the bounding-box diagonal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Length {
    Absolute(f32),
    Relative(f32),
}

impl Default for Length {
    fn default() -> Self {
        Length::Relative(0.03)
    }
}

/// How to get UVs when the input has none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UvMode {
    /// Use the input's UVs; error when there are none.
    #[default]
    Input,
    Box,
    Sphere,
    /// The input's UVs; a box projection when it has none (embedding pipelines, fuzzing).
    InputOrBox,
}

/// How many shells: a number, or `auto` from the fur's size on screen (bake/auto.rs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shells {
    Fixed(u32),
    Auto(AutoTarget),
}

impl Default for Shells {
    fn default() -> Self {
        Shells::Fixed(crate::format::DEFAULT_SHELLS)
    }
}

impl std::fmt::Display for Shells {
    /// As `--shells` spells it: a number, or `auto`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Shells::Fixed(n) => write!(f, "{n}"),
            Shells::Auto(_) => f.write_str("auto"),
        }
    }
}

/// `--shells auto`: the fewest shells whose on-screen gap stays under `max_gap_px`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoTarget {
    pub fur: FurOnScreen,
    /// Largest gap between shells on screen that still reads as fur.
    pub max_gap_px: f32,
}

/// How large the fur is on screen, for `--shells auto`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FurOnScreen {
    /// `--target-px`: the fur's on-screen length in pixels.
    Pixels(f32),
    /// `--view`: the camera the fur is seen from, side-on.
    View(ViewAssumption),
}

/// The camera a `--target-px` is derived from when the user gives a view instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewAssumption {
    pub distance: f32,
    pub vertical_fov_deg: f32,
    pub resolution_px: u32,
}

impl ViewAssumption {
    /// On-screen length in pixels of `length` mesh units seen side-on at this view.
    pub fn pixels(&self, length: f32) -> f32 {
        let half = (self.vertical_fov_deg.to_radians() * 0.5).tan();
        length / (2.0 * self.distance * half) * self.resolution_px as f32
    }
}

/// Where a fur mask comes from (FORMAT.md, "Masks").
#[derive(Debug, Clone, PartialEq)]
pub enum MaskSource {
    /// Luminance of a texture, sampled bilinearly at TEXCOORD_0 (wrapping, like the noise).
    Texture {
        width: u32,
        height: u32,
        values: Vec<f32>,
    },
    /// Luminance of the input's COLOR_0 (times its alpha).
    VertexColor,
}

/// Largest mask texture accepted (each side), checked before decoding.
pub const MAX_MASK_SIZE: u32 = MAX_TEXTURE_SIZE;

impl MaskSource {
    /// Read a PNG (or any format the image crate reads) as a greyscale mask.
    pub fn from_image(path: &Path) -> Result<MaskSource> {
        let (width, height, values) = read_image(path, "mask", |i| i.to_luma32f().into_raw())?;
        Ok(MaskSource::Texture {
            width,
            height,
            values,
        })
    }
}

/// `--comb`: bends the fur's direction at bake time (bake/comb.rs, FORMAT.md "Combing").
#[derive(Debug, Clone, PartialEq)]
pub struct Comb {
    pub source: CombSource,
    /// How far the fur leans towards the comb: 0 upright, 1 the most the shells allow
    /// ([`crate::format::COMB_MAX_LEAN_DEG`] from the fur direction).
    pub strength: f32,
    /// The source as the user named it (`down`, `0,-1,0.3`, `color`, an image's path): the
    /// file's record.
    pub label: String,
}

/// Default `--comb-strength`.
pub const DEFAULT_COMB_STRENGTH: f32 = 0.5;

/// Where the comb's direction comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum CombSource {
    /// One direction in the scene's space (a unit vector), as `down` or `0,-1,0.3`.
    Direction([f32; 3]),
    /// A flow map: tangent-space RG (0.5 neutral), sampled bilinearly at the mesh's UVs;
    /// R and G as two planes of `width * height` values in [0, 1].
    Texture {
        width: u32,
        height: u32,
        red: Vec<f32>,
        green: Vec<f32>,
    },
    /// A flow map in the input's COLOR_0: tangent-space RG, like the image.
    VertexColor,
    /// A morph target of the skin (its index) whose displacements point where the fur should
    /// (blend-shape styling, as ShellFurGodot's): the fur turns towards each vertex's
    /// displacement, all the way at strength 1.
    MorphTarget(usize),
}

impl CombSource {
    /// `--comb`'s SOURCE: `up`, `down`, `X,Y,Z` (scene space), `color` (COLOR_0),
    /// `morph:K` (morph target K, from 0), or an image's path.
    pub fn parse(s: &str) -> Result<CombSource> {
        let bad = |m: String| Error::Param(format!("--comb {s}: {m}"));
        if let Some(k) = s.strip_prefix("morph:") {
            return k
                .trim()
                .parse()
                .map(CombSource::MorphTarget)
                .map_err(|_| bad("morph:K names a morph target by its index K (0, 1, …)".into()));
        }
        let direction = match s {
            "up" => Some([0.0, 1.0, 0.0]),
            "down" => Some([0.0, -1.0, 0.0]),
            "color" => return Ok(CombSource::VertexColor),
            _ if s.contains(',') => {
                let v: Vec<f32> = s
                    .split(',')
                    .map(|p| p.trim().parse::<f32>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| bad("a direction is three numbers X,Y,Z".into()))?;
                match v[..] {
                    [x, y, z] => Some([x, y, z]),
                    _ => return Err(bad("a direction is three numbers X,Y,Z".into())),
                }
            }
            _ => None,
        };
        match direction {
            Some(d) => {
                let v = glam::Vec3::from(d);
                match v.try_normalize() {
                    Some(u) if v.is_finite() => Ok(CombSource::Direction(u.to_array())),
                    _ => Err(bad("the direction has no length".into())),
                }
            }
            None => CombSource::from_image(Path::new(s)),
        }
    }

    /// Read a flow map image: its red and green channels.
    pub fn from_image(path: &Path) -> Result<CombSource> {
        let (width, height, rgb) = read_image(path, "flow map", |i| i.to_rgb32f().into_raw())?;
        let (red, green) = rgb.chunks_exact(3).map(|c| (c[0], c[1])).unzip();
        Ok(CombSource::Texture {
            width,
            height,
            red,
            green,
        })
    }
}

/// An image of at most [`MAX_MASK_SIZE`] px a side, checked before decoding, as `decode` makes
/// it: masks and flow maps alike.
fn read_image(
    path: &Path,
    what: &str,
    decode: impl FnOnce(image::DynamicImage) -> Vec<f32>,
) -> Result<(u32, u32, Vec<f32>)> {
    let bad = |m: String| Error::input(path, m);
    let io = |source| Error::Io {
        path: path.into(),
        source,
    };
    let reader = image::ImageReader::open(path)
        .map_err(io)?
        .with_guessed_format()
        .map_err(io)?;
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| bad(format!("not a readable image: {e}")))?;
    if w == 0 || h == 0 || w > MAX_MASK_SIZE || h > MAX_MASK_SIZE {
        return Err(bad(format!(
            "{what} is {w}x{h}; a {what} must be 1..={MAX_MASK_SIZE} px per side"
        )));
    }
    let img = image::open(path).map_err(|e| bad(format!("not a readable image: {e}")))?;
    Ok((w, h, decode(img)))
}

/// Which primitives grow fur (`--mesh`, `--material`, `--exclude`, each by name or
/// `#INDEX`); the others are carried without fur. Empty lists: every triangle primitive.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    pub meshes: Vec<String>,
    pub materials: Vec<String>,
    pub exclude: Vec<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct BakeParams {
    pub shells: Shells,
    pub length: Length,
    pub density: f32,
    /// The shell count the look is authored at (FORMAT.md `reference_shells`).
    pub reference_shells: u32,
    pub seed: u32,
    pub noise_kind: NoiseKind,
    /// Noise texture side in px; `None`: [`default_noise_size`] of the frequency
    /// (see [`BakeParams::noise_size`]).
    pub noise_size: Option<u32>,
    /// Noise features (strands, or noise cells) across the texture: more means thinner strands.
    pub noise_frequency: f32,
    pub uv: UvMode,
    /// Runtime defaults written to extras. `density` is overwritten by [`BakeParams::density`];
    /// `gravity_force` and `movement_scale` by the fields below, or scaled from the fur length.
    pub shader: ShaderDefaults,
    /// Gravity at the tips in mesh units; `None`: 0.3 × fur length.
    pub gravity_force: Option<f32>,
    /// Movement offset per unit of velocity; `None`: 0.5 × fur length.
    pub movement_scale: Option<f32>,
    /// Where the mesh came from, recorded in extras so the viewer can re-bake. Empty: the
    /// pipeline names a file input by its path and the demo `demo:sphere`.
    pub source: String,
    /// The file the bake will be written to, when known: named in refusals (`--max-output`).
    pub output: Option<std::path::PathBuf>,
    /// Refuse a bake whose output would be larger than this many bytes.
    pub max_output_bytes: u64,
    /// Add fins along the mesh edges (FORMAT.md, "Fins").
    pub fins: bool,
    /// Add levels of detail: index lists over every 2nd, 4th, … shell (FORMAT.md).
    pub lods: bool,
    /// Fur length mask (FORMAT.md, "Masks"); zero length grows no fur.
    pub length_mask: Option<MaskSource>,
    /// Fur density mask.
    pub density_mask: Option<MaskSource>,
    /// Shorten the fur where the surface is concave so the shells do not fold (bake/concave.rs).
    pub concave_shortening: bool,
    /// Fur UVs of its own with strands this wide (prepare/fur_uv.rs); `None`: the fur uses
    /// the input's UVs (format version 1's layout).
    pub strand_width: Option<StrandWidth>,
    /// KHR_mesh_quantization: 16/8-bit positions, normals, UVs (bake/quantize.rs).
    pub quantize: bool,
    /// EXT_meshopt_compression: the fur's vertex and index data compressed, its vertices
    /// numbered base vertex by base vertex (bake/compress.rs).
    pub compress: bool,
    /// OBJ: bake only the object with this name.
    pub mesh_name: Option<String>,
    /// glTF: which primitives grow fur (`--mesh`, `--material`, `--exclude`); the others
    /// are carried without fur.
    pub selection: Selection,
    /// `--fur-colour` (linear RGB): every fur primitive takes it instead of its skin
    /// material's colour.
    pub fur_colour: Option<[f32; 3]>,
    /// Let external buffer and image URIs point outside the input's folder.
    pub allow_outside: bool,
    /// `--comb`: the fur's direction bent at bake time (bake/comb.rs).
    pub comb: Option<Comb>,
    /// `--clump`: how far strands are drawn towards their clump's centre, in [0, 1]
    /// (noise/strands.rs); `strands` noise only. 0: no clumps.
    pub clump: f32,
}

// ---- Fur UVs (prepare/fur_uv.rs) ----

/// Default strand width relative to the bounding-box diagonal (`--strand-width`).
pub const DEFAULT_STRAND_WIDTH: f32 = 0.003;
/// Strand width in mesh units: absolute, or relative to the bounding-box diagonal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StrandWidth {
    Absolute(f32),
    Relative(f32),
}

impl Default for StrandWidth {
    fn default() -> Self {
        StrandWidth::Relative(DEFAULT_STRAND_WIDTH)
    }
}

impl StrandWidth {
    /// Mesh units per strand for a mesh with this bounding-box diagonal.
    pub fn resolve(self, diagonal: f32) -> f32 {
        match self {
            StrandWidth::Absolute(w) => w,
            StrandWidth::Relative(r) => r * diagonal,
        }
    }
}

/// Default `--max-output`: 2 GiB, well inside GLB's 4 GiB limit.
pub const DEFAULT_MAX_OUTPUT_BYTES: u64 = 2 << 30;

impl Default for BakeParams {
    fn default() -> Self {
        BakeParams {
            shells: Shells::default(),
            length: Length::default(),
            density: 1.0,
            reference_shells: crate::format::DEFAULT_REFERENCE_SHELLS,
            seed: 1,
            noise_kind: NoiseKind::Classic,
            noise_size: None,
            noise_frequency: crate::format::DEFAULT_NOISE_FREQUENCY,
            uv: UvMode::Input,
            shader: ShaderDefaults::default(),
            gravity_force: None,
            movement_scale: None,
            source: String::new(),
            output: None,
            max_output_bytes: DEFAULT_MAX_OUTPUT_BYTES,
            fins: false,
            lods: false,
            length_mask: None,
            density_mask: None,
            concave_shortening: true,
            strand_width: Some(StrandWidth::default()),
            quantize: false,
            compress: false,
            mesh_name: None,
            selection: Default::default(),
            fur_colour: None,
            allow_outside: false,
            comb: None,
            clump: 0.0,
        }
    }
}

impl BakeParams {
    /// Check every parameter that can be checked without the mesh: run before any expensive
    /// work (the load, the preparation), so a typo costs nothing.
    pub fn check(&self) -> Result<()> {
        let param = |m: String| Err(Error::Param(m));
        match self.shells {
            Shells::Fixed(n) => check_shells(n)?,
            Shells::Auto(a) => {
                if !(a.max_gap_px.is_finite() && a.max_gap_px > 0.0) {
                    return param(format!(
                        "--max-gap-px must be positive, got {}",
                        a.max_gap_px
                    ));
                }
                match a.fur {
                    FurOnScreen::Pixels(px) if !(px.is_finite() && px > 0.0) => {
                        return param(format!("--target-px must be positive, got {px}"));
                    }
                    FurOnScreen::View(v)
                        if !(v.distance.is_finite()
                            && v.distance > 0.0
                            && v.vertical_fov_deg > 0.0
                            && v.vertical_fov_deg < 180.0
                            && v.resolution_px >= 1) =>
                    {
                        return param(format!(
                            "--view needs a positive distance, a field of view in (0, 180) and a height of at least 1 px, got {v:?}"
                        ));
                    }
                    _ => {}
                }
            }
        }
        if !(1..=MAX_SHELLS).contains(&self.reference_shells) {
            return param(format!(
                "--reference-shells must be in 1..={MAX_SHELLS}, got {}",
                self.reference_shells
            ));
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return param(format!("--density must be positive, got {}", self.density));
        }
        let length_ok = |l: f32| l.is_finite() && l > 0.0;
        match self.length {
            Length::Absolute(l) if !length_ok(l) => {
                return param(format!(
                    "fur length must be positive and finite, got {l} (--length)"
                ));
            }
            Length::Relative(r) if !length_ok(r) => {
                return param(format!(
                    "fur length must be positive and finite, got {r} (--length-rel)"
                ));
            }
            _ => {}
        }
        match self.strand_width {
            Some(StrandWidth::Absolute(w)) if !length_ok(w) => {
                return param(format!(
                    "strand width must be positive and finite, got {w} (--strand-width)"
                ));
            }
            Some(StrandWidth::Relative(r)) if !length_ok(r) => {
                return param(format!(
                    "strand width must be positive and finite, got {r} (--strand-width-rel)"
                ));
            }
            _ => {}
        }
        if let Some(c) = self.fur_colour {
            if !c.iter().all(|v| (0.0..=1.0).contains(v)) {
                return param(format!(
                    "--fur-colour must be three values in [0, 1], got {c:?}"
                ));
            }
        }
        if let Some(c) = &self.comb {
            if !(0.0..=1.0).contains(&c.strength) {
                return param(format!(
                    "--comb-strength must be in [0, 1], got {}",
                    c.strength
                ));
            }
        }
        check_clump(self.noise_kind, self.clump)?;
        check_noise(self.noise_size(), self.noise_frequency)
    }

    /// The noise texture side: `--noise-size`, or the default that follows from the frequency.
    pub fn noise_size(&self) -> u32 {
        self.noise_size
            .unwrap_or_else(|| default_noise_size(self.noise_frequency))
    }
}

/// `n` shells are in 1..=[`MAX_SHELLS`].
pub fn check_shells(n: u32) -> Result<()> {
    if !(1..=MAX_SHELLS).contains(&n) {
        return Err(Error::Param(format!(
            "--shells must be in 1..={MAX_SHELLS}, got {n}"
        )));
    }
    Ok(())
}

/// `--clump AMOUNT` is in [0, 1], and only with the noise that has strands to clump.
pub fn check_clump(kind: NoiseKind, amount: f32) -> Result<()> {
    if !(0.0..=1.0).contains(&amount) {
        return Err(Error::Param(format!(
            "--clump must be in [0, 1], got {amount}"
        )));
    }
    if amount > 0.0 && kind != NoiseKind::Strands {
        return Err(Error::Param(format!(
            "--clump draws strands together and `{}` noise has none: it needs the strands noise",
            kind.name()
        )));
    }
    Ok(())
}

/// A noise texture of `size` px with `frequency` features across is one the generator makes.
pub fn check_noise(size: u32, frequency: f32) -> Result<()> {
    if !(NOISE_MIN_SIZE..=NOISE_MAX_SIZE).contains(&size) {
        return Err(Error::Param(format!(
            "noise size {size} is outside {NOISE_MIN_SIZE}..={NOISE_MAX_SIZE} px"
        )));
    }
    if !(frequency.is_finite() && frequency >= 1.0 && frequency <= size as f32) {
        return Err(Error::Param(format!(
            "noise frequency {frequency} must be between 1 and the texture size ({size} px; --noise-size sets it)"
        )));
    }
    Ok(())
}

/// The texture side when `--noise-size` is not given: the smallest power of two that gives
/// each of the `frequency` features across the texture [`crate::format::NOISE_TEXELS_PER_STRAND`] texels, in
/// [`NOISE_MIN_SIZE`]..=[`crate::format::NOISE_DEFAULT_MAX_SIZE`]. The fur UVs make one texture repeat
/// `strand width × frequency` wide whatever the size, so the size sets only how finely each
/// strand is drawn: the strands keep their width on screen.
pub fn default_noise_size(frequency: f32) -> u32 {
    let texels = (frequency.max(1.0) * crate::format::NOISE_TEXELS_PER_STRAND as f32).ceil();
    let texels = if texels.is_finite() && texels < u32::MAX as f32 {
        texels as u32
    } else {
        u32::MAX
    };
    texels
        .checked_next_power_of_two()
        .unwrap_or(u32::MAX)
        .clamp(NOISE_MIN_SIZE, crate::format::NOISE_DEFAULT_MAX_SIZE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_value_is_named() {
        assert!(BakeParams::default().check().is_ok());
        let bad = |p: BakeParams, needle: &str| {
            let e = p.check().unwrap_err().to_string();
            assert!(e.contains(needle), "{e:?} does not name {needle}");
        };
        for n in [0, MAX_SHELLS + 1] {
            bad(
                BakeParams {
                    shells: Shells::Fixed(n),
                    ..BakeParams::default()
                },
                "--shells",
            );
        }
        bad(
            BakeParams {
                density: f32::NAN,
                ..BakeParams::default()
            },
            "--density",
        );
        bad(
            BakeParams {
                length: Length::Absolute(-1.0),
                ..BakeParams::default()
            },
            "--length",
        );
        bad(
            BakeParams {
                noise_size: Some(32),
                ..BakeParams::default()
            },
            "noise size",
        );
        bad(
            BakeParams {
                shells: Shells::Auto(AutoTarget {
                    fur: FurOnScreen::Pixels(0.0),
                    max_gap_px: 1.0,
                }),
                ..BakeParams::default()
            },
            "--target-px",
        );
    }

    #[test]
    fn view_assumption_projects_lengths() {
        // 90° fov at distance 1 spans 2 units over the resolution.
        let v = ViewAssumption {
            distance: 1.0,
            vertical_fov_deg: 90.0,
            resolution_px: 1000,
        };
        assert!((v.pixels(0.1) - 50.0).abs() < 1e-3);
    }
}
