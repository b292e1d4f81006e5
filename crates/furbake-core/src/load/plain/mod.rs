//! A shipped file's geometry, decoded for reading: the document's *plain twin*.
//!
//! Files that went through gltfpack or gltf-transform hold geometry the gltf crate's readers
//! cannot read as it is: meshopt-compressed buffer views (`EXT_meshopt_compression`,
//! `KHR_meshopt_compression`), Draco-compressed primitives (`KHR_draco_mesh_compression`) and
//! sparse accessors (one file each: `meshopt.rs`, `draco.rs`, `sparse.rs`). The twin is the same document with each of those decoded into one buffer
//! appended after the input's, and pointed at, so every reader after it (the loader, the rig,
//! `inspect`) reads plain accessors by their usual indices.
//!
//! Only readers see the twin. The input's own JSON and buffers are what the output carries
//! (`load/carry.rs`, `write/document.rs`), so nothing the user shipped is decompressed or grows.
//! `KHR_mesh_quantization` needs no twin: its integer accessors are decoded where they are read
//! (`document::read_floats`).

pub(crate) mod decompress;
pub(crate) mod draco;
pub(crate) mod meshopt;
pub(crate) mod sparse;

use gltf::json::accessor::ComponentType;
use serde_json::{json, Value};

use crate::format::Attribute;

/// The extensions whose data the twin decodes, so the twin no longer uses them.
pub const DECODED: [&str; 3] = [
    meshopt::EXTENSIONS[0],
    meshopt::EXTENSIONS[1],
    crate::format::KHR_DRACO_MESH_COMPRESSION,
];

fn list<'a>(json: &'a Value, key: &str) -> impl Iterator<Item = &'a Value> {
    json.get(key)
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
}

/// Whether `json` has anything the twin decodes.
pub fn needed(json: &Value) -> bool {
    let ext = |v: &Value, names: &[&str]| {
        v.get("extensions")
            .and_then(Value::as_object)
            .is_some_and(|e| names.iter().any(|n| e.contains_key(*n)))
    };
    list(json, "bufferViews").any(|v| ext(v, &meshopt::EXTENSIONS))
        || list(json, "textures")
            .any(|t| t.get("source").is_none() && image_extension_source(t).is_some())
        || list(json, "accessors").any(|a| a.get("sparse").is_some())
        || list(json, "meshes")
            .flat_map(|m| list(m, "primitives"))
            .any(|p| ext(p, &[crate::format::KHR_DRACO_MESH_COMPRESSION]))
}

/// The image an image extension gives a texture (`EXT_texture_webp`, `KHR_texture_basisu`).
fn image_extension_source(texture: &Value) -> Option<u64> {
    let ext = texture.get("extensions")?;
    [
        crate::format::EXT_TEXTURE_WEBP,
        crate::format::KHR_TEXTURE_BASISU,
    ]
    .iter()
    .find_map(|n| ext.get(*n)?.get("source")?.as_u64())
}

/// Whether buffer `b` is a meshopt fallback buffer with no bytes of its own, only the size the
/// decoded views would take. (A fallback buffer with a URI holds the uncompressed data for
/// loaders without meshopt: it is read and carried like any buffer.)
pub fn is_fallback(buffer: &Value) -> bool {
    buffer.get("uri").is_none() && marked_fallback(buffer)
}

/// Whether buffer `b` is marked a meshopt fallback buffer (`"fallback": true`), with bytes or
/// without.
pub(crate) fn marked_fallback(buffer: &Value) -> bool {
    meshopt::EXTENSIONS.iter().any(|n| {
        buffer
            .get("extensions")
            .and_then(|e| e.get(*n))
            .and_then(|e| e.get("fallback"))
            .and_then(Value::as_bool)
            == Some(true)
    })
}

/// The twin being built: its JSON and the decoded buffer, which becomes buffer `index`.
struct Builder<'a> {
    json: Value,
    input: &'a [Vec<u8>],
    decoded: Vec<u8>,
    index: usize,
}

