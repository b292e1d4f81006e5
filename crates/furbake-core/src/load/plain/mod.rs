//! A shipped file's geometry, decoded for reading: the document's *plain twin*.
//!
//! Files that went through gltfpack or gltf-transform hold geometry the gltf crate's readers
//! cannot read as it is: meshopt-compressed buffer views (`EXT_meshopt_compression`,
//! `KHR_meshopt_compression`), Draco-compressed primitives (`KHR_draco_mesh_compression`) and
//! sparse accessors. The twin is the same document with each of those decoded into one buffer
//! appended after the input's, and pointed at, so every reader after it (the loader, the rig,
//! `inspect`) reads plain accessors by their usual indices.
//!
//! Only readers see the twin. The input's own JSON and buffers are what the output carries
//! (`load/carry.rs`, `write/document.rs`), so nothing the user shipped is decompressed or grows.
//! `KHR_mesh_quantization` needs no twin: its integer accessors are decoded where they are read
//! (`document::read_floats`).

pub mod meshopt;
pub mod sparse;

use serde_json::{json, Value};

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
        || list(json, "accessors").any(|a| a.get("sparse").is_some())
        || list(json, "meshes")
            .flat_map(|m| list(m, "primitives"))
            .any(|p| ext(p, &[crate::format::KHR_DRACO_MESH_COMPRESSION]))
}

/// Whether buffer `b` is a meshopt fallback buffer with no bytes of its own, only the size the
/// decoded views would take. (A fallback buffer with a URI holds the uncompressed data for
/// loaders without meshopt: it is read and carried like any buffer.)
pub fn is_fallback(buffer: &Value) -> bool {
    buffer.get("uri").is_none() && meshopt::EXTENSIONS.iter().any(|n| {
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

/// The plain twin of `json`, whose buffers are `buffers` (the input's, a fallback buffer empty):
/// returns the twin's JSON and appends the decoded buffer to `buffers`.
pub fn twin(json: &Value, buffers: &mut Vec<Vec<u8>>) -> Result<Value, String> {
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
