//! Reading a baked file back into one merged view ([`BakedFile`], dequantising a `--quantize`
//! file), with the extras, the noise image and the rig: the types and the helpers both
//! versions use, and version 1 ([`read_v1`]). Version 2 is [`super::read_v2`];
//! [`super::version::read_baked`] picks.

use std::path::Path;

use gltf::mesh::Semantic;

use crate::{
    error::{Error, Result},
    format::{v1, Attribute, FurExtras, FurPrimitive, Primitives},
    load::{buffers::Buffers, document::check_accessor},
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
    /// Each fur primitive of the merged view, for the rules of FORMAT.md (one in a version-1
    /// file).
    pub furs: Vec<FurView>,
    /// Every image of the file with what its header says: `Ok((width, height))`, or why it
    /// does not read as a PNG or JPEG (e.g. zeros where the bytes should be).
    pub images: Vec<(String, std::result::Result<(u32, u32), String>)>,
    /// The UV each vertex samples its part's base colour texture at ([0,0] where the part has none).
    pub colour_uvs: Vec<[f32; 2]>,
    /// Each vertex's colour from its vertex-colour attribute (linear RGBA; white where its part
    /// has none): a skin's `COLOR_0`, a fur primitive's `COLOR_1` (the skin's, carried).
    /// `None` when no part has one.
    pub vertex_colours: Option<Vec<[f32; 4]>>,
    /// What to draw, in draw order: every skin part first, then every fur part.
    pub parts: Vec<DrawPart>,
    /// The materials the parts use.
    pub materials: Vec<MaterialLook>,
    /// `--fur-colour` was given: the fur takes `extras.shader_defaults.base_colour`, not its material's.
    pub fur_colour_override: bool,
    /// Where the scene shows the merged view's data: column-major transforms from where the
    /// data is (a mesh's first placement) to each node and `EXT_mesh_gpu_instancing`
    /// instance that shows it, those that mirror last; each part takes a range,
    /// [`DrawPart::instances`]. A mesh shown once has one identity.
    pub instances: Vec<[[f32; 4]; 4]>,
    /// What the scene shows that the merged view does not (points and lines, the other
    /// placements of a skinned mesh), one line each, for a viewer to say once.
    pub notes: Vec<String>,
}

/// Whether a part is a surface (drawn opaque, first) or a fur primitive (shells and fins).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartKind {
    Skin,
    Fur,
}

/// One draw of a baked file: a range of one index list and the material it binds.
#[derive(Debug, Clone)]
pub struct DrawPart {
    pub kind: PartKind,
    /// Range into `skin_indices` (Skin) or `fur_indices` (Fur).
    pub indices: std::ops::Range<usize>,
    /// Fur only: the part's range in each of `lod_indices` (parallel to it).
    pub lod_ranges: Vec<std::ops::Range<usize>>,
    /// Index into `materials`.
    pub material: usize,
    /// Its range of [`BakedFile::instances`]: the part is drawn once per instance.
    pub instances: std::ops::Range<usize>,
}

/// A material's `alphaMode` (with `alphaCutoff` for MASK).
#[derive(Debug, Clone)]
pub enum AlphaMode {
    Opaque,
    Mask(f32),
    Blend,
}

/// What a viewer needs of a material to draw its base colour.
#[derive(Debug, Clone)]
pub struct MaterialLook {
    pub name: String,
    /// Linear RGBA.
    pub base_colour_factor: [f32; 4],
    /// Decoded RGBA8 (sRGB-encoded) base colour texture, when the material has one.
    pub base_colour_texture: Option<ColourImage>,
    pub double_sided: bool,
    pub alpha_mode: AlphaMode,
}

