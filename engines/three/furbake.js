// furbake for three.js: the runtime half of furbake's shell fur (motion and lighting) as a
// material that extends MeshStandardMaterial.
//
//   import { applyFur } from 'furbake-three';
//   const gltf = await new GLTFLoader().loadAsync('fox_fur.glb');
//   (a `--compress` bake needs `.setMeshoptDecoder(MeshoptDecoder)` on the loader, from
//   three/addons/libs/meshopt_decoder.module.js)
//   scene.add(gltf.scene);
//   const fur = applyFur(gltf.scene, { gltf });      // every fur primitive under the root
//   // each frame: mixer.update(dt); fur.update(dt); renderer.render(scene, camera);
//
// It ports furbake's shader (crates/furbake-technique/src/fur_functions.wgsl and the viewer's render/fur.wgsl)
// function for function; the formulas are the technique's (crates/furbake-technique/src/
// reference/, docs/technique.md) and every name in the file is FORMAT.md's. A fur
// primitive is found by its material's extras (`userData.furbake`), never by a mesh or node
// name. Version 2 (FORMAT.md "Version 2"): one fur primitive per furry surface, appended to the
// surface's own glTF mesh; its record is that mesh's `extras.furbake.primitives` entry, its
// colour its skin's material (base colour factor × COLOR_1 × texture at TEXCOORD_3). Version 1 files
// (one skin + one fur primitive, the colour `shader_defaults.base_colour`) are still read.

import {
  BufferAttribute, BufferGeometry, Color, DataTexture, FloatType, LightProbe, LinearFilter, LinearSRGBColorSpace,
  MeshDepthMaterial, MeshDistanceMaterial, MeshStandardMaterial, NoColorSpace, NormalBlending, DoubleSide, FrontSide, RepeatWrapping, RGBAFormat, ShaderChunk,
  CustomToneMapping, Matrix4, Vector3,
} from 'three';

/** The newest FORMAT.md version this module was written against. */
export const FORMAT_VERSION = 3;

// Every parameter name and default, and every constant the port shares with the viewer, come
// from technique.js, generated from crates/furbake-technique (its parameter table and
// constants) and checked by that crate's tests: nothing here types them again.
import {
  PARAMS, MAX_SHELL_SPACING_PX, LOD_HYSTERESIS, SPRING_HZ, SPRING_DAMPING_RATIO, SPRING_MAX_SUBSTEP,
  SPRING_MAX_SUBSTEPS, FIN_MODES, BLEND_MODES, GLSL_DEFINES, DEFAULT_FIN_POWER, SHADOW_COVERAGE_CUTOFF, SUN_AZIMUTH_DEG,
  SUN_ELEVATION_DEG, SUN_RADIANCE,
} from './technique.js';

/**
 * Every runtime parameter of the technique under its FORMAT.md `shader_defaults` name, with its
 * type, the value used when a file lacks it, and the range the viewer's panel offers
 * (technique.js).
 */
export { PARAMS, MAX_SHELL_SPACING_PX, LOD_HYSTERESIS };
export * as technique from './technique.js';

// Every name of the file (attributes, extras key, materials, noise kinds) comes from format.js,
// generated from furbake_core::format (the FORMAT.md mirror) and checked by that crate's tests.
import {
  ATTRIBUTES, V1_ATTRIBUTES, EXTRAS_KEY, SKIN_MATERIAL, FUR_MATERIAL, NOISE_KINDS,
} from './format.js';

export * as format from './format.js';

/**
 * The name three's GLTFLoader gives a glTF attribute: TEXCOORD_0 'uv', TEXCOORD_n 'uv<n>',
 * COLOR_0 'color', JOINTS_0 'skinIndex', WEIGHTS_0 'skinWeight', any other (POSITION, COLOR_1,
 * custom `_FUR`) lower-case ('position', 'color_1', '_fur').
 */
export function threeAttributeName(gltfName) {
  if (gltfName.startsWith('TEXCOORD_')) {
    const n = gltfName.slice('TEXCOORD_'.length);
    return n === '0' ? 'uv' : `uv${n}`;
  }
  if (gltfName === ATTRIBUTES.COLOR_0) return 'color';
  if (gltfName === ATTRIBUTES.JOINTS_0) return 'skinIndex';
  if (gltfName === ATTRIBUTES.WEIGHTS_0) return 'skinWeight';
  return gltfName.toLowerCase();
}

const threeNames = (names) => Object.fromEntries(Object.entries(names).map(([k, n]) => [k, threeAttributeName(n)]));
/** format.js's ATTRIBUTES and V1_ATTRIBUTES under the names three gives them (`uv1`, `_fur`). */
export const THREE_ATTRIBUTES = threeNames(ATTRIBUTES);
export const THREE_V1_ATTRIBUTES = threeNames(V1_ATTRIBUTES);
const A = THREE_ATTRIBUTES;
const A1 = THREE_V1_ATTRIBUTES;

// ---- GLSL: fur_functions.wgsl, function for function ---------------------------------------

