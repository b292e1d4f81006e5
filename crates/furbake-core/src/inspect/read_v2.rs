//! Reading a version-2 file into the merged view of [`BakedFile`]: every triangle primitive
//! of every mesh the scene shows, once, skins first, then fur, where the first node that shows
//! it puts it (a skinned mesh where its skin puts it at rest, the rig adjusted to match), with the
//! transforms to every other place it is shown (other nodes, `EXT_mesh_gpu_instancing`
//! instances) as [`BakedFile::instances`]. A file whose one skin is the fur's base surface (OBJ, the demo) reads with the
//! numbering of version 1: the skin is "shell 0".

use std::path::Path;

use glam::{Mat3, Mat4, Vec3};
use gltf::mesh::Semantic;

use super::read::{
    image_headers, index_list, mark_undecodable, mesh_extras, read_colour, read_float_attr,
    read_joints, read_material_look, read_noise, read_rig, BakedFile, DrawPart, FurView,
    MaterialLook, PartKind,
};
use crate::error::{Error, Result};
use crate::format::{
    Attribute, FinInfo, FurExtras, FurPrimitive, Primitives, VertexOrder, FUR_VEC4_FORMAT_VERSION,
};
use crate::load::buffers::Buffers;

/// One mesh the scene shows, with the transform its merged-view data is read with and the
/// instance transforms that place that data in the scene.
struct Shown<'a> {
    mesh: gltf::Mesh<'a>,
    /// What the data is read with: a world transform of the mesh (its first placement's that
    /// can be undone), or, when the node is skinned, where its skin puts it at rest
    /// ([`crate::rig::Rig::rest_transform`]; the file's rig takes that back out of its inverse
    /// bind matrices, so the skin still places it).
    transform: Mat4,
    /// The node is skinned: its joints, not `instances`, place the data.
    skinned: bool,
    /// Where each placement shows the data read with `transform` (`placement * transform⁻¹`;
    /// `[IDENTITY]` for a mesh shown once): those that keep its handedness first, then the
    /// mirroring ones.
    instances: Vec<Mat4>,
    records: Vec<FurPrimitive>,
}

/// Every mesh the default scene (or, without one, every root node) shows, in the loader's
/// walk order, one entry per mesh with all its placements ([`super::instances`]), and notes on
/// what of them the merged view cannot show.
fn shown_meshes<'a>(
    gltf: &'a gltf::Gltf,
    buffers: &Buffers<'_>,
    rest: Option<(usize, Mat4)>,
    notes: &mut Vec<String>,
) -> std::result::Result<Vec<Shown<'a>>, String> {
    let walk = crate::load::gltf::scene::walk(gltf)?;
    let placements = super::instances::placements(gltf, &walk.roots, buffers)?;
    let mut out: Vec<Shown> = Vec::new();
    for job in walk.jobs {
        if out.iter().any(|s| s.mesh.index() == job.mesh_index) {
            continue;
        }
        let mesh = gltf
            .meshes()
            .nth(job.mesh_index)
            .expect("the walk names meshes of the document");
        let records = match mesh_extras(&mesh)? {
            Some(FurExtras {
                primitives: Primitives::List(list),
                ..
            }) => list,
            _ => Vec::new(),
        };
        let placed = &placements[job.mesh_index];
        let skinned = placed.first().is_some_and(|p| p.skinned);
        let (transform, instances) = match placed.as_slice() {
            [] => (job.transform, vec![Mat4::IDENTITY]),
            [first, ..] if first.skinned => {
                if placed.len() > 1 {
                    notes.push(format!(
                        "mesh '{}' is shown {} times; it is skinned, so it is drawn once, \
                         posed by the skin of node {}",
                        job.mesh_name,
                        placed.len(),
                        first.node
                    ));
                }
                // Sized as the scene sizes it: the skin's rest transform, when it is the rig's.
                let skin = gltf
                    .nodes()
                    .nth(first.node)
                    .and_then(|n| n.skin())
                    .map(|s| s.index());
                let at_rest = rest.filter(|(r, _)| Some(*r) == skin).map(|(_, m)| m);
                (at_rest.unwrap_or(Mat4::IDENTITY), vec![Mat4::IDENTITY])
            }
            [one] => (one.world, vec![Mat4::IDENTITY]),
            several => {
                // The data is read where the first placement that can be undone (not scaled
                // to nothing) puts it, in the scene's units as every other mesh; each
                // placement is that reading moved to its own place.
                let reference = several
                    .iter()
                    .map(|p| p.world)
                    .find(|w| w.determinant().abs() > f32::MIN_POSITIVE)
                    .unwrap_or(several[0].world);
                let undo = reference.inverse();
                let (mut kept, mirrored): (Vec<Mat4>, Vec<Mat4>) = several
                    .iter()
                    .map(|p| p.world * undo)
                    .filter(|m| m.is_finite())
                    .partition(|m| m.determinant() >= 0.0);
                kept.extend(mirrored);
                if kept.is_empty() {
                    kept.push(Mat4::IDENTITY);
                }
                (reference, kept)
            }
        };
        out.push(Shown {
            transform,
            skinned,
            instances,
            mesh,
            records,
        });
    }
    Ok(out)
}

