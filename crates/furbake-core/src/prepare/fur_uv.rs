//! Fur texture coordinates: UVs of the fur's own, generated from the surface, so that one strand
//! (one noise cell) has the same width in mesh units across the whole asset, whatever the
//! input's UV layout. The skin keeps the input's UVs for its own textures.
//!
//! Two parameterisations, chosen per UV island:
//! - **islands**: where the input has UVs, each UV island (triangles connected through corners
//!   with the same position and UV) is rescaled to one texel density (mesh units per UV unit).
//!   The strands stay continuous inside an island; only the island's scale changes.
//! - **charts**: where the input has no UVs, or an island is too distorted to rescale (its own
//!   spread over [`ISLAND_MAX_SPREAD`], or a triangle with no UV area), the triangles are grown
//!   into charts of similar normals (within [`CHART_MAX_ANGLE_DEG`] of the chart's mean normal)
//!   and each chart is projected onto its own plane. No pole, so no streaks; a triangle's area
//!   shrinks by at most `cos(CHART_MAX_ANGLE_DEG)` in the projection.
//!
//! Fur UVs are per triangle corner; vertices whose corners disagree are split (seams), and
//! [`apply`] copies every per-vertex attribute of the mesh to the split vertices. The spread
//! metric of the issue, [`spread`], is the area-weighted coefficient of variation of the texel
//! size in mesh units per triangle.

use std::collections::HashMap;

use foldhash::fast::FixedState;
use glam::{Vec2, Vec3};
use rayon::prelude::*;

#[cfg(test)]
use super::weld;
use crate::mesh::Mesh;

/// An island whose own texel-size spread is above this is re-parameterised with charts.
pub const ISLAND_MAX_SPREAD: f32 = 0.15;
/// Largest angle between a chart triangle's normal and the chart's mean normal.
pub const CHART_MAX_ANGLE_DEG: f32 = 35.0;

/// Generated fur UVs, with the vertex split they need.
#[derive(Debug, Clone, PartialEq)]
pub struct FurUvs {
    /// For every output vertex, the input vertex it copies.
    pub origin: Vec<u32>,
    /// The triangles over the output vertices (same order as the input's).
    pub indices: Vec<u32>,
    /// Fur UV per output vertex, in noise tiles (one unit = one repeat of the noise texture).
    pub uvs: Vec<Vec2>,
    /// Input UV islands rescaled as they are.
    pub islands: usize,
    /// Charts made where there were no usable UVs.
    pub charts: usize,
}

/// The fur UVs of a triangle mesh. `tile` is the size in mesh units of one repeat of the noise
/// texture: `strand width × noise frequency` (strands across the texture).
#[cfg(test)]
pub fn generate(positions: &[Vec3], indices: &[u32], uvs: Option<&[Vec2]>, tile: f32) -> FurUvs {
    let (groups, _) = weld::position_groups(positions, diagonal(positions));
    generate_welded(positions, indices, uvs, tile, &groups)
}

