//! The CPU reference of the whole runtime technique: its formulas (docs/technique.md), here,
//! and the shader's other functions ([`shader`]: motion bounds, SH, specular, tone mapping,
//! the composed fur and skin colour), one Rust function per WGSL function of the same name.
//! `fur_functions.wgsl` must agree with them to 1e-5 (the viewer's `tests/shader_math.rs`);
//! the baker uses [`alpha_fit`] and [`shell_slab`] for the stock-viewer fallback and the LOD
//! density match.

use glam::{Vec2, Vec3};

use crate::constants::{MAX_SLAB_SAMPLES, MIN_DRIFT_COS, STRAND_EDGE};
use crate::NoiseKind;

mod shader;
pub use shader::*;

fn saturate(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}

/// An sRGB-encoded value in [0, 1] in linear light (IEC 61966-2-1): how a base colour texture,
/// a `#RRGGBB` colour and an 8-bit render are read.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A linear value in [0, 1] sRGB-encoded (IEC 61966-2-1), the inverse of [`srgb_to_linear`]:
/// how a colour is written to an 8-bit image or an sRGB texture.
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The technique's alpha fit for `classic` noise: `n` noise, `l` layer, `d` density.
pub fn alpha_fit(n: f32, l: f32, d: f32) -> f32 {
    saturate((n * 2.0 - (l * l + l * n * 5.0)) * d) * n
}

/// The opacity of one shell of `shells` as the slab of a continuous fur volume whose look is
/// authored at `reference_shells` (FORMAT.md `reference_shells`): `1 - (1 - alpha)^(N_ref / N)`.
/// Stacking `N` shells of it gives the same transmittance as `N_ref` shells of `alpha`, so the
/// shell count is a sampling choice, not a change of look. Exactly `alpha` at `N = N_ref`.
pub fn slab_alpha(alpha: f32, reference_shells: f32, shells: f32) -> f32 {
    if reference_shells == shells {
        return alpha;
    }
    let a = saturate(alpha);
    1.0 - (1.0 - a).powf(reference_shells / shells.max(1e-6))
}

/// The layer `strands` shells shade at: the centre of shell `layer`'s slab of a stack of
/// `shells`, `layer - 0.5 / shells`.
pub fn slab_centre(layer: f32, shells: f32) -> f32 {
    (layer - 0.5 / shells.max(1e-6)).max(0.0)
}

/// The layer `strands` shells test coverage at: the bottom of shell `layer`'s slab,
/// `layer - 1 / shells`. A strand tapers, so its widest part in the slab is there: the shell
/// shows whatever strand the slab holds (its projection), and the top visible shell of a strand
/// is no longer below its tip.
pub fn slab_floor(layer: f32, shells: f32) -> f32 {
    (layer - 1.0 / shells.max(1e-6)).max(0.0)
}

/// Soft coverage of a `strands` texel (height `h`, distance `dist` to the strand centre in
/// strand radii) at layer `l`, density `d` (which scales the strand radius): positive exactly
/// where [`strand_covers`]`(h, dist / d, l)`, reaching 1 within [`STRAND_EDGE`] radii inside
/// the edge (anti-aliasing the round strands).
pub fn strand_alpha(h: f32, dist: f32, l: f32, d: f32) -> f32 {
    if h <= 0.0 || l >= h {
        return 0.0;
    }
    let reach = 1.0 - l / h;
    saturate((reach - dist / d.max(1e-4)) / STRAND_EDGE)
}

/// What one shell shows of its slab at one texel ([`shell_slab`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slab {
    /// The opacity of the slab's column.
    pub alpha: f32,
    /// Its opacity-weighted mean layer: where the shell is shaded.
    pub layer: f32,
    /// The largest opacity of one sub-slab (a shell of the finer stack): what an alpha test
    /// compares with its cutoff, so a shell passes where one of the finer stack's shells in its
    /// slab would, and alpha-tested coverage does not grow as the shells get fewer and thicker.
    pub peak: f32,
}

/// How many sub-slabs a `strands` shell of a stack of `shells` integrates its slab in
/// ([`shell_slab`]): the authored stack's resolution, `ceil(reference_shells / shells)`, in `1..=MAX_SLAB_SAMPLES`.
pub fn slab_samples(reference_shells: f32, shells: f32) -> u32 {
    let m = (reference_shells / shells.max(1e-6) - 1e-3).ceil();
    m.clamp(1.0, MAX_SLAB_SAMPLES as f32) as u32
}

