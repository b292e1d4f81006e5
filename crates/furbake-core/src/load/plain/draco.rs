//! Draco-compressed primitives (`KHR_draco_mesh_compression`): the bytes of the bufferView the
//! extension names, decoded by `draco-core` (pure Rust, no `unsafe`) into a triangle list and
//! one float array per attribute, in glTF's meaning of the values.
//!
//! The input is hostile: the decoder's own ceilings are set from the caller's memory budget
//! before it allocates, and everything it hands back (face corners, point-to-value maps, value
//! bytes) is checked again here, so a malformed stream is an `Err`, never a panic or a silent
//! zero.

use draco_core::{DataType, DecodeLimits, DecoderBuffer, Mesh, MeshDecoder, PointIndex};
use gltf_json::accessor::ComponentType;

/// One entry of the extension's `attributes` map, with what the primitive's accessor for that
/// semantic declares (its `type`, `componentType` and `normalized`). The accessor decides how
/// the decoded values are read, as in every Draco-aware glTF reader: Draco's own `normalized`
/// flag is left unset by encoders even for colours, so it is ignored.
#[derive(Clone, Copy, Debug)]
pub struct Wanted<'a> {
    /// e.g. "POSITION", "TEXCOORD_0".
    pub semantic: &'a str,
    /// The Draco attribute's unique id (the map's value).
    pub id: u32,
    /// Components per value from the accessor's `type` (SCALAR 1 ..= VEC4 4); the Draco
    /// attribute must have as many.
    pub components: usize,
    pub component_type: ComponentType,
    pub normalized: bool,
}

/// A Draco-compressed primitive decoded (`KHR_draco_mesh_compression`).
#[derive(Debug)]
pub struct DecodedDraco {
    /// Triangle list, every index below the attributes' count.
    pub indices: Vec<u32>,
    /// One entry per [`Wanted`], in the order asked.
    pub attributes: Vec<DecodedAttribute>,
}

/// One attribute of a decoded primitive: `values.len() / components` values (Draco's point
/// count, the same for every attribute; it replaces the accessors' `count`, which the
/// extension lets differ).
#[derive(Debug)]
pub struct DecodedAttribute {
    pub semantic: String,
    /// 1..=4.
    pub components: usize,
    /// `count * components` floats in glTF's meaning of the accessor:
    /// - `FLOAT`: the values (quantized ones dequantized by Draco's own transform);
    /// - a normalized integer type (`COLOR_n`, `TEXCOORD_n`, `WEIGHTS_n` as u8/u16): the
    ///   integers mapped to [0, 1] or [-1, 1] by [`gltf_float`];
    /// - an integer type not normalized (`JOINTS_n`, custom attributes): the integers exactly.
    ///
    /// An integer outside the accessor's type, or a float stored under an integer accessor,
    /// is refused rather than clamped or cast.
    pub values: Vec<f32>,
}

/// Decode `bytes` (the bufferView the extension names) into the attributes asked for.
/// `max_bytes` bounds what the decode may allocate (the decoder's own storage and the
/// returned arrays alike), like `LoadOptions::max_bytes`. Errors are plain messages starting
/// "Draco data: "; the caller names the file and the primitive.
pub fn decode(bytes: &[u8], attributes: &[Wanted], max_bytes: u64) -> Result<DecodedDraco, String> {
    let mesh = decode_mesh(bytes, max_bytes)?;
    let points = mesh.num_points();
    let faces = mesh.faces();
    if faces.is_empty() {
        return Err("Draco data: no triangles (a point cloud is not a mesh primitive)".into());
    }
    // What the caller will hold: u32 indices and one f32 per component.
    let out_bytes = (faces.len() as u128) * 12
        + attributes
            .iter()
            .map(|w| (points as u128) * (w.components as u128) * 4)
            .sum::<u128>();
    if out_bytes > max_bytes as u128 {
        return Err(format!(
            "Draco data: decodes to {out_bytes} bytes, over the limit of {max_bytes}"
        ));
    }
    let mut indices = Vec::with_capacity(faces.len() * 3);
    for (f, face) in faces.iter().enumerate() {
        for &PointIndex(p) in face {
            if p as usize >= points {
                return Err(format!(
                    "Draco data: triangle {f} names point {p}, the mesh has {points}"
                ));
            }
            indices.push(p);
        }
    }
    let attributes = attributes
        .iter()
        .map(|w| decode_attribute(&mesh, w))
        .collect::<Result<_, _>>()?;
    Ok(DecodedDraco {
        indices,
        attributes,
    })
}

