//! GLB / glTF loading: every triangle primitive of every mesh reachable from the default scene,
//! with node transforms applied (skinned primitives stay in mesh space, as the skin expects).

use std::collections::HashSet;
use std::path::Path;

use glam::{Mat3, Mat4, Vec2, Vec3};
use gltf::mesh::Mode;

use super::{uri, LoadOptions, Loaded};
use crate::{error::Error, error::Result, mesh::Mesh};

/// Deepest node hierarchy followed; deeper is treated as hostile.
const MAX_NODE_DEPTH: usize = 256;

/// One primitive's data, before merging.
struct Part {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    joints: Option<Vec<[u16; 4]>>,
    weights: Option<Vec<[f32; 4]>>,
    indices: Vec<u32>,
}

pub fn load(path: &Path, options: &LoadOptions) -> Result<Loaded> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.into(),
        source,
    })?;
    let bad = |message: String| Error::Gltf {
        path: path.into(),
        message,
    };
    let gltf = gltf::Gltf::from_slice(&bytes).map_err(|e| bad(e.to_string()))?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let buffers = load_buffers(&gltf, base_dir, options.allow_outside).map_err(bad)?;

    let mut warnings = Vec::new();
    let mut parts = Vec::new();
    let mut names = Vec::new();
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
    // (node, skin) of every part read from a skinned node, to decide whether the rig carries.
    let mut part_skins: Vec<Option<(usize, usize)>> = Vec::new();
    let mut visited = HashSet::new();
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY, 0))
        .collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > MAX_NODE_DEPTH {
            return Err(bad(format!(
                "node hierarchy deeper than {MAX_NODE_DEPTH} levels"
            )));
        }
        if !visited.insert(node.index()) {
            return Err(bad(format!(
                "node {} is reached twice: the node graph has a cycle or a shared child",
                node.index()
            )));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(bad(format!(
                "node {} has a non-finite transform",
                node.index()
            )));
        }
        if let Some(mesh) = node.mesh() {
            let name = mesh.name().unwrap_or("").to_string();
            names.push(if name.is_empty() {
                format!("#{}", mesh.index())
            } else {
                name.clone()
            });
            let wanted = options
                .mesh_name
                .as_deref()
                .is_none_or(|n| n == name || n == format!("#{}", mesh.index()));
            if wanted {
                for primitive in mesh.primitives() {
                    let label = format!(
                        "mesh '{}' primitive {}",
                        names.last().unwrap(),
                        primitive.index()
                    );
                    let skinned = node.skin().is_some();
                    let transform = if skinned { Mat4::IDENTITY } else { world };
                    if let Some(part) =
                        read_primitive(&primitive, &buffers, transform, &label, &mut warnings)
                            .map_err(bad)?
                    {
                        parts.push(part);
                        part_skins.push(node.skin().map(|s| (node.index(), s.index())));
                    }
                }
            }
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    if let Some(wanted) = &options.mesh_name {
        if !names.iter().any(|n| n == wanted) {
            return Err(bad(format!(
                "no mesh named '{wanted}' in the default scene (meshes: {})",
                names.join(", ")
            )));
        }
    }
    if parts.is_empty() {
        return Err(bad("no triangle primitives in the default scene".into()));
    }
    let name = options
        .mesh_name
        .clone()
        .or_else(|| names.first().cloned())
        .unwrap_or_default();
    let mut mesh = merge(parts, name, &mut warnings);
    if mesh.joints.is_some() {
        // The rig carries only when every part is skinned by one and the same skin.
        let first = part_skins[0];
        match first.filter(|_| {
            part_skins
                .iter()
                .all(|p| p.map(|s| s.1) == first.map(|s| s.1))
        }) {
            Some((node, skin)) => {
                let skin = gltf
                    .skins()
                    .nth(skin)
                    .expect("skin index from the document");
                mesh.rig = Some(
                    super::rig::read(&gltf, &buffers, node, &skin, &root_indices, &mut warnings)
                        .map_err(bad)?,
                );
                let joints = mesh.rig.as_ref().map_or(0, |r| r.joints.len());
                let out_of_range = mesh
                    .joints
                    .iter()
                    .flatten()
                    .flatten()
                    .any(|&j| j as usize >= joints);
                if out_of_range {
                    return Err(bad(format!(
                        "JOINTS_0 indexes past the skin's {joints} joints"
                    )));
                }
            }
            None => {
                warnings
                    .push("the parts are not skinned by one skin: skinning data is dropped".into());
                mesh.joints = None;
                mesh.weights = None;
            }
        }
    } else {
        mesh.weights = None;
    }
    Ok(Loaded { mesh, warnings })
}

