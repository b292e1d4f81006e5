//! UVs: the input's, or a generated projection when the user asks for one. Projections are
//! computed per triangle corner, then vertices are split where neighbouring triangles need
//! different UVs (a seam), so no triangle stretches across the whole texture.

use std::collections::HashMap;

use glam::{Vec2, Vec3};

use crate::{
    error::{Error, Result},
    mesh::Mesh,
    params::UvMode,
};

pub fn ensure_uvs(mesh: &mut Mesh, mode: UvMode, source: &str) -> Result<()> {
    match mode {
        UvMode::Input | UvMode::InputOrBox if mesh.uvs.is_some() => Ok(()),
        UvMode::Input => Err(Error::input(
            source,
            format!(
                "mesh '{}' has no UVs (TEXCOORD_0); the fur noise needs them. \
                 Pass --uv box or --uv sphere to generate a projection",
                mesh.name
            ),
        )),
        UvMode::Box | UvMode::InputOrBox => {
            project(mesh, box_corner_uvs);
            Ok(())
        }
        UvMode::Sphere => {
            project(mesh, sphere_corner_uvs);
            Ok(())
        }
    }
}

/// Replace UVs with per-corner ones from `corner_uvs(positions of a triangle, frame)`, splitting
/// vertices whose corners disagree.
fn project(mesh: &mut Mesh, corner_uvs: fn([Vec3; 3], &Frame) -> [Vec2; 3]) {
    let (lo, hi) = mesh.bounds();
    let frame = Frame {
        centre: (lo + hi) * 0.5,
        extent: (hi - lo).max_element().max(f32::MIN_POSITIVE),
    };
    let mut split: HashMap<(u32, [u32; 2]), u32> = HashMap::new();
    let mut origin: Vec<u32> = Vec::new();
    let mut uvs: Vec<Vec2> = Vec::new();
    let mut indices = Vec::with_capacity(mesh.indices.len());
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|i| mesh.positions[t[i] as usize]);
        let corner = corner_uvs(p, &frame);
        for i in 0..3 {
            let key = (t[i], corner[i].to_array().map(f32::to_bits));
            let id = *split.entry(key).or_insert_with(|| {
                origin.push(t[i]);
                uvs.push(corner[i]);
                (uvs.len() - 1) as u32
            });
            indices.push(id);
        }
    }
    fn gather<T: Copy>(values: &[T], origin: &[u32]) -> Vec<T> {
        origin.iter().map(|&o| values[o as usize]).collect()
    }
    mesh.positions = gather(&mesh.positions, &origin);
    mesh.normals = mesh.normals.as_deref().map(|v| gather(v, &origin));
    mesh.joints = mesh.joints.as_deref().map(|v| gather(v, &origin));
    mesh.weights = mesh.weights.as_deref().map(|v| gather(v, &origin));
    mesh.colors = mesh.colors.as_deref().map(|v| gather(v, &origin));
    mesh.colour_uvs = mesh.colour_uvs.as_deref().map(|v| gather(v, &origin));
    mesh.fur_uvs = mesh.fur_uvs.as_deref().map(|v| gather(v, &origin));
    mesh.uvs = Some(uvs);
    // The input's tangents belong to the UVs they replace.
    mesh.tangents = None;
    mesh.indices = indices;
}

struct Frame {
    centre: Vec3,
    extent: f32,
}

/// Box projection: each triangle is projected along the axis its face normal points most along.
fn box_corner_uvs(p: [Vec3; 3], frame: &Frame) -> [Vec2; 3] {
    let n = (p[1] - p[0]).cross(p[2] - p[0]).abs();
    let (a, b) = if n.x >= n.y && n.x >= n.z {
        (2, 1)
    } else if n.y >= n.z {
        (0, 2)
    } else {
        (0, 1)
    };
    p.map(|q| {
        let q = (q - frame.centre) / frame.extent + Vec3::splat(0.5);
        Vec2::new(q[a], q[b])
    })
}

/// Spherical projection about the bounding-box centre; corners of a triangle that straddles the
/// longitude seam are unwrapped onto the same side.
fn sphere_corner_uvs(p: [Vec3; 3], frame: &Frame) -> [Vec2; 3] {
    let mut uv = p.map(|q| {
        let d = (q - frame.centre).try_normalize().unwrap_or(Vec3::Y);
        let u = d.z.atan2(d.x) / std::f32::consts::TAU + 0.5;
        let v = d.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
        Vec2::new(u, v)
    });
    let max_u = uv.iter().map(|t| t.x).fold(f32::MIN, f32::max);
    for t in &mut uv {
        if max_u - t.x > 0.5 {
            t.x += 1.0;
        }
    }
    uv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo;

    #[test]
    fn missing_uvs_are_an_error_naming_the_file() {
        let mut m = demo::cube(1.0);
        m.uvs = None;
        let e = ensure_uvs(&mut m, UvMode::Input, "in/cube.obj")
            .unwrap_err()
            .to_string();
        assert!(e.contains("in/cube.obj") && e.contains("--uv"), "{e}");
    }

    #[test]
    fn sphere_projection_never_stretches_a_triangle_across_the_texture() {
        let mut m = demo::sphere(1.0, 24, 12);
        m.uvs = None;
        ensure_uvs(&mut m, UvMode::Sphere, "demo").unwrap();
        let uvs = m.uvs.as_ref().unwrap();
        for t in m.indices.chunks(3) {
            let us = t.iter().map(|&i| uvs[i as usize].x);
            let (lo, hi) = us.fold((f32::MAX, f32::MIN), |(a, b), u| (a.min(u), b.max(u)));
            // Pole triangles span longitude legitimately; elsewhere a triangle is narrow.
            let pole = t.iter().any(|&i| m.positions[i as usize].y.abs() > 0.99);
            assert!(pole || hi - lo < 0.2, "triangle spans u {lo}..{hi}");
        }
        assert_eq!(m.positions.len(), uvs.len());
    }

    #[test]
    fn box_projection_keeps_every_corner_position() {
        let mut m = demo::cube(1.0);
        let before = m.positions.clone();
        ensure_uvs(&mut m, UvMode::Box, "demo").unwrap();
        for p in &m.positions {
            assert!(before.contains(p));
        }
    }
}
