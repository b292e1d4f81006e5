//! The furbake format (FORMAT.md) in code: the one place its names, types, records and limits
//! are written. The writer, `inspect`, the viewer and the study read them from here; nothing
//! else types `"_LAYER"` or `0.02`. This module imports nothing from the rest of the crate.
//! The ports that cannot read Rust (three.js, Blender) read its names from modules [`ports`]
//! generates (`tests/one_format_mirror.rs` checks that no crate or port types them again).
//!
//! Sections follow FORMAT.md: [meshes and primitives](PrimitiveIndices), [fins](FinInfo),
//! [levels of detail](LodLevel), [vertex attributes](Attribute), [materials](SKIN_MATERIAL),
//! [the noise texture](NoiseKind), [extras](FurExtras) and [shader defaults](ShaderDefaults).

use serde::{Deserialize, Serialize};

pub mod ports;

/// `extras.furbake.format_version` of files this build writes and reads. Version 3 stores the
/// layer once, in `TEXCOORD_1.x`: `_FUR` is the direction alone (version 2's `_FUR.w` was a
/// second copy of the layer). Readers take the layer from `TEXCOORD_1.x` in both.
pub const FORMAT_VERSION: u32 = 3;
/// The version whose `_FUR` is `VEC4` (xyz direction, w a copy of the layer); readers accept it.
pub const FUR_VEC4_FORMAT_VERSION: u32 = 2;
/// The oldest `format_version` readers accept.
pub const OLDEST_FORMAT_VERSION: u32 = 1;
/// The key under `extras` that holds a [`FurExtras`].
pub const EXTRAS_KEY: &str = "furbake";

// ---- Meshes and primitives ----

/// Most fur shells above the skin.
pub const MAX_SHELLS: u32 = 256;
/// The shell count a bake takes unless told (`--shells`).
pub const DEFAULT_SHELLS: u32 = 32;
/// Default `extras.furbake.reference_shells`: the shell count the fur's look is authored at
/// (each shell's opacity is its slab's of that look, technique::slab_alpha).
pub const DEFAULT_REFERENCE_SHELLS: u32 = 32;
/// Largest vertex count with `UNSIGNED_SHORT` indices (65535 itself, the strip restart value,
/// is never used as an index).
pub const MAX_U16_INDEXED_VERTICES: usize = 65535;
/// Largest vertex count at all: every index must fit `UNSIGNED_INT`.
pub const MAX_VERTICES: usize = u32::MAX as usize;
/// Largest GLB: its header stores the total length as `u32`.
pub const GLB_MAX_BYTES: u64 = u32::MAX as u64;
/// Largest carried base colour texture (and mask image), each side.
pub const MAX_TEXTURE_SIZE: u32 = 8192;
/// The extension a `--quantize` file lists in `extensionsUsed` and `extensionsRequired`.
pub const KHR_MESH_QUANTIZATION: &str = "KHR_mesh_quantization";
/// `--compress`: the fur primitives' vertex and index data as meshopt-compressed buffer views
/// (listed in `extensionsUsed` and `extensionsRequired`; bake/compress.rs).
pub const EXT_MESHOPT_COMPRESSION: &str = "EXT_meshopt_compression";
/// Draco-compressed primitives: read (decoded for the bake), carried as they came.
pub const KHR_DRACO_MESH_COMPRESSION: &str = "KHR_draco_mesh_compression";
/// WebP and KTX2 (Basis Universal) images: carried; WebP is sampled for the fur's colour.
pub const EXT_TEXTURE_WEBP: &str = "EXT_texture_webp";
pub const KHR_TEXTURE_BASISU: &str = "KHR_texture_basisu";
/// A node extension that draws its mesh once per instance (carried as the input had it; the
/// fur primitive, in the same mesh, is instanced with its skin).
pub const EXT_MESH_GPU_INSTANCING: &str = "EXT_mesh_gpu_instancing";
/// Its per-instance attributes, each optional: translation (VEC3), rotation (VEC4 unit
/// quaternion, float or normalised integers), scale (VEC3).
pub const INSTANCE_TRANSLATION: &str = "TRANSLATION";
pub const INSTANCE_ROTATION: &str = "ROTATION";
pub const INSTANCE_SCALE: &str = "SCALE";

