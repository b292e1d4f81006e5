//! Reading a baked file back ([`read_baked`]) and checking it against the format contract in
//! FORMAT.md ([`check`]). The viewer renders what `read_baked` returns; tests and
//! `furbake inspect` report what `check` finds.

use std::path::Path;

use gltf::mesh::Semantic;
use serde::Serialize;

use crate::{
    error::{Error, Result},
    load::gltf::check_accessor,
    noise::NoiseTexture,
    params::{ExtrasRoot, FurExtras, FORMAT_VERSION},
};

/// The merged buffer of a baked file, decoded.
#[derive(Debug, Clone)]
pub struct BakedFile {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub texcoord1: Vec<[f32; 2]>,
    pub layers: Vec<f32>,
    pub directions: Vec<[f32; 3]>,
    pub colors: Vec<[f32; 4]>,
    pub joints: Option<Vec<[u16; 4]>>,
    pub weights: Option<Vec<[f32; 4]>>,
    pub skin_indices: Vec<u32>,
    pub fur_indices: Vec<u32>,
    /// Index lists of the levels of detail beyond 0 (`extras.lods[1..]`), in level order.
    pub lod_indices: Vec<Vec<u32>>,
    /// POSITION accessor's declared min and max.
    pub position_min_max: Option<([f32; 3], [f32; 3])>,
    pub extras: FurExtras,
    pub noise: NoiseTexture,
    /// Attribute names as stored, in file order.
    pub attribute_names: Vec<String>,
    pub file_bytes: u64,
    /// Whether the file uses KHR_mesh_quantization (values above are dequantised).
    pub quantized: bool,
    /// `_FUR_MASK` (length, density factors), present with masks.
    pub masks: Option<Vec<[f32; 2]>>,
    /// Bytes per attribute / index list in the buffer, in file order.
    pub size_budget: Vec<(String, u64)>,
}

