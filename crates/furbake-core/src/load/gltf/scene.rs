//! The scene walk: every node reachable from the default scene (or, without one, from every
//! root node), depth first in document order, with its world transform; every primitive of
//! every wanted mesh becomes a [`Job`]. Mesh selection (`--mesh NAME` or `#INDEX`) happens here.

use std::collections::HashSet;

use glam::Mat4;

/// Deepest node hierarchy followed; deeper is treated as hostile.
const MAX_NODE_DEPTH: usize = 256;

/// A primitive to read, with the transform it is read with.
pub struct Job<'a> {
    pub primitive: gltf::Primitive<'a>,
    pub transform: Mat4,
    pub label: String,
    /// (node, skin) when the node is skinned.
    pub skin: Option<(usize, usize)>,
}

/// What the walk found.
pub struct Walk<'a> {
    pub jobs: Vec<Job<'a>>,
    /// Every mesh met, as shown to the user (its name, or `#INDEX`), in walk order.
    pub names: Vec<String>,
    /// The root nodes the walk started from.
    pub roots: Vec<usize>,
    pub warnings: Vec<String>,
}

/// Walk the scene, keeping the primitives of the mesh named `mesh_name` (all without one).
/// Skinned primitives stay in mesh space, as the skin expects.
pub fn walk<'a>(
    gltf: &'a gltf::Gltf,
    mesh_name: Option<&str>,
) -> std::result::Result<Walk<'a>, String> {
    let mut warnings = Vec::new();
    let mut jobs = Vec::new();
    let mut names = Vec::new();
    let mut matched = false;
    let roots: Vec<gltf::Node> = match gltf.default_scene().or_else(|| gltf.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            warnings.push("the file has no scene; using every root node".into());
            let children: HashSet<usize> = gltf
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()))
                .collect();
            gltf.nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    };
    let root_indices: Vec<usize> = roots.iter().map(|n| n.index()).collect();
    let mut visited = HashSet::new();
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY, 0))
        .collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > MAX_NODE_DEPTH {
            return Err(format!(
                "node hierarchy deeper than {MAX_NODE_DEPTH} levels"
            ));
        }
        if !visited.insert(node.index()) {
            return Err(format!(
                "node {} is reached twice: the node graph has a cycle or a shared child",
                node.index()
            ));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(format!("node {} has a non-finite transform", node.index()));
        }
        if let Some(mesh) = node.mesh() {
            let name = mesh.name().unwrap_or("").to_string();
            let shown = if name.is_empty() {
                format!("#{}", mesh.index())
            } else {
                name.clone()
            };
            names.push(shown.clone());
            let wanted = mesh_name.is_none_or(|n| n == name || n == format!("#{}", mesh.index()));
            if wanted {
                matched = true;
                let skinned = node.skin().is_some();
                for primitive in mesh.primitives() {
                    let label = format!("mesh '{shown}' primitive {}", primitive.index());
                    jobs.push(Job {
                        primitive,
                        transform: if skinned { Mat4::IDENTITY } else { world },
                        label,
                        skin: node.skin().map(|s| (node.index(), s.index())),
                    });
                }
            }
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    if let Some(wanted) = mesh_name {
        if !matched {
            return Err(format!(
                "no mesh named '{wanted}' in the default scene (meshes: {})",
                names.join(", ")
            ));
        }
    }
    Ok(Walk {
        jobs,
        names,
        roots: root_indices,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::document::tests::{parsed, triangle_json, triangle_scene};

    #[test]
    fn node_transforms_compose_down_the_hierarchy() {
        let json = triangle_json(
            r#""scene": 0, "scenes": [{"nodes": [0]}],
            "nodes": [{"translation": [1, 0, 0], "children": [1]}, {"mesh": 0, "scale": [2, 2, 2]}],
            "meshes": [{"name": "tri", "primitives": [{"attributes": {"POSITION": 0}}]}],"#,
        );
        let (gltf, _) = parsed(&json);
        let w = walk(&gltf, None).unwrap();
        assert_eq!(w.names, ["tri"]);
        assert_eq!(w.roots, [0]);
        let p = w.jobs[0].transform.transform_point3(glam::Vec3::X);
        assert_eq!(p, glam::Vec3::new(3.0, 0.0, 0.0));
        assert_eq!(w.jobs[0].label, "mesh 'tri' primitive 0");
    }

    #[test]
    fn a_shared_child_is_refused() {
        let json = triangle_json(
            r#""scene": 0, "scenes": [{"nodes": [0, 1]}],
            "nodes": [{"children": [2]}, {"children": [2]}, {"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],"#,
        );
        let (gltf, _) = parsed(&json);
        let e = walk(&gltf, None).err().unwrap();
        assert!(e.contains("node 2 is reached twice"), "{e}");
    }

    #[test]
    fn meshes_are_selected_by_name_or_index_and_an_unknown_name_lists_them() {
        let (gltf, _) = parsed(&triangle_scene(""));
        assert_eq!(walk(&gltf, Some("tri")).unwrap().jobs.len(), 1);
        assert_eq!(walk(&gltf, Some("#0")).unwrap().jobs.len(), 1);
        let e = walk(&gltf, Some("fox")).err().unwrap();
        assert!(
            e.contains("no mesh named 'fox'") && e.contains("(meshes: tri)"),
            "{e}"
        );
    }

    #[test]
    fn without_a_scene_every_root_node_is_walked_with_a_warning() {
        let json = triangle_json(
            r#""nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],"#,
        );
        let (gltf, _) = parsed(&json);
        let w = walk(&gltf, None).unwrap();
        assert_eq!(w.jobs.len(), 1);
        assert!(w.warnings[0].contains("no scene"));
    }
}
