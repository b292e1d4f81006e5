//! `--quantize`: KHR_mesh_quantization. A second pass over a fur primitive's float data that
//! stores normals as normalised bytes; the layer, the fur factors and (when in [0, 1]) the UVs as normalised 16-bit; the stock-viewer colour and
//! the skin's vertex colour as bytes; joints as bytes when every index fits; weights as
//! normalised 16-bit summing to exactly 1.
//! POSITION stays FLOAT: the fur shares its node with the skin, whose transform cannot also
//! dequantise it. `_FUR` stays FLOAT: Blender 5's importer keeps only FLOAT custom attributes
//! (it drops any other, silently). TEXCOORD_0 outside [0, 1] (the fur UV, which repeats) stays FLOAT: only a
//! texture transform could dequantise it, and every renderer would have to apply it.

use rayon::prelude::*;

use super::layout::{Attribute, Component, Format, Layout, Range};
use super::BakedAsset;
use crate::format::Quantization;

fn quantized_format(
    a: Attribute,
    unit: &dyn Fn(Attribute) -> bool,
    byte_joints: &dyn Fn() -> bool,
) -> Format {
    match a {
        Attribute::Normal => Format::new(Component::I8, 3, true),
        Attribute::Joints0 if byte_joints() => Format::new(Component::U8, 4, false),
        Attribute::Weights0 => Format::new(Component::U16, 4, true),
        Attribute::Texcoord1 | Attribute::FurFactors => Format::new(Component::U16, 2, true),
        Attribute::Texcoord0 | Attribute::ColourUv if unit(a) => {
            Format::new(Component::U16, 2, true)
        }
        Attribute::Color0 | Attribute::SkinColour => Format::new(Component::U8, 4, true),
        _ => a.format(),
    }
}

fn snorm8(v: f32) -> i8 {
    (v.clamp(-1.0, 1.0) * 127.0).round() as i8
}
/// Weights as normalised 16-bit that sum to exactly 65535 (glTF: the weights sum to 1): each
/// rounded, and what rounding lost or added given to the largest.
fn unorm16_weights(w: [f32; 4]) -> [u16; 4] {
    let total: f32 = w.iter().sum();
    let scale = if total > 0.0 { 65535.0 / total } else { 0.0 };
    let mut q = w.map(|x| (x.max(0.0) * scale).round() as i32);
    let largest = (0..4).max_by_key(|&i| q[i]).unwrap_or(0);
    if total > 0.0 {
        q[largest] += 65535 - q.iter().sum::<i32>();
    }
    q.map(|x| x.clamp(0, 65535) as u16)
}
fn unorm16(v: f32) -> u16 {
    (v.clamp(0.0, 1.0) * 65535.0).round() as u16
}

