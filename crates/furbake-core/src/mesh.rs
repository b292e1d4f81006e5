//! The in-memory triangle mesh every loader produces and every later stage consumes.

use glam::{Vec2, Vec3};

/// An indexed triangle list in mesh space (node transforms already applied by the loader).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    /// Shading normals as authored; `None` when the input has none.
    pub normals: Option<Vec<Vec3>>,
    pub uvs: Option<Vec<Vec2>>,
    /// The input's `TANGENT` (xyz unit, w the bitangent's sign) for `uvs`, read for a comb's
    /// tangent-space flow map; `None` when it has none, or when `uvs` were generated.
    pub tangents: Option<Vec<glam::Vec4>>,
    /// The fur's own UVs (noise coordinates, prepare/fur_uv.rs); `None`: the fur uses `uvs`.
    pub fur_uvs: Option<Vec<Vec2>>,
    /// Skinning data, carried to every shell vertex when present.
    pub joints: Option<Vec<[u16; 4]>>,
    pub weights: Option<Vec<[f32; 4]>>,
    /// The input's COLOR_0 (linear RGBA), a possible source of fur masks.
    pub colors: Option<Vec<[f32; 4]>>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
    /// The input's skin, nodes and animations, when `joints`/`weights` index a skin.
    pub rig: Option<crate::rig::Rig>,
    /// The skin material's base colour texture: the fur's colour is sampled from it.
    pub base_colour_texture: Option<Texture>,
    /// The skin material's `baseColorFactor` (linear RGBA); `None`: the mesh has no material.
    pub base_colour_factor: Option<[f32; 4]>,
    /// The skin's morph targets (displacements per vertex), which the fur follows.
    pub morph_targets: Vec<MorphTarget>,
    /// Where the base colour texture is sampled: its `texCoord` set with its
    /// `KHR_texture_transform` applied; `None`: at `uvs`.
    pub colour_uvs: Option<Vec<Vec2>>,
    /// The skin material's alpha mode, which governs where and how densely fur grows.
    pub alpha_mode: AlphaMode,
}

/// A material's `alphaMode` (glTF 2.0, 3.9.4).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum AlphaMode {
    #[default]
    Opaque,
    /// `MASK` with its `alphaCutoff` (default 0.5): no fur where the surface alpha is under it.
    Mask(f32),
    /// `BLEND`: the fur's density follows the surface alpha.
    Blend,
}

/// One morph target of a primitive: per-vertex displacements.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MorphTarget {
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
}

/// An encoded image (PNG, JPEG, WebP or KTX2, `crate::colour_image`) carried from the input
/// unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub bytes: Vec<u8>,
    /// `image/png`, `image/jpeg`, `image/webp` or `image/ktx2`.
    pub mime_type: String,
    pub width: u32,
    pub height: u32,
}

impl Mesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
    /// Axis-aligned bounds of the positions; `(ZERO, ZERO)` for an empty mesh.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut it = self.positions.iter();
        let Some(&first) = it.next() else {
            return (Vec3::ZERO, Vec3::ZERO);
        };
        it.fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)))
    }
    /// Where the base colour texture is sampled, per vertex (`colour_uvs`, else `uvs`).
    pub fn colour_uvs(&self) -> Option<&[Vec2]> {
        self.colour_uvs.as_deref().or(self.uvs.as_deref())
    }
    pub fn diagonal(&self) -> f32 {
        let (lo, hi) = self.bounds();
        (hi - lo).length()
    }
}
