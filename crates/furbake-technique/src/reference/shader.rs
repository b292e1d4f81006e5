//! The shader's functions beyond the technique's formulas (motion bounds, SH, specular, tone
//! mapping, the composed fur and skin colour), each mirroring the WGSL function of the same
//! name in `fur_functions.wgsl`, line for line.

use glam::Vec3;

use crate::params::ShaderDefaults;

pub use crate::constants::{BEND_CAP, MIN_HEIGHT_FRACTION};

fn saturate(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}

/// `-velocity * scale * flip`.
pub fn movement_offset(velocity: Vec3, scale: f32, flip: Vec3) -> Vec3 {
    -velocity * scale * flip
}

/// See fur_functions.wgsl `bound_offset`.
pub fn bound_offset(offset: Vec3, dir: Vec3, height: f32) -> Vec3 {
    let mut o = offset;
    let along = o.dot(dir);
    let min_along = -(1.0 - MIN_HEIGHT_FRACTION) * height;
    if along < min_along {
        o += dir * (min_along - along);
    }
    let len = o.length();
    let cap = BEND_CAP * height;
    if len > cap {
        o *= cap / len;
    }
    o
}

/// See fur_functions.wgsl `displace`.
pub fn displace(
    position: Vec3,
    dir: Vec3,
    fur_length: f32,
    l: f32,
    offset: Vec3,
    preserve: bool,
) -> Vec3 {
    let height = fur_length * l;
    if height <= 0.0 {
        return position;
    }
    let o = bound_offset(offset, dir, height);
    if !preserve {
        return position + o;
    }
    let root = position - dir * height;
    let s = dir * height + o;
    root + s.normalize() * height
}

pub fn strand_tangent(dir: Vec3, fur_length: f32, l: f32, tip_offset: Vec3) -> Vec3 {
    (dir * fur_length + 3.0 * l * l * tip_offset).normalize()
}

/// See fur_functions.wgsl `blend_joints`.
pub fn blend_joints(m: [glam::Mat4; 4], w: glam::Vec4) -> glam::Mat4 {
    m[0] * w.x + m[1] * w.y + m[2] * w.z + m[3] * w.w
}

/// See fur_functions.wgsl `Skinned`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skinned {
    pub position: Vec3,
    pub direction: Vec3,
    pub stretch: f32,
    pub normal: Vec3,
    pub velocity: Vec3,
}

/// See fur_functions.wgsl `skin_shell`.
pub fn skin_shell(
    position: Vec3,
    normal: Vec3,
    direction: Vec3,
    fur_length: f32,
    layer: f32,
    skin: glam::Mat4,
    lag: glam::Mat4,
) -> Skinned {
    let p = skin.transform_point3(position);
    let d = skin.transform_vector3(direction);
    let stretch = d.length();
    let (c0, c1, c2) = (
        skin.x_axis.truncate(),
        skin.y_axis.truncate(),
        skin.z_axis.truncate(),
    );
    let cof = glam::Mat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1));
    let det_sign = if c0.dot(c1.cross(c2)) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let root = position - direction * fur_length * layer;
    Skinned {
        position: p,
        direction: d / stretch.max(1e-20),
        stretch,
        normal: (cof * normal * det_sign).normalize(),
        velocity: (lag * root.extend(1.0)).truncate(),
    }
}

/// Nine SH coefficients (RGB), already convolved with the cosine lobe and divided by pi, so
/// [`Sh9::eval`] is the diffuse ambient colour for a normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sh9(pub [Vec3; 9]);

fn sh_basis(n: Vec3) -> [f32; 9] {
    [
        0.282095,
        0.488603 * n.y,
        0.488603 * n.z,
        0.488603 * n.x,
        1.092548 * n.x * n.y,
        1.092548 * n.y * n.z,
        0.315392 * (3.0 * n.z * n.z - 1.0),
        1.092548 * n.x * n.z,
        0.546274 * (n.x * n.x - n.y * n.y),
    ]
}

