//! The fur material: `ExtendedMaterial<StandardMaterial, FurExtension>`. The extension adds the
//! technique's per-entity uniform and the shaders in `fur.wgsl` (vertex, fragment, prepass and
//! shadow), and lays out the format's vertex attributes for them.

use bevy::asset::{uuid_handle, Handle};
use bevy::mesh::{Mesh, MeshVertexBufferLayoutRef};
use bevy::pbr::{
    ExtendedMaterial, MaterialExtension, MaterialExtensionKey, MaterialExtensionPipeline,
    StandardMaterial,
};
use bevy::prelude::*;
use bevy::render::render_resource::{
    AsBindGroup, RenderPipelineDescriptor, ShaderType, SpecializedMeshPipelineError,
};
use bevy::shader::{Shader, ShaderRef};
use furbake_core::ShaderDefaults;

use crate::attributes::{ATTRIBUTE_FUR_MASK, CUSTOM_ATTRIBUTES};

/// The material Bevy draws a furbake primitive with.
pub type FurMaterial = ExtendedMaterial<StandardMaterial, FurExtension>;

/// `fur.wgsl`: Bevy's entry points of the technique.
pub const FUR_SHADER: Handle<Shader> = uuid_handle!("5d0a3f4e-9a31-4a55-8d0c-6f75726b6531");
/// The viewer's `fur_functions.wgsl` as the module `furbake::fur_functions`.
pub const FUNCTIONS_SHADER: Handle<Shader> = uuid_handle!("5d0a3f4e-9a31-4a55-8d0c-6f75726b6532");

/// The technique's pure WGSL functions: the viewer's file itself (one source).
pub const FUNCTIONS_WGSL: &str =
    include_str!("../../../crates/furbake-viewer/src/fur_functions.wgsl");
/// Bevy's bindings and entry points.
pub const FUR_WGSL: &str = include_str!("fur.wgsl");

/// `fur_functions.wgsl` made an importable module. naga_oil refuses identifiers with a leading
/// underscore or a trailing digit in a module, so `FurParams`' padding fields `_pad0`, `_pad1`
/// become `pad_a`, `pad_b` (layout unchanged).
pub fn functions_module_source() -> String {
    let body = FUNCTIONS_WGSL
        .replace("    _pad0:", "    pad_a:")
        .replace("    _pad1:", "    pad_b:");
    format!("#define_import_path furbake::fur_functions\n{body}")
}

/// Byte-for-byte mirror of the WGSL `FurParams` (fur_functions.wgsl), from the format's
/// `shader_defaults`.
#[derive(Debug, Clone, Copy, PartialEq, ShaderType, Reflect)]
pub struct FurParamsUniform {
    pub movement_flip: Vec3,
    pub density: f32,
    pub shadow_colour: Vec3,
    pub gravity_force: f32,
    pub base_colour: Vec3,
    pub movement_scale: f32,
    pub sss_distortion: f32,
    pub sss_intensity: f32,
    pub shadow_range: f32,
    pub specular_strength: f32,
    pub specular_shift: f32,
    pub roughness: f32,
    pub _pad0: f32,
    pub _pad1: f32,
}

impl From<&ShaderDefaults> for FurParamsUniform {
    fn from(d: &ShaderDefaults) -> Self {
        FurParamsUniform {
            movement_flip: Vec3::from(d.movement_flip),
            density: d.density,
            shadow_colour: Vec3::from(d.shadow_colour),
            gravity_force: d.gravity_force,
            base_colour: Vec3::from(d.base_colour),
            movement_scale: d.movement_scale,
            sss_distortion: d.sss_distortion,
            sss_intensity: d.sss_intensity,
            shadow_range: d.shadow_range,
            specular_strength: d.specular_strength,
            specular_shift: d.specular_shift,
            roughness: d.roughness,
            _pad0: 0.0,
            _pad1: 0.0,
        }
    }
}

/// Mirror of the WGSL `FurUniform` (fur.wgsl): one per fur or skin entity.
#[derive(Debug, Clone, Copy, PartialEq, ShaderType, Reflect)]
pub struct FurUniform {
    pub params: FurParamsUniform,
    pub velocity: Vec3,
    pub fur_length: f32,
    pub down: Vec3,
    pub noise_kind: u32,
    pub shadow_cutoff: f32,
    pub fin_power: f32,
    pub fin_mode: u32,
    pub is_skin: u32,
    pub length_preserving: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

impl FurUniform {
    /// Still fur with the file's parameters.
    pub fn new(params: &ShaderDefaults, fur_length: f32, noise_kind: u32, is_skin: bool) -> Self {
        FurUniform {
            params: params.into(),
            velocity: Vec3::ZERO,
            fur_length,
            down: Vec3::NEG_Y,
            noise_kind,
            shadow_cutoff: 0.25,
            fin_power: 4.0,
            fin_mode: 1,
            is_skin: is_skin as u32,
            length_preserving: 0,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        }
    }
}

/// The extension of `StandardMaterial` that draws the technique.
#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct FurExtension {
    #[uniform(100)]
    pub fur: FurUniform,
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
        // The same vertex layout for every pass: fur.wgsl's FurVertex.
        let mut attributes = vec![
            Mesh::ATTRIBUTE_POSITION.at_shader_location(0),
            Mesh::ATTRIBUTE_NORMAL.at_shader_location(1),
            Mesh::ATTRIBUTE_UV_0.at_shader_location(2),
            Mesh::ATTRIBUTE_UV_1.at_shader_location(3),
        ];
        if layout.0.contains(Mesh::ATTRIBUTE_JOINT_INDEX)
            && layout.0.contains(Mesh::ATTRIBUTE_JOINT_WEIGHT)
        {
            // Bevy defines SKINNED for exactly this case (mesh.rs `is_skinned`).
            attributes.push(Mesh::ATTRIBUTE_JOINT_INDEX.at_shader_location(6));
            attributes.push(Mesh::ATTRIBUTE_JOINT_WEIGHT.at_shader_location(7));
        }
        for (_, attribute, location) in CUSTOM_ATTRIBUTES {
            if attribute.id == ATTRIBUTE_FUR_MASK.id && !layout.0.contains(ATTRIBUTE_FUR_MASK) {
                continue;
            }
            attributes.push(attribute.at_shader_location(location));
        }
        let has_mask = layout.0.contains(ATTRIBUTE_FUR_MASK);
        descriptor.vertex.buffers = vec![layout.0.get_layout(&attributes)?];
        if has_mask {
            descriptor.vertex.shader_defs.push("FUR_MASK".into());
            if let Some(fragment) = descriptor.fragment.as_mut() {
                fragment.shader_defs.push("FUR_MASK".into());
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

/// The fur material for one primitive: `base` is the glTF's StandardMaterial (its noise
/// texture is `base_color_texture`).
pub fn fur_material(mut base: StandardMaterial, fur: FurUniform) -> FurMaterial {
    base.alpha_mode = if fur.is_skin != 0 {
        AlphaMode::Opaque
    } else {
        AlphaMode::Blend
    };
    base.cull_mode = Some(bevy::render::render_resource::Face::Back);
    base.double_sided = false;
    ExtendedMaterial {
        base,
        extension: FurExtension { fur },
    }
}
