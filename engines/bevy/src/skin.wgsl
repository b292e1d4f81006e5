// The skin under the fur, on top of its own glTF material (Bevy's StandardMaterial, all its
// textures): the technique's root shadow on the albedo and layer occlusion of the ambient at
// layer 0, as the viewer's fs_skin shades it, so the skin between the strands is the fur's
// shadowed roots and not a bright surface. Bevy's own vertex shader and prepass draw it.
// Rust side: furbake_bevy::material (SkinExtension, SkinUniform).

#import bevy_pbr::{
    forward_io::{VertexOutput, FragmentOutput},
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::{alpha_discard, apply_pbr_lighting, main_pass_post_lighting_processing},
}
#import furbake::fur_functions::{root_shadow, occluded_ambient}

struct SkinUniform {
    shadow_colour: vec3<f32>,
    shadow_range: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> skin: SkinUniform;

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) is_front: bool) -> FragmentOutput {
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    pbr_input.material.base_color = alpha_discard(pbr_input.material, pbr_input.material.base_color);
    let albedo = pbr_input.material.base_color;
    pbr_input.material.base_color = vec4<f32>(
        root_shadow(albedo.rgb, skin.shadow_colour, 0.0, skin.shadow_range), albedo.a);
    pbr_input.diffuse_occlusion *= occluded_ambient(vec3<f32>(1.0), skin.shadow_colour, 0.0,
                                                    skin.shadow_range);
    var out: FragmentOutput;
    out.color = main_pass_post_lighting_processing(pbr_input, apply_pbr_lighting(pbr_input));
    return out;
}