/// The viewer's environment: an analytic sky/ground gradient (zenith, horizon, ground
/// radiance, linear RGB).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyGradient {
    pub zenith: Vec3,
    pub horizon: Vec3,
    pub ground: Vec3,
}

impl Default for SkyGradient {
    fn default() -> Self {
        SkyGradient {
            zenith: Vec3::from(crate::scene::SKY_ZENITH),
            horizon: Vec3::from(crate::scene::SKY_HORIZON),
            ground: Vec3::from(crate::scene::SKY_GROUND),
        }
    }
}

impl SkyGradient {
    /// The same radiance from every direction.
    pub fn uniform(radiance: Vec3) -> Self {
        SkyGradient {
            zenith: radiance,
            horizon: radiance,
            ground: radiance,
        }
    }

    /// Radiance arriving from world direction `w` (unit).
    pub fn radiance(&self, w: Vec3) -> Vec3 {
        if w.y >= 0.0 {
            self.horizon.lerp(self.zenith, w.y.sqrt())
        } else {
            self.horizon.lerp(self.ground, (-w.y * 4.0).min(1.0))
        }
    }

    /// Projects the environment onto order-2 SH by midpoint quadrature over (theta, phi) and
    /// applies the irradiance convolution (Ramamoorthi & Hanrahan: A0 = pi, A1 = 2pi/3,
    /// A2 = pi/4), divided by pi so a constant environment c evaluates to c.
    pub fn project_sh9(&self) -> Sh9 {
        const NT: usize = 96;
        const NP: usize = 192;
        let mut c = [Vec3::ZERO; 9];
        let dt = std::f32::consts::PI / NT as f32;
        let dp = 2.0 * std::f32::consts::PI / NP as f32;
        for i in 0..NT {
            let theta = (i as f32 + 0.5) * dt;
            let (st, ct) = theta.sin_cos();
            for j in 0..NP {
                let phi = (j as f32 + 0.5) * dp;
                let w = Vec3::new(st * phi.cos(), ct, st * phi.sin());
                let l = self.radiance(w);
                let y = sh_basis(w);
                let dw = st * dt * dp;
                for k in 0..9 {
                    c[k] += l * y[k] * dw;
                }
            }
        }
        let band = |k: usize| match k {
            0 => 1.0,
            1..=3 => 2.0 / 3.0,
            _ => 0.25,
        };
        for (k, ck) in c.iter_mut().enumerate() {
            *ck *= band(k);
        }
        Sh9(c)
    }
}

impl Sh9 {
    /// See fur_functions.wgsl `sh_eval`.
    pub fn eval(&self, n: Vec3) -> Vec3 {
        let y = sh_basis(n);
        self.0
            .iter()
            .zip(y)
            .fold(Vec3::ZERO, |acc, (c, y)| acc + *c * y)
    }

    /// As the WGSL `array<vec4<f32>, 9>`.
    pub fn to_gpu(&self) -> [[f32; 4]; 9] {
        self.0.map(|c| [c.x, c.y, c.z, 0.0])
    }
}

pub fn spec_exponent(roughness: f32) -> f32 {
    let a = (roughness * roughness).max(0.03);
    2.0 / (a * a) - 2.0
}

/// Normalised Kajiya-Kay strand specular, see fur_functions.wgsl `hair_specular`.
pub fn hair_specular(t: Vec3, n: Vec3, v: Vec3, l: Vec3, shift: f32, roughness: f32) -> f32 {
    let ts = (t + n * shift).normalize();
    let h = (l + v).normalize();
    let th = ts.dot(h);
    let sin_th = (1.0 - th * th).max(0.0).sqrt();
    let p = spec_exponent(roughness);
    ((p + 2.0) / (2.0 * std::f32::consts::PI)).sqrt() * sin_th.max(1e-6).powf(p)
}