const GLSL_FUNCTIONS = /* glsl */`
${GLSL_DEFINES}${Object.entries(PARAMS).map(([name, p]) => `uniform ${p.type === 'f' ? 'float' : 'vec3'} fb_${name};`).join('\n')}

float fb_alpha_fit(float n, float l, float d) {
  return saturate((n * 2.0 - (l * l + l * n * 5.0)) * d) * n;
}
// A shell's opacity as its slab of the fur volume authored at reference_shells (FORMAT.md
// reference_shells; furbake_technique::reference::slab_alpha).
float fb_slab_alpha(float alpha, float referenceShells, float shells) {
  if (referenceShells == shells) return alpha;
  float through = 1.0 - saturate(alpha);
  if (through <= 0.0) return 1.0;
  return 1.0 - pow(through, referenceShells / max(shells, 1e-6));
}
// The centre and the floor of a shell's slab in a stack of shells (technique::slab_centre,
// technique::slab_floor).
float fb_slab_centre(float layer, float shells) { return max(layer - 0.5 / max(shells, 1e-6), 0.0); }
float fb_slab_floor(float layer, float shells) { return max(layer - 1.0 / max(shells, 1e-6), 0.0); }
float fb_strand_alpha(float h, float dist, float l, float d) {
  if (h <= 0.0 || l >= h) return 0.0;
  float reach = 1.0 - l / h;
  return saturate((reach - dist / max(d, 1e-4)) / FB_STRAND_EDGE);
}
// The sub-slabs a shell integrates its slab in, ceil(reference_shells / shells) in
// 1..=MAX_SLAB_SAMPLES (technique::slab_samples).
int fb_slab_samples(float referenceShells, float shells) {
  return int(clamp(ceil(referenceShells / max(shells, 1e-6) - 1e-3), 1.0, float(FB_MAX_SLAB_SAMPLES)));
}
// A shell integrates its slab's column top down in sub-slabs, each a shell of the finer stack;
// x: the column's opacity, y: its opacity-weighted mean layer, z: the largest sub-slab opacity,
// what an alpha test compares with its cutoff (technique::shell_slab_column). column[j]: sub-slab
// j's (value, dist): strands: value = strand height; classic: value = noise value (dist unused).
vec3 fb_shell_slab_column(bool strands, vec2 column[FB_MAX_SLAB_SAMPLES], float layer, float d, float referenceShells, float shells) {
  // A classic shell is the sheet of its own layer: one sample.
  int m = strands ? fb_slab_samples(referenceShells, shells) : 1;
  float fine = shells * float(m);
  float through = 1.0;
  float alpha = 0.0;
  float weighted = 0.0;
  float peak = 0.0;
  for (int j = 0; j < FB_MAX_SLAB_SAMPLES; j++) {
    if (j >= m) break;
    float top = max(layer - float(j) / fine, 0.0);
    float value = column[j].x;
    float a = strands ? fb_strand_alpha(value, column[j].y, fb_slab_floor(top, fine), d) : fb_alpha_fit(value, top, d);
    float at = strands ? fb_slab_centre(top, fine) : top;
    a = fb_slab_alpha(a, referenceShells, fine);
    peak = max(peak, a);
    a *= through;
    alpha += a;
    weighted += a * at;
    through -= a;
  }
  return vec3(alpha, alpha > 0.0 ? weighted / alpha : layer, peak);
}
// Every sub-slab at one texel (technique::shell_slab).
vec3 fb_shell_slab(bool strands, float value, float dist, float layer, float d, float referenceShells, float shells) {
  vec2 column[FB_MAX_SLAB_SAMPLES];
  for (int j = 0; j < FB_MAX_SLAB_SAMPLES; j++) column[j] = vec2(value, dist);
  return fb_shell_slab_column(strands, column, layer, d, referenceShells, shells);
}
// How far, in the fur's UV, the view ray moves across the surface per unit of layer it descends
// below a shell fragment (technique::slab_drift), from the screen-space derivatives.
vec2 fb_slab_drift(vec3 v, vec3 n, vec3 strand, vec3 dp_dx, vec3 dp_dy, vec2 duv_dx, vec2 duv_dy) {
  vec3 dp_dy_perp = cross(dp_dy, n);
  vec3 dp_dx_perp = cross(n, dp_dx);
  float det = dot(dp_dx, dp_dy_perp);
  if (abs(det) < 1e-20) return vec2(0.0);
  vec3 grad_u = (dp_dy_perp * duv_dx.x + dp_dx_perp * duv_dy.x) / det;
  vec3 grad_v = (dp_dy_perp * duv_dx.y + dp_dx_perp * duv_dy.y) / det;
  vec3 w = strand - v * (dot(strand, n) / max(dot(v, n), FB_MIN_DRIFT_COS));
  return vec2(dot(grad_u, w), dot(grad_v, w));
}
// A strands texel's distance to its strand's centre in strand radii (FORMAT.md: R = strand
// height h, A = h * (1 - dist)); 1 where no strand is (fur_functions.wgsl strand_dist).
float fb_strand_dist(vec4 texel) {
  return texel.r > 0.0 ? saturate(1.0 - texel.a / max(texel.r, 1e-4)) : 1.0;
}
vec3 fb_gravity(float l, vec3 down, float g) { return l * l * l * down * g; }
vec3 fb_movement(float l, vec3 m) { return l * l * l * m; }
vec3 fb_movement_offset(vec3 velocity, float scale, vec3 flip) { return -velocity * scale * flip; }
// Wind (technique::wind_gust, wind_turbulence, wind; docs/technique.md "Wind").
float fb_wind_gust(float phase) { return 0.7 + 0.3 * (0.6 * sin(phase) + 0.4 * sin(2.3 * phase + 1.3)); }
float fb_wind_turbulence(vec3 p, float phase, float scale) {
  if (scale <= 0.0) return 0.0;
  vec3 q = p / scale;
  return 0.3 * sin(dot(q, vec3(1.0, 0.6, 1.7)) + phase) * sin(dot(q, vec3(-0.8, 1.3, 0.5)) - 1.3 * phase + 2.1);
}
vec3 fb_wind(float l, vec3 p, float t, vec3 dir, float strength, float gust_hz, float turbulence_scale) {
  float phase = 2.0 * PI * gust_hz * t;
  float f = fb_wind_gust(phase) + fb_wind_turbulence(p, phase, turbulence_scale);
  return l * l * l * dir * (strength * f);
}
// The baked shell vertex at a growth (technique::grow; docs/technique.md "Growth").
vec3 fb_grow(vec3 position, vec3 dir, float fur_length, float l, float growth) {
  return position - dir * (fur_length * l * (1.0 - max(growth, 0.0)));
}
vec3 fb_bound_offset(vec3 offset, vec3 dir, float height) {
  vec3 o = offset;
  float along = dot(o, dir);
  float min_along = -(1.0 - FB_MIN_HEIGHT_FRACTION) * height;
  if (along < min_along) o = o + dir * (min_along - along);
  float len = length(o);
  float cap = FB_BEND_CAP * height;
  if (len > cap) o = o * (cap / len);
  return o;
}
vec3 fb_displace(vec3 position, vec3 dir, float fur_length, float l, vec3 offset, bool preserve) {
  float height = fur_length * l;
  if (height <= 0.0) return position;
  vec3 o = fb_bound_offset(offset, dir, height);
  if (!preserve) return position + o;
  vec3 root = position - dir * height;
  vec3 s = dir * height + o;
  return root + normalize(s) * height;
}
vec3 fb_strand_tangent(vec3 dir, float fur_length, float l, vec3 tip_offset) {
  return normalize(dir * fur_length + 3.0 * l * l * tip_offset);
}
float fb_fin_weight(vec3 v, vec3 edge_normal, float power) {
  return pow(saturate(1.0 - abs(dot(v, edge_normal))), power);
}
float fb_back_sss(vec3 n, vec3 l, vec3 v, float distortion, float intensity) {
  vec3 back_dir = n * distortion + l;
  float back = clamp(1.0 - dot(v, back_dir), 0.0, 1.0);
  return saturate(back * intensity);
}
vec3 fb_root_shadow(vec3 base, vec3 shadow, float l, float range) {
  vec3 a = shadow * base;
  return a + (base - a) * (l * range);
}
float fb_occlusion(float l) {
  if (l <= 0.0) return 0.04;
  return pow(l, 2.2) + 0.04;
}
vec3 fb_occluded_ambient(vec3 sh, vec3 shadow, float l, float range) {
  vec3 a = shadow * sh;
  return a + (sh - a) * (fb_occlusion(l) * range);
}
vec3 fb_ibl_diffuse(vec3 base, vec3 ambient_sh) { return max(vec3(0.0), 0.03 * base + ambient_sh); }
float fb_spec_exponent(float roughness) {
  float a = max(roughness * roughness, 0.03);
  return 2.0 / (a * a) - 2.0;
}
float fb_hair_specular(vec3 t, vec3 n, vec3 v, vec3 l, float shift, float roughness) {
  vec3 ts = normalize(t + n * shift);
  vec3 h = normalize(l + v);
  float th = dot(ts, h);
  float sin_th = sqrt(max(1.0 - th * th, 0.0));
  float p = fb_spec_exponent(roughness);
  return sqrt((p + 2.0) / (2.0 * PI)) * pow(max(sin_th, 1e-6), p);
}
float fb_ggx_specular(vec3 n, vec3 v, vec3 l, float roughness, float f0) {
  vec3 h = normalize(l + v);
  float nol = max(dot(n, l), 1e-4);
  float nov = max(dot(n, v), 1e-4);
  float noh = max(dot(n, h), 0.0);
  float voh = max(dot(v, h), 0.0);
  float a = max(roughness * roughness, 1e-3);
  float a2 = a * a;
  float dd = noh * noh * (a2 - 1.0) + 1.0;
  float d = a2 / (PI * dd * dd);
  float k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
  float g = (nol / (nol * (1.0 - k) + k)) * (nov / (nov * (1.0 - k) + k));
  float f = f0 + (1.0 - f0) * pow(1.0 - voh, 5.0);
  return d * g * f / (4.0 * nol * nov);
}
// shade_fur / shade_skin split into the per-light (direct) term and the ambient, so any number
// of three.js lights can be summed. base: the root-shadowed albedo.
vec3 fb_direct(vec3 base, vec3 n, vec3 v, vec3 l, vec3 t, vec3 light_colour) {
  float ndl = saturate(dot(n, l));
#ifdef FB_SKIN
  float spec = fb_ggx_specular(n, v, l, fb_roughness, 0.04);
  return (base * 0.96 + vec3(spec)) * light_colour * ndl;
#else
  float sss = fb_back_sss(n, l, v, fb_sss_distortion, fb_sss_intensity);
  float spec = fb_specular_strength * fb_hair_specular(t, n, v, l, fb_specular_shift, fb_roughness);
  vec3 direct = base * (1.0 - fb_specular_strength + sss + spec);
  return direct * light_colour * ndl;
#endif
}
vec3 fb_ambient(vec3 base, vec3 ambient_sh, float layer) {
  vec3 sh_result = fb_occluded_ambient(ambient_sh, fb_shadow_colour, layer, fb_shadow_range);
  return fb_ibl_diffuse(base, sh_result) * base;
}
`;

/** The GLSL library above as the material compiles it, after three's `common` chunk (which
 * gives it PI and saturate): what tests/three/conformance.mjs evaluates against the technique's
 * CPU reference. */
export { GLSL_FUNCTIONS };

const GLSL_VERTEX_PARS = /* glsl */`
uniform float fb_fur_length;
uniform float fb_world_scale;
uniform vec3 fb_down;
uniform vec3 fb_object_velocity;
// The wind's clock (s): applyFur's update(dt) advances it, setTime(t) sets it.
uniform float fb_time;
uniform mat4 fb_world_to_local;
uniform int fb_fin_mode;
#ifdef FB_V2
// Versions 2 and 3: _FUR = the unit fur direction (version 2's VEC4 also holds a copy of the
// layer in w, unread); the layer is TEXCOORD_1.x; TEXCOORD_2 = (length, density factor).
attribute vec3 ${A.FUR};
#ifndef USE_UV2
attribute vec2 ${A.FUR_FACTORS};
#endif
#else
attribute vec3 ${A1.FUR_DIRECTION};
#ifdef FB_LAYER_ATTRIBUTE
attribute float ${A1.LAYER};
#endif
#ifdef FB_MASK
attribute vec2 ${A1.FUR_MASK};
#endif
#endif
#ifndef USE_UV1
attribute vec2 ${A.TEXCOORD_1};
#endif
#ifdef FB_SKIN_COLOUR
// COLOR_1: the skin's COLOR_0 at the root.
attribute vec4 ${A.SKIN_COLOUR};
varying vec3 vFbSkinColour;
#endif
#if defined(USE_SKINNING) && defined(FB_LAG)
uniform highp sampler2D fb_lag_texture;
mat4 fb_lag_matrix(const in float i) {
  int size = textureSize(fb_lag_texture, 0).x;
  int j = int(i) * 4;
  int x = j % size;
  int y = j / size;
  return mat4(texelFetch(fb_lag_texture, ivec2(x, y), 0), texelFetch(fb_lag_texture, ivec2(x + 1, y), 0),
              texelFetch(fb_lag_texture, ivec2(x + 2, y), 0), texelFetch(fb_lag_texture, ivec2(x + 3, y), 0));
}
#endif
varying vec2 vFbUv;
varying float vFbLayer;
varying float vFbKind;
varying float vFbDensity;
varying vec3 vFbTangent;
varying vec3 vFbStrand;
`;

