//! Filling one fur primitive's data in parallel: every shell `k` of every attribute is an
//! independent, disjoint slice, written exactly once; fins follow the shells in every
//! attribute; the index lists (the fur's, each level of detail's) repeat the base triangle
//! order per shell.
//!
//! The fill is a [`Fill`] plan kept by the asset and run once, as [`segments`] the writer fills
//! piece by piece into the output file (segments.rs), so the position bounds the
//! glTF JSON needs are computed before it, without filling ([`position_bounds`]).

use super::fins::{fin_indices_of, FinEdge};
use super::layout::{Attribute, Component, Layout, FIN_INDICES};
use super::masks::Masks;
use crate::prepare::PreparedMesh;
use crate::segments::{Segment, BATCH_BYTES};
use glam::Vec3;
use rayon::prelude::*;

/// What one shell's vertices share: the layer and the stock-viewer root shadow and fade.
#[derive(Debug, Clone, Copy)]
pub struct ShellConstants {
    pub layer: f32,
    /// The root shadow's tint (multiplies the fur colour) in RGB, the fade in A.
    pub shade: [f32; 4],
}

/// Everything the fill needs, owned so that the asset can keep it until the buffer is written.
#[derive(Debug, Clone)]
pub struct Fill {
    pub base: PreparedMesh,
    pub length: f32,
    /// Shells 1..=N.
    pub shells: Vec<ShellConstants>,
    pub fins: Vec<FinEdge>,
    /// The base triangles every fur shell repeats (all, or the furry ones with masks).
    pub fur_base: Vec<u32>,
    pub masks: Option<Masks>,
    /// Stock-viewer shades of a fin's root and tip vertices.
    pub fin_shades: [[f32; 4]; 2],
    /// The fur colour per base vertex (linear RGB): the skin material's, or `--fur-colour`.
    pub colours: Vec<[f32; 3]>,
    /// Per base vertex, what the surface's alpha leaves of the stock-viewer fade (MASK: 0 or
    /// 1, BLEND: the alpha); `None`: all 1.
    pub fades: Option<Vec<f32>>,
    /// The fur primitive's and each level's shells (1-based), innermost first.
    pub index_lists: Vec<Vec<usize>>,
}

impl Fill {
    /// Position of base vertex `i` at `layer` (shells and fins alike: one formula).
    fn position(&self, i: usize, layer: f32) -> Vec3 {
        let offset = self.length * layer;
        self.base.mesh.positions[i]
            + self.base.directions[i] * (offset * length_factor(self.masks.as_ref(), i))
    }
}

