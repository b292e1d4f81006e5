// furbake's technique on top of Bevy's PBR: the vertex shader (main pass, prepass and shadow
// passes alike, so shadows follow the displaced shells), the fur/skin fragment shader and the
// prepass/shadow fragment shader. The technique's maths come from the viewer's
// fur_functions.wgsl, imported as the module `furbake::fur_functions` (one source); this file
// only binds them to Bevy's mesh, skinning, material and light bindings.
// Rust side: furbake_bevy::material (FurExtension, FurUniform, the vertex layout).

#import bevy_pbr::{
    mesh_functions,
    skinning,
    view_transformations::position_world_to_clip,
    pbr_bindings,
}
#import furbake::fur_functions::{
    FurParams, alpha_fit, strand_alpha, gravity, movement, movement_offset, displace,
    strand_tangent, skin_shell, fin_weight, back_sss, root_shadow, occluded_ambient,
    hair_specular, PI,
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

// Per material instance (one per fur or skin entity). Rust mirror: furbake_bevy::FurUniform.
struct FurUniform {
    params: FurParams,
    // The entity's spring-filtered world-space velocity (units / s).
    velocity: vec3<f32>,
    // Total fur length in mesh units (extras.furbake.length).
    fur_length: f32,
    // World-space gravity direction (unit).
    down: vec3<f32>,
    // 0 classic (alpha fit), 1 strands.
    noise_kind: u32,
    // Coverage below which a fragment casts no shadow (prepass / shadow passes).
    shadow_cutoff: f32,
    // Exponent of the fin weight (fin_weight).
    fin_power: f32,
    // 0 hide fins, 1 draw them near silhouettes.
    fin_mode: u32,
    // 1 for the skin primitive (opaque, layer 0), 0 for the fur.
    is_skin: u32,
    // 1: bend strands about their roots (length preserving); 0: add the offset.
    length_preserving: u32,
    pad_a: u32,
    pad_b: u32,
    pad_c: u32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> fur: FurUniform;

// The merged buffer's attributes (FORMAT.md "Vertex attributes"); locations are set by
// FurExtension::specialize.
struct FurVertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // TEXCOORD_1: x = layer copy, y = element kind (0 shell, 1 fin).
    @location(3) uv_b: vec2<f32>,
#ifdef SKINNED
    @location(6) joint_indices: vec4<u32>,
    @location(7) joint_weights: vec4<f32>,
#endif
    @location(10) layer: f32,
    @location(11) direction: vec3<f32>,
#ifdef FUR_MASK
    // _FUR_MASK: (length factor, density factor).
    @location(12) mask: vec2<f32>,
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
#ifdef UNCLIPPED_DEPTH_ORTHO_EMULATION
    @location(8) unclipped_depth: f32,
#endif
}

// Outside the clip volume: every vertex of a hidden element goes here (no area, no fragments).
const HIDDEN = vec4<f32>(2.0, 2.0, 2.0, 1.0);

@vertex
fn vertex(v: FurVertex) -> FurVertexOutput {
    var out: FurVertexOutput;
    let is_fin = v.uv_b.y > 0.5;
    if (fur.fin_mode == 0u && is_fin) {
        out.position = HIDDEN;
        return out;
    }
#ifdef SKINNED
    // Bevy's own skinning: the blended joint matrices (joint world * inverse bind).
    let world_from_local = skinning::skin_model(v.joint_indices, v.joint_weights, v.instance_index);
#else
    let world_from_local = mesh_functions::get_world_from_local(v.instance_index);
#endif
#ifdef FUR_MASK
    let length_scale = v.mask.x;
    let density_scale = v.mask.y;
#else
    let length_scale = 1.0;
    let density_scale = 1.0;
#endif
    let layer = v.layer;
    // The entity's motion drives the lag (fur.velocity); no per-joint lag matrix here.
    let no_lag = mat4x4<f32>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
    let sk = skin_shell(v.position, v.normal, v.direction, fur.fur_length * length_scale, layer,
                        world_from_local, no_lag);
    // A length-masked strand is shorter: it droops and lags in proportion (FORMAT.md "Masks").
    let fur_length = fur.fur_length * sk.stretch * length_scale;
    let m = movement_offset(fur.velocity, fur.params.movement_scale, fur.params.movement_flip);
    let offset = (gravity(layer, fur.down, fur.params.gravity_force) + movement(layer, m)) * length_scale;
    let tip_offset = (gravity(1.0, fur.down, fur.params.gravity_force) + movement(1.0, m)) * length_scale;
    let p = displace(sk.position, sk.direction, fur_length, layer, offset,
                     fur.length_preserving != 0u);
    out.world_position = vec4<f32>(p, 1.0);
    out.position = position_world_to_clip(p);
#ifdef UNCLIPPED_DEPTH_ORTHO_EMULATION
    out.unclipped_depth = out.position.z;
    out.position.z = min(out.position.z, 1.0);
#endif
    out.world_normal = sk.normal;
    out.uv = v.uv;
    out.tangent = strand_tangent(sk.direction, fur_length, layer, tip_offset);
    out.layer = layer;
    out.kind = v.uv_b.y;
    out.density_scale = density_scale;
    out.instance_index = v.instance_index;
    return out;
}