// After three's skinning: `transformed` is the skinned shell vertex in the mesh's space. The
// technique's motion is applied in world space (gravity's `down` is a world direction), then
// brought back, so everything after (projection, shadows, fog) is three's own.
const GLSL_VERTEX_MAIN = /* glsl */`
bool fbHidden = false;
#ifdef FB_SKIN_COLOUR
vFbSkinColour = ${A.SKIN_COLOUR}.rgb;
#endif
{
  float fbLengthScale = 1.0;
  float fbDensityScale = 1.0;
#ifdef FB_V2
  float fbL = ${A.TEXCOORD_1}.x;
  vec3 fbFurDir = ${A.FUR};
  fbLengthScale = ${A.FUR_FACTORS}.x;
  fbDensityScale = ${A.FUR_FACTORS}.y;
#else
#ifdef FB_LAYER_ATTRIBUTE
  float fbL = ${A1.LAYER};
#else
  float fbL = ${A.TEXCOORD_1}.x;
#endif
#ifdef FB_MASK
  fbLengthScale = ${A1.FUR_MASK}.x;
  fbDensityScale = ${A1.FUR_MASK}.y;
#endif
  vec3 fbFurDir = ${A1.FUR_DIRECTION};
#endif
  bool fbFin = ${A.TEXCOORD_1}.y > 0.5;
  vec3 fbDir = fbFurDir;
  vec3 fbVelocity = fb_object_velocity;
#ifdef USE_SKINNING
  mat4 fbSkin = bindMatrixInverse * (boneMatX * skinWeight.x + boneMatY * skinWeight.y
      + boneMatZ * skinWeight.z + boneMatW * skinWeight.w) * bindMatrix;
  fbDir = (fbSkin * vec4(fbDir, 0.0)).xyz;
#ifdef FB_LAG
  // The strand root's own velocity: the blended, spring-filtered rate of the bone matrices.
  mat4 fbLag = fb_lag_matrix(skinIndex.x) * skinWeight.x + fb_lag_matrix(skinIndex.y) * skinWeight.y
      + fb_lag_matrix(skinIndex.z) * skinWeight.z + fb_lag_matrix(skinIndex.w) * skinWeight.w;
  vec3 fbRoot = position - fbFurDir * fb_fur_length * fbLengthScale * fbL;
  vec3 fbRootRate = (fbLag * (bindMatrix * vec4(fbRoot, 1.0))).xyz;
  fbVelocity += (modelMatrix * bindMatrixInverse * vec4(fbRootRate, 0.0)).xyz;
#endif
#endif
  // An InstancedMesh (GLTFLoader's EXT_mesh_gpu_instancing): the instance's matrix places the
  // mesh before the node's, so the strand is displaced where this instance stands and
  // brought back into the mesh's space, where three's project_vertex applies it again.
#ifdef USE_INSTANCING
  mat4 fbModel = modelMatrix * instanceMatrix;
#else
  mat4 fbModel = modelMatrix;
#endif
  vec4 fbWorld = fbModel * vec4(transformed, 1.0);
  vec3 fbWorldDir = mat3(fbModel) * fbDir;
  float fbStretch = length(fbWorldDir);
  fbWorldDir = fbWorldDir / max(fbStretch, 1e-20);
  // Growth shortens the strand; it then droops, lags and blows in proportion, as a length mask.
  float fbGrowth = max(fb_growth, 0.0);
  float fbFullLength = fb_fur_length * fbStretch * fbLengthScale;
  float fbLength = fbFullLength * fbGrowth;
  vec3 fbGrown = fb_grow(fbWorld.xyz, fbWorldDir, fbFullLength, fbL, fbGrowth);
  vec3 fbM = fb_movement_offset(fbVelocity, fb_movement_scale, fb_movement_flip);
  float fbUnits = fbLengthScale * fbGrowth * fb_world_scale;
  // The wind varies over the strands' roots in the mesh's own space.
  vec3 fbStrandRoot = position - fbFurDir * fb_fur_length * fbLengthScale * fbL;
  vec3 fbWindL = fb_wind(fbL, fbStrandRoot, fb_time, fb_wind_direction, fb_wind_strength, fb_wind_gust_hz, fb_wind_turbulence_scale);
  vec3 fbWindTip = fb_wind(1.0, fbStrandRoot, fb_time, fb_wind_direction, fb_wind_strength, fb_wind_gust_hz, fb_wind_turbulence_scale);
  vec3 fbOffset = (fb_gravity(fbL, fb_down, fb_gravity_force) + fb_movement(fbL, fbM) + fbWindL) * fbUnits;
  vec3 fbTipOffset = (fb_gravity(1.0, fb_down, fb_gravity_force) + fb_movement(1.0, fbM) + fbWindTip) * fbUnits;
#ifdef FB_PRESERVE_LENGTH
  vec3 fbP = fb_displace(fbGrown, fbWorldDir, fbLength, fbL, fbOffset, true);
#else
  vec3 fbP = fb_displace(fbGrown, fbWorldDir, fbLength, fbL, fbOffset, false);
#endif
#ifdef USE_INSTANCING
  transformed = (inverse(instanceMatrix) * (fb_world_to_local * vec4(fbP, 1.0))).xyz;
#else
  transformed = (fb_world_to_local * vec4(fbP, 1.0)).xyz;
#endif
  vFbTangent = normalize((viewMatrix * vec4(fb_strand_tangent(fbWorldDir, fbLength, fbL, fbTipOffset), 0.0)).xyz);
  // The strand over its whole (grown) length, in view space: the shells' offset per layer.
  vFbStrand = (viewMatrix * vec4(fbWorldDir * fbLength, 0.0)).xyz;
  vFbUv = ${A.TEXCOORD_0};
  vFbLayer = fbL;
  vFbKind = ${A.TEXCOORD_1}.y;
  vFbDensity = fbDensityScale;
  // Fins off: hide the fins. Fins only: hide the shells (the skin, layer 0, stays). Growth 0:
  // hide the fur (its shells would lie on the skin).
  fbHidden = (fb_fin_mode == 0 && fbFin) || (fb_fin_mode == 2 && !fbFin && fbL > 0.0)
      || (fb_growth <= 0.0 && (fbFin || fbL > 0.0));
}
`;

const GLSL_FRAGMENT_PARS = /* glsl */`
uniform sampler2D fb_noise;
uniform float fb_lod_density;
uniform float fb_shells;
uniform float fb_reference_shells;
uniform float fb_alpha_cutoff;
uniform float fb_fin_power;
uniform int fb_fin_mode;
uniform float fb_use_material_colour;
uniform float fb_shadow_cutoff;
varying vec2 vFbUv;
varying float vFbLayer;
varying float vFbKind;
varying float vFbDensity;
varying vec3 vFbTangent;
varying vec3 vFbStrand;
#ifdef FB_SKIN_COLOUR
varying vec3 vFbSkinColour;
#endif
`;

// fs_fur's coverage, before any lighting (after three's map chunk: diffuseColor is the part's
// material colour, its factor times its base colour map, which for the fur is the skin's map
// sampled at TEXCOORD_3).
const GLSL_FRAGMENT_ALPHA = /* glsl */`
#ifdef FB_SKIN_COLOUR
// The skin's vertex colour, a factor of what its surface shows (FORMAT.md "Colour").
diffuseColor.rgb *= vFbSkinColour;
#endif
float fbAlpha = 1.0;
float fbTint = 1.0;
#ifdef FB_SKIN
float fbLayer = 0.0;
#else
float fbLayer = vFbLayer;
#endif
#ifndef FB_SKIN
{
  // Sampled before any branch (implicit derivatives need uniform control flow).
  vec4 fbTexel = texture2D(fb_noise, vFbUv);
  vec2 fbDuvDx = dFdx(vFbUv);
  vec2 fbDuvDy = dFdy(vFbUv);
#ifdef FB_SHADOW
  // A shadow map has no viewer: the column straight below.
  vec2 fbDrift = vec2(0.0);
#else
  vec2 fbDrift = fb_slab_drift(isOrthographic ? vec3(0.0, 0.0, 1.0) : normalize(vViewPosition),
      normalize(vNormal), vFbStrand, dFdx(-vViewPosition), dFdy(-vViewPosition), fbDuvDx, fbDuvDy);
#endif
  float fbD = fb_density * fb_lod_density * vFbDensity;
  bool fbShell = vFbKind <= 0.5;
  // What the alpha test compares: a shell passes where one of the authored stack's shells in
  // its slab would (fb_shell_slab's z).
  float fbTestAlpha = 0.0;
#ifdef FB_STRANDS
  // FORMAT.md: R = strand height h, A = h * (1 - dist), so dist = 1 - A / h.
  float fbH = fbTexel.r;
  float fbDist = fb_strand_dist(fbTexel);
  fbTint = 0.8 + 0.4 * fbH;
  bool fbStrands = true;
#else
  float fbH = fbTexel.r;
  float fbDist = 1.0;
  bool fbStrands = false;
#endif
  if (fbShell) {
    // A shell stands for its slab: the column's opacity, shaded at its mean layer.
    // Sub-slab j is read where the view ray crosses the finer stack's shell j below
    // (fur_functions.wgsl slab_column).
    vec2 fbColumn[FB_MAX_SLAB_SAMPLES];
    fbColumn[0] = vec2(fbH, fbDist);
    int fbM = fbStrands ? fb_slab_samples(fb_reference_shells, fb_shells) : 1;
    float fbFine = fb_shells * float(fbM);
    for (int j = 1; j < FB_MAX_SLAB_SAMPLES; j++) {
      if (j >= fbM) break;
      vec4 fbT = textureGrad(fb_noise, vFbUv + fbDrift * (float(j) / fbFine), fbDuvDx, fbDuvDy);
      fbColumn[j] = vec2(fbT.r, fb_strand_dist(fbT));
    }
    vec3 fbSlab = fb_shell_slab_column(fbStrands, fbColumn, vFbLayer, fbD, fb_reference_shells, fb_shells);
    fbAlpha = fbSlab.x;
    fbLayer = fbSlab.y;
    fbTestAlpha = fbSlab.z;
  } else {
    fbAlpha = fbStrands ? fb_strand_alpha(fbH, fbDist, vFbLayer, fbD) : fb_alpha_fit(fbH, vFbLayer, fbD);
  }
#ifdef FB_SHADOW
  // A shadow map has no viewer: a fin counts at full weight.
  if (vFbKind > 0.5) fbTestAlpha = fbAlpha;
#else
  vec3 fbV = isOrthographic ? vec3(0.0, 0.0, 1.0) : normalize(vViewPosition);
  if (vFbKind > 0.5) {
    fbAlpha *= fb_fin_weight(fbV, normalize(vNormal), fb_fin_power);
    fbTestAlpha = fbAlpha;
  }
  if (fb_fin_mode == 2 && fbAlpha >= 1.0 / 255.0) {
#ifdef FB_ALPHA_TEST
    gl_FragColor = vec4(1.0, 0.0, 1.0, 1.0);
#else
    gl_FragColor = vec4(1.0, 0.0, 1.0, fbAlpha);
#endif
    return;
  }
#endif
#if defined(FB_SHADOW)
  // A shadow map stores no partial coverage: a fragment casts where a strand covers it.
  if (fbTestAlpha < fb_shadow_cutoff) discard;
#elif defined(FB_ALPHA_TEST)
  if (fbTestAlpha < fb_alpha_cutoff) discard;
  fbAlpha = 1.0;
#else
  // Depth writes are on: an invisible fragment must not occlude the outer shells.
  if (fbAlpha < 1.0 / 255.0) discard;
#endif
}
#endif
`;

/**
 * The GLSL loop over three's direct lights of one kind (`NUM_${kind}_LIGHTS`), as three's own
 * lights_fragment_begin writes it: each light's `info` call fills `directLight`, and the
 * technique's `fb_direct` adds its term.
 */
