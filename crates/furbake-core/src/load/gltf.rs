//! GLB / glTF loading: every triangle primitive of every mesh reachable from the default scene,
//! with node transforms applied (skinned primitives stay in mesh space, as the skin expects).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec2, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};

use super::{uri, LoadOptions, Loaded};
use crate::{error::Error, error::Result, mesh::Mesh};

/// Deepest node hierarchy followed; deeper is treated as hostile.
const MAX_NODE_DEPTH: usize = 256;

/// One primitive's data, before merging.
struct Part {
    colors: Option<Vec<[f32; 4]>>,
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    joints: Option<Vec<[u16; 4]>>,
    weights: Option<Vec<[f32; 4]>>,
    indices: Vec<u32>,
}

pub fn load_bytes(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<Loaded> {
    let bad = |message: String| Error::Gltf {
        path: path.into(),
        message,
    };
    let mut gltf = parse(bytes, path).map_err(bad)?;
    let version = gltf.document.as_json().asset.version.clone();
    if version.split('.').next() != Some("2") {
        return Err(bad(format!(
            "glTF version {version}; furbake reads glTF 2.x"
        )));
    }
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let blob = gltf.blob.take();
    let (buffers, external_files) = read_buffers(
        &gltf,
        blob,
        base_dir,
        options.allow_outside,
        options.max_bytes,
    )
    .map_err(bad)?;

    let mut warnings = Vec::new();
    let mut jobs = Vec::new();
    let mut names = Vec::new();
    let roots: Vec<gltf::Node> = match gltf.default_scene().or_else(|| gltf.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            warnings.push("the file has no scene; using every root node".into());
            let children: HashSet<usize> = gltf
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()))
                .collect();
            gltf.nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    };
    let root_indices: Vec<usize> = roots.iter().map(|n| n.index()).collect();
    // (node, skin) of every part read from a skinned node, to decide whether the rig carries.
    let mut part_skins: Vec<Option<(usize, usize)>> = Vec::new();
    let mut visited = HashSet::new();
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY, 0))
        .collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > MAX_NODE_DEPTH {
            return Err(bad(format!(
                "node hierarchy deeper than {MAX_NODE_DEPTH} levels"
            )));
        }
        if !visited.insert(node.index()) {
            return Err(bad(format!(
                "node {} is reached twice: the node graph has a cycle or a shared child",
                node.index()
            )));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(bad(format!(
                "node {} has a non-finite transform",
                node.index()
            )));
        }
        if let Some(mesh) = node.mesh() {
            let name = mesh.name().unwrap_or("").to_string();
            let shown = if name.is_empty() {
                format!("#{}", mesh.index())
            } else {
                name.clone()
            };
            names.push(shown.clone());
            let wanted = options
                .mesh_name
                .as_deref()
                .is_none_or(|n| n == name || n == format!("#{}", mesh.index()));
            if wanted {
                let skinned = node.skin().is_some();
                for primitive in mesh.primitives() {
                    let label = format!("mesh '{shown}' primitive {}", primitive.index());
                    jobs.push(Job {
                        primitive,
                        transform: if skinned { Mat4::IDENTITY } else { world },
                        label,
                        skin: node.skin().map(|s| (node.index(), s.index())),
                    });
                }
            }
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    if let Some(wanted) = &options.mesh_name {
        if !names.iter().any(|n| n == wanted) {
            return Err(bad(format!(
                "no mesh named '{wanted}' in the default scene (meshes: {})",
                names.join(", ")
            )));
        }
    }

    // Check every accessor that will be read, and what reading them all will cost, before
    // reading anything: one small accessor shared by many primitives or nodes multiplies.
    let mut estimate = Estimate::default();
    for job in &jobs {
        if is_triangles(job.primitive.mode()) {
            let cost = check_primitive(&job.primitive, &buffers, &job.label).map_err(bad)?;
            estimate.add(cost).map_err(bad)?;
        }
    }
    if estimate.bytes > options.max_bytes {
        return Err(bad(format!(
            "the meshes would take about {} MiB in memory once loaded ({} vertices, {} indices), \
             over the limit of {} MiB (--max-output); the baked output would be larger still",
            super::mib(estimate.bytes),
            estimate.vertices,
            estimate.indices,
            options.max_bytes >> 20
        )));
    }

    let mut parts = Vec::new();
    for job in &jobs {
        if let Some(part) = read_primitive(
            &job.primitive,
            &buffers,
            job.transform,
            &job.label,
            &mut warnings,
        )
        .map_err(bad)?
        {
            parts.push(part);
            part_skins.push(job.skin);
        }
    }
    if parts.is_empty() {
        return Err(bad("no triangle primitives in the default scene".into()));
    }
    let name = options
        .mesh_name
        .clone()
        .or_else(|| names.first().cloned())
        .unwrap_or_default();
    let mut mesh = merge(parts, name, &mut warnings);
    if let Some(job) = jobs.first() {
        mesh.base_colour_texture = base_colour_texture(
            &job.primitive,
            &buffers,
            base_dir,
            options.allow_outside,
            &mut warnings,
        );
    }
    if mesh.joints.is_some() {
        // The rig carries only when every part is skinned by one and the same skin.
        let first = part_skins[0];
        match first.filter(|_| {
            part_skins
                .iter()
                .all(|p| p.map(|s| s.1) == first.map(|s| s.1))
        }) {
            Some((node, skin)) => {
                let skin = gltf
                    .skins()
                    .nth(skin)
                    .expect("skin index from the document");
                mesh.rig = Some(
                    super::rig::read(&gltf, &buffers, node, &skin, &root_indices, &mut warnings)
                        .map_err(bad)?,
                );
                let joints = mesh.rig.as_ref().map_or(0, |r| r.joints.len());
                let out_of_range = mesh
                    .joints
                    .iter()
                    .flatten()
                    .flatten()
                    .any(|&j| j as usize >= joints);
                if out_of_range {
                    return Err(bad(format!(
                        "JOINTS_0 indexes past the skin's {joints} joints"
                    )));
                }
            }
            None => {
                warnings
                    .push("the parts are not skinned by one skin: skinning data is dropped".into());
                mesh.joints = None;
                mesh.weights = None;
            }
        }
    } else {
        mesh.weights = None;
    }
    Ok(Loaded {
        mesh,
        warnings,
        external_files,
    })
}

