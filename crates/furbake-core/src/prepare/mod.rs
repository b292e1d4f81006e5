//! Preparation of the base mesh before extrusion, in order: [`validate`] the input (after
//! dropping triangles that repeat a vertex),
//! generate [`uv`]s when asked, compute missing [`normals`], [`optimize`] with meshopt, and
//! [`weld`] positions to get one fur direction per shared position.

pub mod fur_uv;
pub mod normals;
pub mod optimize;
pub mod uv;
pub mod validate;
pub mod weld;

use glam::Vec3;

use crate::{error::Result, mesh::Mesh, params::UvMode};

/// The base mesh, ready to be replicated into shells.
#[derive(Debug, Clone)]
pub struct PreparedMesh {
    pub mesh: Mesh,
    /// Unit extrusion direction per vertex, equal for vertices that share a position.
    pub directions: Vec<Vec3>,
}

/// Run every preparation stage. `source` names the input in error messages.
pub fn prepare(mut mesh: Mesh, uv: UvMode, source: &str) -> Result<PreparedMesh> {
    validate::drop_degenerate_triangles(&mut mesh);
    validate::validate(&mesh, source)?;
    uv::ensure_uvs(&mut mesh, uv, source)?;
    if mesh.normals.is_none() {
        mesh.normals = Some(normals::angle_weighted(&mesh));
    } else if mesh
        .normals
        .as_ref()
        .is_some_and(|n| n.iter().any(|v| v.try_normalize().is_none()))
    {
        // NORMAL must be unit length: zero or non-finite authored normals take the computed
        // angle-weighted normal; the others stay as authored.
        let computed = normals::angle_weighted(&mesh);
        for (v, c) in mesh
            .normals
            .as_mut()
            .expect("checked")
            .iter_mut()
            .zip(computed)
        {
            if v.try_normalize().is_none() {
                *v = c;
            }
        }
    }
    optimize::optimize(&mut mesh);
    let directions = weld::fur_directions(&mesh);
    Ok(PreparedMesh { mesh, directions })
}
