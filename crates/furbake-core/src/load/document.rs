//! A glTF document and its buffers, read the guarded way: the GLB container checked before the
//! gltf crate sees it, every buffer resolved and checked against its declared length, every
//! accessor checked before a reader touches it (the gltf crate's readers panic on what these
//! refuse; all found by fuzzing). Shared by the mesh loader ([`super::gltf`]), the rig reader
//! ([`super::rig`]) and the readers of baked files ([`read_document`], `inspect`).

use std::path::{Path, PathBuf};

use gltf::accessor::{DataType, Dimensions};

use super::options::{mib, read_external};
use super::uri;
use crate::error::{Error, Result};
use crate::format::GLB_MAX_BYTES;

/// Parse a glTF/GLB and its buffers the guarded way the loader does (fuzzed parser, URIs
/// confined to the file's folder), for readers of baked files.
pub fn read_document(path: &Path) -> Result<(gltf::Gltf, Vec<Vec<u8>>)> {
    let bytes = std::fs::read(path).map_err(Error::io_in(path))?;
    let bad = Error::gltf_in(path);
    let base = path.parent().unwrap_or(Path::new("."));
    if super::carry::json_of(&bytes).is_ok_and(|j| super::plain::needed(&j)) {
        let (gltf, buffers, _) =
            read_gltf(&bytes, path, base, false, GLB_MAX_BYTES).map_err(bad)?;
        return Ok((gltf, buffers));
    }
    // A GLB's BIN chunk becomes the blob in place (one copy of a large file in memory).
    let mut document = parse_owned(bytes, path).map_err(bad)?;
    let blob = document.blob.take();
    let (buffers, _) = read_buffers(&document, blob, base, false, GLB_MAX_BYTES).map_err(bad)?;
    Ok((document, buffers))
}

/// Parse and validate a glTF or GLB, guarding the gltf crate against the inputs it panics on
/// (both found by fuzzing). `path` only picks the message for a file that is neither.
pub fn parse(bytes: &[u8], path: &Path) -> std::result::Result<gltf::Gltf, String> {
    let is_glb = bytes.starts_with(b"glTF");
    if is_glb {
        check_glb_header(bytes)?;
    }
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| describe(e, is_glb, path))?;
    Ok(gltf::Gltf {
        document: checked(document, is_glb, path)?,
        blob,
    })
}

/// [`parse`] of bytes it may keep: a GLB's BIN chunk becomes the blob where it lies in
/// `bytes` (the bytes before it moved out), where the gltf crate would copy it.
fn parse_owned(mut bytes: Vec<u8>, path: &Path) -> std::result::Result<gltf::Gltf, String> {
    if !bytes.starts_with(b"glTF") {
        return parse(&bytes, path);
    }
    check_glb_header(&bytes)?;
    // What gltf::Gltf::from_slice_without_validation does with a GLB, less the copy.
    let (root, bin) = {
        let glb = gltf::binary::Glb::from_slice(&bytes).map_err(|e| describe(e, true, path))?;
        let root: gltf::json::Root = gltf::json::deserialize::from_slice(&glb.json)
            .map_err(|e| describe(e.into(), true, path))?;
        let bin = glb
            .bin
            .as_deref()
            .map(|b| (b.as_ptr() as usize - bytes.as_ptr() as usize, b.len()));
        (root, bin)
    };
    let document = gltf::Document::from_json_without_validation(root);
    let blob = bin.map(|(start, len)| {
        bytes.truncate(start + len);
        bytes.drain(..start);
        bytes
    });
    Ok(gltf::Gltf {
        document: checked(document, true, path)?,
        blob,
    })
}

/// The gltf crate's error as furbake words it.
fn describe(e: gltf::Error, is_glb: bool, path: &Path) -> String {
    match e {
        gltf::Error::Binary(e) => format!("broken GLB container: {e}"),
        _ if !is_glb
            && path
                .extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("glb")) =>
        {
            format!(
                "no GLB header (the file does not start with 'glTF') and not glTF JSON either: {e}"
            )
        }
        e => e.to_string(),
    }
}