pub(crate) fn load_buffers(
    gltf: &gltf::Gltf,
    base_dir: &Path,
    allow_outside: bool,
) -> std::result::Result<Vec<Vec<u8>>, String> {
    let mut out = Vec::new();
    for buffer in gltf.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                format!(
                    "buffer {} refers to the GLB BIN chunk, which is missing",
                    buffer.index()
                )
            })?,
            gltf::buffer::Source::Uri(u) => match uri::resolve(u, base_dir, allow_outside)
                .map_err(|e| format!("buffer {}: {e}", buffer.index()))?
            {
                uri::Resolved::Data(d) => d,
                uri::Resolved::File(p) => std::fs::read(&p).map_err(|e| {
                    format!(
                        "buffer {}: cannot read {}: {e}",
                        buffer.index(),
                        p.display()
                    )
                })?,
            },
        };
        if data.len() < buffer.length() {
            return Err(format!(
                "buffer {} declares {} bytes but holds {}",
                buffer.index(),
                buffer.length(),
                data.len()
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// Check that an accessor's bytes lie inside its view and the view inside its buffer, so the
/// reader never reads out of bounds.
pub(crate) fn check_accessor(
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
    label: &str,
) -> std::result::Result<(), String> {
    let what = format!("{label}: accessor {}", accessor.index());
    if accessor.sparse().is_some() {
        return Err(format!("{what} is sparse, which furbake does not read"));
    }
    let Some(view) = accessor.view() else {
        return Err(format!("{what} has no buffer view"));
    };
    let buffer_len = buffers.get(view.buffer().index()).map_or(0, Vec::len);
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > buffer_len) {
        return Err(format!(
            "{what}: buffer view {} runs past the end of its buffer",
            view.index()
        ));
    }
    let element = accessor.size();
    let stride = view.stride().unwrap_or(element);
    let count = accessor.count();
    if count == 0 {
        return Err(format!("{what} is empty"));
    }
    let needed = (count - 1)
        .checked_mul(stride)
        .and_then(|n| n.checked_add(element))
        .and_then(|n| n.checked_add(accessor.offset()));
    if needed.is_none_or(|n| n > view.length()) {
        return Err(format!(
            "{what}: {count} elements of {element} bytes (stride {stride}) do not fit buffer view {} of {} bytes",
            view.index(),
            view.length()
        ));
    }
    Ok(())
}

fn read_primitive(
    primitive: &gltf::Primitive,
    buffers: &[Vec<u8>],
    transform: Mat4,
    label: &str,
    warnings: &mut Vec<String>,
) -> std::result::Result<Option<Part>, String> {
    let mode = primitive.mode();
    if matches!(
        mode,
        Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
    ) {
        warnings.push(format!(
            "{label}: skipped ({mode:?} have no surface to grow fur on)"
        ));
        return Ok(None);
    }
    for (semantic, accessor) in primitive.attributes() {
        check_accessor(&accessor, buffers, &format!("{label} {semantic:?}"))?;
    }
    if let Some(accessor) = primitive.indices() {
        check_accessor(&accessor, buffers, &format!("{label} indices"))?;
    }
    let reader = primitive.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or_else(|| format!("{label} has no POSITION"))?
        .map(|p| transform.transform_point3(Vec3::from(p)))
        .collect();
    let count = positions.len();
    let normal_matrix = Mat3::from_mat4(transform).inverse().transpose();
    let normals: Option<Vec<Vec3>> = reader.read_normals().map(|it| {
        it.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero())
            .collect()
    });
    let uvs: Option<Vec<Vec2>> = reader
        .read_tex_coords(0)
        .map(|it| it.into_f32().map(Vec2::from).collect());
    let joints: Option<Vec<[u16; 4]>> = reader.read_joints(0).map(|it| it.into_u16().collect());
    let weights: Option<Vec<[f32; 4]>> = reader.read_weights(0).map(|it| it.into_f32().collect());
    for (name, len) in [
        ("NORMAL", normals.as_ref().map(Vec::len)),
        ("TEXCOORD_0", uvs.as_ref().map(Vec::len)),
        ("JOINTS_0", joints.as_ref().map(Vec::len)),
        ("WEIGHTS_0", weights.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len.filter(|&l| l != count) {
            return Err(format!(
                "{label}: {name} has {len} entries, POSITION has {count}"
            ));
        }
    }
    if primitive.morph_targets().len() > 0 {
        warnings.push(format!("{label}: morph targets are dropped"));
    }
    let raw: Vec<u32> = match reader.read_indices() {
        Some(it) => it.into_u32().collect(),
        None => (0..count as u32).collect(),
    };
    if let Some(&bad) = raw.iter().find(|&&i| i as usize >= count) {
        return Err(format!(
            "{label}: index {bad} is out of range ({count} vertices)"
        ));
    }
    let mut indices = triangulate(mode, &raw);
    if transform.determinant() < 0.0 {
        // A mirroring transform flips the winding; restore counter-clockwise fronts.
        for t in indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
    Ok(Some(Part {
        positions,
        normals,
        uvs,
        joints,
        weights,
        indices,
    }))
}

/// Triangle lists from lists, strips and fans (glTF winding rules).
fn triangulate(mode: Mode, raw: &[u32]) -> Vec<u32> {
    match mode {
        Mode::TriangleStrip => (0..raw.len().saturating_sub(2))
            .flat_map(|i| {
                if i % 2 == 0 {
                    [raw[i], raw[i + 1], raw[i + 2]]
                } else {
                    [raw[i + 1], raw[i], raw[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..raw.len().saturating_sub(1))
            .flat_map(|i| [raw[0], raw[i], raw[i + 1]])
            .collect(),
        _ => raw[..raw.len() / 3 * 3].to_vec(),
    }
}

/// Concatenate primitives into one mesh. An attribute survives only if every part has it.
fn merge(parts: Vec<Part>, name: String, warnings: &mut Vec<String>) -> Mesh {
    let all = |f: fn(&Part) -> bool| parts.iter().all(f);
    let (has_normals, has_uvs) = (all(|p| p.normals.is_some()), all(|p| p.uvs.is_some()));
    let has_skin = all(|p| p.joints.is_some() && p.weights.is_some());
    if !has_normals && parts.iter().any(|p| p.normals.is_some()) {
        warnings.push("some primitives have no NORMAL: normals are computed for all".into());
    }
    if !has_skin && parts.iter().any(|p| p.joints.is_some()) {
        warnings.push("some primitives are not skinned: skinning data is dropped".into());
    }
    let mut mesh = Mesh {
        name,
        normals: has_normals.then(Vec::new),
        uvs: has_uvs.then(Vec::new),
        joints: has_skin.then(Vec::new),
        weights: has_skin.then(Vec::new),
        ..Mesh::default()
    };
    for part in parts {
        let offset = mesh.positions.len() as u32;
        mesh.indices.extend(part.indices.iter().map(|i| i + offset));
        mesh.positions.extend(part.positions);
        if let (Some(all), Some(p)) = (&mut mesh.normals, part.normals) {
            all.extend(p);
        }
        if let (Some(all), Some(p)) = (&mut mesh.uvs, part.uvs) {
            all.extend(p);
        }
        if let (Some(all), Some(p)) = (&mut mesh.joints, part.joints) {
            all.extend(p);
        }
        if let (Some(all), Some(p)) = (&mut mesh.weights, part.weights) {
            all.extend(p);
        }
    }
    mesh
}