/// [`generate`] with the positions' [`weld::position_groups`] already computed.
pub fn generate_welded(
    positions: &[Vec3],
    indices: &[u32],
    uvs: Option<&[Vec2]>,
    tile: f32,
    groups: &[u32],
) -> FurUvs {
    let tile = if tile.is_finite() && tile > 0.0 {
        tile
    } else {
        1.0
    };
    let tris = indices.len() / 3;
    let corner = |t: usize, i: usize| indices[3 * t + i] as usize;
    let mut corner_uvs = vec![Vec2::ZERO; tris * 3];
    let mut needs_chart = vec![uvs.is_none(); tris];
    let mut island_count = 0;

    if let Some(uvs) = uvs {
        // Islands: union triangles that share a corner with the same position and UV.
        let mut sets = DisjointSets::new(tris);
        // The (welded position, UV) class of every vertex, numbered in order of first
        // appearance: looked up once per vertex, not per corner. Each position's first UV is
        // kept beside it; only its further UVs go through a map (a fast hash: only looked up).
        let group_count = groups.iter().map(|&g| g as usize + 1).max().unwrap_or(0);
        let mut first_uv: Vec<(u32, [u32; 2])> = vec![(u32::MAX, [0; 2]); group_count];
        let mut further: HashMap<(u32, [u32; 2]), u32, FixedState> = HashMap::default();
        let mut next = 0u32;
        let class: Vec<u32> = (0..positions.len().min(uvs.len()))
            .map(|v| {
                let (g, bits) = (groups[v], uvs[v].to_array().map(f32::to_bits));
                let mut new_class = || {
                    next += 1;
                    next - 1
                };
                match first_uv[g as usize] {
                    (u32::MAX, _) => {
                        let c = new_class();
                        first_uv[g as usize] = (c, bits);
                        c
                    }
                    (c, b) if b == bits => c,
                    _ => *further.entry((g, bits)).or_insert_with(new_class),
                }
            })
            .collect();
        drop(further);
        // The first triangle with a corner of each class.
        let mut first = vec![usize::MAX; class.len()];
        for t in 0..tris {
            for i in 0..3 {
                let c = class[corner(t, i)] as usize;
                match first[c] {
                    usize::MAX => first[c] = t,
                    o => sets.union(o, t),
                }
            }
        }
        // The islands by their root, ascending (deterministic), each in triangle order.
        let roots: Vec<usize> = (0..tris).map(|t| sets.find(t)).collect();
        let mut order: Vec<usize> = (0..tris).collect();
        order.sort_by_key(|&t| roots[t]); // stable: triangle order within an island
        for island in order.chunk_by(|&a, &b| roots[a] == roots[b]) {
            // Per triangle (3D area, UV area, texel size), in parallel; summed in order.
            let sizes: Vec<(f32, f32, Option<f32>)> = island
                .par_iter()
                .map(|&t| {
                    let p = [0, 1, 2].map(|i| positions[corner(t, i)]);
                    let q = [0, 1, 2].map(|i| uvs[corner(t, i)]);
                    (area3(p), area2(q), texel_size(p, q))
                })
                .collect();
            let usable = sizes.iter().all(|&(a, _, s)| a <= 0.0 || s.is_some());
            let (a3, auv) = sizes.iter().fold((0.0f64, 0.0f64), |(a, b), &(a3, a2, _)| {
                (a + a3 as f64, b + a2 as f64)
            });
            let spread = weighted_cv(sizes.iter().filter_map(|&(a, _, s)| Some((a, s?))));
            if !(usable && auv > 0.0 && a3 > 0.0) || spread > ISLAND_MAX_SPREAD {
                for &t in island {
                    needs_chart[t] = true;
                }
                continue;
            }
            island_count += 1;
            // Mesh units per UV unit, over the whole island.
            let scale = ((a3 / auv).sqrt() as f32) / tile;
            for &t in island {
                for i in 0..3 {
                    corner_uvs[3 * t + i] = uvs[corner(t, i)] * scale;
                }
            }
            recentre(&mut corner_uvs, island);
        }
    }

    let charts = charts(positions, indices, groups, &needs_chart);
    // Each chart's corner UVs in parallel (charts share no triangle), then put in place.
    let chart_uvs: Vec<Vec<[Vec2; 3]>> = charts
        .par_iter()
        .enumerate()
        .map(|(chart, members)| {
            // Project onto the plane of the chart's area-weighted normal.
            let normal = members
                .iter()
                .map(|&t| face_normal([0, 1, 2].map(|i| positions[corner(t, i)])))
                .sum::<Vec3>()
                .try_normalize()
                .unwrap_or(Vec3::Z);
            let (u_axis, v_axis) = normal.any_orthonormal_pair();
            // A per-chart offset, so neighbouring charts do not start the noise at the same
            // place.
            let offset = Vec2::new(hash(chart as u32, 1), hash(chart as u32, 2));
            let mut uvs: Vec<[Vec2; 3]> = members
                .iter()
                .map(|&t| {
                    [0, 1, 2].map(|i| {
                        let p = positions[corner(t, i)];
                        Vec2::new(p.dot(u_axis), p.dot(v_axis)) / tile + offset
                    })
                })
                .collect();
            let flat: &mut [Vec2] = bytemuck::cast_slice_mut(&mut uvs);
            if let Some(shift) = recentring(flat.iter().copied()) {
                flat.iter_mut().for_each(|uv| *uv -= shift);
            }
            uvs
        })
        .collect();
    for (members, uvs) in charts.iter().zip(chart_uvs) {
        for (&t, uv) in members.iter().zip(uvs) {
            corner_uvs[3 * t..3 * t + 3].copy_from_slice(&uv);
        }
    }

    // Split vertices whose corners need different fur UVs: an output vertex per distinct
    // (vertex, fur UV), numbered in corner order. Each vertex's first fur UV is kept beside it;
    // only the further ones of a split vertex go through a map (a fast hash: only looked up).
    let mut first: Vec<(u32, [u32; 2])> = vec![(u32::MAX, [0; 2]); positions.len()];
    let mut split: HashMap<(u32, [u32; 2]), u32, FixedState> = HashMap::default();
    let mut origin = Vec::new();
    let mut out_uvs = Vec::new();
    let mut out_indices = Vec::with_capacity(tris * 3);
    for (c, &uv) in corner_uvs.iter().enumerate() {
        let v = indices[c];
        let bits = uv.to_array().map(f32::to_bits);
        let mut new_vertex = || {
            origin.push(v);
            out_uvs.push(uv);
            (out_uvs.len() - 1) as u32
        };
        let id = match first[v as usize] {
            (u32::MAX, _) => {
                let id = new_vertex();
                first[v as usize] = (id, bits);
                id
            }
            (id, b) if b == bits => id,
            _ => *split.entry((v, bits)).or_insert_with(new_vertex),
        };
        out_indices.push(id);
    }
    FurUvs {
        origin,
        indices: out_indices,
        uvs: out_uvs,
        islands: island_count,
        charts: charts.len(),
    }
}