impl Builder<'_> {
    /// The bytes of buffer view `v` as the twin has it so far.
    fn view(&self, v: usize) -> Result<&[u8], String> {
        let view = self
            .json
            .get("bufferViews")
            .and_then(|a| a.get(v))
            .ok_or_else(|| format!("buffer view {v} does not exist"))?;
        let b = view["buffer"].as_u64().unwrap_or(u64::MAX) as usize;
        let data = if b == self.index {
            &self.decoded[..]
        } else {
            self.input
                .get(b)
                .ok_or_else(|| format!("bufferViews[{v}] names buffer {b}, which does not exist"))?
        };
        let at = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let len = view["byteLength"].as_u64().unwrap_or(0) as usize;
        data.get(at..at.saturating_add(len)).ok_or_else(|| {
            format!("bufferViews[{v}] ({len} bytes at {at}) runs past the end of buffer {b}")
        })
    }

    /// Append `bytes` to the decoded buffer (4-aligned); where they start.
    fn append(&mut self, bytes: &[u8]) -> usize {
        let at = self.decoded.len().div_ceil(4) * 4;
        self.decoded.resize(at, 0);
        self.decoded.extend_from_slice(bytes);
        at
    }

    /// Append `bytes` as a new buffer view of the decoded buffer; its index.
    fn new_view(&mut self, bytes: &[u8]) -> usize {
        let at = self.append(bytes);
        let views = self.json["bufferViews"]
            .as_array_mut()
            .expect("made an array by twin");
        views.push(json!({"buffer": self.index, "byteOffset": at, "byteLength": bytes.len()}));
        views.len() - 1
    }
}

