//! `--shells auto` (the LOD work's choice of shell count), for marking on the chart.

use crate::scene::Scene;

/// The core's automatic shell count for a scene, or `None` while the core has none
/// (`bake::auto_shells`, FORMAT.md "Levels of detail").
pub fn auto_shells(_scene: &Scene) -> Option<u32> {
    None
}
