//! What `furbake view` is asked to do, as a plain struct: the binary's command line
//! (src/view_cmd.rs) converts into it, and tests and tools build it with
//! [`ViewOptions::new`] and set what they need.

use std::path::PathBuf;

use glam::Vec3;

use crate::motion::MotionMode;
use crate::render::{BlendMode, FinMode};

#[derive(Debug, Clone, PartialEq)]
pub struct ViewOptions {
    /// Baked file (.glb / .gltf), or `demo:sphere` / `demo:cube` / `demo:torus`.
    pub file: PathBuf,
    /// Render offscreen to this PNG and exit (no window).
    pub screenshot: Option<PathBuf>,
    /// Image or window size in pixels.
    pub size: (u32, u32),
    /// Time in seconds at which to take the screenshot (drives `motion`).
    pub time: f32,
    /// Camera azimuth, elevation (degrees) and distance (mesh units; default frames the
    /// model).
    pub camera: Option<(f32, f32, Option<f32>)>,
    /// Light direction as azimuth, elevation in degrees.
    pub light: Option<(f32, f32)>,
    /// Shader parameter overrides, `NAME=VALUE` (vec3 as `NAME=x,y,z`).
    pub set: Vec<String>,
    pub motion: MotionMode,
    /// A fixed object velocity instead of `motion`'s.
    pub velocity: Option<Vec3>,
    pub blend: BlendMode,
    /// Bend strands about their roots (keeping their length) instead of stretching them.
    pub preserve_length: bool,
    /// Exposure multiplier before tone mapping.
    pub exposure: f32,
    /// With `screenshot`: write this many numbered PNGs around the model.
    pub turntable: Option<u32>,
    /// Animation of a skinned file, by name or index; `none` for the rest pose; `None` for
    /// the first.
    pub animation: Option<String>,
    /// Always draw this level of detail instead of choosing by on-screen size.
    pub lod: Option<u32>,
    pub fins: FinMode,
    /// Exponent k of the fin weight (1 - |V.N|)^k.
    pub fin_power: f32,
    /// Windowed mode: close after this many seconds (smoke tests).
    pub quit_after: Option<f32>,
}

impl ViewOptions {
    pub const DEFAULT_SIZE: (u32, u32) = (1024, 768);
    pub const DEFAULT_FIN_POWER: f32 = 4.0;

    /// `furbake view FILE` with every other option at its default.
    pub fn new(file: impl Into<PathBuf>) -> ViewOptions {
        ViewOptions {
            file: file.into(),
            screenshot: None,
            size: Self::DEFAULT_SIZE,
            time: 0.0,
            camera: None,
            light: None,
            set: Vec::new(),
            motion: MotionMode::None,
            velocity: None,
            blend: BlendMode::Blend,
            preserve_length: false,
            exposure: 1.0,
            turntable: None,
            animation: None,
            lod: None,
            fins: FinMode::On,
            fin_power: Self::DEFAULT_FIN_POWER,
            quit_after: None,
        }
    }

    /// `furbake view FILE --screenshot PNG --size WxH`.
    pub fn screenshot(
        file: impl Into<PathBuf>,
        png: impl Into<PathBuf>,
        size: (u32, u32),
    ) -> ViewOptions {
        ViewOptions {
            screenshot: Some(png.into()),
            size,
            ..ViewOptions::new(file)
        }
    }
}
