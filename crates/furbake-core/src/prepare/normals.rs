//! Shading normals for inputs that have none: angle-weighted and smooth across welded
//! positions (a triangle soup such as the shared Fox would otherwise shade faceted).

use glam::Vec3;

use super::weld;
use crate::mesh::Mesh;

pub fn angle_weighted(mesh: &Mesh) -> Vec<Vec3> {
    let (groups, count) = weld::position_groups(&mesh.positions, mesh.diagonal());
    angle_weighted_welded(mesh, &groups, count)
}

/// [`angle_weighted`] with the mesh's [`weld::position_groups`] already computed.
pub fn angle_weighted_welded(mesh: &Mesh, groups: &[u32], count: usize) -> Vec<Vec3> {
    let sums = weld::group_face_normals(mesh, groups, count);
    let unit: Vec<Vec3> = sums
        .iter()
        .map(|s| s.try_normalize().unwrap_or(Vec3::Y))
        .collect();
    groups.iter().map(|&g| unit[g as usize]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo;

    #[test]
    fn computed_normals_match_authored_on_a_sphere() {
        let sphere = demo::sphere(1.0, 32, 16);
        let computed = angle_weighted(&sphere);
        for (c, a) in computed.iter().zip(sphere.normals.as_ref().unwrap()) {
            assert!(c.dot(*a) > 0.99, "computed {c} vs authored {a}");
        }
    }
}
