//! Preparation of the base mesh before extrusion, in order: [`validate`] the input (after
//! dropping triangles that repeat a vertex),
//! generate [`uv`]s when asked, compute missing [`normals`], [`optimize`] with meshopt, and
//! [`weld`] positions to get one fur direction per shared position.

pub(crate) mod fur_uv;
pub(crate) mod in_order;
pub(crate) mod normals;
pub(crate) mod optimize;
pub(crate) mod tangents;
pub(crate) mod uv;
pub(crate) mod validate;
pub(crate) mod weld;

pub use fur_uv::{spread_of, Spread, SpreadPart};

use glam::Vec3;

use crate::{error::Result, mesh::Mesh, params::UvMode};

/// The base mesh, ready to be replicated into shells.
#[derive(Debug, Clone)]
pub struct PreparedMesh {
    pub mesh: Mesh,
    /// Unit extrusion direction per vertex, equal for vertices that share a position.
    pub directions: Vec<Vec3>,
    /// The welded position of every vertex ([`weld::position_groups`], computed once here for
    /// every stage after: fur directions, masks, concave shortening, fins).
    pub groups: Vec<u32>,
    /// How many welded positions there are (`groups` holds `0..group_count`).
    pub group_count: usize,
}

/// Run every preparation stage. `source` names the input in error messages. With `fur_tile`
/// (the size in mesh units of one repeat of the noise texture: strand width × noise frequency,
/// as a function of the bounding-box diagonal) the fur gets UVs of its own ([`fur_uv`]), so
/// strands have one width everywhere and a mesh without UVs needs none; with `None` the fur
/// uses the mesh's UVs (format version 1's layout).
pub fn prepare(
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
    // The welded positions before the fur UVs split vertices, for the normals and the fur UVs
    // (computed once, when either needs them).
    let mut welded: Option<weld::Weld> = None;
    let needs_weld = mesh.normals.is_none()
        || fur_tile.is_some()
        || mesh
            .normals
            .as_ref()
            .is_some_and(|n| n.iter().any(|v| v.try_normalize().is_none()));
    if needs_weld {
        welded = Some(weld::weld(&mesh.positions, mesh.diagonal()));
    }
    if mesh.normals.is_none() {
        let w = welded.as_ref().expect("welded when a stage needs it");
        mesh.normals = Some(normals::angle_weighted_welded(&mesh, &w.groups, w.count));
    } else if mesh
        .normals
        .as_ref()
        .is_some_and(|n| n.iter().any(|v| v.try_normalize().is_none()))
    {
        // NORMAL must be unit length: zero or non-finite authored normals take the computed
        // angle-weighted normal; the others stay as authored.
        let w = welded.as_ref().expect("welded when a stage needs it");
        let computed = normals::angle_weighted_welded(&mesh, &w.groups, w.count);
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
    // For every vertex from here on, the welded vertex it copies (None: itself).
    let mut origin: Option<Vec<u32>> = None;
    if let Some(tile) = fur_tile {
        // After the normals (a split vertex keeps its smooth normal), before meshopt.
        let tile = tile(mesh.diagonal());
        let w = welded.as_ref().expect("welded when a stage needs it");
        origin = Some(fur_uv::apply_welded(&mut mesh, tile, &w.groups).origin);
    }
    let kept = optimize::optimize(&mut mesh);
    let origin: Vec<u32> = match origin {
        Some(o) => kept.iter().map(|&k| o[k as usize]).collect(),
        None => kept,
    };
    // The final weld: carried over from the first when that one's order never mattered (the
    // same groups, found without a second search), searched again otherwise.
    let (groups, group_count) = match &welded {
        Some(w) => w.carried(&mesh.positions, &origin, mesh.diagonal()),
        None => weld::position_groups(&mesh.positions, mesh.diagonal()),
    };
    let directions = weld::fur_directions(&mesh, &groups, group_count);
    Ok(PreparedMesh {
        mesh,
        directions,
        groups,
        group_count,
    })
}
