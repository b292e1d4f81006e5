//! The input document, carried whole (format version 2): its JSON as parsed (every field,
//! extension and extra, including those the gltf crate does not model), its buffers, and the
//! bytes of every image that lives outside the buffers (a file or a data URI). The writer
//! (`write/document.rs`) appends the fur to it and changes nothing else but where the bytes
//! live.

use std::path::Path;

use super::uri;
use crate::format::Attribute;

/// Largest carried image file.
const MAX_IMAGE_BYTES: u64 = 256 << 20;

pub use super::options::{Carried, CarriedImage};

/// The JSON of a glTF or GLB file's bytes (already checked by `document::parse`).
pub fn json_of(bytes: &[u8]) -> Result<serde_json::Value, String> {
    let json = if bytes.starts_with(b"glTF") {
        let len = bytes
            .get(12..16)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .ok_or("GLB shorter than its header")?;
        bytes
            .get(20..20 + len)
            .ok_or("GLB JSON chunk is cut short")?
    } else {
        bytes
    };
    let value: serde_json::Value =
        serde_json::from_slice(json).map_err(|e| format!("glTF JSON: {e}"))?;
    if !value.is_object() {
        return Err("glTF JSON is not an object".into());
    }
    Ok(value)
}

/// Read every image that is not a buffer view. A file image must stay inside the input's
/// folder (unless `allow_outside`); an unreadable one is refused, since the output could not
/// carry it.
pub fn read_images(
    json: &serde_json::Value,
    base_dir: &Path,
    allow_outside: bool,
) -> Result<(Vec<Option<CarriedImage>>, Vec<std::path::PathBuf>), String> {
    let mut out = Vec::new();
    let mut files = Vec::new();
    let images = json.get("images").and_then(|i| i.as_array());
    for (index, image) in images.into_iter().flatten().enumerate() {
        let Some(u) = image.get("uri").and_then(|u| u.as_str()) else {
            out.push(None);
            continue;
        };
        let what = format!("image {index}");
        let resolved =
            uri::resolve(u, base_dir, allow_outside).map_err(|e| format!("{what}: {e}"))?;
        let (bytes, file_name) = match resolved {
            uri::Resolved::Data(d) => (d, String::new()),
            uri::Resolved::File(p) => {
                if !allow_outside {
                    uri::check_confined(&p, base_dir).map_err(|e| format!("{what}: {e}"))?;
                }
                let d = super::options::read_external(&p, MAX_IMAGE_BYTES)
                    .map_err(|e| format!("{what}: {e}"))?;
                let name = p
                    .file_name()
                    .and_then(|n| n.to_str())
                    .unwrap_or("image")
                    .to_string();
                files.push(p);
                (d, name)
            }
        };
        let mime_type = image
            .get("mimeType")
            .and_then(|m| m.as_str())
            .map(String::from)
            .or_else(|| sniff_mime(&bytes).map(String::from))
            .ok_or_else(|| {
                format!("{what} ({u}) has no mimeType and is neither PNG, JPEG nor WebP")
            })?;
        out.push(Some(CarriedImage {
            bytes,
            mime_type,
            file_name,
        }));
    }
    Ok((out, files))
}

/// The MIME type an image's first bytes show.
pub fn sniff_mime(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else if bytes.len() >= 12 && &bytes[0..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
        Some("image/webp")
    } else {
        None
    }
}

