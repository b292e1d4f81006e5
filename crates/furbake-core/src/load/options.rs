//! What a load is allowed ([`LoadOptions`]), what it returns ([`Loaded`]), and the guarded
//! read of a whole file every loader starts with.

use std::io::Read;
use std::path::{Path, PathBuf};

pub use crate::params::Selection;
use crate::{error::Error, error::Result, mesh::Mesh, params::DEFAULT_MAX_OUTPUT_BYTES};

#[derive(Debug, Clone)]
pub struct LoadOptions {
    /// OBJ: load only the object with this name.
    pub mesh_name: Option<String>,
    /// glTF: which primitives grow fur.
    pub selection: Selection,
    /// Let external buffer and image URIs point outside the input's folder.
    pub allow_outside: bool,
    /// Refuse an input whose file, or whose loaded mesh, would take more than this many bytes.
    /// The bake's output is larger than its loaded base mesh (every vertex is stored once per
    /// shell, plus the skin), so the output limit (`--max-output`) is the natural bound.
    pub max_bytes: u64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            mesh_name: None,
            selection: Selection::default(),
            allow_outside: false,
            max_bytes: DEFAULT_MAX_OUTPUT_BYTES,
        }
    }
}

/// A primitive of the input that grows fur (format version 2), read in its mesh's space.
#[derive(Debug, Clone)]
pub struct Surface {
    /// glTF mesh and primitive indices.
    pub mesh_index: usize,
    pub primitive_index: usize,
    /// The skin's material (glTF index).
    pub material: Option<usize>,
    /// The world transform of the first node that shows the mesh, or, when skinned, where the
    /// skin puts it at rest ([`crate::rig::Rig::rest_transform`]): scene-unit lengths become
    /// this mesh's units through its scale.
    pub transform: glam::Mat4,
    /// "mesh 'NAME' primitive K", for messages.
    pub label: String,
    pub mesh: Mesh,
}

impl Surface {
    /// The transform's uniform scale (the cube root of its volume change).
    pub fn scale(&self) -> f32 {
        let s = glam::Mat3::from_mat4(self.transform)
            .determinant()
            .abs()
            .cbrt();
        if s.is_finite() && s > 0.0 {
            s
        } else {
            1.0
        }
    }
}

/// A load: the mesh (OBJ) or the carried document and its furry primitives (glTF), and the
/// warnings met on the way (skipped primitives, dropped data).
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The whole input as one mesh (OBJ), or the first surface's mesh (glTF).
    pub mesh: Mesh,
    /// glTF: the input document, carried whole (`super::carry`).
    pub carried: Option<Carried>,
    /// glTF: the primitives that grow fur.
    pub surfaces: Vec<Surface>,
    pub warnings: Vec<String>,
    /// Every file the load read besides the input itself (external buffers), so a caller can
    /// refuse to write over any of them.
    pub external_files: Vec<PathBuf>,
}

/// The input document and its bytes.
#[derive(Debug, Clone)]
pub struct Carried {
    /// The input's glTF JSON.
    pub json: serde_json::Value,
    /// Every buffer's bytes, in buffer order (the GLB BIN chunk is buffer 0).
    pub buffers: Vec<Vec<u8>>,
    /// Per image (in image order): its bytes when it is a file or a data URI; `None` when it
    /// is a buffer view (its bytes are in `buffers`).
    pub images: Vec<Option<CarriedImage>>,
}

/// An image that lives outside the buffers, carried byte for byte.
#[derive(Debug, Clone)]
pub struct CarriedImage {
    pub bytes: Vec<u8>,
    /// The declared `mimeType`, or the one its bytes show (`image/png`, `image/jpeg`, …).
    pub mime_type: String,
    /// The file's name (for a `.gltf` output's copy); empty for a data URI.
    pub file_name: String,
}

/// MiB, rounded up, for messages.
pub(crate) fn mib(bytes: u64) -> u64 {
    bytes.div_ceil(1 << 20)
}

/// A size for messages: bytes below 1 MiB, MiB above.
pub(crate) fn size(bytes: u64) -> String {
    if bytes < 1 << 20 {
        format!("{bytes} bytes")
    } else {
        format!("{} MiB ({bytes} bytes)", mib(bytes))
    }
}

/// Read a whole file that must be a regular file of at most `max_bytes` bytes. `what` says
/// what the file is in messages ("the input", "buffer 0").
pub(crate) fn read_regular_file(path: &Path, max_bytes: u64, what: &str) -> Result<Vec<u8>> {
    let io = |source: std::io::Error| Error::Io {
        path: path.into(),
        source,
    };
    // stat, not open: opening a FIFO blocks until someone writes to it.
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(Error::input(
            path,
            format!("{what} is not a regular file (a folder, FIFO or device is never read)"),
        ));
    }
    if meta.len() > max_bytes {
        return Err(Error::input(
            path,
            format!(
                "{what} is {}, over the limit of {} MiB (--max-output)",
                size(meta.len()),
                max_bytes >> 20
            ),
        ));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // The file may grow between stat and read: never read past the limit.
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(Error::input(
            path,
            format!(
                "{what} grew past the limit of {} MiB while it was read",
                max_bytes >> 20
            ),
        ));
    }
    Ok(bytes)
}

/// The first `len` bytes of a regular file (fewer if it is shorter).
pub fn read_external(path: &Path, len: u64) -> std::result::Result<Vec<u8>, String> {
    use std::io::Read;
    let meta =
        std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if !meta.is_file() {
        return Err(format!(
            "{} is not a regular file (a folder, FIFO or device is never read)",
            path.display()
        ));
    }
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut data = Vec::with_capacity(len.min(meta.len()) as usize);
    file.take(len)
        .read_to_end(&mut data)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Ok(data)
}
