//! The viewer's input: the merged shell buffer of one baked mesh, field for field what
//! `furbake_core::inspect::read_baked` returns.

use std::ops::Range;
use std::path::Path;

use furbake_core::format::{Attribute, FurExtras};
use glam::{Mat4, Vec3};

use crate::error::{Result, ViewerError};
use crate::skeleton::Skeleton;

pub use furbake_core::format::NoiseKind;
pub use furbake_core::inspect::{AlphaMode, ColourImage, MaterialLook, PartKind};
pub use furbake_core::noise::NoiseTexture;

/// One baked mesh as the renderer consumes it. All vertex arrays have the same length.
#[derive(Debug, Clone)]
pub struct ViewMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub layers: Vec<f32>,
    /// `_FUR_DIRECTION`: unit extrusion direction.
    pub directions: Vec<[f32; 3]>,
    /// `TEXCOORD_1.y`: 0 shell vertex, 1 fin vertex (FORMAT.md "Fins").
    pub kinds: Vec<f32>,
    /// `_FUR_MASK.y` (FORMAT.md "Masks"): per-vertex factor on the shader's density; `None`
    /// without masks (factor 1).
    pub density_scale: Option<Vec<f32>>,
    /// `_FUR_MASK.x`: the length mask's factor (the strand's share of the fur length); `None`
    /// without masks (factor 1).
    pub length_scale: Option<Vec<f32>>,
    /// `JOINTS_0` / `WEIGHTS_0`, indices into the skeleton's joint list.
    pub joints: Option<Vec<[u16; 4]>>,
    pub weights: Option<Vec<[f32; 4]>>,
    pub skin_indices: Vec<u32>,
    pub extras: FurExtras,
    /// The square RGBA8 noise texture (FORMAT.md channel layout by `noise_kind`).
    pub noise: NoiseTexture,
    /// The node hierarchy, skin and animations of a skinned file.
    pub skeleton: Option<Skeleton>,
    /// Every level of detail, level 0 first (FORMAT.md "Levels of detail"). A file without
    /// `extras.furbake.lods` has level 0 only.
    pub lods: Vec<Lod>,
    /// The UV each vertex samples its part's base colour texture at ([0, 0] where the part
    /// has none).
    pub colour_uvs: Vec<[f32; 2]>,
    /// Each vertex's colour (linear RGBA as unorm8, what the GPU reads): a skin's `COLOR_0`, a
    /// fur primitive's `COLOR_1`, multiplied into its part's base colour. `None`: white.
    pub vertex_colours: Option<Vec<[u8; 4]>>,
    /// What to draw, in draw order: the skin parts, then the fur parts.
    pub parts: Vec<ViewPart>,
    /// The materials the parts use.
    pub materials: Vec<MaterialLook>,
    /// The fur takes the shader's `base_colour` (`--fur-colour`, and every version-1 file),
    /// not its material's base colour.
    pub fur_colour_override: bool,
    /// Where the scene shows the data (`BakedFile::instances`): each part is drawn at its
    /// range of these, the ones that keep the handedness first. One identity for a mesh
    /// shown once.
    pub instances: Vec<Mat4>,
}

/// One draw: a range of an index list and the material it binds.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewPart {
    pub kind: PartKind,
    /// Index into [`ViewMesh::materials`].
    pub material: usize,
    /// Skin: one range, into `skin_indices`. Fur: the part's range in each level of detail's
    /// index list, parallel to [`ViewMesh::lods`].
    pub ranges: Vec<Range<usize>>,
    /// Its range of [`ViewMesh::instances`]: where it is drawn.
    pub instances: Range<u32>,
}

/// One level of detail: its own index list into the same vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct Lod {
    pub level: u32,
    pub shells: u32,
    /// Replaces the shader's `density` at this level (relative to level 0's, see
    /// [`Lod::density_factor`]).
    pub density: f32,
    pub indices: Vec<u32>,
}

