//! Concave shortening: a per-vertex length factor that shortens the fur where the surface is
//! concave, so the shells do not fold (bake/curvature.rs says where they would). It goes through
//! the same path as a length mask (`_FUR_MASK.x`, bake/masks.rs), multiplied into it.
//!
//! Shell `k` moves vertex `i` by `t * f_i * d_i` (`t = length * k / N`, `d` the fur direction,
//! `f` the factor). A triangle that flips at `t = lo < length` (the quadratic of
//! bake/curvature.rs, with the directions scaled by the factors) has its three corners' factors
//! scaled by `MARGIN * lo / length`: scaling all of a triangle's offsets by `s` moves its flip to
//! `lo / s`, past the tips. The factors then get a bounded slope (a length change of at most
//! [`MAX_SLOPE`] per unit of surface distance, by a shortest-path pass over the mesh edges) so
//! the fur shortens gradually into the crease rather than in a pit, and the two steps repeat
//! until no triangle flips. Factors are equal on every vertex that shares a position (welded),
//! like the fur direction, so the shells stay crack-free.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use super::curvature::{fold_report_raw, triangle_flip, FoldReport};
use super::masks::Masks;
#[cfg(test)]
use crate::prepare::weld;
use crate::prepare::{in_order, PreparedMesh};

/// The bound: at most this fraction of the outermost shell's area inverted by default.
pub const MAX_INVERTED_AREA: f32 = 0.005;
/// A flipping triangle's factors are scaled so it would flip at `length / MARGIN`.
const MARGIN: f64 = 0.85;
/// Largest change of the length factor times the fur length per unit of surface distance.
pub const MAX_SLOPE: f32 = 0.5;
/// Rounds of (shorten flipping triangles, limit the slope).
const MAX_ROUNDS: usize = 64;

/// The factors and what they achieved.
#[derive(Debug, Clone, PartialEq)]
pub struct Shortening {
    /// Length factor per vertex, in [0, 1] (already multiplied by the input factors).
    pub factors: Vec<f32>,
    /// Inverted fraction of the outermost shell's area, before and after.
    pub inverted_before: f32,
    pub inverted_after: f32,
    /// Vertices shortened below their input factor.
    pub shortened_vertices: usize,
}

/// Fraction of the surface area (base triangles, weighted by area) whose outermost shell
/// (`t = length`) faces the other way from the base triangle. `factors` scale each vertex's
/// extrusion (`None`: all 1).
pub fn inverted_area(
    positions: &[Vec3],
    directions: &[Vec3],
    indices: &[u32],
    factors: Option<&[f32]>,
    length: f32,
) -> f32 {
    let f = |i: usize| factors.map_or(1.0, |f| f[i]) as f64;
    // Each triangle's (area, inverted) in parallel; summed in triangle order, so the result
    // is the sequential sum's.
    let (mut total, mut inverted) = (0.0f64, 0.0f64);
    in_order::for_each(
        indices,
        3,
        |t| {
            let i = [t[0] as usize, t[1] as usize, t[2] as usize];
            let p = i.map(|i| positions[i].as_dvec3());
            let n0 = (p[1] - p[0]).cross(p[2] - p[0]);
            let area = 0.5 * n0.length();
            if !(area > 0.0 && area.is_finite()) {
                return (0.0, false);
            }
            let q =
                [0, 1, 2].map(|k| p[k] + directions[i[k]].as_dvec3() * (length as f64 * f(i[k])));
            let n = (q[1] - q[0]).cross(q[2] - q[0]);
            (area, n.dot(n0) <= 0.0)
        },
        |(area, flipped)| {
            if area == 0.0 {
                return;
            }
            total += area;
            if flipped {
                inverted += area;
            }
        },
    );
    if total > 0.0 {
        (inverted / total) as f32
    } else {
        0.0
    }
}