/// Parse and validate a glTF or GLB, guarding the gltf crate against the inputs it panics on
/// (both found by fuzzing). `path` only picks the message for a file that is neither.
pub(crate) fn parse(bytes: &[u8], path: &Path) -> std::result::Result<gltf::Gltf, String> {
    let is_glb = bytes.starts_with(b"glTF");
    if is_glb {
        check_glb_header(bytes)?;
    }
    let describe = |e: gltf::Error| match e {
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
    };
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(describe)?;
    let mut root = document.into_json();
    check_position_indices(&root)?;
    // The gltf crate refuses required extensions it does not know. furbake decodes
    // KHR_mesh_quantization itself (inspect.rs; the loader's type checks name what it refuses).
    root.extensions_required
        .retain(|e| e != "KHR_mesh_quantization");
    let document = gltf::Document::from_json(root).map_err(describe)?;
    Ok(gltf::Gltf { document, blob })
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

/// What the gltf crate's GLB reader assumes without checking: a declared length below the
/// 12-byte header underflows its arithmetic (a panic in debug builds; found by fuzzing).
fn check_glb_header(bytes: &[u8]) -> std::result::Result<(), String> {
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

/// A primitive to read, with the transform it is read with.
struct Job<'a> {
    primitive: gltf::Primitive<'a>,
    transform: Mat4,
    label: String,
    /// (node, skin) when the node is skinned.
    skin: Option<(usize, usize)>,
}

/// What the load will hold in memory, summed over the primitives.
#[derive(Default)]
struct Estimate {
    vertices: u64,
    indices: u64,
    bytes: u64,
}

impl Estimate {
    fn add(&mut self, other: Estimate) -> std::result::Result<(), String> {
        self.vertices = self.vertices.saturating_add(other.vertices);
        self.indices = self.indices.saturating_add(other.indices);
        self.bytes = self.bytes.saturating_add(other.bytes);
        if self.vertices > u32::MAX as u64 {
            return Err(format!(
                "the meshes have {} vertices in all, more than 32-bit indices address",
                self.vertices
            ));
        }
        Ok(())
    }
}

fn is_triangles(mode: Mode) -> bool {
    matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    )
}