/// A decoded image: `width * height` RGBA8 pixels, row by row from the top.
#[derive(Debug, Clone)]
pub struct ColourImage {
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

/// An image's encoded bytes.
pub(super) fn image_bytes(
    image: &gltf::Image,
    buffers: &[Vec<u8>],
    base_dir: &Path,
) -> std::result::Result<Vec<u8>, String> {
    Ok(match image.source() {
        gltf::image::Source::View { view, .. } => buffers
            .get(view.buffer().index())
            .and_then(|d| d.get(view.offset()..view.offset().checked_add(view.length())?))
            .ok_or("its buffer view is out of range")?
            .to_vec(),
        gltf::image::Source::Uri { uri, .. } => {
            match crate::load::uri::resolve(uri, base_dir, false)? {
                crate::load::uri::Resolved::Data(d) => d,
                crate::load::uri::Resolved::File(p) => {
                    std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?
                }
            }
        }
    })
}

/// Where one fur primitive lies in the merged view: its vertices from `first_vertex`
/// (shell `k` of its `N` at `first_vertex + (k - 1) * base_vertex_count`, then its fins), its
/// range of `fur_indices` and of each of `lod_indices`. `record` is its `extras` entry, with
/// its fins counted from its own first vertex and its `length` in the merged view's units.
#[derive(Debug, Clone)]
pub struct FurView {
    pub record: FurPrimitive,
    pub first_vertex: usize,
    pub indices: std::ops::Range<usize>,
    pub lod_ranges: Vec<std::ops::Range<usize>>,
    /// Its POSITION accessor's declared min and max, and the bounds of its data, in its
    /// mesh's space (dequantised).
    pub declared_bounds: Option<([f32; 3], [f32; 3])>,
    pub data_bounds: ([f32; 3], [f32; 3]),
}

/// The bounds of some positions.
pub(super) fn bounds_of(positions: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in positions {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    (lo, hi)
}

/// A version-1 custom attribute's semantic.
fn custom(name: &str) -> Semantic {
    Semantic::Extras(name.trim_start_matches('_').to_string())
}

/// The rig of a parsed baked file: the skin of the node that carries the mesh.
pub(super) fn read_rig(
    gltf: &gltf::Gltf,
    buffers: &[Vec<u8>],
) -> std::result::Result<Option<Rig>, String> {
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
pub fn read_float_attr<const N: usize>(
    primitive: &gltf::Primitive,
    semantic: Semantic,
    buffers: &Buffers<'_>,
) -> std::result::Result<Option<(Vec<[f32; N]>, bool)>, String> {
    let Some(accessor) = primitive.get(&semantic) else {
        return Ok(None);
    };
    check_accessor(&accessor, buffers.slices(), "fur primitive")?;
    // glTF: every attribute of a primitive has the same count (the merged arrays line up).
    if let Some(positions) = primitive.get(&Semantic::Positions) {
        if positions.count() != accessor.count() {
            return Err(format!(
                "{semantic:?} has {} elements, POSITION has {}",
                accessor.count(),
                positions.count()
            ));
        }
    }
    read_float_accessor::<N>(&accessor, buffers, &format!("{semantic:?}"))
        .map(|(v, quantized)| Some((v, quantized)))
}

/// An accessor of `N` components whatever its storage (FLOAT, or normalised or plain 8/16-bit
/// integers, decoded by the glTF rules), checked first; `what` names it in errors. The
/// returned flag says whether it was stored as integers.
pub fn read_float_accessor<const N: usize>(
    accessor: &gltf::Accessor,
    buffers: &Buffers<'_>,
    what: &str,
) -> std::result::Result<(Vec<[f32; N]>, bool), String> {
    use gltf::accessor::DataType;
    check_accessor(accessor, buffers.slices(), what)?;
    if accessor.dimensions().multiplicity() != N {
        return Err(format!(
            "{what}: {:?} elements, expected {N} components",
            accessor.dimensions()
        ));
    }
    let (data, stride) = accessor_bytes(accessor, buffers)?;
    let out = crate::load::document::read_floats(accessor, &data, stride);
    Ok((out, accessor.data_type() != DataType::F32))
}

/// `_FUR`, the unit fur directions: version 3's VEC3, or version 2's VEC4, whose `w` (a copy
/// of the layer in `TEXCOORD_1.x`) is dropped. The flag says whether it was stored as integers.
pub fn read_fur_directions(
    primitive: &gltf::Primitive,
    buffers: &Buffers<'_>,
) -> std::result::Result<Option<(Vec<[f32; 3]>, bool)>, String> {
    let semantic = Attribute::Fur.semantic();
    match primitive.get(&semantic).map(|a| a.dimensions()) {
        Some(gltf::accessor::Dimensions::Vec4) => {
            Ok(read_float_attr::<4>(primitive, semantic, buffers)?
                .map(|(f, q)| (f.into_iter().map(|[x, y, z, _]| [x, y, z]).collect(), q)))
        }
        _ => read_float_attr::<3>(primitive, semantic, buffers),
    }
}

/// A `COLOR_n` attribute, VEC3 (alpha 1) or VEC4, as linear RGBA.
pub fn read_colour(
    primitive: &gltf::Primitive,
    semantic: Semantic,
    buffers: &Buffers<'_>,
) -> std::result::Result<Option<Vec<[f32; 4]>>, String> {
    use gltf::accessor::Dimensions;
    match primitive.get(&semantic).map(|a| a.dimensions()) {
        Some(Dimensions::Vec3) => Ok(read_float_attr::<3>(primitive, semantic, buffers)?
            .map(|(c, _)| c.into_iter().map(|[r, g, b]| [r, g, b, 1.0]).collect())),
        _ => Ok(read_float_attr::<4>(primitive, semantic, buffers)?.map(|(c, _)| c)),
    }
}

/// `JOINTS_0`, stored as unsigned bytes or shorts (glTF allows no other).
pub fn read_joints(
    primitive: &gltf::Primitive,
    buffers: &Buffers<'_>,
) -> std::result::Result<Option<Vec<[u16; 4]>>, String> {
    use gltf::accessor::DataType;
    let semantic = Attribute::Joints0.semantic();
    if let Some(a) = primitive.get(&semantic) {
        if a.normalized() || !matches!(a.data_type(), DataType::U8 | DataType::U16) {
            return Err(format!(
                "{}: joints stored as {:?}, not unsigned bytes or shorts",
                Attribute::Joints0.name(),
                a.data_type()
            ));
        }
    }
    Ok(read_float_attr::<4>(primitive, semantic, buffers)?
        .map(|(j, _)| j.into_iter().map(|j| j.map(|c| c as u16)).collect()))
}

/// The `extras.furbake` of a mesh, if it has one.
pub fn mesh_extras(mesh: &gltf::Mesh) -> std::result::Result<Option<FurExtras>, String> {
    mesh.extras()
        .as_ref()
        .map(|raw| FurExtras::from_extras_json(raw.get()))
        .transpose()
        .map(Option::flatten)
}

/// An accessor's buffer view (read from disk when it is streamed) and its element stride,
/// once [`check_accessor`] has passed it.
fn accessor_bytes<'b>(
    accessor: &gltf::Accessor,
    buffers: &'b Buffers<'_>,
) -> std::result::Result<(std::borrow::Cow<'b, [u8]>, usize), String> {
    let view = accessor
        .view()
        .ok_or_else(|| format!("accessor {} has no buffer view", accessor.index()))?;
    Ok((
        buffers.view(&view)?,
        view.stride().unwrap_or(accessor.size()),
    ))
}

/// An index list, as `u32`.
pub fn index_list(
    accessor: gltf::Accessor,
    buffers: &Buffers<'_>,
    what: &str,
) -> std::result::Result<Vec<u32>, String> {
    use gltf::accessor::DataType;
    check_accessor(&accessor, buffers.slices(), what)?;
    let data_type = accessor.data_type();
    if !matches!(data_type, DataType::U8 | DataType::U16 | DataType::U32) {
        return Err(format!("{what} are {data_type:?}, not unsigned integers"));
    }
    if accessor.dimensions() != gltf::accessor::Dimensions::Scalar {
        return Err(format!(
            "{what} are {:?}, not scalars",
            accessor.dimensions()
        ));
    }
    let (data, stride) = accessor_bytes(&accessor, buffers)?;
    let at = |i: usize| accessor.offset() + i * stride;
    let count = accessor.count();
    Ok(match data_type {
        DataType::U8 => (0..count).map(|i| data[at(i)] as u32).collect(),
        DataType::U16 => (0..count)
            .map(|i| u16::from_le_bytes([data[at(i)], data[at(i) + 1]]) as u32)
            .collect(),
        _ => (0..count)
            .map(|i| {
                let b = &data[at(i)..at(i) + 4];
                u32::from_le_bytes([b[0], b[1], b[2], b[3]])
            })
            .collect(),
    })
}

/// The noise texture of a fur material (its base colour texture), decoded.
pub(super) fn read_noise(
    material: gltf::Material,
    buffers: &[Vec<u8>],
    base_dir: &Path,
) -> std::result::Result<(NoiseTexture, u64), String> {
    let texture = material
        .pbr_metallic_roughness()
        .base_color_texture()
        .ok_or("fur material has no baseColorTexture (the noise)")?;
    let image = texture.texture().source();
    let png: Vec<u8> = match image.source() {
        gltf::image::Source::View { view, .. } => {
            let data = buffers
                .get(view.buffer().index())
                .ok_or("noise image buffer missing")?;
            data.get(view.offset()..view.offset() + view.length())
                .ok_or("noise image view out of range")?
                .to_vec()
        }
        gltf::image::Source::Uri { uri, .. } => {
            match crate::load::uri::resolve(uri, base_dir, false)? {
                crate::load::uri::Resolved::Data(d) => d,
                crate::load::uri::Resolved::File(p) => {
                    std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?
                }
            }
        }
    };
    let img = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
        .map_err(|e| format!("noise image: {e}"))?
        .to_rgba8();
    if img.width() != img.height() {
        return Err(format!(
            "noise image is {}x{}, not square",
            img.width(),
            img.height()
        ));
    }
    Ok((
        NoiseTexture {
            size: img.width(),
            rgba: img.into_raw(),
        },
        png.len() as u64,
    ))
}

/// Every image of the file with what its header says.
pub(super) fn image_headers(
    gltf: &gltf::Gltf,
    buffers: &[Vec<u8>],
    base_dir: &Path,
) -> Vec<(String, std::result::Result<(u32, u32), String>)> {
    gltf.images()
        .map(|image| {
            let label = format!(
                "image {} ({})",
                image.index(),
                image.name().unwrap_or("unnamed")
            );
            (label, image_header(&image, buffers, base_dir))
        })
        .collect()
}

/// A version-1 file: one mesh of two primitives sharing the merged buffer.
pub(super) fn read_v1(
    path: &Path,
    gltf: &gltf::Gltf,
    buffers: &Buffers<'_>,
    mesh: gltf::Mesh,
    extras: FurExtras,
    file_bytes: u64,
) -> Result<BakedFile> {
    let bad = Error::gltf_in(path);
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let pair = match &extras.primitives {
        Primitives::Pair(p) => p.clone(),
        Primitives::List(_) => {
            return Err(bad(
                "format version 1 with a version-2 primitives list".into()
            ))
        }
    };
    let prims: Vec<_> = mesh.primitives().collect();
    let (skin, fur) = (
        prims
            .get(pair.skin as usize)
            .ok_or_else(|| bad("skin primitive missing".into()))?,
        prims
            .get(pair.fur as usize)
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
    macro_rules! custom_floats {
        ($n:literal, $name:expr) => {
            need(
                read_float_attr::<$n>(fur, custom($name), &buffers).map_err(bad)?,
                $name,
                path,
            )?
        };
    }
    let (mut positions, quantized_positions) = floats!(3, Attribute::Position);
    let (normals, _) = floats!(3, Attribute::Normal);
    let (uvs, _) = floats!(2, Attribute::Texcoord0);
    let (texcoord1, quantized_layers) = floats!(2, Attribute::Texcoord1);
    let (layers, _) = custom_floats!(1, v1::LAYER);
    let layers: Vec<f32> = layers.into_iter().map(|[l]| l).collect();
    let (directions, _) = custom_floats!(3, v1::FUR_DIRECTION);
    let (colors, _) = floats!(4, Attribute::Color0);
    let masks = read_float_attr::<2>(fur, custom(v1::FUR_MASK), &buffers)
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
    let joints = read_joints(fur, buffers).map_err(bad)?;
    let weights = read_float_attr::<4>(fur, Attribute::Weights0.semantic(), buffers)
        .map_err(bad)?
        .map(|(w, _)| w);
    let rig = read_rig(gltf, buffers.slices()).map_err(bad)?;
    let indices = |p: &gltf::Primitive, what: &str| -> std::result::Result<Vec<u32>, String> {
        let accessor = p
            .indices()
            .ok_or(format!("{what} primitive has no indices"))?;
        index_list(accessor, buffers, &format!("{what} indices"))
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
        let list =
            index_list(accessor, buffers, &format!("LOD {} indices", lod.level)).map_err(bad)?;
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
    // What an accessor takes in the file: a compressed view's encoded bytes, else its elements.
    let stored = |a: &gltf::Accessor| {
        a.view()
            .and_then(|v| crate::load::plain::encoded_bytes(&v))
            .unwrap_or_else(|| {
                a.count() as u64 * a.view().and_then(|v| v.stride()).unwrap_or(a.size()) as u64
            })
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

    let (noise, png_len) = read_noise(fur.material(), buffers.slices(), base_dir).map_err(bad)?;
    let mut size_budget = size_budget;
    size_budget.push(("noise image (PNG)".to_string(), png_len));
    let mut images = image_headers(gltf, buffers.slices(), base_dir);
    let looks = read_looks_v1(
        &V1Parts {
            skin,
            fur,
            vertex_count: positions.len(),
            skin_indices: &skin_indices,
            fur_indices: fur_indices.len(),
            lod_indices: lod_indices.iter().map(Vec::len).collect(),
        },
        &extras,
        buffers,
        base_dir,
    )
    .map_err(bad)?;
    mark_undecodable(&mut images, &looks.undecodable);
    // The one fur primitive: shells 1..=N after shell 0 (the skin's vertices).
    let v = extras.base_vertex_count as usize;
    let furs = vec![FurView {
        record: FurPrimitive {
            skin: pair.skin,
            fur: pair.fur,
            material: None,
            base_vertex_count: extras.base_vertex_count,
            vertex_count: extras.vertex_count.saturating_sub(extras.base_vertex_count),
            vertex_order: Default::default(),
            length: extras.length,
            fins: extras.fins.clone().map(|f| crate::format::FinInfo {
                first_vertex: f.first_vertex.saturating_sub(v as u32),
                ..f
            }),
            lods: extras.lods.clone(),
            fur_base_triangles: extras.fur_base_triangles,
        },
        first_vertex: v,
        indices: 0..fur_indices.len(),
        lod_ranges: lod_indices.iter().map(|l| 0..l.len()).collect(),
        declared_bounds: position_min_max,
        data_bounds: bounds_of(&positions),
    }];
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
        furs,
        images,
        colour_uvs: looks.colour_uvs,
        // Version 1 carries no vertex colour of the skin's (its COLOR_0 is the stock colour).
        vertex_colours: None,
        parts: looks.parts,
        materials: looks.materials,
        fur_colour_override: looks.fur_colour_override,
        // Version 1 is read as its one mesh's first node shows it.
        instances: vec![glam::Mat4::IDENTITY.to_cols_array_2d()],
        notes: Vec::new(),
    })
}

/// The size an image's header declares, read without decoding the pixels.
pub(super) fn image_header(
    image: &gltf::Image,
    buffers: &[Vec<u8>],
    base_dir: &Path,
) -> std::result::Result<(u32, u32), String> {
    crate::colour_image::dimensions(&image_bytes(image, buffers, base_dir)?)
}

// ---- Draw parts and materials ----
//
// What a viewer draws: every part with its own material's base colour. Version 1 (below) has
// one skin and one fur part; version 2 (read_v2.rs) one pair per furry primitive, plus the
// primitives carried without fur.

/// The primitives of a version-1 file and the lengths of its index lists.
struct V1Parts<'a, 'd> {
    skin: &'a gltf::Primitive<'d>,
    fur: &'a gltf::Primitive<'d>,
    vertex_count: usize,
    skin_indices: &'a [u32],
    fur_indices: usize,
    lod_indices: Vec<usize>,
}

/// A file's draw parts, their materials and the UVs their base colour textures are sampled
/// at ([`BakedFile`]'s fields of the same names).
struct Looks {
    colour_uvs: Vec<[f32; 2]>,
    parts: Vec<DrawPart>,
    materials: Vec<MaterialLook>,
    fur_colour_override: bool,
    /// Images a material uses whose pixels do not decode: (image index, why). The material
    /// is read without its texture; [`mark_undecodable`] records why in `images`.
    undecodable: Vec<(usize, String)>,
}

/// Version 1 (FORMAT.md "Materials"): one Skin part, the whole skin index list, with
/// `furbake_skin` (its factor, and its base colour texture at the `texCoord` set the
/// material names: `TEXCOORD_2` or `TEXCOORD_0`), then one Fur part, the whole fur list and
/// every LOD list whole, whose colour is `shader_defaults.base_colour` (alpha 1, no
/// texture). That is the only fur colour a version-1 file has, so `fur_colour_override`
/// is set: the fur takes the shader's `base_colour` (which a viewer's `--set` may change).
fn read_looks_v1(
    p: &V1Parts,
    extras: &FurExtras,
    buffers: &Buffers<'_>,
    base_dir: &Path,
) -> std::result::Result<Looks, String> {
    let mut undecodable = Vec::new();
    let skin = read_material_look(&p.skin.material(), buffers.slices(), base_dir);
    undecodable.extend(skin.undecodable);
    let mut colour_uvs = vec![[0.0f32; 2]; p.vertex_count];
    if let (Some(_), Some(set)) = (&skin.look.base_colour_texture, skin.tex_coord) {
        let (uvs, _) = read_float_attr::<2>(p.skin, Semantic::TexCoords(set), buffers)?
            .ok_or_else(|| {
                format!(
                    "the skin material's base colour texture is sampled at TEXCOORD_{set}, \
                     which the skin primitive does not have"
                )
            })?;
        if uvs.len() != p.vertex_count {
            return Err(format!(
                "TEXCOORD_{set} has {} entries, POSITION has {}",
                uvs.len(),
                p.vertex_count
            ));
        }
        for &i in p.skin_indices {
            if let Some((out, uv)) = colour_uvs.get_mut(i as usize).zip(uvs.get(i as usize)) {
                *out = *uv;
            }
        }
    }
    let fur_material = p.fur.material();
    let [r, g, b] = extras.shader_defaults.base_colour;
    let fur = MaterialLook {
        name: fur_material.name().unwrap_or_default().to_string(),
        base_colour_factor: [r, g, b, 1.0],
        base_colour_texture: None,
        double_sided: fur_material.double_sided(),
        alpha_mode: alpha_mode(&fur_material),
    };
    Ok(Looks {
        colour_uvs,
        parts: vec![
            DrawPart {
                kind: PartKind::Skin,
                indices: 0..p.skin_indices.len(),
                lod_ranges: Vec::new(),
                material: 0,
                instances: 0..1,
            },
            DrawPart {
                kind: PartKind::Fur,
                indices: 0..p.fur_indices,
                lod_ranges: p.lod_indices.iter().map(|&n| 0..n).collect(),
                material: 1,
                instances: 0..1,
            },
        ],
        materials: vec![skin.look, fur],
        fur_colour_override: true,
        undecodable,
    })
}

/// A material read by [`read_material_look`].
pub(crate) struct MaterialRead {
    pub look: MaterialLook,
    /// The `texCoord` set of its base colour texture, when it has one.
    pub tex_coord: Option<u32>,
    /// Its base colour image, when that image does not decode: (image index, why).
    pub undecodable: Option<(usize, String)>,
}

/// A material's base colour look, its texture decoded. A texture whose image does not decode
/// is left out (the look keeps its factor) and reported in `undecodable`, never a panic.
pub(crate) fn read_material_look(
    material: &gltf::Material,
    buffers: &[Vec<u8>],
    base_dir: &Path,
) -> MaterialRead {
    let pbr = material.pbr_metallic_roughness();
    let info = pbr.base_color_texture();
    let mut undecodable = None;
    let texture = info.as_ref().and_then(|info| {
        // A texture with only an image extension's source (EXT_texture_webp,
        // KHR_texture_basisu) has it as its source in the plain twin (load/plain).
        let image = info.texture().source();
        // A texture larger than furbake draws is left out, but it is no broken image.
        let too_large = image_header(&image, buffers, base_dir).is_ok_and(|(w, h)| {
            w > crate::format::MAX_TEXTURE_SIZE || h > crate::format::MAX_TEXTURE_SIZE
        });
        if too_large {
            return None;
        }
        decode_colour_image(&image, buffers, base_dir)
            .map_err(|why| {
                // A Basis Universal KTX2 is not transcoded: drawn with its factor, as the bake
                // warned; no broken image either.
                if !is_ktx2(&image) {
                    undecodable = Some((image.index(), why))
                }
            })
            .ok()
    });
    MaterialRead {
        look: MaterialLook {
            name: material.name().unwrap_or_default().to_string(),
            base_colour_factor: pbr.base_color_factor(),
            base_colour_texture: texture,
            double_sided: material.double_sided(),
            alpha_mode: alpha_mode(material),
        },
        tex_coord: info.map(|i| i.tex_coord()),
        undecodable,
    }
}

/// Whether an image is KTX2 (`KHR_texture_basisu`'s container), by its MIME type or name.
fn is_ktx2(image: &gltf::Image) -> bool {
    match image.source() {
        gltf::image::Source::View { mime_type, .. } => mime_type == "image/ktx2",
        gltf::image::Source::Uri { uri, mime_type } => {
            mime_type == Some("image/ktx2") || uri.to_ascii_lowercase().ends_with(".ktx2")
        }
    }
}

fn alpha_mode(material: &gltf::Material) -> AlphaMode {
    match material.alpha_mode() {
        gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
        gltf::material::AlphaMode::Mask => AlphaMode::Mask(material.alpha_cutoff().unwrap_or(0.5)),
        gltf::material::AlphaMode::Blend => AlphaMode::Blend,
    }
}

/// An image's pixels as RGBA8 (`crate::colour_image`, from a buffer view or a URI).
pub(crate) fn decode_colour_image(
    image: &gltf::Image,
    buffers: &[Vec<u8>],
    base_dir: &Path,
) -> std::result::Result<ColourImage, String> {
    let bytes = image_bytes(image, buffers, base_dir)?;
    let (width, height, rgba8) = crate::colour_image::decode_rgba8(&bytes)?;
    Ok(ColourImage {
        width,
        height,
        rgba8,
    })
}

/// An entry of [`BakedFile::images`].
type ImageStatus = (String, std::result::Result<(u32, u32), String>);

/// Records, in `images`, why a material's image did not decode (where its header read).
pub(super) fn mark_undecodable(images: &mut [ImageStatus], undecodable: &[(usize, String)]) {
    for (index, why) in undecodable {
        if let Some((_, status @ Ok(_))) = images.get_mut(*index) {
            *status = Err(why.clone());
        }
    }
}

#[cfg(test)]
mod look_tests {
    //! Version-1 files are read from fixtures (`tests/data/v1/`, written by furbake's last
    //! version-1 writer: demo spheres of 8 shells with LODs, textured, quantised and with a cut
    //! PNG), so these tests keep reading version 1 now that the writer writes version 2.

    use std::path::PathBuf;

    use super::*;

    fn fixture(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/v1")
            .join(name)
    }

    /// A `w`×`h` PNG whose top half is red and bottom half blue.
    fn two_colour_png(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbaImage::from_fn(w, h, |_, y| {
            if y < h / 2 {
                image::Rgba([255, 0, 0, 255])
            } else {
                image::Rgba([0, 0, 255, 255])
            }
        });
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    }

    /// Writes the fixtures with the writer of this build, which must write version 1: run it
    /// (`cargo test -p furbake-core --lib write_version_1_fixtures -- --ignored`) only at a
    /// commit whose writer does (e.g. 3719659).
    /// A fixture read back, and its `TEXCOORD_2` (dequantised) when it has one.
    fn read_with_uvs(name: &str) -> (BakedFile, Option<Vec<[f32; 2]>>) {
        let path = fixture(name);
        let (gltf, buffers) = crate::load::read_document(&path).unwrap();
        let buffers = Buffers::in_memory(buffers);
        let skin = gltf.meshes().next().unwrap().primitives().next().unwrap();
        let uvs = read_float_attr::<2>(&skin, Semantic::TexCoords(2), &buffers)
            .unwrap()
            .map(|(uvs, _)| uvs);
        let f = crate::inspect::read_baked(&path).unwrap();
        assert_eq!(f.extras.format_version, 1, "{name} is a version-1 file");
        (f, uvs)
    }

    #[test]
    fn an_untextured_version_1_file_has_one_skin_and_one_fur_part() {
        let (f, _) = read_with_uvs("untextured.glb");
        assert_eq!(f.parts.len(), 2);
        let (skin, fur) = (&f.parts[0], &f.parts[1]);
        assert_eq!(
            (skin.kind, skin.indices.clone()),
            (PartKind::Skin, 0..f.skin_indices.len())
        );
        assert_eq!(
            (fur.kind, fur.indices.clone()),
            (PartKind::Fur, 0..f.fur_indices.len())
        );
        assert!(!f.lod_indices.is_empty(), "the bake has levels of detail");
        let whole: Vec<_> = f.lod_indices.iter().map(|l| 0..l.len()).collect();
        assert_eq!(fur.lod_ranges, whole, "every level whole");
        let [r, g, b] = f.extras.shader_defaults.base_colour;
        let (skin_m, fur_m) = (&f.materials[skin.material], &f.materials[fur.material]);
        assert_eq!(skin_m.name, "furbake_skin");
        // An untextured skin is tinted the fur's colour (FORMAT.md "Materials").
        assert_eq!(skin_m.base_colour_factor, [r, g, b, 1.0]);
        assert!(skin_m.base_colour_texture.is_none());
        assert!(matches!(skin_m.alpha_mode, AlphaMode::Opaque) && !skin_m.double_sided);
        assert_eq!(fur_m.name, "furbake_fur");
        assert_eq!(fur_m.base_colour_factor, [r, g, b, 1.0]);
        assert!(fur_m.base_colour_texture.is_none());
        assert!(matches!(fur_m.alpha_mode, AlphaMode::Mask(c) if (c - 0.02).abs() < 1e-6));
        assert!(
            f.fur_colour_override,
            "version 1's fur colour is base_colour"
        );
        assert_eq!(f.colour_uvs.len(), f.positions.len());
        assert!(f.colour_uvs.iter().all(|uv| *uv == [0.0, 0.0]));
    }

    #[test]
    fn a_textured_skin_reads_its_texture_and_the_uvs_it_is_sampled_at() {
        let expected = image::load_from_memory(&two_colour_png(16, 8))
            .unwrap()
            .to_rgba8();
        for name in ["textured.glb", "textured_quantized.glb"] {
            let (f, input_uvs) = read_with_uvs(name);
            assert_eq!(f.quantized, name.contains("quantized"));
            let skin = &f.materials[f.parts[0].material];
            let t = skin
                .base_colour_texture
                .as_ref()
                .expect("the skin's texture");
            assert_eq!((t.width, t.height), (16, 8));
            assert_eq!(
                t.rgba8,
                expected.as_raw().clone(),
                "decoded pixel for pixel"
            );
            assert_eq!(
                skin.base_colour_factor, [1.0; 4],
                "a textured skin is not tinted"
            );
            assert!(f.materials[f.parts[1].material]
                .base_colour_texture
                .is_none());
            // The fur has UVs of its own: the skin samples the input's UVs, TEXCOORD_2.
            let input_uvs = input_uvs.expect("TEXCOORD_2");
            let on_skin: std::collections::HashSet<u32> = f.skin_indices.iter().copied().collect();
            for (i, uv) in f.colour_uvs.iter().enumerate() {
                if on_skin.contains(&(i as u32)) {
                    assert_eq!(*uv, input_uvs[i], "{name}: vertex {i}");
                } else {
                    assert_eq!(*uv, [0.0, 0.0], "vertex {i}: the fur part has no texture");
                }
            }
            // The input's UVs are not the fur's (so the right set was read).
            assert!(on_skin
                .iter()
                .any(|&i| f.uvs[i as usize] != input_uvs[i as usize]));
        }
    }

    #[test]
    fn an_image_that_does_not_decode_leaves_its_part_untextured_and_says_why() {
        let (f, _) = read_with_uvs("undecodable_texture.glb");
        let skin = &f.materials[f.parts[0].material];
        assert!(skin.base_colour_texture.is_none());
        let bad: Vec<_> = f.images.iter().filter(|(_, r)| r.is_err()).collect();
        assert_eq!(bad.len(), 1, "{:?}", f.images);
        let why = bad[0].1.as_ref().unwrap_err();
        assert!(why.contains("the pixels do not"), "{why}");
    }
}