/// Area-weighted mean of the corner factors over the triangles that grow fur (a corner with a
/// non-zero `input` factor), relative to the input factors (1 = as requested). Apart from
/// [`Shortening`]: the bake never reads it, and it is a pass over every triangle.
#[cfg(test)]
pub fn mean_length(positions: &[Vec3], indices: &[u32], factors: &[f32], input: &[f32]) -> f32 {
    // Each triangle's (area, got, requested) in parallel, summed in triangle order.
    let (mut w, mut s) = (0.0f64, 0.0f64);
    in_order::for_each(
        indices,
        3,
        |t| {
            let i = [t[0] as usize, t[1] as usize, t[2] as usize];
            let requested: f64 = i.iter().map(|&i| input[i] as f64).sum();
            if requested <= 0.0 {
                return None;
            }
            let p = i.map(|i| positions[i]);
            let area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length() as f64;
            if !(area > 0.0 && area.is_finite()) {
                return None;
            }
            let got: f64 = i.iter().map(|&i| factors[i] as f64).sum();
            Some((area, got, requested))
        },
        |term| {
            if let Some((area, got, requested)) = term {
                w += area;
                s += area * got / requested;
            }
        },
    );
    if w > 0.0 {
        (s / w) as f32
    } else {
        1.0
    }
}

/// Per-vertex length factors that keep the shells of fur `length` long from folding (the
/// tests' form of [`apply`]).
#[cfg(test)]
/// `input`: the length mask's factors, when there is one (the result never exceeds them).
pub fn shorten(
    positions: &[Vec3],
    directions: &[Vec3],
    indices: &[u32],
    length: f32,
    input: Option<&[f32]>,
) -> Shortening {
    let diagonal = {
        let (lo, hi) = positions.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        if positions.is_empty() {
            0.0
        } else {
            (hi - lo).length()
        }
    };
    let (groups, count) = weld::position_groups(positions, diagonal);
    shorten_welded(
        positions,
        directions,
        indices,
        (&groups, count),
        length,
        input,
    )
}