/// Version 1: which of the mesh's two primitives draws the skin and which the fur.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrimitiveIndices {
    pub skin: u32,
    pub fur: u32,
}

impl Default for PrimitiveIndices {
    fn default() -> Self {
        PrimitiveIndices { skin: 0, fur: 1 }
    }
}

/// Version 2: one entry of a mesh's `extras.furbake.primitives`, a skin primitive and the fur
/// primitive that grows on it (both indices into the mesh's `primitives`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FurPrimitive {
    pub skin: u32,
    pub fur: u32,
    /// The skin's material (glTF index); absent when the skin has none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<u32>,
    /// Vertices of one shell of the fur primitive.
    pub base_vertex_count: u32,
    /// Every vertex of the fur primitive: `shells * base_vertex_count` plus 4 per fin.
    pub vertex_count: u32,
    /// How its shell vertices are numbered; absent: shell after shell.
    #[serde(default, skip_serializing_if = "VertexOrder::is_by_shell")]
    pub vertex_order: VertexOrder,
    /// The fur length in this mesh's units (the file's `length` is in scene units).
    pub length: f32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fins: Option<FinInfo>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lods: Vec<LodLevel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fur_base_triangles: Option<u32>,
}

/// How a fur primitive numbers its shell vertices (FORMAT.md "Layout"); the fins follow the
/// shells in both. The triangles are listed shell by shell, innermost first, in both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VertexOrder {
    /// Shell `k`'s copy of base vertex `v` at `(k - 1) * V + v`: shell after shell.
    #[default]
    ByShell,
    /// At `v * N + (k - 1)`: each base vertex's `N` shells side by side, so consecutive
    /// vertices differ by one extrusion step (`--compress`: meshopt's vertex codec stores the
    /// differences between consecutive vertices).
    ByVertex,
}

impl VertexOrder {
    pub fn is_by_shell(&self) -> bool {
        *self == VertexOrder::ByShell
    }
    /// Where shell `k` (1-based) of base vertex `v` lies, of `base` vertices and `shells`.
    pub fn vertex(self, v: usize, k: usize, base: usize, shells: usize) -> usize {
        match self {
            VertexOrder::ByShell => (k - 1) * base + v,
            VertexOrder::ByVertex => v * shells + (k - 1),
        }
    }
    /// The number in this order of vertex `i` of a by-shell numbering (a fin vertex, at or past
    /// `base * shells`, keeps its number).
    pub fn from_by_shell(self, i: usize, base: usize, shells: usize) -> usize {
        if i >= base * shells || base == 0 {
            return i;
        }
        self.vertex(i % base, i / base + 1, base, shells)
    }
    /// The by-shell number of vertex `i` of this order (the inverse of [`Self::from_by_shell`]).
    pub fn to_by_shell(self, i: usize, base: usize, shells: usize) -> usize {
        if i >= base * shells || shells == 0 {
            return i;
        }
        match self {
            VertexOrder::ByShell => i,
            VertexOrder::ByVertex => (i % shells) * base + i / shells,
        }
    }
}

/// `extras.furbake.primitives`: version 1's pair, or version 2's list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Primitives {
    Pair(PrimitiveIndices),
    List(Vec<FurPrimitive>),
}

impl Default for Primitives {
    fn default() -> Self {
        Primitives::List(Vec::new())
    }
}

// ---- Fins ----

/// Vertices per fin: root a, root b, tip b, tip a.
pub const FIN_VERTICES: usize = 4;
/// Indices per fin: two triangles, both windings.
pub const FIN_INDICES: usize = 12;

/// `extras.furbake.fins`: where the fins are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FinInfo {
    pub edges: u32,
    pub first_vertex: u32,
    /// First fin index in the fur primitive's index accessor.
    pub first_index: u32,
}

// ---- Levels of detail ----

/// One entry of `extras.furbake.lods`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LodLevel {
    pub level: u32,
    pub shells: u32,
    /// Index accessor (glTF accessor index) that draws this level.
    pub accessor: u32,
    pub density: f32,
}

/// The shells (1-based) that level `k` of `n` shells draws: every `2^k`-th.
pub fn lod_level_shells(n: usize, k: u32) -> Vec<usize> {
    let stride = 1usize << k;
    (1..=n).filter(|s| s % stride == 0).collect()
}

