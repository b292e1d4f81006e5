//! The vertex the merged shell buffer holds, as one `#[repr(C)]` struct: its field names are
//! the WGSL `FurVertex` members (fur.wgsl), and the attribute table below is built from the
//! struct's own field offsets, so nothing is hand-counted. The tests check every attribute
//! against the WGSL struct (location and type) through naga.
//!
//! Skinning (`JOINTS_0`, `WEIGHTS_0`) is not in the vertex: it is [`SkinWeights`], a storage
//! buffer indexed by vertex, with one entry (the identity joint) for an unskinned mesh. Most
//! baked files are unskinned, and their 72-byte vertex is what a large file costs in GPU
//! memory (on a software GPU, in host memory); the vertex colour is 4 bytes of it.

use std::mem::{offset_of, size_of};

use wgpu::{VertexAttribute, VertexBufferLayout, VertexFormat, VertexStepMode};

use crate::mesh::ViewMesh;

/// One vertex of the merged buffer, field for field the WGSL `FurVertex`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FurVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    /// `_LAYER`.
    pub layer: f32,
    /// `_FUR_DIRECTION`: unit extrusion direction.
    pub direction: [f32; 3],
    /// `TEXCOORD_1.y`: 0 shell, 1 fin.
    pub kind: f32,
    /// `_FUR_MASK.y`: the density mask's factor (1 without masks).
    pub density_scale: f32,
    /// `_FUR_MASK.x`: the length mask's factor (1 without masks).
    pub length_scale: f32,
    /// Where the part's base colour texture is sampled (the skin's UV, on every shell).
    pub colour_uv: [f32; 2],
    /// The vertex colour (skin `COLOR_0`, fur `COLOR_1`), unorm8 linear RGBA; white without.
    pub colour: [u8; 4],
}

/// One row of [`FIELDS`]: a `FurVertex` field's name, and its attribute at the field's offset.
macro_rules! field {
    ($name:ident, $format:ident, $location:expr) => {
        (
            stringify!($name),
            VertexAttribute {
                format: VertexFormat::$format,
                offset: offset_of!(FurVertex, $name) as u64,
                shader_location: $location,
            },
        )
    };
}

/// Every attribute under its field (and WGSL member) name.
pub const FIELDS: [(&str, VertexAttribute); 10] = [
    field!(position, Float32x3, 0),
    field!(normal, Float32x3, 1),
    field!(uv, Float32x2, 2),
    field!(layer, Float32, 3),
    field!(direction, Float32x3, 4),
    field!(kind, Float32, 6),
    field!(density_scale, Float32, 9),
    field!(length_scale, Float32, 10),
    field!(colour_uv, Float32x2, 11),
    field!(colour, Unorm8x4, 12),
];

const fn attributes() -> [VertexAttribute; FIELDS.len()] {
    let mut out = [FIELDS[0].1; FIELDS.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = FIELDS[i].1;
        i += 1;
    }
    out
}

const ATTRIBUTES: [VertexAttribute; FIELDS.len()] = attributes();

/// The instanced draw's per-instance layer (`vs_instanced`'s `instance_layer`).
pub const INSTANCE_LAYER: VertexAttribute = VertexAttribute {
    format: VertexFormat::Float32,
    offset: 0,
    shader_location: 5,
};
const INSTANCE_ATTRIBUTES: [VertexAttribute; 1] = [INSTANCE_LAYER];

/// The merged buffer's layout (buffer 0 of every pipeline).
pub fn layout() -> VertexBufferLayout<'static> {
    VertexBufferLayout {
        array_stride: size_of::<FurVertex>() as u64,
        step_mode: VertexStepMode::Vertex,
        attributes: &ATTRIBUTES,
    }
}

/// The instanced draw's buffer 1: one `f32` layer per instance.
pub fn instance_layout() -> VertexBufferLayout<'static> {
    VertexBufferLayout {
        array_stride: size_of::<f32>() as u64,
        step_mode: VertexStepMode::Instance,
        attributes: &INSTANCE_ATTRIBUTES,
    }
}

impl FurVertex {
    /// The mesh's vertices in buffer order.
    pub fn from_mesh(mesh: &ViewMesh) -> Vec<FurVertex> {
        FurVertex::from_mesh_range(mesh, 0..mesh.positions.len())
    }

    /// The vertices `range` of [`FurVertex::from_mesh`] (the upload builds the buffer a
    /// chunk at a time).
    pub fn from_mesh_range(mesh: &ViewMesh, range: std::ops::Range<usize>) -> Vec<FurVertex> {
        range
            .map(|i| FurVertex {
                position: mesh.positions[i],
                normal: mesh.normals[i],
                uv: mesh.uvs[i],
                layer: mesh.layers[i],
                direction: mesh.directions[i],
                kind: mesh.kinds[i],
                density_scale: mesh.density_scale.as_ref().map_or(1.0, |d| d[i]),
                length_scale: mesh.length_scale.as_ref().map_or(1.0, |d| d[i]),
                colour_uv: mesh.colour_uvs[i],
                colour: mesh.vertex_colours.as_ref().map_or([255; 4], |c| c[i]),
            })
            .collect()
    }
}