/// The document a mesh that came without one (OBJ, the demo, a mesh in memory) is carried
/// in: one node, one mesh, one primitive (POSITION, NORMAL, TEXCOORD_0 when it has UVs) and one
/// material: the mesh's base colour factor (white without one) and, with UVs, its base colour
/// texture as an embedded image. Skinning is not written (a mesh in memory has no skin to
/// carry).
pub fn of_mesh(mesh: &crate::mesh::Mesh) -> Carried {
    use serde_json::json;
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push = |bytes: &[u8], target: Option<u32>| {
        let offset = bin.len();
        bin.extend_from_slice(bytes);
        bin.resize(bin.len().div_ceil(4) * 4, 0);
        let mut view = json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        views.push(view);
        views.len() - 1
    };
    const ARRAY_BUFFER: u32 = 34962;
    const ELEMENT_ARRAY_BUFFER: u32 = 34963;
    let (lo, hi) = mesh.bounds();
    let count = mesh.vertex_count();
    let mut accessors = vec![json!({
        "bufferView": push(bytemuck::cast_slice(&mesh.positions), Some(ARRAY_BUFFER)),
        "componentType": 5126, "count": count, "type": "VEC3",
        "min": lo.to_array(), "max": hi.to_array()
    })];
    let mut attributes = serde_json::Map::new();
    attributes.insert(Attribute::Position.name().into(), json!(0));
    if let Some(n) = &mesh.normals {
        accessors.push(json!({
            "bufferView": push(bytemuck::cast_slice(n), Some(ARRAY_BUFFER)),
            "componentType": 5126, "count": count, "type": "VEC3"
        }));
        attributes.insert(Attribute::Normal.name().into(), json!(accessors.len() - 1));
    }
    if let Some(uv) = &mesh.uvs {
        accessors.push(json!({
            "bufferView": push(bytemuck::cast_slice(uv), Some(ARRAY_BUFFER)),
            "componentType": 5126, "count": count, "type": "VEC2"
        }));
        attributes.insert(
            Attribute::Texcoord0.name().into(),
            json!(accessors.len() - 1),
        );
    }
    let (indices, component) = if count <= crate::format::MAX_U16_INDEXED_VERTICES {
        let small: Vec<u16> = mesh.indices.iter().map(|&i| i as u16).collect();
        (
            push(bytemuck::cast_slice(&small), Some(ELEMENT_ARRAY_BUFFER)),
            5123,
        )
    } else {
        (
            push(
                bytemuck::cast_slice(&mesh.indices),
                Some(ELEMENT_ARRAY_BUFFER),
            ),
            5125,
        )
    };
    accessors.push(json!({
        "bufferView": indices, "componentType": component,
        "count": mesh.indices.len(), "type": "SCALAR"
    }));
    let texture = mesh
        .base_colour_texture
        .as_ref()
        .filter(|_| mesh.uvs.is_some())
        .map(|t| (push(&t.bytes, None), t.mime_type.clone()));
    let factor = mesh.base_colour_factor.unwrap_or([1.0; 4]);
    let mut pbr = json!({"baseColorFactor": factor, "metallicFactor": 0.0, "roughnessFactor": 0.6});
    if texture.is_some() {
        pbr["baseColorTexture"] = json!({"index": 0});
    }
    let name = if mesh.name.is_empty() {
        "mesh"
    } else {
        mesh.name.as_str()
    };
    let json = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": name}],
        "meshes": [{"name": name, "primitives": [{
            "attributes": attributes, "indices": accessors.len() - 1, "material": 0, "mode": 4
        }]}],
        "materials": [{"name": format!("{name}_skin"), "pbrMetallicRoughness": pbr}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    let mut json = json;
    if let Some((view, mime)) = texture {
        json["images"] = json!([{"bufferView": view, "mimeType": mime, "name": "base_colour"}]);
        json["samplers"] =
            json!([{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}]);
        json["textures"] = json!([{"source": 0, "sampler": 0}]);
    }
    Carried {
        json,
        buffers: vec![bin],
        images: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glb_json_is_the_first_chunk() {
        let json = br#"{"asset":{"version":"2.0"}}  "#;
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend(((20 + json.len()) as u32).to_le_bytes());
        glb.extend((json.len() as u32).to_le_bytes());
        glb.extend(b"JSON");
        glb.extend(json);
        assert_eq!(json_of(&glb).unwrap()["asset"]["version"], "2.0");
        assert!(json_of(b"[1]").is_err());
    }

    #[test]
    fn data_uri_images_are_read_and_their_type_sniffed() {
        let png = b"\x89PNG\r\n\x1a\nrest";
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::encode(png)
        );
        let json = serde_json::json!({"images": [{"uri": uri}, {"bufferView": 0, "mimeType": "image/png"}]});
        let (images, files) = read_images(&json, Path::new("/nonexistent"), false).unwrap();
        let first = images[0].as_ref().unwrap();
        assert_eq!(
            (first.bytes.as_slice(), first.mime_type.as_str()),
            (&png[..], "image/png")
        );
        assert!(images[1].is_none() && files.is_empty());
    }
}
