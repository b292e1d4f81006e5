//! The technique's constants: written once here, put in front of every WGSL source as `const`s
//! ([`crate::wgsl::prelude`]) and generated into the JS and Python ports ([`crate::ports`]).
//! The mode codes are the values of the shader's per-frame uniform fields of the same name.

/// The displaced point keeps at least this fraction of its height above the root's tangent
/// plane, so a large offset bends a strand flat but never pushes it through the skin.
pub const MIN_HEIGHT_FRACTION: f32 = 0.1;
/// A shell vertex's displacement is capped at this multiple of its height above the root.
pub const BEND_CAP: f32 = 2.0;
/// Soft edge of a `strands` cross-section, in strand radii (anti-aliases the round strands).
pub const STRAND_EDGE: f32 = 0.15;

/// The most sub-slabs a shell integrates its slab in ([`crate::formulas::slab_samples`]).
pub const MAX_SLAB_SAMPLES: u32 = 32;
/// The least cosine of the view to the surface that [`crate::reference::slab_drift`] follows
/// the view ray at (75.5°): nearer grazing, the ray's drift across a slab is taken as at this
/// angle, so the column's samples stay near the fragment.
pub const MIN_DRIFT_COS: f32 = 0.25;

use crate::NoiseKind;

/// The shader's `noise_kind` code of a kind: its position in [`NoiseKind::ALL`]. The WGSL
/// names it `NOISE_<NAME>` (`NOISE_CLASSIC`, `NOISE_STRANDS`), so a new kind needs no code
/// here.
pub fn noise_kind_code(kind: NoiseKind) -> u32 {
    NoiseKind::ALL
        .iter()
        .position(|&k| k == kind)
        .expect("ALL lists every kind") as u32
}

/// `alpha_mode`: how the fur's alpha reaches the framebuffer.
pub mod alpha_mode {
    /// Alpha blending, inner shells first.
    pub const BLEND: u32 = 0;
    /// Opaque where alpha >= the cutoff, discarded elsewhere.
    pub const TEST: u32 = 1;
    /// Alpha to coverage (MSAA).
    pub const TO_COVERAGE: u32 = 2;
}

/// `fin_mode`: which fur elements the fur draw shows.
pub mod fin_mode {
    /// Shells only.
    pub const OFF: u32 = 0;
    /// Shells and fins.
    pub const ON: u32 = 1;
    /// Fins only (a debug view).
    pub const ONLY: u32 = 2;
}

/// Every `f32` constant under its WGSL name.
pub const F32_CONSTS: [(&str, f32); 4] = [
    ("MIN_HEIGHT_FRACTION", MIN_HEIGHT_FRACTION),
    ("BEND_CAP", BEND_CAP),
    ("STRAND_EDGE", STRAND_EDGE),
    ("MIN_DRIFT_COS", MIN_DRIFT_COS),
];

/// Every `u32` mode code under its WGSL name (the noise kinds' come from
/// [`noise_kind_code`]).
pub const U32_CONSTS: [(&str, u32); 7] = [
    ("MAX_SLAB_SAMPLES", MAX_SLAB_SAMPLES),
    ("ALPHA_BLEND", alpha_mode::BLEND),
    ("ALPHA_TEST", alpha_mode::TEST),
    ("ALPHA_TO_COVERAGE", alpha_mode::TO_COVERAGE),
    ("FINS_OFF", fin_mode::OFF),
    ("FINS_ON", fin_mode::ON),
    ("FINS_ONLY", fin_mode::ONLY),
];

/// Every `u32` constant of the WGSL prelude: `NOISE_<NAME>` per noise kind, then
/// [`U32_CONSTS`].
pub fn u32_consts() -> Vec<(String, u32)> {
    let noise = NoiseKind::ALL.iter().map(|&k| {
        (
            format!("NOISE_{}", k.name().to_uppercase()),
            noise_kind_code(k),
        )
    });
    noise
        .chain(U32_CONSTS.iter().map(|&(n, v)| (n.to_string(), v)))
        .collect()
}

/// The viewer's default fin weight exponent (`--fin-power`).
pub const DEFAULT_FIN_POWER: f32 = 4.0;

/// The coverage below which a fur fragment casts no shadow, in the ports that draw shadow maps
/// (Bevy, three.js): a shadow map stores no partial coverage, so a fragment either casts or
/// not, and the sparse tips (coverage under a quarter) do not.
pub const SHADOW_COVERAGE_CUTOFF: f32 = 0.25;

/// The largest on-screen distance between neighbouring shells (pixels, the fur seen
/// side-on) automatic LOD selection accepts: 1/16 px. A switch must not be seen: `furbake
/// study` measures the FLIP between two adjacent levels at the distance where the viewer
/// switches (`crates/furbake-study/src/lod_switch.rs`, docs/study.md "LOD switches"), and at a
/// 1-px spacing (the `--shells auto` gap) it was 0.06–0.10; at 1/16 px every switch of the
/// demo sphere's 32 / 16 / 8 / 4 levels stays under 0.05. So a level with `s` shells is
/// drawn once its fur spans under `s / 16` px: 16 shells under 1 px, 4 under 0.25 px.
pub const MAX_SHELL_SPACING_PX: f32 = 1.0 / 16.0;

/// The window's LOD selection holds the current level until the wanted one is this much
/// (relative) past a threshold, so a level does not flicker at the boundary.
pub const LOD_HYSTERESIS: f32 = 0.1;