impl ViewMesh {
    /// Checks the invariants the renderer relies on, so a malformed file is an error, not a
    /// GPU validation panic.
    pub fn validate(&self) -> Result<()> {
        let n = self.positions.len();
        let bad = |m: String| Err(ViewerError::BadMesh(m));
        if n == 0 {
            return bad("no vertices".into());
        }
        let (joints_0, weights_0) = (Attribute::Joints0.name(), Attribute::Weights0.name());
        for (attribute, len) in [
            (Attribute::Normal, self.normals.len()),
            (Attribute::Texcoord0, self.uvs.len()),
            (Attribute::Texcoord1, self.kinds.len()),
            (Attribute::Fur, self.layers.len()),
            (Attribute::Fur, self.directions.len()),
            (Attribute::Joints0, self.joints.as_ref().map_or(n, Vec::len)),
            (
                Attribute::Weights0,
                self.weights.as_ref().map_or(n, Vec::len),
            ),
            (
                Attribute::FurFactors,
                self.density_scale.as_ref().map_or(n, Vec::len),
            ),
            (
                Attribute::FurFactors,
                self.length_scale.as_ref().map_or(n, Vec::len),
            ),
            (
                Attribute::SkinColour,
                self.vertex_colours.as_ref().map_or(n, Vec::len),
            ),
        ] {
            if len != n {
                return bad(format!(
                    "{} has {len} entries, {} has {n}",
                    attribute.name(),
                    Attribute::Position.name()
                ));
            }
        }
        if self.joints.is_some() != self.weights.is_some() {
            return bad(format!("{joints_0} and {weights_0} come together"));
        }
        if let Some(joints) = &self.joints {
            let count = self.skeleton.as_ref().map_or(0, |s| s.joint_count());
            if count == 0 {
                return bad(format!("{joints_0} without a skin on the mesh's node"));
            }
            if let Some(j) = joints.iter().flatten().find(|&&j| j as usize >= count) {
                return bad(format!("{joints_0} names joint {j}; the skin has {count}"));
            }
        }
        if self.lods.first().map(|l| l.level) != Some(0) {
            return bad("level of detail 0 is missing".into());
        }
        for l in &self.lods {
            if l.indices.is_empty() || !l.indices.len().is_multiple_of(3) {
                return bad(format!(
                    "level of detail {} has {} indices",
                    l.level,
                    l.indices.len()
                ));
            }
            if let Some(&i) = l.indices.iter().find(|&&i| i as usize >= n) {
                return bad(format!(
                    "level of detail {}: index {i} out of range for {n} vertices",
                    l.level
                ));
            }
            if !(l.density.is_finite() && l.density > 0.0) {
                return bad(format!(
                    "level of detail {}: density {}",
                    l.level, l.density
                ));
            }
        }
        if let Some(f) = &self.extras.fins {
            if f.first_vertex as usize + 4 * f.edges as usize > n
                || f.first_index as usize > self.fur_indices().len()
            {
                return bad(format!("extras.furbake.fins {f:?} exceeds the buffers"));
            }
        }
        if !self.skin_indices.len().is_multiple_of(3) || !self.fur_indices().len().is_multiple_of(3)
        {
            return bad("index count is not a multiple of 3".into());
        }
        if self.fur_indices().is_empty() {
            return bad("the fur primitive has no triangles".into());
        }
        if let Some(&i) = self
            .skin_indices
            .iter()
            .chain(self.fur_indices())
            .find(|&&i| i as usize >= n)
        {
            return bad(format!("index {i} out of range for {n} vertices"));
        }
        self.validate_parts()?;
        let s = self.noise.size as usize;
        if s == 0 || self.noise.rgba.len() != s * s * 4 {
            return bad(format!(
                "noise texture is {} bytes, expected {s}x{s} RGBA",
                self.noise.rgba.len()
            ));
        }
        if !(self.extras.length.is_finite() && self.extras.length >= 0.0) {
            return bad(format!(
                "fur length {} is not a finite length",
                self.extras.length
            ));
        }
        if NoiseKind::from_name(&self.extras.noise_kind).is_none() {
            return bad(format!(
                "unknown noise_kind `{}` (expected classic or strands)",
                self.extras.noise_kind
            ));
        }
        Ok(())
    }

