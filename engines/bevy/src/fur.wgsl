// furbake's technique on top of Bevy's PBR: the vertex shader (main pass, prepass and shadow
// passes alike, so shadows follow the displaced shells), the fur fragment shader and the
// prepass/shadow fragment shader. The technique's maths come from the viewer's
// fur_functions.wgsl, imported as the module `furbake::fur_functions` (one source); this file
// only binds them to Bevy's mesh, skinning, morph, material and light bindings. The skin is
// not drawn here: it keeps its own glTF material (Bevy's StandardMaterial).
// Rust side: furbake_bevy::material (FurExtension, FurUniform) and the vertex locations in
// furbake_bevy::attributes.

#import bevy_pbr::{
    mesh_functions,
    skinning,
    view_transformations::position_world_to_clip,
}
#ifdef MORPH_TARGETS
#import bevy_pbr::{mesh_bindings::mesh, morph}
#endif
#import furbake::fur_functions::{
    FurParams, Coverage, fur_coverage, slab_drift, slab_column, gravity, movement, movement_offset, wind, grow, displace,
    strand_tangent, skin_shell, back_sss, root_shadow, occluded_ambient, hair_specular, PI,
    FINS_OFF,
}

#ifdef PREPASS_PIPELINE
#import bevy_pbr::prepass_io::FragmentOutput
#else
#import bevy_pbr::{
    forward_io::{VertexOutput, FragmentOutput},
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::{apply_pbr_lighting, main_pass_post_lighting_processing},
    mesh_view_bindings::{view, lights},
    mesh_view_types::DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT,
    mesh_types::MESH_FLAGS_SHADOW_RECEIVER_BIT,
    shadows::fetch_directional_shadow,
}
#endif

