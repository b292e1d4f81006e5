//! Levels of detail (FORMAT.md "Levels of detail"): a fur primitive baked with `--lods` draws
//! the level that the technique's rule (`furbake_technique::lod`, the viewer's) picks for its
//! size on screen. Each level is a mesh of its own (the fur's vertices, the level's indices),
//! swapped into the entity's `Mesh3d`; `update_fur` gives the uniform the level's shell count
//! (each shell has its slab's opacity) and density.

use bevy::camera::primitives::Aabb;
use bevy::mesh::Indices;
use bevy::prelude::*;
use furbake_technique::lod;

use crate::load::FurPrimitive;

/// A fur primitive's index lists past level 0 (level 0 is the primitive's own), read by the
/// glTF loader from each level's index accessor. A scene component, so reflected.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct FurbakeLods(pub Vec<FurbakeLodIndices>);

/// One level's index list.
#[derive(Reflect, Debug, Clone, Default, PartialEq)]
pub struct FurbakeLodIndices {
    pub level: u32,
    pub indices: Vec<u32>,
}

/// A fur entity's levels as meshes, level 0 first, and the one it draws.
#[derive(Component, Debug, Clone)]
pub struct FurLevels {
    pub meshes: Vec<Handle<Mesh>>,
    /// Each level's shell count (`lods[i].shells`).
    pub shells: Vec<u32>,
    /// What each level multiplies the shader's density by (`lod::density_factor`).
    pub density_factors: Vec<f32>,
    /// The position (in these lists) drawn, once chosen.
    pub current: Option<usize>,
}

impl FurLevels {
    /// The level drawn: its shell count and density factor (level 0's before a choice).
    pub fn drawn(&self) -> (u32, f32) {
        let i = self.current.unwrap_or(0);
        (self.shells[i], self.density_factors[i])
    }
}

/// The entity's levels, each a copy of its level-0 mesh with the level's indices; `None`
/// (drawn at level 0, said) when the record and the loader's index lists disagree or the mesh
/// keeps no main-world copy to copy from.
pub(crate) fn levels_of(
    mesh: &Handle<Mesh>,
    fur: &FurPrimitive,
    lods: &FurbakeLods,
    meshes: &mut Assets<Mesh>,
) -> Result<Option<FurLevels>, String> {
    let record = &fur.record.lods;
    let Some(level0) = record.iter().find(|l| l.level == 0) else {
        return Ok(None);
    };
    let Some(base) = meshes.get(mesh).cloned() else {
        return Err("the fur mesh keeps no main-world copy (RenderAssetUsages)".into());
    };
    let mut levels = FurLevels {
        meshes: vec![mesh.clone()],
        shells: vec![level0.shells],
        density_factors: vec![1.0],
        current: None,
    };
    for l in record.iter().filter(|l| l.level > 0) {
        let Some(list) = lods.0.iter().find(|i| i.level == l.level) else {
            return Err(format!("level {} has no index list", l.level));
        };
        let mut m = base.clone();
        m.insert_indices(Indices::U32(list.indices.clone()));
        levels.meshes.push(meshes.add(m));
        levels.shells.push(l.shells);
        levels
            .density_factors
            .push(lod::density_factor(l.density, level0.density));
    }
    Ok(Some(levels))
}

/// Each frame: every fur entity with levels draws the one its on-screen size calls for, seen
/// by the first active perspective camera (the level it drew holds within the rule's
/// hysteresis, so it does not flicker).
pub(crate) fn choose_levels(
    cameras: Query<(&Camera, &GlobalTransform, &Projection)>,
    mut furs: Query<(
        &mut FurLevels,
        &mut Mesh3d,
        &GlobalTransform,
        &Aabb,
        &FurPrimitive,
    )>,
) {
    let seen = cameras
        .iter()
        .filter(|(c, ..)| c.is_active)
        .find_map(|(c, t, p)| {
            let Projection::Perspective(p) = p else {
                return None;
            };
            Some((
                t.translation(),
                p.fov.to_degrees(),
                c.physical_viewport_size()?.y,
            ))
        });
    let Some((eye, fov_y_deg, viewport_h)) = seen else {
        return;
    };
    for (mut levels, mut mesh, transform, aabb, fur) in &mut furs {
        // The bounding sphere of the fur where it is drawn, and the fur length at that scale.
        let scale = transform.compute_transform().scale.abs().max_element();
        let centre = transform.transform_point(Vec3::from(aabb.center));
        let radius = Vec3::from(aabb.half_extents).length() * scale;
        let thresholds = lod::thresholds_px(
            levels.shells.iter().copied(),
            radius,
            fur.record.length * scale,
        );
        let px = lod::sphere_px(eye.distance(centre), radius, fov_y_deg, viewport_h);
        let k = lod::select_level(&thresholds, px, levels.current);
        if levels.current != Some(k) {
            levels.current = Some(k);
            if mesh.0 != levels.meshes[k] {
                mesh.0 = levels.meshes[k].clone();
            }
        }
    }
}
