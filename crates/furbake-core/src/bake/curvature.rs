//! Fur longer than the local radius of curvature: in concave regions the extruded shells
//! shrink, fold and finally invert (docs/technique.md, "Where shells fail"). This finds, for every
//! shell, the triangles whose extruded copy faces the other way from the base triangle, and
//! the place where that starts first.
//!
//! Shell `k` of `N` moves each vertex by `t = length * k / N` along its fur direction, so a
//! triangle's normal is a quadratic in `t`: `n(t) = n0 + t n1 + t^2 n2`. The triangle is flipped
//! while `q(t) = n(t) . n0 <= 0`; solving the quadratic gives the flipped interval of `t` for each
//! triangle at once, so the whole report costs one pass over the triangles (no per-shell
//! loop), whatever `N`. The smallest positive root over all triangles is the fur length at which
//! the mesh first inverts: a measure of the tightest concave radius the fur runs into.

use crate::prepare::in_order;
use glam::{DVec3, Vec3};

use crate::prepare::PreparedMesh;

/// Where the shells first invert.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldSite {
    /// Triangle index in the base mesh.
    pub triangle: usize,
    /// The base triangle's centroid (mesh space).
    pub position: Vec3,
    /// The extrusion distance at which it inverts (mesh units): about the local concave radius.
    pub inversion_length: f32,
    /// The first shell (1..=N) in which it is flipped.
    pub first_shell: u32,
}

/// Flipped triangles per shell and the first place the shells invert.
#[derive(Debug, Clone, PartialEq)]
pub struct FoldReport {
    pub shells: u32,
    pub length: f32,
    /// Triangles with area, per shell.
    pub triangles: usize,
    /// `flipped[k]`: triangles of shell `k` (0..=N; shell 0 is the skin, always 0) that face
    /// the other way from their base triangle.
    pub flipped: Vec<u32>,
    /// The triangle that inverts at the smallest extrusion, when any does within the fur.
    pub worst: Option<FoldSite>,
    /// The longest fur at which at most [`ADVICE_AREA`] of the surface area (by base triangle)
    /// has started to invert: the length the warning advises. `None` when nothing folds.
    pub usable_length: Option<f32>,
}

/// The fold warning advises the length at which at most this fraction of the area folds.
pub const ADVICE_AREA: f64 = 0.005;
/// Below this fraction of the requested length, shortening is no advice a user can take: the
/// folds are in the geometry (faces whose fur direction points into the surface, overlapping
/// sheets), and the warning says so instead.
pub const MIN_ADVICE: f32 = 0.1;

impl FoldReport {
    /// Whether any shell has a flipped triangle.
    pub fn any(&self) -> bool {
        self.worst.is_some()
    }

    /// Flipped fraction of the outermost shell.
    pub fn tip_fraction(&self) -> f32 {
        let last = self.flipped.last().copied().unwrap_or(0);
        last as f32 / self.triangles.max(1) as f32
    }

    /// A one-line warning for the command line, or `None` when nothing folds.
    pub fn warning(&self) -> Option<String> {
        let w = self.worst?;
        let total: u64 = self.flipped.iter().map(|&f| f as u64).sum();
        let shells_hit = self.flipped.iter().filter(|&&f| f > 0).count();
        let usable = self.usable_length.unwrap_or(0.0);
        let advice = if usable >= MIN_ADVICE * self.length {
            format!(
                "For under {:.1} % of the surface folded, shorten the fur to {:.4} \
                 ({:.0} % of this length), or paint a --length-mask",
                100.0 * ADVICE_AREA,
                usable,
                100.0 * usable / self.length
            )
        } else {
            format!(
                "More than {:.1} % of the surface folds at under {:.0} % of this length (from ~{:.2e}): \
                 the folds come from the geometry there (tight creases, slivers, overlapping \
                 surfaces, fur directions along the surface), not from the fur length; keep the \
                 concave shortening on or paint a --length-mask",
                100.0 * ADVICE_AREA,
                100.0 * MIN_ADVICE,
                usable
            )
        };
        Some(format!(
            "fur length {:.4} is longer than the local concave radius (~{:.4}) near ({:.3}, {:.3}, {:.3}), \
             triangle {}: shells {}..={} invert there; {} flipped triangles over {} of {} shells \
             ({:.1} % of the outermost shell). {advice}",
            self.length,
            w.inversion_length,
            w.position.x,
            w.position.y,
            w.position.z,
            w.triangle,
            w.first_shell,
            self.shells,
            total,
            shells_hit,
            self.shells,
            100.0 * self.tip_fraction(),
        ))
    }
}