/// The guards before the gltf crate's validation, then the validation.
pub(super) fn checked(
    document: gltf::Document,
    is_glb: bool,
    path: &Path,
) -> std::result::Result<gltf::Document, String> {
    let mut root = document.into_json();
    check_position_indices(&root)?;
    check_images_and_cameras(&root)?;
    // The gltf crate refuses required extensions it does not know. furbake reads these itself:
    // quantized accessors where they are read (`read_floats`), compressed geometry through the
    // plain twin (`super::plain`, which has already decoded it when these reach here), and the
    // textures where they are sampled (`gltf/texture.rs`); the output carries them all.
    root.extensions_required
        .retain(|e| !READ_BY_FURBAKE.contains(&e.as_str()));
    gltf::Document::from_json(root).map_err(|e| describe(e, is_glb, path))
}

/// Required extensions furbake reads itself (so the gltf crate need not).
const READ_BY_FURBAKE: [&str; 7] = [
    crate::format::KHR_MESH_QUANTIZATION,
    super::plain::DECODED[0],
    super::plain::DECODED[1],
    super::plain::DECODED[2],
    crate::format::EXT_TEXTURE_WEBP,
    crate::format::KHR_TEXTURE_BASISU,
    "KHR_texture_transform",
];

/// A glTF component type's value as f32 by the glTF rules: floats as they are, normalized
/// integers to [0, 1] or [-1, 1] (KHR_mesh_quantization; colours, UVs and weights in core
/// glTF), plain integers as their value. `b` holds one component.
pub fn component_f32(data_type: DataType, normalized: bool, b: &[u8]) -> f32 {
    match (data_type, normalized) {
        (DataType::F32, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        (DataType::I8, true) => (b[0] as i8 as f32 / 127.0).max(-1.0),
        (DataType::U8, true) => b[0] as f32 / 255.0,
        (DataType::I16, true) => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
        (DataType::U16, true) => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
        (DataType::I8, false) => b[0] as i8 as f32,
        (DataType::U8, false) => b[0] as f32,
        (DataType::I16, false) => i16::from_le_bytes([b[0], b[1]]) as f32,
        (DataType::U16, false) => u16::from_le_bytes([b[0], b[1]]) as f32,
        (DataType::U32, _) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
    }
}

/// An accessor's elements as f32 components, whatever its storage ([`component_f32`]), from its
/// view's bytes `data` (already checked by [`check_accessor`]) and the view's stride.
pub fn read_floats<const N: usize>(
    accessor: &gltf::Accessor,
    data: &[u8],
    stride: usize,
) -> Vec<[f32; N]> {
    let size = accessor.data_type().size();
    let (data_type, normalized) = (accessor.data_type(), accessor.normalized());
    let (first, count) = (accessor.offset(), accessor.count());
    if data_type == DataType::F32 && stride == 4 * N {
        // Tightly packed floats, the common case: element by element without the dispatch.
        data[first..first + count * stride]
            .chunks_exact(stride)
            .map(|e| {
                std::array::from_fn(|c| {
                    f32::from_le_bytes([e[4 * c], e[4 * c + 1], e[4 * c + 2], e[4 * c + 3]])
                })
            })
            .collect()
    } else {
        (0..count)
            .map(|i| {
                let e = first + i * stride;
                std::array::from_fn(|c| {
                    component_f32(
                        data_type,
                        normalized,
                        &data[e + c * size..e + (c + 1) * size],
                    )
                })
            })
            .collect()
    }
}

/// [`read_floats`] of an accessor in whole buffers.
pub fn read_floats_in<const N: usize>(
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
) -> std::result::Result<Vec<[f32; N]>, String> {
    let view = accessor
        .view()
        .ok_or_else(|| format!("accessor {} has no buffer view", accessor.index()))?;
    let buffer = buffers
        .get(view.buffer().index())
        .ok_or_else(|| format!("accessor {}: its buffer is missing", accessor.index()))?;
    let data = &buffer[view.offset()..view.offset() + view.length()];
    Ok(read_floats(
        accessor,
        data,
        view.stride().unwrap_or(accessor.size()),
    ))
}

/// furbake reads glTF 2.x.
pub fn check_version(gltf: &gltf::Gltf) -> std::result::Result<(), String> {
    let version = &gltf.document.as_json().asset.version;
    if version.split('.').next() != Some("2") {
        return Err(format!("glTF version {version}; furbake reads glTF 2.x"));
    }
    Ok(())
}

/// gltf-json's validation indexes `accessors` with every POSITION index before checking it.
fn check_position_indices(root: &gltf::json::Root) -> std::result::Result<(), String> {
    use gltf::json::validation::Checked;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive
                .attributes
                .get(&Checked::Valid(gltf::json::mesh::Semantic::Positions));
            if let Some(index) = position.filter(|i| i.value() >= root.accessors.len()) {
                return Err(format!(
                    "invalid glTF: meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: accessor {} does not exist ({} accessors)",
                    index.value(),
                    root.accessors.len()
                ));
            }
        }
    }
    Ok(())
}

