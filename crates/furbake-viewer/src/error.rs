//! The viewer's error type. Every failure the user can cause (a bad file, a bad `--set`, no GPU)
//! is an error value with a message naming what went wrong, never a panic.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    #[error(
        "no GPU adapter found (tried Vulkan/Metal/DX12/GL, then a software fallback such as \
         lavapipe): {0}"
    )]
    NoAdapter(String),
    #[error("could not open a GPU device: {0}")]
    Device(String),
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
    #[error("unknown shader parameter `{name}`; known parameters: {known}")]
    UnknownParam { name: String, known: String },
    #[error("bad value for `{name}`: {message}")]
    BadValue { name: String, message: String },
    #[error("bad mesh: {0}")]
    BadMesh(String),
    #[error("GPU error: {0}")]
    Gpu(String),
    #[error("could not write {path}: {message}")]
    Write { path: PathBuf, message: String },
    #[error("window: {0}")]
    Window(String),
}

pub type Result<T, E = ViewerError> = std::result::Result<T, E>;