/// The flipped `t` interval of `q(t) = a + b t + c t^2` (with `a > 0`) within `(0, max]`.
fn flipped_interval(a: f64, b: f64, c: f64, max: f64) -> Option<(f64, f64)> {
    let scale = a.abs() + b.abs() * max + c.abs() * max * max;
    let (lo, hi) = if c.abs() * max * max <= 1e-12 * scale {
        // Linear: flipped from the root on, when it decreases.
        if b >= 0.0 {
            return None;
        }
        (-a / b, f64::INFINITY)
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None; // c > 0 here (q(0) = a > 0): never negative.
        }
        let s = disc.sqrt();
        // Numerically stable roots.
        let qq = -0.5 * (b + b.signum() * s);
        let (r1, r2) = if qq == 0.0 {
            (0.0, 0.0)
        } else {
            (qq / c, a / qq)
        };
        let (r1, r2) = (r1.min(r2), r1.max(r2));
        if c < 0.0 {
            (r2, f64::INFINITY) // roots straddle 0; negative beyond the positive one.
        } else {
            if r2 <= 0.0 {
                return None;
            }
            (r1, r2)
        }
    };
    let (lo, hi) = (lo.max(0.0), hi.min(max));
    (lo <= hi && lo > 0.0).then_some((lo, hi))
}

/// The extrusion interval within `(0, max]` over which the triangle with corners `p`, each moving
/// along `d` (`p + t d`), faces the other way from its base. `None` for a triangle with no area;
/// `Some(None)` when it never flips.
pub fn triangle_flip(p: [DVec3; 3], d: [DVec3; 3], max: f64) -> Option<Option<(f64, f64)>> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (f1, f2) = (d[1] - d[0], d[2] - d[0]);
    let n0 = e1.cross(e2);
    let a = n0.length_squared();
    if a <= 0.0 || !a.is_finite() {
        return None;
    }
    let n1: DVec3 = e1.cross(f2) + f1.cross(e2);
    let n2: DVec3 = f1.cross(f2);
    let (b, c) = (n0.dot(n1), n0.dot(n2));
    Some(flipped_interval(a, b, c, max))
}

/// Counts flipped triangles per shell for raw arrays (shell `k` at `length * k / shells`).
pub fn fold_report_raw(
    positions: &[Vec3],
    directions: &[Vec3],
    indices: &[u32],
    length: f32,
    shells: u32,
) -> FoldReport {
    let n = shells.max(1) as usize;
    let mut diff = vec![0i64; n + 2];
    let mut triangles = 0usize;
    // (extrusion where it starts to flip, area) of every flipping triangle, and the total area.
    let mut starts: Vec<(f64, f64)> = Vec::new();
    let mut total_area = 0.0f64;
    let mut worst: Option<FoldSite> = None;
    let len = length as f64;
    // Each triangle's (flip, area) in parallel (`None`: not counted); tallied in triangle
    // order, so the sums and the worst site are the sequential ones.
    let mut ti = 0;
    in_order::for_each(
        indices,
        3,
        |t| {
            let [i0, i1, i2] = [t[0] as usize, t[1] as usize, t[2] as usize];
            let p = [i0, i1, i2].map(|i| positions[i].as_dvec3());
            let d = [i0, i1, i2].map(|i| directions[i].as_dvec3());
            if !(p.iter().all(|v| v.is_finite()) && d.iter().all(|v| v.is_finite())) {
                return None;
            }
            let flip = triangle_flip(p, d, len)?;
            let area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
            Some((flip, area, [t[0], t[1], t[2]]))
        },
        |counted| {
            let t = ti;
            ti += 1;
            let Some((flip, area, corners)) = counted else {
                return;
            };
            triangles += 1;
            total_area += area;
            let Some((lo, hi)) = flip else {
                return;
            };
            starts.push((lo, area));
            // Shells k with lo <= len * k / n <= hi.
            let k0 = ((lo / len * n as f64).ceil() as i64).max(1);
            let k1 = ((hi / len * n as f64 + 1e-9).floor() as i64).min(n as i64);
            if k0 > k1 {
                return;
            }
            diff[k0 as usize] += 1;
            diff[k1 as usize + 1] -= 1;
            if worst.is_none_or(|w| lo < w.inversion_length as f64) {
                let p = [0, 1, 2].map(|k| positions[corners[k] as usize].as_dvec3());
                worst = Some(FoldSite {
                    triangle: t,
                    position: ((p[0] + p[1] + p[2]) / 3.0).as_vec3(),
                    inversion_length: lo as f32,
                    first_shell: k0 as u32,
                });
            }
        },
    );
    let mut flipped = vec![0u32; n + 1];
    let mut run = 0i64;
    for (k, f) in flipped.iter_mut().enumerate().skip(1) {
        run += diff[k];
        *f = run as u32;
    }
    FoldReport {
        shells: n as u32,
        length,
        triangles,
        flipped,
        worst,
        usable_length: usable_length(starts, total_area, len),
    }
}

/// The largest extrusion at which the triangles that have started to flip cover at most
/// [`ADVICE_AREA`] of `total_area` (a weighted quantile of the flip starts).
fn usable_length(mut starts: Vec<(f64, f64)>, total_area: f64, length: f64) -> Option<f32> {
    if starts.is_empty() {
        return None;
    }
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let budget = ADVICE_AREA * total_area;
    let mut folded = 0.0;
    for &(lo, area) in &starts {
        folded += area;
        if folded > budget {
            // Just short of the start, so this triangle does not flip at the advised length.
            return Some((lo * (1.0 - 1e-4)) as f32);
        }
    }
    Some(length as f32)
}

