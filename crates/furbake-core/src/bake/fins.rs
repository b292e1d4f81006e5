//! Fins: one quad per distinct edge of the base mesh (edges welded by position), standing on the
//! edge and rising along the fur direction. They fill the gaps that shells show at grazing views
//! (Lengyel et al., I3D 2001); the shader shows them only near silhouettes (FORMAT.md, "Fins").

use std::collections::HashMap;

use glam::Vec3;

use foldhash::fast::FixedState;

use crate::prepare::PreparedMesh;

/// One fin: the edge's two base vertices (in the first triangle's winding) and its normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinEdge {
    pub a: u32,
    pub b: u32,
    /// Normalised sum of the adjacent faces' unit normals.
    pub normal: Vec3,
}

/// Every distinct edge of the triangles `indices` (over the prepared mesh's vertices), in order
/// of first appearance (deterministic).
pub fn fin_edges(prepared: &PreparedMesh, indices: &[u32]) -> Vec<FinEdge> {
    let mesh = &prepared.mesh;
    let groups = &prepared.groups;
    // A fast hash: the map is only looked up, never iterated, so it cannot change a result.
    let mut index: HashMap<(u32, u32), usize, FixedState> = HashMap::default();
    let mut edges: Vec<(u32, u32, Vec3)> = Vec::new();
    for t in indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|i| mesh.positions[t[i] as usize]);
        let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            let (ga, gb) = (groups[a as usize], groups[b as usize]);
            if ga == gb {
                continue; // welded to a point: no edge
            }
            let key = (ga.min(gb), ga.max(gb));
            let e = *index.entry(key).or_insert_with(|| {
                edges.push((a, b, Vec3::ZERO));
                edges.len() - 1
            });
            edges[e].2 += face;
        }
    }
    edges
        .into_iter()
        .map(|(a, b, n)| {
            let fallback = (prepared.directions[a as usize] + prepared.directions[b as usize])
                .normalize_or_zero();
            FinEdge {
                a,
                b,
                normal: n.try_normalize().unwrap_or(fallback),
            }
        })
        .collect()
}

/// The 12 indices of fin `f`: both windings (the fur material is single-sided and a fin must
/// show from either side). `first_vertex` is the first fin vertex.
pub fn fin_indices_of(f: u32, first_vertex: u32) -> [u32; 12] {
    // Vertices per fin: root a, root b, tip b, tip a.
    let [ra, rb, tb, ta] = [0, 1, 2, 3].map(|i| first_vertex + 4 * f + i);
    [ra, rb, tb, ra, tb, ta, ra, tb, rb, ra, ta, tb]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{demo, params::UvMode, prepare};

    #[test]
    fn a_cube_has_twelve_fins_with_diagonal_normals() {
        let prepared = prepare::prepare(demo::cube(0.5), UvMode::Input, None, "cube").unwrap();
        let edges = fin_edges(&prepared, &prepared.mesh.indices);
        // 12 cube edges + 6 face diagonals (each face is two triangles).
        assert_eq!(edges.len(), 18);
        let cube_edges: Vec<_> = edges
            .iter()
            .filter(|e| e.normal.abs().max_element() < 0.99)
            .collect();
        assert_eq!(cube_edges.len(), 12);
        for e in cube_edges {
            // Between two faces: the normal is the bisector, two components of 1/sqrt(2).
            let sorted = {
                let mut c = e.normal.abs().to_array();
                c.sort_by(f32::total_cmp);
                c
            };
            assert!(sorted[0].abs() < 1e-6 && (sorted[1] - 0.70710677).abs() < 1e-5);
        }
    }
}
