//! Everything about a frame that is not the mesh: camera, light, parameters, blend and fin
//! modes, and the per-frame motion inputs.

use furbake_technique::constants::{alpha_mode, fin_mode};
use glam::Vec3;

use crate::camera::{Light, OrbitCamera};
use crate::mesh::ViewMesh;
use crate::params::FurParams;
use crate::reference::SkyGradient;

/// How the fur's alpha reaches the framebuffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BlendMode {
    /// See [`BlendMode::CHOICES`].
    #[default]
    Blend,
    AlphaTest,
    A2c,
}

impl BlendMode {
    /// Every mode with its command-line name and what it does.
    pub const CHOICES: [(BlendMode, &'static str, &'static str); 3] = [
        (
            BlendMode::Blend,
            "blend",
            "The technique's way: SrcAlpha / OneMinusSrcAlpha, depth write on, inner shells first",
        ),
        (
            BlendMode::AlphaTest,
            "alpha-test",
            "Opaque fragments where alpha >= the cutoff, discarded elsewhere (no sorting needed)",
        ),
        (
            BlendMode::A2c,
            "a2c",
            "Alpha to coverage with 4x MSAA: order-independent, anti-aliased",
        ),
    ];

    pub fn sample_count(self) -> u32 {
        match self {
            BlendMode::A2c => 4,
            _ => 1,
        }
    }

    /// The shader's `alpha_mode` code (furbake_technique::constants).
    pub fn shader_code(self) -> u32 {
        match self {
            BlendMode::Blend => alpha_mode::BLEND,
            BlendMode::AlphaTest => alpha_mode::TEST,
            BlendMode::A2c => alpha_mode::TO_COVERAGE,
        }
    }
}

/// Which fur elements the fur draw shows (the window's N key, `--fins`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FinMode {
    /// See [`FinMode::CHOICES`].
    #[default]
    On,
    Off,
    Only,
}

impl FinMode {
    /// Every mode with its command-line name and what it does.
    pub const CHOICES: [(FinMode, &'static str, &'static str); 3] = [
        (
            FinMode::On,
            "on",
            "Shells and fins (fins weighted towards silhouettes)",
        ),
        (FinMode::Off, "off", "Shells only"),
        (
            FinMode::Only,
            "only",
            "Fins only, in flat magenta (a debug view; the skin is still drawn and occludes)",
        ),
    ];

    /// The shader's `fin_mode` code (furbake_technique::constants).
    pub fn shader_code(self) -> u32 {
        match self {
            FinMode::Off => fin_mode::OFF,
            FinMode::On => fin_mode::ON,
            FinMode::Only => fin_mode::ONLY,
        }
    }
}

/// Everything about a frame that is not the mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewSettings {
    pub camera: OrbitCamera,
    pub light: Light,
    pub params: FurParams,
    pub sky: SkyGradient,
    pub exposure: f32,
    /// Bend strands about their roots, keeping their length (true), or add the technique's
    /// offset to the shell vertices and let strands stretch (false, the technique's way).
    /// Both bound the offset so tips stay outside the skin.
    pub length_preserving: bool,
    /// Cutoff of [`BlendMode::AlphaTest`]: the alpha the baker's stock-viewer mask is fitted
    /// to (FORMAT.md, `n*(l)` at 0.25).
    pub alpha_cutoff: f32,
    pub clear_colour: [f64; 3],
    /// `Some(k)`: always draw level `k` (`--lod`); `None`: choose by on-screen size.
    pub lod: Option<u32>,
    pub fins: FinMode,
    /// The fin weight's exponent `k` in `pow(1 - |dot(V, N)|, k)`: larger keeps fins
    /// closer to the silhouette.
    pub fin_power: f32,
}

impl ViewSettings {
    pub fn for_mesh(mesh: &ViewMesh) -> Self {
        let (lo, hi) = mesh.bounds();
        ViewSettings {
            camera: OrbitCamera::framing((lo + hi) * 0.5, (hi - lo).length() * 0.5),
            light: Light::default(),
            params: FurParams::from(&mesh.extras.shader_defaults),
            sky: SkyGradient::default(),
            exposure: 1.0,
            length_preserving: false,
            alpha_cutoff: 0.25,
            clear_colour: furbake_technique::scene::CLEAR_COLOUR.map(f64::from),
            lod: None,
            fins: FinMode::On,
            fin_power: furbake_technique::constants::DEFAULT_FIN_POWER,
        }
    }
}

/// The per-frame motion inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameMotion {
    pub time: f32,
    /// Object translation (world).
    pub object_position: Vec3,
    /// Spring-filtered object velocity the shader turns into the movement offset.
    pub fur_velocity: Vec3,
}
