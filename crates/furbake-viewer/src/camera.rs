//! Orbit camera and the directional light, both placed by azimuth / elevation in degrees
//! (azimuth 0 looks from +Z, 90 from +X; elevation 90 from straight above).

use furbake_technique::scene;
use glam::{Mat4, Vec3};

pub use furbake_technique::scene::direction_from_angles;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    pub azimuth_deg: f32,
    pub elevation_deg: f32,
    /// Distance from the target in mesh units.
    pub distance: f32,
    pub target: Vec3,
    pub fov_y_deg: f32,
}

impl OrbitCamera {
    /// A camera that frames a bounding sphere.
    pub fn framing(centre: Vec3, radius: f32) -> Self {
        OrbitCamera {
            azimuth_deg: scene::CAMERA_AZIMUTH_DEG,
            elevation_deg: scene::CAMERA_ELEVATION_DEG,
            distance: scene::CAMERA_DISTANCE_RADII * radius.max(1e-3),
            target: centre,
            fov_y_deg: scene::CAMERA_FOV_Y_DEG,
        }
    }

    pub fn eye(&self) -> Vec3 {
        self.target + direction_from_angles(self.azimuth_deg, self.elevation_deg) * self.distance
    }

    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let eye = self.eye();
        // Avoid a degenerate look-at straight up or down.
        let up = if self.elevation_deg.abs() > 89.0 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        let view = Mat4::look_at_rh(eye, self.target, up);
        let near = (self.distance * 0.01).max(1e-4);
        let far = self.distance * 10.0 + 1.0;
        Mat4::perspective_rh(self.fov_y_deg.to_radians(), aspect.max(1e-3), near, far) * view
    }

    /// Drag to orbit: degrees per pixel.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.azimuth_deg -= dx * scene::ORBIT_DEG_PER_PX;
        self.elevation_deg = (self.elevation_deg + dy * scene::ORBIT_DEG_PER_PX).clamp(-89.5, 89.5);
    }

    /// Wheel to zoom: multiplicative.
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).max(1e-3);
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub azimuth_deg: f32,
    pub elevation_deg: f32,
    /// Linear radiance scale of the sun.
    pub colour: Vec3,
}

impl Default for Light {
    fn default() -> Self {
        Light {
            azimuth_deg: scene::SUN_AZIMUTH_DEG,
            elevation_deg: scene::SUN_ELEVATION_DEG,
            colour: Vec3::from(scene::SUN_RADIANCE),
        }
    }
}

impl Light {
    /// Unit direction towards the light.
    pub fn direction(&self) -> Vec3 {
        direction_from_angles(self.azimuth_deg, self.elevation_deg)
    }
}
