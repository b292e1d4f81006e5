//! [`read_baked`]: which reader a baked file needs, by its `format_version`.

use std::path::Path;

use super::read::{mesh_extras, read_v1, BakedFile};
use crate::error::{Error, Result};
use crate::format::FORMAT_VERSION;

/// Read a baked file of format version 1 or 2 into one merged view.
pub fn read_baked(path: &Path) -> Result<BakedFile> {
    let (gltf, buffers) = crate::load::read_document(path)?;
    let file_bytes = std::fs::metadata(path)
        .map_err(|source| Error::Io {
            path: path.into(),
            source,
        })?
        .len();
    let bad = |message: String| Error::Gltf {
        path: path.into(),
        message,
    };
    let mut furry = None;
    for mesh in gltf.meshes() {
        if let Some(extras) = mesh_extras(&mesh).map_err(bad)? {
            furry = Some((mesh, extras));
            break;
        }
    }
    let (mesh, extras) =
        furry.ok_or_else(|| bad("not a furbake file: no mesh has extras.furbake".into()))?;
    match extras.format_version {
        1 => read_v1(path, &gltf, &buffers, mesh, extras, file_bytes),
        FORMAT_VERSION => super::read_v2::read(path, &gltf, &buffers, file_bytes),
        v => Err(bad(format!(
            "furbake format version {v} (this build reads 1 and {FORMAT_VERSION})"
        ))),
    }
}
