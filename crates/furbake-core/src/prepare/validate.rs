//! Input checks that every loader's output must pass before anything is derived from it.

use crate::{error::Error, error::Result, format::Attribute, mesh::Mesh};

pub fn validate(mesh: &Mesh, source: &str) -> Result<()> {
    let v = mesh.positions.len();
    let fail = |message: String| Err(Error::input(source, message));
    if v == 0 || mesh.indices.is_empty() {
        return fail(format!("mesh '{}' has no triangles", mesh.name));
    }
    if mesh.indices.len() % 3 != 0 {
        return fail(format!(
            "mesh '{}': index count {} is not a multiple of 3",
            mesh.name,
            mesh.indices.len()
        ));
    }
    if let Some((i, &idx)) = mesh
        .indices
        .iter()
        .enumerate()
        .find(|(_, &idx)| idx as usize >= v)
    {
        return fail(format!(
            "mesh '{}': index {idx} at position {i} is out of range ({v} vertices)",
            mesh.name
        ));
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return fail(format!(
            "mesh '{}': vertex {i} has a non-finite position {:?}",
            mesh.name, mesh.positions[i]
        ));
    }
    let (lo, hi) = mesh.bounds();
    if !mesh.diagonal().is_finite() {
        return fail(format!(
            "mesh '{}': the positions span {lo} ..= {hi}, wider than 32-bit floats measure",
            mesh.name
        ));
    }
    let has_area = mesh.indices.chunks_exact(3).any(|t| {
        let p = [0, 1, 2].map(|i| mesh.positions[t[i] as usize]);
        (p[1] - p[0]).cross(p[2] - p[0]).length_squared() > 0.0
    });
    if !has_area {
        return fail(format!(
            "mesh '{}': every triangle has zero area; there is no surface to grow fur on",
            mesh.name
        ));
    }
    let lengths = [
        (
            Attribute::Normal.name(),
            mesh.normals.as_ref().map(Vec::len),
        ),
        (Attribute::Texcoord0.name(), mesh.uvs.as_ref().map(Vec::len)),
        // An input's tangents (the comb's flow maps read them); not a fur attribute.
        ("TANGENT", mesh.tangents.as_ref().map(Vec::len)),
        (
            Attribute::Joints0.name(),
            mesh.joints.as_ref().map(Vec::len),
        ),
        (
            Attribute::Weights0.name(),
            mesh.weights.as_ref().map(Vec::len),
        ),
        (Attribute::Color0.name(), mesh.colors.as_ref().map(Vec::len)),
        (
            "the base colour texture's UVs",
            mesh.colour_uvs.as_ref().map(Vec::len),
        ),
    ];
    for (name, len) in lengths {
        if let Some(len) = len.filter(|&len| len != v) {
            return fail(format!(
                "mesh '{}': {name} has {len} entries for {v} vertices",
                mesh.name
            ));
        }
    }
    if let Some(normals) = &mesh.normals {
        if let Some(i) = normals.iter().position(|n| !n.is_finite()) {
            return fail(format!(
                "mesh '{}': vertex {i} has a non-finite normal",
                mesh.name
            ));
        }
    }
    if let Some(uvs) = &mesh.uvs {
        if let Some(i) = uvs.iter().position(|uv| !uv.is_finite()) {
            return fail(format!(
                "mesh '{}': vertex {i} has a non-finite UV",
                mesh.name
            ));
        }
    }
    Ok(())
}

/// Remove triangles that repeat a vertex: they have no area and no normal. Zero-area triangles
/// with distinct vertices stay (they weigh nothing in the normals).
pub fn drop_degenerate_triangles(mesh: &mut Mesh) {
    let mut kept = Vec::with_capacity(mesh.indices.len());
    for t in mesh.indices.chunks_exact(3) {
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            kept.extend_from_slice(t);
        }
    }
    mesh.indices = kept;
}
