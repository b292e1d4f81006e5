//! The sweeps where shells fail (docs/study.md "Stability").

use std::path::{Path, PathBuf};

pub fn run_all(_out: &Path, _size: u32, _log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<PathBuf>> {
    Ok(Vec::new())
}