/// What shell `layer` of a stack of `shells` shows at one texel of a look authored at
/// `reference_shells` (FORMAT.md "Shell opacity").
///
/// A `strands` shell stands for its slab `(layer - 1/shells, layer]`: it already shows every
/// strand the slab holds (tested at the slab's floor, where a tapering strand is widest), so it
/// also takes the slab's opacity and colour. It integrates the slab's column, top down, in
/// [`slab_samples`] sub-slabs, each a shell of the finer stack of `shells * m` (tested at its
/// floor, with that stack's slab opacity, [`slab_alpha`]), composited over the ones below: its
/// opacity is the column's, and it is shaded at the column's opacity-weighted mean layer (the
/// sub-slabs' centres), which for the root shadow, linear in the layer, is the column's mean
/// colour. Below `N_ref` it so shows, per texel, what the authored stack's shells in its slab
/// show together (exactly when `N` divides `N_ref`), instead of the slab centre's colour over
/// the whole slab (the root shadow of its middle on a strand whose surface in the slab is near
/// its floor or its top). From `N_ref` up, one sample: tested at the floor, shaded at the
/// centre.
///
/// A `classic` shell is the sheet of its own layer: the fit's alpha at `layer`, with its slab's
/// opacity, shaded there. (Integrating its slab too would draw the alpha the fit puts low in the
/// slab at the slab's top: at a silhouette, fewer shells would then reach further out.)
///
/// `value` is the texel's noise value (`classic`) or strand height (`strands`), `dist` its
/// distance to the strand centre in strand radii (`strands`), `d` the density. Every sub-slab
/// reads the same texel: the column straight below the fragment ([`shell_slab_column`] follows
/// the view ray instead).
pub fn shell_slab(
    kind: NoiseKind,
    value: f32,
    dist: f32,
    layer: f32,
    d: f32,
    reference_shells: f32,
    shells: f32,
) -> Slab {
    shell_slab_column(kind, |_| (value, dist), layer, d, reference_shells, shells)
}

/// [`shell_slab`], with sub-slab `j`'s texel given by `column(j)` as (value, dist). The
/// renderers read sub-slab `j` where the view ray crosses the finer stack's shell `j` below
/// this one, `uv + drift * j / (shells * m)` ([`slab_drift`]): a ray that crosses a thick slab
/// obliquely passes the strands of a strip of the surface, not of one point, as the finer
/// stack's shells would show it. Sub-slab 0 is the fragment's own texel, so from `N_ref` shells
/// up nothing changes.
pub fn shell_slab_column(
    kind: NoiseKind,
    column: impl Fn(u32) -> (f32, f32),
    layer: f32,
    d: f32,
    reference_shells: f32,
    shells: f32,
) -> Slab {
    // A `classic` shell is the sheet of its own layer (see above): one sample.
    let m = match kind {
        NoiseKind::Classic => 1,
        NoiseKind::Strands => slab_samples(reference_shells, shells),
    };
    let fine = shells * m as f32;
    let mut through = 1.0f32;
    let (mut alpha, mut weighted, mut peak) = (0.0f32, 0.0f32, 0.0f32);
    for j in 0..m {
        let top = (layer - j as f32 / fine).max(0.0);
        let (value, dist) = column(j);
        let (a, at) = match kind {
            NoiseKind::Classic => (alpha_fit(value, top, d), top),
            NoiseKind::Strands => (
                strand_alpha(value, dist, slab_floor(top, fine), d),
                slab_centre(top, fine),
            ),
        };
        let a = slab_alpha(a, reference_shells, fine);
        peak = peak.max(a);
        let a = a * through;
        alpha += a;
        weighted += a * at;
        through -= a;
    }
    Slab {
        alpha,
        layer: if alpha > 0.0 { weighted / alpha } else { layer },
        peak,
    }
}

