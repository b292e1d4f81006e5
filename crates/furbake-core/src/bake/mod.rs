//! The merged shell buffer: N + 1 copies of the prepared base mesh (FORMAT.md).
use crate::{mesh::Mesh, params::BakeParams, Result};

#[derive(Debug, Clone)]
pub struct BakedAsset;

pub fn bake(_mesh: &Mesh, _params: &BakeParams) -> Result<BakedAsset> {
    unimplemented!("in progress")
}
