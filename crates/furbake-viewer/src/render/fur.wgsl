// furbake's fur shader, part 2 of 2: bindings and entry points. Compiled after the prelude
// and fur_functions.wgsl (furbake_viewer::render::pipelines::render_source).

// Per-frame state set by the viewer (not a technique parameter). Rust mirror:
// furbake_viewer::render::uniforms::FrameUniform.
struct Frame {
    view_proj: mat4x4<f32>,
    // The object's motion: a translation applied after the instance's placement, so world
    // directions stay world directions.
    model: mat4x4<f32>,
    camera_pos: vec3<f32>,
    time: f32,
    // Unit direction towards the light.
    light_dir: vec3<f32>,
    // Total fur length in mesh units (extras.furbake.length).
    fur_length: f32,
    light_colour: vec3<f32>,
    exposure: f32,
    // Spring-filtered object velocity (world units / s).
    velocity: vec3<f32>,
    // Alpha-test cutoff (ALPHA_TEST).
    alpha_cutoff: f32,
    down: vec3<f32>,
    // NOISE_CLASSIC (alpha fit) or NOISE_STRANDS.
    noise_kind: u32,
    sh: array<vec4<f32>, 9>,
    // ALPHA_BLEND, ALPHA_TEST or ALPHA_TO_COVERAGE.
    alpha_mode: u32,
    // 1: bend strands about their roots (length preserving); 0: add the offset (stretch).
    length_preserving: u32,
    // FINS_OFF (shells only), FINS_ON (shells and fins) or FINS_ONLY (debug).
    fin_mode: u32,
    // Exponent of the fin weight (fin_weight).
    fin_power: f32,
    // The shells of the level being drawn, and extras.furbake.reference_shells: each shell
    // stands for its slab of the volume authored at reference_shells (shell_slab).
    shells: f32,
    reference_shells: f32,
    _pad0: f32,
    _pad1: f32,
}

// One skin joint: its skinning matrix (bind space to world) and the spring-filtered rate of
// change of that matrix (furbake_viewer::render::uniforms::JointGpu). An unskinned mesh has one
// identity joint that every vertex uses.
struct Joint {
    skin: mat4x4<f32>,
    lag: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> fur: FurParams;
@group(0) @binding(2) var noise_tex: texture_2d<f32>;
@group(0) @binding(3) var noise_sampler: sampler;
@group(0) @binding(4) var<storage, read> joints: array<Joint>;

// One vertex's skinning (Rust mirror: furbake_viewer::render::vertex::SkinWeights). Not a
// vertex attribute, so an unskinned mesh's vertex is 32 bytes smaller: it binds one entry
// (joint 0, weight 1) that every vertex reads.
struct SkinWeights {
    joints: vec4<u32>,
    weights: vec4<f32>,
}

@group(0) @binding(5) var<storage, read> skin_weights: array<SkinWeights>;

// One placement of the part being drawn (Rust mirror:
// furbake_viewer::render::uniforms::InstanceGpu): the merged data to where this node or
// EXT_mesh_gpu_instancing instance shows it, and the inverse transpose of its linear part
// (mat4 for the layout). A mesh shown once has one identity. Drawn with GPU instancing: the
// draw's instance range is the part's range of this array.
struct Instance {
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
}

@group(0) @binding(6) var<storage, read> instances: array<Instance>;

// The material of the part being drawn (Rust mirror:
// furbake_viewer::render::uniforms::MaterialGpu). Its base colour texture is sRGB-encoded
// and bound with an *Srgb format, so it samples linear; a part without one binds 1x1 white.
struct Material {
    base_colour_factor: vec4<f32>,
    // 1: a fur part's colour is factor × vertex colour × texture; 0: fur.base_colour
    // (--fur-colour).
    fur_uses_material: u32,
    // MASK: skin fragments whose base colour alpha is below this are discarded (0: none).
    alpha_cutoff: f32,
    _pad0: f32,
    _pad1: f32,
}

@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var colour_tex: texture_2d<f32>;
@group(1) @binding(2) var colour_sampler: sampler;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) layer: f32,
    @location(4) tangent: vec3<f32>,
    // TEXCOORD_1.y: 0 shell, 1 fin.
    @location(5) kind: f32,
    // _FUR_MASK.y: the density mask's factor on `density` (1 without masks).
    @location(6) density_scale: f32,
    // Where the part's base colour texture is sampled.
    @location(7) colour_uv: vec2<f32>,
    // The vertex colour (skin COLOR_0, fur COLOR_1; white without), times the base colour.
    @location(8) colour: vec4<f32>,
    // The strand over its whole (grown) length, in the world: the shells' offset per layer
    // (slab_drift).
    @location(9) strand: vec3<f32>,
}