/// What the gltf crate's `Image::source` and `Camera::projection` unwrap without its validation
/// checking it (a panic, found by fuzzing `gltf_json`): an image has exactly one of `uri` and
/// `bufferView`, a `bufferView` image has a `mimeType`, and a camera has the projection its
/// `type` names.
fn check_images_and_cameras(root: &gltf::json::Root) -> std::result::Result<(), String> {
    use gltf::json::camera::Type;
    use gltf::json::validation::Checked;
    for (i, image) in root.images.iter().enumerate() {
        match (&image.uri, &image.buffer_view) {
            (Some(_), Some(_)) => {
                return Err(format!(
                    "invalid glTF: images[{i}] has both a uri and a bufferView"
                ))
            }
            (None, None) => {
                return Err(format!(
                    "invalid glTF: images[{i}] has neither a uri nor a bufferView: there is no image data"
                ))
            }
            (None, Some(_)) if image.mime_type.is_none() => {
                return Err(format!(
                    "invalid glTF: images[{i}] is stored in a bufferView but has no mimeType"
                ))
            }
            _ => {}
        }
    }
    for (i, camera) in root.cameras.iter().enumerate() {
        let ok = match camera.type_ {
            Checked::Valid(Type::Perspective) => camera.perspective.is_some(),
            Checked::Valid(Type::Orthographic) => camera.orthographic.is_some(),
            Checked::Invalid => true, // the validation names it
        };
        if !ok {
            return Err(format!(
                "invalid glTF: cameras[{i}] has no projection of the type it names"
            ));
        }
    }
    Ok(())
}

/// What the gltf crate's GLB reader assumes without checking: a declared length below the
/// 12-byte header underflows its arithmetic (a panic in debug builds; found by fuzzing).
pub(crate) fn check_glb_header(bytes: &[u8]) -> std::result::Result<(), String> {
    let Some(length) = bytes.get(8..12) else {
        return Err(format!(
            "broken GLB container: {} bytes, shorter than the 12-byte header",
            bytes.len()
        ));
    };
    let length = u32::from_le_bytes([length[0], length[1], length[2], length[3]]);
    if length < 12 {
        return Err(format!(
            "broken GLB container: the header declares {length} bytes, less than the header itself"
        ));
    }
    Ok(())
}

/// glTF's name for a component type.
fn type_name(t: DataType) -> &'static str {
    match t {
        DataType::I8 => "BYTE",
        DataType::U8 => "UNSIGNED_BYTE",
        DataType::I16 => "SHORT",
        DataType::U16 => "UNSIGNED_SHORT",
        DataType::U32 => "UNSIGNED_INT",
        DataType::F32 => "FLOAT",
    }
}

/// glTF's name for an element type.
fn dims_name(d: Dimensions) -> &'static str {
    match d {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    }
}

