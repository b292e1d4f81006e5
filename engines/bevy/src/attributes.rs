//! The format's custom vertex attributes (FORMAT.md "Vertex attributes") as Bevy mesh
//! attributes: the one table from glTF attribute name to Bevy attribute and shader location.

use bevy::mesh::{MeshVertexAttribute, VertexFormat};

/// `_LAYER`: layer `k / N` in [0, 1].
pub const ATTRIBUTE_FUR_LAYER: MeshVertexAttribute =
    MeshVertexAttribute::new("_LAYER", 0x6675_7262_616b_0001, VertexFormat::Float32);
/// `_FUR_DIRECTION`: the unit extrusion direction (the strand's root tangent).
pub const ATTRIBUTE_FUR_DIRECTION: MeshVertexAttribute = MeshVertexAttribute::new(
    "_FUR_DIRECTION",
    0x6675_7262_616b_0002,
    VertexFormat::Float32x3,
);
/// `_FUR_MASK`: (length factor, density factor), present with masks only.
pub const ATTRIBUTE_FUR_MASK: MeshVertexAttribute =
    MeshVertexAttribute::new("_FUR_MASK", 0x6675_7262_616b_0003, VertexFormat::Float32x2);

/// glTF name, Bevy attribute, and the location `fur.wgsl`'s `FurVertex` reads it at.
/// Quantised files (`--quantize`) store `_FUR_DIRECTION` as normalised bytes; Bevy's loader
/// converts accessors to the attribute's format.
pub const CUSTOM_ATTRIBUTES: [(&str, MeshVertexAttribute, u32); 3] = [
    ("_LAYER", ATTRIBUTE_FUR_LAYER, 10),
    ("_FUR_DIRECTION", ATTRIBUTE_FUR_DIRECTION, 11),
    ("_FUR_MASK", ATTRIBUTE_FUR_MASK, 12),
];