fn decode_mesh(bytes: &[u8], max_bytes: u64) -> Result<Mesh, String> {
    // A point holds at least one 1-byte component and a face three 4-byte corners: the
    // counts' ceilings follow from the byte budget, and the decoder checks them before it
    // allocates.
    let limits = DecodeLimits::default()
        .with_max_decoded_bytes(max_bytes)
        .with_max_points(max_bytes)
        .with_max_faces(max_bytes / 12);
    let mut buffer = DecoderBuffer::new(bytes).with_limits(limits);
    let mut mesh = Mesh::new();
    MeshDecoder::new()
        .decode(&mut buffer, &mut mesh)
        .map_err(|e| format!("Draco data: {e}"))?;
    Ok(mesh)
}

fn decode_attribute(mesh: &Mesh, w: &Wanted) -> Result<DecodedAttribute, String> {
    let name = format!("attribute id {} ({})", w.id, w.semantic);
    let attribute = mesh
        .attribute_by_unique_id(w.id)
        .ok_or_else(|| format!("Draco data: {name} is not in the mesh"))?;
    let components = attribute.num_components() as usize;
    if components != w.components {
        return Err(format!(
            "Draco data: {name} has {components} components, its accessor {}",
            w.components
        ));
    }
    if !(1..=4).contains(&components) {
        return Err(format!("Draco data: {name} has {components} components"));
    }
    if w.normalized && matches!(w.component_type, ComponentType::F32 | ComponentType::U32) {
        return Err(format!(
            "Draco data: {name}: its accessor is {:?} and normalized, which glTF forbids",
            w.component_type
        ));
    }
    let data_type = attribute.data_type();
    let width = data_type.byte_length();
    let float = matches!(data_type, DataType::Float32 | DataType::Float64);
    if width == 0 || matches!(data_type, DataType::Int64 | DataType::Uint64) {
        return Err(format!(
            "Draco data: {name} is stored as {data_type:?}, which no glTF accessor holds"
        ));
    }
    if float && w.component_type != ComponentType::F32 {
        return Err(format!(
            "Draco data: {name} holds floats, its accessor is {:?}{}",
            w.component_type,
            if w.normalized { " normalized" } else { "" }
        ));
    }
    let stride = usize::try_from(attribute.byte_stride())
        .ok()
        .filter(|&s| s >= components * width)
        .ok_or_else(|| format!("Draco data: {name} has a byte stride under its value size"))?;
    let data = attribute.buffer().data();
    let (unique, points) = (attribute.size(), mesh.num_points());
    let mut values = Vec::with_capacity(points * components);
    for point in 0..points {
        let index = attribute.mapped_index(PointIndex(point as u32)).0 as usize;
        let value = (index < unique)
            .then(|| index.checked_mul(stride))
            .flatten()
            .and_then(|start| data.get(start..start.checked_add(components * width)?))
            .ok_or_else(|| format!("Draco data: {name} has no value for point {point}"))?;
        for bytes in value.chunks_exact(width) {
            let v = scalar(data_type, bytes);
            values.push(
                gltf_float(w.component_type, w.normalized, v).ok_or_else(|| {
                    format!(
                        "Draco data: {name} holds {v}, outside its accessor's {:?}",
                        w.component_type
                    )
                })?,
            );
        }
    }
    Ok(DecodedAttribute {
        semantic: w.semantic.to_owned(),
        components,
        values,
    })
}

/// One stored component, exactly (every type `decode_attribute` admits fits an f64).
fn scalar(data_type: DataType, b: &[u8]) -> f64 {
    let b4 = |b: &[u8]| [b[0], b[1], b[2], b[3]];
    match data_type {
        DataType::Int8 => b[0] as i8 as f64,
        DataType::Uint8 | DataType::Bool => b[0] as f64,
        DataType::Int16 => i16::from_le_bytes([b[0], b[1]]) as f64,
        DataType::Uint16 => u16::from_le_bytes([b[0], b[1]]) as f64,
        DataType::Int32 => i32::from_le_bytes(b4(b)) as f64,
        DataType::Uint32 => u32::from_le_bytes(b4(b)) as f64,
        DataType::Float32 => f32::from_le_bytes(b4(b)) as f64,
        DataType::Float64 => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
        // Refused by `decode_attribute` before any value is read.
        DataType::Int64 | DataType::Uint64 | DataType::Invalid => f64::NAN,
    }
}