function directLights(kind, type, one, list, info) {
  return `#if ( NUM_${kind}_LIGHTS > 0 )
	${type} ${one};
	#pragma unroll_loop_start
	for ( int i = 0; i < NUM_${kind}_LIGHTS; i ++ ) {
		${one} = ${list}[ i ];
		${info};
		fbDirect += fb_direct( fbBase, geometryNormal, geometryViewDir, directLight.direction, fbTangent, directLight.color * RECIPROCAL_PI );
	}
	#pragma unroll_loop_end
#endif`;
}

// In place of lights_fragment_begin: the technique's terms for every direct light three has,
// and three's ambient (ambient light, light probe, hemisphere lights; lights_fragment_maps adds
// the environment map). Lights are in view space, like the normal and the tangent: every term
// is a dot product, so the space does not matter. three's light colours carry a factor pi
// against furbake's (its Lambert is albedo / pi), so both are divided by pi: under the same
// lights a stock MeshStandardMaterial and this one agree on a matte surface.
const GLSL_LIGHTS = /* glsl */`
vec3 geometryPosition = - vViewPosition;
vec3 geometryViewDir = ( isOrthographic ) ? vec3( 0, 0, 1 ) : normalize( vViewPosition );
vec3 geometryClearcoatNormal = vec3( 0.0 );
// The interpolated normal, not flipped on back faces (the viewer draws the fur unculled and
// shades the far side's shells with their own normal).
vec3 geometryNormal = normalize( vNormal );
#ifdef FB_SKIN
// A double-sided skin shades its back faces with their own side (the viewer's fs_skin).
geometryNormal *= faceDirection;
#endif
// fbLayer: set by the alpha chunk (a strands shell shades at its slab's centre).
#ifdef FB_SKIN
vec3 fbTangent = geometryNormal;
#else
vec3 fbTangent = normalize( vFbTangent );
#endif
// The albedo: the material's colour (FORMAT.md v2 "Colour"), or base_colour (version 1 files,
// fur_colour_override, or base_colour set by the caller).
vec3 fbAlbedo = fb_use_material_colour > 0.5 ? diffuseColor.rgb : fb_base_colour;
vec3 fbBase = fb_root_shadow( fbAlbedo * fbTint, fb_shadow_colour, fbLayer, fb_shadow_range );
vec3 fbDirect = vec3( 0.0 );
IncidentLight directLight;
${directLights('DIR', 'DirectionalLight', 'directionalLight', 'directionalLights', 'getDirectionalLightInfo( directionalLight, directLight )')}
${directLights('POINT', 'PointLight', 'pointLight', 'pointLights', 'getPointLightInfo( pointLight, geometryPosition, directLight )')}
${directLights('SPOT', 'SpotLight', 'spotLight', 'spotLights', 'getSpotLightInfo( spotLight, geometryPosition, directLight )')}
vec3 iblIrradiance = vec3( 0.0 );
vec3 irradiance = getAmbientLightIrradiance( ambientLightColor );
#if defined( USE_LIGHT_PROBES )
	irradiance += getLightProbeIrradiance( lightProbe, geometryNormal );
#endif
#if ( NUM_HEMI_LIGHTS > 0 )
	#pragma unroll_loop_start
	for ( int i = 0; i < NUM_HEMI_LIGHTS; i ++ ) {
		irradiance += getHemisphereLightIrradiance( hemisphereLights[ i ], geometryNormal );
	}
	#pragma unroll_loop_end
#endif
vec3 radiance = vec3( 0.0 );
vec3 clearcoatRadiance = vec3( 0.0 );
`;

// In place of lights_fragment_end: the ambient (SH(N) in furbake's terms is irradiance / pi).
const GLSL_LIGHTS_END = /* glsl */`
vec3 fbColour = fbDirect + fb_ambient( fbBase, ( irradiance + iblIrradiance ) * RECIPROCAL_PI, fbLayer );
`;

function patch(source, chunk, replacement) {
  const needle = `#include <${chunk}>`;
  if (!source.includes(needle)) throw new Error(`furbake: three.js shader has no ${needle} (unsupported three version)`);
  return source.replace(needle, replacement);
}

/**
 * The technique's displacement and coverage in a three.js shader (the fur's own and its
 * shadow's): its uniforms, the functions, the fur vertex's motion (for the fur) and the
 * coverage after three's map chunk.
 */
function patchCoverage(shader, uniforms, fur) {
  Object.assign(shader.uniforms, uniforms);
  let vs = patch(shader.vertexShader, 'common', `#include <common>\n${GLSL_FUNCTIONS}\n${GLSL_VERTEX_PARS}`);
  if (fur) {
    vs = patch(vs, 'skinning_vertex', `#include <skinning_vertex>\n${GLSL_VERTEX_MAIN}`);
    vs = patch(vs, 'project_vertex', `#include <project_vertex>\nif (fbHidden) gl_Position = vec4(2.0, 2.0, 2.0, 1.0);`);
  }
  shader.vertexShader = vs;
  let fs = patch(shader.fragmentShader, 'common', `#include <common>\n${GLSL_FUNCTIONS}\n${GLSL_FRAGMENT_PARS}`);
  shader.fragmentShader = patch(fs, 'map_fragment', `#include <map_fragment>\n${GLSL_FRAGMENT_ALPHA}`);
}

/**
 * The fur's shadow caster: three's depth material (directional and spot lights) or distance
 * material (point lights) with the fur material's displacement and coverage, its uniforms
 * shared, so the shadow falls where the displaced fur is (gravity, lag, masks, level of detail)
 * and shows its strands. A shadow map has no viewer: fins count at full weight, and a fragment
 * casts where its coverage is at least SHADOW_COVERAGE_CUTOFF (`fb_shadow_cutoff`), as in the
 * Bevy plugin. applyFur gives every fur mesh both (`customDepthMaterial`,
 * `customDistanceMaterial`); whether it casts is three's `castShadow`, the app's choice.
 */
export function furShadowMaterial(fur, { distance = false } = {}) {
  const m = distance ? new MeshDistanceMaterial() : new MeshDepthMaterial();
  m.name = `${fur.name} shadow`;
  m.isFurbakeShadowMaterial = true;
  m.side = DoubleSide;
  m.defines = { ...fur.defines, FB_SHADOW: '' };
  delete m.defines.FB_ALPHA_TEST;
  m.uniforms = fur.uniforms;
  m.onBeforeCompile = (shader) => patchCoverage(shader, m.uniforms, true);
  m.customProgramCacheKey = () => `furbake-shadow-${distance ? 'distance' : 'depth'}`;
  return m;
}

/**
 * The technique's material: a MeshStandardMaterial whose shader is furbake's (onBeforeCompile).
 * `kind` 'fur' for a fur primitive, 'skin' for the technique's skin shading (`skin: 'furbake'`).
 * `version` the file's FORMAT.md version (2: the `_FUR` / TEXCOORD_2 attributes). The albedo is
 * `colour` × `colourMap` (three's `color` and `map`: for the fur, the skin material's factor and
 * base colour texture read at TEXCOORD_3; × COLOR_1, the skin's vertex colour, with `skinColour`)
 * while `useMaterialColour`, else `base_colour`.
 * Parameters are set by FORMAT.md name with setParam / getParam.
 */
export class FurbakeMaterial extends MeshStandardMaterial {
  constructor({ kind = 'fur', version = 1, furbake = {}, noise = null, strands = false, mask = false, layerAttribute = true,
    skinned = false, blend = 'blend', preserveLength = false, alphaCutoff = 0.25, fins = 'on', finPower = DEFAULT_FIN_POWER,
    colour = null, colourMap = null, useMaterialColour = false, skinColour = false } = {}) {
    super({ roughness: 1, metalness: 0 });
    if (colour) this.color.copy(colour);
    this.map = colourMap;
    // type stays MeshStandardMaterial: three picks the shader by it.
    this.name = kind === 'fur' ? FUR_MATERIAL : SKIN_MATERIAL;
    this.isFurbakeMaterial = true;
    this.furbakeKind = kind;
    this.userData[EXTRAS_KEY] = furbake;
    this.defines = this.defines || {};
    if (kind === 'skin') this.defines.FB_SKIN = '';
    if (version >= 2) this.defines.FB_V2 = '';
    if (strands) this.defines.FB_STRANDS = '';
    if (mask) this.defines.FB_MASK = '';
    if (layerAttribute) this.defines.FB_LAYER_ATTRIBUTE = '';
    if (skinned) this.defines.FB_LAG = '';
    if (preserveLength) this.defines.FB_PRESERVE_LENGTH = '';
    if (skinColour) this.defines.FB_SKIN_COLOUR = '';
    if (!(blend in BLEND_MODES)) throw new Error(`furbake: blend must be one of ${Object.keys(BLEND_MODES).join(', ')}, not ${blend}`);
    if (!(fins in FIN_MODES)) throw new Error(`furbake: fins must be one of ${Object.keys(FIN_MODES).join(', ')}, not ${fins}`);
    if (kind === 'fur') {
      // FORMAT.md "Draw order": after the opaque skin, SrcAlpha / OneMinusSrcAlpha, depth test
      // and write on, inner shells first (the index order). Unculled like the viewer's fur
      // draw (fins are seen from both sides) but in one pass, so one draw call.
      this.side = DoubleSide;
      this.forceSinglePass = true;
      this.depthWrite = true;
      this.depthTest = true;
      if (blend === 'blend') {
        this.transparent = true;
        this.blending = NormalBlending;
      } else if (blend === 'alpha-test') {
        this.defines.FB_ALPHA_TEST = '';
      } else {
        // Alpha to coverage: the alpha goes to the multisample mask (needs antialias: true).
        this.alphaToCoverage = true;
      }
    } else {
      this.side = FrontSide;
    }
    this.furbakeBlend = blend;
    this.uniforms = {
      fb_noise: { value: noise },
      fb_fur_length: { value: furbake.length ?? 0 },
      fb_world_scale: { value: 1 },
      fb_down: { value: new Vector3(0, -1, 0) },
      fb_object_velocity: { value: new Vector3() },
      fb_time: { value: 0 },
      fb_world_to_local: { value: new Matrix4() },
      fb_lag_texture: { value: null },
      fb_lod_density: { value: 1 },
      fb_shells: { value: furbake.shells || 1 },
      fb_reference_shells: { value: furbake.reference_shells || 32 },
      fb_alpha_cutoff: { value: alphaCutoff },
      fb_fin_mode: { value: FIN_MODES[fins] },
      fb_fin_power: { value: finPower },
      fb_use_material_colour: { value: useMaterialColour ? 1 : 0 },
      fb_shadow_cutoff: { value: SHADOW_COVERAGE_CUTOFF },
    };
    for (const [name, p] of Object.entries(PARAMS)) {
      this.uniforms[`fb_${name}`] = { value: p.type === 'f' ? p.fallback : new Vector3(...p.fallback) };
    }
    const defaults = furbake.shader_defaults || {};
    for (const name of Object.keys(PARAMS)) if (name in defaults) this.setParam(name, defaults[name]);
  }