// Per material instance (one per fur entity). Rust mirror: furbake_bevy::FurUniform.
struct FurUniform {
    params: FurParams,
    // The skin material's base colour factor (linear).
    colour_factor: vec4<f32>,
    // The entity's spring-filtered world-space velocity (units / s).
    velocity: vec3<f32>,
    // The fur length in this primitive's mesh units (extras.furbake.primitives[i].length).
    fur_length: f32,
    // World-space gravity direction (unit).
    down: vec3<f32>,
    // NOISE_CLASSIC (alpha fit) or NOISE_STRANDS.
    noise_kind: u32,
    // Coverage below which a fragment casts no shadow (prepass / shadow passes).
    shadow_cutoff: f32,
    // Exponent of the fin weight (fin_weight).
    fin_power: f32,
    // FINS_OFF or FINS_ON.
    fin_mode: u32,
    // 1: bend strands about their roots (length preserving); 0: add the offset.
    length_preserving: u32,
    // The file's shells and reference_shells: each shell has its slab's opacity.
    shells: f32,
    reference_shells: f32,
    // 1: the fur's colour is its skin material's; 0: params.base_colour (--fur-colour).
    fur_uses_material: u32,
    // The wind's clock (s): Bevy's elapsed time, or FurSettings::time.
    time: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> fur: FurUniform;
@group(#{MATERIAL_BIND_GROUP}) @binding(101) var noise_texture: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(102) var noise_sampler: sampler;
@group(#{MATERIAL_BIND_GROUP}) @binding(103) var colour_texture: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(104) var colour_sampler: sampler;

// A fur primitive's attributes (FORMAT.md "Fur vertex attributes"); the locations are
// furbake_bevy::attributes::mapping's.
struct FurVertex {
    @builtin(instance_index) instance_index: u32,
#ifdef MORPH_TARGETS
    @builtin(vertex_index) index: u32,
#endif
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // TEXCOORD_0: the fur UV (noise coordinates).
    @location(2) uv: vec2<f32>,
    // TEXCOORD_1: x = layer k / N, y = element kind (0 shell, 1 fin).
    @location(3) layer_kind: vec2<f32>,
    // TEXCOORD_2: (length factor, density factor).
    @location(4) factors: vec2<f32>,
    // _FUR: the unit fur direction.
    @location(5) fur: vec3<f32>,
#ifdef SKINNED
    @location(6) joint_indices: vec4<u32>,
    @location(7) joint_weights: vec4<f32>,
#endif
#ifdef FUR_COLOUR_UV
    // TEXCOORD_3: the skin's UV for its base colour texture.
    @location(8) colour_uv: vec2<f32>,
#endif
#ifdef FUR_SKIN_COLOUR
    // COLOR_1: the skin's vertex colour (its COLOR_0) at the base vertex.
    @location(9) skin_colour: vec4<f32>,
#endif
}

struct FurVertexOutput {
    @builtin(position) position: vec4<f32>,
    @location(0) world_position: vec4<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec3<f32>,
    @location(4) layer: f32,
    @location(5) kind: f32,
    @location(6) density_scale: f32,
    @location(7) @interpolate(flat) instance_index: u32,
    @location(8) colour_uv: vec2<f32>,
#ifdef UNCLIPPED_DEPTH_ORTHO_EMULATION
    @location(9) unclipped_depth: f32,
#endif
    // The skin's vertex colour (white without COLOR_1).
    @location(10) skin_colour: vec3<f32>,
    // The strand over its whole (grown) length, in the world: the shells' offset per layer
    // (fur_functions' slab_drift).
    @location(11) strand: vec3<f32>,
}

// Outside the clip volume: every vertex of a hidden element goes here (no area, no fragments).
const HIDDEN = vec4<f32>(2.0, 2.0, 2.0, 1.0);

@vertex
fn vertex(v: FurVertex) -> FurVertexOutput {
    var out: FurVertexOutput;
    var position = v.position;
    var normal = v.normal;
#ifdef MORPH_TARGETS
    // Bevy's morph targets, as its mesh.wgsl applies them: the fur carries one target per
    // skin target (each base vertex's displacement on every shell).
    let vertex_index = v.index - mesh[v.instance_index].first_vertex_index;
    let weight_count = morph::layer_count(v.instance_index);
    for (var i: u32 = 0u; i < weight_count; i = i + 1u) {
        let weight = morph::weight_at(i, v.instance_index);
        if (weight != 0.0) {
            position += weight * morph::morph_position(vertex_index, i, v.instance_index);
            normal += weight * morph::morph_normal(vertex_index, i, v.instance_index);
        }
    }
#endif
#ifdef SKINNED
    // Bevy's own skinning: the blended joint matrices (joint world * inverse bind).
    let world_from_local = skinning::skin_model(v.joint_indices, v.joint_weights, v.instance_index);
#else
    let world_from_local = mesh_functions::get_world_from_local(v.instance_index);
#endif
    let length_scale = v.factors.x;
    let layer = v.layer_kind.x;
    // The entity's motion drives the lag (fur.velocity); no per-joint lag matrix here.
    let no_lag = mat4x4<f32>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
    let sk = skin_shell(position, normal, v.fur, fur.fur_length * length_scale, layer,
                        world_from_local, no_lag);
    // A length-masked or growing strand is shorter: it droops, lags and blows in proportion
    // (FORMAT.md "Masks", docs/technique.md "Growth").
    let growth = max(fur.params.growth, 0.0);
    let full_length = fur.fur_length * sk.stretch * length_scale;
    let fur_length = full_length * growth;
    let grown = grow(sk.position, sk.direction, full_length, layer, growth);
    let m = movement_offset(fur.velocity, fur.params.movement_scale, fur.params.movement_flip);
    // The wind varies over the strands' roots in the mesh's own space.
    let root = position - v.fur * (fur.fur_length * length_scale * layer);
    let w = fur.params;
    let wind_l = wind(layer, root, fur.time, w.wind_direction, w.wind_strength, w.wind_gust_hz,
                      w.wind_turbulence_scale);
    let wind_tip = wind(1.0, root, fur.time, w.wind_direction, w.wind_strength, w.wind_gust_hz,
                        w.wind_turbulence_scale);
    let offset = (gravity(layer, fur.down, fur.params.gravity_force) + movement(layer, m) + wind_l)
        * length_scale * growth;
    let tip_offset = (gravity(1.0, fur.down, fur.params.gravity_force) + movement(1.0, m)
        + wind_tip) * length_scale * growth;
    let p = displace(grown, sk.direction, fur_length, layer, offset,
                     fur.length_preserving != 0u);
    out.world_position = vec4<f32>(p, 1.0);
    // Fins off: a fin's vertices go out of view. Written without an early return, which
    // lavapipe (Mesa 22.3) crashes on in this shader.
    // Growth 0: the fur is hidden (its shells would lie on the skin, which Bevy draws).
    let hidden = (fur.fin_mode == FINS_OFF && v.layer_kind.y > 0.5)
        || (fur.params.growth <= 0.0 && (v.layer_kind.y > 0.5 || layer > 0.0));
    out.position = select(position_world_to_clip(p), HIDDEN, hidden);
#ifdef UNCLIPPED_DEPTH_ORTHO_EMULATION
    out.unclipped_depth = out.position.z;
    out.position.z = min(out.position.z, 1.0);
#endif
    out.world_normal = sk.normal;
    out.uv = v.uv;
    out.tangent = strand_tangent(sk.direction, fur_length, layer, tip_offset);
    out.strand = sk.direction * fur_length;
    out.layer = layer;
    out.kind = v.layer_kind.y;
    out.density_scale = v.factors.y;
    out.instance_index = v.instance_index;
#ifdef FUR_COLOUR_UV
    out.colour_uv = v.colour_uv;
#else
    out.colour_uv = vec2<f32>(0.0);
#endif
#ifdef FUR_SKIN_COLOUR
    out.skin_colour = v.skin_colour.rgb;
#else
    out.skin_colour = vec3<f32>(1.0);
#endif
    return out;
}

// The fur's coverage at this fragment (fur_functions' fur_coverage, the viewer's own).
// `view_dir` points from the fragment to the viewer.
// Called in uniform control flow (the derivatives need it).
fn coverage(in: FurVertexOutput, texel: vec4<f32>, view_dir: vec3<f32>) -> Coverage {
    let duv_dx = dpdx(in.uv);
    let duv_dy = dpdy(in.uv);
    let drift = slab_drift(view_dir, normalize(in.world_normal), in.strand,
                           dpdx(in.world_position.xyz), dpdy(in.world_position.xyz), duv_dx,
                           duv_dy);
    let column = slab_column(noise_texture, noise_sampler, in.uv, drift, duv_dx, duv_dy, texel,
                             fur.noise_kind, fur.reference_shells, fur.shells);
    return fur_coverage(fur.noise_kind, texel, column, in.kind > 0.5, in.layer,
                        fur.params.density * in.density_scale, fur.reference_shells, fur.shells,
                        view_dir, normalize(in.world_normal), fur.fin_power);
}

#ifdef PREPASS_PIPELINE

// Prepass and shadow passes: the shells cast the shadow of their strands, not of whole sheets.
@fragment
fn fragment(in: FurVertexOutput) -> FragmentOutput {
    let texel = textureSample(noise_texture, noise_sampler, in.uv);
    // A shadow map has no viewer: fins count at full weight there.
    let c = coverage(in, texel, normalize(in.world_normal));
    if (c.test_alpha < fur.shadow_cutoff) {
        discard;
    }
    var out: FragmentOutput;
#ifdef NORMAL_PREPASS
    out.normal = vec4<f32>(normalize(in.world_normal) * 0.5 + vec3<f32>(0.5), 1.0);
#endif
#ifdef MOTION_VECTOR_PREPASS
    out.motion_vector = vec2<f32>(0.0);
#endif
#ifdef UNCLIPPED_DEPTH_ORTHO_EMULATION
    out.frag_depth = in.unclipped_depth;
#endif
    return out;
}

#else

// The technique's direct terms that Bevy's PBR does not have, for every directional light:
// back-light translucency and the strand (Kajiya-Kay) specular, both times N.L as
// shade_fur has them. Bevy's light colour is illuminance (lux); the technique's light colour
// is a radiance scale, hence colour * exposure / pi (Bevy's Lambert lobe).
fn fur_direct(world_position: vec4<f32>, world_normal: vec3<f32>, n: vec3<f32>, v: vec3<f32>,
              t: vec3<f32>, base: vec3<f32>, flags: u32, frag_xy: vec2<f32>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    let view_z = dot(vec4<f32>(view.view_from_world[0].z, view.view_from_world[1].z,
                               view.view_from_world[2].z, view.view_from_world[3].z),
                     world_position);
    for (var i: u32 = 0u; i < lights.n_directional_lights; i = i + 1u) {
        let light = lights.directional_lights[i];
        let l = light.direction_to_light;
        let ndl = saturate(dot(n, l));
        var shadow = 1.0;
        if ((flags & MESH_FLAGS_SHADOW_RECEIVER_BIT) != 0u
                && (light.flags & DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u) {
            shadow = fetch_directional_shadow(i, world_position, world_normal, view_z, frag_xy);
        }
        let sss = back_sss(n, l, v, fur.params.sss_distortion, fur.params.sss_intensity);
        let spec = fur.params.specular_strength
            * hair_specular(t, n, v, l, fur.params.specular_shift, fur.params.roughness);
        let radiance = light.color.rgb * view.exposure / PI;
        sum += base * (sss + spec) * radiance * ndl * shadow;
    }
    return sum;
}

@fragment
fn fragment(in: FurVertexOutput, @builtin(front_facing) is_front: bool) -> FragmentOutput {
    // Sampled before any branch: implicit-derivative sampling needs uniform control flow.
    let texel = textureSample(noise_texture, noise_sampler, in.uv);
    let colour_texel = textureSample(colour_texture, colour_sampler, in.colour_uv);
    let v = normalize(view.world_position.xyz - in.world_position.xyz);
    let c = coverage(in, texel, v);
    // Depth writes are on: an invisible fragment must not occlude the outer shells.
    if (c.alpha < 1.0 / 255.0) {
        discard;
    }

    // Bevy's PBR input from the standard material, then the technique's albedo and occlusion.
    var vo: VertexOutput;
    vo.position = in.position;
    vo.world_position = in.world_position;
    vo.world_normal = in.world_normal;
#ifdef VERTEX_UVS_A
    vo.uv = in.uv;
#endif
#ifdef VERTEX_UVS_B
    vo.uv_b = in.uv;
#endif
#ifdef VERTEX_TANGENTS
    vo.world_tangent = vec4<f32>(in.tangent, 1.0);
#endif
#ifdef VERTEX_COLORS
    vo.color = vec4<f32>(1.0);
#endif
#ifdef VERTEX_OUTPUT_INSTANCE_INDEX
    vo.instance_index = in.instance_index;
#endif
    var pbr_input = pbr_input_from_standard_material(vo, is_front);
    let n = normalize(in.world_normal);
    pbr_input.N = n;
    pbr_input.world_normal = n;

    let p = fur.params;
    // The strand's colour is its skin's base colour at the root (FORMAT.md "Colour"):
    // factor x vertex colour (COLOR_1) x texture, as the viewer's fur.wgsl.
    var colour = p.base_colour;
    if (fur.fur_uses_material != 0u) {
        colour = fur.colour_factor.rgb * in.skin_colour * colour_texel.rgb;
    }
    // Root shadow on the albedo; the strand specular's weight is taken from the diffuse.
    let base = root_shadow(colour * c.tint, p.shadow_colour, c.layer, p.shadow_range);
    let diffuse_weight = 1.0 - p.specular_strength;
    pbr_input.material.base_color = vec4<f32>(base * diffuse_weight, c.alpha);
    pbr_input.material.metallic = 0.0;
    pbr_input.material.perceptual_roughness = p.roughness;
    // The fur's specular is the strand lobe below, not Bevy's GGX.
    pbr_input.material.reflectance = vec3<f32>(0.0);
    pbr_input.material.emissive = vec4<f32>(0.0);
    // Layer occlusion of the ambient (lerp(shadow, 1, occlusion(l) * range)); divided by the
    // diffuse weight so the ambient sees the full albedo, as in shade_fur.
    pbr_input.diffuse_occlusion = occluded_ambient(vec3<f32>(1.0), p.shadow_colour, c.layer,
                                                   p.shadow_range) / diffuse_weight;

    var lit = apply_pbr_lighting(pbr_input);
    lit = vec4<f32>(lit.rgb + fur_direct(in.world_position, in.world_normal, n, v,
                                         normalize(in.tangent), base, pbr_input.flags,
                                         in.position.xy), c.alpha);
    var out: FragmentOutput;
    out.color = main_pass_post_lighting_processing(pbr_input, lit);
    return out;
}

#endif