/// GGX skin specular, see fur_functions.wgsl `ggx_specular`.
pub fn ggx_specular(n: Vec3, v: Vec3, l: Vec3, roughness: f32, f0: f32) -> f32 {
    let h = (l + v).normalize();
    let nol = n.dot(l).max(1e-4);
    let nov = n.dot(v).max(1e-4);
    let noh = n.dot(h).max(0.0);
    let voh = v.dot(h).max(0.0);
    let a = (roughness * roughness).max(1e-3);
    let a2 = a * a;
    let dd = noh * noh * (a2 - 1.0) + 1.0;
    let d = a2 / (std::f32::consts::PI * dd * dd);
    let k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
    let g = (nol / (nol * (1.0 - k) + k)) * (nov / (nov * (1.0 - k) + k));
    let f = f0 + (1.0 - f0) * (1.0 - voh).powf(5.0);
    d * g * f / (4.0 * nol * nov)
}

pub fn tonemap_aces(x: Vec3) -> Vec3 {
    let num = x * (2.51 * x + 0.03);
    let den = x * (2.43 * x + 0.59) + 0.14;
    (num / den).clamp(Vec3::ZERO, Vec3::ONE)
}

/// See fur_functions.wgsl `shade_fur`.
#[allow(clippy::too_many_arguments)]
pub fn shade_fur(
    p: &ShaderDefaults,
    n: Vec3,
    v: Vec3,
    l: Vec3,
    t: Vec3,
    layer: f32,
    light_colour: Vec3,
    ambient_sh: Vec3,
    tint: f32,
) -> Vec3 {
    let shadow = Vec3::from(p.shadow_colour);
    let base = super::root_shadow(
        Vec3::from(p.base_colour) * tint,
        shadow,
        layer,
        p.shadow_range,
    );
    let ndl = saturate(n.dot(l));
    let sss = super::back_sss(n, l, v, p.sss_distortion, p.sss_intensity);
    let spec = p.specular_strength * hair_specular(t, n, v, l, p.specular_shift, p.roughness);
    let direct = base * (1.0 - p.specular_strength + sss + spec);
    let sh_result = super::occluded_ambient(ambient_sh, shadow, layer, p.shadow_range);
    let ambient = super::ibl_diffuse(base, sh_result) * base;
    direct * light_colour * ndl + ambient
}

