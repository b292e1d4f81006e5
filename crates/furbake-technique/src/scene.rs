//! The scene the technique's pictures are made in: the viewer's orbit camera framing, its sun
//! and its tone curve's defaults. The viewer, the Bevy preview and the three.js port's
//! generated module read them from here, so the ports' pictures can be compared with the
//! viewer's.

use glam::Vec3;

/// Unit direction for azimuth / elevation in degrees (azimuth 0 looks from +Z, 90 from +X;
/// elevation 90 from straight above): how the camera and the sun are placed.
pub fn direction_from_angles(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
    let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos())
}

/// The framing camera's azimuth (degrees).
pub const CAMERA_AZIMUTH_DEG: f32 = 30.0;
/// The framing camera's elevation (degrees).
pub const CAMERA_ELEVATION_DEG: f32 = 15.0;
/// The framing camera's distance, in bounding radii.
pub const CAMERA_DISTANCE_RADII: f32 = 2.8;
/// The framing camera's vertical field of view (degrees).
pub const CAMERA_FOV_Y_DEG: f32 = 40.0;
/// Dragging orbits by this many degrees per pixel.
pub const ORBIT_DEG_PER_PX: f32 = 0.4;

/// The sun's azimuth (degrees).
pub const SUN_AZIMUTH_DEG: f32 = 40.0;
/// The sun's elevation (degrees).
pub const SUN_ELEVATION_DEG: f32 = 35.0;
/// The sun's linear radiance scale.
pub const SUN_RADIANCE: [f32; 3] = [2.6, 2.5, 2.3];

/// The default sky's linear radiance straight up, at the horizon and below it
/// ([`crate::reference::SkyGradient`]): the ambient the viewer's SH projects.
pub const SKY_ZENITH: [f32; 3] = [0.25, 0.35, 0.55];
pub const SKY_HORIZON: [f32; 3] = [0.45, 0.45, 0.45];
pub const SKY_GROUND: [f32; 3] = [0.12, 0.10, 0.08];
/// The viewer's background (linear): what camera rays that miss the model see.
pub const CLEAR_COLOUR: [f32; 3] = [0.02, 0.02, 0.025];

/// The viewer's orbit camera, placed by azimuth / elevation in degrees around a target (as
/// [`direction_from_angles`]), with its drag and wheel response. The viewer draws with it and
/// the Bevy preview wraps it, so both frame a model alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub azimuth_deg: f32,
    pub elevation_deg: f32,
    /// Distance from the target in mesh units.
    pub distance: f32,
    pub target: Vec3,
    pub fov_y_deg: f32,
}

impl Orbit {
    /// A camera that frames a bounding sphere.
    pub fn framing(centre: Vec3, radius: f32) -> Self {
        Orbit {
            azimuth_deg: CAMERA_AZIMUTH_DEG,
            elevation_deg: CAMERA_ELEVATION_DEG,
            distance: CAMERA_DISTANCE_RADII * radius.max(1e-3),
            target: centre,
            fov_y_deg: CAMERA_FOV_Y_DEG,
        }
    }

    pub fn eye(&self) -> Vec3 {
        self.target + direction_from_angles(self.azimuth_deg, self.elevation_deg) * self.distance
    }

    /// The up vector: +Y, or +Z where a look straight up or down would be degenerate.
    pub fn up(&self) -> Vec3 {
        if self.elevation_deg.abs() > 89.0 {
            Vec3::Z
        } else {
            Vec3::Y
        }
    }

    /// The near and far clip distances, relative to the orbit distance.
    pub fn clip(&self) -> (f32, f32) {
        ((self.distance * 0.01).max(1e-4), self.distance * 10.0 + 1.0)
    }

    /// The right-handed view-projection matrix (depth 0..1) at this aspect ratio.
    pub fn view_proj(&self, aspect: f32) -> glam::Mat4 {
        let view = glam::Mat4::look_at_rh(self.eye(), self.target, self.up());
        let (near, far) = self.clip();
        glam::Mat4::perspective_rh(self.fov_y_deg.to_radians(), aspect.max(1e-3), near, far) * view
    }

    /// Drag to orbit: degrees per pixel.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.azimuth_deg -= dx * ORBIT_DEG_PER_PX;
        self.elevation_deg = (self.elevation_deg + dy * ORBIT_DEG_PER_PX).clamp(-89.5, 89.5);
    }

    /// Wheel to zoom: multiplicative.
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).max(1e-3);
    }
}
