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
use super::document::{check_version, read_gltf};
use super::options::{mib, LoadOptions, Loaded, Surface};
use crate::error::{Error, Result};

pub fn load_bytes(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<Loaded> {
    let bad = Error::gltf_in(path);
    let base_dir = path.parent().unwrap_or(Path::new("."));
    // The document read is the plain twin of a compressed file (load/plain): the input's
    // buffers, then the decoded one, which the output does not carry.
    let (gltf, mut buffers, mut external_files) = read_gltf(
        bytes,
        path,
        base_dir,
        options.allow_outside,
        options.max_bytes,
    )
    .map_err(bad)?;
    check_version(&gltf).map_err(bad)?;
    let json = carry::json_of(bytes).map_err(bad)?;
    let carried_buffers = json
        .get("buffers")
        .and_then(serde_json::Value::as_array)
        .map_or(0, Vec::len);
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
    let quantized = primitive::uses_quantization(&gltf);
    for job in &jobs {
        if primitive::is_triangles(job.primitive.mode()) {
            let cost = primitive::check_primitive(&job.primitive, &buffers, quantized, &job.label)
                .map_err(bad)?;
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
    // Each skin read once: its joint count and where it puts its mesh at rest.
    let mut skins: HashMap<usize, (usize, glam::Mat4)> = HashMap::new();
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
        let mut transform = job.transform;
        match job.skin {
            Some((node, skin)) if mesh.joints.is_some() && mesh.weights.is_some() => {
                let (joints, rest) = match skins.get(&skin) {
                    Some(&n) => n,
                    None => {
                        let s = gltf
                            .skins()
                            .nth(skin)
                            .expect("skin index from the document");
                        let rig =
                            super::rig::read(&gltf, &buffers, node, &s, &roots, &mut warnings)
                                .map_err(bad)?;
                        skins.insert(skin, (rig.joints.len(), rig.rest_transform()));
                        mesh.rig = Some(rig);
                        skins[&skin]
                    }
                };
                transform = rest;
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
            transform,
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
    buffers.truncate(carried_buffers);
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

    /// A one-triangle document around `bin` (a data-URI buffer) and the JSON arrays given.
    fn shipped(bin: &[u8], more_buffers: &str, views: &str, accessors: &str, ext: &str) -> String {
        format!(
            r#"{{"asset": {{"version": "2.0"}}, {ext}
            "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
            "meshes": [{{"name": "tri", "primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
            "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}} {more_buffers}],
            "bufferViews": [{views}], "accessors": [{accessors}]}}"#,
            len = bin.len(),
            b64 = base64::encode(bin)
        )
    }

    fn load_json(json: &str) -> Loaded {
        load_bytes(
            Path::new("/nonexistent/t.gltf"),
            json.as_bytes(),
            &LoadOptions::default(),
        )
        .unwrap()
    }

    fn floats(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|f| f.to_le_bytes()).collect()
    }

    const INDICES: &str =
        r#"{"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}"#;

    #[test]
    fn a_sparse_position_accessor_is_read_dense() {
        // Base positions, indices (padded to 4), one sparse index (u8, padded), one value.
        let mut bin = floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        bin.extend([0, 0, 1, 0, 2, 0, 0, 0]);
        bin.extend([2, 0, 0, 0]);
        bin.extend(floats(&[0.0, 2.0, 0.0]));
        let views = r#"{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6},
            {"buffer": 0, "byteOffset": 44, "byteLength": 1}, {"buffer": 0, "byteOffset": 48, "byteLength": 12}"#;
        let sparse = r#""sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 3}}"#;
        for base in [r#""bufferView": 0,"#, ""] {
            let accessors = format!(
                r#"{{{base} "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,2,0], {sparse}}}, {INDICES}"#
            );
            let l = load_json(&shipped(&bin, "", views, &accessors, ""));
            let p = &l.mesh.positions;
            let first = if base.is_empty() {
                [0.0; 3]
            } else {
                [1.0, 0.0, 0.0]
            };
            assert_eq!(p[1].to_array(), first, "{base:?}");
            assert_eq!(p[2].to_array(), [0.0, 2.0, 0.0], "{base:?}");
            // The carried document is the input's: still sparse.
            let carried = l.carried.unwrap();
            assert!(carried.json["accessors"][0].get("sparse").is_some());
            assert_eq!(carried.buffers.len(), 1);
        }
    }

    #[test]
    fn quantized_positions_and_normals_are_decoded() {
        // KHR_mesh_quantization: positions as normalized shorts, normals as normalized bytes.
        let mut bin = Vec::new();
        for p in [[0i16, 0, 0], [32767, 0, 0], [0, 32767, 0]] {
            for c in p {
                bin.extend(c.to_le_bytes());
            }
            bin.extend([0, 0]); // 4-byte aligned elements (stride 8)
        }
        bin.extend([0, 0, 1, 0, 2, 0, 0, 0]);
        for _ in 0..3 {
            bin.extend([0u8, 0, 127, 0]);
        }
        let views = r#"{"buffer": 0, "byteLength": 24, "byteStride": 8}, {"buffer": 0, "byteOffset": 24, "byteLength": 6},
            {"buffer": 0, "byteOffset": 32, "byteLength": 12, "byteStride": 4}"#;
        let accessors = format!(
            r#"{{"bufferView": 0, "componentType": 5122, "normalized": true, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [32767,32767,0]}},
            {INDICES}, {{"bufferView": 2, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3"}}"#
        );
        let json = shipped(
            &bin,
            "",
            views,
            &accessors,
            r#""extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"],"#,
        )
        .replace(r#""POSITION": 0}"#, r#""POSITION": 0, "NORMAL": 2}"#);
        let l = load_json(&json);
        assert_eq!(l.mesh.positions[1].to_array(), [1.0, 0.0, 0.0]);
        assert_eq!(
            l.mesh.normals.as_ref().unwrap()[0].to_array(),
            [0.0, 0.0, 1.0]
        );
    }

    #[test]
    fn meshopt_compressed_views_are_decoded_and_carried_compressed() {
        let positions: Vec<[f32; 3]> = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mut bin = ::meshopt::encode_vertex_buffer(&positions).unwrap();
        let len = bin.len();
        bin.resize(len.div_ceil(4) * 4, 0);
        let at = bin.len();
        bin.extend([0, 0, 1, 0, 2, 0, 0, 0]);
        let views = format!(
            r#"{{"buffer": 1, "byteLength": 36, "byteStride": 12, "extensions": {{"EXT_meshopt_compression":
                {{"buffer": 0, "byteLength": {len}, "byteStride": 12, "count": 3, "mode": "ATTRIBUTES"}}}}}},
            {{"buffer": 0, "byteOffset": {at}, "byteLength": 6}}"#
        );
        let accessors = format!(
            r#"{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}}, {INDICES}"#
        );
        let fallback = r#", {"byteLength": 36, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}"#;
        let ext = r#""extensionsUsed": ["EXT_meshopt_compression"], "extensionsRequired": ["EXT_meshopt_compression"],"#;
        let l = load_json(&shipped(&bin, fallback, &views, &accessors, ext));
        let p: Vec<[f32; 3]> = l.mesh.positions.iter().map(|p| p.to_array()).collect();
        assert_eq!(p, positions);
        // Carried as it came: the compressed bytes and an empty fallback buffer, no decoded one.
        let carried = l.carried.unwrap();
        assert_eq!(carried.buffers.len(), 2);
        assert_eq!(carried.buffers[0].len(), bin.len());
        assert!(carried.buffers[1].is_empty());
        // A broken stream is an error naming the view and the extension.
        bin[1] ^= 0xff;
        bin[2] ^= 0xff;
        let e = load_bytes(
            Path::new("/x/t.gltf"),
            shipped(&bin[..4], fallback, &views, &accessors, ext).as_bytes(),
            &LoadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("/x/t.gltf")
                && e.contains("bufferViews[0]")
                && e.contains("EXT_meshopt_compression"),
            "{e}"
        );
    }
}
