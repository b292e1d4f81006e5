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