/// Check a read accessor's component type and element type: the gltf crate's readers slice
/// elements by the type they expect and panic on any other.
pub fn check_storage(
    accessor: &gltf::Accessor,
    allowed: &[DataType],
    dimensions: Dimensions,
    what: &str,
) -> std::result::Result<(), String> {
    let (data_type, dims) = (accessor.data_type(), accessor.dimensions());
    if !allowed.contains(&data_type) || dims != dimensions {
        return Err(format!(
            "{what}: accessor {} is {} of {}; furbake reads {} of {}",
            accessor.index(),
            dims_name(dims),
            type_name(data_type),
            dims_name(dimensions),
            allowed
                .iter()
                .map(|&t| type_name(t))
                .collect::<Vec<_>>()
                .join(" or ")
        ));
    }
    Ok(())
}

/// Check that an accessor's bytes lie inside its view and the view inside its buffer, so the
/// reader never reads out of bounds, and that its elements do not overlap (a stride shorter
/// than an element makes the reader panic).
pub fn check_accessor(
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
            "{what}: buffer view {} ({} bytes at offset {}) runs past the end of its buffer ({buffer_len} bytes)",
            view.index(),
            view.length(),
            view.offset()
        ));
    }
    let element = accessor.size();
    let stride = view.stride().unwrap_or(element);
    if stride < element {
        return Err(format!(
            "{what}: buffer view {} has a byte stride of {stride}, shorter than the {element}-byte elements",
            view.index()
        ));
    }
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

/// Resolve every buffer: the GLB BIN chunk (moved, not copied) or an external file or data URI,
/// each checked against its declared length. Returns the buffers and the external files read.
pub fn read_buffers(
    gltf: &gltf::Gltf,
    blob: Option<Vec<u8>>,
    base_dir: &Path,
    allow_outside: bool,
    max_bytes: u64,
) -> std::result::Result<(Vec<Vec<u8>>, Vec<PathBuf>), String> {
    let sources = gltf.buffers().map(|buffer| BufferSource {
        uri: match buffer.source() {
            gltf::buffer::Source::Bin => None,
            gltf::buffer::Source::Uri(u) => Some(u.to_string()),
        },
        declared: buffer.length() as u64,
        fallback: false,
    });
    resolve_buffers(sources, blob, base_dir, allow_outside, max_bytes)
}

/// What a buffer says of where its bytes are.
pub(crate) struct BufferSource {
    pub(crate) uri: Option<String>,
    pub(crate) declared: u64,
    /// A meshopt fallback buffer (`super::plain::is_fallback`): it has no bytes.
    pub(crate) fallback: bool,
}

pub(crate) fn resolve_buffers(
    sources: impl Iterator<Item = BufferSource>,
    mut blob: Option<Vec<u8>>,
    base_dir: &Path,
    allow_outside: bool,
    max_bytes: u64,
) -> std::result::Result<(Vec<Vec<u8>>, Vec<PathBuf>), String> {
    let mut out = Vec::new();
    let mut files = Vec::new();
    let mut total = 0u64;
    for (index, buffer) in sources.enumerate() {
        let declared = buffer.declared;
        if buffer.fallback && buffer.uri.is_none() {
            // Its views are decoded from the compressed data (super::plain); nothing to read.
            out.push(Vec::new());
            continue;
        }
        total = total.saturating_add(declared);
        if total > max_bytes {
            return Err(format!(
                "the buffers declare {} MiB in all, over the limit of {} MiB (--max-output)",
                mib(total),
                max_bytes >> 20
            ));
        }
        let data = match &buffer.uri {
            None => blob.take().ok_or_else(|| {
                if index == 0 {
                    format!("buffer {index} refers to the GLB BIN chunk, which is missing")
                } else {
                    format!(
                        "buffer {index} refers to the GLB BIN chunk, which only buffer 0 may use"
                    )
                }
            })?,
            Some(u) => match uri::resolve(u, base_dir, allow_outside)
                .map_err(|e| format!("buffer {index}: {e}"))?
            {
                uri::Resolved::Data(d) => d,
                uri::Resolved::File(p) => {
                    if !allow_outside {
                        uri::check_confined(&p, base_dir)
                            .map_err(|e| format!("buffer {index}: {e}"))?;
                    }
                    // Only the declared bytes are needed; a longer file is read no further.
                    let data =
                        read_external(&p, declared).map_err(|e| format!("buffer {index}: {e}"))?;
                    files.push(p);
                    data
                }
            },
        };
        if (data.len() as u64) < declared {
            return Err(format!(
                "buffer {index} declares {declared} bytes but holds {}",
                data.len()
            ));
        }
        out.push(data);
    }
    Ok((out, files))
}

