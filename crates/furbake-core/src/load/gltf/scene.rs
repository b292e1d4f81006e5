//! The scene walk: every node reachable from the default scene (or, without one, from every
//! root node), depth first in document order, with its world transform; every primitive of
//! every mesh becomes a [`Job`], once (a mesh shown by several nodes is read with the first).
//! [`select`] keeps the ones that grow fur (`--mesh`, `--material`, `--exclude`).

use std::collections::HashSet;

use glam::Mat4;

/// Deepest node hierarchy followed; deeper is treated as hostile.
const MAX_NODE_DEPTH: usize = 256;

/// A primitive to read, with the transform it is read with.
pub struct Job<'a> {
    pub primitive: gltf::Primitive<'a>,
    pub mesh_index: usize,
    /// The mesh's name, or `#INDEX`.
    pub mesh_name: String,
    /// What the primitive is read with: the world transform, or identity when skinned.
    pub transform: Mat4,
    pub label: String,
    /// (node, skin) when the node is skinned.
    pub skin: Option<(usize, usize)>,
}

/// What the walk found.
pub struct Walk<'a> {
    pub jobs: Vec<Job<'a>>,
    /// Every mesh met, as shown to the user (its name, or `#INDEX`), in walk order.
    #[cfg_attr(not(test), allow(dead_code))]
    pub names: Vec<String>,
    /// The root nodes the walk started from.
    pub roots: Vec<usize>,
    pub warnings: Vec<String>,
}

/// Walk the scene: every primitive of every mesh it shows, once.
pub fn walk(gltf: &gltf::Gltf) -> std::result::Result<Walk<'_>, String> {
    let mut warnings = Vec::new();
    let mut jobs = Vec::new();
    let mut names = Vec::new();
    let mut meshes_seen = HashSet::new();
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
            if meshes_seen.insert(mesh.index()) {
                names.push(shown.clone());
                let skinned = node.skin().is_some();
                for primitive in mesh.primitives() {
                    let label = format!("mesh '{shown}' primitive {}", primitive.index());
                    jobs.push(Job {
                        primitive,
                        mesh_index: mesh.index(),
                        mesh_name: shown.clone(),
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
    Ok(Walk {
        jobs,
        names,
        roots: root_indices,
        warnings,
    })
}

/// A material's name as shown and matched: its name, or `#INDEX`.
fn material_name(m: &gltf::Material) -> Option<String> {
    let i = m.index()?;
    Some(m.name().map_or_else(|| format!("#{i}"), String::from))
}

/// The jobs that grow fur: those of the named meshes (all when none is named), with the named
/// materials (all when none is named), and not excluded by mesh or material name. A name that
/// matches nothing is refused, listing the names there are.
pub fn select<'a>(
    jobs: Vec<Job<'a>>,
    selection: &crate::params::Selection,
) -> std::result::Result<Vec<Job<'a>>, String> {
    let meshes: Vec<String> = dedup(jobs.iter().map(|j| j.mesh_name.clone()));
    let materials: Vec<String> = dedup(
        jobs.iter()
            .filter_map(|j| material_name(&j.primitive.material())),
    );
    let mesh_named = |j: &Job, n: &str| j.mesh_name == n || format!("#{}", j.mesh_index) == n;
    let material_named =
        |j: &Job, n: &str| material_name(&j.primitive.material()).is_some_and(|m| m == n);
    for (flag, names) in [
        ("--mesh", &selection.meshes),
        ("--material", &selection.materials),
        ("--exclude", &selection.exclude),
    ] {
        for n in names {
            let known = jobs.iter().any(|j| {
                (flag != "--material" && mesh_named(j, n))
                    || (flag != "--mesh" && material_named(j, n))
            });
            if !known {
                return Err(format!(
                    "{flag} {n}: no such {} in the default scene (meshes: {}; materials: {})",
                    match flag {
                        "--mesh" => "mesh",
                        "--material" => "material",
                        _ => "mesh or material",
                    },
                    meshes.join(", "),
                    if materials.is_empty() {
                        "none".to_string()
                    } else {
                        materials.join(", ")
                    }
                ));
            }
        }
    }
    Ok(jobs
        .into_iter()
        .filter(|j| {
            (selection.meshes.is_empty() || selection.meshes.iter().any(|n| mesh_named(j, n)))
                && (selection.materials.is_empty()
                    || selection.materials.iter().any(|n| material_named(j, n)))
                && !selection
                    .exclude
                    .iter()
                    .any(|n| mesh_named(j, n) || material_named(j, n))
        })
        .collect())
}

fn dedup(names: impl Iterator<Item = String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for n in names {
        if !out.contains(&n) {
            out.push(n);
        }
    }
    out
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
        let w = walk(&gltf).unwrap();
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
        let e = walk(&gltf).err().unwrap();
        assert!(e.contains("node 2 is reached twice"), "{e}");
    }

    #[test]
    fn meshes_are_selected_by_name_or_index_and_an_unknown_name_lists_them() {
        let (gltf, _) = parsed(&triangle_scene(""));
        let pick = |meshes: &[&str], exclude: &[&str]| {
            let selection = crate::params::Selection {
                meshes: meshes.iter().map(|s| s.to_string()).collect(),
                exclude: exclude.iter().map(|s| s.to_string()).collect(),
                ..Default::default()
            };
            select(walk(&gltf).unwrap().jobs, &selection).map(|j| j.len())
        };
        assert_eq!(pick(&["tri"], &[]), Ok(1));
        assert_eq!(pick(&["#0"], &[]), Ok(1));
        assert_eq!(pick(&[], &["tri"]), Ok(0));
        let e = pick(&["fox"], &[]).unwrap_err();
        assert!(
            e.contains("--mesh fox: no such mesh") && e.contains("(meshes: tri; materials: none)"),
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
        let w = walk(&gltf).unwrap();
        assert_eq!(w.jobs.len(), 1);
        assert!(w.warnings[0].contains("no scene"));
    }
}
