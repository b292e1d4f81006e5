//! furbake's bake core: mesh in, fur GLB out. No GPU dependency, no command line.
//!
//! [`pipeline::run`] is the bake, stage by stage: [`load`] (GLB/glTF/OBJ into a
//! [`mesh::Mesh`]) → [`prepare`] (normals, UVs, welded fur directions, meshopt) → [`noise`] (the
//! fur noise texture) → [`bake`] (the merged shell buffer, then `--quantize`); [`write::write`]
//! writes the result (glTF/GLB, atomically). [`inspect`] reads a baked file back and checks it
//! against FORMAT.md, whose names, records and limits live in [`format`]. [`params`] holds what
//! a bake is asked to do; [`technique`] is the CPU reference of the technique's formulas
//! (`furbake_technique::reference`, the runtime technique's crate, below this one).

pub mod bake;
pub mod budget;
pub mod byte_size;
pub(crate) mod colour_image;
pub mod demo;
pub mod error;
pub mod format;
pub mod inspect;
pub mod load;
pub mod mesh;
pub mod noise;
pub mod params;
pub mod pipeline;
pub mod prepare;
pub mod rig;
pub(crate) mod segments;
pub mod write;

/// The technique's CPU reference, from its own crate (the bake uses its alpha fit, slab
/// opacity and stock-viewer thresholds).
pub use furbake_technique::reference as technique;

pub use bake::BakedAsset;
pub use error::{Error, Result};
pub use format::{FurExtras, NoiseKind, ShaderDefaults, FORMAT_VERSION};
pub use params::{BakeParams, Length, Shells};
pub use pipeline::{bake, Baked, Input};