/// The merged arrays, grown part by part.
#[derive(Default)]
struct Merged {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    texcoord1: Vec<[f32; 2]>,
    layers: Vec<f32>,
    directions: Vec<[f32; 3]>,
    colors: Vec<[f32; 4]>,
    masks: Vec<[f32; 2]>,
    colour_uvs: Vec<[f32; 2]>,
    /// White where a part has no vertex colour; `any_vertex_colour` once one has.
    vertex_colours: Vec<[f32; 4]>,
    any_vertex_colour: bool,
    joints: Vec<[u16; 4]>,
    weights: Vec<[f32; 4]>,
    skinned: bool,
}

impl Merged {
    /// Renumber the `base * shells` shell vertices of a fur primitive numbered by vertex
    /// (`--compress`) from `first` by shell, the order the merged view and its checks use.
    fn renumber_by_shell(&mut self, first: usize, base: usize, shells: usize) {
        fn by_shell<T: Copy>(a: &mut [T], first: usize, base: usize, shells: usize) {
            // An array this part did not fill (joints of an unskinned file) is shorter.
            let Some(part) = a.get_mut(first..first + base * shells) else {
                return;
            };
            let old = part.to_vec();
            for (i, x) in old.into_iter().enumerate() {
                part[VertexOrder::ByVertex.to_by_shell(i, base, shells)] = x;
            }
        }
        let (f, v, n) = (first, base, shells);
        by_shell(&mut self.positions, f, v, n);
        by_shell(&mut self.normals, f, v, n);
        by_shell(&mut self.uvs, f, v, n);
        by_shell(&mut self.texcoord1, f, v, n);
        by_shell(&mut self.layers, f, v, n);
        by_shell(&mut self.directions, f, v, n);
        by_shell(&mut self.colors, f, v, n);
        by_shell(&mut self.masks, f, v, n);
        by_shell(&mut self.colour_uvs, f, v, n);
        by_shell(&mut self.vertex_colours, f, v, n);
        by_shell(&mut self.joints, f, v, n);
        by_shell(&mut self.weights, f, v, n);
    }

    /// A part's vertex colours, or white for its `count` vertices.
    fn add_vertex_colours(&mut self, colours: Option<Vec<[f32; 4]>>, count: usize) {
        match colours {
            Some(c) => {
                self.any_vertex_colour = true;
                append(&mut self.vertex_colours, c);
            }
            None => self
                .vertex_colours
                .extend(std::iter::repeat_n([1.0; 4], count)),
        }
    }
}

fn transform_points(t: Mat4, v: &mut [[f32; 3]]) {
    for p in v {
        *p = t.transform_point3(Vec3::from(*p)).to_array();
    }
}

/// The fur's extrusions (`_FUR` and the length factor) where transform `t` puts them.
/// `_FUR` is the mesh-space direction POSITION moves along (FORMAT.md: `POSITION = base +
/// _FUR * length * layer * length_factor`, in mesh units), so a renderer's node matrix
/// carries it as it carries POSITION: as a vector, not as a normal. The two agree only for a
/// rotation, mirror or uniform scale; under a non-uniform scale (a quad stretched into a floor,
/// a cube squashed into a slab) the normal's transform leaves every shell off its extrusion line
/// (issue 21). The vector's stretch times `ratio` (the record's mesh-unit length over the file's
/// scene-unit one) goes into the length factor, so `direction * length * layer * factor` with the
/// file's scene-unit length is exactly the transformed extrusion.
fn transform_extrusions(t: Mat4, d: &mut [[f32; 3]], factors: &mut [[f32; 2]], ratio: f32) {
    if t == Mat4::IDENTITY {
        return;
    }
    let m = Mat3::from_mat4(t);
    for (d, f) in d.iter_mut().zip(factors) {
        let v = m * Vec3::from(*d);
        let stretch = v.length();
        *d = v.normalize_or_zero().to_array();
        f[0] *= stretch * ratio;
    }
}

fn transform_normals(t: Mat4, v: &mut [[f32; 3]]) {
    let m = Mat3::from_mat4(t).inverse().transpose();
    for n in v {
        *n = (m * Vec3::from(*n)).normalize_or_zero().to_array();
    }
}

/// Where a skin samples its base colour texture: its set and `KHR_texture_transform`.
fn colour_set(p: &gltf::Primitive) -> Option<crate::load::gltf::texture::Sampling> {
    p.material()
        .pbr_metallic_roughness()
        .base_color_texture()
        .map(|t| crate::load::gltf::texture::sampling(&t))
}

