//! The output document (FORMAT.md, version 2): the carried input document, unchanged but for
//! where its bytes live, with one fur primitive appended to its mesh per surface that grows
//! fur, one fur material per skin material, the noise texture and the records in `extras`.
//!
//! Everything binary goes into one buffer, laid out here before anything is filled: the input's
//! buffers (each 8-aligned, so every accessor keeps its alignment), then (GLB) the images that
//! were files, then each fur primitive's data, then (GLB) the noise PNG. [`Plan::pieces`] says
//! what goes where; `write/mod.rs` fills it straight into the output file.

use serde_json::{json, Map, Value};

use crate::bake::scene::{BakedScene, SurfaceFur};
use crate::format::{
    Attribute, Component, FurPrimitive, LodLevel, Primitives, ALPHA_CUTOFF, EXTRAS_KEY,
    EXT_MESHOPT_COMPRESSION, FUR_MATERIAL, KHR_MESH_QUANTIZATION, NOISE_TEXTURE,
};
use crate::load::plain;

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const LINEAR: u32 = 9729;
const REPEAT: u32 = 10497;

/// Where the buffer and the images live.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Storage {
    /// GLB: the buffer is the BIN chunk; every image is a buffer view (or a data URI).
    Glb,
    /// `.gltf`: the buffer is `STEM.bin`, the noise `STEM_noise.png`, and every image that was
    /// a file is copied beside it as `STEM_<image index>_<its name>`.
    Gltf { stem: String },
}

/// What one range of the buffer holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Piece {
    /// Input buffer `i`.
    Buffer(usize),
    /// Carried image `i` (a file of the input, embedded in a GLB).
    Image(usize),
    /// The data of fur primitive `i` (`scene.furs[i]`): compressed (`--compress`), or as
    /// it is.
    Fur(usize),
    /// Morph target `t` of fur primitive `i`: POSITION, then NORMAL when present.
    Morph(usize, usize),
    /// The noise PNG (GLB).
    Noise,
}

/// A file a `.gltf` output writes beside the document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SideFile {
    /// Carried image `i`, byte for byte.
    Image(usize),
    Noise,
}

/// The output: its JSON and where every byte of its buffer comes from.
#[derive(Debug, Clone)]
pub struct Plan {
    pub json: Value,
    /// `(offset, piece)`, ascending and non-overlapping.
    pub pieces: Vec<(usize, Piece)>,
    /// The buffer's length, a multiple of 4.
    pub buffer_len: usize,
    /// `.gltf`: the files beside the document, by name.
    pub side_files: Vec<(String, SideFile)>,
    /// `.gltf`: the buffer's file name.
    pub bin_name: Option<String>,
    pub noise_png: Vec<u8>,
}

/// Where an input buffer goes in the output.
#[derive(Clone, Copy)]
enum Place {
    /// Into buffer 0, from this offset.
    Merged(usize),
    /// Meshopt fallback buffer, now buffer `i` (no bytes).
    Fallback(usize),
}

fn align8(n: usize) -> usize {
    n.div_ceil(8) * 8
}

/// A file name safe in a URI and on every filesystem.
fn safe_name(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if cleaned.trim_matches('.').is_empty() {
        "image".into()
    } else {
        cleaned
    }
}

fn array<'a>(json: &'a mut Value, key: &str) -> &'a mut Vec<Value> {
    let object = json.as_object_mut().expect("glTF JSON is an object");
    let entry = object
        .entry(key.to_string())
        .or_insert_with(|| Value::Array(Vec::new()));
    if !entry.is_array() {
        *entry = Value::Array(Vec::new());
    }
    entry.as_array_mut().expect("just made an array")
}

fn push(json: &mut Value, key: &str, value: Value) -> usize {
    let a = array(json, key);
    a.push(value);
    a.len() - 1
}

fn component(c: Component) -> u32 {
    match c {
        Component::I8 => 5120,
        Component::U8 => 5121,
        Component::I16 => 5122,
        Component::U16 => 5123,
        Component::U32 => 5125,
        Component::F32 => 5126,
    }
}

fn type_name(count: usize) -> &'static str {
    match count {
        1 => "SCALAR",
        2 => "VEC2",
        3 => "VEC3",
        _ => "VEC4",
    }
}

/// Add `name` to `extensionsUsed` (and `extensionsRequired`), once.
fn use_extension(json: &mut Value, name: &str, required: bool) {
    for key in ["extensionsUsed", "extensionsRequired"]
        .into_iter()
        .take(if required { 2 } else { 1 })
    {
        let list = array(json, key);
        if !list.iter().any(|v| v.as_str() == Some(name)) {
            list.push(json!(name));
        }
    }
}