/// Move a chart or island by whole noise tiles (the noise repeats, so the fur looks the same)
/// so its UVs start in [0, 1): small numbers keep their precision in a float, and a file's UVs
/// stay near the origin.
fn recentre(corner_uvs: &mut [Vec2], triangles: &[usize]) {
    let corners = |t: usize| 3 * t..3 * t + 3;
    let uvs = triangles
        .iter()
        .flat_map(|&t| corner_uvs[corners(t)].iter().copied());
    let Some(shift) = recentring(uvs) else {
        return;
    };
    for &t in triangles {
        for uv in &mut corner_uvs[corners(t)] {
            *uv -= shift;
        }
    }
}

/// The whole tiles [`recentre`] moves these UVs by; `None` when they are not finite.
fn recentring(uvs: impl Iterator<Item = Vec2>) -> Option<Vec2> {
    let lo = uvs.fold(Vec2::splat(f32::INFINITY), |lo, uv| lo.min(uv));
    lo.is_finite().then(|| lo.floor())
}

/// Generate fur UVs for `mesh`, splitting its vertices where they need it (every per-vertex
/// attribute is copied). Returns the fur UV of every vertex of the updated mesh.
#[cfg(test)]
pub fn apply(mesh: &mut Mesh, tile: f32) -> FurUvs {
    let (groups, _) = weld::position_groups(&mesh.positions, mesh.diagonal());
    apply_welded(mesh, tile, &groups)
}