/// Counts flipped triangles per shell of a prepared mesh extruded along its fur directions.
pub fn fold_report(prepared: &PreparedMesh, length: f32, shells: u32) -> FoldReport {
    fold_report_raw(
        &prepared.mesh.positions,
        &prepared.directions,
        &prepared.mesh.indices,
        length,
        shells,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{demo, params::UvMode, prepare};

    fn torus_report(length_over_gap: f32, shells: u32) -> FoldReport {
        // Inner equator: concave around the Y axis with radius major - minor = 0.7.
        let p = prepare::prepare(demo::torus(1.0, 0.3, 64, 24), UvMode::Input, None, "t").unwrap();
        fold_report(&p, 0.7 * length_over_gap, shells)
    }

    #[test]
    fn convex_sphere_never_folds() {
        let p = prepare::prepare(demo::sphere(1.0, 32, 16), UvMode::Input, None, "s").unwrap();
        let r = fold_report(&p, 5.0, 64);
        assert!(!r.any(), "{r:?}");
        assert!(r.flipped.iter().all(|&f| f == 0));
    }

    #[test]
    fn torus_folds_once_fur_passes_the_inner_radius() {
        assert!(!torus_report(0.8, 32).any());
        let r = torus_report(1.5, 32);
        let w = r.worst.expect("folds");
        // Where: the inner equator (distance from the Y axis about major - minor).
        let radial = (w.position.x * w.position.x + w.position.z * w.position.z).sqrt();
        assert!((radial - 0.7).abs() < 0.05, "{w:?}");
        assert!(w.position.y.abs() < 0.1, "{w:?}");
        // How much: the inversion length is about the concave radius.
        assert!((w.inversion_length - 0.7).abs() < 0.07, "{w:?}");
        assert!(r.flipped[r.shells as usize] > 0);
        assert!(r.flipped[1] == 0);
        assert!(r.warning().unwrap().contains("concave radius"));
    }

    #[test]
    fn the_advice_is_a_length_that_folds_under_half_a_percent() {
        let r = torus_report(1.5, 32);
        let usable = r.usable_length.expect("folds");
        // Just under the inner radius, and a usable fraction of the request.
        assert!(usable > 0.6 && usable < 0.7 * 1.5, "{usable}");
        assert!(r.warning().unwrap().contains(&format!("{usable:.4}")));
        let p = prepare::prepare(demo::torus(1.0, 0.3, 64, 24), UvMode::Input, None, "t").unwrap();
        let m = &p.mesh;
        let folded = super::super::concave::inverted_area(
            &m.positions,
            &p.directions,
            &m.indices,
            None,
            usable,
        );
        assert!(folded <= ADVICE_AREA as f32, "{folded}");
    }

    #[test]
    fn folds_at_any_length_get_advice_about_the_geometry_not_a_tiny_length() {
        // Two triangles: one flat and calm, one sliver whose first corner's fur direction runs
        // along the surface, across the triangle: it flips at ~0.1 whatever the fur.
        let positions = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.1, 0.0, 0.0),
            Vec3::new(2.0, 0.1, 0.0),
        ];
        let along = Vec3::new(1.0, 1.0, 0.2).normalize();
        let directions = [Vec3::Z, Vec3::Z, Vec3::Z, along, Vec3::Z, Vec3::Z];
        let r = fold_report_raw(&positions, &directions, &[0, 1, 2, 3, 4, 5], 10.0, 16);
        let w = r.warning().expect("folds");
        assert!(
            w.contains("come from the geometry") && !w.contains("shorten the fur to"),
            "{w}"
        );
        // With a length near the fold, the advice is a length again.
        let r = fold_report_raw(&positions, &directions, &[0, 1, 2, 3, 4, 5], 0.2, 16);
        let w = r.warning().expect("folds");
        assert!(w.contains("shorten the fur to"), "{w}");
    }

    #[test]
    fn per_shell_counts_match_direct_evaluation() {
        let p = prepare::prepare(demo::torus(1.0, 0.3, 32, 12), UvMode::Input, None, "t").unwrap();
        let (len, n) = (1.2f32, 16u32);
        let r = fold_report(&p, len, n);
        for k in 1..=n {
            let t = len * k as f32 / n as f32;
            let direct = p
                .mesh
                .indices
                .chunks_exact(3)
                .filter(|tri| {
                    let q = |i: u32| p.mesh.positions[i as usize] + p.directions[i as usize] * t;
                    let b = |i: u32| p.mesh.positions[i as usize];
                    let n0 = (b(tri[1]) - b(tri[0])).cross(b(tri[2]) - b(tri[0]));
                    let nt = (q(tri[1]) - q(tri[0])).cross(q(tri[2]) - q(tri[0]));
                    n0.length_squared() > 0.0 && nt.dot(n0) <= 0.0
                })
                .count() as u32;
            assert!(
                (r.flipped[k as usize] as i64 - direct as i64).abs() <= 1,
                "shell {k}: {} vs {direct}",
                r.flipped[k as usize]
            );
        }
    }
}