/// How many levels (0 included) `n` shells get: deeper levels while they keep at least 4.
pub fn lod_level_count(n: usize) -> u32 {
    let mut k = 0;
    while n >> (k + 1) >= 4 {
        k += 1;
    }
    k + 1
}

// ---- Vertex attributes ----

/// Component types, as glTF names them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    F32,
    U16,
    U32,
    I8,
    U8,
    I16,
}

impl Component {
    pub fn size(self) -> usize {
        match self {
            Component::F32 | Component::U32 => 4,
            Component::U16 | Component::I16 => 2,
            Component::I8 | Component::U8 => 1,
        }
    }
    /// glTF's name: `FLOAT`, `UNSIGNED_SHORT`, …
    pub fn gltf_name(self) -> &'static str {
        match self {
            Component::F32 => "FLOAT",
            Component::U16 => "UNSIGNED_SHORT",
            Component::U32 => "UNSIGNED_INT",
            Component::I8 => "BYTE",
            Component::U8 => "UNSIGNED_BYTE",
            Component::I16 => "SHORT",
        }
    }
}

/// How an attribute is stored: component type and count, normalisation, and the element
/// stride (elements stay 4-byte aligned, as glTF requires of vertex attributes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Format {
    pub component: Component,
    pub count: usize,
    pub normalized: bool,
    pub stride: usize,
}

impl Format {
    pub fn new(component: Component, count: usize, normalized: bool) -> Format {
        let stride = (component.size() * count).div_ceil(4) * 4;
        Format {
            component,
            count,
            normalized,
            stride,
        }
    }
    /// Whether elements are padded (then the buffer view needs a byteStride).
    pub fn padded(&self) -> bool {
        self.stride != self.component.size() * self.count
    }
}

/// One vertex attribute of a fur primitive (format version 3). The table of FORMAT.md, "Fur
/// vertex attributes", is [`Attribute::ALL`] with [`Attribute::name`], [`Attribute::storage`] and
/// [`Attribute::meaning`]. Version 1's custom attributes, which readers still accept, are in
/// [`v1`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Attribute {
    Position,
    Normal,
    /// The fur UV (noise coordinates).
    Texcoord0,
    /// (layer, element kind): the layer's one copy, where every reader finds it.
    Texcoord1,
    /// (length factor, density factor): masks times the concave shortening.
    FurFactors,
    Color0,
    /// The one custom attribute: the unit fur direction.
    Fur,
    Joints0,
    Weights0,
    /// The skin's UV for its base colour texture.
    ColourUv,
    /// The skin's vertex colour (its `COLOR_0`) at the base vertex.
    SkinColour,
}

impl Attribute {
    /// Every attribute, in buffer order.
    pub const ALL: [Attribute; 11] = [
        Attribute::Position,
        Attribute::Normal,
        Attribute::Texcoord0,
        Attribute::Texcoord1,
        Attribute::FurFactors,
        Attribute::Color0,
        Attribute::Fur,
        Attribute::Joints0,
        Attribute::Weights0,
        Attribute::ColourUv,
        Attribute::SkinColour,
    ];
    /// The attributes every fur primitive has: the first seven.
    pub const REQUIRED: &'static [Attribute] = Attribute::ALL.split_at(7).0;

