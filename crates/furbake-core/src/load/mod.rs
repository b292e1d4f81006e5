//! Loaders: GLB/glTF and OBJ into one [`Mesh`], chosen by file extension.

pub(crate) mod gltf;
mod obj;
pub mod uri;

use std::path::Path;

use crate::{error::Error, error::Result, mesh::Mesh};

#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Load only the mesh with this name.
    pub mesh_name: Option<String>,
    /// Let external buffer and image URIs point outside the input's folder.
    pub allow_outside: bool,
}

/// A loaded mesh and the warnings met on the way (skipped primitives, dropped data).
#[derive(Debug, Clone)]
pub struct Loaded {
    pub mesh: Mesh,
    pub warnings: Vec<String>,
}

pub fn load(path: &Path, options: &LoadOptions) -> Result<Loaded> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("glb") | Some("gltf") => gltf::load(path, options),
        Some("obj") => obj::load(path, options),
        _ => Err(Error::UnknownFormat { path: path.into() }),
    }
}
