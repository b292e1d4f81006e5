//! A conformance test per port: each port's copy of the technique's maths, evaluated on sample
//! inputs by the port's own code, equals the CPU reference ([`furbake_technique::reference`],
//! [`furbake_technique::spring`]) within a tolerance, as the viewer's `shader_math.rs` holds the
//! WGSL to it. Picture tests check composition; these check the maths, function by function.
//!
//! - **three.js GLSL** (`tests/three/conformance.mjs glsl`): `furbake.js`'s `GLSL_FUNCTIONS`
//!   (with `technique.js`'s defines, after three's `common` chunk, as the material compiles it)
//!   in headless Chromium's WebGL 2, one RGBA32F texel per (sample, output). Both the fur and
//!   the `FB_SKIN` build of `fb_direct` / `fb_ambient`.
//! - **three.js JS** (`conformance.mjs js`, in node): `furbake.js`'s `SpringDamper`, and
//!   `skyGradientProbe` (its defaults: the viewer sky's) against `SkyGradient::project_sh9`.
//! - **Blender** (`tests/blender/conformance.py`, pip's `bpy`): `motion.py`'s `Spring` (what
//!   `bake_velocity` keyframes), and the "furbake motion" Geometry Nodes group (gravity,
//!   movement, wind at the scene's time, growth, `bound_offset`) evaluated by Blender's
//!   depsgraph (growth 0, which deletes the fur, is not: the points must stay). And the fur's shader node
//!   groups, as `material.py` builds them: one group per technique function (`alpha_fit`,
//!   `strand_alpha`, `slab_alpha`, `slab_floor`, `slab_centre`, `root_shadow`, `occlusion`,
//!   `occluded_ambient`) and the "furbake fur" group composing them (its Alpha: classic, and
//!   strands with `shells >= reference_shells`; its Albedo: tint, root shadow and occlusion at
//!   the shading layer), each baked by Cycles into a float image, one texel per sample. Not
//!   compared there: the lighting (a Principled BSDF, a Translucent BSDF for the back light:
//!   Blender's own closures, no port of `hair_specular`, `ggx_specular` or `back_sss`), the fin
//!   weight and back-face cut (geometry; `fin_weight` has no reference), `shell_slab`'s
//!   sub-slabs below `reference_shells` (the add-on takes one sample, its README says so), and
//!   the skin's root shadow (a Mix node in the skin's own material, picture test only).
//!
//! Every harness also runs controls: the same port with one constant or formula changed (a
//! text replacement in the GLSL, a module constant in Python, a constructor argument in JS,
//! or a Math node of a Blender shader group edited after the add-on builds it), which the same
//! comparison must reject, naming the function it breaks.
//!
//! Needs node + Chromium + `npm ci` in engines/three and tests/three (`bash tests/three/setup.sh`),
//! and python3 with `bpy` (`bash tests/blender/setup.sh`). Without them a test says why and
//! passes, unless `FURBAKE_REQUIRE_STOCK=1` (three.js) / `FURBAKE_REQUIRE_BLENDER=1` (CI).
//! Not compared: `fin_weight` (no CPU reference), `sh_eval` (the port evaluates three's LightProbe; its projection is compared),
//! and `tonemap_aces` (three's tone-mapping chunk).

// `!(error <= tolerance)`: a NaN from a port counts as a mismatch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::{Path, PathBuf};
use std::process::Command;

use furbake_technique::constants::{BEND_CAP, MAX_SLAB_SAMPLES, MIN_DRIFT_COS, STRAND_EDGE};
use furbake_technique::params::{ParamValue, PARAMS};
use furbake_technique::reference::{self, SkyGradient, Slab};
use furbake_technique::spring::{SpringDamper, SPRING_DAMPING_RATIO, SPRING_HZ};
use furbake_technique::{NoiseKind, ShaderDefaults};
use glam::{Vec2, Vec3};
use serde_json::{json, Value};

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn flag(name: &str) -> bool {
    std::env::var(name).as_deref() == Ok("1")
}

/// `None` (the test passes, saying why) unless `require` is set, where it fails.
fn unavailable<T>(what: &str, why: &str, require: &str, setup: &str) -> Option<T> {
    if flag(require) {
        panic!("{what} conformance test cannot run: {why} ({require}=1; run `bash {setup}`)");
    }
    eprintln!("SKIPPED {what} conformance test: {why} (run `bash {setup}`; {require}=1 makes this a failure)");
    None
}

/// node, with three.js and puppeteer-core installed (and Chromium when `browser`).
fn node(browser: bool) -> Option<PathBuf> {
    let missing = |why: String| {
        unavailable(
            "three.js",
            &why,
            "FURBAKE_REQUIRE_STOCK",
            "tests/three/setup.sh",
        )
    };
    let node = std::env::var_os("FURBAKE_NODE")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::split_paths(&std::env::var_os("PATH")?)
                .map(|d| d.join("node"))
                .find(|p| p.is_file())
        });
    let Some(node) = node.filter(|p| p.is_file()) else {
        return missing("no node (FURBAKE_NODE or on PATH)".into());
    };
    let mut need = vec!["engines/three/node_modules/three/build/three.module.js"];
    if browser {
        need.push("tests/three/node_modules/puppeteer-core/package.json");
        if !chromium().is_file() {
            return missing(format!("no Chromium at {}", chromium().display()));
        }
    }
    if let Some(p) = need.iter().find(|p| !repo_root().join(p).is_file()) {
        return missing(format!("{p} is not installed"));
    }
    Some(node)
}

fn chromium() -> PathBuf {
    std::env::var_os("FURBAKE_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"))
}

