//! Orbit camera and the directional light, both placed by azimuth / elevation in degrees
//! (azimuth 0 looks from +Z, 90 from +X; elevation 90 from straight above).

use glam::{Mat4, Vec3};

pub fn direction_from_angles(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
    let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos())
}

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
            azimuth_deg: 30.0,
            elevation_deg: 15.0,
            distance: 2.8 * radius.max(1e-3),
            target: centre,
            fov_y_deg: 40.0,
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
        self.azimuth_deg -= dx * 0.4;
        self.elevation_deg = (self.elevation_deg + dy * 0.4).clamp(-89.5, 89.5);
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
            azimuth_deg: 40.0,
            elevation_deg: 35.0,
            colour: Vec3::new(2.6, 2.5, 2.3),
        }
    }
}

impl Light {
    /// Unit direction towards the light.
    pub fn direction(&self) -> Vec3 {
        direction_from_angles(self.azimuth_deg, self.elevation_deg)
    }
}
