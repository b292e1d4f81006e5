//! A meshopt-compressed file (`furbake bake --compress`, gltfpack) as the plain GLB it encodes,
//! for readers with no meshopt decoder (Bevy's glTF loader, Blender's importer).
//!
//! Only the meshopt views change: each is decoded (the twin's decoder, [`super::decode_meshopt`])
//! into the one buffer of a GLB, which also holds every other buffer's bytes; the fallback
//! buffers go and the extension leaves `extensionsUsed`/`extensionsRequired`. Every other JSON
//! value stays as it was, at its index (buffer views keep theirs, so accessors and images
//! still point at the right bytes); a `--compress` file's fur keeps its by-vertex numbering,
//! which its record states (`vertex_order`).

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::{list, meshopt, Builder};
use crate::load::carry::json_of;
use crate::load::document::{check_glb_header, resolve_buffers, BufferSource};

/// Why a file could not be decompressed; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum DecompressError {
    /// Decoded, the file would pass the bound the caller gave.
    #[error("{path}: decompressed, it would take {} MiB, over the limit of {} MiB", .bytes >> 20, .max_bytes >> 20)]
    TooLarge {
        path: PathBuf,
        bytes: u64,
        max_bytes: u64,
    },
    /// The file, or its compressed data, is not what glTF and the extension allow.
    #[error("{path}: cannot decompress: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// Whether a glTF's JSON uses meshopt compression (a view or the extension lists).
pub fn uses_meshopt(json: &Value) -> bool {
    let named = |key: &str| {
        list(json, key).any(|n| n.as_str().is_some_and(|n| meshopt::EXTENSIONS.contains(&n)))
    };
    list(json, "bufferViews").any(|v| {
        meshopt::EXTENSIONS
            .iter()
            .any(|n| v.get("extensions").and_then(|e| e.get(*n)).is_some())
    }) || named("extensionsUsed")
        || named("extensionsRequired")
}

/// Whether `bytes` (a GLB or glTF JSON) use meshopt compression; `false` for what is not glTF.
pub fn is_compressed(bytes: &[u8]) -> bool {
    json_of(bytes).is_ok_and(|j| uses_meshopt(&j))
}