pub fn read(
    path: &Path,
    gltf: &gltf::Gltf,
    buffers: &Buffers<'_>,
    file_bytes: u64,
) -> Result<BakedFile> {
    let bad = Error::gltf_in(path);
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let mut notes = Vec::new();
    let mut rig = read_rig(gltf, buffers.slices()).map_err(bad)?;
    // The rig's skinned mesh is read where its skin puts it at rest, in the scene's units as
    // every other mesh (a quantizer's mesh units can be 100× the scene's), and its inverse bind
    // matrices take that transform back out: `skin × rest⁻¹ × (rest × p)` is the file's pose.
    let rest = rig.as_mut().and_then(|r| {
        let skin = gltf
            .nodes()
            .find_map(|n| n.skin().filter(|_| n.mesh().is_some()))?
            .index();
        let rest = r.rest_transform();
        let undo = rest.inverse();
        for m in &mut r.inverse_bind_matrices {
            *m = (Mat4::from_cols_array(m) * undo).to_cols_array();
        }
        Some((skin, rest))
    });
    let shown = shown_meshes(gltf, buffers, rest, &mut notes).map_err(bad)?;
    // Each shown mesh's instances, once, in one list the parts take ranges of.
    let mut instances: Vec<[[f32; 4]; 4]> = Vec::new();
    let instance_ranges: Vec<std::ops::Range<usize>> = shown
        .iter()
        .map(|s| {
            let start = instances.len();
            instances.extend(s.instances.iter().map(|m| m.to_cols_array_2d()));
            start..instances.len()
        })
        .collect();
    let file_extras = gltf
        .meshes()
        .find_map(|m| mesh_extras(&m).ok().flatten())
        .ok_or_else(|| bad("no mesh has extras.furbake".into()))?;
    let fur_of = |s: &Shown, p: usize| s.records.iter().find(|r| r.fur as usize == p).cloned();

    let mut m = Merged::default();
    let mut skin_indices = Vec::new();
    let mut fur_indices = Vec::new();
    let mut attribute_names: Vec<String> = Vec::new();
    let mut size_budget: Vec<(String, u64)> = Vec::new();
    let mut furs: Vec<FurView> = Vec::new();
    // Each skin's place in the merged view, by (mesh, primitive): (first vertex, count); and
    // each fur's skin, by its index in `furs`.
    let mut skins_at: Vec<((usize, usize), usize, usize)> = Vec::new();
    let mut fur_skins: Vec<(usize, usize)> = Vec::new();
    let mut lod_lists: Vec<Vec<u32>> = Vec::new();
    let mut position_min_max: Option<([f32; 3], [f32; 3])> = None;
    let mut quantized = false;
    let mut noise = None;
    let mut parts: Vec<DrawPart> = Vec::new();
    let mut materials: Vec<MaterialLook> = Vec::new();
    let mut material_slots: Vec<(Option<usize>, usize)> = Vec::new();
    // Images a material uses whose pixels do not decode: (image index, why).
    let mut warnings: Vec<(usize, String)> = Vec::new();
    let mut look = |index: Option<usize>, warnings: &mut Vec<(usize, String)>| -> usize {
        if let Some(&(_, slot)) = material_slots.iter().find(|(i, _)| *i == index) {
            return slot;
        }
        let material = match index.and_then(|i| gltf.materials().nth(i)) {
            Some(m) => {
                let read = read_material_look(&m, buffers.slices(), base_dir);
                warnings.extend(read.undecodable);
                read.look
            }
            None => MaterialLook {
                name: "default".into(),
                base_colour_factor: [1.0; 4],
                base_colour_texture: None,
                double_sided: false,
                alpha_mode: super::read::AlphaMode::Opaque,
            },
        };
        materials.push(material);
        material_slots.push((index, materials.len() - 1));
        materials.len() - 1
    };
    // What an accessor takes in the file: a compressed view's encoded bytes, else its elements.
    let stored = |a: &gltf::Accessor| {
        a.view()
            .and_then(|v| crate::load::plain::encoded_bytes(&v))
            .unwrap_or_else(|| {
                a.count() as u64 * a.view().and_then(|v| v.stride()).unwrap_or(a.size()) as u64
            })
    };

    // Skins first, then fur: a version-1 reader's "shell 0" comes first.
    for pass_fur in [false, true] {
        for (s, instance_range) in shown.iter().zip(&instance_ranges) {
            for p in s.mesh.primitives() {
                let record = fur_of(s, p.index());
                if record.is_some() != pass_fur {
                    continue;
                }
                if p.mode() != gltf::mesh::Mode::Triangles {
                    if !pass_fur {
                        notes.push(format!(
                            "mesh '{}' primitive {} ({:?}) is not drawn: the viewer draws \
                             triangle lists",
                            s.mesh
                                .name()
                                .map_or_else(|| format!("#{}", s.mesh.index()), String::from),
                            p.index(),
                            p.mode()
                        ));
                    }
                    continue;
                }
                let label = format!("mesh {} primitive {}", s.mesh.index(), p.index());
                let first = m.positions.len();
                let count;
                macro_rules! floats {
                    ($n:literal, $semantic:expr) => {
                        read_float_attr::<$n>(&p, $semantic, buffers)
                            .map_err(|e| bad(format!("{label}: {e}")))?
                    };
                }
                macro_rules! floats_colour {
                    ($semantic:expr) => {
                        read_colour(&p, $semantic, buffers)
                            .map_err(|e| bad(format!("{label}: {e}")))?
                    };
                }
                let (mut positions, qp) = floats!(3, Semantic::Positions)
                    .ok_or_else(|| bad(format!("{label} has no POSITION")))?;
                count = positions.len();
                let data_bounds = super::read::bounds_of(&positions);
                let declared_bounds = p.get(&Semantic::Positions).and_then(|a| {
                    let parse = |v: Option<gltf::json::Value>| -> Option<[f32; 3]> {
                        serde_json::from_value(v?).ok()
                    };
                    Some((parse(a.min())?, parse(a.max())?))
                });
                transform_points(s.transform, &mut positions);
                let normals = floats!(3, Semantic::Normals).map(|(mut n, _)| {
                    transform_normals(s.transform, &mut n);
                    n
                });
                let joints = read_joints(&p, buffers).map_err(|e| bad(format!("{label}: {e}")))?;
                let weights = floats!(4, Attribute::Weights0.semantic()).map(|(w, _)| w);
                let skinned = s.skinned && joints.is_some();
                let indices = match p.indices() {
                    Some(a) => index_list(a, buffers, &format!("{label} indices")).map_err(bad)?,
                    None => (0..count as u32).collect(),
                };
                if indices.iter().any(|&i| i as usize >= count) {
                    return Err(bad(format!("{label}: an index is out of range")));
                }
                // Each array merged as soon as it is read, and freed: one copy at a time.
                // Normals: as stored, or (a skin without them) computed.
                let normals = match normals {
                    Some(n) => n,
                    None => {
                        let mesh = crate::mesh::Mesh {
                            positions: positions.iter().map(|&p| Vec3::from(p)).collect(),
                            indices: indices.clone(),
                            ..Default::default()
                        };
                        crate::prepare::normals::angle_weighted(&mesh)
                            .into_iter()
                            .map(|n| n.to_array())
                            .collect()
                    }
                };
                if !pass_fur {
                    m.directions.extend(normals.iter().copied());
                }
                append(&mut m.normals, normals);
                append(&mut m.positions, positions);
                // Joints and weights only once a part is skinned (the parts before it get
                // zeros then): an unskinned file holds no zero rows at all.
                match (joints, weights) {
                    (Some(j), Some(w)) if skinned => {
                        m.skinned = true;
                        m.joints.resize(first, [0; 4]);
                        m.weights.resize(first, [0.0; 4]);
                        m.joints.extend(j);
                        m.weights.extend(w);
                    }
                    _ if m.skinned => {
                        m.joints.extend(std::iter::repeat_n([0; 4], count));
                        m.weights.extend(std::iter::repeat_n([0.0; 4], count));
                    }
                    _ => {}
                }
                if let Some(record) = record {
                    // A fur primitive.
                    quantized |= qp;
                    let (uvs, _) = floats!(2, Attribute::Texcoord0.semantic())
                        .ok_or_else(|| bad(format!("{label} has no TEXCOORD_0")))?;
                    append(&mut m.uvs, uvs);
                    let (t1, q1) = floats!(2, Attribute::Texcoord1.semantic())
                        .ok_or_else(|| bad(format!("{label} has no TEXCOORD_1")))?;
                    quantized |= q1;
                    let no_fur = || bad(format!("{label} has no _FUR"));
                    // Version 2's _FUR is VEC4, its w a copy of the layer; version 3's is the
                    // direction alone, the layer in TEXCOORD_1.x only.
                    let mut directions: Vec<[f32; 3]> = if file_extras.format_version
                        == FUR_VEC4_FORMAT_VERSION
                    {
                        let (fur, _) = floats!(4, Attribute::Fur.semantic()).ok_or_else(no_fur)?;
                        m.layers.extend(fur.iter().map(|f| f[3]));
                        fur.iter().map(|f| [f[0], f[1], f[2]]).collect()
                    } else {
                        m.layers.extend(t1.iter().map(|t| t[0]));
                        let (fur, qf) = floats!(3, Attribute::Fur.semantic()).ok_or_else(no_fur)?;
                        quantized |= qf;
                        fur
                    };
                    append(&mut m.texcoord1, t1);
                    let (mut factors, _) = floats!(2, Attribute::FurFactors.semantic())
                        .ok_or_else(|| bad(format!("{label} has no TEXCOORD_2")))?;
                    // Mesh-unit length per scene unit along each direction, into the length
                    // factor: the merged view has the file's one length (scene units).
                    let ratio = record.length / file_extras.length;
                    let ratio = if ratio.is_finite() { ratio } else { 1.0 };
                    transform_extrusions(s.transform, &mut directions, &mut factors, ratio);
                    append(&mut m.directions, directions);
                    append(&mut m.masks, factors);
                    let (colors, _) = floats!(4, Attribute::Color0.semantic())
                        .ok_or_else(|| bad(format!("{label} has no COLOR_0")))?;
                    append(&mut m.colors, colors);
                    m.add_vertex_colours(floats_colour!(Attribute::SkinColour.semantic()), count);
                    let colour_uvs = floats!(2, Attribute::ColourUv.semantic()).map(|c| c.0);
                    append(
                        &mut m.colour_uvs,
                        colour_uvs.unwrap_or_else(|| vec![[0.0; 2]; count]),
                    );
                    if position_min_max.is_none() {
                        position_min_max = declared_bounds;
                    }
                    if noise.is_none() {
                        let (n, png_len) =
                            read_noise(p.material(), buffers.slices(), base_dir).map_err(bad)?;
                        size_budget.push(("noise image (PNG)".into(), png_len));
                        noise = Some(n);
                    }
                    if attribute_names.is_empty() {
                        attribute_names = p.attributes().map(|(s, _)| s.to_string()).collect();
                    }
                    for (semantic, a) in p.attributes() {
                        add_budget(&mut size_budget, semantic.to_string(), stored(&a));
                    }
                    if let Some(a) = p.indices() {
                        add_budget(&mut size_budget, "indices (fur)".into(), stored(&a));
                    }
                    let start = fur_indices.len();
                    append_offset(&mut fur_indices, indices, first as u32);
                    let mut lod_ranges = Vec::new();
                    for lod in record.lods.iter().filter(|l| l.level > 0) {
                        let accessor =
                            gltf.accessors().nth(lod.accessor as usize).ok_or_else(|| {
                                bad(format!(
                                    "{label}: LOD {} names accessor {}, which does not exist",
                                    lod.level, lod.accessor
                                ))
                            })?;
                        add_budget(
                            &mut size_budget,
                            format!("indices (LOD {})", lod.level),
                            stored(&accessor),
                        );
                        let list = index_list(accessor, buffers, "LOD indices").map_err(bad)?;
                        let k = lod.level as usize - 1;
                        if lod_lists.len() <= k {
                            lod_lists.resize(k + 1, Vec::new());
                        }
                        let begin = lod_lists[k].len();
                        append_offset(&mut lod_lists[k], list, first as u32);
                        lod_ranges.push(begin..lod_lists[k].len());
                    }
                    // Numbered by vertex (`--compress`): read by shell, indices with it.
                    let (v, n) = (
                        record.base_vertex_count as usize,
                        file_extras.shells as usize,
                    );
                    if record.vertex_order == VertexOrder::ByVertex && v * n <= count {
                        m.renumber_by_shell(first, v, n);
                        let renumber = |list: &mut [u32]| {
                            for i in list {
                                let local = (*i as usize).wrapping_sub(first);
                                if local < count {
                                    *i = (first + VertexOrder::ByVertex.to_by_shell(local, v, n))
                                        as u32;
                                }
                            }
                        };
                        renumber(&mut fur_indices[start..]);
                        for (k, r) in record
                            .lods
                            .iter()
                            .filter(|l| l.level > 0)
                            .map(|l| l.level as usize - 1)
                            .zip(&lod_ranges)
                        {
                            renumber(&mut lod_lists[k][r.clone()]);
                        }
                    }
                    parts.push(DrawPart {
                        kind: PartKind::Fur,
                        indices: start..fur_indices.len(),
                        lod_ranges: lod_ranges.clone(),
                        instances: instance_range.clone(),
                        material: look(record.material.map(|m| m as usize), &mut warnings),
                    });
                    // The merged view is in scene units: the file's length.
                    fur_skins.push((s.mesh.index(), record.skin as usize));
                    furs.push(FurView {
                        record: FurPrimitive {
                            length: file_extras.length,
                            ..record
                        },
                        first_vertex: first,
                        indices: start..fur_indices.len(),
                        lod_ranges,
                        declared_bounds,
                        data_bounds,
                    });
                } else {
                    // A skin primitive: layer 0, no fur attributes.
                    skins_at.push(((s.mesh.index(), p.index()), first, count));
                    let colour_uvs = colour_set(&p).and_then(|s| {
                        let (uvs, _) =
                            read_float_attr::<2>(&p, Semantic::TexCoords(s.tex_coord), buffers)
                                .ok()
                                .flatten()?;
                        Some(
                            uvs.into_iter()
                                .map(|uv| s.apply(glam::Vec2::from(uv)).to_array())
                                .collect::<Vec<_>>(),
                        )
                    });
                    m.layers.extend(std::iter::repeat_n(0.0, count));
                    m.uvs.extend(std::iter::repeat_n([0.0; 2], count));
                    m.texcoord1.extend(std::iter::repeat_n([0.0; 2], count));
                    m.masks.extend(std::iter::repeat_n([1.0; 2], count));
                    m.colors.extend(std::iter::repeat_n([1.0; 4], count));
                    m.add_vertex_colours(floats_colour!(Semantic::Colors(0)), count);
                    m.colour_uvs
                        .extend(colour_uvs.unwrap_or_else(|| vec![[0.0; 2]; count]));
                    let start = skin_indices.len();
                    let mut indices = indices;
                    if !s.skinned && s.transform.determinant() < 0.0 {
                        // Read with a mirroring transform: keep its fronts counter-clockwise.
                        for t in indices.chunks_exact_mut(3) {
                            t.swap(1, 2);
                        }
                    }
                    append_offset(&mut skin_indices, indices, first as u32);
                    parts.push(DrawPart {
                        kind: PartKind::Skin,
                        indices: start..skin_indices.len(),
                        lod_ranges: Vec::new(),
                        instances: instance_range.clone(),
                        material: look(p.material().index(), &mut warnings),
                    });
                    if let Some(a) = p.indices() {
                        add_budget(&mut size_budget, "indices (skin)".into(), stored(&a));
                    }
                }
            }
        }
    }
    // A skin that is its fur's base surface (OBJ, the demo: FORMAT.md "Layout") reads as
    // version 1's shell 0: the fur's UVs, directions and factors at layer 0.
    for (view, key) in furs.iter().zip(&fur_skins) {
        let Some(&(_, skin, count)) = skins_at.iter().find(|(k, _, _)| k == key) else {
            continue;
        };
        let v = view.record.base_vertex_count as usize;
        let base = |i: usize| -> [f32; 3] {
            let f = view.first_vertex + i;
            std::array::from_fn(|c| {
                m.positions[f][c]
                    - m.directions[f][c] * view.record.length * m.layers[f] * m.masks[f][0]
            })
        };
        let same = count == v
            && (0..v).all(|i| {
                let (a, b) = (base(i), m.positions[skin + i]);
                (0..3).all(|c| (a[c] - b[c]).abs() <= 1e-5 * (1.0 + b[c].abs()))
            });
        if same {
            for i in 0..v {
                let f = view.first_vertex + i;
                m.uvs[skin + i] = m.uvs[f];
                m.directions[skin + i] = m.directions[f];
                m.masks[skin + i] = m.masks[f];
            }
        }
    }
    if furs.is_empty() {
        return Err(bad("no fur primitive: the records list none".into()));
    }
    // The merged view's record: one fur primitive's counts, or the totals.
    let mut extras = file_extras.clone();
    let one = (furs.len() == 1).then(|| furs[0].clone());
    extras.base_vertex_count = furs.iter().map(|f| f.record.base_vertex_count).sum();
    extras.vertex_count = m.positions.len() as u32;
    extras.lods = furs[0].record.lods.clone();
    if let Some(f) = &one {
        extras.fins = f.record.fins.clone().map(|fi| FinInfo {
            first_vertex: fi.first_vertex + f.first_vertex as u32,
            ..fi
        });
        extras.fur_base_triangles = f.record.fur_base_triangles;
    }
    let fur_colour_override = extras.fur_colour_override;
    Ok(BakedFile {
        positions: m.positions,
        normals: m.normals,
        uvs: m.uvs,
        texcoord1: m.texcoord1,
        layers: m.layers,
        directions: m.directions,
        colors: m.colors,
        joints: m.skinned.then_some(m.joints),
        weights: m.skinned.then_some(m.weights),
        skin_indices,
        fur_indices,
        lod_indices: lod_lists,
        position_min_max,
        extras,
        noise: noise.expect("a fur primitive read its noise"),
        attribute_names,
        file_bytes,
        quantized,
        masks: Some(m.masks),
        size_budget,
        rig,
        furs,
        images: {
            let mut images = image_headers(gltf, buffers.slices(), base_dir);
            mark_undecodable(&mut images, &warnings);
            images
        },
        colour_uvs: m.colour_uvs,
        vertex_colours: m.any_vertex_colour.then_some(m.vertex_colours),
        parts,
        materials,
        fur_colour_override,
        instances,
        notes,
    })
}

