//! A whole bake (format version 2): the carried input document and one baked fur primitive per
//! surface that grows fur, with the noise texture and the file's record. The writer
//! (`write/`) appends the fur to the document.

use std::path::PathBuf;

use super::BakedAsset;
use crate::format::FurExtras;
use crate::load::carry::Carried;
use crate::noise::NoiseTexture;

/// The fur of one surface: where it joins the document, and its data.
#[derive(Debug, Clone)]
pub struct SurfaceFur {
    /// The glTF mesh it joins, and the index of the skin primitive it grows on.
    pub mesh: usize,
    pub skin_primitive: usize,
    /// The skin's material (glTF index), whose colour the fur takes.
    pub material: Option<usize>,
    /// "mesh 'NAME' primitive K".
    pub label: String,
    pub asset: BakedAsset,
}

#[derive(Debug, Clone)]
pub struct BakedScene {
    pub carried: Carried,
    pub furs: Vec<SurfaceFur>,
    pub noise: NoiseTexture,
    /// The noise texture as the PNG the file embeds (encoded once).
    pub noise_png: Vec<u8>,
    /// The file's record: lengths in scene units, totals over the fur primitives.
    pub extras: FurExtras,
    /// Every file the bake read (the input, its external buffers and images): the writer never
    /// writes over one of them.
    pub inputs: Vec<PathBuf>,
}

impl BakedScene {
    /// Fur vertices in all.
    pub fn fur_vertex_count(&self) -> usize {
        self.furs.iter().map(|f| f.asset.layout.vertex_count).sum()
    }
    /// Fur triangles in all.
    pub fn fur_triangle_count(&self) -> usize {
        self.furs.iter().map(|f| f.asset.triangle_count()).sum()
    }
    /// Base (one-shell) vertices in all.
    pub fn base_vertex_count(&self) -> usize {
        self.furs.iter().map(|f| f.asset.layout.base_vertices).sum()
    }
    /// About how large the output is: the carried bytes, the fur, the noise and the JSON.
    pub fn estimated_output_bytes(&self) -> u64 {
        let carried: usize = self.carried.buffers.iter().map(Vec::len).sum::<usize>()
            + self
                .carried
                .images
                .iter()
                .flatten()
                .map(|i| i.bytes.len())
                .sum::<usize>();
        (carried + self.fur_bytes() + self.noise_png.len()) as u64 + 64 * 1024
    }
    /// Bytes the fur adds, in all.
    pub fn fur_bytes(&self) -> usize {
        self.furs.iter().map(|f| f.asset.layout.total).sum()
    }
}
