//! The generated part of the hostile corpus: every file below is built here from one small
//! valid asset (a textured quad) and one change that breaks it. `cargo test --test hostile --
//! --ignored regenerate_corpus` rewrites them; `generated_files_are_current` keeps the
//! committed files and this generator in step. Inputs found by the fuzzer are committed as they
//! were found (`fuzz-*` files) and are not generated.

use serde_json::{json, Value};

/// The quad: 4 vertices (POSITION, NORMAL, TEXCOORD_0), 2 triangles (u16 indices).
pub fn quad_bin() -> Vec<u8> {
    let mut b = Vec::new();
    for p in [[0f32, 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]] {
        p.iter().for_each(|c| b.extend_from_slice(&c.to_le_bytes()));
    }
    for _ in 0..4 {
        [0f32, 0., 1.]
            .iter()
            .for_each(|c| b.extend_from_slice(&c.to_le_bytes()));
    }
    for uv in [[0f32, 1.], [1., 1.], [1., 0.], [0., 0.]] {
        uv.iter()
            .for_each(|c| b.extend_from_slice(&c.to_le_bytes()));
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b
}

pub const POS_OFFSET: usize = 0;
pub const IDX_OFFSET: usize = 128;

/// The quad's glTF JSON; `uri` None means the GLB BIN chunk.
pub fn quad_json(uri: Option<&str>) -> Value {
    let mut buffer = json!({ "byteLength": 140 });
    if let Some(u) = uri {
        buffer["uri"] = json!(u);
    }
    json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "name": "quad", "primitives": [{
            "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2 },
            "indices": 3
        }]}],
        "buffers": [buffer],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 96, "byteLength": 32 },
            { "buffer": 0, "byteOffset": 128, "byteLength": 12 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
              "min": [0, 0, 0], "max": [1, 1, 0] },
            { "bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3" },
            { "bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2" },
            { "bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR" }
        ]
    })
}

pub fn data_uri(bytes: &[u8]) -> String {
    format!(
        "data:application/octet-stream;base64,{}",
        base64::encode(bytes)
    )
}

/// A .gltf with the buffer inline.
fn gltf_with(bin: &[u8], edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let mut j = quad_json(Some(&data_uri(bin)));
    j["buffers"][0]["byteLength"] = json!(bin.len());
    edit(&mut j);
    serde_json::to_vec(&j).unwrap()
}

fn gltf_edit(edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    gltf_with(&quad_bin(), edit)
}

pub fn glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let mut j = json.to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut chunks = Vec::new();
    chunks.extend_from_slice(&(j.len() as u32).to_le_bytes());
    chunks.extend_from_slice(b"JSON");
    chunks.extend_from_slice(&j);
    if let Some(b) = bin {
        let mut b = b.to_vec();
        while b.len() % 4 != 0 {
            b.push(0);
        }
        chunks.extend_from_slice(&(b.len() as u32).to_le_bytes());
        chunks.extend_from_slice(b"BIN\0");
        chunks.extend_from_slice(&b);
    }
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(12 + chunks.len() as u32).to_le_bytes());
    out.extend_from_slice(&chunks);
    out
}

pub fn quad_glb() -> Vec<u8> {
    glb(
        &serde_json::to_vec(&quad_json(None)).unwrap(),
        Some(&quad_bin()),
    )
}