    /// The parts' ranges lie in their lists, name a material, and cover whole triangles; every
    /// texture's pixels are there.
    fn validate_parts(&self) -> Result<()> {
        let bad = |m: String| Err(ViewerError::BadMesh(m));
        if self.colour_uvs.len() != self.positions.len() {
            return bad(format!(
                "{} colour UVs for {} vertices",
                self.colour_uvs.len(),
                self.positions.len()
            ));
        }
        if !self.parts.iter().any(|p| p.kind == PartKind::Fur) {
            return bad("no fur part to draw".into());
        }
        if let Some(i) = self.instances.iter().position(|m| !m.is_finite()) {
            return bad(format!("instance {i} has a non-finite transform"));
        }
        for (i, part) in self.parts.iter().enumerate() {
            if part.material >= self.materials.len() {
                return bad(format!(
                    "part {i} names material {}; there are {}",
                    part.material,
                    self.materials.len()
                ));
            }
            let lists: Vec<&[u32]> = match part.kind {
                PartKind::Skin => vec![&self.skin_indices],
                PartKind::Fur => self.lods.iter().map(|l| l.indices.as_slice()).collect(),
            };
            if part.ranges.len() != lists.len() {
                return bad(format!(
                    "part {i} ({:?}) has {} index ranges, expected {}",
                    part.kind,
                    part.ranges.len(),
                    lists.len()
                ));
            }
            let r = &part.instances;
            if r.is_empty() || r.end as usize > self.instances.len() {
                return bad(format!(
                    "part {i} ({:?}): instances {r:?} of {}",
                    part.kind,
                    self.instances.len()
                ));
            }
            for (r, list) in part.ranges.iter().zip(lists) {
                if r.start > r.end || r.end > list.len() || r.start % 3 != 0 || r.len() % 3 != 0 {
                    return bad(format!(
                        "part {i} ({:?}): index range {r:?} of a list of {}",
                        part.kind,
                        list.len()
                    ));
                }
            }
        }
        for m in &self.materials {
            if let Some(t) = &m.base_colour_texture {
                if t.width == 0
                    || t.height == 0
                    || t.rgba8.len() != t.width as usize * t.height as usize * 4
                {
                    return bad(format!(
                        "material `{}`: its texture is {} bytes for {}x{} RGBA",
                        m.name,
                        t.rgba8.len(),
                        t.width,
                        t.height
                    ));
                }
            }
        }
        Ok(())
    }

    /// Keeps the first `n` vertices of every per-vertex array and frees the rest (the owned
    /// upload frees a mesh's tail as it reaches the GPU).
    pub(crate) fn truncate_vertices(&mut self, n: usize) {
        fn cut<T>(v: &mut Vec<T>, n: usize) {
            v.truncate(n);
            v.shrink_to_fit();
        }
        cut(&mut self.positions, n);
        cut(&mut self.normals, n);
        cut(&mut self.uvs, n);
        cut(&mut self.layers, n);
        cut(&mut self.directions, n);
        cut(&mut self.kinds, n);
        cut(&mut self.colour_uvs, n);
        for v in [&mut self.density_scale, &mut self.length_scale]
            .into_iter()
            .flatten()
        {
            cut(v, n);
        }
        if let Some(v) = &mut self.vertex_colours {
            cut(v, n);
        }
        self.truncate_skinning(n);
    }

    /// [`ViewMesh::truncate_vertices`] of the joints and weights alone (uploaded on their own).
    pub(crate) fn truncate_skinning(&mut self, n: usize) {
        fn cut<T>(v: &mut Vec<T>, n: usize) {
            v.truncate(n);
            v.shrink_to_fit();
        }
        if let Some(v) = &mut self.joints {
            cut(v, n);
        }
        if let Some(v) = &mut self.weights {
            cut(v, n);
        }
    }

    /// Level 0's fur indices (the fur primitive's own accessor).
    pub fn fur_indices(&self) -> &[u32] {
        self.lods.first().map_or(&[], |l| &l.indices)
    }

    /// How many fur parts the mesh has: the fur draw calls of a frame.
    pub fn fur_part_count(&self) -> usize {
        self.parts
            .iter()
            .filter(|p| p.kind == PartKind::Fur)
            .count()
    }

    pub fn noise_kind(&self) -> NoiseKind {
        NoiseKind::from_name(&self.extras.noise_kind).unwrap_or(NoiseKind::Classic)
    }

    /// Half the diagonal of [`ViewMesh::bounds`]: the bounding radius motion is scaled by.
    pub fn bounding_radius(&self) -> f32 {
        let (lo, hi) = self.bounds();
        (hi - lo).length() * 0.5
    }