/// Decode primitive `p` of mesh `m` if Draco compresses it: its accessors point at the decoded
/// values (floats as glTF reads them, joints as u16, indices as u32), the extension is gone.
fn decode_draco(b: &mut Builder<'_>, m: usize, p: usize, max_bytes: u64) -> Result<(), String> {
    use crate::format::KHR_DRACO_MESH_COMPRESSION as DRACO;
    let what = format!("meshes[{m}].primitives[{p}]");
    let primitive = &b.json["meshes"][m]["primitives"][p];
    let Some(ext) = primitive.get("extensions").and_then(|e| e.get(DRACO)) else {
        return Ok(());
    };
    let view = ext["bufferView"]
        .as_u64()
        .ok_or_else(|| format!("{what}: {DRACO} has no bufferView"))? as usize;
    // Each attribute the extension names, with the accessor glTF reads it through.
    let mut wanted = Vec::new();
    let names = ext["attributes"].as_object().cloned().unwrap_or_default();
    for (semantic, id) in &names {
        let accessor = primitive["attributes"][semantic].as_u64().ok_or_else(|| {
            format!("{what}: {DRACO} names {semantic}, which the primitive does not have")
        })? as usize;
        let a = &b.json["accessors"][accessor];
        let component_type = match a["componentType"].as_u64() {
            Some(5120) => ComponentType::I8,
            Some(5121) => ComponentType::U8,
            Some(5122) => ComponentType::I16,
            Some(5123) => ComponentType::U16,
            Some(5125) => ComponentType::U32,
            Some(5126) => ComponentType::F32,
            other => {
                return Err(format!(
                    "{what}: accessors[{accessor}] has componentType {other:?}"
                ))
            }
        };
        let components = a["type"]
            .as_str()
            .and_then(sparse::components)
            .filter(|&n| n <= 4)
            .ok_or_else(|| {
                format!("{what}: accessors[{accessor}] is not a vector of 1 to 4 components")
            })?;
        let id = id
            .as_u64()
            .and_then(|i| u32::try_from(i).ok())
            .ok_or_else(|| format!("{what}: {DRACO} {semantic} has no attribute id"))?;
        wanted.push((
            semantic.clone(),
            accessor,
            id,
            components,
            component_type,
            a["normalized"].as_bool() == Some(true),
        ));
    }
    let indices = primitive["indices"].as_u64().map(|i| i as usize);
    let request: Vec<draco::Wanted> = wanted
        .iter()
        .map(
            |(semantic, _, id, components, component_type, normalized)| draco::Wanted {
                semantic,
                id: *id,
                components: *components,
                component_type: *component_type,
                normalized: *normalized,
            },
        )
        .collect();
    let bytes = b.view(view)?.to_vec();
    let decoded =
        draco::decode(&bytes, &request, max_bytes).map_err(|e| format!("{what} ({DRACO}): {e}"))?;
    for ((semantic, accessor, ..), attribute) in wanted.iter().zip(&decoded.attributes) {
        let count = attribute.values.len() / attribute.components.max(1);
        let (data, component_type): (Vec<u8>, u64) = if semantic.starts_with("JOINTS_") {
            // Joints are exact integers below 2^16 (glTF stores them as u8 or u16).
            let joints: Option<Vec<u8>> = attribute
                .values
                .iter()
                .map(|&v| {
                    (0.0..=65535.0)
                        .contains(&v)
                        .then(|| (v as u16).to_le_bytes())
                })
                .collect::<Option<Vec<_>>>()
                .map(|v| v.concat());
            let joints = joints.ok_or_else(|| format!("{what}: {semantic} decodes past 65535"))?;
            (joints, 5123)
        } else if semantic.starts_with("WEIGHTS_") {
            // Draco quantizes each weight alone, so a vertex's sum drifts from 1; glTF requires
            // 1, and the fur copies these weights: renormalize (a vertex of zeros stays zero).
            let mut w = attribute.values.clone();
            for v in w.chunks_mut(attribute.components.max(1)) {
                let sum: f32 = v.iter().sum();
                if sum > 0.0 {
                    v.iter_mut().for_each(|x| *x /= sum);
                }
            }
            (bytemuck::cast_slice(&w).to_vec(), 5126)
        } else {
            (bytemuck::cast_slice(&attribute.values).to_vec(), 5126)
        };
        let new_view = b.new_view(&data);
        let a = b.json["accessors"][*accessor]
            .as_object_mut()
            .ok_or_else(|| format!("{what}: accessors[{accessor}] is not an object"))?;
        a.insert("bufferView".into(), json!(new_view));
        a.insert("byteOffset".into(), json!(0));
        a.insert("componentType".into(), json!(component_type));
        a.insert("normalized".into(), json!(false));
        a.insert("count".into(), json!(count));
        if semantic == Attribute::Position.name() {
            // The bounds of the decoded positions (an integer accessor's were in its units).
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for v in attribute.values.chunks_exact(3) {
                for k in 0..3 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            a.insert("min".into(), json!(lo));
            a.insert("max".into(), json!(hi));
        }
    }
    let indices = indices.ok_or_else(|| format!("{what}: a {DRACO} primitive without indices"))?;
    let new_view = b.new_view(bytemuck::cast_slice(&decoded.indices));
    let a = b.json["accessors"][indices]
        .as_object_mut()
        .ok_or_else(|| format!("{what}: its indices accessor is not an object"))?;
    a.insert("bufferView".into(), json!(new_view));
    a.insert("byteOffset".into(), json!(0));
    a.insert("componentType".into(), json!(5125));
    a.insert("count".into(), json!(decoded.indices.len()));
    if let Some(e) = b.json["meshes"][m]["primitives"][p]["extensions"].as_object_mut() {
        e.remove(DRACO);
    }
    Ok(())
}

/// Decode every meshopt view of the twin into the decoded buffer, pointing the view at it and
/// dropping its extension (the twin and [`decompress`] share this: one decoder). Returns each
/// decoded view with the bytes its compressed data took in the file.
fn decode_meshopt(b: &mut Builder<'_>) -> Result<Vec<(usize, usize)>, String> {
    let mut decoded = Vec::new();
    let view_count = b.json["bufferViews"].as_array().map_or(0, Vec::len);
    for v in 0..view_count {
        let what = format!("bufferViews[{v}]");
        let Some(c) = meshopt::of_view(&b.json["bufferViews"][v], &what)? else {
            continue;
        };
        let declared = b.json["bufferViews"][v]["byteLength"].as_u64().unwrap_or(0) as usize;
        let source = b
            .input
            .get(c.buffer)
            .and_then(|d| d.get(c.byte_offset..c.byte_offset.saturating_add(c.byte_length)))
            .ok_or_else(|| {
                format!(
                    "{what}: its {} data ({} bytes at {} of buffer {}) is not in the buffer",
                    c.extension, c.byte_length, c.byte_offset, c.buffer
                )
            })?;
        let bytes = c.decode(source, &what)?;
        if bytes.len() != declared {
            return Err(format!(
                "{what}: decodes to {} bytes ({} × {}), but the view declares {declared}",
                bytes.len(),
                c.count,
                c.byte_stride
            ));
        }
        let at = b.append(&bytes);
        let view = &mut b.json["bufferViews"][v];
        view["buffer"] = json!(b.index);
        view["byteOffset"] = json!(at);
        if let Some(e) = view.get_mut("extensions").and_then(Value::as_object_mut) {
            e.remove(c.extension);
        }
        decoded.push((v, c.byte_length));
    }
    Ok(decoded)
}

/// The twin's record, in a decoded view's `extras`, of the bytes its compressed data took in
/// the file ([`encoded_bytes`] reads it back): a reader that reports what a file's bytes are
/// spent on counts those, not the decoded size. Only the twin has it; no file is written with it.
const ENCODED_BYTES_KEY: &str = "furbake_encoded_bytes";

/// The bytes a twin's view took in its file, compressed, if it was a meshopt view.
pub fn encoded_bytes(view: &gltf::buffer::View) -> Option<u64> {
    let extras = view.extras().as_ref()?;
    let value: Value = serde_json::from_str(extras.get()).ok()?;
    value.get(ENCODED_BYTES_KEY)?.as_u64()
}

/// The plain twin of `json`, whose buffers are `buffers` (the input's, a fallback buffer empty):
/// returns the twin's JSON and appends the decoded buffer to `buffers`. `max_bytes` bounds what
/// one Draco primitive may decode to (a small stream can declare gigabytes).
pub fn twin(json: &Value, buffers: &mut Vec<Vec<u8>>, max_bytes: u64) -> Result<Value, String> {
    let mut twin = json.clone();
    if !twin["bufferViews"].is_array() {
        twin["bufferViews"] = json!([]);
    }
    let mut b = Builder {
        json: twin,
        input: buffers,
        decoded: Vec::new(),
        index: buffers.len(),
    };

    // Compressed views first: sparse accessors and Draco data may lie in them.
    for (v, encoded) in decode_meshopt(&mut b)? {
        let view = &mut b.json["bufferViews"][v];
        match view.get_mut("extras") {
            None => view["extras"] = json!({ ENCODED_BYTES_KEY: encoded }),
            Some(Value::Object(extras)) => {
                extras.insert(ENCODED_BYTES_KEY.into(), json!(encoded));
            }
            // Extras that are not an object stay as they are: the size is then the decoded one.
            Some(_) => {}
        }
    }

    // Draco primitives: every accessor the extension names gets a view of its decoded values.
    let mesh_count = b.json["meshes"].as_array().map_or(0, Vec::len);
    for m in 0..mesh_count {
        let primitive_count = b.json["meshes"][m]["primitives"]
            .as_array()
            .map_or(0, Vec::len);
        for p in 0..primitive_count {
            decode_draco(&mut b, m, p, max_bytes)?;
        }
    }

    // Sparse accessors, made dense.
    let accessor_count = b.json["accessors"].as_array().map_or(0, Vec::len);
    for a in 0..accessor_count {
        if b.json["accessors"][a].get("sparse").is_none() {
            continue;
        }
        let what = format!("accessors[{a}]");
        let accessor = b.json["accessors"][a].clone();
        let base_stride = accessor["bufferView"].as_u64().and_then(|v| {
            b.json["bufferViews"][v as usize]["byteStride"]
                .as_u64()
                .map(|s| s as usize)
        });
        let dense = sparse::densify(&accessor, &|v| b.view(v), base_stride, &what)?;
        let view = b.new_view(&dense);
        let accessor = &mut b.json["accessors"][a];
        let object = accessor.as_object_mut().expect("an accessor is an object");
        object.remove("sparse");
        object.insert("bufferView".into(), json!(view));
        object.insert("byteOffset".into(), json!(0));
    }

    // A texture whose only image is an extension's (a WebP or KTX2 file with no PNG fallback)
    // reads that image as its source: glTF's readers need one.
    if let Some(textures) = b.json.get_mut("textures").and_then(Value::as_array_mut) {
        for t in textures.iter_mut() {
            if t.get("source").is_none() {
                if let Some(source) = image_extension_source(t) {
                    t["source"] = json!(source);
                }
            }
        }
    }

    // The decoded buffer, and the extensions the twin no longer uses.
    let len = b.decoded.len();
    let Builder {
        mut json, decoded, ..
    } = b;
    if len > 0 {
        if !json["buffers"].is_array() {
            json["buffers"] = json!([]);
        }
        json["buffers"]
            .as_array_mut()
            .expect("just made")
            .push(json!({"byteLength": len}));
    }
    for key in ["extensionsUsed", "extensionsRequired"] {
        if let Some(names) = json.get_mut(key).and_then(Value::as_array_mut) {
            names.retain(|n| !n.as_str().is_some_and(|n| DECODED.contains(&n)));
        }
    }
    if len > 0 {
        buffers.push(decoded);
    }
    Ok(json)
}