fn python() -> String {
    std::env::var("FURBAKE_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Writes `plan`, runs `program args.. PLAN OUT`, and returns OUT's JSON.
fn run_harness(program: &Path, args: &[&str], plan: &Value) -> Value {
    let dir = tempfile_dir();
    let (plan_file, out_file) = (dir.join("plan.json"), dir.join("out.json"));
    std::fs::write(&plan_file, serde_json::to_vec(plan).unwrap()).unwrap();
    let out = Command::new(program)
        .args(args)
        .arg(&plan_file)
        .arg(&out_file)
        .current_dir(repo_root())
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", program.display()));
    assert!(
        out.status.success(),
        "{} {args:?} failed ({}):\n{}{}",
        program.display(),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let result = serde_json::from_slice(&std::fs::read(&out_file).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn tempfile_dir() -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "furbake-conformance-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

// ---- sample inputs -----------------------------------------------------------------------

/// SplitMix64: deterministic samples, so a failure reproduces.
struct Samples(u64);
impl Samples {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn between(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
    fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(
            self.between(lo, hi),
            self.between(lo, hi),
            self.between(lo, hi),
        )
    }
    fn direction(&mut self) -> Vec3 {
        loop {
            let v = self.vec(-1.0, 1.0);
            if (0.1..1.0).contains(&v.length()) {
                return v.normalize();
            }
        }
    }
    fn sign(&mut self) -> f32 {
        if self.next() < 0.5 {
            -1.0
        } else {
            1.0
        }
    }
    /// A layer, with the exact skin (0) and tip (1) among them.
    fn layer(&mut self, i: usize) -> f32 {
        match i % 8 {
            0 => 0.0,
            1 => 1.0,
            _ => self.next(),
        }
    }
}

/// One sample of every function's inputs.
struct Case {
    noise: f32,
    l: f32,
    d: f32,
    h: f32,
    dist: f32,
    g: f32,
    scale: f32,
    shift: f32,
    n: Vec3,
    rough: f32,
    ldir: Vec3,
    distortion: f32,
    v: Vec3,
    intensity: f32,
    t: Vec3,
    fur_length: f32,
    offset: Vec3,
    range: f32,
    vel: Vec3,
    tint: f32,
    colour: Vec3,
    shadow: Vec3,
    shells: f32,
    dir: Vec3,
    ref_shells: f32,
    pos: Vec3,
    flip: Vec3,
    down: Vec3,
    light: Vec3,
    sh: Vec3,
    // Wind and growth: the time (s), strength, gust frequency, eddy size and growth.
    time: f32,
    strength: f32,
    gust_hz: f32,
    eddy: f32,
    growth: f32,
}

const SAMPLES: usize = 256;
const SLOTS: usize = 16;
const OUTS: usize = 16;

/// A sample's turbulence scale: none in a third of the samples (the `k`-th of every three).
fn eddy(w: &mut Samples, k: usize) -> f32 {
    if k % 3 == 0 {
        0.0
    } else {
        w.between(0.05, 2.0)
    }
}

fn cases() -> Vec<Case> {
    let mut r = Samples(0x00C0_FFEE);
    // The wind and growth inputs come from their own stream, so the other samples stay.
    let mut w = Samples(0x0057_0A11);
    (0..SAMPLES)
        .map(|i| Case {
            noise: r.next(),
            l: r.layer(i),
            d: r.between(0.3, 3.0),
            h: r.next(),
            dist: r.next(),
            g: r.between(-0.3, 0.3),
            scale: r.between(0.0, 0.5),
            shift: r.between(-0.3, 0.3),
            n: r.direction(),
            rough: r.between(0.05, 1.0),
            ldir: r.direction(),
            distortion: r.between(0.0, 2.0),
            v: r.direction(),
            intensity: r.between(0.0, 2.0),
            t: r.direction(),
            fur_length: r.between(0.01, 0.3),
            offset: r.vec(-0.3, 0.3),
            range: r.between(0.0, 2.0),
            vel: r.vec(-2.0, 2.0),
            tint: r.between(0.5, 1.5),
            colour: r.vec(0.0, 1.0),
            shadow: r.vec(0.0, 1.0),
            shells: (1.0 + r.next() * 127.0).floor(),
            dir: r.direction(),
            ref_shells: [16.0, 32.0, 64.0][i % 3],
            pos: r.vec(-1.0, 1.0),
            flip: Vec3::new(r.sign(), r.sign(), r.sign()),
            down: r.direction(),
            light: r.vec(0.0, 3.0),
            sh: r.vec(0.0, 1.0),
            time: w.between(0.0, 4.0),
            strength: w.between(0.0, 0.5),
            gust_hz: w.between(0.0, 2.0),
            // No turbulence in a third of the samples.
            eddy: eddy(&mut w, i),
            growth: w.between(-0.2, 1.2),
        })
        .collect()
}

fn v4(v: Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

impl Case {
    /// The GLSL entry's input slots ([`ENTRY`] reads them in this order).
    fn slots(&self) -> [[f32; 4]; SLOTS] {
        [
            [self.noise, self.l, self.d, self.h],
            [self.dist, self.g, self.scale, self.shift],
            v4(self.n, self.rough),
            v4(self.ldir, self.distortion),
            v4(self.v, self.intensity),
            v4(self.t, self.fur_length),
            v4(self.offset, self.range),
            v4(self.vel, self.tint),
            v4(self.colour, self.growth),
            v4(self.shadow, self.shells),
            v4(self.dir, self.ref_shells),
            v4(self.pos, 0.0),
            v4(self.flip, self.time),
            v4(self.down, self.strength),
            v4(self.light, self.gust_hz),
            v4(self.sh, self.eddy),
        ]
    }

    /// The reference's value of every output of [`ENTRY`] (`skin`: the `FB_SKIN` build).
    fn expected(&self, p: &ShaderDefaults, skin: bool) -> [[f32; 4]; OUTS] {
        let slab = |kind, value| {
            reference::shell_slab(
                kind,
                value,
                self.dist,
                self.l,
                self.d,
                self.ref_shells,
                self.shells,
            )
        };
        let classic: Slab = slab(NoiseKind::Classic, self.noise);
        let strands: Slab = slab(NoiseKind::Strands, self.h);
        let displace = |preserve| {
            reference::displace(
                self.pos,
                self.dir,
                self.fur_length,
                self.l,
                self.offset,
                preserve,
            )
        };
        let shade = if skin {
            reference::shade_skin(p, self.n, self.v, self.ldir, self.light, self.sh)
        } else {
            reference::shade_fur(
                p, self.n, self.v, self.ldir, self.t, self.l, self.light, self.sh, self.tint,
            )
        };
        [
            [
                reference::alpha_fit(self.noise, self.l, self.d),
                reference::strand_alpha(self.h, self.dist, self.l, self.d),
                reference::occlusion(self.l),
                reference::back_sss(self.n, self.ldir, self.v, self.distortion, self.intensity),
            ],
            v4(
                reference::gravity(self.l, self.down, self.g),
                reference::slab_alpha(self.noise, self.ref_shells, self.shells),
            ),
            v4(
                reference::movement(self.l, self.offset),
                reference::slab_centre(self.l, self.shells),
            ),
            v4(
                reference::movement_offset(self.vel, self.scale, self.flip),
                reference::slab_floor(self.l, self.shells),
            ),
            v4(displace(false), classic.alpha),
            v4(displace(true), classic.alpha * classic.layer),
            v4(
                reference::strand_tangent(self.dir, self.fur_length, self.l, self.offset),
                strands.alpha,
            ),
            v4(
                reference::root_shadow(self.colour, self.shadow, self.l, self.range),
                strands.alpha * strands.layer,
            ),
            v4(
                reference::occluded_ambient(self.colour, self.shadow, self.l, self.range),
                classic.peak,
            ),
            v4(
                reference::ibl_diffuse(self.colour, self.sh - Vec3::splat(0.5)),
                strands.peak,
            ),
            [
                reference::hair_specular(self.t, self.n, self.v, self.ldir, self.shift, self.rough),
                reference::ggx_specular(self.n, self.v, self.ldir, self.rough, 0.04),
                reference::spec_exponent(self.rough),
                0.0,
            ],
            v4(
                reference::bound_offset(self.offset, self.dir, self.fur_length * self.l),
                reference::slab_samples(self.ref_shells, self.shells) as f32,
            ),
            v4(
                reference::wind(
                    self.l,
                    self.pos,
                    self.time,
                    self.down,
                    self.strength,
                    self.gust_hz,
                    self.eddy,
                ),
                reference::wind_turbulence(self.pos, self.phase(), self.eddy),
            ),
            v4(
                reference::grow(self.pos, self.dir, self.fur_length, self.l, self.growth),
                reference::wind_gust(self.phase()),
            ),
            {
                let drift = self.drift();
                let oblique = reference::shell_slab_column(
                    NoiseKind::Strands,
                    |j| self.column(j),
                    self.l,
                    self.d,
                    self.ref_shells,
                    self.shells,
                );
                [
                    drift.x,
                    drift.y,
                    oblique.alpha,
                    oblique.alpha * oblique.layer,
                ]
            },
            v4(shade, 0.0),
        ]
    }

    /// [`reference::slab_drift`]'s inputs: the derivatives of a fragment, two independent
    /// directions in the surface (as ENTRY builds them): (strand, dp_dx, dp_dy, duv_dx, duv_dy).
    fn drift_inputs(&self) -> (Vec3, Vec3, Vec3, Vec2, Vec2) {
        let dp_dx = self.n.cross(self.t).normalize() * 0.01;
        let dp_dy = self.n.cross(dp_dx) + 0.3 * dp_dx;
        let (duv_dx, duv_dy) = (self.vel.truncate() * 0.02, self.pos.truncate() * 0.02);
        (self.dir * self.fur_length, dp_dx, dp_dy, duv_dx, duv_dy)
    }

    fn drift(&self) -> Vec2 {
        let (strand, dp_dx, dp_dy, duv_dx, duv_dy) = self.drift_inputs();
        reference::slab_drift(self.v, self.n, strand, dp_dx, dp_dy, duv_dx, duv_dy)
    }

    /// Sub-slab `j`'s (value, dist) in a column whose sub-slabs all differ (as ENTRY builds it).
    fn column(&self, j: u32) -> (f32, f32) {
        let fract = |x: f32| x - x.floor();
        (
            fract(self.h + 0.37 * j as f32),
            fract(self.dist + 0.61 * j as f32),
        )
    }

    /// The wind's phase, `2 pi gust_hz t`.
    fn phase(&self) -> f32 {
        2.0 * std::f32::consts::PI * self.gust_hz * self.time
    }
}

/// What each output texel holds, per component (for the messages, and the controls).
const OUT_NAMES: [[&str; 4]; OUTS] = [
    ["alpha_fit", "strand_alpha", "occlusion", "back_sss"],
    ["gravity", "gravity", "gravity", "slab_alpha"],
    ["movement", "movement", "movement", "slab_centre"],
    [
        "movement_offset",
        "movement_offset",
        "movement_offset",
        "slab_floor",
    ],
    [
        "displace",
        "displace",
        "displace",
        "shell_slab classic alpha",
    ],
    [
        "displace preserve",
        "displace preserve",
        "displace preserve",
        "shell_slab classic layer",
    ],
    [
        "strand_tangent",
        "strand_tangent",
        "strand_tangent",
        "shell_slab strands alpha",
    ],
    [
        "root_shadow",
        "root_shadow",
        "root_shadow",
        "shell_slab strands layer",
    ],
    [
        "occluded_ambient",
        "occluded_ambient",
        "occluded_ambient",
        "shell_slab classic peak",
    ],
    [
        "ibl_diffuse",
        "ibl_diffuse",
        "ibl_diffuse",
        "shell_slab strands peak",
    ],
    ["hair_specular", "ggx_specular", "spec_exponent", "-"],
    [
        "bound_offset",
        "bound_offset",
        "bound_offset",
        "slab_samples",
    ],
    ["wind", "wind", "wind", "wind_turbulence"],
    ["grow", "grow", "grow", "wind_gust"],
    [
        "slab_drift",
        "slab_drift",
        "shell_slab_column strands alpha",
        "shell_slab_column strands layer",
    ],
    ["shade", "shade", "shade", "-"],
];

/// The port's functions on the slots, output `k` of a sample (the layout of [`Case::slots`]
/// and [`Case::expected`]). `fb_direct` + `fb_ambient` compose as the port's fragment shader
/// does: the root-shadowed albedo (tinted for the fur), layer 0 for the skin.
const ENTRY: &str = r#"
vec4 fb_eval(int k) {
  vec4 s0 = fb_slot(0), s1 = fb_slot(1), s2 = fb_slot(2), s3 = fb_slot(3), s4 = fb_slot(4);
  vec4 s5 = fb_slot(5), s6 = fb_slot(6), s7 = fb_slot(7), s8 = fb_slot(8), s9 = fb_slot(9);
  vec4 s10 = fb_slot(10), s11 = fb_slot(11);
  float noise = s0.x, l = s0.y, d = s0.z, h = s0.w;
  float dist = s1.x, g = s1.y, scale = s1.z, shift = s1.w;
  vec3 n = s2.xyz; float rough = s2.w;
  vec3 ldir = s3.xyz; float distortion = s3.w;
  vec3 v = s4.xyz; float intensity = s4.w;
  vec3 t = s5.xyz; float fur_length = s5.w;
  vec3 offset = s6.xyz; float range = s6.w;
  vec3 vel = s7.xyz; float tint = s7.w;
  vec3 colour = s8.xyz; float growth = s8.w;
  vec3 shadow = s9.xyz; float shells = s9.w;
  vec3 dir = s10.xyz; float ref_shells = s10.w;
  vec3 pos = s11.xyz;
  vec4 s12 = fb_slot(12), s13 = fb_slot(13), s14 = fb_slot(14), s15 = fb_slot(15);
  vec3 flip = s12.xyz, down = s13.xyz, light = s14.xyz, sh = s15.xyz;
  float time = s12.w, strength = s13.w, gust_hz = s14.w, eddy = s15.w;
  if (k == 0) return vec4(fb_alpha_fit(noise, l, d), fb_strand_alpha(h, dist, l, d), fb_occlusion(l),
                          fb_back_sss(n, ldir, v, distortion, intensity));
  if (k == 1) return vec4(fb_gravity(l, down, g), fb_slab_alpha(noise, ref_shells, shells));
  if (k == 2) return vec4(fb_movement(l, offset), fb_slab_centre(l, shells));
  if (k == 3) return vec4(fb_movement_offset(vel, scale, flip), fb_slab_floor(l, shells));
  vec3 classic = fb_shell_slab(false, noise, dist, l, d, ref_shells, shells);
  vec3 strands = fb_shell_slab(true, h, dist, l, d, ref_shells, shells);
  if (k == 4) return vec4(fb_displace(pos, dir, fur_length, l, offset, false), classic.x);
  if (k == 5) return vec4(fb_displace(pos, dir, fur_length, l, offset, true), classic.x * classic.y);
  if (k == 6) return vec4(fb_strand_tangent(dir, fur_length, l, offset), strands.x);
  if (k == 7) return vec4(fb_root_shadow(colour, shadow, l, range), strands.x * strands.y);
  if (k == 8) return vec4(fb_occluded_ambient(colour, shadow, l, range), classic.z);
  if (k == 9) return vec4(fb_ibl_diffuse(colour, sh - vec3(0.5)), strands.z);
  if (k == 10) return vec4(fb_hair_specular(t, n, v, ldir, shift, rough), fb_ggx_specular(n, v, ldir, rough, 0.04),
                           fb_spec_exponent(rough), 0.0);
  if (k == 11) return vec4(fb_bound_offset(offset, dir, fur_length * l), float(fb_slab_samples(ref_shells, shells)));
  float phase = 2.0 * PI * gust_hz * time;
  if (k == 12) return vec4(fb_wind(l, pos, time, down, strength, gust_hz, eddy), fb_wind_turbulence(pos, phase, eddy));
  if (k == 13) return vec4(fb_grow(pos, dir, fur_length, l, growth), fb_wind_gust(phase));
  if (k == 14) {
    vec3 dp_dx = normalize(cross(n, t)) * 0.01;
    vec3 dp_dy = cross(n, dp_dx) + 0.3 * dp_dx;
    vec2 drift = fb_slab_drift(v, n, dir * fur_length, dp_dx, dp_dy, vel.xy * 0.02, pos.xy * 0.02);
    vec2 column[FB_MAX_SLAB_SAMPLES];
    for (int j = 0; j < FB_MAX_SLAB_SAMPLES; j++)
      column[j] = vec2(fract(h + 0.37 * float(j)), fract(dist + 0.61 * float(j)));
    vec3 oblique = fb_shell_slab_column(true, column, l, d, ref_shells, shells);
    return vec4(drift, oblique.x, oblique.x * oblique.y);
  }
#ifdef FB_SKIN
  vec3 base = fb_root_shadow(fb_base_colour, fb_shadow_colour, 0.0, fb_shadow_range);
  return vec4(fb_direct(base, n, v, ldir, t, light) + fb_ambient(base, sh, 0.0), 0.0);
#else
  vec3 base = fb_root_shadow(fb_base_colour * tint, fb_shadow_colour, l, fb_shadow_range);
  return vec4(fb_direct(base, n, v, ldir, t, light) + fb_ambient(base, sh, l), 0.0);
#endif
}
"#;

/// The parameters the lighting outputs are evaluated with: every row of the table at a value
/// of its range other than its default (so a default typed into a port would show).
fn params() -> (ShaderDefaults, Value) {
    let mut r = Samples(0x5EED);
    let mut p = ShaderDefaults::default();
    let mut uniforms = serde_json::Map::new();
    for row in &PARAMS {
        let (lo, hi) = row.range;
        let value = match row.default {
            ParamValue::Scalar(_) => ParamValue::Scalar(r.between(lo, hi)),
            ParamValue::Vec3(_) => {
                let v = r.vec(lo, hi);
                ParamValue::Vec3([v.x, v.y, v.z])
            }
        };
        p.set(row.name, value).unwrap();
        let json = match value {
            ParamValue::Scalar(x) => json!(x),
            ParamValue::Vec3(v) => json!(v),
        };
        uniforms.insert(format!("fb_{}", row.name), json);
    }
    (p, Value::Object(uniforms))
}

/// |port - reference| <= TOLERANCE * max(1, |reference|): SwiftShader's float32 against glam's,
/// as `shader_math.rs` holds the WGSL (measured worst: see the test's output, `--nocapture`).
const TOLERANCE: f32 = 1e-5;

/// The tolerance of one output. The strand lobe is sin^p with p up to ~200 at low roughness:
/// pow amplifies a 1-ulp difference in its argument p-fold, so it (and the fur's shading, which
/// adds it, at the parameters' roughness) is held to max(TOLERANCE, 2e-7 * p), as in
/// shader_math.rs. The wind is made of sines, and a GPU's sin is only as precise as the APIs
/// ask: SIN_ERROR absolute (SwiftShader's stays under 0.4 of the bounds below), so the wind's
/// outputs are held to that error times the sines' weights in them (docs/technique.md "Wind":
/// 0.3 in the gust factor, 2 x 0.3 in the turbulence's product, their sum times
/// `l^3 * strength` in the wind).
fn tolerance(name: &str, case: &Case, p: &ShaderDefaults) -> f32 {
    let wind_weight = case.l.powi(3) * case.strength * case.down.length();
    match name {
        "hair_specular" => TOLERANCE.max(2e-7 * reference::spec_exponent(case.rough)),
        "shade" => TOLERANCE.max(2e-7 * reference::spec_exponent(p.roughness)),
        "wind_gust" => TOLERANCE.max(0.3 * SIN_ERROR),
        "wind_turbulence" => TOLERANCE.max(0.6 * SIN_ERROR),
        "wind" => TOLERANCE.max(0.9 * SIN_ERROR * wind_weight),
        _ => TOLERANCE,
    }
}

/// The absolute error Vulkan and OpenGL allow a GPU's sin (2^-11, on [-pi, pi]).
const SIN_ERROR: f32 = 1.0 / 2048.0;

/// A mismatch: (function, sample, port, reference).
type Mismatch = (&'static str, usize, f32, f32);

/// A harness's JSON array of numbers.
fn floats(v: &Value) -> Vec<f32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}

/// One variant's outputs against the reference: the mismatches, and the worst error of each
/// function in units of its tolerance.
fn mismatches(
    got: &Value,
    expected: &[[[f32; 4]; OUTS]],
    cases: &[Case],
    p: &ShaderDefaults,
) -> (Vec<Mismatch>, Vec<(&'static str, f32)>) {
    let got = floats(got);
    assert_eq!(got.len(), SAMPLES * OUTS * 4);
    let mut bad = Vec::new();
    let mut worst: Vec<(&'static str, f32)> = Vec::new();
    for (i, (want, case)) in expected.iter().zip(cases).enumerate() {
        for (k, texel) in want.iter().enumerate() {
            for (c, &cpu) in texel.iter().enumerate() {
                let name = OUT_NAMES[k][c];
                let gpu = got[(i * OUTS + k) * 4 + c];
                let err = (gpu - cpu).abs() / (tolerance(name, case, p) * cpu.abs().max(1.0));
                // NaN counts as a mismatch.
                if !(err <= 1.0) {
                    bad.push((name, i, gpu, cpu));
                }
                match worst.iter_mut().find(|(n, _)| *n == name) {
                    Some(w) => w.1 = w.1.max(err),
                    None => worst.push((name, err)),
                }
            }
        }
    }
    (bad, worst)
}

fn report(bad: &[(&str, usize, f32, f32)]) -> String {
    bad.iter()
        .take(12)
        .map(|(f, i, gpu, cpu)| format!("  {f} sample {i}: port {gpu}, reference {cpu}\n"))
        .collect()
}

#[test]
fn three_glsl_functions_match_the_reference() {
    let Some(node) = node(true) else { return };
    let cases = cases();
    let (p, uniforms) = params();
    let inputs: Vec<f32> = cases.iter().flat_map(|c| c.slots()).flatten().collect();
    // Controls: the port with one constant (from the generated defines, written as the Rust
    // constant) or one formula changed. Each must be caught, at the function it changes.
    let controls = [
        (
            "bend_cap",
            vec![(
                format!("#define FB_BEND_CAP {BEND_CAP:?}"),
                format!("#define FB_BEND_CAP {:?}", BEND_CAP * 0.9),
            )],
            "bound_offset",
        ),
        (
            "occlusion",
            vec![(
                "return pow(l, 2.2) + 0.04;".to_string(),
                "return pow(l, 2.2) + 0.05;".to_string(),
            )],
            "occlusion",
        ),
        (
            "ggx",
            vec![(
                "(roughness + 1.0) / 8.0".to_string(),
                "(roughness + 1.0) / 7.0".to_string(),
            )],
            "ggx_specular",
        ),
        (
            "slab_samples",
            vec![(
                format!("#define FB_MAX_SLAB_SAMPLES {MAX_SLAB_SAMPLES}"),
                "#define FB_MAX_SLAB_SAMPLES 8".to_string(),
            )],
            "slab_samples",
        ),
        (
            "wind_gust",
            vec![(
                "0.7 + 0.3 * (0.6 * sin(phase)".to_string(),
                "0.7 + 0.3 * (0.5 * sin(phase)".to_string(),
            )],
            "wind_gust",
        ),
        (
            "grow",
            vec![(
                "fur_length * l * (1.0 - max(growth, 0.0))".to_string(),
                "fur_length * l * (1.0 - growth)".to_string(),
            )],
            "grow",
        ),
    ];
    let mut variants = vec![
        json!({ "name": "fur" }),
        json!({ "name": "skin", "defines": ["FB_SKIN"] }),
    ];
    for (name, replace, _) in &controls {
        variants.push(json!({ "name": name, "replace": replace }));
    }
    let plan = json!({
        "slots": SLOTS, "outs": OUTS, "entry": ENTRY, "inputs": inputs, "uniforms": uniforms,
        "variants": variants,
    });
    let script = repo_root().join("tests/three/conformance.mjs");
    let out = run_harness(
        &node,
        &[
            script.to_str().unwrap(),
            "glsl",
            "--chromium",
            chromium().to_str().unwrap(),
        ],
        &plan,
    );
    let variants = &out["variants"];
    let fur: Vec<_> = cases.iter().map(|c| c.expected(&p, false)).collect();
    let skin: Vec<_> = cases.iter().map(|c| c.expected(&p, true)).collect();
    for (name, expected) in [("fur", &fur), ("skin", &skin)] {
        let (bad, worst) = mismatches(&variants[name], expected, &cases, &p);
        for (f, err) in worst.into_iter().filter(|(f, _)| *f != "-") {
            println!("{name:<5} {f:<26} worst error {err:.2} x its tolerance");
        }
        assert!(
            bad.is_empty(),
            "the three.js port's GLSL ({name} build, {}) differs from the reference in {} values:\n{}",
            out["chromium"],
            bad.len(),
            report(&bad)
        );
    }
    for (name, _, breaks) in &controls {
        let (bad, _) = mismatches(&variants[*name], &fur, &cases, &p);
        assert!(
            bad.iter().any(|(f, ..)| f == breaks),
            "control `{name}` (the port with one change) was not caught at {breaks}: {} mismatches\n{}",
            bad.len(),
            report(&bad)
        );
    }
}

// ---- springs -------------------------------------------------------------------------------

/// A step sequence: several frame rates, long frames split into sub-steps, one past
/// SPRING_MAX_SUBSTEPS, and steps the spring must ignore (0, negative).
fn spring_steps() -> Vec<[f32; 4]> {
    let mut r = Samples(0x5E1F);
    let dts = [
        1.0 / 60.0,
        1.0 / 240.0,
        1.0 / 30.0,
        1e-3,
        0.25,
        3.0,
        0.0,
        -0.5,
        1.0 / 144.0,
    ];
    (0..60)
        .map(|i| {
            let t = r.vec(-2.0, 2.0);
            [t.x, t.y, t.z, dts[i % dts.len()]]
        })
        .collect()
}

/// The Rust spring from `initial` through the steps: [value, rate] after each.
fn spring_reference(initial: Vec3, steps: &[[f32; 4]]) -> Vec<[f32; 6]> {
    let mut s = SpringDamper {
        value: initial,
        ..SpringDamper::default()
    };
    steps
        .iter()
        .map(|&[x, y, z, dt]| {
            s.step(Vec3::new(x, y, z), dt);
            [
                s.value.x, s.value.y, s.value.z, s.rate.x, s.rate.y, s.rate.z,
            ]
        })
        .collect()
}

/// Relative tolerance of a spring trajectory (the JS port steps in float64, Blender's Vector
/// in float32, both against the Rust's float32 over hundreds of sub-steps).
const SPRING_TOLERANCE: f64 = 1e-4;

/// The first step where the port's trajectory leaves the reference's, if any.
fn spring_mismatch(got: &Value, want: &[[f32; 6]]) -> Option<String> {
    let got = got.as_array().unwrap();
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        for (c, &w) in w.iter().enumerate() {
            let g = g[c].as_f64().unwrap();
            if !((g - w as f64).abs() <= SPRING_TOLERANCE * (w as f64).abs().max(1.0)) {
                return Some(format!("step {i} component {c}: port {g}, reference {w}"));
            }
        }
    }
    None
}

/// The SH of `skyGradientProbe` (before three's cosine convolution) against
/// `SkyGradient::project_sh9` (after it: divided back by its band factors, 1, 2/3, 1/4), in
/// units of the largest coefficient (float64 sums in JS, float32 in Rust, over 18,432 terms).
const SKY_TOLERANCE: f32 = 1e-4;

fn sky_mismatch(got: &Value, sky: &SkyGradient) -> Option<String> {
    let want: Vec<f32> = sky
        .project_sh9()
        .0
        .iter()
        .enumerate()
        .flat_map(|(k, c)| {
            let band = match k {
                0 => 1.0,
                1..=3 => 2.0 / 3.0,
                _ => 0.25,
            };
            (*c / band).to_array()
        })
        .collect();
    let got = floats(got);
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    (0..want.len())
        .find(|&i| !((got[i] - want[i]).abs() <= SKY_TOLERANCE * scale))
        .map(|i| {
            format!(
                "coefficient {} channel {}: port {}, reference {}",
                i / 3,
                i % 3,
                got[i],
                want[i]
            )
        })
}

#[test]
fn three_js_spring_and_sky_match_the_reference() {
    let Some(node) = node(false) else { return };
    let steps = spring_steps();
    let sky = SkyGradient::default();
    // Control for the sky: the port's projection of a zenith 2 % brighter.
    let brighter = SkyGradient {
        zenith: sky.zenith * 1.02,
        ..sky
    };
    let plan = json!({
        "steps": steps,
        "spring": [
            { "name": "port" },
            // Control: the same spring 5 % stiffer in frequency, through the port's own API.
            { "name": "control", "hz": SPRING_HZ * 1.05, "ratio": SPRING_DAMPING_RATIO },
        ],
        "sky": [
            { "name": "port" },
            { "name": "control", "args": { "zenith": brighter.zenith.to_array(),
              "horizon": sky.horizon.to_array(), "ground": sky.ground.to_array() } },
        ],
    });
    let script = repo_root().join("tests/three/conformance.mjs");
    let out = run_harness(&node, &[script.to_str().unwrap(), "js"], &plan);
    let want = spring_reference(Vec3::ZERO, &steps);
    if let Some(m) = spring_mismatch(&out["spring"]["port"], &want) {
        panic!("furbake.js SpringDamper differs from furbake_technique::spring: {m}");
    }
    assert!(
        spring_mismatch(&out["spring"]["control"], &want).is_some(),
        "control (SPRING_HZ * 1.05) was not caught"
    );
    if let Some(m) = sky_mismatch(&out["sky"]["port"], &sky) {
        panic!(
            "furbake.js skyGradientProbe() differs from SkyGradient::default().project_sh9(): {m}"
        );
    }
    assert!(
        sky_mismatch(&out["sky"]["control"], &sky).is_some(),
        "control (skyGradientProbe with a zenith 2 % brighter) was not caught"
    );
}

// ---- Blender ---------------------------------------------------------------------------------

fn bpy() -> bool {
    let out = Command::new(python()).args(["-c", "import bpy"]).output();
    let why = match out {
        Ok(o) if o.status.success() => return true,
        Ok(o) => format!(
            "{} has no bpy: {}",
            python(),
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Err(e) => format!("cannot run {}: {e}", python()),
    };
    unavailable::<()>(
        "Blender",
        &why,
        "FURBAKE_REQUIRE_BLENDER",
        "tests/blender/setup.sh",
    );
    false
}

/// One object of the motion group's samples: its modifier inputs and its points.
struct MotionObject {
    gravity: f32,
    down: Vec3,
    scale: f32,
    flip: Vec3,
    velocity: Vec3,
    fur_length: f32,
    wind_direction: Vec3,
    wind_strength: f32,
    gust_hz: f32,
    eddy: f32,
    growth: f32,
    points: Vec<(Vec3, Vec3, f32)>,
}

/// The scene frame and frame rate the motion group is evaluated at: its wind's time is
/// `frame / fps` seconds.
const MOTION_FRAME: i32 = 37;
const MOTION_FPS: i32 = 24;

fn motion_objects() -> Vec<MotionObject> {
    let mut r = Samples(0xB1E4);
    // The wind and growth inputs come from their own stream, so the other samples stay.
    let mut w = Samples(0x3157_0A11);
    (0..12)
        .map(|k| MotionObject {
            gravity: r.between(-0.3, 0.3),
            down: r.direction(),
            scale: r.between(0.0, 0.5),
            flip: Vec3::new(r.sign(), r.sign(), r.sign()),
            velocity: r.vec(-3.0, 3.0),
            fur_length: r.between(0.02, 0.3),
            wind_direction: w.direction(),
            wind_strength: w.between(0.0, 0.3),
            gust_hz: w.between(0.0, 2.0),
            // No turbulence on a third of the objects; growth 0 (which deletes the fur) is
            // left to the picture tests: here every point stays.
            eddy: eddy(&mut w, k),
            growth: w.between(0.05, 1.2),
            points: (0..16)
                .map(|i| (r.vec(-1.0, 1.0), r.direction(), r.layer(i)))
                .collect(),
        })
        .collect()
}

impl MotionObject {
    fn json(&self) -> Value {
        let points: Vec<Value> = self
            .points
            .iter()
            .map(|(pos, dir, l)| json!({ "pos": pos.to_array(), "dir": dir.to_array(), "l": l }))
            .collect();
        json!({
            "gravity": self.gravity, "down": self.down.to_array(), "movement_scale": self.scale,
            "flip": self.flip.to_array(), "velocity": self.velocity.to_array(),
            "fur_length": self.fur_length, "wind_direction": self.wind_direction.to_array(),
            "wind_strength": self.wind_strength, "wind_gust_hz": self.gust_hz,
            "wind_turbulence_scale": self.eddy, "growth": self.growth, "points": points,
        })
    }

    /// The reference's displaced points: gravity + movement + wind at `growth`, bounded
    /// (`displace`, length not preserved, as the Blender group does). The wind's point is the
    /// root in glTF's axes (Blender's (x, y, z) is glTF's (x, -z, y)).
    fn expected(&self) -> Vec<Vec3> {
        let m = reference::movement_offset(self.velocity, self.scale, self.flip);
        let time = MOTION_FRAME as f32 / MOTION_FPS as f32;
        let growth = self.growth.max(0.0);
        self.points
            .iter()
            .map(|&(pos, dir, l)| {
                let root = pos - dir * self.fur_length * l;
                let wind = reference::wind(
                    l,
                    Vec3::new(root.x, root.z, -root.y),
                    time,
                    self.wind_direction,
                    self.wind_strength,
                    self.gust_hz,
                    self.eddy,
                );
                let offset = reference::gravity(l, self.down, self.gravity)
                    + reference::movement(l, m)
                    + wind;
                let grown = reference::grow(pos, dir, self.fur_length, l, self.growth);
                reference::displace(
                    grown,
                    dir,
                    self.fur_length * growth,
                    l,
                    offset * growth,
                    false,
                )
            })
            .collect()
    }
}

/// Tolerance of the motion group (Blender's float32 nodes against glam's float32).
const MOTION_TOLERANCE: f32 = 1e-5;

fn motion_mismatch(got: &Value, want: &[Vec3]) -> Option<String> {
    let got = got.as_array().unwrap();
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let g = Vec3::new(
            g[0].as_f64().unwrap() as f32,
            g[1].as_f64().unwrap() as f32,
            g[2].as_f64().unwrap() as f32,
        );
        if !((g - *w).abs().max_element() <= MOTION_TOLERANCE * w.abs().max_element().max(1.0)) {
            return Some(format!("point {i}: port {g}, reference {w}"));
        }
    }
    None
}

#[test]
fn blender_spring_and_motion_nodes_match_the_reference() {
    if !bpy() {
        return;
    }
    let steps = spring_steps();
    let initial = Vec3::new(0.3, -0.2, 0.1);
    let objects = motion_objects();
    let plan = json!({
        "spring": { "initial": initial.to_array(), "steps": steps },
        "motion": {
            "objects": objects.iter().map(MotionObject::json).collect::<Vec<_>>(),
            "frame": MOTION_FRAME, "fps": MOTION_FPS,
        },
        "variants": [
            { "name": "port" },
            // Controls: one of the generated constants changed in the add-on's modules.
            { "name": "spring_hz", "set": [["technique", "SPRING_HZ", SPRING_HZ * 1.05]] },
            { "name": "bend_cap", "set": [["motion", "BEND_CAP", BEND_CAP * 0.9]] },
        ],
    });
    let script = repo_root().join("tests/blender/conformance.py");
    let out = run_harness(Path::new(&python()), &[script.to_str().unwrap()], &plan);
    let v = &out["variants"];
    let spring = spring_reference(initial, &steps);
    let motion: Vec<Vec3> = objects.iter().flat_map(MotionObject::expected).collect();
    if let Some(m) = spring_mismatch(&v["port"]["spring"], &spring) {
        panic!("motion.py Spring differs from furbake_technique::spring: {m}");
    }
    if let Some(m) = motion_mismatch(&v["port"]["motion"], &motion) {
        panic!("the \"furbake motion\" node group differs from reference::displace: {m}");
    }
    assert!(
        spring_mismatch(&v["spring_hz"]["spring"], &spring).is_some(),
        "control (technique.SPRING_HZ * 1.05) was not caught"
    );
    assert!(
        motion_mismatch(&v["bend_cap"]["motion"], &motion).is_some(),
        "control (motion.BEND_CAP * 0.9) was not caught"
    );
}

// ---- Blender shader node groups --------------------------------------------------------------

/// One evaluation of the add-on's shader node groups: a group (a `material.FUNCTIONS` name, or
/// `fur`, the "furbake fur" group), the output read, and per sample the group's inputs (by
/// socket name) and the reference's value of that output (a scalar in all three channels).
struct Evaluation {
    name: &'static str,
    group: &'static str,
    output: &'static str,
    samples: Vec<Value>,
    expected: Vec<Vec3>,
}

fn evaluation(
    name: &'static str,
    group: &'static str,
    output: &'static str,
    cases: &[Case],
    sample: impl Fn(usize, &Case) -> (Value, Vec3),
) -> Evaluation {
    let (samples, expected) = cases.iter().enumerate().map(|(i, c)| sample(i, c)).unzip();
    Evaluation {
        name,
        group,
        output,
        samples,
        expected,
    }
}

/// Every function of the add-on's shader that has a reference, and the "furbake fur" group
/// composing them, on the shared samples. A strand height of 0 (between strands: `dist` 1) on 3
/// samples in 16, at layer 0, 1 and another; the strands fur with `shells >= reference_shells`,
/// where [`reference::shell_slab`] takes one sample as the add-on does.
fn shader_evaluations(cases: &[Case]) -> Vec<Evaluation> {
    let one = Vec3::ONE;
    let h = |i: usize, c: &Case| if i % 16 < 3 { 0.0 } else { c.h };
    let fur = |c: &Case, strands: bool, value: f32, shells: f32| {
        json!({
            "Layer": c.l, "Noise": [value, value, value], "Noise Alpha": value * (1.0 - c.dist),
            "Strands": if strands { 1.0 } else { 0.0 }, "Density": c.d, "Fin": 0.0,
            "Shells": shells, "Reference Shells": c.ref_shells, "Base Colour": c.colour.to_array(),
            "Shadow Colour": c.shadow.to_array(), "Shadow Range": c.range,
        })
    };
    // Blender lights the albedo itself: the root shadow darkens it, as `shade_fur`'s `base`. The
    // layer occlusion is the viewer's on the ambient only: on the albedo (the group's Occlusion
    // weight 1; 0 by default) it darkens it too.
    let albedo = |c: &Case, base: Vec3, l: f32| reference::root_shadow(base, c.shadow, l, c.range);
    let occluded = |c: &Case, base: Vec3, l: f32| {
        albedo(c, base, l) * reference::occluded_ambient(one, c.shadow, l, c.range)
    };
    let with_occlusion = |mut v: Value| {
        v["Occlusion"] = json!(1.0);
        v
    };
    let strands_shells = |c: &Case| c.shells.max(c.ref_shells);
    let strands_slab = move |i: usize, c: &Case, ref_shells: f32, shells: f32| {
        let hi = h(i, c);
        reference::shell_slab(NoiseKind::Strands, hi, c.dist, c.l, c.d, ref_shells, shells)
    };
    let mut evaluations = vec![
        evaluation("alpha_fit", "alpha_fit", "Alpha", cases, |_, c| {
            (
                json!({ "Noise": c.noise, "Layer": c.l, "Density": c.d }),
                Vec3::splat(reference::alpha_fit(c.noise, c.l, c.d)),
            )
        }),
        evaluation("strand_alpha", "strand_alpha", "Alpha", cases, |i, c| {
            (
                json!({ "Height": h(i, c), "Dist": c.dist, "Layer": c.l, "Density": c.d }),
                Vec3::splat(reference::strand_alpha(h(i, c), c.dist, c.l, c.d)),
            )
        }),
        evaluation("slab_alpha", "slab_alpha", "Alpha", cases, |_, c| {
            (
                json!({ "Alpha": c.noise, "Reference Shells": c.ref_shells, "Shells": c.shells }),
                Vec3::splat(reference::slab_alpha(c.noise, c.ref_shells, c.shells)),
            )
        }),
        evaluation("slab_floor", "slab_floor", "Layer", cases, |_, c| {
            (
                json!({ "Layer": c.l, "Shells": c.shells }),
                Vec3::splat(reference::slab_floor(c.l, c.shells)),
            )
        }),
        evaluation("slab_centre", "slab_centre", "Layer", cases, |_, c| {
            (
                json!({ "Layer": c.l, "Shells": c.shells }),
                Vec3::splat(reference::slab_centre(c.l, c.shells)),
            )
        }),
        evaluation("root_shadow", "root_shadow", "Colour", cases, |_, c| {
            (
                json!({ "Base": c.colour.to_array(), "Shadow": c.shadow.to_array(),
                        "Layer": c.l, "Range": c.range }),
                reference::root_shadow(c.colour, c.shadow, c.l, c.range),
            )
        }),
        evaluation("occlusion", "occlusion", "Occlusion", cases, |_, c| {
            (
                json!({ "Layer": c.l }),
                Vec3::splat(reference::occlusion(c.l)),
            )
        }),
        evaluation(
            "occluded_ambient",
            "occluded_ambient",
            "Colour",
            cases,
            |_, c| {
                (
                    json!({ "SH": c.sh.to_array(), "Shadow": c.shadow.to_array(),
                        "Layer": c.l, "Range": c.range }),
                    reference::occluded_ambient(c.sh, c.shadow, c.l, c.range),
                )
            },
        ),
        evaluation("slab_drift", "slab_drift", "Drift", cases, |_, c| {
            let (strand, dp_dx, dp_dy, duv_dx, duv_dy) = c.drift_inputs();
            (
                json!({ "V": c.v.to_array(), "N": c.n.to_array(), "Strand": strand.to_array(),
                        "dP dx": dp_dx.to_array(), "dP dy": dp_dy.to_array(),
                        "dUV dx": duv_dx.extend(0.0).to_array(),
                        "dUV dy": duv_dy.extend(0.0).to_array() }),
                c.drift().extend(0.0),
            )
        }),
        evaluation("fur classic alpha", "fur", "Alpha", cases, |_, c| {
            let slab = reference::shell_slab(
                NoiseKind::Classic,
                c.noise,
                c.dist,
                c.l,
                c.d,
                c.ref_shells,
                c.shells,
            );
            (fur(c, false, c.noise, c.shells), Vec3::splat(slab.alpha))
        }),
        evaluation("fur classic albedo", "fur", "Albedo", cases, |_, c| {
            (fur(c, false, c.noise, c.shells), albedo(c, c.colour, c.l))
        }),
        evaluation(
            "fur classic albedo occluded",
            "fur",
            "Albedo",
            cases,
            |_, c| {
                let inputs = with_occlusion(fur(c, false, c.noise, c.shells));
                (inputs, occluded(c, c.colour, c.l))
            },
        ),
        evaluation("fur strands alpha", "fur", "Alpha", cases, |i, c| {
            let shells = strands_shells(c);
            let slab = reference::shell_slab(
                NoiseKind::Strands,
                h(i, c),
                c.dist,
                c.l,
                c.d,
                c.ref_shells,
                shells,
            );
            (fur(c, true, h(i, c), shells), Vec3::splat(slab.alpha))
        }),
        evaluation("fur strands albedo", "fur", "Albedo", cases, |i, c| {
            let shells = strands_shells(c);
            let tint = 0.8 + 0.4 * h(i, c);
            let slab = strands_slab(i, c, c.ref_shells, shells);
            (
                fur(c, true, h(i, c), shells),
                albedo(c, c.colour * tint, slab.layer),
            )
        }),
    ];
    // Below the reference count a strands shell integrates its slab in sub-slabs: the add-on
    // unrolls the loop for the file's count (a group per count), sub-slab j >= 1 reading its
    // texel from the group's "Noise j" inputs (where the material samples the view ray). Each
    // case's reference count, its shells the nearest giving SUB_SLABS sub-slabs; a column whose
    // sub-slabs all differ ([`Case::column`]), the fragment's own texel first.
    for samples in SUB_SLABS {
        let group: &'static str = Box::leak(format!("fur@{samples}").into_boxed_str());
        let shells = |c: &Case| (c.ref_shells / samples as f32).floor().max(1.0);
        let name = |what: &str| -> &'static str {
            Box::leak(format!("fur strands {what}, {samples} sub-slabs").into_boxed_str())
        };
        let inputs = move |i: usize, c: &Case| {
            let mut v = fur(c, true, h(i, c), shells(c));
            for j in 1..samples {
                let (value, dist) = c.column(j);
                v[format!("Noise {j}")] = json!([value, value, value]);
                v[format!("Noise Alpha {j}")] = json!(value * (1.0 - dist));
            }
            v
        };
        let slab = move |i: usize, c: &Case| {
            let column = |j: u32| {
                if j == 0 {
                    (h(i, c), c.dist)
                } else {
                    c.column(j)
                }
            };
            reference::shell_slab_column(
                NoiseKind::Strands,
                column,
                c.l,
                c.d,
                c.ref_shells,
                shells(c),
            )
        };
        evaluations.push(evaluation(
            name("alpha"),
            group,
            "Alpha",
            cases,
            move |i, c| (inputs(i, c), Vec3::splat(slab(i, c).alpha)),
        ));
        evaluations.push(evaluation(
            name("albedo"),
            group,
            "Albedo",
            cases,
            move |i, c| {
                let tint = 0.8 + 0.4 * h(i, c);
                let want = albedo(c, c.colour * tint, slab(i, c).layer);
                (inputs(i, c), want)
            },
        ));
    }
    evaluations
}

/// The sub-slab counts the conformance test builds the add-on's `furbake fur` group with
/// (reference_shells / shells = 2, 4 and 8 for every case's reference count).
const SUB_SLABS: [u32; 3] = [2, 4, 8];

/// Tolerance of the shader groups, relative above 1 (Cycles' float32 node maths against
/// glam's float32; the bake writes the emission unchanged, one sample of a constant). Measured:
/// 0 for the scalar functions (the same float32 operations), 1.8e-7 for the colours (a Mix
/// node's `a (1 - t) + b t` against glam's `a + (b - a) t`); every control moves some sample
/// by more than 1e-2.
const SHADER_TOLERANCE: f32 = 1e-5;

/// One variant's bakes against the reference: the mismatches, and the worst error of each
/// evaluation in units of the tolerance.
fn shader_mismatches(
    got: &Value,
    evaluations: &[Evaluation],
) -> (Vec<Mismatch>, Vec<(&'static str, f32)>) {
    let mut bad = Vec::new();
    let mut worst = Vec::new();
    for e in evaluations {
        let got = got[e.name].as_array().unwrap();
        assert_eq!(got.len(), e.expected.len(), "{}", e.name);
        let mut w = 0.0f32;
        for (i, (g, want)) in got.iter().zip(&e.expected).enumerate() {
            for (c, want) in want.to_array().into_iter().enumerate() {
                let g = g[c].as_f64().unwrap() as f32;
                let err = (g - want).abs() / (SHADER_TOLERANCE * want.abs().max(1.0));
                w = w.max(err);
                // One line per sample.
                if !(err <= 1.0) && bad.last().map(|b: &Mismatch| (b.0, b.1)) != Some((e.name, i)) {
                    bad.push((e.name, i, g, want));
                }
            }
        }
        worst.push((e.name, w));
    }
    (bad, worst)
}

/// A control of the shader groups: (name, the group it must be caught at, the Math node's
/// operation, its input, that input's value, the edit: a value or an operation).
type ShaderControl = (
    &'static str,
    &'static str,
    &'static str,
    Option<usize>,
    f32,
    Value,
);

#[test]
fn blender_shader_node_groups_match_the_reference() {
    if !bpy() {
        return;
    }
    let cases = cases();
    let evaluations = shader_evaluations(&cases);
    // Controls: one Math node of a group the add-on built, edited (a constant or an operation),
    // each to be caught at that group: (name, group, operation, input, its value, the edit).
    #[rustfmt::skip]
    let controls: [ShaderControl; 10] = [
        ("alpha_fit 5 -> 5.5", "alpha_fit", "MULTIPLY", Some(1), 5.0, json!(5.5)),
        ("STRAND_EDGE x 1.2", "strand_alpha", "DIVIDE", Some(1), STRAND_EDGE, json!(STRAND_EDGE * 1.2)),
        ("slab_alpha 1 - x -> 0.99 - x", "slab_alpha", "SUBTRACT", Some(0), 1.0, json!(0.99)),
        ("slab_floor 1/N -> 0.9/N", "slab_floor", "DIVIDE", Some(0), 1.0, json!(0.9)),
        ("slab_centre 0.5/N -> 0.55/N", "slab_centre", "DIVIDE", Some(0), 0.5, json!(0.55)),
        ("root_shadow l * range -> l + range", "root_shadow", "MULTIPLY", None, 0.0, json!("ADD")),
        ("occlusion + 0.04 -> + 0.05", "occlusion", "ADD", Some(1), 0.04, json!(0.05)),
        ("occlusion l^2.2 -> l^2", "occlusion", "POWER", Some(1), 2.2, json!(2.0)),
        ("occluded_ambient occlusion * range -> + range", "occluded_ambient", "MULTIPLY", None, 0.0, json!("ADD")),
        ("slab_drift MIN_DRIFT_COS x 2", "slab_drift", "MAXIMUM", Some(1), MIN_DRIFT_COS, json!(2.0 * MIN_DRIFT_COS)),
    ];
    let mut variants = vec![json!({ "name": "port" })];
    for (name, group, operation, input, value, to) in &controls {
        let mut edit =
            json!({ "group": group, "operation": operation, "input": input, "value": value });
        let key = if to.is_string() {
            "set_operation"
        } else {
            "set_value"
        };
        edit[key] = to.clone();
        variants.push(json!({ "name": name, "edit": [edit] }));
    }
    // The last control: the sub-slab groups built with one sample (the add-on before it
    // unrolled the loop: a strands shell below the reference count tested once per slab).
    const NOT_UNROLLED: &str = "sub-slabs not unrolled";
    variants.push(json!({ "name": NOT_UNROLLED, "fur_samples": 1 }));
    for c in &cases {
        for samples in SUB_SLABS {
            let shells = (c.ref_shells / samples as f32).floor().max(1.0);
            assert_eq!(reference::slab_samples(c.ref_shells, shells), samples);
        }
    }
    let plan = json!({
        "shader": { "evaluations": evaluations.iter().map(|e| json!({
            "name": e.name, "group": e.group, "output": e.output, "samples": e.samples,
        })).collect::<Vec<_>>() },
        "variants": variants,
    });
    let script = repo_root().join("tests/blender/conformance.py");
    let out = run_harness(Path::new(&python()), &[script.to_str().unwrap()], &plan);
    let v = &out["variants"];
    let (bad, worst) = shader_mismatches(&v["port"]["shader"], &evaluations);
    for (name, err) in worst {
        println!("{name:<20} worst error {err:.1e} x its tolerance");
    }
    assert!(
        bad.is_empty(),
        "the Blender add-on's shader node groups differ from the reference in {} values:\n{}",
        bad.len(),
        report(&bad)
    );
    for (name, breaks, ..) in &controls {
        let (bad, worst) = shader_mismatches(&v[*name]["shader"], &evaluations);
        let mut caught: Vec<&str> = bad.iter().map(|b| b.0).collect();
        caught.dedup();
        let moved = worst.iter().fold(0.0f32, |m, w| m.max(w.1)) * SHADER_TOLERANCE;
        println!(
            "control `{name}`: {} samples caught (largest error {moved:.1e}), at {caught:?}",
            bad.len()
        );
        assert!(
            bad.iter().any(|(f, ..)| f == breaks),
            "control `{name}` (a node group with one change) was not caught at {breaks}: {} mismatches\n{}",
            bad.len(),
            report(&bad)
        );
    }
    let (bad, worst) = shader_mismatches(&v[NOT_UNROLLED]["shader"], &evaluations);
    let moved = worst.iter().fold(0.0f32, |m, w| m.max(w.1)) * SHADER_TOLERANCE;
    println!(
        "control `{NOT_UNROLLED}`: {} samples caught (largest error {moved:.1e})",
        bad.len()
    );
    for samples in SUB_SLABS {
        let at = format!("{samples} sub-slabs");
        assert!(
            bad.iter().any(|(f, ..)| f.ends_with(&at)),
            "control `{NOT_UNROLLED}` was not caught at {at}: {} mismatches\n{}",
            bad.len(),
            report(&bad)
        );
    }
}
