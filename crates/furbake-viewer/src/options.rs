//! What `furbake view` is asked to do, as a plain struct: the binary's command line
//! (src/view_cmd.rs) converts into it, and tests and tools build it with
//! [`ViewOptions::new`] and set what they need.

use std::path::PathBuf;

use glam::Vec3;

use crate::error::{Result, ViewerError};
use crate::mesh::ViewMesh;
use crate::motion::{MotionMode, MotionState};
use crate::render::{BlendMode, FinMode, ViewSettings};
use crate::skeleton::SkinMotion;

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
    /// A uniform sky of this linear radiance instead of the default gradient.
    pub sky: Option<Vec3>,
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
    pub const DEFAULT_FIN_POWER: f32 = furbake_technique::constants::DEFAULT_FIN_POWER;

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
            sky: None,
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

    /// Settings for a mesh from the options: file defaults, then `--set`, camera, light.
    pub fn settings(&self, mesh: &ViewMesh) -> Result<ViewSettings> {
        let mut s = ViewSettings::for_mesh(mesh);
        for a in &self.set {
            s.params.apply_assignment(a)?;
        }
        if let Some((az, el, dist)) = self.camera {
            s.camera.azimuth_deg = az;
            s.camera.elevation_deg = el;
            if let Some(d) = dist {
                s.camera.distance = d;
            }
        }
        if let Some((az, el)) = self.light {
            s.light.azimuth_deg = az;
            s.light.elevation_deg = el;
        }
        s.length_preserving = self.preserve_length;
        s.exposure = self.exposure;
        if let Some(c) = self.sky {
            if !(c.is_finite() && c.min_element() >= 0.0) {
                return Err(ViewerError::BadValue {
                    name: "sky".into(),
                    message: format!("{c} must be three numbers >= 0"),
                });
            }
            s.sky = crate::reference::SkyGradient::uniform(c);
        }
        s.lod = self.lod;
        s.fins = self.fins;
        if !(self.fin_power.is_finite() && self.fin_power > 0.0) {
            return Err(ViewerError::BadValue {
                name: "fin-power".into(),
                message: format!("{} must be a positive number", self.fin_power),
            });
        }
        s.fin_power = self.fin_power;
        if let Some(k) = self.lod {
            if !mesh.lods.iter().any(|l| l.level == k) {
                return Err(ViewerError::BadValue {
                    name: "lod".into(),
                    message: format!(
                        "{}: no level {k}; the file has levels {}",
                        self.file.display(),
                        mesh.lods
                            .iter()
                            .map(|l| l.level.to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
        }
        Ok(s)
    }

    /// The skinned motion `--animation` asks for: None for an unskinned file (where
    /// `--animation NAME` is an error naming the file), the rest pose for `--animation none`,
    /// otherwise the named (or the first) animation.
    pub fn skin_motion(&self, mesh: &ViewMesh) -> Result<Option<SkinMotion>> {
        let wanted = self.animation.as_deref();
        let Some(skeleton) = mesh.skeleton.clone() else {
            return match wanted {
                None | Some("none") => Ok(None),
                Some(name) => Err(ViewerError::File {
                    path: self.file.clone(),
                    message: format!("no animation `{name}`: the file is not skinned"),
                }),
            };
        };
        let animation = match wanted {
            Some("none") => None,
            Some(name) => Some(
                skeleton
                    .find_animation(name)
                    .map_err(|e| ViewerError::File {
                        path: self.file.clone(),
                        message: e.to_string(),
                    })?,
            ),
            None => skeleton.animations().into_iter().next(),
        };
        Ok(Some(SkinMotion::with_lag_unit(
            skeleton,
            animation,
            mesh.bounding_radius(),
        )))
    }

    /// Motion scale: paths are sized to the model's bounding radius.
    pub fn motion_state(&self, mesh: &ViewMesh) -> MotionState {
        MotionState::new(self.motion, mesh.bounding_radius(), self.velocity)
    }
}
