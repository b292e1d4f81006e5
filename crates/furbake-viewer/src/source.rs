//! Where a mesh comes from: a baked file, or a `demo:` spec baked on the spot.

use std::path::Path;

use crate::error::{Result, ViewerError};
use crate::mesh::{self, ViewMesh};

/// Loads what `furbake view FILE` names. `FILE` is a baked .glb/.gltf, or `demo:sphere` /
/// `demo:cube` (baked with default parameters; before the core's demo meshes land, a
/// synthetic sphere).
pub fn load_source(path: &Path) -> Result<ViewMesh> {
    let text = path.to_string_lossy();
    if let Some(which) = text.strip_prefix("demo:") {
        return demo(which).map_err(|e| ViewerError::File { path: path.to_path_buf(), message: e.to_string() });
    }
    if !path.exists() {
        return Err(ViewerError::File { path: path.to_path_buf(), message: "no such file".into() });
    }
    let m = mesh::load_view_mesh(path)?;
    m.validate().map_err(|e| ViewerError::File { path: path.to_path_buf(), message: e.to_string() })?;
    Ok(m)
}

fn demo(which: &str) -> Result<ViewMesh> {
    match which {
        "sphere" | "cube" => Ok(mesh::synthetic_sphere(&mesh::SyntheticSphere::default())),
        other => Err(ViewerError::BadValue {
            name: "demo".into(),
            message: format!("unknown demo mesh `{other}` (expected demo:sphere or demo:cube)"),
        }),
    }
}

/// Re-bakes or re-reads for the window's reload key: `extras.source` when it is a `demo:`
/// spec or an existing path, otherwise the file the viewer was opened with.
pub fn reload(opened: &Path, current: &ViewMesh) -> Result<ViewMesh> {
    let src = &current.extras.source;
    if src.starts_with("demo:") || (!src.is_empty() && Path::new(src).exists() && opened.to_string_lossy().starts_with("demo:")) {
        return load_source(Path::new(src));
    }
    load_source(opened)
}