/// The fur material of a skin material: its name in the file.
fn fur_material_name(json: &Value, skin: Option<usize>) -> String {
    let name = skin.map(|i| {
        json["materials"][i]["name"]
            .as_str()
            .map_or_else(|| format!("{i}"), String::from)
    });
    match name {
        Some(n) => format!("{FUR_MATERIAL}_{n}"),
        None => format!("{FUR_MATERIAL}_default"),
    }
}

/// Lay out and describe the output of `scene`.
pub fn plan(scene: &BakedScene, storage: &Storage) -> Result<Plan, String> {
    let carried = &scene.carried;
    let mut json = carried.json.clone();
    let mut pieces = Vec::new();
    let mut offset = 0usize;
    let mut take = |len: usize, piece: Piece, pieces: &mut Vec<(usize, Piece)>| {
        let at = offset;
        pieces.push((at, piece));
        offset = align8(offset + len);
        at
    };

    // The input's buffers, merged into buffer 0; every view moves with its buffer. A meshopt
    // fallback buffer holds no bytes (its views are decoded from compressed data in another
    // buffer): it stays a buffer of its own, after buffer 0, so compressed views keep their
    // form, and the compressed data they name moves with its buffer.
    let input_buffers: Vec<Value> = array(&mut json, "buffers").clone();
    let fallbacks: Vec<Value> = input_buffers
        .iter()
        .filter(|b| plain::is_fallback(b))
        .cloned()
        .collect();
    let mut next_fallback = 0;
    let places: Vec<Place> = (0..carried.buffers.len())
        .map(|i| {
            if input_buffers.get(i).is_some_and(plain::is_fallback) {
                next_fallback += 1;
                Place::Fallback(next_fallback)
            } else {
                Place::Merged(take(
                    carried.buffers[i].len(),
                    Piece::Buffer(i),
                    &mut pieces,
                ))
            }
        })
        .collect();
    let place = |buffer: usize| {
        places
            .get(buffer)
            .copied()
            .ok_or_else(|| format!("a buffer view names buffer {buffer}, which does not exist"))
    };
    for view in array(&mut json, "bufferViews").iter_mut() {
        let buffer = view["buffer"].as_u64().unwrap_or(0) as usize;
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let (buffer, at) = match place(buffer)? {
            Place::Merged(base) => (0, offset + base),
            Place::Fallback(index) => (index, offset),
        };
        view["buffer"] = json!(buffer);
        view["byteOffset"] = json!(at);
        for name in plain::meshopt::EXTENSIONS {
            let Some(ext) = view
                .get_mut("extensions")
                .and_then(|e| e.get_mut(name))
                .filter(|e| e.is_object())
            else {
                continue;
            };
            let source = ext["buffer"].as_u64().unwrap_or(0) as usize;
            let Place::Merged(base) = place(source)? else {
                return Err(format!("{name} data lies in fallback buffer {source}"));
            };
            let offset = ext["byteOffset"].as_u64().unwrap_or(0) as usize;
            ext["buffer"] = json!(0);
            ext["byteOffset"] = json!(offset + base);
        }
    }

    // Images that were files or data URIs: a buffer view of a GLB (which may not use URIs),
    // or, beside a .gltf, a copy of each file (data URIs stay as they are).
    let mut side_files = Vec::new();
    for (i, image) in carried.images.iter().enumerate() {
        let Some(image) = image else { continue };
        if image.file_name.is_empty() && *storage != Storage::Glb {
            continue;
        }
        match storage {
            Storage::Glb => {
                let at = take(image.bytes.len(), Piece::Image(i), &mut pieces);
                let view = push(
                    &mut json,
                    "bufferViews",
                    json!({"buffer": 0, "byteOffset": at, "byteLength": image.bytes.len()}),
                );
                let entry = &mut array(&mut json, "images")[i];
                let object = entry.as_object_mut().ok_or("an image is not an object")?;
                object.remove("uri");
                object.insert("bufferView".into(), json!(view));
                object.insert("mimeType".into(), json!(image.mime_type));
            }
            Storage::Gltf { stem } => {
                let name = format!("{stem}_{i}_{}", safe_name(&image.file_name));
                array(&mut json, "images")[i]["uri"] = json!(name);
                side_files.push((name, SideFile::Image(i)));
            }
        }
    }

    // The noise texture, its sampler (REPEAT, LINEAR, no mipmaps: FORMAT.md) and texture.
    let noise_png = scene.noise_png.clone();
    let noise_image = match storage {
        // Its bytes follow the fur (below), where its view is added.
        Storage::Glb => push(
            &mut json,
            "images",
            json!({"name": NOISE_TEXTURE, "mimeType": "image/png"}),
        ),
        Storage::Gltf { stem } => {
            let name = format!("{stem}_noise.png");
            side_files.push((name.clone(), SideFile::Noise));
            push(
                &mut json,
                "images",
                json!({"name": NOISE_TEXTURE, "uri": name}),
            )
        }
    };
    let sampler = push(
        &mut json,
        "samplers",
        json!({"magFilter": LINEAR, "minFilter": LINEAR, "wrapS": REPEAT, "wrapT": REPEAT}),
    );
    let noise_texture = push(
        &mut json,
        "textures",
        json!({"name": NOISE_TEXTURE, "source": noise_image, "sampler": sampler}),
    );

    // One fur material per skin material.
    let record = |scene: &BakedScene| -> Value {
        serde_json::to_value(&scene.extras).expect("extras serialise")
    };
    let mut fur_materials: Vec<(Option<usize>, usize)> = Vec::new();
    for fur in &scene.furs {
        if fur_materials.iter().any(|(m, _)| *m == fur.material) {
            continue;
        }
        let mut extras = record(scene);
        if let Some(m) = fur.material {
            extras["skin_material"] = json!(m);
        }
        let material = push(
            &mut json,
            "materials",
            json!({
                "name": fur_material_name(&carried.json, fur.material),
                "alphaMode": "MASK",
                "alphaCutoff": ALPHA_CUTOFF,
                "doubleSided": false,
                "pbrMetallicRoughness": {
                    "baseColorTexture": {"index": noise_texture},
                    "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                    "metallicFactor": 0.0,
                    "roughnessFactor": scene.extras.shader_defaults.roughness,
                },
                "extras": {EXTRAS_KEY: extras},
            }),
        );
        fur_materials.push((fur.material, material));
    }

    // Each fur primitive: its data, its accessors, its primitive and its record.
    let mut records: Vec<(usize, FurPrimitive)> = Vec::new();
    let mut quantized = false;
    // `--compress`: the decoded views live in a fallback buffer of their own, after the
    // input's (it holds no bytes: FORMAT.md "Compressed files").
    let fallback_buffer = 1 + fallbacks.len();
    let mut fallback_len = 0usize;
    for (i, fur) in scene.furs.iter().enumerate() {
        let at = take(fur.asset.compressed_len(), Piece::Fur(i), &mut pieces);
        let base = match &fur.asset.compression {
            None => FurPlace::Plain(at),
            Some(c) => {
                let fallback = fallback_len;
                fallback_len = align8(fallback_len + fur.asset.layout.total);
                FurPlace::Compressed {
                    at,
                    fallback: (fallback_buffer, fallback),
                    streams: c,
                }
            }
        };
        let material = fur_materials
            .iter()
            .find(|(m, _)| *m == fur.material)
            .expect("every skin material has its fur material")
            .1;
        quantized |= fur.asset.quantization.is_some();
        let (primitive, record) = fur_primitive(&mut json, fur, base, material);
        // Its morph targets, one per skin target.
        let mut targets = Vec::new();
        for (t, target) in fur.asset.morph_targets.iter().enumerate() {
            let bytes = 12 * target.positions.len() * (1 + target.normals.is_some() as usize);
            let at = take(bytes, Piece::Morph(i, t), &mut pieces);
            let (lo, hi) = bounds(&target.positions);
            let mut entry = Map::new();
            let view = push(
                &mut json,
                "bufferViews",
                json!({"buffer": 0, "byteOffset": at, "byteLength": 12 * target.positions.len()}),
            );
            let accessor = push(
                &mut json,
                "accessors",
                json!({"bufferView": view, "componentType": 5126, "count": target.positions.len(),
                       "type": "VEC3", "min": lo, "max": hi}),
            );
            entry.insert(Attribute::Position.name().into(), json!(accessor));
            if let Some(n) = &target.normals {
                let view = push(
                    &mut json,
                    "bufferViews",
                    json!({"buffer": 0, "byteOffset": at + 12 * target.positions.len(),
                           "byteLength": 12 * n.len()}),
                );
                let accessor = push(
                    &mut json,
                    "accessors",
                    json!({"bufferView": view, "componentType": 5126, "count": n.len(), "type": "VEC3"}),
                );
                entry.insert(Attribute::Normal.name().into(), json!(accessor));
            }
            targets.push(Value::Object(entry));
        }
        let mut primitive = primitive;
        if !targets.is_empty() {
            primitive["targets"] = Value::Array(targets);
        }
        let mesh = &mut array(&mut json, "meshes")[fur.mesh];
        let primitives = mesh["primitives"]
            .as_array_mut()
            .ok_or_else(|| format!("mesh {} has no primitives array", fur.mesh))?;
        primitives.push(primitive);
        let record = FurPrimitive {
            fur: primitives.len() as u32 - 1,
            ..record
        };
        records.push((fur.mesh, record));
    }
    if let Storage::Glb = storage {
        let at = take(noise_png.len(), Piece::Noise, &mut pieces);
        let view = push(
            &mut json,
            "bufferViews",
            json!({"buffer": 0, "byteOffset": at, "byteLength": noise_png.len()}),
        );
        array(&mut json, "images")[noise_image]["bufferView"] = json!(view);
    }

    // Each furry mesh's record lists its pairs.
    let mut meshes: Vec<usize> = records.iter().map(|(m, _)| *m).collect();
    meshes.dedup();
    for m in meshes {
        let mut extras = scene.extras.clone();
        extras.primitives = Primitives::List(
            records
                .iter()
                .filter(|(mesh, _)| *mesh == m)
                .map(|(_, r)| r.clone())
                .collect(),
        );
        let value = serde_json::to_value(&extras).expect("extras serialise");
        let mesh = &mut array(&mut json, "meshes")[m];
        let object = mesh.as_object_mut().ok_or("a mesh is not an object")?;
        let slot = object
            .entry("extras".to_string())
            .or_insert_with(|| json!({}));
        let slot = slot.as_object_mut().ok_or_else(|| {
            format!("mesh {m} has extras that are not an object; furbake cannot add its record")
        })?;
        slot.insert(EXTRAS_KEY.into(), value);
    }
    if quantized {
        use_extension(&mut json, KHR_MESH_QUANTIZATION, true);
    }
    let compressed = scene.furs.iter().any(|f| f.asset.compression.is_some());
    if compressed {
        use_extension(&mut json, EXT_MESHOPT_COMPRESSION, true);
    }
    let fur_fallback = compressed.then(|| {
        json!({"byteLength": fallback_len,
               "extensions": {EXT_MESHOPT_COMPRESSION: {"fallback": true}}})
    });
    json["asset"]["generator"] = json!(format!("furbake {}", env!("CARGO_PKG_VERSION")));

    let buffer_len = offset.div_ceil(4) * 4;
    let bin_name = match storage {
        Storage::Glb => {
            array(&mut json, "buffers").clear();
            push(&mut json, "buffers", json!({"byteLength": buffer_len}));
            array(&mut json, "buffers").extend(fallbacks);
            array(&mut json, "buffers").extend(fur_fallback);
            None
        }
        Storage::Gltf { stem } => {
            let name = format!("{stem}.bin");
            array(&mut json, "buffers").clear();
            push(
                &mut json,
                "buffers",
                json!({"byteLength": buffer_len, "uri": name}),
            );
            array(&mut json, "buffers").extend(fallbacks);
            array(&mut json, "buffers").extend(fur_fallback);
            Some(name)
        }
    };
    Ok(Plan {
        json,
        pieces,
        buffer_len,
        side_files,
        bin_name,
        noise_png,
    })
}

