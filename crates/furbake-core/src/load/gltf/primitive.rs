//! Reading one primitive: check every accessor it will read (and what reading them all will
//! cost) before reading any, then read it into a [`Part`] with the node transform applied,
//! triangulated from lists, strips or fans.

use glam::{Mat3, Mat4, Vec2, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};

use crate::format::Attribute;
use crate::load::document::{check_accessor, check_storage, read_floats_in};
use crate::mesh::{Mesh, MorphTarget};

/// One primitive's data, before merging.
pub struct Part {
    colors: Option<Vec<[f32; 4]>>,
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    tangents: Option<Vec<glam::Vec4>>,
    /// TEXCOORD_1, read for a base colour texture that names it (its `texCoord`).
    uvs1: Option<Vec<Vec2>>,
    joints: Option<Vec<[u16; 4]>>,
    weights: Option<Vec<[f32; 4]>>,
    targets: Vec<MorphTarget>,
    indices: Vec<u32>,
}

/// What the load will hold in memory, summed over the primitives.
#[derive(Default)]
pub struct Estimate {
    pub vertices: u64,
    pub indices: u64,
    pub bytes: u64,
}

impl Estimate {
    pub fn add(&mut self, other: Estimate) -> std::result::Result<(), String> {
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

pub fn is_triangles(mode: Mode) -> bool {
    matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    )
}

/// The attributes furbake reads, and the storage each may have (glTF 2.0, 3.7.2.1); with
/// `quantized` (the file uses KHR_mesh_quantization), also that extension's: positions and UVs
/// of any 8/16-bit integer, normalized or not, normals of normalized signed bytes or shorts,
/// each decoded by `read_floats`.
fn allowed_storage(
    semantic: &Semantic,
    quantized: bool,
) -> Option<(&'static [DataType], Dimensions)> {
    use DataType::*;
    Some(match (semantic, quantized) {
        (Semantic::Positions, false) | (Semantic::Normals, false) => (&[F32], Dimensions::Vec3),
        (Semantic::Positions, true) => (&[F32, I8, U8, I16, U16], Dimensions::Vec3),
        (Semantic::Normals, true) => (&[F32, I8, I16], Dimensions::Vec3),
        (Semantic::Tangents, false) => (&[F32], Dimensions::Vec4),
        (Semantic::Tangents, true) => (&[F32, I8, I16], Dimensions::Vec4),
        (Semantic::TexCoords(0 | 1), false) => (&[F32, U8, U16], Dimensions::Vec2),
        (Semantic::TexCoords(0 | 1), true) => (&[F32, I8, U8, I16, U16], Dimensions::Vec2),
        (Semantic::Joints(0), _) => (&[U8, U16], Dimensions::Vec4),
        (Semantic::Weights(0), _) => (&[F32, U8, U16], Dimensions::Vec4),
        // VEC3 colours are allowed too (see the caller).
        (Semantic::Colors(0), _) => (&[F32, U8, U16], Dimensions::Vec4),
        _ => return None,
    })
}

/// A morph target's displacements: floats, or KHR_mesh_quantization's signed bytes or shorts.
const QUANTIZED_DISPLACEMENT: &[DataType] = &[DataType::F32, DataType::I8, DataType::I16];

/// Whether a document uses KHR_mesh_quantization, which lets integers store what core glTF
/// stores as floats.
pub fn uses_quantization(gltf: &gltf::Gltf) -> bool {
    gltf.extensions_used()
        .any(|e| e == crate::format::KHR_MESH_QUANTIZATION)
}

/// Check every accessor of a triangle primitive that [`read_primitive`] reads; return what
/// reading it will take.
pub fn check_primitive(
    primitive: &gltf::Primitive,
    buffers: &[Vec<u8>],
    quantized: bool,
    label: &str,
) -> std::result::Result<Estimate, String> {
    let Some(position) = primitive.get(&Semantic::Positions) else {
        return Err(format!("{label} has no POSITION"));
    };
    let count = position.count() as u64;
    let mut vertex_bytes = 0u64;
    for (semantic, accessor) in primitive.attributes() {
        let Some((types, mut dims)) = allowed_storage(&semantic, quantized) else {
            continue;
        };
        if semantic == Semantic::Colors(0) && accessor.dimensions() == Dimensions::Vec3 {
            dims = Dimensions::Vec3;
        }
        let what = format!("{label} {}", semantic.to_string());
        check_storage(&accessor, types, dims, &what).map_err(|e| {
            if !quantized && allowed_storage(&semantic, true).is_some_and(|(t, _)| t.contains(&accessor.data_type())) {
                format!("{e} (integers here need KHR_mesh_quantization, which the file does not list in extensionsUsed)")
            } else {
                e
            }
        })?;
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
    for (t, target) in primitive.morph_targets().enumerate() {
        for (name, accessor) in [
            (Attribute::Position.name(), target.positions()),
            (Attribute::Normal.name(), target.normals()),
        ] {
            let Some(accessor) = accessor else { continue };
            let what = format!("{label} morph target {t} {name}");
            let types = if quantized {
                QUANTIZED_DISPLACEMENT
            } else {
                &[DataType::F32]
            };
            check_storage(&accessor, types, Dimensions::Vec3, &what)?;
            check_accessor(&accessor, buffers, &what)?;
            if accessor.count() as u64 != count {
                return Err(format!(
                    "{what} has {} entries, POSITION has {count}",
                    accessor.count()
                ));
            }
            vertex_bytes += 12;
        }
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

pub fn read_primitive(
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
    // Floats, or quantized integers decoded by the glTF rules (read_floats).
    let floats3 = |semantic: Semantic| -> std::result::Result<Option<Vec<[f32; 3]>>, String> {
        primitive
            .get(&semantic)
            .map(|a| read_floats_in::<3>(&a, buffers))
            .transpose()
    };
    let positions: Vec<Vec3> = floats3(Semantic::Positions)?
        .ok_or_else(|| cannot(Attribute::Position.name()))?
        .into_iter()
        .map(|p| transform.transform_point3(Vec3::from(p)))
        .collect();
    let count = positions.len();
    let normal_matrix = Mat3::from_mat4(transform).inverse().transpose();
    let mut normals: Option<Vec<Vec3>> = floats3(Semantic::Normals)?.map(|n| {
        n.into_iter()
            .map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero())
            .collect()
    });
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
    let read_uvs = |set: u32| -> std::result::Result<Option<Vec<Vec2>>, String> {
        Ok(primitive
            .get(&Semantic::TexCoords(set))
            .map(|a| read_floats_in::<2>(&a, buffers))
            .transpose()?
            .map(|uv| uv.into_iter().map(Vec2::from).collect()))
    };
    let (uvs, uvs1) = (read_uvs(0)?, read_uvs(1)?);
    // Tangents are surface vectors, carried by the linear part; a mirroring transform flips
    // the bitangent's handedness (glTF 2.0, 3.7.2.1: bitangent = cross(normal, tangent) * w).
    let handedness = Mat3::from_mat4(transform).determinant().signum();
    let tangents: Option<Vec<glam::Vec4>> = primitive
        .get(&Semantic::Tangents)
        .map(|a| read_floats_in::<4>(&a, buffers))
        .transpose()?
        .map(|t| {
            t.into_iter()
                .map(|t| {
                    let xyz = (Mat3::from_mat4(transform) * Vec3::new(t[0], t[1], t[2]))
                        .normalize_or_zero();
                    xyz.extend(t[3].signum() * handedness)
                })
                .collect()
        });
    let joints: Option<Vec<[u16; 4]>> = reader.read_joints(0).map(|it| it.into_u16().collect());
    let weights: Option<Vec<[f32; 4]>> = reader.read_weights(0).map(|it| it.into_f32().collect());
    let colors: Option<Vec<[f32; 4]>> =
        reader.read_colors(0).map(|it| it.into_rgba_f32().collect());
    for (semantic, len) in [
        (Semantic::Colors(0), colors.as_ref().map(Vec::len)),
        (Semantic::TexCoords(0), uvs.as_ref().map(Vec::len)),
        (Semantic::Tangents, tangents.as_ref().map(Vec::len)),
        (Semantic::TexCoords(1), uvs1.as_ref().map(Vec::len)),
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
    // Displacements are vectors: the linear part of the transform, no translation.
    let linear = Mat3::from_mat4(transform);
    let mut targets = Vec::new();
    for target in primitive.morph_targets() {
        let read =
            |a: Option<gltf::Accessor>| a.map(|a| read_floats_in::<3>(&a, buffers)).transpose();
        let (p, n) = (read(target.positions())?, read(target.normals())?);
        targets.push(MorphTarget {
            positions: match p {
                Some(p) => p.into_iter().map(|d| linear * Vec3::from(d)).collect(),
                None => vec![Vec3::ZERO; count],
            },
            normals: n.map(|n| {
                n.into_iter()
                    .map(|d| normal_matrix * Vec3::from(d))
                    .collect()
            }),
        });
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
        tangents,
        uvs1,
        joints,
        weights,
        targets,
        indices,
    }))
}

impl Part {
    /// TEXCOORD_`set`, where read (sets 0 and 1).
    pub fn tex_coords(&self, set: u32) -> Option<&[Vec2]> {
        match set {
            0 => self.uvs.as_deref(),
            1 => self.uvs1.as_deref(),
            _ => None,
        }
    }
    /// This primitive alone as a mesh.
    pub fn into_mesh(self, name: String) -> Mesh {
        Mesh {
            name,
            positions: self.positions,
            normals: self.normals,
            uvs: self.uvs,
            tangents: self.tangents,
            joints: self.joints,
            weights: self.weights,
            colors: self.colors,
            indices: self.indices,
            morph_targets: self.targets,
            ..Mesh::default()
        }
    }
}

/// Triangle lists from lists, strips and fans (glTF winding rules).
pub fn triangulate(mode: Mode, raw: &[u32]) -> Vec<u32> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::document::tests::{parsed, triangle_scene};

    fn first_primitive(gltf: &gltf::Gltf) -> gltf::Primitive<'_> {
        gltf.meshes().next().unwrap().primitives().next().unwrap()
    }

