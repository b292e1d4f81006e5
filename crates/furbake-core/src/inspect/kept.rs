//! Whether a baked file keeps what its input had (format version 2: the input document is
//! carried whole): every node, mesh, primitive, material, texture, sampler, skin, animation,
//! camera and extension of the input, unchanged, and every accessor's and image's bytes equal.
//! [`kept`] lists what differs; an empty list means nothing was lost.

use std::path::Path;

use serde_json::Value;

use crate::error::{Error, Result};
use crate::load::{carry, plain};

/// A document's JSON, its plain twin's (`load::plain`: compressed and sparse data decoded, so
/// accessors compare by their decoded elements) and every buffer's bytes (the twin's).
struct Side {
    json: Value,
    plain: Value,
    buffers: Vec<Vec<u8>>,
    base: std::path::PathBuf,
}

fn side(path: &Path) -> Result<Side> {
    let bytes = std::fs::read(path).map_err(Error::io_in(path))?;
    let bad = Error::gltf_in(path);
    let json = carry::json_of(&bytes).map_err(bad)?;
    let (gltf, buffers) = crate::load::read_document(path)?;
    let plain = if plain::needed(&json) {
        // The twin the reader made: its document's JSON (accessors and views decoded).
        serde_json::to_value(gltf.document.as_json()).map_err(|e| bad(e.to_string()))?
    } else {
        json.clone()
    };
    Ok(Side {
        json,
        plain,
        buffers,
        base: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
    })
}

fn list<'a>(json: &'a Value, key: &str) -> &'a [Value] {
    json.get(key)
        .and_then(|v| v.as_array())
        .map_or(&[], Vec::as_slice)
}

/// The bytes of accessor `i`'s elements (stride removed), or why they cannot be read.
fn accessor_bytes(s: &Side, i: usize) -> std::result::Result<Vec<u8>, String> {
    let a = &list(&s.plain, "accessors")[i];
    let Some(view) = a.get("bufferView").and_then(Value::as_u64) else {
        return Ok(Vec::new()); // all zeros: the JSON comparison covers it
    };
    let v = list(&s.plain, "bufferViews")
        .get(view as usize)
        .ok_or("missing buffer view")?;
    let buffer = s
        .buffers
        .get(v["buffer"].as_u64().unwrap_or(0) as usize)
        .ok_or("missing buffer")?;
    let components = match a["type"].as_str().unwrap_or("") {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" | "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        _ => return Err("unknown accessor type".into()),
    };
    let size = match a["componentType"].as_u64().unwrap_or(0) {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    };
    let element = components * size;
    let stride = v
        .get("byteStride")
        .and_then(Value::as_u64)
        .map_or(element, |s| s as usize);
    let start = v["byteOffset"].as_u64().unwrap_or(0) as usize
        + a.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
    let count = a["count"].as_u64().unwrap_or(0) as usize;
    let mut out = Vec::with_capacity(count * element);
    for k in 0..count {
        let at = start + k * stride;
        out.extend_from_slice(
            buffer
                .get(at..at + element)
                .ok_or("accessor out of range")?,
        );
    }
    Ok(out)
}

/// Image `i`'s encoded bytes.
fn image_bytes(s: &Side, i: usize) -> std::result::Result<Vec<u8>, String> {
    let image = &list(&s.json, "images")[i];
    if let Some(view) = image.get("bufferView").and_then(Value::as_u64) {
        let v = &list(&s.json, "bufferViews")[view as usize];
        let buffer = &s.buffers[v["buffer"].as_u64().unwrap_or(0) as usize];
        let at = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        let len = v["byteLength"].as_u64().unwrap_or(0) as usize;
        return buffer
            .get(at..at + len)
            .map(<[u8]>::to_vec)
            .ok_or_else(|| "image view out of range".into());
    }
    let uri = image["uri"].as_str().ok_or("image has no data")?;
    match crate::load::uri::resolve(uri, &s.base, true)? {
        crate::load::uri::Resolved::Data(d) => Ok(d),
        crate::load::uri::Resolved::File(p) => {
            std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))
        }
    }
}

/// A JSON object without the keys that say where bytes live (they may move).
fn without(v: &Value, keys: &[&str]) -> Value {
    match v {
        Value::Object(o) => Value::Object(
            o.iter()
                .filter(|(k, _)| !keys.contains(&k.as_str()))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
        ),
        other => other.clone(),
    }
}

/// A buffer view without where its bytes, or its compressed bytes, live.
fn view_shape(view: &Value) -> Value {
    let mut shape = without(view, &["buffer", "byteOffset"]);
    for name in plain::meshopt::EXTENSIONS {
        if let Some(ext) = shape.get_mut("extensions").and_then(|e| e.get_mut(name)) {
            *ext = without(ext, &["buffer", "byteOffset"]);
        }
    }
    shape
}