/// [`shorten`] with the positions' [`weld::position_groups`] already computed.
pub fn shorten_welded(
    positions: &[Vec3],
    directions: &[Vec3],
    indices: &[u32],
    (groups, count): (&[u32], usize),
    length: f32,
    input: Option<&[f32]>,
) -> Shortening {
    let n = positions.len();
    let ones = vec![1.0f32; n];
    let input = input.unwrap_or(&ones);
    // Work per welded position: the smallest input factor of the group.
    let mut f = vec![1.0f32; count];
    let mut cap = vec![1.0f32; count];
    for (v, &g) in groups.iter().enumerate() {
        cap[g as usize] = cap[g as usize].min(input[v].clamp(0.0, 1.0));
    }
    f.copy_from_slice(&cap);
    let tri_groups: Vec<[usize; 3]> = indices
        .par_chunks_exact(3)
        .map(|t| [0, 1, 2].map(|k| groups[t[k] as usize] as usize))
        .collect();
    // Only a round that shortens something needs the edges.
    let mut edges: Option<Vec<Vec<(usize, f32)>>> = None;
    let before = inverted_area(positions, directions, indices, Some(input), length);
    let len = length as f64;

    for _ in 0..MAX_ROUNDS {
        let mut next = f.clone();
        let mut changed = false;
        // Each triangle's scale in parallel (a function of this round's `f`), applied in order.
        let scales: Vec<Option<f32>> = indices
            .par_chunks_exact(3)
            .zip(&tri_groups)
            .map(|(t, g)| {
                let i = [t[0] as usize, t[1] as usize, t[2] as usize];
                let p = i.map(|i| positions[i].as_dvec3());
                let d: [DVec3; 3] = [0, 1, 2].map(|k| directions[i[k]].as_dvec3() * f[g[k]] as f64);
                let Some(Some((lo, _))) = triangle_flip(p, d, len) else {
                    return None;
                };
                Some((MARGIN * lo / len).clamp(0.0, 1.0) as f32)
            })
            .collect();
        for (s, g) in scales.into_iter().zip(&tri_groups) {
            let Some(s) = s else {
                continue;
            };
            for &g in g {
                let scaled = f[g] * s;
                if scaled < next[g] {
                    next[g] = scaled;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
        let edges = edges.get_or_insert_with(|| group_edges(positions, groups, count, indices));
        limit_slope(&mut next, edges, length);
        f = next;
    }
    let factors: Vec<f32> = groups.iter().map(|&g| f[g as usize]).collect();
    let shortened_vertices = factors
        .iter()
        .zip(input)
        .filter(|(a, b)| **a < **b - 1e-6)
        .count();
    // Factors equal to the input's (nothing shortened) fold as the input does.
    let unchanged = factors
        .iter()
        .zip(input)
        .all(|(a, b)| a.to_bits() == b.to_bits());
    Shortening {
        inverted_before: before,
        inverted_after: if unchanged {
            before
        } else {
            inverted_area(positions, directions, indices, Some(&factors), length)
        },
        shortened_vertices,
        factors,
    }
}

/// The bake's length factors: the masks' (when any) times the concave shortening of a prepared
/// mesh. Masks are made (density 1) only when the shortening shortens something, so a bake with
/// nothing concave is byte-identical to one without shortening.
pub fn apply(
    prepared: &PreparedMesh,
    length: f32,
    masks: Option<Masks>,
) -> (Option<Masks>, Shortening) {
    let mesh = &prepared.mesh;
    let s = shorten_welded(
        &mesh.positions,
        &prepared.directions,
        &mesh.indices,
        (&prepared.groups, prepared.group_count),
        length,
        masks.as_ref().map(|m| m.length.as_slice()),
    );
    let masks = match masks {
        Some(m) => Some(Masks {
            length: s.factors.clone(),
            ..m
        }),
        None if s.shortened_vertices > 0 => Some(Masks {
            length: s.factors.clone(),
            density: vec![1.0; mesh.vertex_count()],
        }),
        None => None,
    };
    (masks, s)
}

/// The fold report of the fur as it will be baked: directions scaled by the length factors.
pub fn fold_report_of_baked(
    prepared: &PreparedMesh,
    factors: Option<&[f32]>,
    length: f32,
    shells: u32,
) -> FoldReport {
    let scaled: std::borrow::Cow<[Vec3]> = match factors {
        Some(f) => prepared
            .directions
            .par_iter()
            .zip(f)
            .map(|(d, f)| *d * *f)
            .collect::<Vec<_>>()
            .into(),
        None => prepared.directions.as_slice().into(),
    };
    fold_report_raw(
        &prepared.mesh.positions,
        &scaled,
        &prepared.mesh.indices,
        length,
        shells,
    )
}

/// Edges between welded positions, with their lengths.
fn group_edges(
    positions: &[Vec3],
    groups: &[u32],
    count: usize,
    indices: &[u32],
) -> Vec<Vec<(usize, f32)>> {
    // Every edge between two welded positions with its length, the first triangle's that has
    // it, in the order of the edges' keys.
    let mut all: Vec<((u32, u32), u32, f32)> = Vec::new();
    for t in indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let (ga, gb) = (groups[a], groups[b]);
            if ga != gb {
                let d = positions[a].distance(positions[b]);
                all.push(((ga.min(gb), ga.max(gb)), all.len() as u32, d));
            }
        }
    }
    all.sort_unstable_by_key(|&(key, order, _)| (key, order));
    all.dedup_by_key(|&mut (key, _, _)| key);
    let keys = all.into_iter().map(|(key, _, d)| (key, d));
    let mut edges = vec![Vec::new(); count];
    for ((a, b), d) in keys {
        edges[a as usize].push((b as usize, d));
        edges[b as usize].push((a as usize, d));
    }
    edges
}

/// Lower every factor to at most `f[a] + MAX_SLOPE * distance(a, b) / length` over every
/// neighbour `a` (shortest paths from every vertex at once, Dijkstra): the length grows back
/// gradually away from a shortened vertex.
fn limit_slope(f: &mut [f32], edges: &[Vec<(usize, f32)>], length: f32) {
    let per_unit = MAX_SLOPE / length.max(f32::MIN_POSITIVE);
    // Non-negative floats order like their bits.
    let mut heap: BinaryHeap<Reverse<(u32, usize)>> = f
        .iter()
        .enumerate()
        .filter(|&(_, &v)| v < 1.0)
        .map(|(i, &v)| Reverse((v.max(0.0).to_bits(), i)))
        .collect();
    while let Some(Reverse((bits, a))) = heap.pop() {
        let v = f32::from_bits(bits);
        if v > f[a] {
            continue; // stale
        }
        for &(b, d) in &edges[a] {
            let reach = v + per_unit * d;
            if reach < f[b] {
                f[b] = reach;
                heap.push(Reverse((reach.to_bits(), b)));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{demo, params::UvMode, prepare};

    fn torus() -> prepare::PreparedMesh {
        prepare::prepare(demo::torus(1.0, 0.3, 96, 32), UvMode::Input, None, "t").unwrap()
    }

    #[test]
    fn a_convex_sphere_keeps_its_full_length() {
        let p = prepare::prepare(demo::sphere(1.0, 32, 16), UvMode::Input, None, "s").unwrap();
        let s = shorten(&p.mesh.positions, &p.directions, &p.mesh.indices, 0.5, None);
        assert_eq!(s.shortened_vertices, 0);
        assert!(s.factors.iter().all(|&f| f == 1.0));
        let ones = vec![1.0; p.mesh.vertex_count()];
        assert_eq!(
            (
                s.inverted_before,
                s.inverted_after,
                mean_length(&p.mesh.positions, &p.mesh.indices, &s.factors, &ones)
            ),
            (0.0, 0.0, 1.0)
        );
    }

    #[test]
    fn fur_longer_than_the_torus_hole_is_shortened_only_inside() {
        // Inner concave radius 0.7: fur 0.9 long folds there.
        let p = torus();
        let m = &p.mesh;
        let s = shorten(&m.positions, &p.directions, &m.indices, 0.9, None);
        assert!(s.inverted_before > 0.05, "{s:?}");
        assert!(s.inverted_after < MAX_INVERTED_AREA, "{}", s.inverted_after);
        let mean = mean_length(
            &m.positions,
            &m.indices,
            &s.factors,
            &vec![1.0; m.vertex_count()],
        );
        assert!(mean >= 0.8, "mean {mean}");
        // The outer equator (convex) keeps the full length; the inner one is shortened.
        for (pos, &f) in m.positions.iter().zip(&s.factors) {
            let radial = (pos.x * pos.x + pos.z * pos.z).sqrt();
            if radial > 1.25 {
                assert_eq!(f, 1.0, "outer {pos}");
            }
            if radial < 0.72 {
                assert!(f < 0.9, "inner {pos}: {f}");
            }
        }
        // Nothing flips in any shell now (the fold report sees scaled directions).
        let scaled: Vec<Vec3> = p
            .directions
            .iter()
            .zip(&s.factors)
            .map(|(d, f)| *d * *f)
            .collect();
        let r =
            super::super::curvature::fold_report_raw(&m.positions, &scaled, &m.indices, 0.9, 32);
        assert!(r.tip_fraction() < MAX_INVERTED_AREA, "{:?}", r.flipped);
    }

    #[test]
    fn factors_agree_on_welded_positions_and_respect_the_input_mask() {
        let p = torus();
        let m = &p.mesh;
        let half: Vec<f32> = (0..m.positions.len())
            .map(|i| if i % 2 == 0 { 0.5 } else { 1.0 })
            .collect();
        // Welded groups get the group's smallest input factor, so make the input weld-consistent.
        let (groups, count) = weld::position_groups(&m.positions, m.diagonal());
        let mut g_in = vec![1.0f32; count];
        for (v, &g) in groups.iter().enumerate() {
            g_in[g as usize] = g_in[g as usize].min(half[v]);
        }
        let input: Vec<f32> = groups.iter().map(|&g| g_in[g as usize]).collect();
        let s = shorten(&m.positions, &p.directions, &m.indices, 0.9, Some(&input));
        for (v, &g) in groups.iter().enumerate() {
            assert_eq!(
                s.factors[v],
                s.factors[groups.iter().position(|&h| h == g).unwrap()]
            );
            assert!(s.factors[v] <= input[v]);
        }
    }

    #[test]
    fn the_slope_of_the_length_is_bounded() {
        let p = torus();
        let m = &p.mesh;
        let length = 0.9;
        let s = shorten(&m.positions, &p.directions, &m.indices, length, None);
        for t in m.indices.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
                let d = m.positions[a].distance(m.positions[b]);
                let change = (s.factors[a] - s.factors[b]).abs() * length;
                assert!(change <= MAX_SLOPE * d * 1.001 + 1e-6, "{change} over {d}");
            }
        }
    }

    #[test]
    fn the_bake_shortens_and_warns_only_when_told_not_to() {
        let p = torus();
        let params = crate::BakeParams::default();
        assert_eq!(
            crate::bake::fold_warning_with_masks(&p, 0.9, 16, &params).unwrap(),
            None
        );
        let off = crate::BakeParams {
            concave_shortening: false,
            ..params.clone()
        };
        let w = crate::bake::fold_warning_with_masks(&p, 0.9, 16, &off)
            .unwrap()
            .expect("folds");
        assert!(w.contains("shorten the fur to"), "{w}");
        // The shortening goes through the length factor (TEXCOORD_2.x).
        let noise =
            crate::noise::generate(crate::noise::NoiseKind::Strands, 64, 16.0, 1, 0.0).unwrap();
        let factors = |a: &crate::bake::BakedAsset| -> Vec<[f32; 2]> {
            let r = a
                .layout
                .range(super::super::layout::Attribute::FurFactors)
                .unwrap();
            bytemuck::cast_slice(&a.bin()[r.offset..r.offset + r.len]).to_vec()
        };
        let on = crate::bake::bake_with_masks(&p, 0.9, 16, &noise, &params).unwrap();
        assert!(factors(&on).iter().any(|f| f[0] < 1.0));
        let plain = crate::bake::bake_with_masks(&p, 0.9, 16, &noise, &off).unwrap();
        assert!(factors(&plain).iter().all(|f| *f == [1.0, 1.0]));
        // A convex sphere is baked exactly as without shortening.
        let s = prepare::prepare(demo::sphere(1.0, 16, 8), UvMode::Input, None, "s").unwrap();
        let noise =
            crate::noise::generate(crate::noise::NoiseKind::Strands, 64, 16.0, 1, 0.0).unwrap();
        let a = crate::bake::bake_with_masks(&s, 0.3, 16, &noise, &params).unwrap();
        let b = crate::bake::bake_with_masks(&s, 0.3, 16, &noise, &off).unwrap();
        assert_eq!(a.bin(), b.bin());
    }

    #[test]
    fn inverted_area_matches_the_fold_report_on_the_tips() {
        let p = torus();
        let m = &p.mesh;
        let r = super::super::curvature::fold_report(&p, 0.9, 16);
        let a = inverted_area(&m.positions, &p.directions, &m.indices, None, 0.9);
        // Equal-area triangles per ring: the two fractions agree closely.
        assert!(
            a > 0.0 && (a - r.tip_fraction()).abs() < 0.05,
            "{a} vs {}",
            r.tip_fraction()
        );
    }
}