    #[test]
    fn strips_and_fans_become_counter_clockwise_lists() {
        assert_eq!(
            triangulate(Mode::TriangleStrip, &[0, 1, 2, 3]),
            [0, 1, 2, 2, 1, 3]
        );
        assert_eq!(
            triangulate(Mode::TriangleFan, &[0, 1, 2, 3]),
            [0, 1, 2, 0, 2, 3]
        );
        // A list keeps whole triangles only.
        assert_eq!(triangulate(Mode::Triangles, &[0, 1, 2, 3]), [0, 1, 2]);
    }

    #[test]
    fn a_mirroring_transform_flips_the_winding_back() {
        let (gltf, buffers) = parsed(&triangle_scene(""));
        let p = first_primitive(&gltf);
        let est = check_primitive(&p, &buffers, false, "tri").unwrap();
        assert_eq!((est.vertices, est.indices), (3, 3));
        let mut warnings = Vec::new();
        let mirror = Mat4::from_scale(glam::Vec3::new(-1.0, 1.0, 1.0));
        let part = read_primitive(&p, &buffers, mirror, "tri", &mut warnings)
            .unwrap()
            .unwrap();
        assert_eq!(part.positions[1], Vec3::new(-1.0, 0.0, 0.0));
        assert_eq!(part.indices, [0, 2, 1]);
        assert!(warnings.is_empty());
    }

