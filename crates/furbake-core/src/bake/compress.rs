//! `--compress`: EXT_meshopt_compression. A last pass over a fur primitive's data (float or
//! `--quantize`d) that renumbers its shell vertices base vertex by base vertex
//! ([`VertexOrder::ByVertex`]: consecutive vertices then differ by one extrusion step, and
//! every attribute but POSITION and the layer repeats exactly), and encodes
//! each vertex attribute with meshopt's vertex codec (mode ATTRIBUTES, codec version 0, the one
//! EXT_meshopt_compression allows) and each index list with its index codec (TRIANGLES).
//! Alone, every stream is lossless: a decoder gives back the vertex data of this order exactly,
//! and each triangle up to which corner starts it (FORMAT.md "Compressed files"). With
//! `--quantize` (already lossy) the float `POSITION` goes through meshopt's EXPONENTIAL filter
//! too ([`POSITION_FILTER_BITS`]): the shells' steps along a line become integer steps the codec
//! sees, for half the position bytes. Morph targets are renumbered too, and stay uncompressed.

use rayon::prelude::*;

pub use super::layout::Compression;
use super::layout::{Component, Layout, Range};
use super::{BakedAsset, FurMorphTarget};
use crate::format::VertexOrder;

/// Mantissa bits of the EXPONENTIAL filter on a quantized bake's `POSITION`, one exponent per
/// component over the primitive: each coordinate lands within 1/32768 of that component's
/// largest magnitude (the precision of `--quantize`'s 16-bit attributes, and inside
/// `inspect`'s tolerance for quantised files).
pub const POSITION_FILTER_BITS: i32 = 16;

/// meshopt's vertex codec version that EXT_meshopt_compression allows (KHR_ allows 1 too).
const VERTEX_CODEC_VERSION: i32 = 0;

/// Shell-part elements of `size` bytes renumbered from by-shell to by-vertex; the fins (from
/// `base * shells`) keep their places.
fn renumber<T: Copy + Send + Sync>(src: &[T], size: usize, base: usize, shells: usize) -> Vec<T> {
    let mut out = src.to_vec();
    renumber_into(src, &mut out, size, base, shells);
    out
}

/// [`renumber`] into `dst` (as long as `src`): no copy of its own, for the big vertex streams.
fn renumber_into<T: Copy + Send + Sync>(
    src: &[T],
    dst: &mut [T],
    size: usize,
    base: usize,
    shells: usize,
) {
    let shell_part = base * shells * size;
    dst[..shell_part]
        .par_chunks_mut(shells * size)
        .enumerate()
        .for_each(|(v, dst)| {
            for (k, d) in dst.chunks_mut(size).enumerate() {
                let from = (k * base + v) * size;
                d.copy_from_slice(&src[from..from + size]);
            }
        });
    dst[shell_part..].copy_from_slice(&src[shell_part..]);
}

fn encode_vertices(data: &[u8], stride: usize) -> Result<Vec<u8>, String> {
    macro_rules! by_stride {
        ($($n:literal)*) => {
            match stride {
                $($n => meshopt::encode_vertex_buffer_level(
                    bytemuck::cast_slice::<u8, [u8; $n]>(data), 2, Some(VERTEX_CODEC_VERSION)),)*
                _ => return Err(format!("a vertex stride of {stride} bytes is not a multiple of 4 up to 32")),
            }
        };
    }
    by_stride!(4 8 12 16 20 24 28 32)
        .map_err(|e| format!("meshopt could not encode a vertex stream: {e:?}"))
}

fn read_indices(bin: &[u8], range: Range, component: Component) -> Vec<u32> {
    let bytes = &bin[range.offset..range.offset + range.len];
    match component {
        Component::U16 => bytemuck::cast_slice::<u8, u16>(bytes)
            .iter()
            .map(|&i| u32::from(i))
            .collect(),
        _ => bytemuck::cast_slice::<u8, u32>(bytes).to_vec(),
    }
}

fn write_indices(indices: &[u32], dst: &mut [u8], component: Component) {
    match component {
        Component::U16 => {
            for (d, &i) in dst.chunks_exact_mut(2).zip(indices) {
                d.copy_from_slice(&(i as u16).to_le_bytes());
            }
        }
        _ => dst.copy_from_slice(bytemuck::cast_slice(indices)),
    }
}

