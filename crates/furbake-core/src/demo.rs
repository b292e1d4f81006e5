//! Procedural meshes made by the project: the built-in demo and test shapes. Each has authored
//! normals and UVs, like an artist's export would.

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use crate::format::Attribute;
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

/// Where [`placements_scene`] shows its spheres (world centres, radius
/// [`PLACED_RADIUS`]): mesh `shared` at its node and, mirrored in x, at a second node; mesh
/// `instanced` at each of its node's three `EXT_mesh_gpu_instancing` instances.
pub const PLACED_CENTRES: [[f32; 3]; 5] = [
    [-2.0, 1.25, 0.0],
    [2.0, 1.25, 0.0],
    [-2.0, -1.25, 0.0],
    [0.0, -1.25, 0.0],
    [2.0, -1.25, 0.0],
];
/// The radius of [`placements_scene`]'s spheres.
pub const PLACED_RADIUS: f32 = 0.5;

/// A test input (GLB bytes) whose meshes the scene shows several times: mesh `shared` used by
/// two nodes (the second mirrors it, scale x = -1) and mesh `instanced` on one node with
/// `EXT_mesh_gpu_instancing` (TRANSLATION, ROTATION, SCALE; three instances, the second
/// turned). Every viewer and engine port must draw fur at each of [`PLACED_CENTRES`].
pub fn placements_scene() -> Vec<u8> {
    use crate::format::{
        EXT_MESH_GPU_INSTANCING, INSTANCE_ROTATION, INSTANCE_SCALE, INSTANCE_TRANSLATION,
    };
    let ball = sphere(PLACED_RADIUS, 24, 12);
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    // One view and accessor per array: (bytes, count, type, component type).
    let mut push = |bytes: &[u8], count: usize, kind: &str, component: u32, target: Option<u32>| {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let mut view =
            serde_json::json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = t.into();
        }
        views.push(view);
        bin.extend_from_slice(bytes);
        accessors.push(serde_json::json!({
            "bufferView": views.len() - 1, "componentType": component, "count": count, "type": kind
        }));
        accessors.len() - 1
    };
    let floats = |v: &[f32]| bytemuck::cast_slice::<f32, u8>(v).to_vec();
    let (lo, hi) = ball.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let primitive = |push: &mut Push, material: usize| {
        let n = ball.positions.len();
        let pos: Vec<f32> = ball.positions.iter().flat_map(|p| p.to_array()).collect();
        let nrm: Vec<f32> = ball
            .normals
            .iter()
            .flatten()
            .flat_map(|p| p.to_array())
            .collect();
        let uv: Vec<f32> = ball
            .uvs
            .iter()
            .flatten()
            .flat_map(|p| p.to_array())
            .collect();
        let p = push(&floats(&pos), n, "VEC3", 5126, Some(34962));
        let nn = push(&floats(&nrm), n, "VEC3", 5126, Some(34962));
        let t = push(&floats(&uv), n, "VEC2", 5126, Some(34962));
        let i = push(
            bytemuck::cast_slice(&ball.indices),
            ball.indices.len(),
            "SCALAR",
            5125,
            Some(34963),
        );
        (
            p,
            serde_json::json!({
                "attributes": {
                    Attribute::Position.name(): p,
                    Attribute::Normal.name(): nn,
                    Attribute::Texcoord0.name(): t,
                },
                "indices": i, "material": material
            }),
        )
    };
    let (p0, shared) = primitive(&mut push, 0);
    let (p1, instanced) = primitive(&mut push, 1);
    // The instanced node sits at the second row's height; its instances spread along x.
    let row = [0.0, PLACED_CENTRES[2][1], 0.0];
    let [a, b, c] = [2, 3, 4].map(|k| {
        let [x, y, z] = PLACED_CENTRES[k];
        [x - row[0], y - row[1], z - row[2]]
    });
    let translation = push(&floats(&[a, b, c].concat()), 3, "VEC3", 5126, None);
    let turn = glam::Quat::from_rotation_y(PI / 2.0).to_array();
    let identity = glam::Quat::IDENTITY.to_array();
    let rotation = push(
        &floats(&[identity, turn, identity].concat()),
        3,
        "VEC4",
        5126,
        None,
    );
    let scale = push(&floats(&[1.0f32; 9]), 3, "VEC3", 5126, None);
    for p in [p0, p1] {
        accessors[p]["min"] = serde_json::json!(lo.to_array());
        accessors[p]["max"] = serde_json::json!(hi.to_array());
    }
    let [l, r, ..] = PLACED_CENTRES;
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "furbake demo::placements_scene"},
        "extensionsUsed": [EXT_MESH_GPU_INSTANCING],
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"name": "shared", "mesh": 0, "translation": l},
            {"name": "shared mirrored", "mesh": 0, "translation": r, "scale": [-1.0, 1.0, 1.0]},
            {"name": "instanced", "mesh": 1, "translation": row,
             "extensions": {EXT_MESH_GPU_INSTANCING: {"attributes": {
                INSTANCE_TRANSLATION: translation, INSTANCE_ROTATION: rotation,
                INSTANCE_SCALE: scale}}}},
        ],
        "meshes": [{"name": "shared", "primitives": [shared]},
                   {"name": "instanced", "primitives": [instanced]}],
        "materials": [
            {"name": "shared", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.5, 0.3, 1.0]}},
            {"name": "instanced", "pbrMetallicRoughness": {"baseColorFactor": [0.4, 0.6, 0.8, 1.0]}},
        ],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    crate::format::glb_container(
        &serde_json::to_vec(&json).expect("JSON of plain values"),
        bin,
    )
}

