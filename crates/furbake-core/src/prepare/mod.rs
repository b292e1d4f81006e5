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

/// Run every preparation stage. `source` names the input in error messages. The fur uses the
/// mesh's UVs (format version 1's layout); see [`prepare_with`] for fur UVs of its own.
pub fn prepare(mesh: Mesh, uv: UvMode, source: &str) -> Result<PreparedMesh> {
    prepare_with(mesh, uv, None, source)
}

/// [`prepare`], and with `fur_tile` (the size in mesh units of one repeat of the noise texture:
/// strand width × noise frequency, or a function of the bounding-box diagonal giving it) the
/// fur's own UVs ([`fur_uv`]), so strands have one width everywhere and a mesh without UVs
/// needs none.
pub fn prepare_with(
    mut mesh: Mesh,
    uv: UvMode,
    fur_tile: Option<&dyn Fn(f32) -> f32>,
    source: &str,
) -> Result<PreparedMesh> {
    validate::drop_degenerate_triangles(&mut mesh);
    validate::validate(&mesh, source)?;
    if !(fur_tile.is_some() && uv == UvMode::Input && mesh.uvs.is_none()) {
        uv::ensure_uvs(&mut mesh, uv, source)?;
    }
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
    if let Some(tile) = fur_tile {
        // After the normals (a split vertex keeps its smooth normal), before meshopt.
        let tile = tile(mesh.diagonal());
        fur_uv::apply(&mut mesh, tile);
    }
    optimize::optimize(&mut mesh);
    let directions = weld::fur_directions(&mesh);
    Ok(PreparedMesh { mesh, directions })
}