    /// The glTF attribute name.
    pub const fn name(self) -> &'static str {
        match self {
            Attribute::Position => "POSITION",
            Attribute::Normal => "NORMAL",
            Attribute::Texcoord0 => "TEXCOORD_0",
            Attribute::Texcoord1 => "TEXCOORD_1",
            Attribute::FurFactors => "TEXCOORD_2",
            Attribute::ColourUv => "TEXCOORD_3",
            Attribute::Fur => "_FUR",
            Attribute::Color0 => "COLOR_0",
            Attribute::SkinColour => "COLOR_1",
            Attribute::Joints0 => "JOINTS_0",
            Attribute::Weights0 => "WEIGHTS_0",
        }
    }
    pub fn from_name(name: &str) -> Option<Attribute> {
        Attribute::ALL.into_iter().find(|a| a.name() == name)
    }
    /// The glTF semantic (custom attributes keep their `_` in the file).
    pub fn semantic(self) -> gltf_json::mesh::Semantic {
        use gltf_json::mesh::Semantic;
        match self {
            Attribute::Position => Semantic::Positions,
            Attribute::Normal => Semantic::Normals,
            Attribute::Texcoord0 => Semantic::TexCoords(0),
            Attribute::Texcoord1 => Semantic::TexCoords(1),
            Attribute::FurFactors => Semantic::TexCoords(2),
            Attribute::ColourUv => Semantic::TexCoords(3),
            Attribute::Color0 => Semantic::Colors(0),
            Attribute::SkinColour => Semantic::Colors(1),
            Attribute::Joints0 => Semantic::Joints(0),
            Attribute::Weights0 => Semantic::Weights(0),
            Attribute::Fur => Semantic::Extras(self.name().trim_start_matches('_').to_string()),
        }
    }
    /// Whether the name is an application-specific (`_`-prefixed) attribute.
    pub fn is_custom(self) -> bool {
        self.name().starts_with('_')
    }
    /// (component type, component count, normalized) in a float (unquantised) file.
    pub fn storage(self) -> (Component, usize, bool) {
        match self {
            Attribute::Position | Attribute::Normal => (Component::F32, 3, false),
            Attribute::Texcoord0
            | Attribute::Texcoord1
            | Attribute::FurFactors
            | Attribute::ColourUv => (Component::F32, 2, false),
            Attribute::Fur => (Component::F32, 3, false),
            Attribute::Color0 | Attribute::SkinColour => (Component::U16, 4, true),
            Attribute::Joints0 => (Component::U16, 4, false),
            Attribute::Weights0 => (Component::F32, 4, false),
        }
    }
    pub fn element_size(self) -> usize {
        let (c, n, _) = self.storage();
        c.size() * n
    }
    /// The bake's own (float) format; `--quantize` replaces it (bake/quantize.rs).
    pub fn format(self) -> Format {
        let (c, n, normalized) = self.storage();
        Format::new(c, n, normalized)
    }
    /// FORMAT.md's "type" column, e.g. `VEC3 FLOAT`.
    pub fn type_name(self) -> String {
        let (c, n, normalized) = self.storage();
        let dims = match n {
            1 => "SCALAR",
            2 => "VEC2",
            3 => "VEC3",
            _ => "VEC4",
        };
        let norm = if normalized { " normalized" } else { "" };
        format!("{dims} {}{norm}", c.gltf_name())
    }
    /// FORMAT.md's "meaning" column, in short.
    pub fn meaning(self) -> &'static str {
        match self {
            Attribute::Position => {
                "extruded position: base + direction * length * layer * length factor"
            }
            Attribute::Normal => "the skin's shading normal (computed when the input has none)",
            Attribute::Texcoord0 => {
                "fur UVs: generated, one strand width everywhere (--strand-width)"
            }
            Attribute::Texcoord1 => "x = layer k / N (1 = tips); y = 0 shell vertex, 1 fin vertex",
            Attribute::FurFactors => "(length factor, density factor): masks × concave shortening",
            Attribute::ColourUv => "the skin's UV for its base colour texture",
            Attribute::Fur => "unit fur direction (welded), the same on every shell",
            Attribute::Color0 => "stock viewers: fur colour × root shadow in RGB, the fade in A",
            Attribute::SkinColour => "the skin's COLOR_0 at the base vertex, when it has one",
            Attribute::Joints0 => "the skin's joints, on every shell vertex",
            Attribute::Weights0 => "the skin's weights, on every shell vertex",
        }
    }
}

/// Format version 1 (read, never written): its custom attributes and primitive pair.
pub mod v1 {
    /// The layer, `SCALAR FLOAT`.
    pub const LAYER: &str = "_LAYER";
    /// The unit fur direction, `VEC3 FLOAT`.
    pub const FUR_DIRECTION: &str = "_FUR_DIRECTION";
    /// (length factor, density factor), `VEC2 FLOAT`, with masks.
    pub const FUR_MASK: &str = "_FUR_MASK";
    /// The skin's UV for the carried base colour texture, when the fur has UVs of its own.
    pub const SKIN_UV: &str = "TEXCOORD_2";
}

// ---- Materials ----

/// The skin's material (OPAQUE).
pub const SKIN_MATERIAL: &str = "furbake_skin";
/// The fur's material (MASK, [`ALPHA_CUTOFF`]).
pub const FUR_MATERIAL: &str = "furbake_fur";
/// The fur material's alpha cutoff (the stock-viewer fallback).
pub const ALPHA_CUTOFF: f32 = 0.02;
/// The technique alpha at which a stock viewer's mask cuts `classic` noise.
pub const STOCK_ALPHA_THRESHOLD: f32 = 0.25;
/// Names of the noise texture and the carried base colour texture.
pub const NOISE_TEXTURE: &str = "fur_noise";
pub const BASE_COLOUR_TEXTURE: &str = "base_colour";