/// The exact bounds of every POSITION the fill writes, without filling. Each coordinate of
/// [`Fill::position`] is monotonic in the layer (every step, `k / n`, `length * layer`,
/// `* factor`, `d *`, `p +`, is a correctly rounded, hence monotonic, operation of a monotonic
/// input), and the layers run from 0 to exactly 1, so each vertex's extremes are on shell 0 and
/// shell N. Fins are corners of those same positions (layer 0 or 1); they are included anyway.
pub fn position_bounds(f: &Fill) -> (Vec3, Vec3) {
    let last = f.shells.last().map_or(0.0, |s| s.layer);
    let first = f.shells.first().map_or(0.0, |s| s.layer);
    // Minimum and maximum do not depend on the order: the vertices in parallel.
    let (mut lo, mut hi) = (0..f.base.mesh.positions.len())
        .into_par_iter()
        .fold(
            || (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), i| {
                let (a, b) = (f.position(i, first), f.position(i, last));
                (lo.min(a).min(b), hi.max(a).max(b))
            },
        )
        .reduce(
            || (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(l0, h0), (l1, h1)| (l0.min(l1), h0.max(h1)),
        );
    let mut add = |q: Vec3| {
        lo = lo.min(q);
        hi = hi.max(q);
    };
    for fin in &f.fins {
        for i in [fin.a, fin.b] {
            add(f.position(i as usize, 0.0));
            add(f.position(i as usize, 1.0));
        }
    }
    if f.base.mesh.positions.is_empty() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    (lo, hi)
}

/// The fur primitive's data as segments at `at` (the data's offset in the file): every shell
/// of every attribute, then its fins, then each index list shell by shell and its fins, each
/// cut into pieces of at most about [`BATCH_BYTES`] so the writer's buffers stay small. Every
/// piece writes all of its bytes; the padding between ranges is left to the writer (zero).
pub fn segments<'a>(layout: &'a Layout, f: &'a Fill, at: usize) -> Vec<Segment<'a>> {
    let mut out = Vec::new();
    let v = layout.base_vertices;
    let shell_vertices = v * layout.shells;
    // Pieces of `count` elements of `size` bytes from `offset`: (first element, count, offset).
    let pieces = |offset: usize, count: usize, size: usize| {
        let step = (BATCH_BYTES / size.max(1)).max(1);
        (0..count)
            .step_by(step)
            .map(move |first| (first, step.min(count - first), offset + first * size))
    };
    for &(attribute, range) in &layout.attributes {
        let e = attribute.element_size();
        for j in 0..layout.shells {
            for (first, n, offset) in pieces(range.offset + j * v * e, v, e) {
                out.push(Segment::filled(at + offset, n * e, move |chunk| {
                    fill_attribute(attribute, j, first, chunk, f)
                }));
            }
        }
        for (first, n, offset) in pieces(range.offset + shell_vertices * e, f.fins.len(), 4 * e) {
            out.push(Segment::filled(at + offset, n * 4 * e, move |chunk| {
                fill_fins(attribute, first, chunk, f)
            }));
        }
    }
    let mut lists = vec![layout.fur_indices];
    lists.extend(layout.lod_indices.iter().map(|(_, _, r)| *r));
    let size = layout.index_component.size();
    let u16_indices = layout.index_component == Component::U16;
    let base = f.fur_base.as_slice();
    for (range, shells) in lists.into_iter().zip(&f.index_lists) {
        for (s, &k) in shells.iter().enumerate() {
            let offset = ((k - 1) * v) as u32;
            let from = range.offset + s * base.len() * size;
            for (first, n, o) in pieces(from, base.len(), size) {
                let part = &base[first..first + n];
                out.push(Segment::filled(at + o, n * size, move |chunk| {
                    let values = part.iter().map(|&i| i + offset);
                    write_indices(chunk, u16_indices, values);
                }));
            }
        }
        let fins_from = range.offset + shells.len() * base.len() * size;
        for (first, n, o) in pieces(fins_from, f.fins.len(), FIN_INDICES * size) {
            out.push(Segment::filled(
                at + o,
                n * FIN_INDICES * size,
                move |chunk| {
                    let values = (first..first + n)
                        .flat_map(|fin| fin_indices_of(fin as u32, shell_vertices as u32));
                    write_indices(chunk, u16_indices, values);
                },
            ));
        }
    }
    out
}

/// Indices as u16 or u32 into `out`, which they fill.
fn write_indices(out: &mut [u8], u16_indices: bool, values: impl Iterator<Item = u32>) {
    if u16_indices {
        let out: &mut [u16] = bytemuck::cast_slice_mut(out);
        for (o, i) in out.iter_mut().zip(values) {
            *o = i as u16;
        }
    } else {
        let out: &mut [u32] = bytemuck::cast_slice_mut(out);
        for (o, i) in out.iter_mut().zip(values) {
            *o = i;
        }
    }
}

/// Fill vertices `first..` of shell `j + 1` of one attribute (as many as `chunk` holds).
fn fill_attribute(attribute: Attribute, j: usize, first: usize, chunk: &mut [u8], f: &Fill) {
    let mesh = &f.base.mesh;
    let shell = f.shells[j];
    let n = chunk.len() / attribute.element_size();
    let part = first..first + n;
    match attribute {
        Attribute::Position => {
            let out: &mut [[f32; 3]] = bytemuck::cast_slice_mut(chunk);
            for (i, o) in part.zip(out.iter_mut()) {
                *o = f.position(i, shell.layer).to_array();
            }
        }
        Attribute::Normal => copy(
            chunk,
            &mesh.normals.as_deref().expect("prepared mesh has normals")[part],
        ),
        Attribute::Texcoord0 => copy(chunk, &fur_uvs(mesh)[part]),
        Attribute::ColourUv => copy(
            chunk,
            &mesh.colour_uvs().expect("TEXCOORD_3 needs UVs")[part],
        ),
        Attribute::SkinColour => {
            let out: &mut [[u16; 4]] = bytemuck::cast_slice_mut(chunk);
            for (o, c) in out.iter_mut().zip(&skin_colours(mesh)[part]) {
                *o = c.map(unorm16);
            }
        }
        Attribute::Fur => copy(chunk, &f.base.directions[part]),
        Attribute::Joints0 => copy(
            chunk,
            &mesh.joints.as_deref().expect("skinned mesh has joints")[part],
        ),
        Attribute::Weights0 => copy(
            chunk,
            &mesh.weights.as_deref().expect("skinned mesh has weights")[part],
        ),
        Attribute::Texcoord1 => {
            bytemuck::cast_slice_mut::<u8, [f32; 2]>(chunk).fill([shell.layer, 0.0])
        }
        Attribute::Color0 => {
            let out: &mut [[u16; 4]] = bytemuck::cast_slice_mut(chunk);
            for ((o, c), i) in out.iter_mut().zip(&f.colours[part.clone()]).zip(part) {
                *o = stock_colour(*c, shell.shade, fade(f, i));
            }
        }
        Attribute::FurFactors => {
            let out: &mut [[f32; 2]] = bytemuck::cast_slice_mut(chunk);
            for (i, o) in part.zip(out.iter_mut()) {
                *o = factors(f.masks.as_ref(), i);
            }
        }
    }
}

/// The stock-viewer fade's factor at base vertex `i`.
fn fade(f: &Fill, i: usize) -> f32 {
    f.fades.as_ref().map_or(1.0, |a| a[i])
}

/// COLOR_0 of a vertex of fur colour `colour` (linear) under a shell's shade, its fade
/// scaled by `fade`.
fn stock_colour(colour: [f32; 3], shade: [f32; 4], fade: f32) -> [u16; 4] {
    [
        unorm16(colour[0] * shade[0]),
        unorm16(colour[1] * shade[1]),
        unorm16(colour[2] * shade[2]),
        unorm16(shade[3] * fade),
    ]
}

/// A colour channel as `UNSIGNED_SHORT` normalized.
fn unorm16(v: f32) -> u16 {
    (v.clamp(0.0, 1.0) * 65535.0).round() as u16
}

/// `COLOR_1`: the skin's `COLOR_0`, as loaded (linear RGBA).
fn skin_colours(mesh: &crate::mesh::Mesh) -> &[[f32; 4]] {
    mesh.colors
        .as_deref()
        .expect("COLOR_1 needs the skin's COLOR_0")
}

/// `TEXCOORD_2`: (length factor, density factor), `(1, 1)` without masks.
fn factors(masks: Option<&Masks>, i: usize) -> [f32; 2] {
    masks.map_or([1.0, 1.0], |m| [m.length[i], m.density[i]])
}

/// The noise coordinates: the fur's own UVs, or (format version 1) the mesh's.
fn fur_uvs(mesh: &crate::mesh::Mesh) -> &[glam::Vec2] {
    mesh.fur_uvs
        .as_deref()
        .or(mesh.uvs.as_deref())
        .expect("prepared mesh has fur UVs or UVs")
}

fn length_factor(masks: Option<&Masks>, i: usize) -> f32 {
    masks.map_or(1.0, |m| m.length[i])
}

/// Fin vertices of one attribute for fins `first..` (as many as `chunk` holds): per fin root a,
/// root b, tip b, tip a (FORMAT.md).
fn fill_fins(attribute: Attribute, first: usize, chunk: &mut [u8], f: &Fill) {
    const CORNERS: [(bool, f32); 4] = [(false, 0.0), (true, 0.0), (true, 1.0), (false, 1.0)];
    let mesh = &f.base.mesh;
    let element = attribute.element_size();
    for (fin, out) in f.fins[first..]
        .iter()
        .zip(chunk.chunks_exact_mut(element * 4))
    {
        for ((is_b, layer), o) in CORNERS.iter().zip(out.chunks_exact_mut(element)) {
            let i = if *is_b { fin.b } else { fin.a } as usize;
            let d = f.base.directions[i];
            match attribute {
                Attribute::FurFactors => {
                    o.copy_from_slice(bytemuck::bytes_of(&factors(f.masks.as_ref(), i)))
                }
                Attribute::Position => {
                    o.copy_from_slice(bytemuck::bytes_of(&f.position(i, *layer).to_array()))
                }
                Attribute::Normal => o.copy_from_slice(bytemuck::bytes_of(&fin.normal.to_array())),
                Attribute::Texcoord0 => o.copy_from_slice(bytemuck::bytes_of(&fur_uvs(mesh)[i])),
                Attribute::ColourUv => {
                    o.copy_from_slice(bytemuck::bytes_of(&mesh.colour_uvs().expect("UVs")[i]))
                }
                Attribute::SkinColour => {
                    o.copy_from_slice(bytemuck::bytes_of(&skin_colours(mesh)[i].map(unorm16)))
                }
                Attribute::Texcoord1 => o.copy_from_slice(bytemuck::bytes_of(&[*layer, 1.0f32])),
                Attribute::Fur => o.copy_from_slice(bytemuck::bytes_of(&d)),
                Attribute::Color0 => o.copy_from_slice(bytemuck::bytes_of(&stock_colour(
                    f.colours[i],
                    f.fin_shades[(*layer > 0.5) as usize],
                    fade(f, i),
                ))),
                Attribute::Joints0 => o.copy_from_slice(bytemuck::bytes_of(
                    &mesh.joints.as_ref().expect("joints")[i],
                )),
                Attribute::Weights0 => o.copy_from_slice(bytemuck::bytes_of(
                    &mesh.weights.as_ref().expect("weights")[i],
                )),
            }
        }
    }
}

fn copy<T: bytemuck::Pod>(chunk: &mut [u8], values: &[T]) {
    chunk.copy_from_slice(bytemuck::cast_slice(values));
}