/// What `output` lost or changed of `input`; empty when it keeps everything.
pub fn kept(input: &Path, output: &Path) -> Result<Vec<String>> {
    let (a, b) = (side(input)?, side(output)?);
    let mut lost = Vec::new();
    // Arrays whose input entries must come back unchanged, in the same places.
    for key in [
        "nodes",
        "scenes",
        "skins",
        "animations",
        "cameras",
        "samplers",
        "textures",
        "materials",
    ] {
        let (x, y) = (list(&a.json, key), list(&b.json, key));
        if y.len() < x.len() {
            lost.push(format!("{key}: {} of {} kept", y.len(), x.len()));
            continue;
        }
        for (i, (p, q)) in x.iter().zip(y).enumerate() {
            if p != q {
                lost.push(format!("{key}[{i}] changed"));
            }
        }
    }
    if a.json.get("scene") != b.json.get("scene") {
        lost.push("the default scene changed".into());
    }
    // Meshes: every input primitive comes first, unchanged; the mesh's extras may gain a record.
    let (x, y) = (list(&a.json, "meshes"), list(&b.json, "meshes"));
    if y.len() < x.len() {
        lost.push(format!("meshes: {} of {} kept", y.len(), x.len()));
    }
    for (i, (p, q)) in x.iter().zip(y).enumerate() {
        if without(p, &["primitives", "extras"]) != without(q, &["primitives", "extras"]) {
            lost.push(format!("meshes[{i}] changed"));
        }
        let (pp, qp) = (list(p, "primitives"), list(q, "primitives"));
        if qp.len() < pp.len() || pp.iter().zip(qp).any(|(r, s)| r != s) {
            lost.push(format!("meshes[{i}]: a primitive was lost or changed"));
        }
        if let Some(extras) = p.get("extras") {
            let kept_extras = q.get("extras").map(|e| without(e, &["furbake"]));
            if kept_extras.as_ref() != Some(&without(extras, &["furbake"])) {
                lost.push(format!("meshes[{i}]: extras changed"));
            }
        }
    }
    // Accessors: the same JSON and the same element bytes.
    let (x, y) = (list(&a.json, "accessors"), list(&b.json, "accessors"));
    if y.len() < x.len() {
        lost.push(format!("accessors: {} of {} kept", y.len(), x.len()));
    }
    for i in 0..x.len().min(y.len()) {
        if x[i] != y[i] {
            lost.push(format!("accessors[{i}] changed"));
            continue;
        }
        match (accessor_bytes(&a, i), accessor_bytes(&b, i)) {
            (Ok(p), Ok(q)) if p == q => {}
            (Ok(_), Ok(_)) => lost.push(format!("accessors[{i}]: its data changed")),
            (_, Err(e)) | (Err(e), _) => lost.push(format!("accessors[{i}]: {e}")),
        }
    }
    // Buffer views: the same shape (where they live may change, and where a meshopt view's
    // compressed data lives).
    let (x, y) = (list(&a.json, "bufferViews"), list(&b.json, "bufferViews"));
    for i in 0..x.len() {
        let same = y.get(i).is_some_and(|q| view_shape(&x[i]) == view_shape(q));
        if !same {
            lost.push(format!("bufferViews[{i}] lost or changed"));
        }
    }
    // Images: the same bytes, name and type.
    let (x, y) = (list(&a.json, "images"), list(&b.json, "images"));
    for i in 0..x.len() {
        let Some(q) = y.get(i) else {
            lost.push(format!("images[{i}] lost"));
            continue;
        };
        if x[i].get("name") != q.get("name") {
            lost.push(format!("images[{i}]: its name changed"));
        }
        match (image_bytes(&a, i), image_bytes(&b, i)) {
            (Ok(p), Ok(q)) if p == q => {}
            (Ok(_), Ok(_)) => lost.push(format!("images[{i}]: its bytes changed")),
            (_, Err(e)) | (Err(e), _) => lost.push(format!("images[{i}]: {e}")),
        }
    }
    // Extensions: every one used is still used; root extensions (lights, variants) unchanged.
    for key in ["extensionsUsed", "extensionsRequired"] {
        for e in list(&a.json, key) {
            if !list(&b.json, key).contains(e) {
                lost.push(format!("{key}: {e} dropped"));
            }
        }
    }
    if a.json.get("extensions") != b.json.get("extensions") {
        lost.push("the root extensions changed".into());
    }
    if a.json.get("extras") != b.json.get("extras") {
        lost.push("the root extras changed".into());
    }
    Ok(lost)
}
