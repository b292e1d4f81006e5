//! The fur material: `ExtendedMaterial<StandardMaterial, FurExtension>`. The extension adds the
//! technique's per-entity uniform and the shaders in `fur.wgsl` (vertex, fragment, prepass and
//! shadow), and lays out the format's vertex attributes for them.

use bevy::asset::{uuid_handle, Handle};
use bevy::mesh::MeshVertexBufferLayoutRef;
use bevy::pbr::{
    ExtendedMaterial, MaterialExtension, MaterialExtensionKey, MaterialExtensionPipeline,
    StandardMaterial,
};
use bevy::prelude::*;
use bevy::render::render_resource::{
    AsBindGroup, RenderPipelineDescriptor, ShaderType, SpecializedMeshPipelineError,
};
use bevy::shader::{Shader, ShaderRef};
use furbake_core::format::Attribute;
use furbake_core::{FurExtras, ShaderDefaults};
use furbake_technique::constants::fin_mode;
use furbake_technique::gpu::{FurParamsGpu, FUR_PARAMS_ROWS};

use crate::attributes::{mapping, Mapping};

/// The material Bevy draws a furbake primitive with.
pub type FurMaterial = ExtendedMaterial<StandardMaterial, FurExtension>;

/// `fur.wgsl`: Bevy's entry points of the technique.
pub const FUR_SHADER: Handle<Shader> = uuid_handle!("5d0a3f4e-9a31-4a55-8d0c-6f75726b6531");
/// The technique's `fur_functions.wgsl` as the module `furbake::fur_functions`.
pub const FUNCTIONS_SHADER: Handle<Shader> = uuid_handle!("5d0a3f4e-9a31-4a55-8d0c-6f75726b6532");

/// `skin.wgsl`: the skin under the fur.
pub const SKIN_SHADER: Handle<Shader> = uuid_handle!("5d0a3f4e-9a31-4a55-8d0c-6f75726b6533");

/// Bevy's bindings and entry points.
pub const FUR_WGSL: &str = include_str!("fur.wgsl");
pub const SKIN_WGSL: &str = include_str!("skin.wgsl");

/// The technique's WGSL library (`furbake_technique::wgsl::library`: the constants prelude,
/// then `fur_functions.wgsl`, one source) made an importable module. naga_oil refuses
/// identifiers with a leading underscore or a trailing digit in a module, so `FurParams`'
/// padding fields `_pad0`, `_pad1`, `_pad2` become `pad_a`, `pad_b`, `pad_c` (layout
/// unchanged).
pub fn functions_module_source() -> String {
    let library = furbake_technique::wgsl::library()
        .replace("    _pad0:", "    pad_a:")
        .replace("    _pad1:", "    pad_b:")
        .replace("    _pad2:", "    pad_c:");
    format!("#define_import_path furbake::fur_functions\n{library}")
}

/// Mirror of the WGSL `FurUniform` (fur.wgsl): one per fur entity.
#[derive(Debug, Clone, Copy, PartialEq, ShaderType, Reflect)]
pub struct FurUniform {
    /// The WGSL `FurParams`, as the technique's one mirror lays it out
    /// (`furbake_technique::gpu::FurParamsGpu::rows`: the same bytes as `vec4` rows).
    pub params: [Vec4; FUR_PARAMS_ROWS],
    /// The skin material's base colour factor (linear); the fur's colour is this times the
    /// skin's base colour texture at TEXCOORD_3 (FORMAT.md "Colour").
    pub colour_factor: Vec4,
    pub velocity: Vec3,
    /// The fur length in this primitive's mesh units (`primitives[i].length`).
    pub fur_length: f32,
    pub down: Vec3,
    /// `furbake_technique::constants::noise_kind_code`.
    pub noise_kind: u32,
    pub shadow_cutoff: f32,
    pub fin_power: f32,
    /// `furbake_technique::constants::fin_mode`.
    pub fin_mode: u32,
    pub length_preserving: u32,
    /// The file's shells and `reference_shells`: each shell has its slab's opacity.
    pub shells: f32,
    pub reference_shells: f32,
    /// 1: the fur takes its skin material's colour; 0: `base_colour` (`--fur-colour`).
    pub fur_uses_material: u32,
    /// The wind's clock (s): [`crate::FurSettings::time`], or the app's elapsed time while
    /// the wind blows (0 while it does not, so a still uniform is not re-uploaded).
    pub time: f32,
}

impl FurUniform {
    /// Still fur with the file's parameters.
    pub fn new(extras: &FurExtras, params: &ShaderDefaults, fur_length: f32) -> Self {
        FurUniform {
            params: FurParamsGpu::from(params).rows().map(Vec4::from_array),
            colour_factor: Vec4::ONE,
            velocity: Vec3::ZERO,
            fur_length,
            down: Vec3::NEG_Y,
            noise_kind: extras
                .noise()
                .map(furbake_technique::constants::noise_kind_code)
                .unwrap_or(0),
            shadow_cutoff: furbake_technique::constants::SHADOW_COVERAGE_CUTOFF,
            fin_power: 4.0,
            fin_mode: fin_mode::ON,
            length_preserving: 0,
            shells: extras.shells as f32,
            reference_shells: extras.reference_shells as f32,
            fur_uses_material: (!extras.fur_colour_override) as u32,
            time: 0.0,
        }
    }
}