/// How far, in the fur's UV, the view ray moves across the surface per unit of layer it
/// descends below a shell fragment ([`shell_slab_column`]). `v`: to the viewer; `n`: the
/// surface normal; `strand`: the strand's vector over its whole length (the shells are offset
/// copies along it); `dp_dx`, `dp_dy`, `duv_dx`, `duv_dy`: the screen-space derivatives of the
/// fragment's position and fur UV, whose ratio gives the UV's gradient in the surface
/// (C. Schüler, *Normal mapping without precomputed tangents*, ShaderX5, 2006). A ray descending
/// one layer meets the shell below at `-v · (strand·n)/(v·n)`, which that shell shows at the UV of
/// its point `strand` lower down; the difference, `strand - v (strand·n)/(v·n)`, lies in the
/// surface. `v·n` is taken as at least [`MIN_DRIFT_COS`].
pub fn slab_drift(
    v: Vec3,
    n: Vec3,
    strand: Vec3,
    dp_dx: Vec3,
    dp_dy: Vec3,
    duv_dx: Vec2,
    duv_dy: Vec2,
) -> Vec2 {
    let dp_dy_perp = dp_dy.cross(n);
    let dp_dx_perp = n.cross(dp_dx);
    let det = dp_dx.dot(dp_dy_perp);
    if det.abs() < 1e-20 {
        return Vec2::ZERO;
    }
    let grad_u = (dp_dy_perp * duv_dx.x + dp_dx_perp * duv_dy.x) / det;
    let grad_v = (dp_dy_perp * duv_dx.y + dp_dx_perp * duv_dy.y) / det;
    let w = strand - v * (strand.dot(n) / v.dot(n).max(MIN_DRIFT_COS));
    Vec2::new(grad_u.dot(w), grad_v.dot(w))
}

/// The technique alpha a stock viewer's mask must reach on one of `shells` shells, so that the
/// slab's opacity ([`slab_alpha`]) reaches `threshold`: `1 - (1 - threshold)^(N / N_ref)`.
pub fn stock_threshold(threshold: f32, reference_shells: f32, shells: f32) -> f32 {
    1.0 - (1.0 - threshold).powf(shells / reference_shells.max(1e-6))
}

/// Whether a `strands` texel (height `h`, distance-to-centre `dist` in strand radii) is inside
/// its round, tapering strand at layer `l`.
pub fn strand_covers(h: f32, dist: f32, l: f32) -> bool {
    h > 0.0 && l < h && dist < 1.0 - l / h
}

/// `gravity(l) = l^3 * down * g`.
pub fn gravity(l: f32, down: Vec3, g: f32) -> Vec3 {
    l * l * l * down * g
}

/// `movement(l) = l^3 * m`.
pub fn movement(l: f32, m: Vec3) -> Vec3 {
    l * l * l * m
}

/// The wind's gust factor at phase `2 pi gust_hz t`, in [0.4, 1] (docs/technique.md "Wind").
pub fn wind_gust(phase: f32) -> f32 {
    0.7 + 0.3 * (0.6 * phase.sin() + 0.4 * (2.3 * phase + 1.3).sin())
}

/// The wind's turbulence at object-space point `p`, in [-0.3, 0.3]; 0 when `scale <= 0`.
pub fn wind_turbulence(p: Vec3, phase: f32, scale: f32) -> f32 {
    if scale <= 0.0 {
        return 0.0;
    }
    let q = p / scale;
    0.3 * (q.dot(Vec3::new(1.0, 0.6, 1.7)) + phase).sin()
        * (q.dot(Vec3::new(-0.8, 1.3, 0.5)) - 1.3 * phase + 2.1).sin()
}

/// `wind(l) = l^3 * dir * strength * (gust + turbulence)` at time `t` (s) for the strand rooted
/// at `p` (object space).
pub fn wind(
    l: f32,
    p: Vec3,
    t: f32,
    dir: Vec3,
    strength: f32,
    gust_hz: f32,
    turbulence_scale: f32,
) -> Vec3 {
    let phase = 2.0 * std::f32::consts::PI * gust_hz * t;
    let f = wind_gust(phase) + wind_turbulence(p, phase, turbulence_scale);
    l * l * l * dir * (strength * f)
}

/// The baked shell vertex at `growth`: the strand at `growth` times its length
/// (docs/technique.md "Growth").
pub fn grow(position: Vec3, dir: Vec3, fur_length: f32, l: f32, growth: f32) -> Vec3 {
    position - dir * (fur_length * l * (1.0 - growth.max(0.0)))
}

/// The technique's demo path velocity.
pub fn demo_velocity(t: f32) -> Vec3 {
    let s = 0.5 * (0.5 * std::f32::consts::PI * t).sin();
    Vec3::new(s, s, 0.0)
}

/// Back-light translucency term.
pub fn back_sss(n: Vec3, l: Vec3, v: Vec3, distortion: f32, intensity: f32) -> f32 {
    let back_dir = n * distortion + l;
    let back = (1.0 - v.dot(back_dir)).clamp(0.0, 1.0);
    saturate(back * intensity)
}