/// The attributes furbake reads, and the storage each may have (glTF 2.0, 3.7.2.1).
fn allowed_storage(semantic: &Semantic) -> Option<(&'static [DataType], Dimensions)> {
    use DataType::*;
    match semantic {
        Semantic::Positions | Semantic::Normals => Some((&[F32], Dimensions::Vec3)),
        Semantic::TexCoords(0) => Some((&[F32, U8, U16], Dimensions::Vec2)),
        Semantic::Joints(0) => Some((&[U8, U16], Dimensions::Vec4)),
        Semantic::Weights(0) => Some((&[F32, U8, U16], Dimensions::Vec4)),
        // VEC3 colours are allowed too (see the caller).
        Semantic::Colors(0) => Some((&[F32, U8, U16], Dimensions::Vec4)),
        _ => None,
    }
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
pub(crate) fn check_storage(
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

/// Check every accessor of a triangle primitive that [`read_primitive`] reads; return what
/// reading it will take.
fn check_primitive(
    primitive: &gltf::Primitive,
    buffers: &[Vec<u8>],
    label: &str,
) -> std::result::Result<Estimate, String> {
    let Some(position) = primitive.get(&Semantic::Positions) else {
        return Err(format!("{label} has no POSITION"));
    };
    let count = position.count() as u64;
    let mut vertex_bytes = 0u64;
    for (semantic, accessor) in primitive.attributes() {
        let Some((types, mut dims)) = allowed_storage(&semantic) else {
            continue;
        };
        if semantic == Semantic::Colors(0) && accessor.dimensions() == Dimensions::Vec3 {
            dims = Dimensions::Vec3;
        }
        let what = format!("{label} {}", semantic.to_string());
        check_storage(&accessor, types, dims, &what)?;
        check_accessor(&accessor, buffers, &what)?;
        if accessor.count() as u64 != count {
            return Err(format!(
                "{label}: {} has {} entries, POSITION has {count}",
                semantic.to_string(),
                accessor.count()
            ));
        }
        // Read into f32 (u16 for joints) components.
        vertex_bytes += match semantic {
            Semantic::Joints(_) => 8,
            _ => dims.multiplicity() as u64 * 4,
        };
    }
    let index_count = match primitive.indices() {
        Some(accessor) => {
            let what = format!("{label} indices");
            check_storage(
                &accessor,
                &[DataType::U8, DataType::U16, DataType::U32],
                Dimensions::Scalar,
                &what,
            )?;
            check_accessor(&accessor, buffers, &what)?;
            accessor.count() as u64
        }
        None => count,
    };
    // The raw u32 indices, then the triangle list (three per index for strips and fans).
    let triangle_factor = if primitive.mode() == Mode::Triangles {
        1
    } else {
        3
    };
    let indices = index_count.saturating_mul(triangle_factor);
    Ok(Estimate {
        vertices: count,
        indices,
        bytes: count
            .saturating_mul(vertex_bytes)
            .saturating_add(index_count.saturating_add(indices).saturating_mul(4)),
    })
}

/// Resolve every buffer: the GLB BIN chunk (moved, not copied) or an external file or data URI,
/// each checked against its declared length. Returns the buffers and the external files read.
fn read_buffers(
    gltf: &gltf::Gltf,
    mut blob: Option<Vec<u8>>,
    base_dir: &Path,
    allow_outside: bool,
    max_bytes: u64,
) -> std::result::Result<(Vec<Vec<u8>>, Vec<PathBuf>), String> {
    let mut out = Vec::new();
    let mut files = Vec::new();
    let mut total = 0u64;
    for buffer in gltf.buffers() {
        let declared = buffer.length() as u64;
        total = total.saturating_add(declared);
        if total > max_bytes {
            return Err(format!(
                "the buffers declare {} MiB in all, over the limit of {} MiB (--max-output)",
                super::mib(total),
                max_bytes >> 20
            ));
        }
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                if buffer.index() == 0 {
                    format!(
                        "buffer {} refers to the GLB BIN chunk, which is missing",
                        buffer.index()
                    )
                } else {
                    format!(
                        "buffer {} refers to the GLB BIN chunk, which only buffer 0 may use",
                        buffer.index()
                    )
                }
            })?,
            gltf::buffer::Source::Uri(u) => match uri::resolve(u, base_dir, allow_outside)
                .map_err(|e| format!("buffer {}: {e}", buffer.index()))?
            {
                uri::Resolved::Data(d) => d,
                uri::Resolved::File(p) => {
                    if !allow_outside {
                        uri::check_confined(&p, base_dir)
                            .map_err(|e| format!("buffer {}: {e}", buffer.index()))?;
                    }
                    // Only the declared bytes are needed; a longer file is read no further.
                    let data = read_external(&p, declared)
                        .map_err(|e| format!("buffer {}: {e}", buffer.index()))?;
                    files.push(p);
                    data
                }
            },
        };
        if (data.len() as u64) < declared {
            return Err(format!(
                "buffer {} declares {} bytes but holds {}",
                buffer.index(),
                buffer.length(),
                data.len()
            ));
        }
        out.push(data);
    }
    Ok((out, files))
}

