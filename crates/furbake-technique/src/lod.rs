//! Level-of-detail selection: which level's index range to draw, from the bounding sphere's
//! size on screen (FORMAT.md "Levels of detail"). The one rule: the viewer and the Bevy plugin
//! call it, and the three.js port reads the same constants from its generated module.

use glam::Vec3;

use crate::scene::Orbit;

/// The level thresholds (constants.rs).
pub use crate::constants::{LOD_HYSTERESIS, MAX_SHELL_SPACING_PX};

/// The sphere height (pixels) below which each level (by its shell count) is fine, by
/// [`MAX_SHELL_SPACING_PX`]: level `k` needs `fur_px / shells_k <= MAX_SHELL_SPACING_PX`
/// with `fur_px = sphere_px * fur_length / (2 * radius)`.
pub fn thresholds_px(
    shells: impl IntoIterator<Item = u32>,
    radius: f32,
    fur_length: f32,
) -> Vec<f32> {
    shells
        .into_iter()
        .map(|s| 2.0 * radius * s as f32 * MAX_SHELL_SPACING_PX / fur_length.max(1e-9))
        .collect()
}

/// Height in pixels of a bounding sphere (`centre`, `radius`, world) seen by `camera` in a
/// viewport `viewport_h` pixels high.
pub fn projected_sphere_px(camera: &Orbit, centre: Vec3, radius: f32, viewport_h: u32) -> f32 {
    sphere_px(
        camera.eye().distance(centre),
        radius,
        camera.fov_y_deg,
        viewport_h,
    )
}

/// Height in pixels of a bounding sphere of `radius` whose centre is `distance` from the eye,
/// seen through a vertical field of view `fov_y_deg` in a viewport `viewport_h` pixels high.
pub fn sphere_px(distance: f32, radius: f32, fov_y_deg: f32, viewport_h: u32) -> f32 {
    let d = distance.max(radius * 1.0001).max(1e-6);
    let half = (fov_y_deg.to_radians() * 0.5).tan();
    // The sphere's angular radius is asin(r / d); its half height on the image plane is
    // tan(asin(r/d)) / tan(fov/2) of the half viewport.
    let s = (radius / d).clamp(0.0, 0.9999);
    let t = s / (1.0 - s * s).sqrt();
    viewport_h as f32 * t / half
}

/// The camera distance (eye to `centre`) at which a bounding sphere of `radius` projects to
/// `sphere_px` pixels in a viewport `viewport_h` high: the inverse of [`projected_sphere_px`].
pub fn distance_for_sphere_px(fov_y_deg: f32, radius: f32, viewport_h: u32, sphere_px: f32) -> f32 {
    let half = (fov_y_deg.to_radians() * 0.5).tan();
    let t = sphere_px.max(1e-6) * half / viewport_h.max(1) as f32;
    let s = t / (1.0 + t * t).sqrt();
    radius / s
}

/// The sphere heights at which [`select_level`] switches between a level and the next coarser
/// one whose threshold is `threshold_px`: `[shrinking, growing]`. Shrinking, the finer level
/// holds until the sphere is [`LOD_HYSTERESIS`] below the threshold; growing, the coarser one
/// holds until it is that much above.
pub fn switch_points_px(threshold_px: f32) -> [f32; 2] {
    [
        threshold_px / (1.0 + LOD_HYSTERESIS),
        threshold_px / (1.0 - LOD_HYSTERESIS),
    ]
}

/// The position of the level to draw: of `forced` level `k` (`levels` are the file's level
/// numbers, level 0 first; past the last, the last), or by size ([`select_level`]).
pub fn select_lod(
    levels: &[u32],
    thresholds: &[f32],
    forced: Option<u32>,
    sphere_px: f32,
    current: Option<usize>,
) -> usize {
    if let Some(k) = forced {
        return levels
            .iter()
            .position(|&l| l == k)
            .unwrap_or(levels.len().saturating_sub(1));
    }
    select_level(thresholds, sphere_px, current)
}

/// The cheapest level (highest position) whose threshold the sphere's pixel height is at or
/// below (`thresholds` fall with the level: fewer shells suit a smaller image); level 0
/// when the sphere is larger than every threshold. `current`: the level drawn last frame,
/// kept until the size is [`LOD_HYSTERESIS`] past the boundary, so it does not flicker.
pub fn select_level(thresholds: &[f32], sphere_px: f32, current: Option<usize>) -> usize {
    let n = thresholds.len();
    let want = |px: f32| (0..n).rev().find(|&k| px <= thresholds[k]).unwrap_or(0);
    let wanted = want(sphere_px);
    match current {
        Some(c) if c < n && c != wanted => {
            // Finer wanted (the sphere grew): stay while 10 % less would still allow c.
            // Coarser wanted (it shrank): stay while 10 % more would still need c.
            let stay = if wanted < c {
                want(sphere_px * (1.0 - LOD_HYSTERESIS)) >= c
            } else {
                want(sphere_px * (1.0 + LOD_HYSTERESIS)) <= c
            };
            if stay {
                c
            } else {
                wanted
            }
        }
        _ => wanted,
    }
}