/// [`apply`] with the mesh's [`weld::position_groups`] already computed.
pub fn apply_welded(mesh: &mut Mesh, tile: f32, groups: &[u32]) -> FurUvs {
    let fur = generate_welded(
        &mesh.positions,
        &mesh.indices,
        mesh.uvs.as_deref(),
        tile,
        groups,
    );
    fn gather<T: Copy>(values: &[T], origin: &[u32]) -> Vec<T> {
        origin.iter().map(|&o| values[o as usize]).collect()
    }
    let o = &fur.origin;
    mesh.positions = gather(&mesh.positions, o);
    mesh.normals = mesh.normals.as_deref().map(|v| gather(v, o));
    mesh.uvs = mesh.uvs.as_deref().map(|v| gather(v, o));
    mesh.tangents = mesh.tangents.as_deref().map(|v| gather(v, o));
    mesh.joints = mesh.joints.as_deref().map(|v| gather(v, o));
    mesh.weights = mesh.weights.as_deref().map(|v| gather(v, o));
    mesh.colors = mesh.colors.as_deref().map(|v| gather(v, o));
    mesh.colour_uvs = mesh.colour_uvs.as_deref().map(|v| gather(v, o));
    for t in &mut mesh.morph_targets {
        t.positions = gather(&t.positions, o);
        t.normals = t.normals.as_deref().map(|v| gather(v, o));
    }
    mesh.indices = fur.indices.clone();
    mesh.fur_uvs = Some(fur.uvs.clone());
    fur
}

/// How evenly a UV set spreads its texels over the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Area-weighted coefficient of variation of the texel size (mesh units per UV unit,
    /// `sqrt(area / uv area)`) over the triangles with UV area.
    pub cv: f32,
    /// Fraction of the surface area on triangles with no UV area (infinite texel size).
    pub degenerate_area: f32,
}

/// The spread of the texel size of `uvs` over the triangles of `indices`.
pub fn spread(positions: &[Vec3], indices: &[u32], uvs: &[Vec2]) -> Spread {
    spread_of(&[(positions, indices, uvs, 1.0)])
}

/// One surface for [`spread_of`]: positions, indices, UVs and the scale that takes its mesh
/// units to the scene's.
pub type SpreadPart<'a> = (&'a [Vec3], &'a [u32], &'a [Vec2], f32);

/// The spread over several surfaces together, each in scene units (an asset's spread).
pub fn spread_of(parts: &[SpreadPart]) -> Spread {
    let mut total = 0.0f64;
    let mut degenerate = 0.0f64;
    let mut sizes = Vec::new();
    for &(positions, indices, uvs, scale) in parts {
        for t in indices.chunks_exact(3) {
            let p = [0, 1, 2].map(|i| positions[t[i] as usize]);
            let q = [0, 1, 2].map(|i| uvs[t[i] as usize]);
            let a = area3(p) * scale * scale;
            if a.is_nan() || a <= 0.0 {
                continue;
            }
            total += a as f64;
            match texel_size(p, q) {
                Some(s) => sizes.push((a, s * scale)),
                None => degenerate += a as f64,
            }
        }
    }
    Spread {
        cv: weighted_cv(sizes.into_iter()),
        degenerate_area: if total > 0.0 {
            (degenerate / total) as f32
        } else {
            0.0
        },
    }
}

/// Area-weighted coefficient of variation of `(weight, value)` pairs; 0 for none.
fn weighted_cv(items: impl Iterator<Item = (f32, f32)>) -> f32 {
    let (mut w, mut s, mut s2) = (0.0f64, 0.0f64, 0.0f64);
    for (a, x) in items {
        let (a, x) = (a as f64, x as f64);
        w += a;
        s += a * x;
        s2 += a * x * x;
    }
    if w.is_nan() || w <= 0.0 {
        return 0.0;
    }
    let mean = s / w;
    let var = (s2 / w - mean * mean).max(0.0);
    if mean > 0.0 {
        (var.sqrt() / mean) as f32
    } else {
        0.0
    }
}

fn face_normal(p: [Vec3; 3]) -> Vec3 {
    (p[1] - p[0]).cross(p[2] - p[0])
}
fn area3(p: [Vec3; 3]) -> f32 {
    0.5 * face_normal(p).length()
}
fn area2(q: [Vec2; 3]) -> f32 {
    0.5 * (q[1] - q[0]).perp_dot(q[2] - q[0]).abs()
}
/// Mesh units per UV unit on one triangle; `None` when its UVs have (almost) no area.
fn texel_size(p: [Vec3; 3], q: [Vec2; 3]) -> Option<f32> {
    let (a, b) = (area3(p), area2(q));
    // UV area below float resolution of its coordinates counts as none.
    let scale = q
        .iter()
        .map(|v| v.abs().max_element())
        .fold(1e-30, f32::max);
    (b > scale * scale * 1e-10 && a > 0.0).then(|| (a / b).sqrt())
}

