//! meshopt on the base mesh, once, before replication: vertex cache, then overdraw, then vertex
//! fetch order. Every shell reuses the result, so the optimisation never mixes shells.

use rayon::prelude::*;

use crate::mesh::Mesh;

/// How much vertex-cache efficiency the overdraw pass may give up (meshopt's usual 1.05).
const OVERDRAW_THRESHOLD: f32 = 1.05;

/// Returns, for every vertex of the optimised mesh, the vertex of the input it is.
pub fn optimize(mesh: &mut Mesh) -> Vec<u32> {
    let vertex_count = mesh.positions.len();
    let mut indices = meshopt::optimize_vertex_cache(&mesh.indices, vertex_count);
    let positions: &[u8] = bytemuck::cast_slice(&mesh.positions);
    let adapter = meshopt::VertexDataAdapter::new(positions, 12, 0)
        .expect("a Vec3 slice is a whole number of 12-byte vertices");
    meshopt::optimize_overdraw_in_place(&mut indices, &adapter, OVERDRAW_THRESHOLD);
    let (remap, used) = vertex_fetch_remap(&indices, vertex_count);
    mesh.indices = indices.par_iter().map(|&i| remap[i as usize]).collect();
    fn apply<T: Copy + Default + Send>(values: &mut Vec<T>, remap: &[u32], used: usize) {
        let mut out = vec![T::default(); used];
        for (old, &new) in remap.iter().enumerate() {
            if new != u32::MAX {
                out[new as usize] = values[old];
            }
        }
        *values = out;
    }
    // Every attribute at once (each is its own array).
    let remap = &remap;
    rayon::scope(|s| {
        s.spawn(|_| apply(&mut mesh.positions, remap, used));
        if let Some(v) = &mut mesh.normals {
            s.spawn(|_| apply(v, remap, used));
        }
        if let Some(v) = &mut mesh.uvs {
            s.spawn(|_| apply(v, remap, used));
        }
        if let Some(v) = &mut mesh.fur_uvs {
            s.spawn(|_| apply(v, remap, used));
        }
        if let Some(v) = &mut mesh.joints {
            s.spawn(|_| apply(v, remap, used));
        }
        if let Some(v) = &mut mesh.weights {
            s.spawn(|_| apply(v, remap, used));
        }
        if let Some(v) = &mut mesh.colors {
            s.spawn(|_| apply(v, remap, used));
        }
        if let Some(v) = &mut mesh.colour_uvs {
            s.spawn(|_| apply(v, remap, used));
        }
        if let Some(v) = &mut mesh.tangents {
            s.spawn(|_| apply(v, remap, used));
        }
        for t in &mut mesh.morph_targets {
            s.spawn(|_| apply(&mut t.positions, remap, used));
            if let Some(v) = &mut t.normals {
                s.spawn(|_| apply(v, remap, used));
            }
        }
    });
    let mut kept = vec![0u32; used];
    for (old, &new) in remap.iter().enumerate() {
        if new != u32::MAX {
            kept[new as usize] = old as u32;
        }
    }
    kept
}

/// Vertex fetch order: vertices renumbered in order of first use, unused ones dropped
/// (`u32::MAX`). This is meshopt's `optimizeVertexFetchRemap`; meshopt 0.4's wrapper truncates
/// the table to the used count, which breaks meshes with unused vertices, so it is done here.
fn vertex_fetch_remap(indices: &[u32], vertex_count: usize) -> (Vec<u32>, usize) {
    let mut remap = vec![u32::MAX; vertex_count];
    let mut next = 0u32;
    for &i in indices {
        let r = &mut remap[i as usize];
        if *r == u32::MAX {
            *r = next;
            next += 1;
        }
    }
    (remap, next as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo;

    #[test]
    fn keeps_every_triangle_and_drops_unused_vertices() {
        let mut m = demo::sphere(1.0, 16, 8);
        let before: Vec<[glam::Vec3; 3]> = m
            .indices
            .chunks(3)
            .map(|t| [0, 1, 2].map(|i| m.positions[t[i] as usize]))
            .collect();
        optimize(&mut m);
        let after: Vec<[glam::Vec3; 3]> = m
            .indices
            .chunks(3)
            .map(|t| [0, 1, 2].map(|i| m.positions[t[i] as usize]))
            .collect();
        assert_eq!(before.len(), after.len());
        for t in &before {
            // Same triangles (up to rotation of the corners), possibly reordered.
            let rotations = [[t[0], t[1], t[2]], [t[1], t[2], t[0]], [t[2], t[0], t[1]]];
            assert!(after.iter().any(|a| rotations.contains(a)));
        }
        // The sphere's pole rows have unused vertices; they are gone now.
        assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()));
        let used: std::collections::HashSet<_> = m.indices.iter().collect();
        assert_eq!(used.len(), m.positions.len());
    }
}
