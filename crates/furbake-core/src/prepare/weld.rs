//! Welding: which vertices share a position (within a tolerance relative to the bounding box),
//! and the fur direction that all of them extrude along. Extruding along split normals would
//! tear the shells apart at hard edges, UV seams and in triangle soups.

use std::collections::HashMap;

use foldhash::fast::FixedState;

use glam::Vec3;

use crate::mesh::Mesh;

/// Relative weld tolerance: positions closer than this times the bounding-box diagonal weld.
pub const WELD_TOLERANCE: f32 = 1e-5;

/// A group id per vertex: vertices with the same id share a position. Ids are dense,
/// `0..group_count`, numbered in order of first appearance (so the result is deterministic).
pub fn position_groups(positions: &[Vec3], diagonal: f32) -> (Vec<u32>, usize) {
    const END: u32 = u32::MAX;
    let eps = (diagonal * WELD_TOLERANCE).max(f32::MIN_POSITIVE);
    let cell = |p: Vec3| -> [i64; 3] { (p / eps).floor().to_array().map(|c| c as i64) };
    // Each grid cell holds its groups as a list threaded through `next` (first and last
    // group), in order of creation: no allocation per cell, and the same search order as a
    // list per cell. The hasher only speeds the lookups; it cannot change the result.
    let mut grid: HashMap<[i64; 3], (u32, u32), FixedState> =
        HashMap::with_capacity_and_hasher(positions.len() / 2, FixedState::default());
    let mut next: Vec<u32> = Vec::new();
    let mut representative: Vec<Vec3> = Vec::new();
    let mut groups = Vec::with_capacity(positions.len());
    for &p in positions {
        let c = cell(p);
        let mut found = None;
        'search: for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(&(first, _)) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                        let mut g = first;
                        while g != END {
                            if representative[g as usize].distance(p) <= eps {
                                found = Some(g);
                                break 'search;
                            }
                            g = next[g as usize];
                        }
                    }
                }
            }
        }
        let g = found.unwrap_or_else(|| {
            let g = representative.len() as u32;
            representative.push(p);
            next.push(END);
            grid.entry(c)
                .and_modify(|(_, last)| {
                    next[*last as usize] = g;
                    *last = g;
                })
                .or_insert((g, g));
            g
        });
        groups.push(g);
    }
    (groups, representative.len())
}

/// Angle-weighted face normals summed per position group (unnormalised). Zero-area triangles
/// contribute nothing.
pub fn group_face_normals(mesh: &Mesh, groups: &[u32], group_count: usize) -> Vec<Vec3> {
    let mut sum = vec![Vec3::ZERO; group_count];
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|i| mesh.positions[t[i] as usize]);
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        if !(face.length_squared() > 0.0) {
            continue;
        }
        let face = face.normalize();
        for i in 0..3 {
            let (e1, e2) = (p[(i + 1) % 3] - p[i], p[(i + 2) % 3] - p[i]);
            let angle = e1.angle_between(e2);
            if angle.is_finite() {
                sum[groups[t[i] as usize] as usize] += face * angle;
            }
        }
    }
    sum
}

/// The unit extrusion direction of every vertex: the shading normals of all vertices that
/// share its position, averaged. Where they cancel (a two-sided sheet), the angle-weighted face
/// normal of the group; where that vanishes too, +Y, so no direction is ever NaN. `groups`,
/// `count`: the mesh's [`position_groups`].
pub fn fur_directions(mesh: &Mesh, groups: &[u32], count: usize) -> Vec<Vec3> {
    let mut sum = vec![Vec3::ZERO; count];
    if let Some(normals) = &mesh.normals {
        for (&g, &n) in groups.iter().zip(normals) {
            if n.is_finite() {
                sum[g as usize] += n.normalize_or_zero();
            }
        }
    }
    let faces = group_face_normals(mesh, groups, count);
    let unit: Vec<Vec3> = sum
        .iter()
        .zip(&faces)
        .map(|(&s, &f)| {
            s.try_normalize()
                .or_else(|| f.try_normalize())
                .unwrap_or(Vec3::Y)
        })
        .collect();
    groups.iter().map(|&g| unit[g as usize]).collect()
}
