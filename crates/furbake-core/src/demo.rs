//! Procedural meshes made by the project: the built-in demo and test shapes. Each has authored
//! normals and UVs, like an artist's export would.

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use crate::mesh::Mesh;

/// A UV sphere of the given radius. The seam column and the pole rings are duplicated
/// vertices, exactly where exported meshes split them.
pub fn sphere(radius: f32, segments: u32, rings: u32) -> Mesh {
    let (segments, rings) = (segments.max(3), rings.max(2));
    let mut mesh = Mesh {
        name: "sphere".into(),
        ..Mesh::default()
    };
    let (mut normals, mut uvs) = (Vec::new(), Vec::new());
    for r in 0..=rings {
        let v = r as f32 / rings as f32;
        let theta = v * PI;
        for s in 0..=segments {
            let u = s as f32 / segments as f32;
            let phi = u * TAU;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            mesh.positions.push(n * radius);
            normals.push(n);
            // u runs twice around (the noise tiles) so texels are square at the equator.
            uvs.push(Vec2::new(2.0 * u, v));
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * row + s, (r + 1) * row + s);
            if r != 0 {
                mesh.indices.extend([a, b, a + 1]);
            }
            if r != rings - 1 {
                mesh.indices.extend([a + 1, b, b + 1]);
            }
        }
    }
    mesh.normals = Some(normals);
    mesh.uvs = Some(uvs);
    mesh
}

/// A hard-edged cube (24 vertices, split normals, one UV square per face): the case where
/// extruding along shading normals tears the shells apart.
pub fn cube(half_size: f32) -> Mesh {
    let mut mesh = Mesh {
        name: "cube".into(),
        ..Mesh::default()
    };
    let (mut normals, mut uvs) = (Vec::new(), Vec::new());
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let n = Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
            // Two tangents spanning the face, ordered so the winding is counter-clockwise.
            let t = Vec3::from_array(std::array::from_fn(|i| {
                if i == (axis + 1) % 3 {
                    1.0
                } else {
                    0.0
                }
            }));
            let b = n.cross(t);
            let base = mesh.positions.len() as u32;
            for (du, dv) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                mesh.positions.push((n + t * du + b * dv) * half_size);
                normals.push(n);
                uvs.push(Vec2::new(du * 0.5 + 0.5, dv * 0.5 + 0.5));
            }
            mesh.indices
                .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    mesh.normals = Some(normals);
    mesh.uvs = Some(uvs);
    mesh
}

/// A torus around +Y: convex outside, saddle-shaped inside, where long fur self-intersects.
pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Mesh {
    let (segments, sides) = (segments.max(3), sides.max(3));
    let mut mesh = Mesh {
        name: "torus".into(),
        ..Mesh::default()
    };
    let (mut normals, mut uvs) = (Vec::new(), Vec::new());
    for i in 0..=segments {
        let u = i as f32 / segments as f32;
        let (su, cu) = (u * TAU).sin_cos();
        for j in 0..=sides {
            let v = j as f32 / sides as f32;
            let (sv, cv) = (v * TAU).sin_cos();
            let n = Vec3::new(cv * cu, sv, -cv * su);
            let centre = Vec3::new(cu, 0.0, -su) * major;
            mesh.positions.push(centre + n * minor);
            normals.push(n);
            uvs.push(Vec2::new(u * 4.0, v));
        }
    }
    let row = sides + 1;
    for i in 0..segments {
        for j in 0..sides {
            let (a, b) = (i * row + j, (i + 1) * row + j);
            mesh.indices.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    mesh.normals = Some(normals);
    mesh.uvs = Some(uvs);
    mesh
}

/// The demo's mesh name: `furbake bake` and `furbake demo` write `baked/demo_sphere.glb`.
pub const DEMO_NAME: &str = "demo_sphere";
/// How baked files name the demo as their source (`extras.furbake.source`).
pub const DEMO_SOURCE: &str = "demo:sphere";
/// The demo's noise: `furbake bake` with no input and `furbake demo` bake the same file.
pub const DEMO_NOISE: crate::format::NoiseKind = crate::format::NoiseKind::Strands;

/// The built-in demo: what `furbake bake` with no input bakes.
pub fn default_demo() -> Mesh {
    let mut m = sphere(1.0, 64, 32);
    m.name = DEMO_NAME.into();
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_outward_ccw(mesh: &Mesh) {
        let normals = mesh.normals.as_ref().unwrap();
        for t in mesh.indices.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|i| mesh.positions[t[i] as usize]);
            let face = (b - a).cross(c - a);
            assert!(
                face.dot(normals[t[0] as usize]) > 0.0,
                "triangle {t:?} winds inward"
            );
        }
    }

    #[test]
    fn demo_meshes_wind_outward() {
        assert_outward_ccw(&sphere(1.0, 16, 8));
        assert_outward_ccw(&cube(1.0));
        assert_outward_ccw(&torus(1.0, 0.3, 16, 8));
    }
}
