//! Filling the merged buffer, shell by shell, in parallel: every shell `k` of every attribute is
//! an independent, disjoint slice, written exactly once.

use glam::Vec3;
use rayon::prelude::*;

use super::layout::{Attribute, Component, Layout};
use crate::prepare::PreparedMesh;

/// What one shell's vertices share: the layer and the stock-viewer colour.
#[derive(Debug, Clone, Copy)]
pub struct ShellConstants {
    pub layer: f32,
    pub color: [u16; 4],
}

pub struct Fill<'a> {
    pub base: &'a PreparedMesh,
    pub length: f32,
    pub shells: &'a [ShellConstants],
}

/// Split `bytes` into the given ascending, non-overlapping ranges.
fn carve<'b>(mut bytes: &'b mut [u8], ranges: &[(usize, usize)]) -> Vec<&'b mut [u8]> {
    let mut consumed = 0;
    let mut out = Vec::with_capacity(ranges.len());
    for &(offset, len) in ranges {
        let (_, rest) = bytes.split_at_mut(offset - consumed);
        let (piece, rest) = rest.split_at_mut(len);
        out.push(piece);
        bytes = rest;
        consumed = offset + len;
    }
    out
}

/// Write every attribute and both index lists. Returns the exact POSITION bounds.
pub fn fill(layout: &Layout, bytes: &mut [u8], f: &Fill<'_>) -> (Vec3, Vec3) {
    let mut ranges: Vec<(usize, usize)> = layout
        .attributes
        .iter()
        .map(|(_, r)| (r.offset, r.len))
        .collect();
    ranges.push((layout.skin_indices.offset, layout.skin_indices.len));
    ranges.push((layout.fur_indices.offset, layout.fur_indices.len));
    let mut pieces = carve(bytes, &ranges);
    let fur = pieces.pop().expect("fur index range");
    let skin = pieces.pop().expect("skin index range");

    let v = layout.base_vertices;
    let mut bounds = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for ((attribute, _), piece) in layout.attributes.iter().zip(pieces) {
        let shell_bytes = attribute.element_size() * v;
        let result = piece
            .par_chunks_mut(shell_bytes)
            .enumerate()
            .map(|(k, chunk)| fill_attribute(*attribute, k, chunk, f))
            .reduce(
                || None,
                |a, b| match (a, b) {
                    (Some((lo1, hi1)), Some((lo2, hi2))) => Some((lo1.min(lo2), hi1.max(hi2))),
                    (a, b) => a.or(b),
                },
            );
        if let Some(b) = result {
            bounds = b;
        }
    }

    let base = &f.base.mesh.indices;
    match layout.index_component {
        Component::U16 => {
            write_indices::<u16>(bytemuck::cast_slice_mut(skin), base, 0, |i| i as u16);
            let per_shell = base.len() * 2;
            fur.par_chunks_mut(per_shell)
                .enumerate()
                .for_each(|(k, chunk)| {
                    write_indices::<u16>(bytemuck::cast_slice_mut(chunk), base, (k + 1) * v, |i| {
                        i as u16
                    })
                });
        }
        _ => {
            write_indices::<u32>(bytemuck::cast_slice_mut(skin), base, 0, |i| i);
            let per_shell = base.len() * 4;
            fur.par_chunks_mut(per_shell)
                .enumerate()
                .for_each(|(k, chunk)| {
                    write_indices::<u32>(bytemuck::cast_slice_mut(chunk), base, (k + 1) * v, |i| i)
                });
        }
    }
    bounds
}

fn write_indices<T>(out: &mut [T], base: &[u32], offset: usize, convert: impl Fn(u32) -> T) {
    let offset = offset as u32;
    for (o, &i) in out.iter_mut().zip(base) {
        *o = convert(i + offset);
    }
}

/// Fill shell `k` of one attribute. Returns the bounds for POSITION, `None` otherwise.
fn fill_attribute(
    attribute: Attribute,
    k: usize,
    chunk: &mut [u8],
    f: &Fill<'_>,
) -> Option<(Vec3, Vec3)> {
    let mesh = &f.base.mesh;
    let shell = f.shells[k];
    match attribute {
        Attribute::Position => {
            let out: &mut [[f32; 3]] = bytemuck::cast_slice_mut(chunk);
            let offset = f.length * shell.layer;
            let mut lo = Vec3::splat(f32::INFINITY);
            let mut hi = Vec3::splat(f32::NEG_INFINITY);
            for ((o, &p), &d) in out.iter_mut().zip(&mesh.positions).zip(&f.base.directions) {
                let q = p + d * offset;
                lo = lo.min(q);
                hi = hi.max(q);
                *o = q.to_array();
            }
            return Some((lo, hi));
        }
        Attribute::Normal => copy(
            chunk,
            mesh.normals.as_deref().expect("prepared mesh has normals"),
        ),
        Attribute::Texcoord0 => copy(chunk, mesh.uvs.as_deref().expect("prepared mesh has UVs")),
        Attribute::FurDirection => copy(chunk, &f.base.directions),
        Attribute::Joints0 => copy(
            chunk,
            mesh.joints.as_deref().expect("skinned mesh has joints"),
        ),
        Attribute::Weights0 => copy(
            chunk,
            mesh.weights.as_deref().expect("skinned mesh has weights"),
        ),
        Attribute::Texcoord1 => {
            let out: &mut [[f32; 2]] = bytemuck::cast_slice_mut(chunk);
            out.fill([shell.layer, 0.0]);
        }
        Attribute::Layer => {
            let out: &mut [f32] = bytemuck::cast_slice_mut(chunk);
            out.fill(shell.layer);
        }
        Attribute::Color0 => {
            let out: &mut [[u16; 4]] = bytemuck::cast_slice_mut(chunk);
            out.fill(shell.color);
        }
    }
    None
}

fn copy<T: bytemuck::Pod>(chunk: &mut [u8], values: &[T]) {
    chunk.copy_from_slice(bytemuck::cast_slice(values));
}