#[cfg(test)]
fn diagonal(positions: &[Vec3]) -> f32 {
    let mut it = positions.iter();
    let Some(&first) = it.next() else {
        return 0.0;
    };
    let (lo, hi) = it.fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    (hi - lo).length()
}

/// A deterministic value in [0, 1) from two integers.
fn hash(a: u32, b: u32) -> f32 {
    let mut h = a.wrapping_mul(0x9E37_79B9) ^ b.wrapping_mul(0x85EB_CA6B);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7FEB_352D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846C_A68B);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Grow the triangles flagged in `want` into charts of similar normals: breadth-first over
/// edges shared by welded positions, a triangle joining while its normal stays within
/// [`CHART_MAX_ANGLE_DEG`] of the chart's running mean normal. Triangles with no area join the
/// chart of a neighbour, or make their own.
fn charts(positions: &[Vec3], indices: &[u32], groups: &[u32], want: &[bool]) -> Vec<Vec<usize>> {
    let tris = indices.len() / 3;
    let tri_group = |t: usize, i: usize| groups[indices[3 * t + i] as usize];
    // Edge → triangles, by welded position: the (edge, corner) pairs sorted by edge (stably, so
    // each edge lists its triangles in triangle order), each edge one run of them, and the run
    // of every corner's edge (corner `3t + i`: the edge from corner i to i + 1).
    const NONE: u32 = u32::MAX;
    let mut pairs: Vec<(u64, u32)> = Vec::new();
    for t in (0..tris).filter(|&t| want[t]) {
        for i in 0..3 {
            let (a, b) = (tri_group(t, i), tri_group(t, (i + 1) % 3));
            if a != b {
                let key = (a.min(b) as u64) << 32 | a.max(b) as u64;
                pairs.push((key, (3 * t + i) as u32));
            }
        }
    }
    let pairs = sort_pairs(pairs);
    let mut run_of = vec![NONE; 3 * tris];
    let mut run_start: Vec<u32> = Vec::new();
    for (k, &(e, c)) in pairs.iter().enumerate() {
        if k == 0 || pairs[k - 1].0 != e {
            run_start.push(k as u32);
        }
        run_of[c as usize] = (run_start.len() - 1) as u32;
    }
    run_start.push(pairs.len() as u32);
    // The triangles on the edge from corner i to i + 1 of triangle t (t itself included).
    let neighbours = |t: usize, i: usize| {
        let run = run_of[3 * t + i];
        let (from, to) = match run {
            NONE => (0, 0),
            r => (run_start[r as usize], run_start[r as usize + 1]),
        };
        pairs[from as usize..to as usize]
            .iter()
            .map(|&(_, c)| c as usize / 3)
    };
    let normals: Vec<Vec3> = (0..tris)
        .into_par_iter()
        .map(|t| {
            face_normal([0, 1, 2].map(|i| positions[indices[3 * t + i] as usize]))
                .try_normalize()
                .unwrap_or(Vec3::ZERO)
        })
        .collect();
    let cos_max = CHART_MAX_ANGLE_DEG.to_radians().cos();
    let mut chart_of = vec![usize::MAX; tris];
    let mut charts: Vec<Vec<usize>> = Vec::new();
    for seed in 0..tris {
        if !want[seed] || chart_of[seed] != usize::MAX {
            continue;
        }
        let id = charts.len();
        let mut members = vec![seed];
        chart_of[seed] = id;
        let mut sum = normals[seed];
        // The chart's mean normal, `sum` normalised (recomputed only when `sum` changes).
        let mut mean_of_sum = sum.try_normalize();
        // The first triangle with a normal: the chart never turns further than the limit from it.
        let mut anchor = normals[seed];
        let mut queue = std::collections::VecDeque::from([seed]);
        while let Some(t) = queue.pop_front() {
            for i in 0..3 {
                for n in neighbours(t, i) {
                    if chart_of[n] != usize::MAX {
                        continue;
                    }
                    let mean = mean_of_sum.unwrap_or(normals[n]);
                    let fits = normals[n] == Vec3::ZERO
                        || anchor == Vec3::ZERO
                        || (normals[n].dot(mean) >= cos_max && normals[n].dot(anchor) >= cos_max);
                    if fits {
                        if anchor == Vec3::ZERO {
                            anchor = normals[n];
                        }
                        chart_of[n] = id;
                        sum += normals[n];
                        mean_of_sum = sum.try_normalize();
                        members.push(n);
                        queue.push_back(n);
                    }
                }
            }
        }
        charts.push(members);
    }
    charts
}