/// Read a float-valued attribute whatever its storage: FLOAT, or (KHR_mesh_quantization)
/// normalised or plain 8/16-bit integers, decoded to f32 by the glTF rules.
fn read_float_attr<const N: usize>(
    primitive: &gltf::Primitive,
    semantic: Semantic,
    buffers: &[Vec<u8>],
) -> std::result::Result<Option<(Vec<[f32; N]>, bool)>, String> {
    use gltf::accessor::DataType;
    let Some(accessor) = primitive.get(&semantic) else {
        return Ok(None);
    };
    check_accessor(&accessor, buffers, "fur primitive")?;
    if accessor.dimensions().multiplicity() != N {
        return Err(format!(
            "{semantic:?}: {:?} elements, expected {N} components",
            accessor.dimensions()
        ));
    }
    let view = accessor
        .view()
        .ok_or_else(|| format!("{semantic:?} has no buffer view"))?;
    let data = &buffers[view.buffer().index()][view.offset()..view.offset() + view.length()];
    let size = accessor.data_type().size();
    let stride = view.stride().unwrap_or(accessor.size());
    let normalized = accessor.normalized();
    let decode = |b: &[u8]| -> f32 {
        match (accessor.data_type(), normalized) {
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
    };
    let out = (0..accessor.count())
        .map(|i| {
            let e = accessor.offset() + i * stride;
            std::array::from_fn(|c| decode(&data[e + c * size..e + (c + 1) * size]))
        })
        .collect();
    Ok(Some((out, accessor.data_type() != DataType::F32)))
}

fn read_attr<T: gltf::accessor::Item>(
    primitive: &gltf::Primitive,
    semantic: Semantic,
    buffers: &[Vec<u8>],
) -> std::result::Result<Option<Vec<T>>, String> {
    let Some(accessor) = primitive.get(&semantic) else {
        return Ok(None);
    };
    check_accessor(&accessor, buffers, "fur primitive")?;
    // The reader slices elements by T's size: another size would make it panic.
    if accessor.size() != std::mem::size_of::<T>() {
        return Err(format!(
            "{semantic:?}: {}-byte elements, expected {}",
            accessor.size(),
            std::mem::size_of::<T>()
        ));
    }
    let iter =
        gltf::accessor::Iter::<T>::new(accessor, |b| buffers.get(b.index()).map(Vec::as_slice))
            .ok_or_else(|| format!("cannot read {semantic:?}"))?;
    Ok(Some(iter.collect()))
}

pub fn read_baked(path: &Path) -> Result<BakedFile> {
    let (gltf, buffers) = crate::load::read_document(path)?;
    let file_bytes = std::fs::metadata(path)
        .map_err(|source| Error::Io {
            path: path.into(),
            source,
        })?
        .len();
    let bad = |message: String| Error::Gltf {
        path: path.into(),
        message,
    };
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let mesh = gltf.meshes().next().ok_or_else(|| bad("no mesh".into()))?;
    let extras: FurExtras = mesh
        .extras()
        .as_ref()
        .and_then(|raw| serde_json::from_str::<ExtrasRoot>(raw.get()).ok())
        .map(|r| r.furbake)
        .ok_or_else(|| bad("not a furbake file: the mesh has no extras.furbake".into()))?;
    if extras.format_version != FORMAT_VERSION {
        return Err(bad(format!(
            "furbake format version {} (this build reads {FORMAT_VERSION})",
            extras.format_version
        )));
    }
    let prims: Vec<_> = mesh.primitives().collect();
    let (skin, fur) = (
        prims
            .get(extras.primitives.skin as usize)
            .ok_or_else(|| bad("skin primitive missing".into()))?,
        prims
            .get(extras.primitives.fur as usize)
            .ok_or_else(|| bad("fur primitive missing".into()))?,
    );
    fn need<T>(v: Option<T>, name: &str, path: &Path) -> Result<T> {
        v.ok_or_else(|| Error::Gltf {
            path: path.into(),
            message: format!("fur primitive has no {name}"),
        })
    }
    macro_rules! floats {
        ($n:literal, $semantic:expr, $name:literal) => {
            need(
                read_float_attr::<$n>(fur, $semantic, &buffers).map_err(bad)?,
                $name,
                path,
            )?
        };
    }
    let (mut positions, quantized_positions) = floats!(3, Semantic::Positions, "POSITION");
    let (normals, _) = floats!(3, Semantic::Normals, "NORMAL");
    let (uvs, _) = floats!(2, Semantic::TexCoords(0), "TEXCOORD_0");
    let (texcoord1, quantized_layers) = floats!(2, Semantic::TexCoords(1), "TEXCOORD_1");
    let (layers, _) = floats!(1, Semantic::Extras("LAYER".into()), "_LAYER");
    let layers: Vec<f32> = layers.into_iter().map(|[l]| l).collect();
    let (directions, _) = floats!(
        3,
        Semantic::Extras("FUR_DIRECTION".into()),
        "_FUR_DIRECTION"
    );
    let (colors, _) = floats!(4, Semantic::Colors(0), "COLOR_0");
    let masks = read_float_attr::<2>(fur, Semantic::Extras("FUR_MASK".into()), &buffers)
        .map_err(bad)?
        .map(|(m, _)| m);
    let quantized = quantized_positions || quantized_layers;
    // KHR_mesh_quantization: the mesh's node transform dequantises the positions.
    let node = gltf
        .nodes()
        .find(|n| n.mesh().is_some_and(|m| m.index() == mesh.index()));
    let dequantise = glam::Mat4::from_cols_array_2d(
        &node.map_or(glam::Mat4::IDENTITY.to_cols_array_2d(), |n| {
            n.transform().matrix()
        }),
    );
    if quantized_positions {
        for p in &mut positions {
            *p = dequantise.transform_point3(glam::Vec3::from(*p)).to_array();
        }
    }
    let joints = read_attr::<[u16; 4]>(fur, Semantic::Joints(0), &buffers).map_err(bad)?;
    let weights = read_attr::<[f32; 4]>(fur, Semantic::Weights(0), &buffers).map_err(bad)?;
    let indices = |p: &gltf::Primitive, what: &str| -> std::result::Result<Vec<u32>, String> {
        let accessor = p
            .indices()
            .ok_or(format!("{what} primitive has no indices"))?;
        check_accessor(&accessor, &buffers, what)?;
        use gltf::accessor::DataType;
        if !matches!(
            accessor.data_type(),
            DataType::U8 | DataType::U16 | DataType::U32
        ) {
            return Err(format!("{what} indices are not unsigned integers"));
        }
        let reader = p.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        Ok(reader
            .read_indices()
            .ok_or(format!("cannot read {what} indices"))?
            .into_u32()
            .collect())
    };
    let skin_indices = indices(skin, "skin").map_err(bad)?;
    let fur_indices = indices(fur, "fur").map_err(bad)?;
    let mut lod_indices = Vec::new();
    for lod in extras.lods.iter().filter(|l| l.level > 0) {
        let accessor = gltf.accessors().nth(lod.accessor as usize).ok_or_else(|| {
            bad(format!(
                "LOD {} names accessor {}, which does not exist",
                lod.level, lod.accessor
            ))
        })?;
        check_accessor(&accessor, &buffers, "LOD").map_err(bad)?;
        let list: Vec<u32> = match accessor.data_type() {
            gltf::accessor::DataType::U16 => gltf::accessor::Iter::<u16>::new(accessor, |b| {
                buffers.get(b.index()).map(Vec::as_slice)
            })
            .ok_or_else(|| bad("cannot read a LOD index list".into()))?
            .map(u32::from)
            .collect(),
            gltf::accessor::DataType::U32 => gltf::accessor::Iter::<u32>::new(accessor, |b| {
                buffers.get(b.index()).map(Vec::as_slice)
            })
            .ok_or_else(|| bad("cannot read a LOD index list".into()))?
            .collect(),
            other => return Err(bad(format!("LOD {} indices are {other:?}", lod.level))),
        };
        lod_indices.push(list);
    }
    let position_min_max = fur.get(&Semantic::Positions).and_then(|a| {
        let parse =
            |v: Option<gltf::json::Value>| -> Option<[f32; 3]> { serde_json::from_value(v?).ok() };
        Some((parse(a.min())?, parse(a.max())?))
    });
    // Declared bounds of normalised positions are integers: decode them the way the data is.
    let position_min_max = position_min_max.map(|(lo, hi)| {
        if !quantized_positions {
            return (lo, hi);
        }
        let d = |q: [f32; 3]| {
            dequantise
                .transform_point3(glam::Vec3::from(q.map(|c| (c / 32767.0).max(-1.0))))
                .to_array()
        };
        (d(lo), d(hi))
    });
    let attribute_names = fur.attributes().map(|(s, _)| s.to_string()).collect();
    // The size budget: bytes each attribute, index list and the image take in the buffer.
    let stored = |a: &gltf::Accessor| {
        a.count() as u64 * a.view().and_then(|v| v.stride()).unwrap_or(a.size()) as u64
    };
    let mut size_budget: Vec<(String, u64)> = fur
        .attributes()
        .map(|(s, a)| (s.to_string(), stored(&a)))
        .collect();
    for (name, p) in [("indices (skin)", skin), ("indices (fur)", fur)] {
        if let Some(a) = p.indices() {
            size_budget.push((name.to_string(), stored(&a)));
        }
    }
    for lod in extras.lods.iter().filter(|l| l.level > 0) {
        if let Some(a) = gltf.accessors().nth(lod.accessor as usize) {
            size_budget.push((format!("indices (LOD {})", lod.level), stored(&a)));
        }
    }

    let texture = fur
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()
        .ok_or_else(|| bad("fur material has no baseColorTexture (the noise)".into()))?;
    let png: Vec<u8> = match texture.texture().source().source() {
        gltf::image::Source::View { view, .. } => {
            let data = buffers
                .get(view.buffer().index())
                .ok_or_else(|| bad("noise image buffer missing".into()))?;
            data.get(view.offset()..view.offset() + view.length())
                .ok_or_else(|| bad("noise image view out of range".into()))?
                .to_vec()
        }
        gltf::image::Source::Uri { uri, .. } => {
            match crate::load::uri::resolve(uri, base_dir, false).map_err(bad)? {
                crate::load::uri::Resolved::Data(d) => d,
                crate::load::uri::Resolved::File(p) => {
                    std::fs::read(&p).map_err(|source| Error::Io {
                        path: p.clone(),
                        source,
                    })?
                }
            }
        }
    };
    let mut size_budget = size_budget;
    size_budget.push(("noise image (PNG)".to_string(), png.len() as u64));
    let img = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
        .map_err(|e| bad(format!("noise image: {e}")))?
        .to_rgba8();
    if img.width() != img.height() {
        return Err(bad(format!(
            "noise image is {}x{}, not square",
            img.width(),
            img.height()
        )));
    }
    let noise = NoiseTexture {
        size: img.width(),
        rgba: img.into_raw(),
    };
    Ok(BakedFile {
        positions,
        normals,
        uvs,
        texcoord1,
        layers,
        directions,
        colors,
        joints,
        weights,
        skin_indices,
        fur_indices,
        lod_indices,
        position_min_max,
        extras,
        noise,
        attribute_names,
        file_bytes,
        quantized,
        masks,
        size_budget,
    })
}

/// What `furbake inspect` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub file: String,
    pub format_version: u32,
    pub shells: u32,
    pub base_vertices: usize,
    pub vertices: usize,
    pub triangles: usize,
    pub fur_triangles: usize,
    pub bytes: u64,
    pub layer_min: f32,
    pub layer_max: f32,
    pub length: f32,
    pub noise_kind: String,
    pub noise_size: u32,
    pub attributes: Vec<String>,
    /// Bytes per attribute and index list, and bytes per vertex over all attributes.
    pub size_budget: Vec<(String, u64)>,
    pub bytes_per_vertex: f64,
    pub quantized: bool,
    /// Breaches of the format contract; empty for a good file.
    pub problems: Vec<String>,
}