/// Add `bytes` to the budget line `name`.
/// `src` at the end of `dst` (moved, where `dst` is empty).
fn append<T>(dst: &mut Vec<T>, src: Vec<T>) {
    if dst.is_empty() {
        *dst = src;
    } else {
        dst.extend(src);
    }
}

/// [`append`] of indices, each raised by `by` (the first vertex of their primitive).
fn append_offset(dst: &mut Vec<u32>, mut src: Vec<u32>, by: u32) {
    if by != 0 {
        for i in &mut src {
            *i += by;
        }
    }
    append(dst, src);
}

fn add_budget(budget: &mut Vec<(String, u64)>, name: String, bytes: u64) {
    match budget.iter_mut().find(|(n, _)| *n == name) {
        Some((_, b)) => *b += bytes,
        None => budget.push((name, bytes)),
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use crate::inspect::{check_baked, read_baked};
    use crate::params::{BakeParams, Shells};
    use crate::pipeline::{run, Input, Silent};

    /// A one-primitive glTF (double-sided material, buffer as a data URI): `positions`,
    /// `normals` when given, `indices`, on a node with `scale`.
    fn gltf(
        positions: &[[f32; 3]],
        normals: Option<&[[f32; 3]]>,
        indices: &[u16],
        scale: [f32; 3],
    ) -> Vec<u8> {
        gltf_coloured(positions, normals, None, indices, scale)
    }

    /// [`gltf`] with a VEC3 FLOAT `COLOR_0` when given.
    fn gltf_coloured(
        positions: &[[f32; 3]],
        normals: Option<&[[f32; 3]]>,
        colours: Option<&[[f32; 3]]>,
        indices: &[u16],
        scale: [f32; 3],
    ) -> Vec<u8> {
        let mut bin: Vec<u8> = bytemuck::cast_slice(positions).to_vec();
        let mut attributes = json!({"POSITION": 0});
        let (lo, hi) = positions
            .iter()
            .fold(([f32::MAX; 3], [f32::MIN; 3]), |(l, h), p| {
                (
                    std::array::from_fn(|c| l[c].min(p[c])),
                    std::array::from_fn(|c| h[c].max(p[c])),
                )
            });
        let mut views = vec![json!({"buffer": 0, "byteOffset": 0, "byteLength": bin.len()})];
        let mut accessors = vec![json!({"bufferView": 0, "componentType": 5126,
            "count": positions.len(), "type": "VEC3", "min": lo, "max": hi})];
        if let Some(n) = normals {
            views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": n.len() * 12}));
            bin.extend_from_slice(bytemuck::cast_slice(n));
            accessors.push(json!({"bufferView": 1, "componentType": 5126,
                "count": n.len(), "type": "VEC3"}));
            attributes["NORMAL"] = json!(1);
        }
        if let Some(c) = colours {
            views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": c.len() * 12}));
            bin.extend_from_slice(bytemuck::cast_slice(c));
            accessors.push(json!({"bufferView": views.len() - 1, "componentType": 5126,
                "count": c.len(), "type": "VEC3"}));
            attributes["COLOR_0"] = json!(accessors.len() - 1);
        }
        let at = bin.len();
        bin.extend_from_slice(bytemuck::cast_slice(indices));
        views.push(json!({"buffer": 0, "byteOffset": at, "byteLength": indices.len() * 2}));
        accessors.push(json!({"bufferView": views.len() - 1, "componentType": 5123,
            "count": indices.len(), "type": "SCALAR"}));
        bin.resize(bin.len().div_ceil(4) * 4, 0);
        let doc = json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0, "scale": scale}],
            "meshes": [{"primitives": [{"attributes": attributes,
                "indices": accessors.len() - 1, "material": 0}]}],
            "materials": [{"doubleSided": true}],
            "buffers": [{"byteLength": bin.len(), "uri": format!(
                "data:application/octet-stream;base64,{}", base64::encode(&bin))}],
            "bufferViews": views,
            "accessors": accessors,
        });
        serde_json::to_vec(&doc).unwrap()
    }

    /// The 4-vertex quad without NORMAL, in the XZ plane, facing +Y.
    pub(crate) fn quad() -> Vec<u8> {
        let p = [
            [-0.5, 0.0, -0.5],
            [0.5, 0.0, -0.5],
            [0.5, 0.0, 0.5],
            [-0.5, 0.0, 0.5],
        ];
        // Stretched into a floor along X.
        gltf(&p, None, &[0, 2, 1, 0, 3, 2], [3.0, 1.0, 1.0])
    }

    /// A unit cube (24 vertices, normals per face) squashed by its node into a 1 × 1 × 0.01
    /// slab.
    pub(crate) fn slab() -> Vec<u8> {
        let (p, n, _, i) = cube();
        gltf(&p, Some(&n), &i, [1.0, 1.0, 0.01])
    }

    /// Each face's colour in a [`cube`]: +X red, -X cyan, +Y green, -Y magenta, +Z blue,
    /// -Z yellow.
    fn face_colour(normal: [f32; 3]) -> [f32; 3] {
        let axis = (0..3).find(|&a| normal[a].abs() > 0.5).unwrap();
        let mut c = [0.0; 3];
        c[axis] = 1.0;
        if normal[axis] < 0.0 {
            c = c.map(|v| 1.0 - v);
        }
        c
    }

    /// A unit cube: positions, normals per face, [`face_colour`] per face, indices.
    #[allow(clippy::type_complexity)]
    fn cube() -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u16>) {
        let (mut p, mut n, mut i) = (Vec::new(), Vec::new(), Vec::new());
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let base = p.len() as u16;
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    let mut q = [0.0f32; 3];
                    q[axis] = sign * 0.5;
                    q[u] = a * 0.5;
                    q[v] = b * 0.5 * sign;
                    let mut normal = [0.0f32; 3];
                    normal[axis] = sign;
                    p.push(q);
                    n.push(normal);
                }
                i.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
            }
        }
        let c = n.iter().map(|&n| face_colour(n)).collect();
        (p, n, c, i)
    }

    /// The problems `inspect` finds in the bake of `input`, float and quantised.
    fn problems(input: Vec<u8>) -> Vec<String> {
        baked_both(input)
            .into_iter()
            .flat_map(|(quantize, f)| {
                check_baked(&f)
                    .into_iter()
                    .map(move |e| format!("{quantize}: {e}"))
            })
            .collect()
    }

    /// The bake of `input`, float and quantised, read back.
    fn baked_both(input: Vec<u8>) -> Vec<(bool, crate::inspect::BakedFile)> {
        let dir = tempfile::tempdir().unwrap();
        let mut found = Vec::new();
        for quantize in [false, true] {
            let params = BakeParams {
                shells: Shells::Fixed(8),
                noise_size: Some(64),
                noise_frequency: 8.0,
                quantize,
                ..BakeParams::default()
            };
            let bytes = Input::Bytes {
                path: dir.path().join("in.gltf"),
                bytes: input.clone(),
            };
            let baked = run(bytes, &params, &mut Silent).unwrap();
            let path = dir.path().join(format!("out{quantize}.glb"));
            crate::write::write(&path, &baked.scene).unwrap();
            let f = read_baked(&path).unwrap();
            // The shells do stand off the surface (not a fur of zero length).
            let (first, v) = (f.furs[0].first_vertex, f.furs[0].record.base_vertex_count);
            let tip = first + (f.extras.shells as usize - 1) * v as usize;
            let p = |i: usize| glam::Vec3::from(f.positions[i]);
            assert!(p(tip).distance(p(first)) > 0.0);
            found.push((quantize, f));
        }
        found
    }

    #[test]
    fn a_vertex_coloured_cube_carries_its_skin_colour_on_every_fur_vertex() {
        let (p, n, c, i) = cube();
        let input = gltf_coloured(&p, Some(&n), Some(&c), &i, [1.0; 3]);
        for (quantize, f) in baked_both(input) {
            assert_eq!(check_baked(&f), Vec::<String>::new(), "{quantize}");
            assert!(f.attribute_names.iter().any(|a| a == "COLOR_1"));
            let colours = f.vertex_colours.as_ref().expect("vertex colours");
            assert_eq!(colours.len(), f.positions.len());
            // Skin (the input's COLOR_0, kept) and fur shells (COLOR_1) alike: each vertex has
            // the colour of the face its normal names, alpha 1 (a fin's normal is its own).
            let tolerance = if quantize { 1.0 / 255.0 } else { 1e-4 };
            let shells = f.texcoord1.iter().map(|t| t[1] < 0.5);
            for (k, ((c, n), _)) in colours
                .iter()
                .zip(&f.normals)
                .zip(shells)
                .enumerate()
                .filter(|(_, (_, shell))| *shell)
            {
                let want = face_colour(*n);
                assert!(
                    (0..3).all(|j| (c[j] - want[j]).abs() <= tolerance) && c[3] == 1.0,
                    "{quantize}: vertex {k} normal {n:?} has colour {c:?}, want {want:?}"
                );
            }
        }
        // A file without vertex colour reads none.
        assert!(baked_both(quad())
            .iter()
            .all(|(_, f)| f.vertex_colours.is_none()));
    }

    #[test]
    fn a_stretched_quad_without_normals_keeps_its_extrusion_line() {
        assert_eq!(problems(quad()), Vec::<String>::new());
    }

    #[test]
    fn a_squashed_double_sided_slab_keeps_its_extrusion_line() {
        assert_eq!(problems(slab()), Vec::<String>::new());
    }
}