  /** Sets a technique parameter by its FORMAT.md name (a number, or [x, y, z] for a vec3). */
  setParam(name, value) {
    const p = PARAMS[name];
    if (!p) throw new Error(`furbake: unknown shader parameter \`${name}\` (known: ${Object.keys(PARAMS).join(', ')})`);
    const u = this.uniforms[`fb_${name}`];
    if (p.type === 'f') {
      const x = Number(value);
      if (!Number.isFinite(x)) throw new Error(`furbake: ${name} = ${value} is not a finite number`);
      u.value = x;
    } else {
      const v = value && value.isColor ? [value.r, value.g, value.b] : value && value.isVector3 ? value.toArray() : value;
      if (!Array.isArray(v) || v.length !== 3 || !v.every((x) => Number.isFinite(Number(x))))
        throw new Error(`furbake: ${name} must be [x, y, z], not ${JSON.stringify(value)}`);
      u.value.set(Number(v[0]), Number(v[1]), Number(v[2]));
    }
    return this;
  }

  /** Whether the albedo is the material's colour (true) or `base_colour` (false). */
  get usesMaterialColour() {
    return this.uniforms.fb_use_material_colour.value > 0.5;
  }

  set usesMaterialColour(on) {
    this.uniforms.fb_use_material_colour.value = on ? 1 : 0;
  }

  /** The current value of a parameter: a number, or [x, y, z]. */
  getParam(name) {
    const p = PARAMS[name];
    if (!p) throw new Error(`furbake: unknown shader parameter \`${name}\``);
    const u = this.uniforms[`fb_${name}`].value;
    return p.type === 'f' ? u : u.toArray();
  }

  onBeforeCompile(shader) {
    patchCoverage(shader, this.uniforms, this.furbakeKind === 'fur');
    let fs = shader.fragmentShader;
    fs = patch(fs, 'lights_fragment_begin', GLSL_LIGHTS);
    fs = patch(fs, 'lights_fragment_end', GLSL_LIGHTS_END);
    fs = patch(fs, 'opaque_fragment', 'gl_FragColor = vec4( fbColour, fbAlpha );');
    shader.fragmentShader = fs;
  }

  customProgramCacheKey() {
    return 'furbake-2';
  }
}

// ---- motion --------------------------------------------------------------------------------

/**
 * The viewer's spring-damper (crates/furbake-technique/src/spring.rs, its constants from technique.js): backward-Euler steps of at
 * most 1/240 s, stable at any frame time. One spring per value in `value` (a Float32Array).
 */
export class SpringDamper {
  constructor(size, hz = SPRING_HZ, ratio = SPRING_DAMPING_RATIO) {
    const w = 2 * Math.PI * hz;
    this.stiffness = w * w;
    this.damping = 2 * ratio * w;
    this.value = new Float64Array(size);
    this.rate = new Float64Array(size);
  }

  implicitStep(target, h) {
    const k = this.stiffness;
    const c = this.damping;
    const den = 1 + h * c + h * h * k;
    for (let i = 0; i < this.value.length; i++) {
      this.rate[i] = (this.rate[i] + h * k * (target[i] - this.value[i])) / den;
      this.value[i] += h * this.rate[i];
    }
  }

  step(target, dt) {
    if (!(Number.isFinite(dt) && dt > 0) || !target.every(Number.isFinite)) return;
    const n = Math.min(Math.max(Math.ceil(dt / SPRING_MAX_SUBSTEP), 1), SPRING_MAX_SUBSTEPS);
    const h = Math.min(dt / n, SPRING_MAX_SUBSTEP);
    for (let i = 0; i < n; i++) this.implicitStep(target, h);
    const rest = dt - h * n;
    if (rest > 0) this.implicitStep(target, rest);
  }
}

// The joints' lag (crates/furbake-viewer/src/skeleton.rs SkinMotion): the spring-filtered rate of
// change of every bone matrix, in rest bounding radii per second, packed like three's
// boneTexture (4 texels a bone) so the shader blends it with the skin weights.
class SkeletonLag {
  constructor(skeleton, lagUnit) {
    this.skeleton = skeleton;
    this.lagUnit = lagUnit;
    const n = skeleton.bones.length;
    let size = Math.sqrt(n * 4);
    size = Math.max(4, Math.ceil(size / 4) * 4);
    this.data = new Float32Array(size * size * 4);
    this.texture = new DataTexture(this.data, size, size, RGBAFormat, FloatType);
    this.texture.needsUpdate = true;
    this.spring = new SpringDamper(n * 12);
    this.previous = null;
    this.target = new Array(n * 12).fill(0);
    this.m = new Matrix4();
  }

  current() {
    const { bones, boneInverses } = this.skeleton;
    const out = new Float64Array(bones.length * 12);
    for (let i = 0; i < bones.length; i++) {
      this.m.multiplyMatrices(bones[i].matrixWorld, boneInverses[i]);
      const e = this.m.elements;
      // Columns 0..3, xyz each (the bottom row of an affine matrix does not change).
      for (let c = 0; c < 4; c++) for (let r = 0; r < 3; r++) out[i * 12 + c * 3 + r] = e[c * 4 + r];
    }
    return out;
  }

  update(dt) {
    const now = this.current();
    if (this.previous && dt > 0) {
      for (let i = 0; i < now.length; i++) this.target[i] = (now[i] - this.previous[i]) / dt;
      this.spring.step(this.target, dt);
    }
    this.previous = now;
    const v = this.spring.value;
    for (let b = 0; b < v.length / 12; b++) {
      for (let c = 0; c < 4; c++) {
        for (let r = 0; r < 3; r++) this.data[b * 16 + c * 4 + r] = v[b * 12 + c * 3 + r] / this.lagUnit;
        this.data[b * 16 + c * 4 + 3] = 0;
      }
    }
    this.texture.needsUpdate = true;
  }

  dispose() {
    this.texture.dispose();
  }
}

// ---- level of detail -----------------------------------------------------------------------

/**
 * The cheapest level (highest position) whose threshold the sphere's pixel height is at or
 * below, holding `current` until the size is LOD_HYSTERESIS past the boundary (renderer.rs
 * select_level).
 */
export function selectLevel(thresholds, spherePx, current) {
  const n = thresholds.length;
  const want = (px) => {
    for (let k = n - 1; k >= 0; k--) if (px <= thresholds[k]) return k;
    return 0;
  };
  const wanted = want(spherePx);
  if (current === undefined || current === null || current >= n || current === wanted) return wanted;
  const stay = wanted < current
    ? want(spherePx * (1 - LOD_HYSTERESIS)) >= current
    : want(spherePx * (1 + LOD_HYSTERESIS)) <= current;
  return stay ? current : wanted;
}

/** Height in pixels of a world bounding sphere seen by a perspective camera (renderer.rs). */
export function projectedSpherePx(camera, centre, radius, viewportHeight) {
  const eye = new Vector3().setFromMatrixPosition(camera.matrixWorld);
  if (camera.isOrthographicCamera) {
    return viewportHeight * (2 * radius * camera.zoom) / (camera.top - camera.bottom);
  }
  const d = Math.max(eye.distanceTo(centre), radius * 1.0001, 1e-6);
  const half = Math.tan((camera.fov * Math.PI) / 360);
  const s = Math.min(Math.max(radius / d, 0), 0.9999);
  return (viewportHeight * (s / Math.sqrt(1 - s * s))) / half;
}

// ---- finding the fur -----------------------------------------------------------------------

function furbakeOf(material) {
  const f = material && material.userData && material.userData[EXTRAS_KEY];
  return f && typeof f === 'object' ? f : null;
}

function primitiveIndices(v) {
  if (v === undefined || v === null) return [];
  return Array.isArray(v) ? v : [v];
}

function nameOf(mesh) {
  return mesh.name || mesh.uuid;
}

/** Whether a three.js mesh is a furbake fur primitive (its material carries `extras.furbake`). */
export function isFurPrimitive(object, parser = null) {
  if (!object.isMesh || Array.isArray(object.material)) return false;
  const f = furbakeOf(object.material);
  if (!f) return false;
  // Version 1: where the loader tells which primitive this is, it must not be the one the
  // extras call skin.
  const a = parser && parser.associations && parser.associations.get(object);
  if (a && a.primitives !== undefined && f.primitives && !Array.isArray(f.primitives) && f.primitives.skin !== undefined) {
    return !primitiveIndices(f.primitives.skin).includes(a.primitives);
  }
  return true;
}

// What GLTFLoader makes of a primitive: a mesh, lines or points.
const isPrimitiveObject = (o) => !!(o.isMesh || o.isLine || o.isPoints);

/** The glTF primitive index of a mesh GLTFLoader made: the parser's association, else its
 * place among its group's primitives (the loader adds a glTF mesh's primitives in order). */
function primitiveIndexOf(mesh, parser) {
  const a = parser && parser.associations ? parser.associations.get(mesh) : null;
  if (a && a.primitives !== undefined) return a.primitives;
  if (!mesh.parent) return 0;
  return mesh.parent.children.filter(isPrimitiveObject).indexOf(mesh);
}