/// The extension of `StandardMaterial` that draws the technique.
#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct FurExtension {
    #[uniform(100)]
    pub fur: FurUniform,
    /// The noise texture as data (a linear copy of the glTF's, which Bevy loads as sRGB
    /// because it is a base colour texture).
    #[texture(101)]
    #[sampler(102)]
    pub noise: Handle<Image>,
    /// The skin material's base colour texture (sRGB, sampled linear); white when it has none.
    #[texture(103)]
    #[sampler(104)]
    pub colour: Option<Handle<Image>>,
}

impl MaterialExtension for FurExtension {
    fn vertex_shader() -> ShaderRef {
        FUR_SHADER.into()
    }
    fn fragment_shader() -> ShaderRef {
        FUR_SHADER.into()
    }
    fn prepass_vertex_shader() -> ShaderRef {
        FUR_SHADER.into()
    }
    fn prepass_fragment_shader() -> ShaderRef {
        FUR_SHADER.into()
    }

    fn specialize(
        _pipeline: &MaterialExtensionPipeline,
        descriptor: &mut RenderPipelineDescriptor,
        layout: &MeshVertexBufferLayoutRef,
        _key: MaterialExtensionKey<Self>,
    ) -> Result<(), SpecializedMeshPipelineError> {
        // The same vertex layout for every pass: fur.wgsl's FurVertex, from the one table.
        let mut attributes = Vec::new();
        let mut defs = Vec::new();
        for attribute in Attribute::ALL {
            let Mapping::Vertex(a, location) = mapping(attribute) else {
                continue;
            };
            // A required attribute the mesh lacks fails in get_layout, naming it.
            if Attribute::REQUIRED.contains(&attribute) || layout.0.contains(a) {
                attributes.push(a.at_shader_location(location));
            }
            if attribute == Attribute::ColourUv && layout.0.contains(a) {
                defs.push("FUR_COLOUR_UV");
            }
            if attribute == Attribute::SkinColour && layout.0.contains(a) {
                defs.push("FUR_SKIN_COLOUR");
            }
        }
        descriptor.vertex.buffers = vec![layout.0.get_layout(&attributes)?];
        for def in defs {
            descriptor.vertex.shader_defs.push(def.into());
            if let Some(fragment) = descriptor.fragment.as_mut() {
                fragment.shader_defs.push(def.into());
            }
        }
        // The technique blends with depth writes on (FORMAT.md "Draw order"): the fur
        // primitive's index order is inner to outer, and an outer shell must not be drawn
        // under an inner one. Bevy turns depth writes off for blended materials.
        if let Some(depth) = descriptor.depth_stencil.as_mut() {
            depth.depth_write_enabled = Some(true);
        }
        Ok(())
    }
}

/// The fur material for one primitive: `base` is the glTF's fur StandardMaterial, whose
/// colour the shader replaces.
pub fn fur_material(
    mut base: StandardMaterial,
    fur: FurUniform,
    noise: Handle<Image>,
    colour: Option<Handle<Image>>,
) -> FurMaterial {
    base.alpha_mode = AlphaMode::Blend;
    // Outer faces only; a mirrored node's copy (Bevy's loader gives it front culling, as its
    // triangles wind the other way) keeps its inversion.
    use bevy::render::render_resource::Face;
    base.cull_mode = Some(match base.cull_mode {
        Some(Face::Front) => Face::Front,
        _ => Face::Back,
    });
    base.double_sided = false;
    // The noise is bound as data; Bevy's PBR must not sample it as a colour.
    base.base_color_texture = None;
    base.base_color = Color::WHITE;
    ExtendedMaterial {
        base,
        extension: FurExtension { fur, noise, colour },
    }
}

/// The material of a skin that grows fur: its own glTF material, root-shadowed.
pub type SkinMaterial = ExtendedMaterial<StandardMaterial, SkinExtension>;

/// Mirror of the WGSL `SkinUniform` (skin.wgsl).
#[derive(Debug, Clone, Copy, PartialEq, ShaderType, Reflect)]
pub struct SkinUniform {
    pub shadow_colour: Vec3,
    pub shadow_range: f32,
}

impl From<&ShaderDefaults> for SkinUniform {
    fn from(d: &ShaderDefaults) -> Self {
        SkinUniform {
            shadow_colour: Vec3::from(d.shadow_colour),
            shadow_range: d.shadow_range,
        }
    }
}

/// The extension of the skin's StandardMaterial: the fragment shader only.
#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct SkinExtension {
    #[uniform(100)]
    pub skin: SkinUniform,
}

impl MaterialExtension for SkinExtension {
    fn fragment_shader() -> ShaderRef {
        SKIN_SHADER.into()
    }
}
