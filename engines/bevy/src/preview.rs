//! The scene `furbake view` renders, rebuilt in Bevy for the examples and the tests: its orbit
//! camera convention (crates/furbake-viewer/src/camera.rs), its sun, and an ambient light and
//! exposure chosen so Bevy's PBR lands near the viewer's pictures.

use bevy::camera::{Exposure, PerspectiveProjection, Projection};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::prelude::*;

/// Unit direction for azimuth / elevation in degrees (azimuth 0 looks from +Z, 90 from +X;
/// elevation 90 from straight above): the technique's, as the viewer places its camera and sun.
pub fn direction_from_angles(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
    Vec3::from_array(scene::direction_from_angles(azimuth_deg, elevation_deg).to_array())
}
use furbake_technique::scene;

/// The viewer's orbit camera (`furbake_technique::scene::Orbit`, the one the viewer draws with)
/// as a component; its fields and its drag and wheel response are the technique's.
#[derive(Component, Debug, Clone, Copy, PartialEq, Deref, DerefMut)]
pub struct Orbit(pub scene::Orbit);

impl Orbit {
    /// Frames a bounding sphere as the viewer does.
    pub fn framing(centre: Vec3, radius: f32) -> Self {
        let centre = furbake_technique::glam::Vec3::from_array(centre.to_array());
        Orbit(scene::Orbit::framing(centre, radius))
    }

    pub fn eye(&self) -> Vec3 {
        Vec3::from_array(self.0.eye().to_array())
    }

    pub fn transform(&self) -> Transform {
        let target = Vec3::from_array(self.0.target.to_array());
        let up = Vec3::from_array(self.0.up().to_array());
        Transform::from_translation(self.eye()).looking_at(target, up)
    }

    pub fn projection(&self) -> Projection {
        let (near, far) = self.0.clip();
        Projection::Perspective(PerspectiveProjection {
            fov: self.fov_y_deg.to_radians(),
            near,
            far,
            ..default()
        })
    }
}

/// The viewer's sun (the technique's scene defaults).
pub use furbake_technique::scene::{SUN_AZIMUTH_DEG, SUN_ELEVATION_DEG};
/// The sun's linear radiance scale.
pub const SUN_RADIANCE: Vec3 = Vec3::from_array(scene::SUN_RADIANCE);
/// The viewer's background (linear).
pub const CLEAR_COLOUR: Vec3 = Vec3::new(0.02, 0.02, 0.025);
/// Bevy's ACES (Hill's fit) at this exposure is within a few percent of the viewer's ACES
/// (Narkowicz's fit) at exposure 1 over [0.02, 1]: Narkowicz(x) ~ Hill(2.2 x).
pub const ACES_EXPOSURE: f32 = 2.2;
/// The mean radiance of the viewer's sky gradient over the sphere (its SH constant term): Bevy's ambient
/// light is one colour, the viewer's varies with the normal between about 0.6x and 1.3x this
/// (the tests give the viewer a uniform sky of this colour, `furbake view --sky`).
pub const AMBIENT: Vec3 = Vec3::new(0.239, 0.264, 0.321);
/// Bevy's diffuse ambient is `EnvBRDFApprox(albedo, F_AB(1, N.V))` (pbr_ambient.wgsl), about
/// 0.452 × albedo (Karis's fit at roughness 1); the technique's is albedo × sky. The preview's
/// ambient brightness is its inverse, so an [`AMBIENT`] sky lights both alike.
pub const BEVY_AMBIENT_DIFFUSE: f32 = 0.452;

/// A camera like the viewer's: no MSAA, ACES tone mapping, the matching exposure.
pub fn camera_bundle(orbit: Orbit) -> impl Bundle {
    (
        Camera3d::default(),
        orbit.projection(),
        orbit.transform(),
        orbit,
        Msaa::Off,
        bevy::render::view::NoIndirectDrawing,
        Tonemapping::AcesFitted,
        Exposure {
            ev100: -(ACES_EXPOSURE * 1.2).log2(),
        },
        AmbientLight {
            color: Color::linear_rgb(AMBIENT.x, AMBIENT.y, AMBIENT.z),
            brightness: 1.0 / BEVY_AMBIENT_DIFFUSE,
            ..default()
        },
    )
}

/// The viewer's sun as a Bevy directional light. Bevy's Lambert lobe is albedo / pi times the
/// illuminance, the viewer's albedo times its radiance scale: illuminance = pi * radiance.
pub fn sun_bundle(shadows: bool) -> impl Bundle {
    let dir = direction_from_angles(SUN_AZIMUTH_DEG, SUN_ELEVATION_DEG);
    let peak = SUN_RADIANCE.max_element();
    let c = SUN_RADIANCE / peak;
    (
        DirectionalLight {
            color: Color::linear_rgb(c.x, c.y, c.z),
            illuminance: std::f32::consts::PI * peak,
            shadow_maps_enabled: shadows,
            ..default()
        },
        Transform::from_translation(dir).looking_at(Vec3::ZERO, Vec3::Y),
    )
}

pub fn clear_colour() -> ClearColor {
    ClearColor(Color::linear_rgb(
        CLEAR_COLOUR.x,
        CLEAR_COLOUR.y,
        CLEAR_COLOUR.z,
    ))
}

/// Bounds of the fur, in world space, as the viewer frames a file (its positions'
/// axis-aligned box): (centre, half diagonal). Each item is a mesh, its entity's world
/// transform, and where its bind pose sits ([`bind_pose_placement`]): a skinned mesh's
/// positions are drawn through its joints, not its entity's transform, so they count as the
/// bind pose.
pub fn fur_bounds<'a>(
    meshes: impl Iterator<Item = (&'a Mesh, GlobalTransform, GlobalTransform)>,
) -> Option<(Vec3, f32)> {
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    let mut any = false;
    for (mesh, world, bind_pose) in meshes {
        let Some(bevy::mesh::VertexAttributeValues::Float32x3(positions)) =
            mesh.attribute(Mesh::ATTRIBUTE_POSITION)
        else {
            continue;
        };
        let skinned = mesh.attribute(Mesh::ATTRIBUTE_JOINT_INDEX).is_some();
        let placement = if skinned { bind_pose } else { world };
        for p in positions {
            let p = placement.transform_point(Vec3::from(*p));
            lo = lo.min(p);
            hi = hi.max(p);
            any = true;
        }
    }
    any.then(|| ((lo + hi) * 0.5, (hi - lo).length() * 0.5))
}

/// Where a skinned mesh's stored positions (its bind pose) sit in the world, as the viewer
/// counts them: in the glTF scene's frame. `scene` is the scene entity's world transform (the
/// spawned root's child, which Bevy's `rotate_scene_entity` turns); `mesh_local` the mesh
/// entity's own transform, which undoes `rotate_meshes`' turn of the stored positions
/// (identity without conversion).
pub fn bind_pose_placement(scene: &GlobalTransform, mesh_local: &Transform) -> GlobalTransform {
    *scene * *mesh_local
}
