//! Per-vertex tangent frames for tangent-space data (a comb's flow map): MikkTSpace
//! (Mikkelsen, "Simulation of Wrinkled Surfaces Revisited", 2008), the frame glTF prescribes
//! where a primitive has no `TANGENT` (glTF 2.0, 3.7.2.1), through the `bevy_mikktspace` crate.

use glam::{Vec2, Vec3};

use crate::mesh::Mesh;

/// A vertex's frame: the unit directions of increasing U and of increasing V on the surface
/// (V as stored: glTF's V runs down the image).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub u: Vec3,
    pub v: Vec3,
}

struct Geometry<'a> {
    positions: &'a [Vec3],
    normals: &'a [Vec3],
    uvs: &'a [Vec2],
    indices: &'a [u32],
    /// Per vertex, the sums of its corners' U and V directions.
    sums: Vec<(Vec3, Vec3)>,
}

impl Geometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.indices[face * 3 + vert] as usize
    }
}

impl bevy_mikktspace::Geometry for Geometry<'_> {
    fn num_faces(&self) -> usize {
        self.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.vertex(face, vert)].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.normals[self.vertex(face, vert)].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uvs[self.vertex(face, vert)].to_array()
    }
    fn set_tangent(
        &mut self,
        space: Option<bevy_mikktspace::TangentSpace>,
        face: usize,
        vert: usize,
    ) {
        // A corner MikkTSpace could not give a frame (a triangle degenerate in UV with no
        // neighbour to borrow from) adds nothing.
        if let Some(s) = space {
            let i = self.vertex(face, vert);
            self.sums[i].0 += Vec3::from(s.tangent());
            self.sums[i].1 += Vec3::from(s.bi_tangent());
        }
    }
}

/// Each vertex's frame: from the input's `TANGENT` when it has one, else MikkTSpace's from its
/// UVs and normals; `None` where it has none (a zero tangent; every corner of the vertex
/// degenerate in UV). A vertex whose corners MikkTSpace splits gets their mean.
pub fn frames(mesh: &Mesh, uvs: &[Vec2]) -> Vec<Option<Frame>> {
    let normals = mesh
        .normals
        .as_deref()
        .expect("a prepared mesh has normals");
    if let Some(tangents) = &mesh.tangents {
        // glTF's bitangent, cross(normal, tangent) * w, points up the image: against V.
        return tangents
            .iter()
            .zip(normals)
            .map(|(t, n)| {
                let u = t.truncate().try_normalize()?;
                let up = (n.cross(u) * t.w).try_normalize()?;
                Some(Frame { u, v: -up })
            })
            .collect();
    }
    let mut g = Geometry {
        positions: &mesh.positions,
        normals,
        uvs,
        indices: &mesh.indices,
        sums: vec![(Vec3::ZERO, Vec3::ZERO); mesh.vertex_count()],
    };
    // It fails only on a mesh without faces, which has no frames to give.
    if bevy_mikktspace::generate_tangents(&mut g).is_err() {
        return vec![None; mesh.vertex_count()];
    }
    g.sums
        .iter()
        .map(|&(u, v)| {
            Some(Frame {
                u: u.try_normalize()?,
                v: v.try_normalize()?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plane_s_frame_follows_its_uvs() {
        // A quad in the XZ plane facing +Y, U along +X and V along -Z.
        let mesh = Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::new(0.0, 0.0, -1.0),
            ],
            normals: Some(vec![Vec3::Y; 4]),
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        };
        let uvs = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        for f in frames(&mesh, &uvs) {
            let f = f.expect("a frame");
            assert!(f.u.distance(Vec3::X) < 1e-5, "{f:?}");
            assert!(f.v.distance(-Vec3::Z) < 1e-5, "{f:?}");
        }
        // The input's TANGENT, as glTF defines it (its bitangent up the image, so w = -1 on
        // this quad, as three.js's `computeMikkTSpaceTangents` negates MikkTSpace's sign for
        // glTF), gives the same frame; with w = +1 (mirrored) V flips; another tangent is
        // followed, not the UVs.
        let with = |t: glam::Vec4| Mesh {
            tangents: Some(vec![t; 4]),
            ..mesh.clone()
        };
        for (t, u, v) in [
            (glam::Vec4::new(1.0, 0.0, 0.0, -1.0), Vec3::X, -Vec3::Z),
            (glam::Vec4::new(1.0, 0.0, 0.0, 1.0), Vec3::X, Vec3::Z),
            (glam::Vec4::new(0.0, 0.0, -1.0, 1.0), -Vec3::Z, Vec3::X),
        ] {
            for f in frames(&with(t), &uvs) {
                let f = f.expect("a frame");
                assert!(
                    f.u.distance(u) < 1e-6 && f.v.distance(v) < 1e-6,
                    "{t}: {f:?}"
                );
            }
        }
        assert_eq!(frames(&with(glam::Vec4::ZERO), &uvs), vec![None; 4]);
    }
}