/** The other primitive `index` of the glTF mesh `mesh` belongs to (its sibling in the group). */
function siblingPrimitive(mesh, index, parser) {
  if (!mesh.parent || index === undefined || index === null) return null;
  const mine = parser && parser.associations ? parser.associations.get(mesh) : null;
  const primitives = mesh.parent.children.filter(isPrimitiveObject);
  let found = null;
  if (mine && mine.meshes !== undefined) {
    found = primitives.find((o) => {
      const a = parser.associations.get(o);
      return a && a.meshes === mine.meshes && a.primitives === index;
    }) || null;
  } else {
    found = primitives[index] || null;
  }
  return found && found.isMesh ? found : null;
}

/**
 * A fur primitive's record: for version 2 its glTF mesh's `extras.furbake` (three puts mesh
 * extras on every primitive's userData) with its `primitives` entry (skin, length in mesh
 * units, lods, fins...) over the file's fields; for version 1 its material's `extras.furbake`.
 */
function furRecordOf(mesh, parser) {
  const material = furbakeOf(mesh.material);
  const own = mesh.userData && mesh.userData[EXTRAS_KEY];
  const file = own && typeof own === 'object' ? own : null;
  const version = (file && file.format_version) ?? material.format_version ?? 1;
  if (version < 2) return { version: 1, record: material, entry: null };
  if (!file || !Array.isArray(file.primitives)) {
    throw new Error(`furbake: fur primitive ${nameOf(mesh)} (format_version ${version}) has no extras.${EXTRAS_KEY}.primitives on its mesh: load the file with three's GLTFLoader, which keeps mesh extras in userData`);
  }
  const index = primitiveIndexOf(mesh, parser);
  const entry = file.primitives.find((p) => p.fur === index);
  if (!entry) throw new Error(`furbake: primitive ${index} of ${nameOf(mesh)} has a fur material but is not a fur primitive of extras.${EXTRAS_KEY}.primitives`);
  return { version, record: { ...material, ...file, ...entry }, entry };
}

/** The skin primitives that go with a fur primitive (version 2: its entry's `skin`; version 1:
 * the other primitives of its glTF mesh, which share its vertex accessors). */
function skinPrimitivesOf(furMesh, entry, parser) {
  if (entry) {
    const skin = siblingPrimitive(furMesh, entry.skin, parser);
    return skin && !furbakeOf(skin.material) && !skin.material.isFurbakeMaterial ? [skin] : [];
  }
  const parent = furMesh.parent;
  if (!parent) return [];
  const f = furbakeOf(furMesh.material);
  const skinIds = primitiveIndices(f.primitives && f.primitives.skin);
  const mine = parser && parser.associations ? parser.associations.get(furMesh) : null;
  return parent.children.filter((o) => {
    if (o === furMesh || !o.isMesh || furbakeOf(o.material) || o.material.isFurbakeMaterial) return false;
    if (!o.userData || !o.userData[EXTRAS_KEY]) return false;
    if (mine && parser.associations.get(o)) {
      const a = parser.associations.get(o);
      return a.meshes === mine.meshes && (skinIds.length === 0 || skinIds.includes(a.primitives));
    }
    return o.geometry.attributes[A.POSITION] === furMesh.geometry.attributes[A.POSITION];
  });
}

/**
 * Where a version-2 fur primitive's colour comes from (FORMAT.md v2 "Colour"): its skin
 * material's base colour factor and texture, the texture read at the fur's TEXCOORD_3
 * (three's `uv3`, already transformed) through the skin texture's own sampler. `skin` is the skin
 * primitive's material as loaded.
 */
function furColourFrom(skinMaterial, furMesh) {
  const colour = skinMaterial && skinMaterial.color ? skinMaterial.color.clone() : null;
  const map = skinMaterial && skinMaterial.map;
  if (!map) return { colour, map: null };
  if (!furMesh.geometry.attributes[A.COLOUR_UV]) {
    console.warn(`furbake: fur primitive ${nameOf(furMesh)} has no ${ATTRIBUTES.COLOUR_UV}: its fur takes its skin material's factor without its base colour texture`);
    return { colour, map: null };
  }
  const t = map.clone();
  t.channel = 3;
  // TEXCOORD_3 holds the skin's UV with its KHR_texture_transform already applied (FORMAT.md
  // "Colour"); three's loader put that transform on the texture: applied again, it would shift
  // the colour (gltfpack writes one for every quantised UV).
  t.offset.set(0, 0);
  t.repeat.set(1, 1);
  t.rotation = 0;
  t.center.set(0, 0);
  t.matrixAutoUpdate = true;
  t.updateMatrix();
  return { colour, map: t };
}

/**
 * Angle-weighted normals welded by position, for a skin the input gave no NORMAL
 * (furbake_core::prepare::normals::angle_weighted, which furbake's viewer shades such a skin
 * with; three would shade it flat). Positions within 1e-5 of the bounding-box diagonal weld.
 */
export function weldedNormals(geometry) {
  const pos = geometry.attributes[A.POSITION];
  const n = pos.count;
  geometry.computeBoundingBox();
  const diagonal = geometry.boundingBox.getSize(new Vector3()).length();
  const eps = Math.max(diagonal * 1e-5, Number.MIN_VALUE);
  const grid = new Map();
  const reps = [];
  const group = new Uint32Array(n);
  const p = new Vector3();
  for (let i = 0; i < n; i++) {
    p.fromBufferAttribute(pos, i);
    const c = [Math.floor(p.x / eps), Math.floor(p.y / eps), Math.floor(p.z / eps)];
    let found = -1;
    search: for (let dz = -1; dz <= 1; dz++) for (let dy = -1; dy <= 1; dy++) for (let dx = -1; dx <= 1; dx++) {
      for (const g of grid.get(`${c[0] + dx},${c[1] + dy},${c[2] + dz}`) || []) {
        if (reps[g].distanceTo(p) <= eps) { found = g; break search; }
      }
    }
    if (found < 0) {
      found = reps.length;
      reps.push(p.clone());
      const key = `${c[0]},${c[1]},${c[2]}`;
      if (!grid.has(key)) grid.set(key, []);
      grid.get(key).push(found);
    }
    group[i] = found;
  }
  const sum = reps.map(() => new Vector3());
  const index = geometry.index;
  const triangles = index ? index.count / 3 : n / 3;
  const v = [new Vector3(), new Vector3(), new Vector3()];
  const e1 = new Vector3();
  const e2 = new Vector3();
  const face = new Vector3();
  for (let t = 0; t < triangles; t++) {
    const ids = [0, 1, 2].map((k) => (index ? index.getX(t * 3 + k) : t * 3 + k));
    ids.forEach((id, k) => v[k].fromBufferAttribute(pos, id));
    face.subVectors(v[1], v[0]).cross(e1.subVectors(v[2], v[0]));
    if (!(face.lengthSq() > 0)) continue;
    face.normalize();
    for (let k = 0; k < 3; k++) {
      e1.subVectors(v[(k + 1) % 3], v[k]);
      e2.subVectors(v[(k + 2) % 3], v[k]);
      const angle = e1.angleTo(e2);
      if (Number.isFinite(angle)) sum[group[ids[k]]].addScaledVector(face, angle);
    }
  }
  const out = new Float32Array(n * 3);
  for (let i = 0; i < n; i++) {
    const s = sum[group[i]];
    const len = s.length();
    if (len > 0) out.set([s.x / len, s.y / len, s.z / len], i * 3);
    else out.set([0, 1, 0], i * 3);
  }
  return new BufferAttribute(out, 3);
}

function noiseTextureFor(stock) {
  const map = stock && stock.map;
  if (!map) return null;
  // The noise is data, not colour: no sRGB decode; LINEAR, no mipmaps, REPEAT (FORMAT.md).
  const t = map.clone();
  t.colorSpace = NoColorSpace;
  t.generateMipmaps = false;
  t.minFilter = LinearFilter;
  t.magFilter = LinearFilter;
  t.wrapS = RepeatWrapping;
  t.wrapT = RepeatWrapping;
  t.needsUpdate = true;
  return t;
}

// ---- applyFur ------------------------------------------------------------------------------

/**
 * Gives every fur primitive under `root` furbake's material (FORMAT.md versions 2 and 1). In
 * version 2 each furry surface has one fur primitive beside it in its glTF mesh; its colour is
 * that surface's material (base colour factor × texture at TEXCOORD_3) unless the file was
 * baked with `--fur-colour` or `base_colour` is set here; the surfaces keep their own materials.
 *
 * options:
 *   params         { name: value } overriding the file's shader_defaults (FORMAT.md names;
 *                  base_colour overrides the materials' colour)
 *   gltf           the GLTFLoader result: enables the levels of detail (extras.furbake.lods)
 *   lod            'auto' (by on-screen size, default) or a level number to force
 *   blend          'blend' (the technique's, default), 'alpha-test' or 'a2c'
 *   alphaCutoff    cutoff for 'alpha-test' (0.25)
 *   fins           'on' (near silhouettes, default), 'off', 'only' (debug: fins in magenta)
 *   finPower       exponent of the fin weight (1 - |V.N|)^k (4)
 *   preserveLength bend strands about their roots instead of stretching them (false)
 *   skin           'keep' (the skin keeps its material, default) or 'furbake' (the
 *                  technique's root-shadowed skin shading, as furbake's viewer draws it)
 *   down           world down for gravity (Vector3(0, -1, 0))
 *   motion         follow the objects' motion and the skeleton's (true)
 *
 * Returns { materials, meshes, parts, levels(), ready, update(dt), setTime(t), dispose(),
 * setParam(name, value), setColourSource('material' | 'base_colour') }. update(dt) advances the
 * motion and the wind's clock; setTime(t) sets the clock (seconds) for a reproducible frame.
 */