/// What a level multiplies the shader's `density` by: its recorded `density` over level 0's
/// (FORMAT.md: the level's density replaces the file's, so a user's own density scales alike).
pub fn density_factor(level_density: f32, level0_density: f32) -> f32 {
    level_density / level0_density.max(1e-6)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_follow_the_on_screen_size_with_hysteresis() {
        // 32 / 16 / 8 shells of a fur 1/50 of the sphere's diameter (1/16 px spacing): 100 /
        // 50 / 25 px. The rest of the test scales them to 1600 / 800 / 400.
        let t = thresholds_px([32, 16, 8], 1.0, 0.04);
        assert_eq!(t, vec![100.0, 50.0, 25.0]);
        let t: Vec<f32> = t.iter().map(|x| x * 16.0).collect();
        assert_eq!(
            select_level(&t, 2000.0, None),
            0,
            "bigger than every threshold"
        );
        assert_eq!(select_level(&t, 1000.0, None), 0);
        assert_eq!(select_level(&t, 700.0, None), 1);
        assert_eq!(select_level(&t, 100.0, None), 2);
        // Just past a boundary the current level holds; clearly past it, it switches.
        assert_eq!(
            select_level(&t, 780.0, Some(0)),
            0,
            "shrank 2.5 %: keep 32 shells"
        );
        assert_eq!(select_level(&t, 700.0, Some(0)), 1, "shrank 12 %: switch");
        assert_eq!(
            select_level(&t, 820.0, Some(1)),
            1,
            "grew 2.5 %: keep 16 shells"
        );
        assert_eq!(select_level(&t, 900.0, Some(1)), 0, "grew 12 %: switch");
        assert_eq!(select_level(&[1600.0], 10.0, Some(0)), 0, "one level");
    }

    #[test]
    fn the_switch_points_are_where_select_level_switches() {
        let t = thresholds_px([32, 16, 8], 1.0, 0.04);
        for k in 0..2 {
            let [shrink, grow] = switch_points_px(t[k + 1]);
            // Shrinking from level k: still k just above, k + 1 just below.
            assert_eq!(select_level(&t, shrink * 1.001, Some(k)), k);
            assert_eq!(select_level(&t, shrink * 0.999, Some(k)), k + 1);
            // Growing from level k + 1: still k + 1 just below, k just above.
            assert_eq!(select_level(&t, grow * 0.999, Some(k + 1)), k + 1);
            assert_eq!(select_level(&t, grow * 1.001, Some(k + 1)), k);
        }
    }

    #[test]
    fn distance_for_sphere_px_inverts_the_projection() {
        for px in [20.0, 300.0, 2000.0] {
            let d = distance_for_sphere_px(40.0, 1.5, 256, px);
            let cam = Orbit {
                azimuth_deg: 30.0,
                elevation_deg: 15.0,
                distance: d,
                target: Vec3::ONE,
                fov_y_deg: 40.0,
            };
            let back = projected_sphere_px(&cam, Vec3::ONE, 1.5, 256);
            assert!((back / px - 1.0).abs() < 1e-4, "{px}: {back}");
        }
    }

    #[test]
    fn a_forced_level_wins_over_the_size() {
        let t = [1600.0, 800.0, 400.0];
        let levels = [0, 1, 2];
        assert_eq!(select_lod(&levels, &t, Some(2), 5000.0, None), 2);
        assert_eq!(select_lod(&levels, &t, Some(0), 10.0, Some(2)), 0);
        assert_eq!(
            select_lod(&levels, &t, Some(9), 10.0, None),
            2,
            "past the last: the last"
        );
        assert_eq!(select_lod(&levels, &t, None, 100.0, None), 2, "by size");
    }

    #[test]
    fn a_sphere_filling_the_view_projects_to_the_viewport_height() {
        let cam = Orbit {
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
            distance: 10.0,
            target: Vec3::ZERO,
            fov_y_deg: 40.0,
        };
        // tan(asin(r / d)) = tan(20 deg): the sphere spans the view exactly.
        let r = 10.0 * (20f32).to_radians().sin();
        let px = projected_sphere_px(&cam, Vec3::ZERO, r, 600);
        assert!((px - 600.0).abs() < 0.5, "{px}");
        // Twice as far: about half the height.
        let far = Orbit {
            distance: 20.0,
            ..cam
        };
        let half = projected_sphere_px(&far, Vec3::ZERO, r, 600);
        assert!((half / px - 0.5).abs() < 0.03, "{half}");
    }
}
