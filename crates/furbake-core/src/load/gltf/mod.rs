//! GLB / glTF loading, stage by stage: the document and its buffers ([`super::document`]), the
//! scene walk and mesh selection ([`scene`]), every primitive checked, then read and
//! triangulated ([`primitive`]), the base colour texture ([`texture`]) and the rig
//! ([`super::rig`]). Every triangle primitive of every wanted mesh reachable from the default
//! scene is merged into one mesh, node transforms applied.

mod primitive;
mod scene;
mod texture;

use std::path::Path;

use super::document::{check_version, parse, read_buffers};
use super::options::{mib, LoadOptions, Loaded};
use crate::error::{Error, Result};

pub fn load_bytes(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<Loaded> {
    let bad = |message: String| Error::Gltf {
        path: path.into(),
        message,
    };
    let mut gltf = parse(bytes, path).map_err(bad)?;
    check_version(&gltf).map_err(bad)?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let blob = gltf.blob.take();
    let (buffers, external_files) = read_buffers(
        &gltf,
        blob,
        base_dir,
        options.allow_outside,
        options.max_bytes,
    )
    .map_err(bad)?;

    let scene::Walk {
        jobs,
        names,
        roots,
        mut warnings,
    } = scene::walk(&gltf, options.mesh_name.as_deref()).map_err(bad)?;

    // Check every accessor that will be read, and what reading them all will cost, before
    // reading anything: one small accessor shared by many primitives or nodes multiplies.
    let mut estimate = primitive::Estimate::default();
    for job in &jobs {
        if primitive::is_triangles(job.primitive.mode()) {
            let cost =
                primitive::check_primitive(&job.primitive, &buffers, &job.label).map_err(bad)?;
            estimate.add(cost).map_err(bad)?;
        }
    }
    if estimate.bytes > options.max_bytes {
        return Err(bad(format!(
            "the meshes would take about {} MiB in memory once loaded ({} vertices, {} indices), \
             over the limit of {} MiB (--max-output); the baked output would be larger still",
            mib(estimate.bytes),
            estimate.vertices,
            estimate.indices,
            options.max_bytes >> 20
        )));
    }

    let mut parts = Vec::new();
    // (node, skin) of every part read from a skinned node, to decide whether the rig carries.
    let mut part_skins: Vec<Option<(usize, usize)>> = Vec::new();
    for job in &jobs {
        let part = primitive::read_primitive(
            &job.primitive,
            &buffers,
            job.transform,
            &job.label,
            &mut warnings,
        )
        .map_err(bad)?;
        if let Some(part) = part {
            parts.push(part);
            part_skins.push(job.skin);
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
    let mut mesh = primitive::merge(parts, name, &mut warnings);
    if let Some(job) = jobs.first() {
        mesh.base_colour_texture = texture::base_colour_texture(
            &job.primitive,
            &buffers,
            base_dir,
            options.allow_outside,
            &mut warnings,
        );
    }
    if mesh.joints.is_some() {
        // The rig carries only when every part is skinned by one and the same skin.
        let first = part_skins[0];
        let one_skin = part_skins
            .iter()
            .all(|p| p.map(|s| s.1) == first.map(|s| s.1));
        match first.filter(|_| one_skin) {
            Some((node, skin)) => {
                let skin = gltf
                    .skins()
                    .nth(skin)
                    .expect("skin index from the document");
                let rig = super::rig::read(&gltf, &buffers, node, &skin, &roots, &mut warnings)
                    .map_err(bad)?;
                let joints = rig.joints.len();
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
                mesh.rig = Some(rig);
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
    Ok(Loaded {
        mesh,
        warnings,
        external_files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::document::tests::triangle_scene;

    #[test]
    fn a_one_triangle_document_loads_into_one_triangle() {
        let json = triangle_scene("");
        let l = load_bytes(
            Path::new("/nonexistent/t.gltf"),
            json.as_bytes(),
            &LoadOptions::default(),
        )
        .unwrap();
        assert_eq!(l.mesh.name, "tri");
        assert_eq!(l.mesh.indices, [0, 1, 2]);
        assert!(l.mesh.uvs.is_none() && l.mesh.normals.is_none() && l.mesh.rig.is_none());
        assert!(l.warnings.is_empty() && l.external_files.is_empty());
    }

    #[test]
    fn errors_name_the_file() {
        let json = triangle_scene("").replace("\"2.0\"", "\"1.0\"");
        let e = load_bytes(
            Path::new("/x/old.gltf"),
            json.as_bytes(),
            &LoadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("/x/old.gltf: not a valid glTF/GLB file: glTF version 1.0"),
            "{e}"
        );
    }
}