// Outside the clip volume: every vertex of a hidden element goes here, so its triangles have
// no area and cost no fragments.
const HIDDEN = vec4<f32>(2.0, 2.0, 2.0, 1.0);

// One vertex of the merged buffer (Rust mirror: furbake_viewer::render::vertex::FurVertex,
// whose attribute table the tests check against this struct).
struct FurVertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // _LAYER.
    @location(3) layer: f32,
    // _FUR_DIRECTION.
    @location(4) direction: vec3<f32>,
    // TEXCOORD_1.y: 0 shell, 1 fin.
    @location(6) kind: f32,
    // _FUR_MASK.y and .x: the masks' factors on density and length (1 without masks).
    @location(9) density_scale: f32,
    @location(10) length_scale: f32,
    // The skin's UV for its base colour texture, the same on every shell.
    @location(11) colour_uv: vec2<f32>,
    // The vertex colour: the skin's COLOR_0 (on the fur, its COLOR_1 carries it), unorm8x4.
    @location(12) colour: vec4<f32>,
}

fn shell_vertex(v: FurVertex, vertex_index: u32, instance: Instance) -> VsOut {
    var out: VsOut;
    let is_fin = v.kind > 0.5;
    // Fins off: hide fins. Fins only: hide the shells (layer > 0; the skin stays). Growth 0:
    // hide all fur (its shells would lie on the skin), the bare skin stays.
    let ungrown = fur.growth <= 0.0 && (is_fin || v.layer > 0.0);
    if ((frame.fin_mode == FINS_OFF && is_fin) || (frame.fin_mode == FINS_ONLY && !is_fin && v.layer > 0.0)
        || ungrown) {
        out.clip = HIDDEN;
        return out;
    }
    // A skinned mesh has an entry per vertex; an unskinned one has one entry for all.
    let sw = skin_weights[min(vertex_index, arrayLength(&skin_weights) - 1u)];
    let j0 = joints[sw.joints.x];
    let j1 = joints[sw.joints.y];
    let j2 = joints[sw.joints.z];
    let j3 = joints[sw.joints.w];
    let skin = blend_joints(j0.skin, j1.skin, j2.skin, j3.skin, sw.weights);
    let lag = blend_joints(j0.lag, j1.lag, j2.lag, j3.lag, sw.weights);
    let sk = skin_shell(v.position, v.normal, v.direction, frame.fur_length * v.length_scale,
                         v.layer, skin, lag);
    // A length-masked or growing strand is shorter: it droops, lags and blows in proportion
    // (FORMAT.md "Masks", docs/technique.md "Growth").
    let growth = max(fur.growth, 0.0);
    let length_scale = v.length_scale * growth;
    let full_length = frame.fur_length * sk.stretch * v.length_scale;
    let fur_length = full_length * growth;
    let position = grow(sk.position, sk.direction, full_length, v.layer, growth);
    // The strand is displaced in the data's space, so the world's gravity and motion are
    // taken there (the inverse of the instance's linear part: transpose of its `normal`);
    // placed, they are the world's again.
    let linear = mat3x3<f32>(instance.model[0].xyz, instance.model[1].xyz, instance.model[2].xyz);
    let to_data = transpose(mat3x3<f32>(instance.normal[0].xyz, instance.normal[1].xyz,
                                        instance.normal[2].xyz));
    let down = to_data * frame.down;
    // The object's spring-filtered velocity plus this vertex's own (skinned) lagging one.
    let m = movement_offset(to_data * (frame.velocity + sk.velocity), fur.movement_scale,
                            fur.movement_flip);
    // The wind varies over the strands' roots in the data's (bind) space.
    let root = v.position - v.direction * (frame.fur_length * v.length_scale * v.layer);
    let wind_dir = to_data * fur.wind_direction;
    let offset = (gravity(v.layer, down, fur.gravity_force) + movement(v.layer, m)
        + wind(v.layer, root, frame.time, wind_dir, fur.wind_strength, fur.wind_gust_hz,
               fur.wind_turbulence_scale)) * length_scale;
    let tip_offset = (gravity(1.0, down, fur.gravity_force) + movement(1.0, m)
        + wind(1.0, root, frame.time, wind_dir, fur.wind_strength, fur.wind_gust_hz,
               fur.wind_turbulence_scale)) * length_scale;
    let p = displace(position, sk.direction, fur_length, v.layer, offset,
                     frame.length_preserving != 0u);
    let world = frame.model * (instance.model * vec4<f32>(p, 1.0));
    out.clip = frame.view_proj * world;
    out.world_pos = world.xyz;
    out.normal = transpose(to_data) * sk.normal;
    out.uv = v.uv;
    out.layer = v.layer;
    out.tangent = linear * strand_tangent(sk.direction, fur_length, v.layer, tip_offset);
    out.strand = mat3x3<f32>(frame.model[0].xyz, frame.model[1].xyz, frame.model[2].xyz)
        * (linear * (sk.direction * fur_length));
    out.kind = v.kind;
    out.density_scale = v.density_scale;
    out.colour_uv = v.colour_uv;
    out.colour = v.colour;
    return out;
}

