//! Reading a baked file back: [`read_baked`] decodes the merged buffer (dequantising a
//! `--quantize` file), the extras, the noise image and the rig.

use std::path::Path;

use gltf::mesh::Semantic;

use crate::{
    error::{Error, Result},
    format::{Attribute, FurExtras, FORMAT_VERSION},
    load::document::check_accessor,
    noise::NoiseTexture,
    rig::Rig,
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
    /// The skin, node hierarchy and animations, when the file is skinned.
    pub rig: Option<Rig>,
}

/// The rig of a parsed baked file: the skin of the node that carries the mesh.
fn read_rig(gltf: &gltf::Gltf, buffers: &[Vec<u8>]) -> std::result::Result<Option<Rig>, String> {
    let Some((node, skin)) = gltf
        .nodes()
        .find_map(|n| Some((n.index(), n.skin()?)).filter(|_| n.mesh().is_some()))
    else {
        return Ok(None);
    };
    let roots: Vec<usize> = gltf
        .default_scene()
        .or_else(|| gltf.scenes().next())
        .map(|s| s.nodes().map(|n| n.index()).collect())
        .unwrap_or_default();
    // A baked file holds no morph targets: a warning here has nothing to say.
    let mut warnings = Vec::new();
    crate::load::rig::read(gltf, buffers, node, &skin, &roots, &mut warnings)
        .map(Some)
        .map_err(|e| format!("skin: {e}"))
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
        .map(|raw| FurExtras::from_extras_json(raw.get()))
        .transpose()
        .map_err(bad)?
        .flatten()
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
        ($n:literal, $attribute:expr) => {
            need(
                read_float_attr::<$n>(fur, $attribute.semantic(), &buffers).map_err(bad)?,
                $attribute.name(),
                path,
            )?
        };
    }
    let (mut positions, quantized_positions) = floats!(3, Attribute::Position);
    let (normals, _) = floats!(3, Attribute::Normal);
    let (uvs, _) = floats!(2, Attribute::Texcoord0);
    let (texcoord1, quantized_layers) = floats!(2, Attribute::Texcoord1);
    let (layers, _) = floats!(1, Attribute::Layer);
    let layers: Vec<f32> = layers.into_iter().map(|[l]| l).collect();
    let (directions, _) = floats!(3, Attribute::FurDirection);
    let (colors, _) = floats!(4, Attribute::Color0);
    let masks = read_float_attr::<2>(fur, Attribute::FurMask.semantic(), &buffers)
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
    let joints =
        read_attr::<[u16; 4]>(fur, Attribute::Joints0.semantic(), &buffers).map_err(bad)?;
    let weights =
        read_attr::<[f32; 4]>(fur, Attribute::Weights0.semantic(), &buffers).map_err(bad)?;
    let rig = read_rig(&gltf, &buffers).map_err(bad)?;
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
        rig,
    })
}