fn bounds(values: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for v in values {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    if values.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    (lo, hi)
}

/// Where a fur primitive's data lies in buffer 0.
enum FurPlace<'a> {
    /// As it is, from this offset.
    Plain(usize),
    /// Its encoded streams from `at`; the views they decode to in buffer `fallback.0` (which
    /// holds no bytes), from `fallback.1`.
    Compressed {
        at: usize,
        fallback: (usize, usize),
        streams: &'a crate::bake::compress::Compression,
    },
}

impl FurPlace<'_> {
    /// A buffer view of `range` of the data (uncompressed), whose stream (when compressed)
    /// is `stream`, of `count` elements of `stride` bytes in meshopt's `mode`.
    fn view(
        &self,
        range: crate::bake::layout::Range,
        stream: impl FnOnce(&crate::bake::compress::Compression) -> crate::bake::layout::Range,
        (count, stride, mode): (usize, usize, &str),
    ) -> Value {
        match self {
            FurPlace::Plain(base) => {
                json!({"buffer": 0, "byteOffset": base + range.offset, "byteLength": range.len})
            }
            FurPlace::Compressed {
                at,
                fallback: (buffer, base),
                streams,
            } => {
                let s = stream(streams);
                json!({"buffer": buffer, "byteOffset": base + range.offset, "byteLength": range.len,
                       "extensions": {EXT_MESHOPT_COMPRESSION: {
                           "buffer": 0, "byteOffset": at + s.offset, "byteLength": s.len,
                           "byteStride": stride, "count": count, "mode": mode}}})
            }
        }
    }
}

