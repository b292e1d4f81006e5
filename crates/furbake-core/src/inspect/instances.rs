//! Where the scene shows each mesh: every node that uses it and, for a node with
//! `EXT_mesh_gpu_instancing`, every instance of it, as world transforms. The loader reads a
//! mesh once, in its own space, and the bake appends its fur to the same mesh (FORMAT.md
//! "Layout"), so each of these placements shows the mesh with its fur.

use glam::{Mat4, Quat, Vec3};

use super::read::read_float_accessor;
use crate::format::{
    EXT_MESH_GPU_INSTANCING, INSTANCE_ROTATION, INSTANCE_SCALE, INSTANCE_TRANSLATION,
};
use crate::load::buffers::Buffers;

/// One place the scene shows a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Placement {
    /// Mesh space to world: the node's world transform, times the instance's when the node
    /// is instanced.
    pub world: Mat4,
    /// The node that shows it.
    pub node: usize,
    /// Whether the node has a skin (its joints place the mesh, not `world`).
    pub skinned: bool,
}

/// Every placement of every mesh (indexed by mesh), walking from `roots` (the scene walk's
/// own, [`crate::load::gltf::scene::walk`], which has already refused cycles and shared
/// children), depth first in document order.
pub(super) fn placements(
    gltf: &gltf::Gltf,
    roots: &[usize],
    buffers: &Buffers<'_>,
) -> Result<Vec<Vec<Placement>>, String> {
    let mut out = vec![Vec::new(); gltf.meshes().len()];
    let nodes: Vec<gltf::Node> = gltf.nodes().collect();
    let mut stack: Vec<(usize, Mat4)> = roots.iter().rev().map(|&n| (n, Mat4::IDENTITY)).collect();
    // The walk has bounded the depth and refused cycles; this bound only keeps a document
    // that slipped past it from looping.
    let mut budget = nodes.len();
    while let Some((index, parent)) = stack.pop() {
        let Some(node) = nodes.get(index) else {
            return Err(format!(
                "the scene names node {index}, which does not exist"
            ));
        };
        budget = budget
            .checked_sub(1)
            .ok_or("the node graph reaches a node twice")?;
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            let skinned = node.skin().is_some();
            let instances = instance_transforms(gltf, node, buffers)?;
            let slot = out
                .get_mut(mesh.index())
                .ok_or_else(|| format!("node {index} names a mesh that does not exist"))?;
            match instances {
                Some(list) => slot.extend(list.into_iter().map(|t| Placement {
                    world: world * t,
                    node: index,
                    skinned,
                })),
                None => slot.push(Placement {
                    world,
                    node: index,
                    skinned,
                }),
            }
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child.index(), world));
        }
    }
    for p in out.iter().flatten() {
        if !p.world.is_finite() {
            return Err(format!(
                "node {}: an instance's transform is not finite",
                p.node
            ));
        }
    }
    Ok(out)
}

/// A node's `EXT_mesh_gpu_instancing` transforms (`T * R * S` per instance, in the node's
/// space, column-major), or `None` when it is not instanced: for a loader that walks the
/// scene itself (an engine port's), so every port places instances as the viewer does.
pub fn node_instances(
    gltf: &gltf::Gltf,
    node: &gltf::Node,
    buffers: &Buffers<'_>,
) -> Result<Option<Vec<[[f32; 4]; 4]>>, String> {
    let list = instance_transforms(gltf, node, buffers)?;
    if let Some(m) = list.iter().flatten().find(|m| !m.is_finite()) {
        return Err(format!(
            "node {}: an instance's transform is not finite ({m})",
            node.index()
        ));
    }
    Ok(list.map(|l| l.iter().map(Mat4::to_cols_array_2d).collect()))
}

/// A node's `EXT_mesh_gpu_instancing` transforms (`T * R * S` per instance, in the node's
/// space), or `None` when it is not instanced.
fn instance_transforms(
    gltf: &gltf::Gltf,
    node: &gltf::Node,
    buffers: &Buffers<'_>,
) -> Result<Option<Vec<Mat4>>, String> {
    let Some(ext) = node.extension_value(EXT_MESH_GPU_INSTANCING) else {
        return Ok(None);
    };
    let what = |name: &str| format!("node {} {EXT_MESH_GPU_INSTANCING} {name}", node.index());
    let attributes = ext
        .get("attributes")
        .and_then(|a| a.as_object())
        .ok_or_else(|| format!("{} has no attributes", what("")))?;
    let accessor = |name: &str| -> Result<Option<gltf::Accessor>, String> {
        let Some(v) = attributes.get(name) else {
            return Ok(None);
        };
        let i = v
            .as_u64()
            .ok_or_else(|| format!("{} is not an accessor index", what(name)))?;
        gltf.accessors()
            .nth(i as usize)
            .map(Some)
            .ok_or_else(|| format!("{} names accessor {i}, which does not exist", what(name)))
    };
    let read3 = |name: &str| -> Result<Option<Vec<[f32; 3]>>, String> {
        accessor(name)?
            .map(|a| read_float_accessor::<3>(&a, buffers, &what(name)).map(|(v, _)| v))
            .transpose()
    };
    let translation = read3(INSTANCE_TRANSLATION)?;
    let scale = read3(INSTANCE_SCALE)?;
    let rotation = accessor(INSTANCE_ROTATION)?
        .map(|a| read_float_accessor::<4>(&a, buffers, &what(INSTANCE_ROTATION)).map(|(v, _)| v))
        .transpose()?;
    let counts: Vec<(&str, usize)> = [
        (INSTANCE_TRANSLATION, translation.as_ref().map(Vec::len)),
        (INSTANCE_ROTATION, rotation.as_ref().map(Vec::len)),
        (INSTANCE_SCALE, scale.as_ref().map(Vec::len)),
    ]
    .into_iter()
    .filter_map(|(n, c)| Some((n, c?)))
    .collect();
    let Some(&(_, count)) = counts.first() else {
        return Err(format!("{} lists no attribute", what("")));
    };
    if let Some((name, c)) = counts.iter().find(|(_, c)| *c != count) {
        return Err(format!(
            "{} has {c} instances, {} has {count}",
            what(name),
            counts[0].0
        ));
    }
    Ok(Some(
        (0..count)
            .map(|i| {
                let t = translation
                    .as_ref()
                    .map_or(Vec3::ZERO, |v| Vec3::from(v[i]));
                let r = rotation
                    .as_ref()
                    .map_or(Quat::IDENTITY, |v| Quat::from_array(v[i]).normalize());
                let s = scale.as_ref().map_or(Vec3::ONE, |v| Vec3::from(v[i]));
                Mat4::from_scale_rotation_translation(s, r, t)
            })
            .collect(),
    ))
}