/// Largest carried texture side; a larger (or unreadable) one is dropped with a warning.
pub const MAX_TEXTURE_SIZE: u32 = 8192;
/// Largest carried texture file.
const MAX_TEXTURE_BYTES: u64 = 256 << 20;

/// The first primitive's base colour texture, carried to the skin as it is (PNG or JPEG). The
/// bytes are never decoded: only the header is read, to check the declared size. Anything odd
/// is a warning, not an error: the fur does not need the texture.
fn base_colour_texture(
    primitive: &gltf::Primitive,
    buffers: &[Vec<u8>],
    base_dir: &Path,
    allow_outside: bool,
    warnings: &mut Vec<String>,
) -> Option<crate::mesh::Texture> {
    let info = primitive
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()?;
    let image = info.texture().source();
    let label = format!("base colour image {}", image.index());
    let bytes = match image.source() {
        gltf::image::Source::View { view, .. } => {
            let data = buffers.get(view.buffer().index())?;
            data.get(view.offset()..view.offset().checked_add(view.length())?)?
                .to_vec()
        }
        gltf::image::Source::Uri { uri, .. } => match uri::resolve(uri, base_dir, allow_outside) {
            Ok(uri::Resolved::Data(d)) => d,
            Ok(uri::Resolved::File(p)) => {
                let read = if allow_outside {
                    Ok(())
                } else {
                    uri::check_confined(&p, base_dir)
                }
                .and_then(|()| read_external(&p, MAX_TEXTURE_BYTES));
                match read {
                    Ok(d) => d,
                    Err(e) => {
                        warnings.push(format!("{label}: {e}; the skin is baked without it"));
                        return None;
                    }
                }
            }
            Err(e) => {
                warnings.push(format!("{label}: {e}; the skin is baked without it"));
                return None;
            }
        },
    };
    let format = image::guess_format(&bytes).ok();
    let mime_type = match format {
        Some(image::ImageFormat::Png) => "image/png",
        Some(image::ImageFormat::Jpeg) => "image/jpeg",
        _ => {
            warnings.push(format!(
                "{label} is not a PNG or JPEG; the skin is baked without it"
            ));
            return None;
        }
    };
    let size =
        image::ImageReader::with_format(std::io::Cursor::new(&bytes), format?).into_dimensions();
    match size {
        Ok((w, h)) if w > 0 && h > 0 && w <= MAX_TEXTURE_SIZE && h <= MAX_TEXTURE_SIZE => {
            Some(crate::mesh::Texture {
                bytes,
                mime_type: mime_type.into(),
                width: w,
                height: h,
            })
        }
        Ok((w, h)) => {
            warnings.push(format!("{label} is {w}x{h}, over {MAX_TEXTURE_SIZE} px a side; the skin is baked without it"));
            None
        }
        Err(e) => {
            warnings.push(format!(
                "{label}: unreadable header ({e}); the skin is baked without it"
            ));
            None
        }
    }
}