/// A glTF or GLB and its buffers, the guarded way, for every reader (the loader, `inspect`):
/// a shipped file's compressed or sparse geometry is decoded into its plain twin
/// (`super::plain`), whose document this returns, with the input's buffers in order (a meshopt
/// fallback buffer empty) and then the decoded one. Also returns the external files read.
pub fn read_gltf(
    bytes: &[u8],
    path: &Path,
    base_dir: &Path,
    allow_outside: bool,
    max_bytes: u64,
) -> std::result::Result<(gltf::Gltf, Vec<Vec<u8>>, Vec<PathBuf>), String> {
    let is_glb = bytes.starts_with(b"glTF");
    if is_glb {
        check_glb_header(bytes)?;
    }
    let json = match super::carry::json_of(bytes) {
        Ok(json) if super::plain::needed(&json) => json,
        // A plain document, or one the parser describes better.
        _ => {
            let mut gltf = parse(bytes, path)?;
            let blob = gltf.blob.take();
            let (buffers, files) = read_buffers(&gltf, blob, base_dir, allow_outside, max_bytes)?;
            return Ok((gltf, buffers, files));
        }
    };
    let blob = if is_glb {
        gltf::binary::Glb::from_slice(bytes)
            .map_err(|e| describe(e, true, path))?
            .bin
            .map(|b| b.into_owned())
    } else {
        None
    };
    let sources = json
        .get("buffers")
        .and_then(serde_json::Value::as_array)
        .into_iter()
        .flatten()
        .map(|b| BufferSource {
            uri: b.get("uri").and_then(|u| u.as_str()).map(String::from),
            declared: b.get("byteLength").and_then(|l| l.as_u64()).unwrap_or(0),
            fallback: super::plain::is_fallback(b),
        });
    let (mut buffers, files) = resolve_buffers(sources, blob, base_dir, allow_outside, max_bytes)?;
    let twin = super::plain::twin(&json, &mut buffers, max_bytes)?;
    let root: gltf::json::Root = serde_json::from_value(twin)
        .map_err(|e| describe(gltf::Error::Deserialize(e), is_glb, path))?;
    let document = checked(
        gltf::Document::from_json_without_validation(root),
        is_glb,
        path,
    )?;
    Ok((
        gltf::Gltf {
            document,
            blob: None,
        },
        buffers,
        files,
    ))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A one-triangle glTF JSON around `body` (which may override any top-level key that
    /// comes after it), its buffer as a data URI: three VEC3 FLOAT positions, then three u16
    /// indices.
    pub(crate) fn triangle_json(extra: &str) -> String {
        let mut bin = Vec::new();
        for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        for i in [0u16, 1, 2, 0] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        format!(
            r#"{{"asset": {{"version": "2.0"}}, {extra}
            "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
            "bufferViews": [{{"buffer": 0, "byteLength": 36}}, {{"buffer": 0, "byteOffset": 36, "byteLength": 6}}],
            "accessors": [
                {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
                {{"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}}]}}"#,
            len = bin.len(),
            b64 = base64::encode(&bin)
        )
    }

    /// The triangle as a scene: one node, one mesh, one primitive.
    pub(crate) fn triangle_scene(node: &str) -> String {
        triangle_json(&format!(
            r#""scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0 {node}}}],
            "meshes": [{{"name": "tri", "primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],"#
        ))
    }

    pub(crate) fn parsed(json: &str) -> (gltf::Gltf, Vec<Vec<u8>>) {
        let gltf = parse(json.as_bytes(), Path::new("t.gltf")).expect("parses");
        let (buffers, files) =
            read_buffers(&gltf, None, Path::new("/nonexistent"), false, 1 << 20).expect("buffers");
        assert!(files.is_empty(), "a data URI is no file");
        (gltf, buffers)
    }

    #[test]
    fn a_glb_header_shorter_than_itself_is_refused() {
        let mut glb = b"glTF".to_vec();
        glb.extend_from_slice(&2u32.to_le_bytes());
        glb.extend_from_slice(&4u32.to_le_bytes());
        let e = parse(&glb, Path::new("t.glb")).unwrap_err();
        assert!(e.contains("less than the header itself"), "{e}");
        assert!(parse(b"glTF\x02", Path::new("t.glb"))
            .unwrap_err()
            .contains("shorter than the 12-byte header"));
    }

    #[test]
    fn a_position_accessor_that_does_not_exist_is_refused_before_validation() {
        let json =
            triangle_json(r#""meshes": [{"primitives": [{"attributes": {"POSITION": 9}}]}],"#);
        let e = parse(json.as_bytes(), Path::new("t.gltf")).unwrap_err();
        assert!(e.contains("accessor 9 does not exist"), "{e}");
    }

    #[test]
    fn buffers_are_checked_against_their_declared_length() {
        let json = triangle_json("").replace("\"byteLength\": 44", "\"byteLength\": 4400");
        let gltf = parse(json.as_bytes(), Path::new("t.gltf")).unwrap();
        let e = read_buffers(&gltf, None, Path::new("/nonexistent"), false, 1 << 20).unwrap_err();
        assert!(e.contains("declares 4400 bytes but holds 44"), "{e}");
        // And against the limit, before anything is read.
        let e = read_buffers(&gltf, None, Path::new("/nonexistent"), false, 100).unwrap_err();
        assert!(e.contains("over the limit"), "{e}");
    }

    #[test]
    fn accessors_are_checked_against_their_view_and_type() {
        let (gltf, buffers) = parsed(&triangle_json(""));
        let positions = gltf.accessors().next().unwrap();
        assert!(check_accessor(&positions, &buffers, "p").is_ok());
        assert!(check_storage(&positions, &[DataType::F32], Dimensions::Vec3, "p").is_ok());
        let e = check_storage(&positions, &[DataType::U16], Dimensions::Vec2, "p").unwrap_err();
        assert!(
            e.contains("VEC3 of FLOAT; furbake reads VEC2 of UNSIGNED_SHORT"),
            "{e}"
        );
        // Four positions do not fit a 36-byte view.
        let json = triangle_json("").replace(
            "\"count\": 3, \"type\": \"VEC3\"",
            "\"count\": 4, \"type\": \"VEC3\"",
        );
        let (gltf, buffers) = parsed(&json);
        let e = check_accessor(&gltf.accessors().next().unwrap(), &buffers, "p").unwrap_err();
        assert!(e.contains("do not fit buffer view 0"), "{e}");
    }

    #[test]
    fn an_image_without_data_is_refused_not_a_panic() {
        // Found by fuzzing gltf_json: the gltf crate's Image::source unwraps the missing uri.
        let json = triangle_json(
            r#""images":[{}],"textures":[{"source":0}],
               "materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}],"#,
        );
        let e = parse(json.as_bytes(), Path::new("in.gltf")).err().unwrap();
        assert!(
            e.contains("images[0] has neither a uri nor a bufferView"),
            "{e}"
        );
        let json = triangle_json(r#""images":[{"bufferView":0}],"#);
        let e = parse(json.as_bytes(), Path::new("in.gltf")).err().unwrap();
        assert!(e.contains("no mimeType"), "{e}");
        let json = triangle_json(r#""cameras":[{"type":"perspective"}],"#);
        let e = parse(json.as_bytes(), Path::new("in.gltf")).err().unwrap();
        assert!(e.contains("cameras[0]"), "{e}");
    }

    #[test]
    fn only_gltf_2_is_read() {
        let json = triangle_json("").replace("\"version\": \"2.0\"", "\"version\": \"3.0\"");
        let gltf = parse(json.as_bytes(), Path::new("t.gltf")).unwrap();
        assert!(check_version(&gltf)
            .unwrap_err()
            .contains("glTF version 3.0"));
    }
}