/// The (edge, corner) pairs sorted by edge, then corner: a counting sort by the edge's lower
/// position (the key's high half), then each such run (a few pairs) sorted whole.
fn sort_pairs(pairs: Vec<(u64, u32)>) -> Vec<(u64, u32)> {
    let low = |key: u64| (key >> 32) as usize;
    let buckets = pairs.iter().map(|&(e, _)| low(e) + 1).max().unwrap_or(0);
    let mut start = vec![0u32; buckets + 1];
    for &(e, _) in &pairs {
        start[low(e) + 1] += 1;
    }
    for b in 1..start.len() {
        start[b] += start[b - 1];
    }
    let mut sorted = vec![(0u64, 0u32); pairs.len()];
    let mut at = start.clone();
    for &(e, c) in &pairs {
        let slot = &mut at[low(e)];
        sorted[*slot as usize] = (e, c);
        *slot += 1;
    }
    for b in 0..buckets {
        let run = &mut sorted[start[b] as usize..start[b + 1] as usize];
        if run.len() > 16 {
            run.sort_unstable();
            continue;
        }
        // A few pairs, in corner order: an insertion sort by edge keeps that order.
        for i in 1..run.len() {
            let x = run[i];
            let mut j = i;
            while j > 0 && run[j - 1].0 > x.0 {
                run[j] = run[j - 1];
                j -= 1;
            }
            run[j] = x;
        }
    }
    sorted
}

/// Union-find over triangle ids.
struct DisjointSets {
    parent: Vec<usize>,
}

impl DisjointSets {
    fn new(n: usize) -> Self {
        DisjointSets {
            parent: (0..n).collect(),
        }
    }
    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            let (lo, hi) = (a.min(b), a.max(b));
            self.parent[hi] = lo;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo;
    use crate::params::{StrandWidth, DEFAULT_STRAND_WIDTH};

    fn fur_spread(m: &Mesh, fur: &FurUvs) -> Spread {
        let positions: Vec<Vec3> = fur
            .origin
            .iter()
            .map(|&o| m.positions[o as usize])
            .collect();
        spread(&positions, &fur.indices, &fur.uvs)
    }

    #[test]
    fn a_uv_sphere_has_uneven_texels_and_its_fur_uvs_do_not() {
        let m = demo::sphere(1.0, 48, 24);
        let input = spread(&m.positions, &m.indices, m.uvs.as_ref().unwrap());
        assert!(
            input.cv > ISLAND_MAX_SPREAD,
            "the UV sphere's own spread {input:?}"
        );
        let fur = generate(&m.positions, &m.indices, m.uvs.as_deref(), 0.1);
        let s = fur_spread(&m, &fur);
        assert!(s.cv < 0.1 && s.degenerate_area == 0.0, "{s:?}");
        // Too distorted to rescale: the sphere got charts, not a pole.
        assert_eq!(fur.islands, 0);
        assert!(fur.charts >= 6, "{} charts", fur.charts);
    }