struct Coverage {
    alpha: f32,
    // Per-strand albedo variation (strands noise), 1 otherwise.
    tint: f32,
}

// The fur's coverage at this fragment: the alpha fit per noise kind, the density mask, and the
// fin weight. `view_dir` points from the fragment to the viewer.
fn coverage(in: FurVertexOutput, texel: vec4<f32>, view_dir: vec3<f32>) -> Coverage {
    var c: Coverage;
    c.tint = 1.0;
    let density = fur.params.density * in.density_scale;
    if (fur.noise_kind == 0u) {
        c.alpha = alpha_fit(texel.r, in.layer, density);
    } else {
        // FORMAT.md: R = strand height h, A = h * (1 - dist), so dist = 1 - A / h.
        let h = texel.r;
        let dist = select(1.0, saturate(1.0 - texel.a / max(h, 1e-4)), h > 0.0);
        c.alpha = strand_alpha(h, dist, in.layer, density);
        c.tint = 0.8 + 0.4 * h;
    }
    if (in.kind > 0.5) {
        c.alpha = c.alpha * fin_weight(view_dir, normalize(in.world_normal), fur.fin_power);
    }
    return c;
}

#ifdef PREPASS_PIPELINE

// Prepass and shadow passes: the shells cast the shadow of their strands, not of whole sheets.
@fragment
fn fragment(in: FurVertexOutput) -> FragmentOutput {
    // Sampled before any branch: implicit-derivative sampling needs uniform control flow.
    let texel = textureSample(pbr_bindings::base_color_texture, pbr_bindings::base_color_sampler, in.uv);
    if (fur.is_skin == 0u) {
        // A shadow map has no viewer: fins count at full weight there.
        let c = coverage(in, texel, normalize(in.world_normal));
        if (c.alpha < fur.shadow_cutoff) {
            discard;
        }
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
        sum += (base * sss + vec3<f32>(spec)) * radiance * ndl * shadow;
    }
    return sum;
}

@fragment
fn fragment(in: FurVertexOutput, @builtin(front_facing) is_front: bool) -> FragmentOutput {
    let texel = textureSample(pbr_bindings::base_color_texture, pbr_bindings::base_color_sampler, in.uv);
    let v = normalize(view.world_position.xyz - in.world_position.xyz);
    let is_skin = fur.is_skin != 0u;
    var c = Coverage(1.0, 1.0);
    if (!is_skin) {
        c = coverage(in, texel, v);
        // Depth writes are on: an invisible fragment must not occlude the outer shells.
        if (c.alpha < 1.0 / 255.0) {
            discard;
        }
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
    // COLOR_0 is the stock-viewer fallback (FORMAT.md); this shader does not use it.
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
    let layer = select(in.layer, 0.0, is_skin);
    // Root shadow on the albedo; the strand specular's weight is taken from the diffuse.
    let base = root_shadow(p.base_colour * c.tint, p.shadow_colour, layer, p.shadow_range);
    let diffuse_weight = select(1.0 - p.specular_strength, 1.0, is_skin);
    pbr_input.material.base_color = vec4<f32>(base * diffuse_weight, c.alpha);
    pbr_input.material.metallic = 0.0;
    pbr_input.material.perceptual_roughness = p.roughness;
    // The fur's specular is the strand lobe below, not Bevy's GGX; the skin keeps GGX (F0 0.04).
    pbr_input.material.reflectance = select(vec3<f32>(0.0), vec3<f32>(0.5), is_skin);
    pbr_input.material.emissive = vec4<f32>(0.0);
    // Layer occlusion of the ambient (lerp(shadow, 1, occlusion(l) * range)); divided by the
    // diffuse weight so the ambient sees the full albedo, as in shade_fur.
    pbr_input.diffuse_occlusion = occluded_ambient(vec3<f32>(1.0), p.shadow_colour, layer,
                                                   p.shadow_range) / diffuse_weight;

    var colour = apply_pbr_lighting(pbr_input);
    if (!is_skin) {
        colour = vec4<f32>(colour.rgb + fur_direct(in.world_position, in.world_normal, n, v,
                                                   normalize(in.tangent), base, pbr_input.flags,
                                                   in.position.xy), c.alpha);
    }
    colour.a = c.alpha;
    var out: FragmentOutput;
    out.color = main_pass_post_lighting_processing(pbr_input, colour);
    return out;
}

#endif