/// See fur_functions.wgsl `shade_skin`.
pub fn shade_skin(
    p: &ShaderDefaults,
    n: Vec3,
    v: Vec3,
    l: Vec3,
    light_colour: Vec3,
    ambient_sh: Vec3,
) -> Vec3 {
    let shadow = Vec3::from(p.shadow_colour);
    let base = super::root_shadow(Vec3::from(p.base_colour), shadow, 0.0, p.shadow_range);
    let ndl = saturate(n.dot(l));
    let spec = ggx_specular(n, v, l, p.roughness, 0.04);
    let sh_result = super::occluded_ambient(ambient_sh, shadow, 0.0, p.shadow_range);
    let ambient = super::ibl_diffuse(base, sh_result) * base;
    (base * 0.96 + Vec3::splat(spec)) * light_colour * ndl + ambient
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{strand_alpha, strand_covers};

    #[test]
    fn constant_environment_gives_its_colour_for_every_normal() {
        let c = Vec3::new(0.3, 0.5, 0.7);
        let sky = SkyGradient {
            zenith: c,
            horizon: c,
            ground: c,
        };
        let sh = sky.project_sh9();
        for n in [
            Vec3::X,
            Vec3::Y,
            -Vec3::Y,
            Vec3::new(1.0, 1.0, -1.0).normalize(),
        ] {
            let e = sh.eval(n);
            assert!((e - c).abs().max_element() < 2e-3, "{n}: {e} vs {c}");
        }
    }

    #[test]
    fn gradient_sky_lights_up_facing_normals_more_than_down_facing() {
        let sh = SkyGradient::default().project_sh9();
        assert!(sh.eval(Vec3::Y).element_sum() > sh.eval(-Vec3::Y).element_sum() * 2.0);
    }

    #[test]
    fn strand_alpha_agrees_with_coverage() {
        for hi in 0..=10 {
            for di in 0..=10 {
                for li in 0..=10 {
                    let (h, dist, l) = (hi as f32 / 10.0, di as f32 / 10.0, li as f32 / 10.0);
                    for d in [0.5, 1.0, 2.0] {
                        assert_eq!(
                            strand_alpha(h, dist, l, d) > 0.0,
                            strand_covers(h, dist / d, l),
                            "h={h} dist={dist} l={l} d={d}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn bounded_offset_keeps_tips_outside_and_capped() {
        let dir = Vec3::Y;
        let root = Vec3::ZERO;
        for l in [0.1, 0.5, 1.0] {
            let pos = root + dir * 0.1 * l;
            for o in [
                Vec3::new(0.0, -5.0, 0.0),
                Vec3::new(3.0, -3.0, 0.0),
                Vec3::new(0.01, 0.0, 0.0),
            ] {
                for preserve in [false, true] {
                    let p = displace(pos, dir, 0.1, l, o, preserve);
                    let h = 0.1 * l;
                    assert!(
                        (p - root).dot(dir) >= MIN_HEIGHT_FRACTION * h * 0.999,
                        "{l} {o} {preserve}: {p}"
                    );
                    assert!((p - pos).length() <= (BEND_CAP + 1.0) * h + 1e-6);
                    if preserve {
                        assert!(((p - root).length() - h).abs() < 1e-5, "length kept");
                    }
                }
            }
        }
    }

    #[test]
    fn combed_fur_keeps_its_colour_under_the_highlight() {
        // A strand lying along the surface (T ⟂ n) lit and seen from above sits at the lobe's
        // peak. Its highlight must keep the fibre's hue: a white lobe there washed a combed
        // Fox out to white, dark legs included.
        let p = ShaderDefaults {
            base_colour: [0.12, 0.05, 0.02],
            ..ShaderDefaults::default()
        };
        let (n, t) = (Vec3::Y, Vec3::X);
        let (v, l) = (
            Vec3::new(0.0, 1.0, 0.3).normalize(),
            Vec3::new(0.0, 1.0, -0.3).normalize(),
        );
        assert!(
            hair_specular(t, n, v, l, p.specular_shift, p.roughness) > 1.0,
            "at the peak"
        );
        let lit = shade_fur(&p, n, v, l, t, 1.0, Vec3::ONE, Vec3::ZERO, 1.0);
        let chroma = |c: Vec3| c / (c.x + c.y + c.z);
        let (got, want) = (chroma(lit), chroma(Vec3::from(p.base_colour)));
        assert!(
            (got - want).abs().max_element() < 0.005,
            "hue {got} against the fur's {want}"
        );
    }

    #[test]
    fn hair_specular_lobe_integrates_to_about_one_at_every_roughness() {
        // Energy conservation of the normalised 1D lobe: integrate it over the angle off the
        // highlight cone (t.h = cos(th), so sin_th = sin(th)) with n = 0, shift = 0.
        let integral = |r: f32| {
            let steps = 4000;
            let sum: f32 = (0..steps)
                .map(|i| {
                    let th = (i as f32 + 0.5) / steps as f32 * std::f32::consts::PI;
                    // tangent at angle th from h = l = v = +Y.
                    let t = Vec3::new(th.sin(), th.cos(), 0.0);
                    hair_specular(t, Vec3::ZERO, Vec3::Y, Vec3::Y, 0.0, r)
                })
                .sum();
            sum * std::f32::consts::PI / steps as f32
        };
        for r in [0.3, 0.4, 0.5, 0.6, 0.7, 0.8] {
            let e = integral(r);
            assert!((0.95..1.4).contains(&e), "roughness {r}: lobe integral {e}");
        }
    }
}