    #[test]
    fn the_strand_width_is_the_same_in_mesh_units_on_islands_of_different_scales() {
        // A cube whose six faces have UV squares of six different sizes.
        let mut m = demo::cube(1.0);
        let uvs = m.uvs.as_mut().unwrap();
        for (i, uv) in uvs.iter_mut().enumerate() {
            // Apart in UV space too, so no two faces share a corner's position and UV.
            let face = (i / 4) as f32;
            *uv = *uv * (1.0 + face) + Vec2::splat(10.0 * face);
        }
        let tile = 0.5;
        let fur = generate(&m.positions, &m.indices, m.uvs.as_deref(), tile);
        assert_eq!((fur.islands, fur.charts), (6, 0));
        let positions: Vec<Vec3> = fur
            .origin
            .iter()
            .map(|&o| m.positions[o as usize])
            .collect();
        for t in fur.indices.chunks_exact(3) {
            let p = [0, 1, 2].map(|i| positions[t[i] as usize]);
            let q = [0, 1, 2].map(|i| fur.uvs[t[i] as usize]);
            // One noise tile spans `tile` mesh units everywhere.
            let s = texel_size(p, q).unwrap();
            assert!((s - tile).abs() < 1e-4, "{s}");
        }
    }

    #[test]
    fn a_mesh_without_uvs_gets_charts_with_no_pole() {
        let mut m = demo::sphere(1.0, 64, 32);
        m.uvs = None;
        let fur = apply(&mut m, 0.2);
        assert!(m.uvs.is_none(), "the skin keeps having no UVs");
        let s = spread(&m.positions, &m.indices, &fur.uvs);
        assert!(s.cv < 0.1 && s.degenerate_area == 0.0, "{s:?}");
        // No streaks: no triangle is stretched much more one way than the other.
        for t in m.indices.chunks_exact(3) {
            let p = [0, 1, 2].map(|i| m.positions[t[i] as usize]);
            let q = [0, 1, 2].map(|i| fur.uvs[t[i] as usize] * 0.2);
            let stretch = |a: usize, b: usize| (q[b] - q[a]).length() / (p[b] - p[a]).length();
            let (lo, hi) = [(0, 1), (1, 2), (2, 0)]
                .map(|(a, b)| stretch(a, b))
                .iter()
                .fold((f32::MAX, 0.0f32), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            assert!(lo > 0.75 && hi <= 1.0 + 1e-4, "edge stretch {lo}..{hi}");
        }
    }

    #[test]
    fn apply_splits_vertices_but_keeps_every_triangle_and_attribute() {
        let mut m = demo::torus(1.0, 0.3, 32, 12);
        let before = m.clone();
        let fur = apply(&mut m, 0.3);
        assert_eq!(m.indices.len(), before.indices.len());
        assert_eq!(m.positions.len(), fur.uvs.len());
        for (t, (a, b)) in m.indices.iter().zip(&before.indices).enumerate() {
            let (a, b) = (*a as usize, *b as usize);
            assert_eq!(m.positions[a], before.positions[b], "corner {t}");
            assert_eq!(
                m.normals.as_ref().unwrap()[a],
                before.normals.as_ref().unwrap()[b]
            );
            assert_eq!(m.uvs.as_ref().unwrap()[a], before.uvs.as_ref().unwrap()[b]);
        }
    }

    #[test]
    fn output_is_deterministic() {
        let m = demo::torus(1.0, 0.3, 24, 12);
        let a = generate(&m.positions, &m.indices, None, 0.3);
        let b = generate(&m.positions, &m.indices, None, 0.3);
        assert_eq!(a, b);
    }

    #[test]
    fn spread_counts_triangles_with_no_uv_area() {
        let m = demo::cube(1.0);
        let uvs = vec![Vec2::ZERO; m.positions.len()];
        let s = spread(&m.positions, &m.indices, &uvs);
        assert_eq!(s.degenerate_area, 1.0);
    }

    #[test]
    fn strand_width_is_relative_to_the_diagonal_by_default() {
        assert_eq!(
            StrandWidth::default().resolve(100.0),
            100.0 * DEFAULT_STRAND_WIDTH
        );
        assert_eq!(StrandWidth::Absolute(0.5).resolve(100.0), 0.5);
    }
}