// ---- The noise texture ----

/// Smallest and largest noise texture side.
pub const NOISE_MIN_SIZE: u32 = 64;
pub const NOISE_MAX_SIZE: u32 = 4096;
/// Texels across one noise feature (a strand's cell) that the default size gives at least:
/// fewer lose the strands' tapering tips under bilinear sampling (FORMAT.md, "The noise
/// texture"). `--noise-size` overrides the default.
pub const NOISE_TEXELS_PER_STRAND: u32 = 4;
/// The largest side the default size picks (`--noise-size` may go up to [`NOISE_MAX_SIZE`]).
pub const NOISE_DEFAULT_MAX_SIZE: u32 = 1024;
/// Default noise features (strands) across the texture (`--noise-frequency`).
pub const DEFAULT_NOISE_FREQUENCY: f32 = 128.0;

/// The noise kinds: `extras.furbake.noise_kind` holds [`NoiseKind::name`] (the enum is the
/// technique crate's, which shades each kind).
pub use furbake_technique::NoiseKind;

// ---- Extras ----

/// Every runtime parameter of the technique, under its uniform name (FORMAT.md,
/// `shader_defaults`): the technique crate's struct, whose names, types and defaults are its
/// one table (`furbake_technique::params::PARAMS`). Read and written through that table
/// ([`shader_defaults_serde`]).
pub use furbake_technique::ShaderDefaults;

/// `shader_defaults` as JSON through the technique's table: one key per row, in the table's
/// order (an optional row's only where it is not its default); on reading, every key is required but an optional row's (`Param::optional`: a file
/// baked before the row reads as its default, FORMAT.md "Reading files without the newer
/// parameters"), and unknown keys are ignored.
pub mod shader_defaults_serde {
    use furbake_technique::params::{ParamValue, PARAMS};
    use serde::de::Error as _;
    use serde::ser::SerializeMap;
    use serde::{Deserialize, Deserializer, Serializer};

    use super::ShaderDefaults;

    /// Every required row; an optional row (one added without a version change) only where it
    /// differs from its default, so a bake that sets none writes what it wrote before the row.
    pub fn serialize<S: Serializer>(d: &ShaderDefaults, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(None)?;
        for p in &PARAMS {
            let value = d.get(p.name).expect("every row names a field");
            if p.optional && value == p.default {
                continue;
            }
            match value {
                ParamValue::Scalar(x) => map.serialize_entry(p.name, &x)?,
                ParamValue::Vec3(v) => map.serialize_entry(p.name, &v)?,
            }
        }
        map.end()
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(de: D) -> Result<ShaderDefaults, D::Error> {
        let map = serde_json::Map::<String, serde_json::Value>::deserialize(de)?;
        let mut d = ShaderDefaults::default();
        for p in &PARAMS {
            let Some(v) = map.get(p.name) else {
                if p.optional {
                    continue;
                }
                return Err(D::Error::missing_field(p.name));
            };
            let value =
                if p.ty.is_vec3() {
                    ParamValue::Vec3(<[f32; 3]>::deserialize(v).map_err(|e| {
                        D::Error::custom(format!("shader_defaults.{}: {e}", p.name))
                    })?)
                } else {
                    ParamValue::Scalar(f32::deserialize(v).map_err(|e| {
                        D::Error::custom(format!("shader_defaults.{}: {e}", p.name))
                    })?)
                };
            d.set(p.name, value).map_err(D::Error::custom)?;
        }
        Ok(d)
    }
}

/// The `extras.furbake` object of a baked mesh and its fur material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FurExtras {
    pub format_version: u32,
    /// Version 1: the pair; version 2: this mesh's fur primitives (empty on a material).
    #[serde(default)]
    pub primitives: Primitives,
    pub shells: u32,
    /// The shell count the look is authored at: each shell's opacity is its slab's,
    /// `1 - (1 - alpha)^(reference_shells / shells)` (FORMAT.md "Extras"). Files from
    /// before it read as [`DEFAULT_REFERENCE_SHELLS`].
    #[serde(default = "default_reference_shells")]
    pub reference_shells: u32,
    pub length: f32,
    pub shell_spacing: f32,
    /// A [`NoiseKind::name`].
    pub noise_kind: String,
    pub noise_size: u32,
    pub noise_frequency: f32,
    pub noise_density: f32,
    pub seed: u32,
    /// Version 1: the mesh's base and total vertex counts. Version 2 files give the totals
    /// over their fur primitives; `inspect::read_baked`'s merged view gives its own (see
    /// there).
    #[serde(default)]
    pub base_vertex_count: u32,
    #[serde(default)]
    pub vertex_count: u32,
    pub source: String,
    #[serde(with = "shader_defaults_serde")]
    pub shader_defaults: ShaderDefaults,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fins: Option<FinInfo>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lods: Vec<LodLevel>,
    /// With masks: how many base triangles grow fur (each shell repeats only those).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fur_base_triangles: Option<u32>,
    /// With fur UVs of its own (`TEXCOORD_0`): the strand width in mesh units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strand_width: Option<f32>,
    /// `--fur-colour` was given: the fur is `shader_defaults.base_colour`, not its skin
    /// material's colour.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub fur_colour_override: bool,
    /// `--comb`: the fur's direction was bent at bake time ("Combing" below).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comb: Option<CombRecord>,
    /// `--clump`: the strands noise was drawn into clumps by this amount, in (0, 1] ("Extras"
    /// below). Written only when non-zero: an unclumped file is as it was before the field.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub clump: f32,
}

