//! The wgpu render path, laid out like a wgpu example:
//!
//! - [`settings`]: what a frame shows (camera, light, parameters, blend and fin modes);
//! - [`vertex`]: the merged buffer's `#[repr(C)]` vertex and its attribute table;
//! - [`uniforms`]: the GPU structs the shader binds, with per-field layout tests;
//! - [`pipelines`]: the shader module (fur.wgsl, beside it), bind layout and pipelines;
//! - [`material`]: a part's material uploaded (uniform, base colour texture, bind group);
//! - [`gpu_mesh`]: a mesh uploaded (buffers, noise texture, bind group, materials);
//! - [`lod`]: which level of detail to draw (the technique's rule, `furbake_technique::lod`);
//! - [`encode`]: recording a frame's draws;
//! - [`targets`]: depth and MSAA targets.
//!
//! One vertex buffer (the merged shells); one draw call per part, each binding its material:
//! the skin parts opaque first, then each fur part's shells in one draw call. A mesh the scene
//! shows several times (several nodes, `EXT_mesh_gpu_instancing`) is GPU-instanced: each draw
//! covers all its placements (a culled skin part takes a second draw for its mirroring ones).

pub mod encode;
pub mod gpu_mesh;
/// The level-of-detail rule, the technique's (shared with the Bevy plugin).
pub use furbake_technique::lod;
pub mod material;
pub mod pipelines;
pub mod settings;
pub mod targets;
pub mod uniforms;
pub mod vertex;
#[cfg(test)]
pub(crate) mod wgsl_reflect;

pub use encode::{DrawKind, EncodedDraw, FrameStats, FurDraw};
pub use gpu_mesh::{GpuLod, GpuMesh, GpuPart};
pub use lod::projected_sphere_px;
pub use material::GpuMaterial;
pub use pipelines::Renderer;
pub use settings::{BlendMode, FinMode, FrameMotion, ViewSettings};
pub use targets::{AuxTargets, FrameTargets, DEPTH_FORMAT};
pub use uniforms::{FrameUniform, FurParamsGpu, InstanceGpu, JointGpu, MaterialGpu};
pub use vertex::FurVertex;
