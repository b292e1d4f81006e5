//! Loaders: GLB/glTF and OBJ into one [`Mesh`], chosen by file extension.
//!
//! Every loader treats its input as hostile: the input and every external buffer must be a
//! regular file (a FIFO or device would hang or never end), declared sizes are checked against
//! the real data before anything is allocated, the memory a load will take is estimated up front
//! and refused over [`LoadOptions::max_bytes`], and external URIs stay inside the input's folder
//! (see [`uri`]).

pub(crate) mod buffers;
pub(crate) mod carry;
pub(crate) mod document;
pub(crate) mod gltf;
mod obj;
pub(crate) mod options;
pub(crate) mod plain;
pub(crate) mod rig;
pub(crate) mod uri;

use std::path::Path;

use crate::error::{Error, Result};

pub use buffers::Buffers;
pub use carry::json_of;
pub use document::read_document;
use options::read_regular_file;
pub use options::{LoadOptions, Loaded, Selection, Surface};
pub use plain::decompress::{decompress, is_compressed, DecompressError};
/// For the `draco` fuzz target only: the loader calls it itself.
#[doc(hidden)]
pub use plain::draco::{decode as decode_draco, Wanted as DracoWanted};

pub fn load(path: &Path, options: &LoadOptions) -> Result<Loaded> {
    let kind = Kind::of(path)?;
    let bytes = read_regular_file(path, options.max_bytes, "the input")?;
    load_kind(kind, path, &bytes, options)
}

/// Load from bytes already in memory. `path` decides the format (by extension), names the input
/// in messages and anchors relative URIs (its folder). Used by the fuzz targets.
pub fn load_bytes(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<Loaded> {
    load_kind(Kind::of(path)?, path, bytes, options)
}

#[derive(Clone, Copy)]
enum Kind {
    Gltf,
    Obj,
}

impl Kind {
    fn of(path: &Path) -> Result<Kind> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("glb") | Some("gltf") => Ok(Kind::Gltf),
            Some("obj") => Ok(Kind::Obj),
            _ => Err(Error::UnknownFormat { path: path.into() }),
        }
    }
}

fn load_kind(kind: Kind, path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<Loaded> {
    match kind {
        Kind::Gltf => gltf::load_bytes(path, bytes, options),
        Kind::Obj => obj::load_bytes(path, bytes, options),
    }
}
