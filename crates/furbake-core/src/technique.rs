//! CPU reference of the technique's formulas (docs/technique.md). The viewer's WGSL
//! must agree with these to 1e-5; the baker uses [`alpha_fit`] for the stock-viewer fallback.

use glam::Vec3;

fn saturate(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}

/// The technique's alpha fit for `classic` noise: `n` noise, `l` layer, `d` density.
pub fn alpha_fit(n: f32, l: f32, d: f32) -> f32 {
    saturate((n * 2.0 - (l * l + l * n * 5.0)) * d) * n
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
    fn min_visible_noise_is_the_crossing() {
        let l = 0.2;
        let n = min_visible_noise(l, 1.0, 0.25).unwrap();
        assert!(alpha_fit(n, l, 1.0) >= 0.25);
        assert!(alpha_fit(n - 1e-3, l, 1.0) < 0.25);
        assert!(min_visible_noise(0.5, 1.0, 0.25).is_none());
    }
}