    /// World bounds of the scene in its rest pose (a skinned mesh in its authored node pose,
    /// as the renderer draws it before any animation): [`ViewMesh::posed_bounds`].
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let rest = self.skeleton.as_ref().map(|s| s.skin_matrices(None, 0.0));
        self.posed_bounds(rest.as_deref())
    }

    /// World bounds of what is drawn: every part's vertices at every one of its instances,
    /// skinned by `skin` (one matrix per joint, bind space to world) when given and the mesh
    /// is skinned. A part's instances take its bounds' corners (a box that holds it).
    pub fn posed_bounds(&self, skin: Option<&[Mat4]>) -> (Vec3, Vec3) {
        let empty = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        let posed = |i: usize| -> Vec3 {
            let p = Vec3::from(self.positions[i]);
            match (skin, &self.joints, &self.weights) {
                (Some(skin), Some(j), Some(w)) => {
                    let (j, w) = (j[i], w[i]);
                    let mut m = Mat4::ZERO;
                    for k in 0..4 {
                        if let Some(s) = skin.get(j[k] as usize) {
                            m += *s * w[k];
                        }
                    }
                    if m == Mat4::ZERO {
                        p
                    } else {
                        m.transform_point3(p)
                    }
                }
                _ => p,
            }
        };
        let mut world = empty;
        for part in &self.parts {
            let list: &[u32] = match part.kind {
                PartKind::Skin => &self.skin_indices,
                PartKind::Fur => self.fur_indices(),
            };
            let Some(range) = part.ranges.first() else {
                continue;
            };
            let (lo, hi) = list
                .get(range.clone())
                .unwrap_or_default()
                .iter()
                .filter(|&&i| (i as usize) < self.positions.len())
                .fold(empty, |(lo, hi), &i| {
                    let p = posed(i as usize);
                    (lo.min(p), hi.max(p))
                });
            if lo.x > hi.x {
                continue;
            }
            let instances = self
                .instances
                .get(part.instances.start as usize..part.instances.end as usize)
                .unwrap_or_default();
            for m in instances {
                for c in 0..8 {
                    let corner = Vec3::new(
                        if c & 1 == 0 { lo.x } else { hi.x },
                        if c & 2 == 0 { lo.y } else { hi.y },
                        if c & 4 == 0 { lo.z } else { hi.z },
                    );
                    let q = m.transform_point3(corner);
                    world = (world.0.min(q), world.1.max(q));
                }
            }
        }
        if world.0.x > world.1.x {
            // Nothing drawn reads a vertex: the positions' own bounds.
            return self.positions.iter().fold(empty, |(lo, hi), p| {
                (lo.min(Vec3::from(*p)), hi.max(Vec3::from(*p)))
            });
        }
        world
    }
}

/// Reads a baked file through the core's reader (`furbake_core::inspect::read_baked`, which
/// also reads the rig): the file is parsed once.
pub fn load_view_mesh(path: &Path) -> Result<ViewMesh> {
    let file_err = |message: String| ViewerError::File {
        path: path.to_path_buf(),
        message,
    };
    let baked = furbake_core::inspect::read_baked(path).map_err(|e| file_err(e.to_string()))?;
    for (label, status) in &baked.images {
        if let Err(why) = status {
            eprintln!(
                "warning: {}: {label}: {why} (a part using it is drawn without it)",
                path.display()
            );
        }
    }
    for note in &baked.notes {
        eprintln!("note: {}: {note}", path.display());
    }
    from_baked(baked).map_err(|e| file_err(e.to_string()))
}

