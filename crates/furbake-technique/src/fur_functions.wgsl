// furbake's fur shader, part 1 of 2: the pure functions of the technique
// (docs/technique.md). Nothing in this file touches a binding, so the same text is
// prepended both to the render shader (fur.wgsl) and to the compute shader the tests use to
// compare every function here against the CPU reference (furbake_technique::reference) to
// 1e-5. The Bevy port imports the same text (furbake_technique::wgsl::library).

// Needs furbake_technique::wgsl::prelude() in front: MIN_HEIGHT_FRACTION, BEND_CAP and
// STRAND_EDGE (and the mode codes) are written once, in Rust, and come from there.

const PI: f32 = 3.14159265358979;

// Every runtime parameter of the technique, under its FORMAT.md `shader_defaults` name.
// Field order is chosen so every vec3 is followed by an f32 (no hidden padding); the Rust
// mirror is `furbake_technique::gpu::FurParamsGpu`.
struct FurParams {
    movement_flip: vec3<f32>,
    density: f32,
    shadow_colour: vec3<f32>,
    gravity_force: f32,
    base_colour: vec3<f32>,
    movement_scale: f32,
    wind_direction: vec3<f32>,
    wind_strength: f32,
    sss_distortion: f32,
    sss_intensity: f32,
    shadow_range: f32,
    specular_strength: f32,
    specular_shift: f32,
    roughness: f32,
    wind_gust_hz: f32,
    wind_turbulence_scale: f32,
    growth: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

// ---- alpha -------------------------------------------------------------------------------

// The technique's alpha fit for `classic` noise: n noise, l layer, d density.
fn alpha_fit(n: f32, l: f32, d: f32) -> f32 {
    return saturate((n * 2.0 - (l * l + l * n * 5.0)) * d) * n;
}

// Coverage of a `strands` texel (h strand height, dist distance to the strand centre in strand
// radii) at layer l. The cross-section radius shrinks as 1 - l/h (round, tapering strands,
// FORMAT.md); density scales the strand radius (furbake_technique::reference::strand_alpha).
// Positive exactly where furbake_technique::reference::strand_covers(h, dist / d, l) holds.
fn strand_alpha(h: f32, dist: f32, l: f32, d: f32) -> f32 {
    if (h <= 0.0 || l >= h) {
        return 0.0;
    }
    let reach = 1.0 - l / h;
    return saturate((reach - dist / max(d, 1e-4)) / STRAND_EDGE);
}

// A shell's opacity as its slab of the continuous fur volume whose look is authored at
// reference_shells: 1 - (1 - alpha)^(reference_shells / shells). Exactly alpha at
// shells == reference_shells (furbake_technique::reference::slab_alpha).
fn slab_alpha(alpha: f32, reference_shells: f32, shells: f32) -> f32 {
    if (reference_shells == shells) {
        return alpha;
    }
    // pow(0, y) is exp2(y * log2(0)), undefined: an opaque texel stays opaque.
    let through = 1.0 - saturate(alpha);
    if (through <= 0.0) {
        return 1.0;
    }
    return 1.0 - pow(through, reference_shells / max(shells, 1e-6));
}

// The centre of a shell's slab in a stack of `shells`: layer - 0.5 / shells
// (furbake_technique::reference::slab_centre).
fn slab_centre(layer: f32, shells: f32) -> f32 {
    return max(layer - 0.5 / max(shells, 1e-6), 0.0);
}

// The bottom of a shell's slab, where a `strands` shell tests coverage: layer - 1 / shells
// (furbake_technique::reference::slab_floor).
fn slab_floor(layer: f32, shells: f32) -> f32 {
    return max(layer - 1.0 / max(shells, 1e-6), 0.0);
}

// A shell's slab of the fur volume at one texel: its opacity and the layer it is seen at.
struct Slab {
    alpha: f32,
    layer: f32,
    // The largest opacity of one sub-slab: what an alpha test compares with its cutoff.
    peak: f32,
}

// How many sub-slabs a strands shell of `shells` integrates its slab in: the authored stack's
// resolution, ceil(reference_shells / shells), at least 1, at most MAX_SLAB_SAMPLES
// (furbake_technique::reference::slab_samples).
fn slab_samples(reference_shells: f32, shells: f32) -> u32 {
    let m = ceil(reference_shells / max(shells, 1e-6) - 1e-3);
    return u32(clamp(m, 1.0, f32(MAX_SLAB_SAMPLES)));
}

// What shell `layer` of `shells` shows at one texel (furbake_technique::reference::shell_slab). A
// strands shell stands for its slab ((layer - 1/shells, layer]): it integrates the slab's
// column, top down, in slab_samples sub-slabs, each a shell of the finer stack (tested at its
// floor, with its slab's opacity) composited over the ones below. A classic shell is the sheet
// of its own layer: one sample. It returns the column's opacity, its opacity-weighted mean
// layer, where the shell is shaded, and the largest sub-slab opacity. `value`: the texel's
// noise value (classic) or strand height (strands); `dist`: its distance to the strand centre
// in strand radii (strands). Every sub-slab reads that texel.
fn shell_slab(kind: u32, value: f32, dist: f32, layer: f32, d: f32, reference_shells: f32,
              shells: f32) -> Slab {
    var column: array<vec2<f32>, MAX_SLAB_SAMPLES>;
    for (var j = 0u; j < MAX_SLAB_SAMPLES; j++) {
        column[j] = vec2<f32>(value, dist);
    }
    return shell_slab_column(kind, column, layer, d, reference_shells, shells);
}

// shell_slab with sub-slab j's (value, dist) in column[j] (furbake_technique::reference::
// shell_slab_column): the renderers read it where the view ray crosses the finer stack's
// shell j below this one (slab_column).
fn shell_slab_column(kind: u32, column: array<vec2<f32>, MAX_SLAB_SAMPLES>, layer: f32, d: f32,
                     reference_shells: f32, shells: f32) -> Slab {
    // A classic shell is the sheet of its own layer: one sample.
    let m = select(slab_samples(reference_shells, shells), 1u, kind == NOISE_CLASSIC);
    let fine = shells * f32(m);
    var through = 1.0;
    var out: Slab;
    out.alpha = 0.0;
    out.layer = 0.0;
    out.peak = 0.0;
    for (var j = 0u; j < m; j++) {
        let top = max(layer - f32(j) / fine, 0.0);
        let value = column[j].x;
        var a: f32;
        var at: f32;
        if (kind == NOISE_CLASSIC) {
            a = alpha_fit(value, top, d);
            at = top;
        } else {
            a = strand_alpha(value, column[j].y, slab_floor(top, fine), d);
            at = slab_centre(top, fine);
        }
        a = slab_alpha(a, reference_shells, fine);
        out.peak = max(out.peak, a);
        a = a * through;
        out.alpha += a;
        out.layer += a * at;
        through -= a;
    }
    if (out.alpha > 0.0) {
        out.layer = out.layer / out.alpha;
    } else {
        out.layer = layer;
    }
    return out;
}

// How far, in the fur's UV, the view ray moves across the surface per unit of layer it
// descends below a shell fragment (furbake_technique::reference::slab_drift): the UV's
// gradient in the surface from the screen-space derivatives (Schüler 2006) applied to
// strand - v (strand.n) / (v.n), with v.n at least MIN_DRIFT_COS.
fn slab_drift(v: vec3<f32>, n: vec3<f32>, strand: vec3<f32>, dp_dx: vec3<f32>, dp_dy: vec3<f32>,
              duv_dx: vec2<f32>, duv_dy: vec2<f32>) -> vec2<f32> {
    let dp_dy_perp = cross(dp_dy, n);
    let dp_dx_perp = cross(n, dp_dx);
    let det = dot(dp_dx, dp_dy_perp);
    if (abs(det) < 1e-20) {
        return vec2<f32>(0.0);
    }
    let grad_u = (dp_dy_perp * duv_dx.x + dp_dx_perp * duv_dy.x) / det;
    let grad_v = (dp_dy_perp * duv_dx.y + dp_dx_perp * duv_dy.y) / det;
    let w = strand - v * (dot(strand, n) / max(dot(v, n), MIN_DRIFT_COS));
    return vec2<f32>(dot(grad_u, w), dot(grad_v, w));
}

// A strands texel's distance to its strand's centre, in strand radii (FORMAT.md: R = strand
// height h, A = h * (1 - dist)); 1 (outside) where no strand is.
fn strand_dist(texel: vec4<f32>) -> f32 {
    let h = texel.r;
    return select(1.0, saturate(1.0 - texel.a / max(h, 1e-4)), h > 0.0);
}

// The column a shell fragment integrates (shell_slab_column): sub-slab j's texel read at
// uv + drift * j / (shells * m), where the view ray crosses the finer stack's shell j below;
// `texel` is the fragment's own (sub-slab 0). Explicit gradients (the fragment's own UV's):
// the reads may sit in non-uniform control flow.
fn slab_column(noise: texture_2d<f32>, noise_sampler: sampler, uv: vec2<f32>, drift: vec2<f32>,
               duv_dx: vec2<f32>, duv_dy: vec2<f32>, texel: vec4<f32>, kind: u32,
               reference_shells: f32, shells: f32) -> array<vec2<f32>, MAX_SLAB_SAMPLES> {
    var column: array<vec2<f32>, MAX_SLAB_SAMPLES>;
    column[0] = vec2<f32>(texel.r, strand_dist(texel));
    if (kind == NOISE_CLASSIC) {
        return column;
    }
    let m = slab_samples(reference_shells, shells);
    let fine = shells * f32(m);
    for (var j = 1u; j < m; j++) {
        let t = textureSampleGrad(noise, noise_sampler, uv + drift * (f32(j) / fine), duv_dx,
                                  duv_dy);
        column[j] = vec2<f32>(t.r, strand_dist(t));
    }
    return column;
}

// What a fur fragment shows: the one account of coverage that the viewer's fs_fur and the
// engine ports' fragment shaders call.
struct Coverage {
    // The opacity to blend with.
    alpha: f32,
    // What an alpha test compares with its cutoff: a shell passes where one of the authored
    // stack's shells in its slab would (Slab::peak), so its coverage does not grow with
    // thicker slabs.
    test_alpha: f32,
    // The layer the fragment is shaded at.
    layer: f32,
    // Per-strand albedo variation (strands: taller strands catch more light), 1 otherwise.
    tint: f32,
}

// A shell stands for its slab of the fur volume (shell_slab: the opacity of the slab's column
// at this texel, shaded at its opacity-weighted mean layer); a fin for the strands on its
// edge, at its own layer, weighted towards the silhouette. `texel`: the noise texture (FORMAT.md:
// R = noise value or strand height h, A = h * (1 - dist)); `d`: density times the density
// factor; `v`: to the viewer; `edge_normal`: the fin's (the surface normal).
fn fur_coverage(kind: u32, texel: vec4<f32>, column: array<vec2<f32>, MAX_SLAB_SAMPLES>,
                is_fin: bool, layer: f32, d: f32, reference_shells: f32, shells: f32,
                v: vec3<f32>, edge_normal: vec3<f32>, fin_power: f32) -> Coverage {
    var c: Coverage;
    let h = texel.r;
    let dist = strand_dist(texel);
    c.layer = layer;
    c.tint = 1.0;
    if (is_fin) {
        if (kind == NOISE_CLASSIC) {
            c.alpha = alpha_fit(texel.r, layer, d);
        } else {
            c.alpha = strand_alpha(h, dist, layer, d);
        }
        c.alpha = c.alpha * fin_weight(v, edge_normal, fin_power);
        c.test_alpha = c.alpha;
    } else {
        let slab = shell_slab_column(kind, column, layer, d, reference_shells, shells);
        c.alpha = slab.alpha;
        c.layer = slab.layer;
        c.test_alpha = slab.peak;
    }
    if (kind != NOISE_CLASSIC) {
        c.tint = 0.8 + 0.4 * h;
    }
    return c;
}

// ---- motion ------------------------------------------------------------------------------

// gravity(l) = l^3 * down * g
fn gravity(l: f32, down: vec3<f32>, g: f32) -> vec3<f32> {
    return l * l * l * down * g;
}

// movement(l) = l^3 * m
fn movement(l: f32, m: vec3<f32>) -> vec3<f32> {
    return l * l * l * m;
}

// The wind's gust factor at phase 2 pi gust_hz t: two incommensurate sines, in [0.4, 1].
fn wind_gust(phase: f32) -> f32 {
    return 0.7 + 0.3 * (0.6 * sin(phase) + 0.4 * sin(2.3 * phase + 1.3));
}

// The wind's turbulence at object-space point p: a product of two travelling sines over eddies
// of size `scale`, in [-0.3, 0.3]; none when scale <= 0.
fn wind_turbulence(p: vec3<f32>, phase: f32, scale: f32) -> f32 {
    if (scale <= 0.0) {
        return 0.0;
    }
    let q = p / scale;
    return 0.3 * sin(dot(q, vec3<f32>(1.0, 0.6, 1.7)) + phase)
        * sin(dot(q, vec3<f32>(-0.8, 1.3, 0.5)) - 1.3 * phase + 2.1);
}

// wind(l) = l^3 * dir * strength * (gust + turbulence): deterministic in the time t (s), the
// same for every shell of the strand rooted at p, and bounded (|factor| <= 1.3), so it adds to
// gravity and movement before bound_offset.
fn wind(l: f32, p: vec3<f32>, t: f32, dir: vec3<f32>, strength: f32, gust_hz: f32,
        turbulence_scale: f32) -> vec3<f32> {
    let phase = 2.0 * PI * gust_hz * t;
    let f = wind_gust(phase) + wind_turbulence(p, phase, turbulence_scale);
    return l * l * l * dir * (strength * f);
}

// The baked shell vertex at growth g: the strand shown at g times its length, the same layers
// spread over the shorter height (g outside [0, 1] is clamped below at 0).
fn grow(position: vec3<f32>, dir: vec3<f32>, fur_length: f32, l: f32, growth: f32) -> vec3<f32> {
    return position - dir * (fur_length * l * (1.0 - max(growth, 0.0)));
}

// The movement offset m from the (spring-filtered) object velocity: opposite to the motion,
// scaled, with the per-axis flips.
fn movement_offset(velocity: vec3<f32>, scale: f32, flip: vec3<f32>) -> vec3<f32> {
    return -velocity * scale * flip;
}

// Bounds a displacement so the tip never crosses the skin: the component along -dir is
// clamped so the point stays MIN_HEIGHT_FRACTION of its height above the root's tangent
// plane, then the length is capped at BEND_CAP * height (scaling down keeps the first bound).
fn bound_offset(offset: vec3<f32>, dir: vec3<f32>, height: f32) -> vec3<f32> {
    var o = offset;
    let along = dot(o, dir);
    let min_along = -(1.0 - MIN_HEIGHT_FRACTION) * height;
    if (along < min_along) {
        o = o + dir * (min_along - along);
    }
    let len = length(o);
    let cap = BEND_CAP * height;
    if (len > cap) {
        o = o * (cap / len);
    }
    return o;
}

// The displaced shell vertex. `position` is the baked (extruded) position, `dir` the unit
// extrusion direction (_FUR_DIRECTION), `fur_length` the total length, `l` the layer. With
// `preserve`, the strand is bent about its root (the point keeps its distance
// fur_length * l from the root) instead of being stretched by the offset.
fn displace(position: vec3<f32>, dir: vec3<f32>, fur_length: f32, l: f32, offset: vec3<f32>,
            preserve: bool) -> vec3<f32> {
    let height = fur_length * l;
    let o = bound_offset(offset, dir, height);
    let root = position - dir * height;
    let s = dir * height + o;
    let bent = root + normalize(s) * height;
    let moved = select(position + o, bent, preserve);
    return select(moved, position, height <= 0.0);
}

// Strand tangent at layer l: the derivative along the strand of
// root + dir * fur_length * l + l^3 * tip_offset, normalised. tip_offset is the unbounded
// gravity + movement at l = 1.
fn strand_tangent(dir: vec3<f32>, fur_length: f32, l: f32, tip_offset: vec3<f32>) -> vec3<f32> {
    return normalize(dir * fur_length + 3.0 * l * l * tip_offset);
}

// ---- skinning ----------------------------------------------------------------------------

// Linear blend skinning: the weighted sum of four joints' matrices.
fn blend_joints(m0: mat4x4<f32>, m1: mat4x4<f32>, m2: mat4x4<f32>, m3: mat4x4<f32>,
                w: vec4<f32>) -> mat4x4<f32> {
    return m0 * w.x + m1 * w.y + m2 * w.z + m3 * w.w;
}

// A shell vertex carried by a skinning matrix `skin` (bind space to world).
struct Skinned {
    // skin * POSITION: the skinned root plus the skinned extrusion (skinning is linear, so
    // the shell stays on its strand).
    position: vec3<f32>,
    // Unit skinned extrusion direction, and how much the skin scales it: the fur's
    // world-space length is fur_length * stretch.
    direction: vec3<f32>,
    stretch: f32,
    // Unit shading normal, transformed by the cofactor matrix (exact for any invertible
    // linear part, no inverse needed).
    normal: vec3<f32>,
    // Velocity of the strand's root from the blended lag matrix (the spring-filtered rate of
    // change of the skinning matrix).
    velocity: vec3<f32>,
}

fn skin_shell(position: vec3<f32>, normal: vec3<f32>, direction: vec3<f32>, fur_length: f32,
              layer: f32, skin: mat4x4<f32>, lag: mat4x4<f32>) -> Skinned {
    var out: Skinned;
    out.position = (skin * vec4<f32>(position, 1.0)).xyz;
    let d = (skin * vec4<f32>(direction, 0.0)).xyz;
    out.stretch = length(d);
    out.direction = d / max(out.stretch, 1e-20);
    let c0 = skin[0].xyz;
    let c1 = skin[1].xyz;
    let c2 = skin[2].xyz;
    let cof = mat3x3<f32>(cross(c1, c2), cross(c2, c0), cross(c0, c1));
    // A mirroring skin (negative determinant) flips the cofactor: flip it back.
    let det_sign = select(1.0, -1.0, dot(c0, cross(c1, c2)) < 0.0);
    out.normal = normalize(cof * normal * det_sign);
    let root = position - direction * fur_length * layer;
    out.velocity = (lag * vec4<f32>(root, 1.0)).xyz;
    return out;
}

// ---- fins --------------------------------------------------------------------------------

// A fin's opacity weight: 1 where the fin's edge normal is perpendicular to the view (the
// silhouette), falling to 0 where the edge faces the viewer: (1 - |V.N|)^power.
fn fin_weight(v: vec3<f32>, edge_normal: vec3<f32>, power: f32) -> f32 {
    return pow(saturate(1.0 - abs(dot(v, edge_normal))), power);
}

// ---- lighting ----------------------------------------------------------------------------

// Back-light translucency (a Fresnel-like subsurface term).
fn back_sss(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, distortion: f32, intensity: f32) -> f32 {
    let back_dir = n * distortion + l;
    let back = clamp(1.0 - dot(v, back_dir), 0.0, 1.0);
    return saturate(back * intensity);
}

// Root shadow on the albedo: lerp(shadow * base, base, l * range).
fn root_shadow(base: vec3<f32>, shadow: vec3<f32>, l: f32, range: f32) -> vec3<f32> {
    let a = shadow * base;
    return a + (base - a) * (l * range);
}

// Layer occlusion of the ambient: l^2.2 + 0.04 (pow(0, y) is guarded: it is exp2(y*log2(0))).
fn occlusion(l: f32) -> f32 {
    if (l <= 0.0) {
        return 0.04;
    }
    return pow(l, 2.2) + 0.04;
}

// lerp(shadow * sh, sh, occlusion(l) * range)
fn occluded_ambient(sh: vec3<f32>, shadow: vec3<f32>, l: f32, range: f32) -> vec3<f32> {
    let a = shadow * sh;
    return a + (sh - a) * (occlusion(l) * range);
}

// max(0, 0.03 * base + ambient_sh)
fn ibl_diffuse(base: vec3<f32>, ambient_sh: vec3<f32>) -> vec3<f32> {
    return max(vec3<f32>(0.0), 0.03 * base + ambient_sh);
}

// Order-2 real spherical harmonics (9 coefficients) at unit direction n. The coefficients are
// pre-convolved with the cosine lobe and divided by pi on the CPU
// (furbake_viewer::reference::Sh9), so this returns the diffuse ambient colour directly.
fn sh_eval(sh: array<vec4<f32>, 9>, n: vec3<f32>) -> vec3<f32> {
    var r = sh[0].xyz * 0.282095;
    r += sh[1].xyz * (0.488603 * n.y);
    r += sh[2].xyz * (0.488603 * n.z);
    r += sh[3].xyz * (0.488603 * n.x);
    r += sh[4].xyz * (1.092548 * n.x * n.y);
    r += sh[5].xyz * (1.092548 * n.y * n.z);
    r += sh[6].xyz * (0.315392 * (3.0 * n.z * n.z - 1.0));
    r += sh[7].xyz * (1.092548 * n.x * n.z);
    r += sh[8].xyz * (0.546274 * (n.x * n.x - n.y * n.y));
    return r;
}

// Blinn-Phong-equivalent exponent of a roughness (alpha = roughness^2).
fn spec_exponent(roughness: f32) -> f32 {
    let a = max(roughness * roughness, 0.03);
    return 2.0 / (a * a) - 2.0;
}

// Normalised Kajiya-Kay strand specular (without the N.L factor). The tangent is shifted along
// the normal by `shift` (the primary highlight sits off the strand's mirror cone). The lobe
// sin(t,h)^p is one-dimensional (an angle off the highlight cone), and its integral over that
// angle is about sqrt(2 pi / p): the factor sqrt((p + 2) / (2 pi)) keeps the integral near 1
// at every roughness, so sharpening the highlight does not add energy.
fn hair_specular(t: vec3<f32>, n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, shift: f32,
                 roughness: f32) -> f32 {
    let ts = normalize(t + n * shift);
    let h = normalize(l + v);
    let th = dot(ts, h);
    let sin_th = sqrt(max(1.0 - th * th, 0.0));
    let p = spec_exponent(roughness);
    return sqrt((p + 2.0) / (2.0 * PI)) * pow(max(sin_th, 1e-6), p);
}

// GGX / Smith (Schlick-GGX, k = (r+1)^2/8) / Schlick-Fresnel specular BRDF for the skin,
// without the N.L factor, for a dielectric with reflectance f0.
fn ggx_specular(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, roughness: f32, f0: f32) -> f32 {
    let h = normalize(l + v);
    let nol = max(dot(n, l), 1e-4);
    let nov = max(dot(n, v), 1e-4);
    let noh = max(dot(n, h), 0.0);
    let voh = max(dot(v, h), 0.0);
    let a = max(roughness * roughness, 1e-3);
    let a2 = a * a;
    let dd = noh * noh * (a2 - 1.0) + 1.0;
    let d = a2 / (PI * dd * dd);
    let k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
    let g = (nol / (nol * (1.0 - k) + k)) * (nov / (nov * (1.0 - k) + k));
    let f = f0 + (1.0 - f0) * pow(1.0 - voh, 5.0);
    return d * g * f / (4.0 * nol * nov);
}

// Narkowicz's fit of the ACES filmic curve, on linear colour.
fn tonemap_aces(x: vec3<f32>) -> vec3<f32> {
    return saturate((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14));
}

// The fur's linear colour before tone mapping. n normal, v to viewer, l to light, t strand
// tangent, layer in [0, 1], ambient_sh = SH(n), tint the per-strand albedo variation.
// Every term of the technique; the direct terms (diffuse, back SSS, specular) are multiplied
// by N.L as the technique says. The SH ambient is not: it is the environment's own
// cosine-convolved irradiance, and multiplying it by the sun's N.L would black out the
// unlit side.
fn shade_fur(p: FurParams, n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, t: vec3<f32>, layer: f32,
             light_colour: vec3<f32>, ambient_sh: vec3<f32>, tint: f32) -> vec3<f32> {
    let base = root_shadow(p.base_colour * tint, p.shadow_colour, layer, p.shadow_range);
    let ndl = saturate(dot(n, l));
    let sss = back_sss(n, l, v, p.sss_distortion, p.sss_intensity);
    let spec = p.specular_strength * hair_specular(t, n, v, l, p.specular_shift, p.roughness);
    // The specular weight is taken from the diffuse so reflectance stays <= 1. The highlight
    // is the fibre's colour (docs/technique.md "Strand specular").
    let direct = base * (1.0 - p.specular_strength + sss + spec);
    let sh_result = occluded_ambient(ambient_sh, p.shadow_colour, layer, p.shadow_range);
    let ambient = ibl_diffuse(base, sh_result) * base;
    return direct * light_colour * ndl + ambient;
}

// The skin's linear colour: Lambert + GGX under the sun, the technique's root-shadowed albedo
// (layer 0) and occluded SH ambient.
fn shade_skin(p: FurParams, n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, light_colour: vec3<f32>,
              ambient_sh: vec3<f32>) -> vec3<f32> {
    let base = root_shadow(p.base_colour, p.shadow_colour, 0.0, p.shadow_range);
    let ndl = saturate(dot(n, l));
    let spec = ggx_specular(n, v, l, p.roughness, 0.04);
    let sh_result = occluded_ambient(ambient_sh, p.shadow_colour, 0.0, p.shadow_range);
    let ambient = ibl_diffuse(base, sh_result) * base;
    return (base * 0.96 + vec3<f32>(spec)) * light_colour * ndl + ambient;
}
