//! furbake's bake core: mesh in, fur GLB out. No GPU dependency.
//!
//! The pipeline reads off the module tree, in order:
//! [`load`] (GLB/glTF/OBJ into a [`mesh::Mesh`]) → [`prepare`] (normals, UVs, welded fur
//! directions, meshopt) → [`noise`] (the fur noise texture) → [`bake`] (the merged shell
//! buffer) → [`write`] (glTF/GLB, atomically). [`inspect`] reads a baked file back and checks it
//! against FORMAT.md. [`technique`] is the CPU reference of the technique's formulas.

pub mod bake;
pub mod demo;
pub mod error;
pub mod inspect;
pub mod load;
pub mod mesh;
pub mod noise;
pub mod params;
pub mod prepare;
pub mod rig;
pub mod technique;
pub mod wgsl_prelude;
pub mod write;

pub use bake::{bake, BakedAsset};
pub use error::{Error, Result};
pub use params::{BakeParams, FurExtras, Length, ShaderDefaults, FORMAT_VERSION};