fn set_f32(bin: &mut [u8], at: usize, v: f32) {
    bin[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

fn with_bin(edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut b = quad_bin();
    edit(&mut b);
    b
}

/// A node chain `0 -> 1 -> ... -> n-1`, the last one holding the quad.
fn chain(n: usize) -> Vec<u8> {
    gltf_edit(|j| {
        let nodes: Vec<Value> = (0..n)
            .map(|i| {
                if i + 1 < n {
                    json!({ "children": [i + 1] })
                } else {
                    json!({ "mesh": 0 })
                }
            })
            .collect();
        j["nodes"] = Value::Array(nodes);
    })
}

/// The PNG signature and an IHDR chunk declaring a `w` x `h` RGBA image, then nothing.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    let mut p = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    p.extend_from_slice(&13u32.to_be_bytes());
    p.extend_from_slice(&ihdr);
    // A correct CRC: the header reads, and declares the size (the pixels never follow).
    p.extend_from_slice(&crc32(&ihdr).to_be_bytes());
    // Empty IDAT and IEND chunks after it, so a reader finds where the pixels would start.
    for chunk in [b"IDAT", b"IEND"] {
        p.extend_from_slice(&0u32.to_be_bytes());
        p.extend_from_slice(chunk);
        p.extend_from_slice(&crc32(chunk).to_be_bytes());
    }
    p
}

/// CRC-32 (IEEE), as PNG chunks use it.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A real 2x2 PNG of one colour.
fn solid_png(rgba: [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_pixel(2, 2, image::Rgba(rgba));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// Every generated corpus file, by name.
pub fn files() -> Vec<(&'static str, Vec<u8>)> {
    let quad_glb = quad_glb();
    let quad_json_bytes = serde_json::to_vec(&quad_json(None)).unwrap();
    let mut v: Vec<(&'static str, Vec<u8>)> = vec![
        // Valid references: they must bake.
        ("ok_quad.glb", quad_glb.clone()),
        ("ok_quad.gltf", gltf_edit(|_| {})),
        (
            "ok_quad.obj",
            b"o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
              f 1/1 2/2 3/3 4/4\n"
                .to_vec(),
        ),
        // GLB container damage.
        ("empty.glb", Vec::new()),
        ("truncated.glb", quad_glb[..quad_glb.len() / 2].to_vec()),
        ("bad_magic.glb", {
            let mut g = quad_glb.clone();
            g[..4].copy_from_slice(b"glTX");
            g
        }),
        ("glb_version_1.glb", {
            let mut g = quad_glb.clone();
            g[4..8].copy_from_slice(&1u32.to_le_bytes());
            g
        }),
        ("header_length_too_long.glb", {
            let mut g = quad_glb.clone();
            g[8..12].copy_from_slice(&(u32::MAX).to_le_bytes());
            g
        }),
        ("json_chunk_length_too_long.glb", {
            let mut g = quad_glb.clone();
            g[12..16].copy_from_slice(&0x7fff_fff0u32.to_le_bytes());
            g
        }),
        ("bin_chunk_missing.glb", glb(&quad_json_bytes, None)),
        ("bin_chunk_short.glb", glb(&quad_json_bytes, Some(&quad_bin()[..64]))),
        // Accessors and views.
        (
            "accessor_past_view.gltf",
            gltf_edit(|j| j["accessors"][0]["count"] = json!(1000)),
        ),
        (
            "absurd_count.gltf",
            gltf_edit(|j| j["accessors"][0]["count"] = json!(4294967295u64)),
        ),
        (
            "view_past_buffer.gltf",
            gltf_edit(|j| j["bufferViews"][3]["byteLength"] = json!(1_000_000)),
        ),
        (
            "offset_overflow.gltf",
            gltf_edit(|j| j["bufferViews"][0]["byteOffset"] = json!(18446744073709551600u64)),
        ),
        (
            "short_stride.gltf",
            gltf_edit(|j| j["bufferViews"][0]["byteStride"] = json!(4)),
        ),
        (
            "position_u8.gltf",
            gltf_edit(|j| j["accessors"][0]["componentType"] = json!(5121)),
        ),
        (
            "position_vec2.gltf",
            gltf_edit(|j| j["accessors"][0]["type"] = json!("VEC2")),
        ),
        (
            "float_indices.gltf",
            gltf_edit(|j| {
                j["accessors"][3]["componentType"] = json!(5126);
                j["accessors"][3]["count"] = json!(3);
            }),
        ),
        (
            "texcoord_vec3.gltf",
            gltf_edit(|j| {
                j["accessors"][2]["type"] = json!("VEC3");
                j["accessors"][2]["count"] = json!(2);
            }),
        ),
        (
            "normal_count_mismatch.gltf",
            gltf_edit(|j| j["accessors"][1]["count"] = json!(3)),
        ),
        (
            "accessor_without_view.gltf",
            gltf_edit(|j| {
                j["accessors"][0].as_object_mut().unwrap().remove("bufferView");
            }),
        ),
        (
            "sparse_accessor.gltf",
            gltf_edit(|j| {
                j["accessors"][0]["sparse"] = json!({
                    "count": 1,
                    "indices": { "bufferView": 3, "componentType": 5123 },
                    "values": { "bufferView": 0 }
                })
            }),
        ),
        (
            "index_out_of_range.gltf",
            gltf_with(
                &with_bin(|b| b[IDX_OFFSET + 4..IDX_OFFSET + 6].copy_from_slice(&7u16.to_le_bytes())),
                |_| {},
            ),
        ),
        (
            "missing_position.gltf",
            gltf_edit(|j| {
                j["meshes"][0]["primitives"][0]["attributes"]
                    .as_object_mut()
                    .unwrap()
                    .remove("POSITION");
            }),
        ),
        // Values.
        (
            "nan_position.gltf",
            gltf_with(&with_bin(|b| set_f32(b, POS_OFFSET + 4, f32::NAN)), |_| {}),
        ),
        (
            "inf_position.gltf",
            gltf_with(&with_bin(|b| set_f32(b, POS_OFFSET + 12, f32::INFINITY)), |_| {}),
        ),
        (
            "huge_coordinates.gltf",
            gltf_with(
                &with_bin(|b| {
                    set_f32(b, POS_OFFSET, -3e38);
                    set_f32(b, POS_OFFSET + 12, 3e38);
                }),
                |_| {},
            ),
        ),
        (
            "zero_area.gltf",
            gltf_with(
                &with_bin(|b| (0..12).for_each(|i| set_f32(b, POS_OFFSET + 4 * i, 0.5))),
                |_| {},
            ),
        ),
        (
            "degenerate_only.gltf",
            gltf_with(
                &with_bin(|b| {
                    for (k, i) in [0u16, 0, 1, 2, 2, 3].iter().enumerate() {
                        b[IDX_OFFSET + 2 * k..IDX_OFFSET + 2 * k + 2]
                            .copy_from_slice(&i.to_le_bytes());
                    }
                }),
                |_| {},
            ),
        ),
        (
            "nan_normals.gltf",
            gltf_with(&with_bin(|b| set_f32(b, 48 + 8, f32::NAN)), |_| {}),
        ),
        (
            "huge_node_scale.gltf",
            gltf_edit(|j| j["nodes"][0]["scale"] = json!([1e30, 1e30, 1e30])),
        ),
        ("inf_node_scale.gltf", {
            // 1e39 is no f32: the parser refuses it as out of range.
            let g = gltf_edit(|j| j["nodes"][0]["scale"] = json!([7.0, 1.0, 1.0]));
            String::from_utf8(g)
                .unwrap()
                .replacen("[7.0,1.0,1.0]", "[1e39,1.0,1.0]", 1)
                .into_bytes()
        }),
        // Modes and empty meshes.
        (
            "points_only.gltf",
            gltf_edit(|j| j["meshes"][0]["primitives"][0]["mode"] = json!(0)),
        ),
        (
            "lines_and_triangles.gltf",
            gltf_edit(|j| {
                let mut lines = j["meshes"][0]["primitives"][0].clone();
                lines["mode"] = json!(1);
                j["meshes"][0]["primitives"]
                    .as_array_mut()
                    .unwrap()
                    .insert(0, lines);
            }),
        ),
        (
            "empty_primitive_list.gltf",
            gltf_edit(|j| j["meshes"][0]["primitives"] = json!([])),
        ),
        (
            "no_mesh_in_scene.gltf",
            gltf_edit(|j| {
                j["nodes"][0].as_object_mut().unwrap().remove("mesh");
            }),
        ),
        (
            "no_scene.gltf",
            gltf_edit(|j| {
                let o = j.as_object_mut().unwrap();
                o.remove("scene");
                o.remove("scenes");
            }),
        ),
        // Node graphs.
        (
            "cyclic_nodes.gltf",
            gltf_edit(|j| j["nodes"] = json!([{ "children": [1] }, { "mesh": 0, "children": [0] }])),
        ),
        (
            "self_parent_node.gltf",
            gltf_edit(|j| j["nodes"] = json!([{ "mesh": 0, "children": [0] }])),
        ),
        (
            "shared_child_node.gltf",
            gltf_edit(|j| {
                j["nodes"] = json!([{ "children": [2] }, { "children": [2] }, { "mesh": 0 }]);
                j["scenes"][0]["nodes"] = json!([0, 1]);
            }),
        ),
        ("deep_nodes.gltf", chain(300)),
        (
            "node_index_out_of_range.gltf",
            gltf_edit(|j| j["scenes"][0]["nodes"] = json!([5])),
        ),
        // JSON damage.
        ("invalid_utf8.gltf", {
            let mut g = gltf_edit(|j| j["meshes"][0]["name"] = json!("QUAD"));
            let at = g.windows(4).position(|w| w == b"QUAD").unwrap();
            g[at] = 0xff;
            g[at + 1] = 0xfe;
            g
        }),
        ("truncated_json.gltf", {
            let g = gltf_edit(|_| {});
            g[..g.len() / 2].to_vec()
        }),
        ("not_json.gltf", (0..=255u8).cycle().take(600).collect()),
        (
            "wrong_version.gltf",
            gltf_edit(|j| j["asset"]["version"] = json!("1.0")),
        ),
        ("deeply_nested_json.gltf", {
            let mut s = "[".repeat(100_000);
            s.push_str(&"]".repeat(100_000));
            s.into_bytes()
        }),
        // URIs and confinement.
        (
            "uri_parent_dir.gltf",
            gltf_edit(|j| j["buffers"][0]["uri"] = json!("../hostile.rs")),
        ),
        (
            "uri_percent_parent.gltf",
            gltf_edit(|j| j["buffers"][0]["uri"] = json!("%2e%2e/hostile.rs")),
        ),
        (
            "uri_absolute.gltf",
            gltf_edit(|j| j["buffers"][0]["uri"] = json!("/etc/passwd")),
        ),
        (
            "uri_http.gltf",
            gltf_edit(|j| j["buffers"][0]["uri"] = json!("http://example.com/quad.bin")),
        ),
        (
            "uri_file_scheme.gltf",
            gltf_edit(|j| j["buffers"][0]["uri"] = json!("file:///etc/passwd")),
        ),
        (
            "uri_missing_file.gltf",
            gltf_edit(|j| j["buffers"][0]["uri"] = json!("missing.bin")),
        ),
        (
            "uri_bad_base64.gltf",
            gltf_edit(|j| j["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@")),
        ),
        (
            "buffer_shorter_than_declared.gltf",
            gltf_edit(|j| j["buffers"][0]["byteLength"] = json!(100_000)),
        ),
        (
            "buffer_declares_terabytes.gltf",
            gltf_edit(|j| j["buffers"][0]["byteLength"] = json!(1u64 << 42)),
        ),
        // Images: never decoded, so a huge or hostile one costs nothing and is never opened.
        ("huge_image.png", png_header(1 << 30, 1 << 30)),
        (
            "huge_image.gltf",
            gltf_edit(|j| {
                j["images"] = json!([
                    { "uri": "huge_image.png" },
                    { "uri": data_uri(&png_header(65535, 65535)), "mimeType": "image/png" }
                ]);
                j["textures"] = json!([{ "source": 0 }, { "source": 1 }]);
                j["materials"] = json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
                j["meshes"][0]["primitives"][0]["material"] = json!(0);
            }),
        ),
        // An image outside the folder: never read, so the bake refuses it (it could not carry it).
        (
            "image_outside.gltf",
            gltf_edit(|j| {
                j["images"] = json!([{ "uri": "../../../../etc/shadow" }]);
                j["textures"] = json!([{ "source": 0 }]);
                j["materials"] = json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
                j["meshes"][0]["primitives"][0]["material"] = json!(0);
            }),
        ),
        // Found by fuzzing gltf_json: an image with no data, used by a material (the gltf crate's
        // Image::source panicked: exit 101).
        (
            "image_without_data.gltf",
            gltf_edit(|j| {
                j["images"] = json!([{ "name": "nothing" }]);
                j["textures"] = json!([{ "source": 0 }]);
                j["materials"] = json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
                j["meshes"][0]["primitives"][0]["material"] = json!(0);
            }),
        ),
        (
            "image_view_without_mime_type.gltf",
            gltf_edit(|j| {
                j["images"] = json!([{ "bufferView": 3 }]);
                j["textures"] = json!([{ "source": 0 }]);
                j["materials"] = json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
                j["meshes"][0]["primitives"][0]["material"] = json!(0);
            }),
        ),
        // Several meshes, primitives and materials, each material with its own real image.
        (
            "multi_mesh_multi_material.gltf",
            gltf_edit(|j| {
                j["nodes"] = json!([
                    { "mesh": 0, "children": [1] },
                    { "mesh": 1, "translation": [2, 0, 0] }
                ]);
                let primitive = j["meshes"][0]["primitives"][0].clone();
                let mut second = primitive.clone();
                second["material"] = json!(1);
                let mut first = primitive.clone();
                first["material"] = json!(0);
                let mut third = primitive;
                third["material"] = json!(2);
                j["meshes"] = json!([
                    { "name": "a", "primitives": [first, second] },
                    { "name": "b", "primitives": [third] }
                ]);
                j["images"] = json!([
                    { "uri": data_uri(&solid_png([255, 0, 0, 255])), "mimeType": "image/png" },
                    { "uri": data_uri(&solid_png([0, 255, 0, 255])) }
                ]);
                j["samplers"] = json!([{ "magFilter": 9728, "wrapS": 33071 }]);
                j["textures"] = json!([{ "source": 0, "sampler": 0 }, { "source": 1 }]);
                j["materials"] = json!([
                    { "name": "red", "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } },
                    { "name": "green", "doubleSided": true, "alphaMode": "BLEND",
                      "pbrMetallicRoughness": { "baseColorTexture": { "index": 1 }, "baseColorFactor": [1, 1, 1, 0.5] } },
                    { "name": "blue", "pbrMetallicRoughness": { "baseColorFactor": [0, 0, 1, 1] } }
                ]);
            }),
        ),
        // Memory amplification: 256 nodes x 171 primitives share one 4096-vertex accessor. Each
        // mesh is read once however many nodes show it, so nothing multiplies; every vertex is
        // at the origin, which is refused.
        ("amplified_accessor.bin", vec![0u8; 4096 * 12]),
        (
            "amplified_accessor.gltf",
            serde_json::to_vec(&json!({
                "asset": { "version": "2.0" },
                "scenes": [{ "nodes": (0..256).collect::<Vec<_>>() }],
                "nodes": (0..256).map(|_| json!({ "mesh": 0 })).collect::<Vec<_>>(),
                "meshes": [{ "primitives": (0..171).map(|_| json!({ "attributes": { "POSITION": 0 } })).collect::<Vec<_>>() }],
                "buffers": [{ "uri": "amplified_accessor.bin", "byteLength": 4096 * 12 }],
                "bufferViews": [{ "buffer": 0, "byteLength": 4096 * 12 }],
                "accessors": [{ "bufferView": 0, "componentType": 5126, "count": 4096, "type": "VEC3",
                                "min": [0, 0, 0], "max": [0, 0, 0] }]
            }))
            .unwrap(),
        ),
        // OBJ.
        ("empty.obj", Vec::new()),
        ("obj_no_faces.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n".to_vec()),
        (
            "obj_index_out_of_range.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(),
        ),
        (
            "obj_zero_index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n".to_vec(),
        ),
        (
            "obj_negative_index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -9\n".to_vec(),
        ),
        (
            "obj_huge_index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n".to_vec(),
        ),
        (
            "obj_nan.obj",
            b"v 0 0 0\nv nan 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n".to_vec(),
        ),
        (
            "obj_inf.obj",
            b"v 0 0 0\nv inf 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n".to_vec(),
        ),
        (
            "obj_invalid_utf8.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\xff\xfe\nf 1 2 3\n".to_vec(),
        ),
        (
            "obj_garbage.obj",
            (0..=255u8).rev().cycle().take(600).collect(),
        ),
        (
            "obj_mtllib_device.obj",
            b"mtllib /dev/zero\nmtllib ../../../../etc/passwd\nusemtl x\no tri\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n"
                .to_vec(),
        ),
        ("unknown_extension.stl", b"solid x\nendsolid x\n".to_vec()),
    ];
    v.sort_by(|a, b| a.0.cmp(b.0));
    v
}