pub(crate) fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

impl FurExtras {
    /// The noise kind, when the name is one this build knows.
    pub fn noise(&self) -> Option<NoiseKind> {
        NoiseKind::from_name(&self.noise_kind)
    }
    /// The JSON written as mesh and material `extras`: `{"furbake": {...}}`.
    pub fn to_extras_json(&self) -> String {
        serde_json::to_string(&ExtrasRoot {
            furbake: self.clone(),
        })
        .expect("extras serialise")
    }
    /// Parse an `extras` object; `Ok(None)` when it has no `furbake` key.
    pub fn from_extras_json(json: &str) -> Result<Option<FurExtras>, String> {
        let value: serde_json::Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
        match value.get(EXTRAS_KEY) {
            None => Ok(None),
            Some(v) => FurExtras::deserialize(v)
                .map(Some)
                .map_err(|e| format!("extras.{EXTRAS_KEY}: {e}")),
        }
    }
}

fn default_reference_shells() -> u32 {
    DEFAULT_REFERENCE_SHELLS
}

/// Wrapper so the JSON reads `{"furbake": {...}}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExtrasRoot {
    pub furbake: FurExtras,
}

/// How `--quantize` stored a fur primitive (KHR_mesh_quantization). Version 2 keeps POSITION
/// FLOAT (the fur shares its node with the skin), so `positions` is false in files it writes.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantization {
    pub positions: bool,
}

// ---- Combing ----

/// The most a comb leans the fur away from its upright direction, at `--comb-strength 1`:
/// fur lying flat (90°) would put every shell on the skin, and the shells of neighbouring
/// vertices would cross at once; 75° keeps each strand at least 15° above the surface.
pub const COMB_MAX_LEAN_DEG: f32 = 75.0;
/// The least angle between a combed direction and any triangle around its vertex: the lean
/// stops there, so a shell never goes under the skin, even at a sharp edge.
pub const COMB_MIN_ELEVATION_DEG: f32 = 10.0;
/// A flow map channel this close to 0.5 (one 8-bit step) is neutral: 127 and 128 both read as
/// "no comb", as painters write it.
pub const COMB_NEUTRAL_BAND: f32 = 1.0 / 255.0;

/// The comb a file was baked with (`extras.furbake.comb`): its source as named on the command
/// line (`down`, `0,-1,0.3`, `color`, an image's path) and its strength. `_FUR` holds the combed
/// direction, the same on every shell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CombRecord {
    pub source: String,
    pub strength: f32,
}

