//! Bake parameters and the `extras.furbake` object written into every baked file (FORMAT.md).

use serde::{Deserialize, Serialize};

use crate::noise::NoiseKind;

pub const FORMAT_VERSION: u32 = 1;
pub const MAX_SHELLS: u32 = 256;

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
}

#[derive(Debug, Clone, PartialEq)]
pub struct BakeParams {
    pub shells: u32,
    pub length: Length,
    pub density: f32,
    pub seed: u32,
    pub noise_kind: NoiseKind,
    pub noise_size: u32,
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
    /// Where the mesh came from, recorded in extras so the viewer can re-bake.
    pub source: String,
    /// Refuse a bake whose output would be larger than this many bytes.
    pub max_output_bytes: u64,
    /// Add fins along the mesh edges (FORMAT.md, "Fins").
    pub fins: bool,
    /// Add levels of detail: index lists over every 2nd, 4th, … shell (FORMAT.md).
    pub lods: bool,
    /// Fur length mask (FORMAT.md, "Masks"); zero length grows no fur.
    pub length_mask: Option<crate::bake::masks::MaskSource>,
    /// Fur density mask.
    pub density_mask: Option<crate::bake::masks::MaskSource>,
    /// Shorten the fur where the surface is concave so the shells do not fold (bake/concave.rs).
    pub concave_shortening: bool,
}

/// Default `--max-output`: 2 GiB, well inside GLB's 4 GiB limit.
pub const DEFAULT_MAX_OUTPUT_BYTES: u64 = 2 << 30;

impl Default for BakeParams {
    fn default() -> Self {
        BakeParams {
            shells: 32,
            length: Length::default(),
            density: 1.0,
            seed: 1,
            noise_kind: NoiseKind::Classic,
            noise_size: 512,
            noise_frequency: 128.0,
            uv: UvMode::Input,
            shader: ShaderDefaults::default(),
            gravity_force: None,
            movement_scale: None,
            source: String::new(),
            max_output_bytes: DEFAULT_MAX_OUTPUT_BYTES,
            fins: false,
            lods: false,
            length_mask: None,
            density_mask: None,
            concave_shortening: true,
        }
    }
}

/// Every runtime parameter of the technique, under its uniform name (FORMAT.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShaderDefaults {
    pub density: f32,
    pub gravity_force: f32,
    pub movement_scale: f32,
    pub movement_flip: [f32; 3],
    pub sss_distortion: f32,
    pub sss_intensity: f32,
    pub shadow_colour: [f32; 3],
    pub shadow_range: f32,
    pub base_colour: [f32; 3],
    pub specular_strength: f32,
    pub specular_shift: f32,
    pub roughness: f32,
}

impl Default for ShaderDefaults {
    fn default() -> Self {
        ShaderDefaults {
            density: 1.0,
            gravity_force: 0.0,
            movement_scale: 0.0,
            movement_flip: [1.0, 1.0, 1.0],
            sss_distortion: 0.5,
            sss_intensity: 0.6,
            shadow_colour: [0.2, 0.12, 0.08],
            shadow_range: 1.0,
            base_colour: [0.8, 0.5, 0.3],
            specular_strength: 0.3,
            specular_shift: 0.1,
            roughness: 0.6,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrimitiveIndices {
    pub skin: u32,
    pub fur: u32,
}

/// The `extras.furbake` object of a baked mesh and its fur material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FurExtras {
    pub format_version: u32,
    pub primitives: PrimitiveIndices,
    pub shells: u32,
    pub length: f32,
    pub shell_spacing: f32,
    pub noise_kind: String,
    pub noise_size: u32,
    pub noise_frequency: f32,
    pub noise_density: f32,
    pub seed: u32,
    pub base_vertex_count: u32,
    pub vertex_count: u32,
    pub source: String,
    pub shader_defaults: ShaderDefaults,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fins: Option<FinInfo>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lods: Vec<LodLevel>,
    /// With masks: how many base triangles grow fur (each shell repeats only those).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fur_base_triangles: Option<u32>,
}

/// Where the fins are (FORMAT.md, "Fins").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FinInfo {
    pub edges: u32,
    pub first_vertex: u32,
    /// First fin index in the fur primitive's index accessor.
    pub first_index: u32,
}

/// One level of detail (FORMAT.md, "Levels of detail").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LodLevel {
    pub level: u32,
    pub shells: u32,
    /// Index accessor (glTF accessor index) that draws this level.
    pub accessor: u32,
    pub density: f32,
}

/// Wrapper so the JSON reads `{"furbake": {...}}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExtrasRoot {
    pub furbake: FurExtras,
}
