//! `--quantize`: KHR_mesh_quantization. A second pass over the float buffer that stores
//! positions as normalised 16-bit integers (dequantised by the node's translation and uniform
//! scale, so normals need no correction), normals and fur directions as normalised bytes,
//! UVs and the layer copy as normalised 16-bit, the stock-viewer colour as bytes. `_LAYER` stays
//! FLOAT (Blender). Skinned files keep float positions: a skinned mesh ignores its node's
//! transform, so nothing could dequantise them; UVs outside [0, 1] stay float too.

use glam::Vec3;
use rayon::prelude::*;

use super::layout::{Attribute, Component, Format, Layout, Range};
use super::BakedAsset;
use crate::format::Quantization;

fn quantized_format(a: Attribute, positions: bool, unit_uvs: bool) -> Format {
    match a {
        Attribute::Position if positions => Format::new(Component::I16, 3, true),
        Attribute::Normal | Attribute::FurDirection => Format::new(Component::I8, 3, true),
        Attribute::Texcoord0 if unit_uvs => Format::new(Component::U16, 2, true),
        Attribute::Texcoord1 => Format::new(Component::U16, 2, true),
        Attribute::Color0 => Format::new(Component::U8, 4, true),
        _ => a.format(),
    }
}

fn snorm16(v: f32) -> i16 {
    (v.clamp(-1.0, 1.0) * 32767.0).round() as i16
}
fn snorm8(v: f32) -> i8 {
    (v.clamp(-1.0, 1.0) * 127.0).round() as i8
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
    let positions = asset.rig.is_none();
    let unit_uvs = floats(Attribute::Texcoord0)
        .iter()
        .all(|&u| (0.0..=1.0).contains(&u));
    let formats: Vec<Format> = old
        .attributes
        .iter()
        .map(|&(a, _)| quantized_format(a, positions, unit_uvs))
        .collect();

    // New offsets: attributes at their new sizes, then everything else unchanged, in order.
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
    layout.skin_indices = take(old.skin_indices.len);
    layout.fur_indices = take(old.fur_indices.len);
    for (_, _, r) in &mut layout.lod_indices {
        *r = take(r.len);
    }
    layout.rig = take(old.rig.len);
    layout.image = take(old.image.len);
    layout.albedo = take(old.albedo.len);
    layout.total = offset;
    layout.formats = formats.clone();

    let (lo, hi) = asset.position_bounds;
    let centre = (lo + hi) * 0.5;
    let scale = ((hi - lo) * 0.5).max_element().max(f32::MIN_POSITIVE);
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
                Attribute::Position => {
                    let p: [f32; 3] = bytemuck::pod_read_unaligned(s);
                    let q = (Vec3::from(p) - centre) / scale;
                    for i in 0..3 {
                        d[2 * i..2 * i + 2].copy_from_slice(&snorm16(q[i]).to_le_bytes());
                    }
                }
                Attribute::Normal | Attribute::FurDirection => {
                    let n: [f32; 3] = bytemuck::pod_read_unaligned(s);
                    for i in 0..3 {
                        d[i] = snorm8(n[i]) as u8;
                    }
                }
                Attribute::Texcoord0 | Attribute::Texcoord1 => {
                    let t: [f32; 2] = bytemuck::pod_read_unaligned(s);
                    for i in 0..2 {
                        d[2 * i..2 * i + 2].copy_from_slice(&unorm16(t[i]).to_le_bytes());
                    }
                }
                Attribute::Color0 => {
                    let c: [u16; 4] = bytemuck::pod_read_unaligned(s);
                    for i in 0..4 {
                        d[i] = ((c[i] as u32 * 255 + 32767) / 65535) as u8;
                    }
                }
                _ => unreachable!("only the attributes above change format"),
            });
    }
    for (from, to) in [
        (old.skin_indices, layout.skin_indices),
        (old.fur_indices, layout.fur_indices),
        (old.image, layout.image),
        (old.albedo, layout.albedo),
        (old.rig, layout.rig),
    ]
    .into_iter()
    .chain(
        old.lod_indices
            .iter()
            .zip(&layout.lod_indices)
            .map(|(a, b)| (a.2, b.2)),
    ) {
        bytes[to.offset..to.offset + to.len]
            .copy_from_slice(&bin[from.offset..from.offset + from.len]);
    }
    let q = |p: Vec3| ((p - centre) / scale).to_array().map(snorm16);
    let quantization = Quantization {
        positions,
        translation: centre.to_array(),
        scale,
        position_min: q(lo),
        position_max: q(hi),
    };
    BakedAsset::from_parts(asset, layout, words, quantization)
}

/// Bytes per shell vertex of a layout (all vertex attributes).
pub fn bytes_per_vertex(layout: &Layout) -> usize {
    layout.formats.iter().map(|f| f.stride).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{demo, mesh::Texture, params::BakeParams};

    fn png(width: u32, height: u32) -> Vec<u8> {
        let img = image::RgbaImage::from_fn(width, height, |x, y| {
            image::Rgba([(x * 7) as u8, (y * 13) as u8, 200, 255])
        });
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    }

    #[test]
    fn every_carried_range_keeps_its_bytes() {
        let bytes = png(16, 8);
        let mut mesh = demo::sphere(1.0, 16, 8);
        mesh.base_colour_texture = Some(Texture {
            bytes: bytes.clone(),
            mime_type: "image/png".into(),
            width: 16,
            height: 8,
        });
        let params = BakeParams {
            shells: crate::params::Shells::Fixed(4),
            noise_size: 64,
            noise_frequency: 16.0,
            ..BakeParams::default()
        };
        let asset = crate::bake(&mesh, &params).unwrap();
        let q = quantize(&asset);
        let range = |a: &BakedAsset, r: Range| a.bin()[r.offset..r.offset + r.len].to_vec();
        // The carried base colour texture, byte for byte (it was zeros once), and it decodes.
        assert_eq!(range(&q, q.layout.albedo), bytes);
        let decoded = image::load_from_memory(&range(&q, q.layout.albedo)).unwrap();
        assert_eq!((decoded.width(), decoded.height()), (16, 8));
        // The noise image and the index lists too.
        assert_eq!(range(&q, q.layout.image), range(&asset, asset.layout.image));
        assert_eq!(
            range(&q, q.layout.skin_indices),
            range(&asset, asset.layout.skin_indices)
        );
        assert_eq!(
            range(&q, q.layout.fur_indices),
            range(&asset, asset.layout.fur_indices)
        );
    }
}