/// A GLB of `mesh` whose colour is its vertex colour alone: POSITION, NORMAL (the mesh's, which
/// it must have) and `colours` as `COLOR_0` (VEC3 FLOAT, one per vertex) over a white material,
/// no texture. The input of the ports' vertex-colour tests (viewer and Bevy).
pub fn vertex_coloured_glb(mesh: &Mesh, colours: &[[f32; 3]]) -> Vec<u8> {
    use crate::format::Attribute;
    assert_eq!(colours.len(), mesh.positions.len(), "one colour a vertex");
    let normals = mesh.normals.as_ref().expect("a mesh with normals");
    let vec3s = |v: &[Vec3]| v.iter().flat_map(|p| p.to_array()).collect::<Vec<f32>>();
    let (lo, hi) = mesh.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let arrays: [Vec<u8>; 4] = [
        bytemuck::cast_slice(&vec3s(&mesh.positions)).to_vec(),
        bytemuck::cast_slice(&vec3s(normals)).to_vec(),
        bytemuck::cast_slice(colours).to_vec(),
        bytemuck::cast_slice(&mesh.indices).to_vec(),
    ];
    let mut bin = Vec::new();
    let mut views = Vec::new();
    for a in &arrays {
        views
            .push(serde_json::json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": a.len()}));
        bin.extend_from_slice(a);
    }
    let n = mesh.positions.len();
    let vec3 = |view: usize| serde_json::json!({"bufferView": view, "componentType": 5126, "count": n, "type": "VEC3"});
    let mut positions = vec3(0);
    positions["min"] = serde_json::json!(lo.to_array());
    positions["max"] = serde_json::json!(hi.to_array());
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "furbake demo::vertex_coloured_glb"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {
            Attribute::Position.name(): 0, Attribute::Normal.name(): 1, Attribute::Color0.name(): 2},
            "indices": 3, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0]}}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": [positions, vec3(1), vec3(2),
            {"bufferView": 3, "componentType": 5125, "count": mesh.indices.len(), "type": "SCALAR"}],
    });
    crate::format::glb_container(
        &serde_json::to_vec(&json).expect("JSON of plain values"),
        bin,
    )
}

/// Adds one array to [`placements_scene`]'s buffer (bytes, count, type, component type,
/// target): its accessor's index.
type Push<'a> = dyn FnMut(&[u8], usize, &str, u32, Option<u32>) -> usize + 'a;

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