pub fn quantize(asset: &BakedAsset) -> BakedAsset {
    let old = &asset.layout;
    let bin = asset.bin();
    let floats = |a: Attribute| -> &[f32] {
        let r = old.range(a).expect("attribute present");
        bytemuck::cast_slice(&bin[r.offset..r.offset + r.len])
    };
    let unit = |a: Attribute| floats(a).iter().all(|&u| (0.0..=1.0).contains(&u));
    let byte_joints = || {
        let r = old.range(Attribute::Joints0).expect("attribute present");
        bytemuck::cast_slice::<u8, u16>(&bin[r.offset..r.offset + r.len])
            .iter()
            .all(|&j| j <= u8::MAX as u16)
    };
    let formats: Vec<Format> = old
        .attributes
        .iter()
        .map(|&(a, _)| quantized_format(a, &unit, &byte_joints))
        .collect();

    // New offsets: attributes at their new sizes, then the index lists unchanged, in order.
    let mut layout = old.clone();
    let mut offset = 0usize;
    let mut take = |len: usize| {
        let r = Range { offset, len };
        offset += len.div_ceil(4) * 4;
        r
    };
    for ((_, range), f) in layout.attributes.iter_mut().zip(&formats) {
        *range = take(f.stride * old.vertex_count);
    }
    layout.fur_indices = take(old.fur_indices.len);
    for (_, _, r) in &mut layout.lod_indices {
        *r = take(r.len);
    }
    layout.total = offset;
    layout.formats = formats.clone();

    let mut words = vec![0u32; layout.total / 4];
    let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut words);
    for ((&(a, new), f), &(_, old_range)) in
        layout.attributes.iter().zip(&formats).zip(&old.attributes)
    {
        let src = &bin[old_range.offset..old_range.offset + old_range.len];
        let dst = &mut bytes[new.offset..new.offset + new.len];
        if *f == a.format() {
            dst.copy_from_slice(src);
            continue;
        }
        let src_stride = a.element_size();
        dst.par_chunks_mut(f.stride)
            .zip(src.par_chunks(src_stride))
            .for_each(|(d, s)| match a {
                Attribute::Normal => {
                    let n: [f32; 3] = bytemuck::pod_read_unaligned(s);
                    for i in 0..3 {
                        d[i] = snorm8(n[i]) as u8;
                    }
                }
                Attribute::Texcoord0
                | Attribute::Texcoord1
                | Attribute::FurFactors
                | Attribute::ColourUv => {
                    let t: [f32; 2] = bytemuck::pod_read_unaligned(s);
                    for i in 0..2 {
                        let mut q = unorm16(t[i]);
                        // A factor that grows fur keeps growing some: bald stays exactly bald.
                        if a == Attribute::FurFactors && t[i] > 0.0 {
                            q = q.max(1);
                        }
                        d[2 * i..2 * i + 2].copy_from_slice(&q.to_le_bytes());
                    }
                }
                Attribute::Color0 | Attribute::SkinColour => {
                    let c: [u16; 4] = bytemuck::pod_read_unaligned(s);
                    for i in 0..4 {
                        d[i] = ((c[i] as u32 * 255 + 32767) / 65535) as u8;
                    }
                }
                Attribute::Joints0 => {
                    let j: [u16; 4] = bytemuck::pod_read_unaligned(s);
                    for i in 0..4 {
                        d[i] = j[i] as u8;
                    }
                }
                Attribute::Weights0 => {
                    let w: [f32; 4] = bytemuck::pod_read_unaligned(s);
                    let q = unorm16_weights(w);
                    d.copy_from_slice(bytemuck::bytes_of(&q));
                }
                _ => unreachable!("only the attributes above change format"),
            });
    }
    for (from, to) in std::iter::once((old.fur_indices, layout.fur_indices)).chain(
        old.lod_indices
            .iter()
            .zip(&layout.lod_indices)
            .map(|(a, b)| (a.2, b.2)),
    ) {
        bytes[to.offset..to.offset + to.len]
            .copy_from_slice(&bin[from.offset..from.offset + from.len]);
    }
    BakedAsset::from_parts(asset, layout, words, Quantization { positions: false })
}

/// Bytes per shell vertex of a layout (all vertex attributes).
pub fn bytes_per_vertex(layout: &Layout) -> usize {
    layout.formats.iter().map(|f| f.stride).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantized_weights_sum_to_exactly_one() {
        for w in [
            [1.0, 0.0, 0.0, 0.0],
            [0.5, 0.25, 0.25, 0.0],
            [0.3333, 0.3333, 0.3334, 0.0],
            [0.1, 0.2, 0.3, 0.4],
            [0.49999, 0.49999, 0.00001, 0.00001],
        ] {
            let q = unorm16_weights(w);
            assert_eq!(q.iter().map(|&x| x as u32).sum::<u32>(), 65535, "{w:?}");
            for i in 0..4 {
                assert!(
                    (q[i] as f32 / 65535.0 - w[i]).abs() <= 2.0 / 65535.0,
                    "{w:?} {q:?}"
                );
            }
        }
        assert_eq!(unorm16_weights([0.0; 4]), [0; 4]);
    }

    #[test]
    fn index_lists_keep_their_bytes_and_attributes_shrink() {
        let asset = crate::bake::small_sphere_asset(4);
        let q = quantize(&asset);
        let range = |a: &BakedAsset, r: Range| a.bin()[r.offset..r.offset + r.len].to_vec();
        assert_eq!(
            range(&q, q.layout.fur_indices),
            range(&asset, asset.layout.fur_indices)
        );
        assert!(bytes_per_vertex(&q.layout) < bytes_per_vertex(&asset.layout));
        // POSITION and _FUR stay exact.
        for a in [Attribute::Position, Attribute::Fur] {
            assert_eq!(
                range(&q, q.layout.range(a).unwrap()),
                range(&asset, asset.layout.range(a).unwrap())
            );
        }
    }
}