/// One vertex's skinning, field for field the WGSL `SkinWeights` (fur.wgsl's storage buffer
/// `skin_weights`, indexed by vertex; an unskinned mesh binds the one entry
/// [`SkinWeights::UNSKINNED`], which every vertex reads).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SkinWeights {
    /// `JOINTS_0`.
    pub joints: [u32; 4],
    /// `WEIGHTS_0`, renormalised.
    pub weights: [f32; 4],
}

impl SkinWeights {
    /// Joint 0 (the identity an unskinned mesh's joint buffer holds) with weight 1.
    pub const UNSKINNED: SkinWeights = SkinWeights {
        joints: [0; 4],
        weights: [1.0, 0.0, 0.0, 0.0],
    };

    /// The skinning of vertices `range`, or `None` for an unskinned mesh. Weights are
    /// renormalised (glTF wants a sum of 1; exporters round), an all-zero row too.
    pub fn from_mesh_range(
        mesh: &ViewMesh,
        range: std::ops::Range<usize>,
    ) -> Option<Vec<SkinWeights>> {
        let (Some(w), Some(j)) = (&mesh.weights, &mesh.joints) else {
            return None;
        };
        Some(
            range
                .map(|i| {
                    let sum: f32 = w[i].iter().sum();
                    SkinWeights {
                        joints: j[i].map(u32::from),
                        weights: if sum > 1e-6 {
                            w[i].map(|x| x / sum)
                        } else {
                            SkinWeights::UNSKINNED.weights
                        },
                    }
                })
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::wgsl_reflect::{self, Ty};

    #[test]
    fn every_attribute_matches_the_wgsl_vertex_struct() {
        let module = wgsl_reflect::render_module();
        let members = wgsl_reflect::vertex_inputs(&module, "FurVertex");
        assert_eq!(members.len(), FIELDS.len(), "{members:?}");
        for (name, location, ty) in &members {
            let (_, a) = FIELDS
                .iter()
                .find(|(n, _)| *n == name.as_str())
                .unwrap_or_else(|| panic!("WGSL member `{name}` has no Rust field"));
            assert_eq!(a.shader_location, *location, "{name}");
            let format = match ty {
                Ty::F32(1) => VertexFormat::Float32,
                Ty::F32(2) => VertexFormat::Float32x2,
                Ty::F32(3) => VertexFormat::Float32x3,
                // Colours are unorm8x4 in the buffer, vec4<f32> in the shader.
                Ty::F32(4) if a.format == VertexFormat::Unorm8x4 => VertexFormat::Unorm8x4,
                Ty::F32(4) => VertexFormat::Float32x4,
                other => panic!("{name}: no vertex format for {other:?}"),
            };
            assert_eq!(a.format, format, "{name}");
        }
        // The attributes tile the struct: each starts where the previous ends, the last ends
        // at the stride (no gap, no overlap).
        let mut end = 0;
        let mut sorted = ATTRIBUTES.to_vec();
        sorted.sort_by_key(|a| a.offset);
        for a in sorted {
            assert_eq!(a.offset, end, "{a:?}");
            end += a.format.size();
        }
        assert_eq!(end, size_of::<FurVertex>() as u64);
        assert_eq!(
            size_of::<FurVertex>(),
            18 * 4,
            "72 bytes a vertex: 17 floats and 4 colour bytes (skinning is in its own buffer)"
        );
        // The instance layer's location is free in the vertex struct.
        assert!(ATTRIBUTES
            .iter()
            .all(|a| a.shader_location != INSTANCE_LAYER.shader_location));
    }

    #[test]
    fn an_unskinned_mesh_has_no_skin_weights_and_a_skinned_one_renormalised_weights() {
        let mut m = crate::testing::small_sphere(crate::mesh::NoiseKind::Classic, 2);
        let v = FurVertex::from_mesh(&m);
        assert_eq!(v.len(), m.positions.len());
        assert_eq!((v[5].position, v[5].layer), (m.positions[5], m.layers[5]));
        let n = m.positions.len();
        assert_eq!(SkinWeights::from_mesh_range(&m, 0..n), None);
        m.weights = Some(vec![[2.0, 2.0, 0.0, 0.0]; n]);
        m.joints = Some(vec![[0, 1, 0, 0]; n]);
        m.weights.as_mut().unwrap()[1] = [0.0; 4];
        let s = SkinWeights::from_mesh_range(&m, 0..n).unwrap();
        assert_eq!(s.len(), n);
        assert_eq!(
            (s[0].weights, s[0].joints),
            ([0.5, 0.5, 0.0, 0.0], [0, 1, 0, 0])
        );
        assert_eq!(s[1].weights, SkinWeights::UNSKINNED.weights);
    }

    #[test]
    fn skin_weights_match_the_wgsl_struct() {
        let module = wgsl_reflect::render_module();
        let (members, size) = wgsl_reflect::struct_layout(&module, "SkinWeights");
        assert_eq!(size as usize, size_of::<SkinWeights>());
        assert_eq!(
            members,
            vec![
                ("joints".to_string(), offset_of!(SkinWeights, joints) as u32),
                (
                    "weights".to_string(),
                    offset_of!(SkinWeights, weights) as u32
                ),
            ]
        );
        assert_eq!(size_of::<SkinWeights>(), 32);
    }
}