/// Root shadow on the albedo: `lerp(shadow * base, base, l * range)`.
pub fn root_shadow(base: Vec3, shadow: Vec3, l: f32, range: f32) -> Vec3 {
    (shadow * base).lerp(base, l * range)
}

/// Layer occlusion of the ambient: `l^2.2 + 0.04`.
pub fn occlusion(l: f32) -> f32 {
    l.powf(2.2) + 0.04
}

/// `lerp(shadow * sh, sh, occlusion(l) * range)`.
pub fn occluded_ambient(sh: Vec3, shadow: Vec3, l: f32, range: f32) -> Vec3 {
    (shadow * sh).lerp(sh, occlusion(l) * range)
}

/// `max(0, 0.03 * base + ambient_sh)`.
pub fn ibl_diffuse(base: Vec3, ambient_sh: Vec3) -> Vec3 {
    (0.03 * base + ambient_sh).max(Vec3::ZERO)
}

/// The smallest noise value whose alpha at layer `l` and density `d` reaches `threshold`, or
/// `None` when no value in [0, 1] does. Used for the stock-viewer mask (FORMAT.md).
pub fn min_visible_noise(l: f32, d: f32, threshold: f32) -> Option<f32> {
    if alpha_fit(1.0, l, d) < threshold {
        return None;
    }
    // Where any texel is visible (l < 0.4) the fit is increasing in n: bisect the crossing.
    let (mut lo, mut hi) = (0.0f32, 1.0f32);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if alpha_fit(mid, l, d) >= threshold {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_fit_vanishes_past_the_fit_zero_crossing() {
        // 2n - l^2 - 5ln <= 0 for every n in [0, 1] once l >= 0.4.
        for i in 0..=100 {
            let n = i as f32 / 100.0;
            assert_eq!(alpha_fit(n, 0.4, 3.0), 0.0);
        }
        assert!(alpha_fit(1.0, 0.1, 1.0) > 0.5);
    }

    #[test]
    fn slab_alpha_keeps_the_transmittance_of_the_reference_stack() {
        for a in [0.0, 0.1, 0.5, 0.9, 1.0] {
            assert_eq!(slab_alpha(a, 32.0, 32.0), a);
            for n in [8.0f32, 16.0, 64.0, 128.0] {
                let through_n = (1.0 - slab_alpha(a, 32.0, n)).powf(n);
                let through_ref = (1.0f32 - a).powf(32.0);
                assert!((through_n - through_ref).abs() < 1e-4, "{a} {n}");
            }
        }
        // More shells: each one thinner.
        assert!(slab_alpha(0.5, 32.0, 64.0) < 0.5 && slab_alpha(0.5, 32.0, 16.0) > 0.5);
        // The stock threshold is the inverse: the slab of a texel at it reaches the threshold.
        for n in [8.0f32, 32.0, 128.0] {
            let t = stock_threshold(0.25, 32.0, n);
            assert!((slab_alpha(t, 32.0, n) - 0.25).abs() < 1e-5, "{n}");
        }
        assert_eq!(slab_centre(1.0, 4.0), 0.875);
        assert_eq!(slab_floor(1.0, 4.0), 0.75);
    }

    /// A column of `shells` shells at one texel, composited top down: (opacity, mean layer).
    fn column(kind: NoiseKind, value: f32, dist: f32, shells: u32) -> (f32, f32) {
        let (mut through, mut sum) = (1.0f32, 0.0f32);
        for k in (1..=shells).rev() {
            let s = shell_slab(
                kind,
                value,
                dist,
                k as f32 / shells as f32,
                1.3,
                32.0,
                shells as f32,
            );
            sum += through * s.alpha * s.layer;
            through *= 1.0 - s.alpha;
        }
        (1.0 - through, sum / (1.0 - through).max(1e-9))
    }

    #[test]
    fn a_shell_below_the_reference_count_shows_the_authored_stack_in_its_slab() {
        assert_eq!(slab_samples(32.0, 2.0), 16);
        assert_eq!(slab_samples(32.0, 24.0), 2);
        assert_eq!(slab_samples(32.0, 32.0), 1);
        assert_eq!(slab_samples(32.0, 128.0), 1);
        assert_eq!(slab_samples(1024.0, 1.0), MAX_SLAB_SAMPLES);
        let texels = [(0.9, 0.0), (0.7, 0.3), (0.55, 0.8), (0.3, 0.5), (1.0, 0.95)];
        for kind in NoiseKind::ALL {
            for &(value, dist) in &texels {
                // From N_ref up: one sample, the shell's own alpha and layer as before.
                for n in [32.0f32, 64.0] {
                    let l = 20.0 / 32.0;
                    let s = shell_slab(kind, value, dist, l, 1.3, 32.0, n);
                    let (a, at) = match kind {
                        NoiseKind::Classic => (alpha_fit(value, l, 1.3), l),
                        NoiseKind::Strands => (
                            strand_alpha(value, dist, slab_floor(l, n), 1.3),
                            slab_centre(l, n),
                        ),
                    };
                    assert_eq!(
                        s.alpha,
                        slab_alpha(a, 32.0, n),
                        "{kind:?} {value} {dist} {n}"
                    );
                    assert_eq!(s.peak, s.alpha);
                    if a > 0.0 {
                        assert!((s.layer - at).abs() < 1e-6);
                    }
                }
                if kind == NoiseKind::Classic {
                    // Below N_ref too: one sample, the fit at the shell's layer.
                    for n in [2.0f32, 8.0] {
                        let s = shell_slab(kind, value, dist, 0.25, 1.3, 32.0, n);
                        assert_eq!(s.alpha, slab_alpha(alpha_fit(value, 0.25, 1.3), 32.0, n));
                        assert_eq!(s.peak, s.alpha);
                    }
                    continue;
                }
                // Below it, N strands shells show per texel what the 32 authored shells show:
                // the same opacity and the same opacity-weighted mean layer.
                let authored = column(kind, value, dist, 32);
                for n in [1, 2, 4, 8, 16] {
                    // An alpha test passes a shell where one of the 32 in its slab passes.
                    for k in 1..=n {
                        let l = k as f32 / n as f32;
                        let s = shell_slab(kind, value, dist, l, 1.3, 32.0, n as f32);
                        let per = 32 / n;
                        let most = (0..per)
                            .map(|j| {
                                let top = l - j as f32 / 32.0;
                                shell_slab(kind, value, dist, top, 1.3, 32.0, 32.0).alpha
                            })
                            .fold(0.0f32, f32::max);
                        assert!((s.peak - most).abs() < 1e-6, "{kind:?} {n} {k}");
                    }
                    let c = column(kind, value, dist, n);
                    assert!(
                        (c.0 - authored.0).abs() < 1e-5,
                        "{kind:?} {value} {dist} {n}"
                    );
                    if authored.0 > 1e-3 {
                        assert!(
                            (c.1 - authored.1).abs() < 1e-4,
                            "{kind:?} {value} {dist} N={n}: layer {} vs {}",
                            c.1,
                            authored.1
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn min_visible_noise_is_the_crossing() {
        let l = 0.2;
        let n = min_visible_noise(l, 1.0, 0.25).unwrap();
        assert!(alpha_fit(n, l, 1.0) >= 0.25);
        assert!(alpha_fit(n - 1e-3, l, 1.0) < 0.25);
        assert!(min_visible_noise(0.5, 1.0, 0.25).is_none());
    }

    #[test]
    fn slab_drift_follows_the_view_ray_whatever_the_screen_mapping() {
        // A flat skin z = 0 with fur UV = xy / 0.5, strands of length 0.2 straight up, seen
        // 40° off the normal in the xz plane: one layer down, the ray has moved
        // -0.2 tan(40°) in x, which is twice that in U; nothing in V. The answer must not
        // depend on how the screen's pixels map onto the surface.
        let (theta, length) = (40f32.to_radians(), 0.2);
        let v = Vec3::new(theta.sin(), 0.0, theta.cos());
        let want = Vec2::new(-2.0 * length * theta.tan(), 0.0);
        for (dp_dx, dp_dy) in [
            (Vec3::X * 0.01, Vec3::Y * 0.01),
            (Vec3::new(0.01, 0.003, 0.0), Vec3::new(-0.002, 0.008, 0.0)),
            (Vec3::new(0.0, -0.01, 0.0), Vec3::new(0.02, 0.0, 0.0)),
        ] {
            let uv = |p: Vec3| Vec2::new(p.x, p.y) / 0.5;
            let got = slab_drift(
                v,
                Vec3::Z,
                Vec3::Z * length,
                dp_dx,
                dp_dy,
                uv(dp_dx),
                uv(dp_dy),
            );
            assert!((got - want).length() < 1e-5, "{got} against {want}");
        }
        // Seen along the strands: no drift. Combed strands seen from above: the shells below
        // show the UV that the strand's lean moves there.
        let (dx, dy) = (Vec3::X * 0.01, Vec3::Y * 0.01);
        let (ux, uy) = (Vec2::X * 0.02, Vec2::Y * 0.02);
        assert_eq!(
            slab_drift(Vec3::Z, Vec3::Z, Vec3::Z * length, dx, dy, ux, uy),
            Vec2::ZERO
        );
        let combed = Vec3::new(0.1, 0.0, 0.1);
        let got = slab_drift(Vec3::Z, Vec3::Z, combed, dx, dy, ux, uy);
        assert!((got - Vec2::new(0.2, 0.0)).length() < 1e-6, "{got}");
    }

    #[test]
    fn an_oblique_column_sees_the_strand_beside_the_fragment() {
        // 8 shells of a 32-shell look: 4 sub-slabs. Over a gap between strands, the straight
        // column is empty; a column whose lower sub-slabs reach a strand beside it is not.
        let kind = NoiseKind::Strands;
        let straight = shell_slab(kind, 0.0, 1.0, 0.5, 1.0, 32.0, 8.0);
        assert_eq!(
            straight,
            shell_slab_column(kind, |_| (0.0, 1.0), 0.5, 1.0, 32.0, 8.0)
        );
        assert_eq!(straight.alpha, 0.0);
        let beside = |j: u32| if j >= 2 { (0.9, 0.2) } else { (0.0, 1.0) };
        let oblique = shell_slab_column(kind, beside, 0.5, 1.0, 32.0, 8.0);
        assert!(oblique.alpha > 0.3, "{oblique:?}");
        assert!(
            oblique.layer < 0.5 - 2.0 / 32.0,
            "seen at the lower sub-slabs: {oblique:?}"
        );
        // From N_ref shells up a shell is one sample: its own texel.
        let fine = shell_slab_column(kind, beside, 0.5, 1.0, 32.0, 32.0);
        assert_eq!(fine.alpha, 0.0);
    }

    #[test]
    fn wind_is_bounded_deterministic_and_still_without_strength_or_gusts() {
        let dir = Vec3::new(0.0, 0.0, 1.0);
        let mut seen = (f32::MAX, f32::MIN);
        for i in 0..2000 {
            let t = i as f32 * 0.037;
            let p = Vec3::new((i as f32 * 0.71).sin(), (i as f32 * 0.13).cos(), 0.3) * 2.0;
            let w = wind(1.0, p, t, dir, 0.1, 1.3, 0.25);
            // Along the direction only, the factor in [0.1, 1.3].
            assert_eq!((w.x, w.y), (0.0, 0.0));
            seen = (seen.0.min(w.z), seen.1.max(w.z));
            assert_eq!(w, wind(1.0, p, t, dir, 0.1, 1.3, 0.25), "deterministic");
            assert_eq!(wind(1.0, p, t, dir, 0.0, 1.3, 0.25), Vec3::ZERO);
            // No gusts and no turbulence: the same at every time.
            assert_eq!(
                wind(1.0, p, t, dir, 0.1, 0.0, 0.0),
                wind(1.0, p, 0.0, dir, 0.1, 0.0, 0.0)
            );
            // Grows with the layer like gravity.
            assert!((wind(0.5, p, t, dir, 0.1, 1.3, 0.25) - w * 0.125).length() < 1e-7);
        }
        assert!(
            seen.0 >= 0.1 * 0.1 - 1e-6 && seen.1 <= 0.1 * 1.3 + 1e-6,
            "{seen:?}"
        );
        // It changes with time: gusts span most of their range.
        assert!(seen.1 - seen.0 > 0.05, "{seen:?}");
        // Turbulence varies it over space at one time.
        let a = wind(1.0, Vec3::ZERO, 0.0, dir, 0.1, 1.0, 0.25);
        let b = wind(1.0, Vec3::new(0.3, 0.0, 0.0), 0.0, dir, 0.1, 1.0, 0.25);
        assert!((a - b).length() > 1e-3);
    }

    #[test]
    fn growth_one_keeps_the_baked_vertex_and_zero_puts_it_on_the_root() {
        let (root, dir) = (Vec3::new(0.5, 1.0, -0.2), Vec3::new(0.0, 0.6, 0.8));
        for l in [0.0, 0.25, 1.0] {
            let p = root + dir * 0.3 * l;
            assert_eq!(grow(p, dir, 0.3, l, 1.0), p);
            assert!((grow(p, dir, 0.3, l, 0.0) - root).length() < 1e-6);
            let half = root + dir * 0.15 * l;
            assert!((grow(p, dir, 0.3, l, 0.5) - half).length() < 1e-6);
        }
    }
}