export function applyFur(root, options = {}) {
  const parser = options.gltf ? options.gltf.parser : options.parser || null;
  const lodMode = options.lod === undefined ? 'auto' : options.lod;
  const skinMode = options.skin || 'keep';
  if (!['keep', 'furbake'].includes(skinMode)) throw new Error(`furbake: skin must be 'keep' or 'furbake', not ${skinMode}`);
  const down = (options.down ? options.down.clone() : new Vector3(0, -1, 0)).normalize();
  const motion = options.motion !== false;
  const found = [];
  root.traverse((o) => { if (isFurPrimitive(o, parser)) found.push(o); });
  const entries = [];
  const newer = new Set();
  // Setting base_colour is choosing the fur's colour: it overrides the material's (as
  // `furbake bake --fur-colour` does); the skin keeps its own.
  function setEntryParam(e, name, value) {
    e.material.setParam(name, value);
    if (name === 'base_colour') e.material.usesMaterialColour = false;
    for (const s of e.skins) s.material.setParam(name, value);
  }

  for (const mesh of found) {
    const stock = mesh.material;
    const { version, record: furbake, entry: part } = furRecordOf(mesh, parser);
    if (version > FORMAT_VERSION) newer.add(version);
    const v2 = version >= 2;
    const geo = mesh.geometry;
    const needed = [ATTRIBUTES.POSITION, ATTRIBUTES.NORMAL, ATTRIBUTES.TEXCOORD_0, ATTRIBUTES.TEXCOORD_1,
      ...(v2 ? [ATTRIBUTES.FUR, ATTRIBUTES.FUR_FACTORS] : [V1_ATTRIBUTES.FUR_DIRECTION])];
    for (const name of needed) {
      if (!geo.attributes[threeAttributeName(name)]) throw new Error(`furbake: fur primitive ${nameOf(mesh)} has no ${name} attribute`);
    }
    const noise = noiseTextureFor(stock);
    if (!noise) throw new Error(`furbake: fur material of ${nameOf(mesh)} has no noise texture (baseColorTexture)`);
    const strands = furbake.noise_kind === NOISE_KINDS.STRANDS;
    if (furbake.noise_kind && !Object.values(NOISE_KINDS).includes(furbake.noise_kind))
      throw new Error(`furbake: unknown noise_kind \`${furbake.noise_kind}\` (expected ${Object.values(NOISE_KINDS).join(' or ')})`);
    const skinned = !!mesh.isSkinnedMesh;
    // Version 1 with KHR_mesh_quantization: POSITION is normalised and the node's uniform scale
    // dequantises it; the file's lengths are in dequantised units (version 2 keeps POSITION FLOAT).
    const quantized = !!geo.attributes[A.POSITION].normalized;
    const meshUnit = quantized ? 1 / (mesh.scale.x || 1) : 1;
    const common = {
      version, furbake, strands, mask: !!geo.attributes[A1.FUR_MASK], layerAttribute: !!geo.attributes[A1.LAYER],
      skinned: skinned && motion, blend: options.blend || 'blend', preserveLength: !!options.preserveLength,
      alphaCutoff: options.alphaCutoff ?? 0.25, fins: options.fins || 'on', finPower: options.finPower ?? 4,
    };
    // The skin: version 2's own primitive with its own material (left as loaded unless
    // skin: 'furbake'); the fur's colour is that material's.
    const skinMeshes = skinPrimitivesOf(mesh, part, parser);
    let colour = { colour: null, map: null };
    let colourFrom = 'base_colour';
    // FORMAT.md: a skin without a material (no `material` in its entry) has base_colour fur.
    if (v2 && !furbake.fur_colour_override && part.material !== undefined && part.material !== null) {
      if (skinMeshes[0]) {
        colour = furColourFrom(skinMeshes[0].material, mesh);
        colourFrom = 'material';
      } else if (parser && Number.isInteger(furbake.skin_material) && parser.json.materials && parser.json.materials[furbake.skin_material]) {
        // No skin primitive beside it (not GLTFLoader's scene graph): the factor from the JSON.
        const f = parser.json.materials[furbake.skin_material].pbrMetallicRoughness?.baseColorFactor || [1, 1, 1, 1];
        colour = { colour: new Color().setRGB(f[0], f[1], f[2], LinearSRGBColorSpace), map: null };
        colourFrom = 'material';
        console.warn(`furbake: fur primitive ${nameOf(mesh)}: its skin primitive is not beside it; its fur takes material ${furbake.skin_material}'s factor without a texture`);
      } else {
        console.warn(`furbake: fur primitive ${nameOf(mesh)}: no skin material found; its fur takes shader_defaults.base_colour`);
      }
    }
    const material = new FurbakeMaterial({
      kind: 'fur', noise, ...common, colour: colour.colour, colourMap: colour.map, useMaterialColour: colourFrom === 'material',
      // COLOR_1 (the skin's COLOR_0): a factor of the material colour, with it.
      skinColour: colourFrom === 'material' && !!geo.attributes[A.SKIN_COLOUR],
    });
    material.uniforms.fb_fur_length.value = (furbake.length ?? 0) * meshUnit;
    material.uniforms.fb_down.value.copy(down);
    const skins = [];
    if (skinMode === 'furbake') {
      for (const s of skinMeshes) {
        if (s.material.isFurbakeMaterial) continue;
        // The skin keeps its own colour and texture (at its own UVs), sidedness and cutoff.
        const sm = new FurbakeMaterial({
          kind: 'skin', noise, ...common, skinned: false, colour: s.material.color, colourMap: s.material.map || null, useMaterialColour: true,
        });
        sm.side = s.material.side === DoubleSide ? DoubleSide : FrontSide;
        // Its COLOR_0 (three's `color`), as the stock material multiplies it.
        sm.vertexColors = !!s.material.vertexColors;
        sm.alphaTest = s.material.alphaTest || 0;
        const skin = { mesh: s, stock: s.material, material: sm, geometry: null };
        if (!s.geometry.attributes[A.NORMAL]) {
          // Shaded smooth as the viewer does (three alone would shade it flat): a geometry of
          // the same attributes plus welded normals, the loaded one given back by dispose().
          skin.geometry = s.geometry;
          const g = new BufferGeometry();
          for (const [name, a] of Object.entries(s.geometry.attributes)) g.setAttribute(name, a);
          g.setIndex(s.geometry.index);
          g.morphAttributes = s.geometry.morphAttributes;
          g.morphTargetsRelative = s.geometry.morphTargetsRelative;
          for (const gr of s.geometry.groups) g.addGroup(gr.start, gr.count, gr.materialIndex);
          g.setAttribute(A.NORMAL, weldedNormals(s.geometry));
          s.geometry = g;
        }
        skins.push(skin);
        s.material = sm;
      }
    }
    geo.computeBoundingBox();
    const box = geo.boundingBox.clone();
    const centre = box.getCenter(new Vector3());
    const radius = box.getSize(new Vector3()).length() * 0.5;
    const lods = [{ level: 0, shells: furbake.shells || 1, density: 1, start: 0, count: geo.index ? geo.index.count : geo.attributes[A.POSITION].count }];
    const entry = {
      mesh, stock, material, skins, skinMesh: skinMeshes[0] || null, colourFrom, furbake, version, centre, radius, lods, levelPos: null, meshUnit,
      index0: geo.index, drawRange: { ...geo.drawRange },
      lag: skinned && motion && mesh.skeleton ? new SkeletonLag(mesh.skeleton, Math.max(radius / meshUnit, 1e-6)) : null,
      objectSpring: new SpringDamper(3), previousPosition: null, overrides: {},
      previousOnBeforeRender: mesh.onBeforeRender,
    };
    if (entry.lag) material.uniforms.fb_lag_texture.value = entry.lag.texture;
    for (const [k, v] of Object.entries(options.params || {})) setEntryParam(entry, k, v);
    mesh.material = material;
    entry.previousShadowMaterials = [mesh.customDepthMaterial, mesh.customDistanceMaterial];
    entry.shadowMaterials = [furShadowMaterial(material), furShadowMaterial(material, { distance: true })];
    [mesh.customDepthMaterial, mesh.customDistanceMaterial] = entry.shadowMaterials;
    mesh.onBeforeRender = (renderer, scene, camera, geometry, mat, group) => {
      beforeRender(entry, renderer, camera);
      if (entry.previousOnBeforeRender) entry.previousOnBeforeRender.call(mesh, renderer, scene, camera, geometry, mat, group);
    };
    // Shadows are drawn before the frame: the fur's placement is brought up to date for them
    // too (its level of detail stays the one the camera chose).
    entry.previousOnBeforeShadow = mesh.onBeforeShadow;
    mesh.onBeforeShadow = (renderer, object, camera, shadowCamera, geometry, mat, group) => {
      placeFur(entry);
      if (entry.previousOnBeforeShadow) entry.previousOnBeforeShadow.call(mesh, renderer, object, camera, shadowCamera, geometry, mat, group);
    };
    entries.push(entry);
  }
  for (const v of newer) {
    console.info(`furbake: format_version ${v} is newer than this module's ${FORMAT_VERSION}; using version ${FORMAT_VERSION}'s rules for what it knows`);
  }

  /** The fur's world placement in its uniforms (the mesh's and the file root's transforms). */
  function placeFur(e) {
    const u = e.material.uniforms;
    const m = e.mesh.matrixWorld;
    u.fb_world_to_local.value.copy(m).invert();
    // gravity_force and movement_scale: version 2 gives them in scene units (the file's root,
    // here `root`: its scale if the app scales the asset), version 1 in mesh units.
    u.fb_world_scale.value = e.version >= 2 ? root.matrixWorld.getMaxScaleOnAxis() : m.getMaxScaleOnAxis() * e.meshUnit;
  }

  function beforeRender(e, renderer, camera) {
    placeFur(e);
    const u = e.material.uniforms;
    const m = e.mesh.matrixWorld;
    // Level of detail by on-screen size (renderer.rs choose_lod), drawn as a range of one
    // index buffer: still one draw call.
    if (e.lods.length > 1) {
      let pos;
      if (lodMode === 'auto') {
        const target = renderer.getRenderTarget();
        const h = target ? target.height : renderer.getDrawingBufferSize(new Vector3()).y;
        const centre = e.centre.clone().applyMatrix4(m);
        const px = projectedSpherePx(camera, centre, e.radius * m.getMaxScaleOnAxis(), h);
        const len = Math.max(u.fb_fur_length.value, 1e-9);
        const thresholds = e.lods.map((l) => (2 * e.radius * l.shells * MAX_SHELL_SPACING_PX) / len);
        pos = selectLevel(thresholds, px, e.levelPos);
      } else {
        pos = e.lods.findIndex((l) => l.level === Number(lodMode));
        if (pos < 0) pos = e.lods.length - 1;
      }
      e.levelPos = pos;
      const l = e.lods[pos];
      e.mesh.geometry.setDrawRange(l.start, l.count);
      u.fb_lod_density.value = l.density;
      u.fb_shells.value = l.shells;
    } else {
      e.levelPos = 0;
    }
  }

  // Levels of detail: their index accessors appended after level 0 in one index buffer.
  const ready = (async () => {
    if (!parser) return;
    for (const e of entries) {
      const list = e.furbake.lods;
      if (!Array.isArray(list) || list.length < 2 || !e.index0) continue;
      const level0 = list.find((l) => l.level === 0) || { density: 1 };
      const parts = [{ level: 0, shells: e.furbake.shells || 1, density: 1, array: e.index0.array }];
      for (const l of list) {
        if (l.level === 0) continue;
        const acc = await parser.getDependency('accessor', l.accessor);
        parts.push({ level: l.level, shells: l.shells, density: (l.density || 1) / (level0.density || 1), array: acc.array });
      }
      const total = parts.reduce((n, p) => n + p.array.length, 0);
      const vertexCount = e.mesh.geometry.attributes[A.POSITION].count;
      const Type = vertexCount > 65535 ? Uint32Array : Uint16Array;
      const all = new Type(total);
      const lods = [];
      let at = 0;
      for (const p of parts) {
        all.set(p.array, at);
        lods.push({ level: p.level, shells: p.shells, density: p.density, start: at, count: p.array.length });
        at += p.array.length;
      }
      e.mesh.geometry.setIndex(new e.index0.constructor(all, 1));
      e.lods = lods;
    }
  })();

  // The wind's clock (s), the same for every part: deterministic, so a time gives one picture.
  let time = 0;
  function setTime(t) {
    time = Number(t);
    if (!Number.isFinite(time)) throw new Error(`furbake: time ${t} is not a finite number`);
    for (const e of entries) e.material.uniforms.fb_time.value = time;
  }

  const tmp = new Vector3();
  function update(dt) {
    if (!(Number.isFinite(dt) && dt > 0)) return;
    setTime(time + dt);
    if (!motion) return;
    root.updateWorldMatrix(true, true);
    for (const e of entries) {
      if (e.lag) {
        // The bones carry the object's own motion too: the shader's velocity is theirs alone.
        e.lag.update(dt);
        continue;
      }
      tmp.setFromMatrixPosition(e.mesh.matrixWorld);
      const target = [0, 0, 0];
      if (e.previousPosition) {
        target[0] = (tmp.x - e.previousPosition.x) / dt;
        target[1] = (tmp.y - e.previousPosition.y) / dt;
        target[2] = (tmp.z - e.previousPosition.z) / dt;
        e.objectSpring.step(target, dt);
      } else {
        e.previousPosition = new Vector3();
      }
      e.previousPosition.copy(tmp);
      const v = e.objectSpring.value;
      e.material.uniforms.fb_object_velocity.value.set(v[0], v[1], v[2]);
    }
  }

  function setParam(name, value) {
    for (const e of entries) setEntryParam(e, name, value);
  }

  /** Where the fur's colour comes from: 'material' (each part's own, where the file gives
   * one: version 2 without --fur-colour) or 'base_colour' (the parameter, for every part). */
  function setColourSource(source) {
    if (!['material', 'base_colour'].includes(source)) throw new Error(`furbake: colour source must be 'material' or 'base_colour', not ${source}`);
    for (const e of entries) e.material.usesMaterialColour = source === 'material' && e.colourFrom === 'material';
  }

  function dispose() {
    for (const e of [...entries].reverse()) {
      e.mesh.material = e.stock;
      e.mesh.onBeforeRender = e.previousOnBeforeRender;
      e.mesh.onBeforeShadow = e.previousOnBeforeShadow;
      [e.mesh.customDepthMaterial, e.mesh.customDistanceMaterial] = e.previousShadowMaterials;
      for (const m of e.shadowMaterials) m.dispose();
      if (e.index0 && e.mesh.geometry.index !== e.index0) e.mesh.geometry.setIndex(e.index0);
      e.mesh.geometry.setDrawRange(e.drawRange.start, e.drawRange.count);
      for (const s of e.skins) {
        s.mesh.material = s.stock;
        s.material.dispose();
        if (s.geometry) { s.mesh.geometry.dispose(); s.mesh.geometry = s.geometry; }
      }
      e.skins.length = 0;
      e.material.uniforms.fb_noise.value?.dispose();
      e.material.map?.dispose();
      e.material.dispose();
      e.lag?.dispose();
    }
    entries.length = 0;
  }

  return {
    materials: entries.map((e) => e.material),
    meshes: entries.map((e) => e.mesh),
    /** Per fur primitive: its mesh, its skin primitive (version 2: the input's own), the skin's
     * material as loaded, and where its colour comes from ('material' or 'base_colour'). */
    parts: entries.map((e) => ({
      mesh: e.mesh, skin: e.skinMesh, skinMaterial: e.skins[0] ? e.skins[0].stock : e.skinMesh ? e.skinMesh.material : null,
      get colour() { return e.material.usesMaterialColour ? 'material' : 'base_colour'; },
    })),
    /** Which level of detail each fur primitive drew last (its position in its lods list). */
    levels: () => entries.map((e) => (e.lods[e.levelPos ?? 0] || e.lods[0]).level),
    ready,
    update,
    setTime,
    setParam,
    setColourSource,
    dispose,
  };
}

