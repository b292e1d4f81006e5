//! GLB / glTF loading, stage by stage: the document and its buffers ([`super::document`]), the
//! carried document ([`super::carry`]: its JSON, buffers and images, written back whole), the
//! scene walk and the selection of the primitives that grow fur ([`scene`]), every one checked,
//! then read in its mesh's space ([`primitive`]), with its material's base colour
//! ([`texture`]) and, when skinned, its skin checked ([`super::rig`]).

mod primitive;
pub(crate) mod scene;
pub(crate) mod texture;

use std::collections::HashMap;
use std::path::Path;

use super::carry;
use super::document::{check_version, parse, read_buffers};
use super::options::{mib, LoadOptions, Loaded, Surface};
use crate::error::{Error, Result};

pub fn load_bytes(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<Loaded> {
    let bad = |message: String| Error::Gltf {
        path: path.into(),
        message,
    };
    let mut gltf = parse(bytes, path).map_err(bad)?;
    check_version(&gltf).map_err(bad)?;
    let json = carry::json_of(bytes).map_err(bad)?;
    carry::refuse_uncarried_extensions(&json).map_err(bad)?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let blob = gltf.blob.take();
    let (buffers, mut external_files) = read_buffers(
        &gltf,
        blob,
        base_dir,
        options.allow_outside,
        options.max_bytes,
    )
    .map_err(bad)?;
    let (images, image_files) =
        carry::read_images(&json, base_dir, options.allow_outside).map_err(bad)?;
    external_files.extend(image_files);

    let scene::Walk {
        jobs,
        roots,
        mut warnings,
        ..
    } = scene::walk(&gltf).map_err(bad)?;
    let jobs = scene::select(jobs, &options.selection).map_err(bad)?;

    // Check every accessor that will be read, and what reading them all will cost, before
    // reading anything: one small accessor shared by many primitives multiplies.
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

    // Each skin's joint count, checked once.
    let mut skins: HashMap<usize, usize> = HashMap::new();
    let mut surfaces = Vec::new();
    for job in &jobs {
        // Read in the mesh's own space: the fur primitive joins the same mesh.
        let Some(part) = primitive::read_primitive(
            &job.primitive,
            &buffers,
            glam::Mat4::IDENTITY,
            &job.label,
            &mut warnings,
        )
        .map_err(bad)?
        else {
            continue;
        };
        let texture = texture::base_colour_texture(
            &job.primitive,
            &gltf,
            &json,
            &buffers,
            base_dir,
            options.allow_outside,
            &mut warnings,
        );
        // Where the texture is sampled: its set, transformed (None: TEXCOORD_0 as it is).
        let mut colour_uvs = None;
        let texture = texture.and_then(|(t, sampling)| {
            if sampling.tex_coord == 0 && sampling.is_identity() {
                return Some(t);
            }
            match part.tex_coords(sampling.tex_coord) {
                Some(uvs) => {
                    colour_uvs = Some(uvs.iter().map(|&uv| sampling.apply(uv)).collect());
                    Some(t)
                }
                None => {
                    warnings.push(format!(
                        "{}: its base colour texture is read at TEXCOORD_{}, which it does not \
                         have (furbake reads sets 0 and 1); the fur takes the material's \
                         baseColorFactor only (the skin keeps the texture)",
                        job.label, sampling.tex_coord
                    ));
                    None
                }
            }
        });
        let mut mesh = part.into_mesh(job.mesh_name.clone());
        mesh.colour_uvs = colour_uvs;
        mesh.base_colour_texture = texture;
        let material = job.primitive.material();
        if material.index().is_some() {
            mesh.base_colour_factor = Some(material.pbr_metallic_roughness().base_color_factor());
            mesh.alpha_mode = match material.alpha_mode() {
                gltf::material::AlphaMode::Opaque => crate::mesh::AlphaMode::Opaque,
                gltf::material::AlphaMode::Mask => {
                    crate::mesh::AlphaMode::Mask(material.alpha_cutoff().unwrap_or(0.5))
                }
                gltf::material::AlphaMode::Blend => crate::mesh::AlphaMode::Blend,
            };
        }
        match job.skin {
            Some((node, skin)) if mesh.joints.is_some() && mesh.weights.is_some() => {
                let joints = match skins.get(&skin) {
                    Some(&n) => n,
                    None => {
                        let s = gltf
                            .skins()
                            .nth(skin)
                            .expect("skin index from the document");
                        let rig =
                            super::rig::read(&gltf, &buffers, node, &s, &roots, &mut warnings)
                                .map_err(bad)?;
                        skins.insert(skin, rig.joints.len());
                        mesh.rig = Some(rig);
                        skins[&skin]
                    }
                };
                let out_of_range = mesh
                    .joints
                    .iter()
                    .flatten()
                    .flatten()
                    .any(|&j| j as usize >= joints);
                if out_of_range {
                    return Err(bad(format!(
                        "{}: JOINTS_0 indexes past the skin's {joints} joints",
                        job.label
                    )));
                }
            }
            _ => {
                // Joints mean nothing without the node's skin: the fur does not need them.
                mesh.joints = None;
                mesh.weights = None;
            }
        }
        surfaces.push(Surface {
            mesh_index: job.mesh_index,
            primitive_index: job.primitive.index(),
            material: material.index(),
            transform: job.transform,
            label: job.label.clone(),
            mesh,
        });
    }
    if surfaces.is_empty() {
        return Err(bad(if options.selection == Default::default() {
            "no triangle primitives in the default scene: nothing to grow fur on".into()
        } else {
            "the selection (--mesh, --material, --exclude) leaves no triangle primitive to grow fur on".into()
        }));
    }
    Ok(Loaded {
        mesh: surfaces[0].mesh.clone(),
        carried: Some(carry::Carried {
            json,
            buffers,
            images,
        }),
        surfaces,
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
        assert_eq!(l.surfaces.len(), 1);
        assert!(l.carried.is_some());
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
