//! furbake's runtime technique: everything about how baked fur looks and moves, with no GPU
//! dependency. The WGSL library every WGSL renderer runs ([`wgsl`]), the constants it shares
//! with Rust ([`constants`]), the CPU reference of every shader function ([`reference`]), the
//! parameter table ([`params`]), the spring-damper that lags the fur ([`spring`]), the scene
//! defaults the pictures are made in ([`scene`]), and the generated constants of the JS and
//! Python ports ([`ports`]).
//!
//! The lowest furbake crate: `furbake-core` (which re-exports [`NoiseKind`] and
//! [`ShaderDefaults`] in its FORMAT.md mirror), `furbake-viewer` and the Bevy plugin depend on
//! it; it depends on no other furbake crate.

pub mod constants;
pub mod gpu;
pub mod lod;
pub mod noise;
pub mod params;
pub mod ports;
pub mod reference;
pub mod scene;
pub mod spring;
pub mod wgsl;

/// The glam the technique speaks, for callers on another glam version (Bevy) to convert to.
pub use glam;
pub use noise::NoiseKind;
pub use params::ShaderDefaults;