/// The first `len` bytes of a regular file (fewer if it is shorter).
fn read_external(path: &Path, len: u64) -> std::result::Result<Vec<u8>, String> {
    use std::io::Read;
    let meta =
        std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if !meta.is_file() {
        return Err(format!(
            "{} is not a regular file (a folder, FIFO or device is never read)",
            path.display()
        ));
    }
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut data = Vec::with_capacity(len.min(meta.len()) as usize);
    file.take(len)
        .read_to_end(&mut data)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Ok(data)
}

/// Every buffer of a glTF (used by `inspect`, which reads baked files back).
pub(crate) fn load_buffers(
    gltf: &gltf::Gltf,
    base_dir: &Path,
    allow_outside: bool,
) -> std::result::Result<Vec<Vec<u8>>, String> {
    read_buffers(
        gltf,
        gltf.blob.clone(),
        base_dir,
        allow_outside,
        crate::write::GLB_MAX_BYTES,
    )
    .map(|(buffers, _)| buffers)
}

/// Check that an accessor's bytes lie inside its view and the view inside its buffer, so the
/// reader never reads out of bounds, and that its elements do not overlap (a stride shorter
/// than an element makes the reader panic).
pub(crate) fn check_accessor(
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

fn read_primitive(
    primitive: &gltf::Primitive,
    buffers: &[Vec<u8>],
    transform: Mat4,
    label: &str,
    warnings: &mut Vec<String>,
) -> std::result::Result<Option<Part>, String> {
    let mode = primitive.mode();
    if !is_triangles(mode) {
        warnings.push(format!(
            "{label}: skipped ({mode:?} have no surface to grow fur on)"
        ));
        return Ok(None);
    }
    // check_primitive has checked every accessor read below, so a reader that returns None
    // here is a bug, reported rather than panicked on.
    let cannot = |what: &str| format!("{label}: cannot read {what}");
    let reader = primitive.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or_else(|| cannot("POSITION"))?
        .map(|p| transform.transform_point3(Vec3::from(p)))
        .collect();
    let count = positions.len();
    let normal_matrix = Mat3::from_mat4(transform).inverse().transpose();
    let mut normals: Option<Vec<Vec3>> = primitive
        .get(&Semantic::Normals)
        .map(|_| {
            reader.read_normals().map(|it| {
                it.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero())
                    .collect()
            })
        })
        .map(|n| n.ok_or_else(|| cannot("NORMAL")))
        .transpose()?;
    if let Some(n) = &normals {
        let broken = n.iter().filter(|v| *v == &Vec3::ZERO).count();
        if broken > 0 {
            warnings.push(format!(
                "{label}: {broken} of {count} normals are zero, non-finite or degenerate; \
                 normals are computed instead"
            ));
            normals = None;
        }
    }
    let uvs: Option<Vec<Vec2>> = reader
        .read_tex_coords(0)
        .map(|it| it.into_f32().map(Vec2::from).collect());
    let joints: Option<Vec<[u16; 4]>> = reader.read_joints(0).map(|it| it.into_u16().collect());
    let weights: Option<Vec<[f32; 4]>> = reader.read_weights(0).map(|it| it.into_f32().collect());
    let colors: Option<Vec<[f32; 4]>> =
        reader.read_colors(0).map(|it| it.into_rgba_f32().collect());
    for (semantic, len) in [
        (Semantic::Colors(0), colors.as_ref().map(Vec::len)),
        (Semantic::TexCoords(0), uvs.as_ref().map(Vec::len)),
        (Semantic::Joints(0), joints.as_ref().map(Vec::len)),
        (Semantic::Weights(0), weights.as_ref().map(Vec::len)),
    ] {
        let declared = primitive.get(&semantic).is_some();
        if declared && len != Some(count) {
            return Err(format!(
                "{label}: {} has {} entries, POSITION has {count}",
                semantic.to_string(),
                len.unwrap_or(0)
            ));
        }
    }
    if primitive.morph_targets().len() > 0 {
        warnings.push(format!("{label}: morph targets are dropped"));
    }
    let raw: Vec<u32> = match primitive.indices() {
        Some(_) => reader
            .read_indices()
            .ok_or_else(|| cannot("indices"))?
            .into_u32()
            .collect(),
        None => (0..count as u32).collect(),
    };
    if let Some(&bad) = raw.iter().find(|&&i| i as usize >= count) {
        return Err(format!(
            "{label}: index {bad} is out of range ({count} vertices)"
        ));
    }
    let mut indices = triangulate(mode, &raw);
    if transform.determinant() < 0.0 {
        // A mirroring transform flips the winding; restore counter-clockwise fronts.
        for t in indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
    Ok(Some(Part {
        colors,
        positions,
        normals,
        uvs,
        joints,
        weights,
        indices,
    }))
}

/// Triangle lists from lists, strips and fans (glTF winding rules).
fn triangulate(mode: Mode, raw: &[u32]) -> Vec<u32> {
    match mode {
        Mode::TriangleStrip => (0..raw.len().saturating_sub(2))
            .flat_map(|i| {
                if i % 2 == 0 {
                    [raw[i], raw[i + 1], raw[i + 2]]
                } else {
                    [raw[i + 1], raw[i], raw[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..raw.len().saturating_sub(1))
            .flat_map(|i| [raw[0], raw[i], raw[i + 1]])
            .collect(),
        _ => raw[..raw.len() / 3 * 3].to_vec(),
    }
}

/// Concatenate primitives into one mesh. An attribute survives only if every part has it.
fn merge(parts: Vec<Part>, name: String, warnings: &mut Vec<String>) -> Mesh {
    let all = |f: fn(&Part) -> bool| parts.iter().all(f);
    let (has_normals, has_uvs) = (all(|p| p.normals.is_some()), all(|p| p.uvs.is_some()));
    let has_skin = all(|p| p.joints.is_some() && p.weights.is_some());
    let has_colors = all(|p| p.colors.is_some());
    if !has_normals && parts.iter().any(|p| p.normals.is_some()) {
        warnings.push("some primitives have no NORMAL: normals are computed for all".into());
    }
    if !has_skin && parts.iter().any(|p| p.joints.is_some()) {
        warnings.push("some primitives are not skinned: skinning data is dropped".into());
    }
    let mut mesh = Mesh {
        name,
        normals: has_normals.then(Vec::new),
        uvs: has_uvs.then(Vec::new),
        joints: has_skin.then(Vec::new),
        weights: has_skin.then(Vec::new),
        colors: has_colors.then(Vec::new),
        ..Mesh::default()
    };
    for part in parts {
        if let (Some(all), Some(p)) = (&mut mesh.colors, part.colors) {
            all.extend(p);
        }
        let offset = mesh.positions.len() as u32;
        mesh.indices.extend(part.indices.iter().map(|i| i + offset));
        mesh.positions.extend(part.positions);
        if let (Some(all), Some(p)) = (&mut mesh.normals, part.normals) {
            all.extend(p);
        }
        if let (Some(all), Some(p)) = (&mut mesh.uvs, part.uvs) {
            all.extend(p);
        }
        if let (Some(all), Some(p)) = (&mut mesh.joints, part.joints) {
            all.extend(p);
        }
        if let (Some(all), Some(p)) = (&mut mesh.weights, part.weights) {
            all.extend(p);
        }
    }
    mesh
}