/// An accessor component's value `v` as glTF reads it: a float as is; an integer of the
/// accessor's type exactly, or, normalized, mapped to [0, 1] (unsigned) or [-1, 1] (signed,
/// `max(v / MAX, -1)`). `None` when `v` is not a value of that type (not an integer, out of
/// its range, a `UNSIGNED_INT` that a float cannot hold exactly, or a normalized `UNSIGNED_INT`).
pub(crate) fn gltf_float(ty: ComponentType, normalized: bool, v: f64) -> Option<f32> {
    let (min, max) = match ty {
        ComponentType::F32 => return Some(v as f32),
        ComponentType::I8 => (i8::MIN as f64, i8::MAX as f64),
        ComponentType::U8 => (0.0, u8::MAX as f64),
        ComponentType::I16 => (i16::MIN as f64, i16::MAX as f64),
        ComponentType::U16 => (0.0, u16::MAX as f64),
        // Not a vertex attribute type in glTF 2.0; a custom attribute may still use it.
        ComponentType::U32 if !normalized => (0.0, (1u32 << f32::MANTISSA_DIGITS) as f64),
        ComponentType::U32 => return None,
    };
    if v.fract() != 0.0 || !(min..=max).contains(&v) {
        return None;
    }
    Some(if normalized {
        (v / max).max(-1.0) as f32
    } else {
        v as f32
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use gltf_json::accessor::ComponentType as C;
    use std::path::PathBuf;

    // The fixtures: `tests/data/draco/grid.mjs` writes the grid (the same formulas as `grid`
    // below) uncompressed, and @gltf-transform/cli 4.5.1 compresses it, in a scratch folder:
    //   npm install @gltf-transform/cli && node grid.mjs grid.glb
    //   npx gltf-transform draco grid.glb edgebreaker.glb
    //     (edgebreaker; quantized: position 14 bits, normal 10, texcoord 12, generic 12)
    //   npx gltf-transform draco grid.glb sequential.glb --method sequential --quantize-position 0
    //     (sequential; positions raw floats, the rest quantized as above)
    const W: usize = 20;
    const H: usize = 15;

    /// The uncompressed grid: one vertex per (i, j), with every attribute kind.
    struct Grid {
        position: Vec<[f32; 3]>,
        normal: Vec<[f32; 3]>,
        uv: Vec<[f32; 2]>,
        color: Vec<[f32; 4]>,
        joints: Vec<[f32; 4]>,
        weights: Vec<[f32; 4]>,
        heat: Vec<f32>,
        triangles: Vec<[usize; 3]>,
    }

    fn grid() -> Grid {
        let mut g = Grid {
            position: vec![],
            normal: vec![],
            uv: vec![],
            color: vec![],
            joints: vec![],
            weights: vec![],
            heat: vec![],
            triangles: vec![],
        };
        let (w1, h1) = ((W - 1) as f64, (H - 1) as f64);
        for j in 0..H {
            for i in 0..W {
                let (x, y) = (i as f64, j as f64);
                g.position.push([
                    (x / w1) as f32,
                    (y / h1) as f32,
                    ((i * j % 5) as f64 / 8.0) as f32,
                ]);
                let (a, b, c) = (x - 9.5, y - 7.0, 10.0);
                let l = (a * a + b * b + c * c).sqrt();
                g.normal
                    .push([(a / l) as f32, (b / l) as f32, (c / l) as f32]);
                g.uv.push([(x / w1) as f32, (1.0 - y / h1) as f32]);
                let u8n = |v: usize| v as f32 / 255.0;
                g.color
                    .push([u8n(i * 13), u8n(j * 17), u8n((i + j) * 5), 1.0]);
                g.joints
                    .push([(i % 4) as f32, (j % 5) as f32, ((i + j) % 7) as f32, 9.0]);
                g.weights
                    .push([(x / 38.0) as f32, (0.5 - x / 38.0) as f32, 0.25, 0.25]);
                g.heat.push(((i * j) as f64 / 100.0) as f32);
            }
        }
        for j in 0..H - 1 {
            for i in 0..W - 1 {
                let (a, c) = (j * W + i, (j + 1) * W + i);
                g.triangles.push([a, a + 1, c]);
                g.triangles.push([a + 1, c + 1, c]);
            }
        }
        g
    }

    fn fixture(name: &str) -> (serde_json::Value, Vec<u8>) {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/draco")
            .join(name);
        let glb = std::fs::read(&path).unwrap();
        let u32_at = |o: usize| u32::from_le_bytes(glb[o..o + 4].try_into().unwrap()) as usize;
        let json_len = u32_at(12);
        let json = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
        let bin = 20 + json_len;
        (json, glb[bin + 8..bin + 8 + u32_at(bin)].to_vec())
    }

    /// One entry of the extension's map with its accessor: semantic, Draco id, components,
    /// componentType, normalized.
    type Entry = (String, u32, usize, C, bool);

    /// The extension's bufferView bytes and its map.
    fn draco_primitive(name: &str) -> (Vec<u8>, Vec<Entry>) {
        let (json, bin) = fixture(name);
        let primitive = &json["meshes"][0]["primitives"][0];
        let ext = &primitive["extensions"]["KHR_draco_mesh_compression"];
        let view = &json["bufferViews"][ext["bufferView"].as_u64().unwrap() as usize];
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let bytes = bin[offset..offset + view["byteLength"].as_u64().unwrap() as usize].to_vec();
        let wanted = ext["attributes"]
            .as_object()
            .unwrap()
            .iter()
            .map(|(semantic, id)| {
                let accessor = &json["accessors"]
                    [primitive["attributes"][semantic].as_u64().unwrap() as usize];
                let components = match accessor["type"].as_str().unwrap() {
                    "SCALAR" => 1,
                    "VEC2" => 2,
                    "VEC3" => 3,
                    "VEC4" => 4,
                    t => panic!("{t}"),
                };
                let ty = match accessor["componentType"].as_u64().unwrap() {
                    5121 => C::U8,
                    5123 => C::U16,
                    5126 => C::F32,
                    t => panic!("{t}"),
                };
                let normalized = accessor["normalized"].as_bool().unwrap_or(false);
                (
                    semantic.clone(),
                    id.as_u64().unwrap() as u32,
                    components,
                    ty,
                    normalized,
                )
            })
            .collect();
        (bytes, wanted)
    }

    fn wanted(list: &[Entry]) -> Vec<Wanted<'_>> {
        list.iter()
            .map(
                |(semantic, id, components, component_type, normalized)| Wanted {
                    semantic,
                    id: *id,
                    components: *components,
                    component_type: *component_type,
                    normalized: *normalized,
                },
            )
            .collect()
    }

    const LIMIT: u64 = 64 << 20;

    /// Largest per-component difference between decoded values and the grid's, over all points
    /// (`to_grid` maps each decoded point to its grid vertex).
    fn max_error(got: &DecodedAttribute, want: &[f32], n: usize, to_grid: &[usize]) -> f32 {
        assert_eq!(got.components, n, "{}", got.semantic);
        assert_eq!(got.values.len(), to_grid.len() * n, "{}", got.semantic);
        let mut worst = 0.0f32;
        for (p, &v) in to_grid.iter().enumerate() {
            for c in 0..n {
                worst = worst.max((got.values[p * n + c] - want[v * n + c]).abs());
            }
        }
        worst
    }

    /// Decode a fixture and compare it with the grid: the same triangles (as a soup of grid
    /// vertices, found by position, each triangle's winding kept) and every attribute within
    /// its quantization step. `position_step`: the quantization step of the positions (their
    /// range is 1), 0 for raw floats.
    fn compare(name: &str, position_step: f32) {
        let (bytes, list) = draco_primitive(name);
        let d = decode(&bytes, &wanted(&list), LIMIT).unwrap();
        let g = grid();
        let semantics: Vec<_> = d.attributes.iter().map(|a| a.semantic.as_str()).collect();
        let order: Vec<_> = list.iter().map(|(s, ..)| s.as_str()).collect();
        assert_eq!(semantics, order, "in the order asked");

        // Each decoded point is the grid vertex nearest its position (grid spacing 1/19).
        let pos = &d.attributes[0];
        assert_eq!(pos.semantic, "POSITION");
        let points = pos.values.len() / 3;
        assert_eq!(points, W * H, "{name}: no vertex split or lost");
        let to_grid: Vec<usize> = (0..points)
            .map(|p| {
                let q = &pos.values[p * 3..p * 3 + 3];
                let d2 = |v: &[f32; 3]| (0..3).map(|c| (q[c] - v[c]).powi(2)).sum::<f32>();
                (0..g.position.len())
                    .min_by(|&a, &b| d2(&g.position[a]).total_cmp(&d2(&g.position[b])))
                    .unwrap()
            })
            .collect();
        let mut seen = to_grid.clone();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), W * H, "{name}: every grid vertex decoded once");

        // The triangle soup, each rotated to start at its smallest vertex (winding kept).
        let canonical = |t: [usize; 3]| {
            let r = (0..3).min_by_key(|&k| t[k]).unwrap();
            [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
        };
        let mut got: Vec<_> = d
            .indices
            .chunks_exact(3)
            .map(|t| canonical([0, 1, 2].map(|k| to_grid[t[k] as usize])))
            .collect();
        let mut want: Vec<_> = g.triangles.iter().map(|&t| canonical(t)).collect();
        got.sort_unstable();
        want.sort_unstable();
        assert_eq!(got, want, "{name}: the same triangles, the same winding");

        let flat = |v: &[[f32; 3]]| v.iter().flatten().copied().collect::<Vec<_>>();
        let flat2 = |v: &[[f32; 2]]| v.iter().flatten().copied().collect::<Vec<_>>();
        let flat4 = |v: &[[f32; 4]]| v.iter().flatten().copied().collect::<Vec<_>>();
        let by = |s: &str| d.attributes.iter().find(|a| a.semantic == s).unwrap();
        // Draco rounds to the nearest step: within half of one (and f32 rounding).
        let e = max_error(pos, &flat(&g.position), 3, &to_grid);
        assert!(
            e <= position_step / 2.0 + 1e-6,
            "{name}: position off by {e}"
        );
        // Octahedral normals, 10 bits: about 2 / 1023 per component at worst.
        let e = max_error(by("NORMAL"), &flat(&g.normal), 3, &to_grid);
        assert!(e < 4e-3, "{name}: normal off by {e}");
        // UVs, 12 bits over a range of 1.
        let e = max_error(by("TEXCOORD_0"), &flat2(&g.uv), 2, &to_grid);
        assert!(e <= 0.5 / 4095.0 + 1e-6, "{name}: uv off by {e}");
        // Stored as u8 (integers, losslessly), read normalized: exactly the glTF floats.
        assert_eq!(max_error(by("COLOR_0"), &flat4(&g.color), 4, &to_grid), 0.0);
        assert_eq!(
            max_error(by("JOINTS_0"), &flat4(&g.joints), 4, &to_grid),
            0.0
        );
        // Floats in [0, 0.5], 12 bits.
        let e = max_error(by("WEIGHTS_0"), &flat4(&g.weights), 4, &to_grid);
        assert!(e <= 0.5 * 0.5 / 4095.0 + 1e-6, "{name}: weights off by {e}");
        // A custom scalar: the generic attribute, 12 bits over [0, 2.66].
        let e = max_error(by("_HEAT"), &g.heat, 1, &to_grid);
        assert!(e <= 0.5 * 2.66 / 4095.0 + 1e-6, "{name}: _HEAT off by {e}");
    }

    #[test]
    fn edgebreaker_quantized_decodes_to_the_same_mesh() {
        compare("edgebreaker.glb", 1.0 / 16383.0);
    }

    #[test]
    fn sequential_raw_positions_decode_to_the_same_mesh() {
        compare("sequential.glb", 0.0);
    }

    #[test]
    fn accessor_mismatches_are_refused_by_name() {
        let (bytes, list) = draco_primitive("edgebreaker.glb");
        let base = wanted(&list);
        let with = |f: &dyn Fn(&mut Wanted)| {
            let mut w = base.clone();
            let color = w.iter_mut().find(|w| w.semantic == "COLOR_0").unwrap();
            f(color);
            decode(&bytes, &w, LIMIT).unwrap_err()
        };
        let e = with(&|w| w.id = 99);
        assert_eq!(
            e,
            "Draco data: attribute id 99 (COLOR_0) is not in the mesh"
        );
        let e = with(&|w| w.components = 3);
        assert!(
            e.contains("(COLOR_0) has 4 components, its accessor 3"),
            "{e}"
        );
        // u8 values under an I8 accessor: 200 is no I8.
        let e = with(&|w| w.component_type = C::I8);
        assert!(
            e.contains("(COLOR_0) holds") && e.contains("outside its accessor's I8"),
            "{e}"
        );
        let e = with(&|w| w.component_type = C::F32);
        assert!(e.contains("FLOAT") || e.contains("F32"), "{e}");
        // Floats under an integer accessor.
        let mut w = base.clone();
        w.iter_mut()
            .find(|w| w.semantic == "NORMAL")
            .unwrap()
            .component_type = C::I16;
        let e = decode(&bytes, &w, LIMIT).unwrap_err();
        assert!(
            e.contains("(NORMAL) holds floats, its accessor is I16"),
            "{e}"
        );
        // The same colours read unnormalized are the stored integers.
        let mut w = base.clone();
        w.iter_mut()
            .find(|w| w.semantic == "COLOR_0")
            .unwrap()
            .normalized = false;
        let d = decode(&bytes, &w, LIMIT).unwrap();
        let color = d
            .attributes
            .iter()
            .find(|a| a.semantic == "COLOR_0")
            .unwrap();
        assert!(color
            .values
            .iter()
            .all(|v| v.fract() == 0.0 && (0.0..=255.0).contains(v)));
        assert!(color.values.contains(&247.0), "i * 13 for i = 19");
    }

    #[test]
    fn a_budget_under_the_mesh_is_refused() {
        let (bytes, list) = draco_primitive("sequential.glb");
        let e = decode(&bytes, &wanted(&list), 4096).unwrap_err();
        assert!(e.starts_with("Draco data: "), "{e}");
        assert!(
            decode(&bytes, &wanted(&list), 64 << 10).is_ok(),
            "the grid fits 64 KiB"
        );
    }

    #[test]
    fn gltf_float_follows_the_spec() {
        assert_eq!(gltf_float(C::U8, true, 255.0), Some(1.0));
        assert_eq!(gltf_float(C::U16, true, 65535.0), Some(1.0));
        assert_eq!(gltf_float(C::I8, true, -128.0), Some(-1.0));
        assert_eq!(gltf_float(C::I16, true, -32767.0), Some(-1.0));
        assert_eq!(gltf_float(C::U8, false, 7.0), Some(7.0));
        assert_eq!(gltf_float(C::U8, false, 256.0), None);
        assert_eq!(gltf_float(C::U16, false, -1.0), None);
        assert_eq!(gltf_float(C::U16, false, 0.5), None);
        assert_eq!(gltf_float(C::U32, false, 16_777_216.0), Some(16_777_216.0));
        assert_eq!(gltf_float(C::U32, false, 16_777_217.0), None);
        assert_eq!(gltf_float(C::U32, true, 1.0), None);
        assert_eq!(gltf_float(C::F32, false, 0.25), Some(0.25));
    }

    /// Cut short at every length and with bytes flipped all through: an error every time a
    /// decode fails, never a panic (the fuzz target `draco` goes further).
    #[test]
    fn corrupt_and_truncated_streams_are_errors() {
        for name in ["edgebreaker.glb", "sequential.glb"] {
            let (bytes, list) = draco_primitive(name);
            let w = wanted(&list);
            for len in 0..bytes.len() {
                let r = decode(&bytes[..len], &w, LIMIT);
                assert!(r.is_err(), "{name} cut to {len} bytes decodes");
                assert!(r.unwrap_err().starts_with("Draco data: "));
            }
            let mut failed = 0;
            for at in (0..bytes.len()).step_by(7) {
                let mut b = bytes.clone();
                b[at] ^= 0x5a;
                failed += decode(&b, &w, LIMIT).is_err() as usize;
            }
            // The header and the connectivity are checked: some flips must be caught.
            assert!(failed > 0, "{name}: no corruption was noticed");
        }
        assert!(decode(b"DRACO", &[], LIMIT).is_err());
        assert!(decode(b"", &[], LIMIT).is_err());
    }
}
