//! `--shells auto` (the LOD work's choice, `furbake_core::bake::auto`), for marking on the
//! chart: the count the bake would pick for the fur's on-screen length in a given view.

use furbake_core::bake::auto::{auto_shells, AutoShells, ViewAssumption, DEFAULT_MAX_GAP_PX};
use furbake_viewer::camera::OrbitCamera;

/// What `furbake bake --shells auto --view DISTANCE,FOV,HEIGHT` picks for this camera and
/// render height, with the default gap limit, and the fur's on-screen length it went by.
pub fn auto_for_view(length: f32, camera: &OrbitCamera, height_px: u32) -> AutoShells {
    let v = ViewAssumption {
        distance: camera.distance,
        vertical_fov_deg: camera.fov_y_deg,
        resolution_px: height_px,
    };
    auto_shells(v.pixels(length), DEFAULT_MAX_GAP_PX)
}