/// The accessors and primitive of one fur primitive whose data lies at `base`, and its
/// record (its `fur` index is the caller's to fill in).
fn fur_primitive(
    json: &mut Value,
    fur: &SurfaceFur,
    base: FurPlace,
    material: usize,
) -> (Value, FurPrimitive) {
    let asset = &fur.asset;
    let layout = &asset.layout;
    let compressed = matches!(base, FurPlace::Compressed { .. });
    let mut attributes = Map::new();
    for (a, (&(attribute, range), format)) in
        layout.attributes.iter().zip(&layout.formats).enumerate()
    {
        let mut view = base.view(
            range,
            |c| c.attributes[a],
            (layout.vertex_count, format.stride, "ATTRIBUTES"),
        );
        view["target"] = json!(ARRAY_BUFFER);
        if let FurPlace::Compressed { streams, .. } = &base {
            if let Some(filter) = streams.filters[a] {
                view["extensions"][EXT_MESHOPT_COMPRESSION]["filter"] = json!(filter);
            }
        }
        // A compressed view states its stride (meshopt decodes whole elements).
        if format.padded() || compressed {
            view["byteStride"] = json!(format.stride);
        }
        let view = push(json, "bufferViews", view);
        let mut accessor = json!({"bufferView": view, "componentType": component(format.component),
                                  "count": layout.vertex_count, "type": type_name(format.count)});
        if format.normalized {
            accessor["normalized"] = json!(true);
        }
        if attribute == Attribute::Position {
            let (lo, hi) = asset.position_bounds;
            accessor["min"] = json!(lo.to_array());
            accessor["max"] = json!(hi.to_array());
        }
        let accessor = push(json, "accessors", accessor);
        attributes.insert(attribute.name().into(), json!(accessor));
    }
    let index_size = layout.index_component.size();
    let mut index_accessor =
        |range: crate::bake::layout::Range,
         stream: &dyn Fn(&crate::bake::compress::Compression) -> crate::bake::layout::Range,
         count: usize,
         name: &str| {
            let mut view = base.view(range, stream, (count, index_size, "TRIANGLES"));
            view["target"] = json!(ELEMENT_ARRAY_BUFFER);
            view["name"] = json!(name);
            let view = push(json, "bufferViews", view);
            push(
                json,
                "accessors",
                json!({"bufferView": view, "componentType": component(layout.index_component),
                   "count": count, "type": "SCALAR"}),
            )
        };
    let indices = index_accessor(
        layout.fur_indices,
        &|c| c.fur_indices,
        layout.fur_index_count,
        "fur",
    );
    let lods: Vec<LodLevel> = asset
        .extras
        .lods
        .iter()
        .map(|l| {
            let accessor = if l.level == 0 {
                indices
            } else {
                let k = l.level as usize - 1;
                let (_, count, range) = layout.lod_indices[k];
                index_accessor(
                    range,
                    &|c| c.lod_indices[k],
                    count,
                    &format!("fur_lod{}", l.level),
                )
            };
            LodLevel {
                accessor: accessor as u32,
                ..l.clone()
            }
        })
        .collect();
    let primitive = json!({"attributes": attributes, "indices": indices,
                           "material": material, "mode": 4});
    let record = FurPrimitive {
        skin: fur.skin_primitive as u32,
        fur: 0,
        material: fur.material.map(|m| m as u32),
        base_vertex_count: layout.base_vertices as u32,
        vertex_count: layout.vertex_count as u32,
        vertex_order: asset.vertex_order(),
        length: asset.extras.length,
        fins: asset.extras.fins.clone(),
        lods,
        fur_base_triangles: asset.extras.fur_base_triangles,
    };
    (primitive, record)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_made_safe() {
        assert_eq!(safe_name("fox skin.png"), "fox_skin.png");
        assert_eq!(safe_name("../x.png"), ".._x.png");
        assert_eq!(safe_name(".."), "image");
    }
}
