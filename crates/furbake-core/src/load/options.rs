//! What a load is allowed ([`LoadOptions`]), what it returns ([`Loaded`]), and the guarded
//! read of a whole file every loader starts with.

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::{error::Error, error::Result, mesh::Mesh, params::DEFAULT_MAX_OUTPUT_BYTES};

#[derive(Debug, Clone)]
pub struct LoadOptions {
    /// Load only the mesh with this name.
    pub mesh_name: Option<String>,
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
            allow_outside: false,
            max_bytes: DEFAULT_MAX_OUTPUT_BYTES,
        }
    }
}

/// A loaded mesh and the warnings met on the way (skipped primitives, dropped data).
#[derive(Debug, Clone)]
pub struct Loaded {
    pub mesh: Mesh,
    pub warnings: Vec<String>,
    /// Every file the load read besides the input itself (external buffers), so a caller can
    /// refuse to write over any of them.
    pub external_files: Vec<PathBuf>,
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