// ---- the viewer's environment --------------------------------------------------------------

/**
 * furbake's viewer sky (crates/furbake-technique/src/reference/shader.rs SkyGradient) as a three.js
 * LightProbe: the radiance projected on order-2 SH by the same midpoint quadrature. three's
 * probe evaluation applies the cosine convolution itself.
 */
export function skyGradientProbe({ zenith = [0.25, 0.35, 0.55], horizon = [0.45, 0.45, 0.45], ground = [0.12, 0.10, 0.08] } = {}) {
  const NT = 96;
  const NP = 192;
  const c = Array.from({ length: 9 }, () => new Vector3());
  const dt = Math.PI / NT;
  const dp = (2 * Math.PI) / NP;
  const lerp = (a, b, t) => a.map((x, i) => x + (b[i] - x) * t);
  const radiance = (w) => (w[1] >= 0 ? lerp(horizon, zenith, Math.sqrt(w[1])) : lerp(horizon, ground, Math.min(-w[1] * 4, 1)));
  for (let i = 0; i < NT; i++) {
    const theta = (i + 0.5) * dt;
    const st = Math.sin(theta);
    const ct = Math.cos(theta);
    for (let j = 0; j < NP; j++) {
      const phi = (j + 0.5) * dp;
      const [x, y, z] = [st * Math.cos(phi), ct, st * Math.sin(phi)];
      const l = radiance([x, y, z]);
      const basis = [0.282095, 0.488603 * y, 0.488603 * z, 0.488603 * x, 1.092548 * x * y, 1.092548 * y * z,
        0.315392 * (3 * z * z - 1), 1.092548 * x * z, 0.546274 * (x * x - y * y)];
      const dw = st * dt * dp;
      for (let k = 0; k < 9; k++) c[k].x += l[0] * basis[k] * dw, c[k].y += l[1] * basis[k] * dw, c[k].z += l[2] * basis[k] * dw;
    }
  }
  const probe = new LightProbe();
  probe.sh.coefficients.forEach((v, k) => v.copy(c[k]));
  return probe;
}

/** furbake's viewer light (camera.rs Light::default, from technique.js: furbake-technique's scene.rs). */
export const VIEWER_LIGHT = { azimuth: SUN_AZIMUTH_DEG, elevation: SUN_ELEVATION_DEG, colour: SUN_RADIANCE };

/** Unit direction from azimuth / elevation in degrees (camera.rs direction_from_angles). */
export function directionFromAngles(azimuthDeg, elevationDeg) {
  const az = (azimuthDeg * Math.PI) / 180;
  const el = (elevationDeg * Math.PI) / 180;
  return new Vector3(Math.cos(el) * Math.sin(az), Math.sin(el), Math.cos(el) * Math.cos(az));
}

let toneMappingPatched = false;
/**
 * The viewer's tone curve (Narkowicz's ACES fit on linear colour, times the exposure) as
 * three.js's CustomToneMapping, for every material the renderer draws.
 */
export function useFurbakeToneMapping(renderer, exposure = 1) {
  if (!toneMappingPatched) {
    const chunk = ShaderChunk.tonemapping_pars_fragment;
    const custom = 'vec3 CustomToneMapping( vec3 color ) { return color; }';
    if (!chunk.includes(custom)) throw new Error('furbake: this three.js version has no plain CustomToneMapping to replace');
    ShaderChunk.tonemapping_pars_fragment = chunk.replace(custom,
      'vec3 CustomToneMapping( vec3 color ) { vec3 x = color * toneMappingExposure; ' +
      'return saturate( ( x * ( 2.51 * x + 0.03 ) ) / ( x * ( 2.43 * x + 0.59 ) + 0.14 ) ); }');
    toneMappingPatched = true;
  }
  renderer.toneMapping = CustomToneMapping;
  renderer.toneMappingExposure = exposure;
}

/**
 * Blends in linear light, as the viewer does: the canvas's drawing buffer becomes SRGB8_ALPHA8
 * (WebGL 2's `drawingBufferStorage`), so the GPU decodes, blends and re-encodes each fragment,
 * and the renderer writes linear (tone-mapped) colour. three.js's default canvas blends the
 * shader's sRGB bytes instead, which dims every partly covering fragment: the fins, the strands'
 * edges (a faint fin fragment of alpha a shows about a^2.2 of its light, not a). The format
 * outlives `setSize`. Returns false, and changes nothing, where the browser lacks it.
 */
export function useLinearBlending(renderer) {
  const gl = renderer.getContext();
  if (typeof gl.drawingBufferStorage !== 'function' || gl.SRGB8_ALPHA8 === undefined) return false;
  gl.drawingBufferStorage(gl.SRGB8_ALPHA8, gl.drawingBufferWidth, gl.drawingBufferHeight);
  if (gl.getError() !== gl.NO_ERROR || gl.drawingBufferFormat !== gl.SRGB8_ALPHA8) return false;
  renderer.outputColorSpace = LinearSRGBColorSpace;
  return true;
}
