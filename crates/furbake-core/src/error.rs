//! One error type for the whole core. Every variant that concerns a file names it.

use std::path::{Path, PathBuf};

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a valid glTF/GLB file: {message}")]
    Gltf { path: PathBuf, message: String },
    #[error("{path}: not a valid OBJ file: {message}")]
    Obj { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Input { path: PathBuf, message: String },
    #[error("{path}: unsupported file type (expected .glb, .gltf or .obj)")]
    UnknownFormat { path: PathBuf },
    #[error("invalid parameter: {0}")]
    Param(String),
    #[error("{path}: cannot write: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("refusing to write {path}: {message}")]
    Refused { path: PathBuf, message: String },
}

impl Error {
    /// [`Error::Gltf`] about `path`, as a function of its message (for `map_err`).
    pub fn gltf_in(path: &Path) -> impl Fn(String) -> Error + Copy + '_ {
        move |message| Error::Gltf {
            path: path.into(),
            message,
        }
    }

    /// [`Error::Io`] reading `path` (for `map_err`).
    pub fn io_in(path: &Path) -> impl Fn(std::io::Error) -> Error + Copy + '_ {
        move |source| Error::Io {
            path: path.into(),
            source,
        }
    }

    pub fn input(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Input {
            path: path.into(),
            message: message.into(),
        }
    }
}