/// Read `path` and check every rule of FORMAT.md that can be checked from the file alone.
pub fn check(path: &Path) -> Result<Report> {
    let f = read_baked(path)?;
    let mut problems = Vec::new();
    let e = &f.extras;
    let n = e.shells as usize;
    let count = f.positions.len();
    let v = e.base_vertex_count as usize;
    let fin_count = e.fins.as_ref().map_or(0, |fi| fi.edges as usize);
    let shell_vertices = v * (n + 1);
    if v == 0 || count != shell_vertices + 4 * fin_count || e.vertex_count as usize != count {
        problems.push(format!(
            "{count} vertices, expected (shells + 1) × base + 4 × fins = {} × {v} + 4 × {fin_count}",
            n + 1
        ));
    }
    for name in [
        "POSITION",
        "NORMAL",
        "TEXCOORD_0",
        "TEXCOORD_1",
        "_LAYER",
        "_FUR_DIRECTION",
        "COLOR_0",
    ] {
        if !f.attribute_names.iter().any(|a| a == name) {
            problems.push(format!("attribute {name} missing"));
        }
    }
    let mut worst_root = 0f32;
    let extent = f.position_min_max.map_or(1.0, |(lo, hi)| {
        (0..3)
            .map(|i| hi[i].abs().max(lo[i].abs()))
            .fold(0.0, f32::max)
    });
    // Quantised files: 16-bit positions and 8-bit directions move the extrusion line a little.
    let (tolerance, unit_tolerance) = if f.quantized {
        (0.02 * e.length + 4.0 * extent / 32767.0, 0.02)
    } else {
        (1e-4 * e.length.max(f32::MIN_POSITIVE) + 1e-5 * extent, 1e-4)
    };
    if v > 0 && count == shell_vertices + 4 * fin_count {
        for (i, (&l, t1)) in f
            .layers
            .iter()
            .zip(&f.texcoord1)
            .enumerate()
            .skip(shell_vertices)
        {
            let corner = (i - shell_vertices) % 4;
            let expected = if corner < 2 { 0.0 } else { 1.0 };
            if t1[1] != 1.0 || l != expected || (t1[0] - l).abs() > 1.0 / 65535.0 {
                problems.push(format!(
                    "fin vertex {i}: layer {l} / TEXCOORD_1 {t1:?}, expected ({expected}, 1)"
                ));
                break;
            }
        }
        for (i, (&l, t1)) in f
            .layers
            .iter()
            .zip(&f.texcoord1)
            .enumerate()
            .take(shell_vertices)
        {
            let k = i / v;
            let expected = k as f32 / n as f32;
            let layer_copy_ok = if f.quantized {
                (t1[0] - l).abs() <= 1.0 / 65535.0
            } else {
                t1[0] == l
            };
            if l != expected || !layer_copy_ok || t1[1] != 0.0 {
                problems.push(format!(
                    "vertex {i}: layer {l} / TEXCOORD_1.x {}, expected {expected}",
                    t1[0]
                ));
                break;
            }
            // Every shell vertex sits on its base vertex's extrusion line.
            let d = glam::Vec3::from(f.directions[i]);
            let mask = f.masks.as_ref().map_or(1.0, |m| m[i][0]);
            let root = glam::Vec3::from(f.positions[i]) - d * e.length * l * mask;
            worst_root = worst_root.max(root.distance(glam::Vec3::from(f.positions[i % v])));
            if f.directions[i] != f.directions[i % v] || (d.length() - 1.0).abs() > unit_tolerance {
                problems.push(format!(
                    "vertex {i}: _FUR_DIRECTION differs from its base vertex or is not unit"
                ));
                break;
            }
        }
        if worst_root > tolerance {
            problems.push(format!(
                "shell vertices leave their extrusion line by up to {worst_root}"
            ));
        }
        if let Some(&bad) = f.skin_indices.iter().find(|&&i| i as usize >= v) {
            problems.push(format!("skin index {bad} is outside shell 0"));
        }
        let shell_of = |i: u32| i as usize / v;
        let fin_indices = fin_count * crate::bake::layout::FIN_INDICES;
        let (shell_part, fin_part) = f
            .fur_indices
            .split_at(f.fur_indices.len().saturating_sub(fin_indices));
        if shell_part
            .iter()
            .any(|&i| i as usize >= shell_vertices || shell_of(i) == 0)
        {
            problems.push("a fur index is outside shells 1..=N".into());
        }
        if fin_part
            .iter()
            .any(|&i| (i as usize) < shell_vertices || i as usize >= count)
        {
            problems.push("a fin index is outside the fin vertices".into());
        }
        let per_shell = e
            .fur_base_triangles
            .map_or(f.skin_indices.len(), |t| 3 * t as usize);
        if shell_part.len() != per_shell * n {
            problems.push(format!(
                "{} shell indices, expected {per_shell} × {n}",
                shell_part.len()
            ));
        }
        if let Some(m) = &f.masks {
            if shell_part
                .chunks(3)
                .any(|t| t.iter().all(|&i| m[i as usize][0] == 0.0))
            {
                problems.push(
                    "a fur triangle has zero length at every corner (it should not exist)".into(),
                );
            }
        }
        for (lod, list) in e.lods.iter().filter(|l| l.level > 0).zip(&f.lod_indices) {
            let expected = crate::bake::lod::level_shells(n, lod.level);
            let drawn: Vec<usize> = list[..list.len().saturating_sub(fin_indices)]
                .chunks(per_shell.max(1))
                .map(|c| shell_of(c[0]))
                .collect();
            if drawn != expected
                || lod.shells as usize != expected.len()
                || list[list.len() - fin_indices..] != *fin_part
            {
                problems.push(format!(
                    "LOD {} draws shells {drawn:?}, expected {expected:?} and the fins",
                    lod.level
                ));
            }
        }
        let mut last = 0;
        for t in shell_part.chunks(3) {
            let k = shell_of(t[0]);
            if t.iter().any(|&i| shell_of(i) != k) {
                problems.push("a fur triangle spans two shells".into());
                break;
            }
            if k < last {
                problems.push("fur triangles are not ordered innermost shell first".into());
                break;
            }
            last = k;
        }
    }
    match f.position_min_max {
        Some((lo, hi)) => {
            let mut alo = [f32::INFINITY; 3];
            let mut ahi = [f32::NEG_INFINITY; 3];
            for p in &f.positions {
                for i in 0..3 {
                    alo[i] = alo[i].min(p[i]);
                    ahi[i] = ahi[i].max(p[i]);
                }
            }
            if alo != lo || ahi != hi {
                problems.push(format!(
                    "POSITION min/max {lo:?}/{hi:?} differ from the data {alo:?}/{ahi:?}"
                ));
            }
        }
        None => problems.push("POSITION has no min/max".into()),
    }
    let (layer_min, layer_max) = f
        .layers
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &l| {
            (a.min(l), b.max(l))
        });
    Ok(Report {
        file: path.display().to_string(),
        format_version: e.format_version,
        shells: e.shells,
        base_vertices: v,
        vertices: count,
        triangles: (f.skin_indices.len() + f.fur_indices.len()) / 3,
        fur_triangles: f.fur_indices.len() / 3,
        bytes: f.file_bytes,
        layer_min,
        layer_max,
        length: e.length,
        noise_kind: e.noise_kind.clone(),
        noise_size: e.noise_size,
        bytes_per_vertex: f
            .size_budget
            .iter()
            .filter(|(n, _)| !n.starts_with("indices") && !n.starts_with("noise"))
            .map(|(_, b)| *b as f64)
            .sum::<f64>()
            / count.max(1) as f64,
        size_budget: f.size_budget,
        quantized: f.quantized,
        attributes: f.attribute_names,
        problems,
    })
}