/// The plain GLB that the glTF or GLB `bytes` encode: every `EXT_`/`KHR_meshopt_compression`
/// view decoded. A file without meshopt comes back as it is (borrowed). `path` names the file in
/// errors; `base_dir` is where its external buffers lie (`None`: a file with one is refused, as
/// for a reader of bytes with no folder). `max_bytes` bounds the output, checked from the
/// declared sizes before anything is decoded (a small stream can declare gigabytes).
pub fn decompress<'a>(
    bytes: &'a [u8],
    path: &Path,
    base_dir: Option<&Path>,
    max_bytes: u64,
) -> Result<Cow<'a, [u8]>, DecompressError> {
    let invalid = |message: String| DecompressError::Invalid {
        path: path.into(),
        message,
    };
    let too_large = |bytes: u64| DecompressError::TooLarge {
        path: path.into(),
        bytes,
        max_bytes,
    };
    let is_glb = bytes.starts_with(b"glTF");
    if is_glb {
        check_glb_header(bytes).map_err(invalid)?;
    }
    let mut json = json_of(bytes).map_err(invalid)?;
    if !uses_meshopt(&json) {
        return Ok(Cow::Borrowed(bytes));
    }

    // The bound, from what the buffers and views declare (8 bytes of alignment each).
    let buffer_json: Vec<Value> = list(&json, "buffers").cloned().collect();
    let declared = |v: &Value| v.get("byteLength").and_then(Value::as_u64).unwrap_or(0);
    // A fallback buffer is dropped: the decoded views replace what it stands for.
    let kept: u64 = buffer_json
        .iter()
        .filter(|b| !super::marked_fallback(b))
        .map(|b| declared(b).saturating_add(8))
        .sum();
    let decoded: u64 = list(&json, "bufferViews")
        .filter(|v| meshopt::of_view(v, "").ok().flatten().is_some())
        .map(|v| declared(v).saturating_add(4))
        .sum();
    let bound = kept
        .saturating_add(decoded)
        .saturating_add(json.to_string().len() as u64);
    if bound > max_bytes {
        return Err(too_large(bound));
    }

    // The input's buffers (a fallback one empty: it is never read).
    if base_dir.is_none() {
        for (i, b) in buffer_json.iter().enumerate() {
            match b.get("uri").and_then(Value::as_str) {
                Some(u) if !super::marked_fallback(b) && !u.starts_with("data:") => {
                    return Err(invalid(format!(
                        "buffer {i} is an external file ({u}), which this reader cannot open: \
                         bake to .glb"
                    )))
                }
                _ => {}
            }
        }
    }
    let blob = if is_glb {
        gltf::binary::Glb::from_slice(bytes)
            .map_err(|e| invalid(format!("GLB: {e}")))?
            .bin
            .map(Cow::into_owned)
    } else {
        None
    };
    let sources = buffer_json.iter().map(|b| {
        let fallback = super::marked_fallback(b);
        BufferSource {
            uri: (!fallback)
                .then(|| b.get("uri").and_then(Value::as_str).map(String::from))
                .flatten(),
            declared: declared(b),
            fallback,
        }
    });
    let (buffers, _) = resolve_buffers(
        sources,
        blob,
        base_dir.unwrap_or(Path::new(".")),
        false,
        max_bytes,
    )
    .map_err(invalid)?;

    // Decode the views into a buffer after the input's.
    let mut b = Builder {
        json: json.clone(),
        input: &buffers,
        decoded: Vec::new(),
        index: buffers.len(),
    };
    super::decode_meshopt(&mut b).map_err(invalid)?;
    let Builder {
        json: decoded_json,
        decoded,
        index: decoded_index,
        ..
    } = b;
    if let Some(views) = decoded_json.get("bufferViews") {
        json["bufferViews"] = views.clone();
    }

    // One buffer: every kept input buffer, 8-aligned (each accessor keeps its alignment),
    // then the decoded views.
    let mut bin = Vec::new();
    let mut base: Vec<Option<usize>> = Vec::new();
    for (i, data) in buffers.iter().enumerate() {
        if super::marked_fallback(&buffer_json[i]) {
            base.push(None);
            continue;
        }
        bin.resize(bin.len().div_ceil(8) * 8, 0);
        base.push(Some(bin.len()));
        bin.extend_from_slice(&data[..declared(&buffer_json[i]) as usize]);
    }
    bin.resize(bin.len().div_ceil(8) * 8, 0);
    base.push(Some(bin.len()));
    bin.extend_from_slice(&decoded);
    debug_assert_eq!(base.len(), decoded_index + 1);

    if let Some(views) = json["bufferViews"].as_array_mut() {
        for (v, view) in views.iter_mut().enumerate() {
            let buffer = view["buffer"].as_u64().unwrap_or(u64::MAX) as usize;
            let at = base.get(buffer).copied().flatten().ok_or_else(|| {
                invalid(if buffer < buffer_json.len() {
                    format!(
                        "bufferViews[{v}] lies in buffer {buffer}, a meshopt fallback buffer, \
                         but is not compressed"
                    )
                } else {
                    format!("bufferViews[{v}] names buffer {buffer}, which does not exist")
                })
            })?;
            let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
            view["buffer"] = json!(0);
            if at > 0 || view.get("byteOffset").is_some() {
                view["byteOffset"] = json!(offset + at);
            }
            let object = view.as_object_mut().expect("indexed as an object");
            if object
                .get("extensions")
                .and_then(Value::as_object)
                .is_some_and(|e| e.is_empty())
            {
                object.remove("extensions");
            }
        }
    }

    // The first kept buffer becomes the BIN chunk (its name and extras with it).
    let mut buffer = buffer_json
        .iter()
        .find(|b| !super::marked_fallback(b))
        .cloned()
        .unwrap_or_else(|| json!({}));
    if let Some(object) = buffer.as_object_mut() {
        object.remove("uri");
        object.insert("byteLength".into(), json!(bin.len()));
    }
    json["buffers"] = json!([buffer]);
    let object = json.as_object_mut().expect("json_of gives an object");
    for key in ["extensionsUsed", "extensionsRequired"] {
        if let Some(names) = object.get_mut(key).and_then(Value::as_array_mut) {
            names.retain(|n| !n.as_str().is_some_and(|n| meshopt::EXTENSIONS.contains(&n)));
            if names.is_empty() {
                object.remove(key);
            }
        }
    }

    let text = serde_json::to_vec(&json).map_err(|e| invalid(format!("glTF JSON: {e}")))?;
    let out = crate::format::glb_container(&text, bin);
    if out.len() as u64 > max_bytes {
        return Err(too_large(out.len() as u64));
    }
    Ok(Cow::Owned(out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{VertexOrder, GLB_MAX_BYTES};
    use crate::params::Shells;
    use crate::pipeline::{run, Input, Silent};
    use crate::BakeParams;

    /// The demo sphere baked with fins and LODs, as a GLB.
    fn demo(compress: bool, quantize: bool) -> Vec<u8> {
        let params = BakeParams {
            shells: Shells::Fixed(4),
            fins: true,
            lods: true,
            compress,
            quantize,
            ..BakeParams::default()
        };
        crate::write::glb_bytes(&run(Input::Demo, &params, &mut Silent).unwrap().scene)
    }

    /// Each element of accessor `a`, as its bytes.
    fn elements(g: &gltf::Gltf, a: usize) -> Vec<Vec<u8>> {
        let a = g.accessors().nth(a).unwrap();
        let view = a.view().unwrap();
        let bin = g.blob.as_ref().unwrap();
        let size = a.size();
        let stride = view.stride().unwrap_or(size);
        (0..a.count())
            .map(|i| {
                let at = view.offset() + a.offset() + i * stride;
                bin[at..at + size].to_vec()
            })
            .collect()
    }

    /// An index accessor's values.
    fn indices(g: &gltf::Gltf, a: usize) -> Vec<usize> {
        elements(g, a)
            .iter()
            .map(|e| match e.len() {
                2 => u16::from_le_bytes([e[0], e[1]]) as usize,
                4 => u32::from_le_bytes([e[0], e[1], e[2], e[3]]) as usize,
                n => panic!("an index of {n} bytes"),
            })
            .collect()
    }

    /// The accessors of the fur primitives: vertex data (with its base vertex and shell counts)
    /// and index lists (the primitive's and its LODs'), from the records.
    fn fur_accessors(json: &Value) -> (Vec<(usize, usize, usize)>, Vec<(usize, usize, usize)>) {
        let (mut vertex, mut index) = (Vec::new(), Vec::new());
        for mesh in list(json, "meshes") {
            let furbake = &mesh["extras"]["furbake"];
            let shells = furbake["shells"].as_u64().unwrap() as usize;
            for record in list(furbake, "primitives") {
                let base = record["base_vertex_count"].as_u64().unwrap() as usize;
                let p = &mesh["primitives"][record["fur"].as_u64().unwrap() as usize];
                let targets = list(p, "targets").flat_map(|t| t.as_object().unwrap().values());
                for a in p["attributes"].as_object().unwrap().values().chain(targets) {
                    vertex.push((a.as_u64().unwrap() as usize, base, shells));
                }
                let lods = list(record, "lods").map(|l| &l["accessor"]);
                for a in std::iter::once(&p["indices"]).chain(lods) {
                    index.push((a.as_u64().unwrap() as usize, base, shells));
                }
            }
        }
        (vertex, index)
    }

    #[test]
    fn a_compressed_bake_decodes_to_the_plain_bake_numbered_by_vertex() {
        let (plain, compressed) = (demo(false, false), demo(true, false));
        // The control: the gltf crate (Bevy's loader) refuses the compressed file as it is.
        assert!(gltf::Gltf::from_slice(&compressed).is_err());
        let out = decompress(&compressed, Path::new("demo.glb"), None, GLB_MAX_BYTES).unwrap();
        let out = out.into_owned();
        let (p, d) = (
            gltf::Gltf::from_slice(&plain).unwrap(),
            gltf::Gltf::from_slice(&out).expect("the gltf crate reads the decompressed file"),
        );
        let (pj, dj, cj) = (
            json_of(&plain).unwrap(),
            json_of(&out).unwrap(),
            json_of(&compressed).unwrap(),
        );
        assert_eq!(dj["buffers"].as_array().unwrap().len(), 1);
        assert!(!dj.to_string().contains("meshopt"), "{dj}");
        // Everything but where the bytes live is the compressed file's JSON, key for key.
        for (key, value) in cj.as_object().unwrap() {
            if ![
                "buffers",
                "bufferViews",
                "extensionsUsed",
                "extensionsRequired",
            ]
            .contains(&key.as_str())
            {
                assert_eq!(&dj[key], value, "{key}");
            }
        }
        assert_eq!(
            list(&dj, "bufferViews").count(),
            list(&cj, "bufferViews").count()
        );
        let record = &dj["meshes"][0]["extras"]["furbake"]["primitives"][0];
        assert_eq!(record["vertex_order"], "by_vertex");

        let (vertex, index) = fur_accessors(&dj);
        assert!(!vertex.is_empty() && index.len() > vertex.len() / 8);
        assert_eq!(p.accessors().count(), d.accessors().count());
        let order = VertexOrder::ByVertex;
        for a in 0..p.accessors().count() {
            if let Some(&(_, base, n)) = vertex.iter().find(|v| v.0 == a) {
                let (pe, de) = (elements(&p, a), elements(&d, a));
                assert_eq!(pe.len(), de.len());
                for (i, e) in pe.iter().enumerate() {
                    assert_eq!(
                        e,
                        &de[order.from_by_shell(i, base, n)],
                        "accessor {a} vertex {i}"
                    );
                }
            } else if let Some(&(_, base, n)) = index.iter().find(|v| v.0 == a) {
                let (pi, di) = (indices(&p, a), indices(&d, a));
                assert_eq!(pi.len(), di.len(), "accessor {a}");
                for (t, (pt, dt)) in pi.chunks(3).zip(di.chunks(3)).enumerate() {
                    let want: Vec<usize> = pt
                        .iter()
                        .map(|&i| order.from_by_shell(i, base, n))
                        .collect();
                    let rotations = [[0, 1, 2], [1, 2, 0], [2, 0, 1]];
                    assert!(
                        rotations
                            .iter()
                            .any(|r| r.iter().map(|&k| dt[k]).eq(want.iter().copied())),
                        "accessor {a} triangle {t}: {dt:?}, not a rotation of {want:?}"
                    );
                }
            } else {
                assert_eq!(elements(&p, a), elements(&d, a), "accessor {a}");
            }
        }
        assert_eq!(pj["accessors"], dj["accessors"]);
    }

    #[test]
    fn a_quantized_compressed_bake_decodes_to_a_file_the_gltf_crate_reads() {
        let input = demo(true, true);
        let out = decompress(&input, Path::new("q.glb"), None, GLB_MAX_BYTES).unwrap();
        let json = json_of(&out).unwrap();
        assert_eq!(json["extensionsRequired"], json!(["KHR_mesh_quantization"]));
        // The gltf crate knows no KHR_mesh_quantization; the rest validates.
        let mut root = gltf::Gltf::from_slice_without_validation(&out)
            .unwrap()
            .document
            .into_json();
        root.extensions_required.clear();
        gltf::json::validation::Validate::validate(
            &root,
            &root,
            gltf::json::Path::new,
            &mut |_, e| panic!("{e:?}"),
        );
    }

    #[test]
    fn a_file_without_meshopt_comes_back_unchanged() {
        let plain = demo(false, false);
        let out = decompress(&plain, Path::new("demo.glb"), None, GLB_MAX_BYTES).unwrap();
        assert!(matches!(out, Cow::Borrowed(b) if b == &plain[..]));
    }

    #[test]
    fn bad_input_and_the_bound_are_errors_naming_the_file() {
        let compressed = demo(true, false);
        let at = Path::new("dir/fur.glb");
        let e = decompress(&compressed, at, None, 1 << 10).unwrap_err();
        assert!(matches!(e, DecompressError::TooLarge { .. }), "{e}");
        assert!(e.to_string().starts_with("dir/fur.glb: "), "{e}");
        // Every compressed byte zeroed: the streams no longer decode.
        let mut json = json_of(&compressed).unwrap();
        let blob = gltf::Gltf::from_slice_without_validation(&compressed)
            .unwrap()
            .blob
            .unwrap();
        let mut broken = blob.clone();
        for v in list(&json, "bufferViews") {
            if let Some(c) = meshopt::of_view(v, "").unwrap() {
                broken[c.byte_offset..c.byte_offset + c.byte_length].fill(0xff);
            }
        }
        let text = serde_json::to_vec(&json).unwrap();
        let e = decompress(
            &crate::format::glb_container(&text, broken),
            at,
            None,
            GLB_MAX_BYTES,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("dir/fur.glb: cannot decompress: bufferViews["),
            "{e}"
        );
        // A view in a fallback buffer that is not compressed.
        let views = json["bufferViews"].as_array_mut().unwrap();
        let v = views
            .iter_mut()
            .find(|v| v.get("extensions").is_some())
            .unwrap();
        v.as_object_mut().unwrap().remove("extensions");
        let text = serde_json::to_vec(&json).unwrap();
        let e = decompress(
            &crate::format::glb_container(&text, blob),
            at,
            None,
            GLB_MAX_BYTES,
        )
        .unwrap_err();
        assert!(e.to_string().contains("a meshopt fallback buffer"), "{e}");
        let e = decompress(b"not json", at, None, GLB_MAX_BYTES).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("dir/fur.glb: cannot decompress: glTF JSON"),
            "{e}"
        );
    }
}