/// A GLB (glTF 2.0, 4.4) of a JSON chunk and a binary chunk, each padded to 4 bytes: for the
/// test scenes, benches and fuzz targets that build files in memory.
pub fn glb_container(json: &[u8], mut bin: Vec<u8>) -> Vec<u8> {
    let mut json = json.to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attribute_names_round_trip_and_custom_ones_start_with_underscore() {
        for a in Attribute::ALL {
            assert_eq!(Attribute::from_name(a.name()), Some(a));
        }
        let custom: Vec<_> = Attribute::ALL
            .into_iter()
            .filter(|a| a.is_custom())
            .collect();
        assert_eq!(custom, [Attribute::Fur]);
        assert_eq!(Attribute::from_name("_layer"), None);
        // The semantic prints as the name in the file.
        for a in Attribute::ALL {
            assert_eq!(a.semantic().to_string(), a.name());
        }
    }

    /// FORMAT.md, the contract this module mirrors.
    fn format_md() -> String {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../FORMAT.md");
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    #[test]
    fn shader_defaults_rows_match_the_technique_table() {
        use furbake_technique::params::{ParamValue, PARAMS};
        let format_md = format_md();
        for p in &PARAMS {
            let default = match (p.per_length, p.default) {
                (Some(k), _) => format!("`{k:?} * length`"),
                // The file records the bake's `--density` (the noise's density).
                _ if p.name == "density" => "`--density`".to_string(),
                (None, ParamValue::Scalar(x)) => format!("`{x:?}`"),
                (None, ParamValue::Vec3([x, y, z])) => format!("`[{x}, {y}, {z}]`"),
            };
            let row = format!(
                "| `{}` | {} | {} | {default} |",
                p.name,
                p.ty.format_name(),
                p.meaning
            );
            assert!(format_md.contains(&row), "FORMAT.md lacks the row {row}");
        }
    }

    #[test]
    fn shader_defaults_are_written_in_the_table_order_and_read_back() {
        use furbake_technique::params::PARAMS;
        // Every row set away from its default, so the optional ones are written too.
        let d = ShaderDefaults {
            gravity_force: 0.25,
            base_colour: [0.1, 0.2, 0.3],
            wind_direction: [0.0, 0.0, 1.0],
            wind_strength: 0.5,
            wind_gust_hz: 2.0,
            wind_turbulence_scale: 0.25,
            growth: 0.5,
            ..ShaderDefaults::default()
        };
        let mut buf = Vec::new();
        shader_defaults_serde::serialize(&d, &mut serde_json::Serializer::new(&mut buf)).unwrap();
        let json = String::from_utf8(buf).unwrap();
        let keys: Vec<_> = PARAMS.iter().map(|p| format!("\"{}\":", p.name)).collect();
        let mut at = 0;
        for k in &keys {
            at += json[at..]
                .find(k.as_str())
                .unwrap_or_else(|| panic!("{k} in order: {json}"));
        }
        assert!(json.contains("\"base_colour\":[0.1,0.2,0.3]"), "{json}");
        let mut de = serde_json::Deserializer::from_str(&json);
        assert_eq!(shader_defaults_serde::deserialize(&mut de).unwrap(), d);
        // A missing key is an error naming it, as the derived reader's was.
        let short = json.replace("\"roughness\":0.6", "\"other\":1");
        let mut de = serde_json::Deserializer::from_str(&short);
        let e = shader_defaults_serde::deserialize(&mut de).unwrap_err();
        assert!(e.to_string().contains("roughness"), "{e}");
    }

    #[test]
    fn files_without_the_newer_parameters_read_them_as_the_defaults() {
        use furbake_technique::params::PARAMS;
        // What a file baked before the wind and growth rows holds: the required keys only.
        let d = ShaderDefaults {
            gravity_force: 0.25,
            ..ShaderDefaults::default()
        };
        let map: serde_json::Map<String, serde_json::Value> = PARAMS
            .iter()
            .filter(|p| !p.optional)
            .map(|p| {
                let v = match d.get(p.name).unwrap() {
                    furbake_technique::params::ParamValue::Scalar(x) => serde_json::json!(x),
                    furbake_technique::params::ParamValue::Vec3(v) => serde_json::json!(v),
                };
                (p.name.to_string(), v)
            })
            .collect();
        assert!(map.len() < PARAMS.len(), "some rows are optional");
        let old = serde_json::Value::Object(map);
        let read = shader_defaults_serde::deserialize(old).unwrap();
        assert_eq!(read, d, "the optional rows read as the table's defaults");
        assert_eq!(
            (read.wind_strength, read.growth),
            (0.0, 1.0),
            "still, full length"
        );
    }

    /// A bake that sets none of the optional rows writes none (its file is what it was before
    /// the rows existed); one it sets is written and read back.
    #[test]
    fn optional_rows_are_written_only_when_set() {
        use furbake_technique::params::PARAMS;
        let json = |d: &ShaderDefaults| {
            let mut out = Vec::new();
            shader_defaults_serde::serialize(d, &mut serde_json::Serializer::new(&mut out))
                .unwrap();
            serde_json::from_slice::<serde_json::Map<String, serde_json::Value>>(&out).unwrap()
        };
        let plain = json(&ShaderDefaults::default());
        let required = PARAMS.iter().filter(|p| !p.optional).count();
        assert_eq!(plain.len(), required, "{plain:?}");
        let windy = ShaderDefaults {
            wind_strength: 0.2,
            ..ShaderDefaults::default()
        };
        let written = json(&windy);
        assert_eq!(written.len(), required + 1);
        assert_eq!(written["wind_strength"].as_f64(), Some(0.2));
        let read = shader_defaults_serde::deserialize(serde_json::Value::Object(written)).unwrap();
        assert_eq!(read, windy);
    }

    #[test]
    fn attribute_types_match_format_md() {
        let format_md = format_md();
        for a in Attribute::REQUIRED
            .iter()
            .filter(|a| **a != Attribute::Color0)
            .chain([&Attribute::SkinColour])
        {
            let row = format!("| `{}` | {} |", a.name(), a.type_name());
            assert!(format_md.contains(&row), "FORMAT.md lacks the row {row}");
        }
        assert_eq!(
            Attribute::Color0.type_name(),
            "VEC4 UNSIGNED_SHORT normalized"
        );
        assert_eq!(Attribute::Fur.format().stride, 12);
        assert!(Format::new(Component::I16, 3, true).padded());
    }

    #[test]
    fn noise_kind_names_round_trip() {
        for k in NoiseKind::ALL {
            assert_eq!(NoiseKind::from_name(k.name()), Some(k));
        }
        assert_eq!(NoiseKind::from_name("perlin"), None);
    }

    #[test]
    fn lod_levels_halve_the_shells() {
        assert_eq!(lod_level_shells(8, 1), vec![2, 4, 6, 8]);
        assert_eq!(lod_level_shells(8, 0), (1..=8).collect::<Vec<_>>());
        // 32 shells: 32, 16, 8, 4.
        assert_eq!(lod_level_count(32), 4);
        assert_eq!(lod_level_count(7), 1);
    }

    #[test]
    fn extras_parse_back_and_a_missing_key_is_none() {
        let x = FurExtras {
            format_version: FORMAT_VERSION,
            primitives: Primitives::Pair(PrimitiveIndices::default()),
            shells: 4,
            reference_shells: DEFAULT_REFERENCE_SHELLS,
            length: 0.1,
            shell_spacing: 0.025,
            noise_kind: "strands".into(),
            noise_size: 64,
            noise_frequency: 8.0,
            noise_density: 1.0,
            seed: 1,
            base_vertex_count: 3,
            vertex_count: 15,
            source: "demo:sphere".into(),
            shader_defaults: ShaderDefaults::default(),
            fins: None,
            lods: Vec::new(),
            fur_base_triangles: None,
            strand_width: None,
            fur_colour_override: false,
            comb: Some(CombRecord {
                source: "0,-1,0.3".into(),
                strength: 0.5,
            }),
            clump: 0.0,
        };
        // An unclumped record does not name the clump (files are as before the field).
        assert!(!x.to_extras_json().contains("clump"));
        let x = FurExtras { clump: 0.8, ..x };
        let json = x.to_extras_json();
        assert!(json.contains("\"clump\":0.8"), "{json}");
        assert!(json.starts_with(&format!(
            "{{\"furbake\":{{\"format_version\":{FORMAT_VERSION},"
        )));
        assert_eq!(FurExtras::from_extras_json(&json).unwrap(), Some(x.clone()));
        assert_eq!(x.noise(), Some(NoiseKind::Strands));
        assert_eq!(FurExtras::from_extras_json("{\"other\":1}").unwrap(), None);
        assert!(FurExtras::from_extras_json("{\"furbake\":{\"shells\":1}}").is_err());
    }
}