    #[test]
    fn an_index_past_the_vertices_is_refused() {
        // Two positions for indices 0, 1, 2.
        let json = triangle_scene("").replacen("\"count\": 3", "\"count\": 2", 1);
        let (gltf, buffers) = parsed(&json);
        let p = first_primitive(&gltf);
        let mut warnings = Vec::new();
        let e = read_primitive(&p, &buffers, Mat4::IDENTITY, "tri", &mut warnings)
            .err()
            .unwrap();
        assert!(e.contains("index 2 is out of range (2 vertices)"), "{e}");
    }

    #[test]
    fn points_are_skipped_with_a_warning_and_a_missing_position_is_refused() {
        let json = triangle_scene("").replace("\"indices\": 1", "\"indices\": 1, \"mode\": 0");
        let (gltf, buffers) = parsed(&json);
        let mut warnings = Vec::new();
        let p = first_primitive(&gltf);
        assert!(
            read_primitive(&p, &buffers, Mat4::IDENTITY, "tri", &mut warnings)
                .unwrap()
                .is_none()
        );
        assert!(warnings[0].contains("skipped"), "{warnings:?}");
        // A primitive without POSITION is refused by the parser already.
        let json = triangle_scene("").replace("\"POSITION\": 0", "\"NORMAL\": 0");
        let e = crate::load::document::parse(json.as_bytes(), std::path::Path::new("t.gltf"))
            .unwrap_err();
        assert!(e.contains("POSITION"), "{e}");
    }
}