/// The compressed form of `asset` (which must be numbered by shell): its data renumbered by
/// vertex (what a decoder gives back, [`BakedAsset::bin`]) and its encoded streams.
pub fn compress(asset: &BakedAsset) -> Result<BakedAsset, String> {
    let layout: &Layout = &asset.layout;
    let (base, shells) = (layout.base_vertices, layout.shells);
    let bin = asset.bin();
    let mut words = vec![0u32; layout.total / 4];
    let out: &mut [u8] = bytemuck::cast_slice_mut(&mut words);

    // The vertex attributes, renumbered, then encoded (one stream each, in parallel).
    for (&(_, range), format) in layout.attributes.iter().zip(&layout.formats) {
        let src = &bin[range.offset..range.offset + range.len];
        renumber_into(
            src,
            &mut out[range.offset..range.offset + range.len],
            format.stride,
            base,
            shells,
        );
    }
    // A quantized bake's float positions, filtered; the data holds what the filter decodes to.
    let mut filters = vec![None; layout.attributes.len()];
    let mut filtered: Vec<Option<Vec<u8>>> = vec![None; layout.attributes.len()];
    let mut position_bounds = asset.position_bounds;
    if asset.quantization.is_some() {
        for (a, (&(attribute, r), format)) in
            layout.attributes.iter().zip(&layout.formats).enumerate()
        {
            if attribute != super::layout::Attribute::Position
                || format.component != Component::F32
                || format.stride != 12
            {
                continue;
            }
            let out: &mut [u8] = bytemuck::cast_slice_mut(&mut words);
            let positions: &mut [[f32; 3]] =
                bytemuck::cast_slice_mut(&mut out[r.offset..r.offset + r.len]);
            let encoded = meshopt::encode_filter_exp(
                positions,
                POSITION_FILTER_BITS,
                meshopt::EncodeExpMode::SharedComponent,
            );
            let mut decoded = encoded.clone();
            meshopt::decode_filter_exp(&mut decoded);
            let decoded: &[[f32; 3]] = bytemuck::cast_slice(&decoded);
            positions.copy_from_slice(decoded);
            position_bounds = decoded.iter().fold(
                (glam::Vec3::INFINITY, glam::Vec3::NEG_INFINITY),
                |(lo, hi), &p| (lo.min(p.into()), hi.max(p.into())),
            );
            filtered[a] = Some(bytemuck::cast_slice(&encoded).to_vec());
            filters[a] = Some("EXPONENTIAL");
        }
    }
    let out: &[u8] = bytemuck::cast_slice(&words);
    let mut streams: Vec<Vec<u8>> = layout
        .attributes
        .par_iter()
        .zip(&layout.formats)
        .zip(&filtered)
        .map(|((&(_, r), f), pre)| {
            encode_vertices(
                pre.as_deref().unwrap_or(&out[r.offset..r.offset + r.len]),
                f.stride,
            )
        })
        .collect::<Result<_, _>>()?;

    // The index lists, renumbered (their triangle order unchanged), then encoded.
    let lists: Vec<Range> = std::iter::once(layout.fur_indices)
        .chain(layout.lod_indices.iter().map(|l| l.2))
        .collect();
    let renumbered: Vec<Vec<u32>> = lists
        .par_iter()
        .map(|&r| {
            let mut list = read_indices(bin, r, layout.index_component);
            for i in &mut list {
                *i = VertexOrder::ByVertex.from_by_shell(*i as usize, base, shells) as u32;
            }
            list
        })
        .collect();
    if let Some(list) = renumbered.iter().find(|l| l.len() % 3 != 0) {
        return Err(format!(
            "an index list of {} indices is not triangles",
            list.len()
        ));
    }
    // The index codec may start a triangle at another of its corners (winding and triangle
    // order kept): the data holds what a decoder gives back.
    let encoded: Vec<(Vec<u8>, Vec<u32>)> = renumbered
        .par_iter()
        .map(|list| {
            let fail = |e| format!("meshopt could not encode an index list: {e:?}");
            let stream = meshopt::encode_index_buffer(list, layout.vertex_count).map_err(fail)?;
            let back: Vec<u32> = meshopt::decode_index_buffer(&stream, list.len()).map_err(fail)?;
            Ok((stream, back))
        })
        .collect::<Result<_, String>>()?;
    for ((_, back), r) in encoded.iter().zip(&lists) {
        let out: &mut [u8] = bytemuck::cast_slice_mut(&mut words);
        write_indices(
            back,
            &mut out[r.offset..r.offset + r.len],
            layout.index_component,
        );
    }
    streams.extend(encoded.into_iter().map(|(s, _)| s));

    // The streams back to back.
    let mut bytes = Vec::with_capacity(streams.iter().map(|s| s.len() + 3).sum());
    let ranges: Vec<Range> = streams
        .iter()
        .map(|s| {
            let r = Range {
                offset: bytes.len(),
                len: s.len(),
            };
            bytes.extend_from_slice(s);
            bytes.resize(bytes.len().div_ceil(4) * 4, 0);
            r
        })
        .collect();
    let n = layout.attributes.len();
    let compression = Compression {
        bytes,
        attributes: ranges[..n].to_vec(),
        fur_indices: ranges[n],
        lod_indices: ranges[n + 1..].to_vec(),
        filters,
    };
    let morph_targets = asset
        .morph_targets
        .iter()
        .map(|t| FurMorphTarget {
            positions: renumber(&t.positions, 1, base, shells),
            normals: t.normals.as_ref().map(|n| renumber(n, 1, base, shells)),
        })
        .collect();
    Ok(BakedAsset {
        name: asset.name.clone(),
        layout: layout.clone(),
        plan: None,
        words: std::sync::OnceLock::from(words),
        position_bounds,
        extras: asset.extras.clone(),
        quantization: asset.quantization.clone(),
        compression: Some(std::sync::Arc::new(compression)),
        morph_targets,
    })
}

