//! Orbit camera and the directional light, both placed by azimuth / elevation in degrees
//! (azimuth 0 looks from +Z, 90 from +X; elevation 90 from straight above).

use furbake_technique::scene;
use glam::Vec3;

pub use furbake_technique::scene::direction_from_angles;

/// The technique's orbit camera (`furbake_technique::scene::Orbit`), shared with the Bevy
/// preview.
pub type OrbitCamera = scene::Orbit;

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