/// The core's reader output (field for field) as the renderer's input, with the rig made a
/// [`Skeleton`] (an error when its hierarchy is malformed). Levels of detail: level 0 is the
/// fur primitive; `extras.lods`' other levels pair, in order, with `lod_indices`.
pub fn from_baked(mut b: furbake_core::inspect::BakedFile) -> Result<ViewMesh> {
    // Index lists are moved, not copied: they are the largest arrays after the vertices.
    let lod_indices = std::mem::take(&mut b.lod_indices);
    let x = &b.extras;
    // Each level with where its list comes from: None the fur primitive, Some(j) lod_indices[j].
    let mut lods = vec![(
        None,
        Lod {
            level: 0,
            shells: x.shells,
            density: x
                .lods
                .iter()
                .find(|l| l.level == 0)
                .map_or(x.shader_defaults.density, |l| l.density),
            indices: b.fur_indices,
        },
    )];
    for (j, (l, indices)) in x
        .lods
        .iter()
        .filter(|l| l.level > 0)
        .zip(lod_indices)
        .enumerate()
    {
        lods.push((
            Some(j),
            Lod {
                level: l.level,
                shells: l.shells,
                density: l.density,
                indices,
            },
        ));
    }
    lods.sort_by_key(|(_, l)| l.level);
    let parts = b
        .parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let ranges = match p.kind {
                PartKind::Skin => vec![p.indices.clone()],
                PartKind::Fur => lods
                    .iter()
                    .map(|(source, l)| match source {
                        None => Ok(p.indices.clone()),
                        Some(j) => p.lod_ranges.get(*j).cloned().ok_or_else(|| {
                            ViewerError::BadMesh(format!(
                                "fur part {i} has no range in level of detail {}",
                                l.level
                            ))
                        }),
                    })
                    .collect::<Result<_>>()?,
            };
            let instances = u32::try_from(p.instances.start)
                .and_then(|s| Ok(s..u32::try_from(p.instances.end)?))
                .map_err(|_| ViewerError::BadMesh(format!("part {i}: too many instances")))?;
            Ok(ViewPart {
                kind: p.kind,
                material: p.material,
                ranges,
                instances,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let lods = lods.into_iter().map(|(_, l)| l).collect();
    let skeleton = b.rig.map(Skeleton::new).transpose()?;
    Ok(ViewMesh {
        positions: b.positions,
        normals: b.normals,
        uvs: b.uvs,
        layers: b.layers,
        directions: b.directions,
        kinds: b.texcoord1.iter().map(|t| t[1]).collect(),
        density_scale: b.masks.as_ref().map(|m| m.iter().map(|v| v[1]).collect()),
        length_scale: b.masks.as_ref().map(|m| m.iter().map(|v| v[0]).collect()),
        joints: b.joints,
        weights: b.weights,
        skin_indices: b.skin_indices,
        extras: b.extras,
        noise: b.noise,
        skeleton,
        lods,
        colour_uvs: b.colour_uvs,
        vertex_colours: b.vertex_colours.map(|c| {
            c.iter()
                .map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
                .collect()
        }),
        parts,
        materials: b.materials,
        fur_colour_override: b.fur_colour_override,
        instances: b.instances.iter().map(Mat4::from_cols_array_2d).collect(),
    })
}

impl Lod {
    /// The factor on the shader's `density` at this level: `density / level 0's density`,
    /// so a `--set density=...` override keeps the file's per-level ratio.
    pub fn density_factor(&self, level0: &Lod) -> f32 {
        furbake_technique::lod::density_factor(self.density, level0.density)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::small_sphere;

    /// What the renderer relies on in a baked file as the viewer reads it: `shells + 1` copies
    /// of the base vertices, the skin's indices into shell 0, the fur's into the shells above,
    /// inner shells first.
    #[test]
    fn a_baked_sphere_has_the_layout_the_renderer_relies_on() {
        let m = small_sphere(NoiseKind::Classic, 4);
        m.validate().unwrap();
        let v = m.extras.base_vertex_count as usize;
        assert_eq!(m.positions.len(), 5 * v);
        assert!(m.skin_indices.iter().all(|&i| (i as usize) < v));
        assert!(m.fur_indices().iter().all(|&i| (i as usize) >= v));
        let first = m.fur_indices()[0] as usize / v;
        let last = *m.fur_indices().last().unwrap() as usize / v;
        assert!(first == 1 && last == 4, "shells {first} to {last}");
    }

    #[test]
    fn malformed_meshes_are_errors() {
        let good = small_sphere(NoiseKind::Classic, 2);
        let mut m = good.clone();
        m.lods[0].indices.push(u32::MAX);
        m.lods[0].indices.extend([0, 0]);
        assert!(m
            .validate()
            .unwrap_err()
            .to_string()
            .contains("out of range"));
        let mut m = good;
        m.layers.pop();
        assert!(m
            .validate()
            .unwrap_err()
            .to_string()
            .contains(Attribute::Fur.name()));
    }
}