// The merged buffer: every vertex carries its layer (furbake's way, one plain draw).
@vertex
fn vs_main(v: FurVertex, @builtin(vertex_index) vertex_index: u32,
           @builtin(instance_index) instance_index: u32) -> VsOut {
    return shell_vertex(v, vertex_index, instances[instance_index]);
}

// The technique's original way, kept for the benchmark: the skin vertices drawn once per
// shell with the layer as a per-instance attribute, extruded here (no fins, no masks), at the
// first placement only (its instances are the shells).
@vertex
fn vs_instanced(base: FurVertex, @location(5) instance_layer: f32,
                @builtin(vertex_index) vertex_index: u32) -> VsOut {
    var v = base;
    v.position = base.position + base.direction * frame.fur_length * instance_layer;
    v.layer = instance_layer;
    v.kind = 0.0;
    v.density_scale = 1.0;
    v.length_scale = 1.0;
    return shell_vertex(v, vertex_index, instances[0]);
}

fn view_dir(world_pos: vec3<f32>) -> vec3<f32> {
    return normalize(frame.camera_pos - world_pos);
}

fn output(linear: vec3<f32>, alpha: f32) -> vec4<f32> {
    // The render target is an *Srgb format: the hardware applies the sRGB transfer.
    return vec4<f32>(tonemap_aces(linear * frame.exposure), alpha);
}

@fragment
fn fs_fur(in: VsOut) -> @location(0) vec4<f32> {
    // Sampled before any branch: implicit-derivative sampling needs uniform control flow.
    let texel = textureSample(noise_tex, noise_sampler, in.uv);
    let colour_texel = textureSample(colour_tex, colour_sampler, in.colour_uv);
    let duv_dx = dpdx(in.uv);
    let duv_dy = dpdy(in.uv);
    let dp_dx = dpdx(in.world_pos);
    let dp_dy = dpdy(in.world_pos);
    let is_fin = in.kind > 0.5;
    let v = view_dir(in.world_pos);
    let drift = slab_drift(v, normalize(in.normal), in.strand, dp_dx, dp_dy, duv_dx, duv_dy);
    let column = slab_column(noise_tex, noise_sampler, in.uv, drift, duv_dx, duv_dy, texel,
                             frame.noise_kind, frame.reference_shells, frame.shells);
    let cov = fur_coverage(frame.noise_kind, texel, column, is_fin, in.layer,
                           fur.density * in.density_scale, frame.reference_shells, frame.shells,
                           v, normalize(in.normal), frame.fin_power);
    var alpha = cov.alpha;
    if (frame.fin_mode == FINS_ONLY && alpha >= 1.0 / 255.0) {
        // The fins-only debug view: flat magenta, weighted like the real thing, so fins
        // stand out against any skin (and tests can count them).
        return vec4<f32>(1.0, 0.0, 1.0, select(alpha, 1.0, frame.alpha_mode == ALPHA_TEST));
    }
    if (frame.alpha_mode == ALPHA_TEST) {
        if (cov.test_alpha < frame.alpha_cutoff) {
            discard;
        }
        alpha = 1.0;
    } else if (alpha < 1.0 / 255.0) {
        // Depth writes are on: an invisible fragment must not occlude the outer shells.
        discard;
    }
    let n = normalize(in.normal);
    let sh = sh_eval(frame.sh, n);
    // The strand's colour is its skin's base colour at the root (FORMAT.md "Colour"); the
    // technique's shading (root shadow, tint, ...) applies on top of it.
    var p = fur;
    if (material.fur_uses_material != 0u) {
        p.base_colour = material.base_colour_factor.rgb * in.colour.rgb * colour_texel.rgb;
    }
    let c = shade_fur(p, n, v, frame.light_dir, normalize(in.tangent), cov.layer,
                      frame.light_colour, sh, cov.tint);
    return output(c, alpha);
}

@fragment
fn fs_skin(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let albedo = material.base_colour_factor * in.colour
        * textureSample(colour_tex, colour_sampler, in.colour_uv);
    if (albedo.a < material.alpha_cutoff) {
        discard;
    }
    // A double-sided part (drawn without culling) shades its back faces with their own side.
    let n = normalize(in.normal) * select(-1.0, 1.0, front);
    let v = view_dir(in.world_pos);
    let sh = sh_eval(frame.sh, n);
    var p = fur;
    p.base_colour = albedo.rgb;
    let c = shade_skin(p, n, v, frame.light_dir, frame.light_colour, sh);
    return output(c, 1.0);
}