/// A triangle list with each triangle started at its smallest corner (winding and order kept):
/// what survives the index codec, which may start a triangle at another corner, so two lists
/// compare equal as these when they draw the same triangles in the same order.
pub fn triangles_from_smallest_corner(list: &[u32]) -> Vec<[u32; 3]> {
    list.chunks_exact(3)
        .map(|t| {
            let m = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
            [t[m], t[(m + 1) % 3], t[(m + 2) % 3]]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn baked(shells: u32) -> BakedAsset {
        crate::bake::small_sphere_asset(shells)
    }

    #[test]
    fn the_streams_decode_to_the_renumbered_data_and_are_smaller() {
        for plain in [baked(8), super::super::quantize::quantize(&baked(8))] {
            let c = compress(&plain).unwrap();
            let (layout, streams) = (&c.layout, c.compression.as_ref().unwrap());
            let (v, n) = (layout.base_vertices, layout.shells);
            let quantized = plain.quantization.is_some();
            for (((&(a, r), f), s), filter) in layout
                .attributes
                .iter()
                .zip(&layout.formats)
                .zip(&streams.attributes)
                .zip(&streams.filters)
            {
                let mut decoded = vec![0u8; r.len];
                let code = decode_stream(
                    &streams.bytes[s.offset..s.offset + s.len],
                    f.stride,
                    &mut decoded,
                );
                assert_eq!(code, 0, "{a:?}");
                // Only a quantized bake's positions are filtered.
                let position = a == super::super::layout::Attribute::Position;
                assert_eq!(filter.is_some(), quantized && position, "{a:?}");
                if filter.is_some() {
                    let words: &mut [[u32; 3]] = bytemuck::cast_slice_mut(&mut decoded);
                    meshopt::decode_filter_exp(words);
                }
                assert_eq!(decoded, c.bin()[r.offset..r.offset + r.len], "{a:?}");
                // Shell k of base vertex i is where the by-vertex order puts it (a filtered
                // position within the filter's precision).
                let old = &plain.bin()[r.offset..r.offset + r.len];
                let largest = if filter.is_some() {
                    bytemuck::cast_slice::<u8, f32>(old)
                        .iter()
                        .fold(0.0f32, |m, x| m.max(x.abs()))
                } else {
                    0.0
                };
                for (i, k) in [(0, 1), (v - 1, n), (v / 2, n / 2)] {
                    let (from, to) = ((k - 1) * v + i, VertexOrder::ByVertex.vertex(i, k, v, n));
                    let (x, y) = (
                        &old[from * f.stride..(from + 1) * f.stride],
                        &decoded[to * f.stride..(to + 1) * f.stride],
                    );
                    if filter.is_some() {
                        let (x, y): (&[f32], &[f32]) =
                            (bytemuck::cast_slice(x), bytemuck::cast_slice(y));
                        for (p, q) in x.iter().zip(y) {
                            assert!((p - q).abs() <= largest / 32768.0, "{p} became {q}");
                        }
                    } else {
                        assert_eq!(x, y);
                    }
                }
            }
            let fur: Vec<u32> = meshopt::decode_index_buffer(
                &streams.bytes[streams.fur_indices.offset..][..streams.fur_indices.len],
                layout.fur_index_count,
            )
            .unwrap();
            assert_eq!(
                fur,
                read_indices(c.bin(), layout.fur_indices, layout.index_component)
            );
            // The plain bake's triangles, renumbered, in their order (each may start at
            // another corner).
            let old = read_indices(plain.bin(), layout.fur_indices, layout.index_component);
            let renumbered: Vec<u32> = old
                .iter()
                .map(|&i| VertexOrder::ByVertex.from_by_shell(i as usize, v, n) as u32)
                .collect();
            assert_eq!(
                triangles_from_smallest_corner(&fur),
                triangles_from_smallest_corner(&renumbered)
            );
            assert_eq!(streams.lod_indices.len(), layout.lod_indices.len());
            assert!(
                c.compressed_len() * 2 < layout.total,
                "{} of {}",
                c.compressed_len(),
                layout.total
            );
        }
    }

    fn decode_stream(encoded: &[u8], stride: usize, out: &mut [u8]) -> i32 {
        macro_rules! by_stride {
            ($($n:literal)*) => {
                match stride {
                    $($n => match meshopt::decode_vertex_buffer::<[u8; $n]>(encoded, out.len() / $n) {
                        Ok(v) => { out.copy_from_slice(bytemuck::cast_slice(&v)); 0 }
                        Err(_) => 1,
                    },)*
                    _ => 2,
                }
            };
        }
        by_stride!(4 8 12 16 20 24 28 32)
    }

    #[test]
    fn orders_are_inverse() {
        let (v, n) = (7, 5);
        for o in [VertexOrder::ByShell, VertexOrder::ByVertex] {
            let mut seen = vec![false; v * n + 8];
            for i in 0..v * n + 8 {
                let j = o.from_by_shell(i, v, n);
                assert_eq!(o.to_by_shell(j, v, n), i);
                seen[j] = true;
            }
            assert!(seen.iter().all(|&s| s));
        }
    }
}
