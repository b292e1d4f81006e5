//! The base colour images the fur's colour is sampled from: PNG, JPEG, WebP (`EXT_texture_webp`)
//! and KTX2 (`KHR_texture_basisu`). One decoder for the baker and for the reader, so the fur and
//! the viewer see the same pixels. A KTX2 container is read with the `ktx2` crate; of its
//! formats only uncompressed 8-bit RGB(A) is decoded. Basis Universal (ETC1S/BasisLZ, UASTC) is
//! not transcoded: no well-kept pure-Rust transcoder exists, and the C++ one (`basis-universal`)
//! is a heavy native build. Such an image is an [`Err`] naming why; callers warn and fall back to
//! the factor.

use crate::technique::linear_to_srgb;

/// An image's encoding, from its first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    Png,
    Jpeg,
    Webp,
    Ktx2,
}

const KTX2_MAGIC: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];

impl Encoding {
    pub fn of(bytes: &[u8]) -> Option<Encoding> {
        if bytes.starts_with(&KTX2_MAGIC) {
            return Some(Encoding::Ktx2);
        }
        match image::guess_format(bytes).ok()? {
            image::ImageFormat::Png => Some(Encoding::Png),
            image::ImageFormat::Jpeg => Some(Encoding::Jpeg),
            image::ImageFormat::WebP => Some(Encoding::Webp),
            _ => None,
        }
    }
    pub fn mime_type(self) -> &'static str {
        match self {
            Encoding::Png => "image/png",
            Encoding::Jpeg => "image/jpeg",
            Encoding::Webp => "image/webp",
            Encoding::Ktx2 => "image/ktx2",
        }
    }
    fn image_format(self) -> Option<image::ImageFormat> {
        match self {
            Encoding::Png => Some(image::ImageFormat::Png),
            Encoding::Jpeg => Some(image::ImageFormat::Jpeg),
            Encoding::Webp => Some(image::ImageFormat::WebP),
            Encoding::Ktx2 => None,
        }
    }
}

/// What [`dimensions`] and [`decode_rgba8`] accept, for messages.
pub const ACCEPTED: &str = "a PNG, JPEG, WebP or KTX2";

/// The image's size from its header alone (no pixel memory), whatever a KTX2's format.
pub fn dimensions(bytes: &[u8]) -> Result<(u32, u32), String> {
    match Encoding::of(bytes) {
        None => Err(format!("not {ACCEPTED} (unrecognised header)")),
        Some(Encoding::Ktx2) => {
            let h = ktx2_reader(bytes)?.header();
            Ok((h.pixel_width, h.pixel_height.max(1)))
        }
        Some(e) => {
            let format = e.image_format().expect("not KTX2");
            let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
            reader.no_limits();
            reader
                .into_dimensions()
                .map_err(|e| format!("unreadable header ({e})"))
        }
    }
}

/// [`dimensions`], or why [`decode_rgba8`] would refuse the image for its encoding (a KTX2 in
/// Basis Universal), from the header alone.
pub fn decodable_dimensions(bytes: &[u8]) -> Result<(u32, u32), String> {
    if Encoding::of(bytes) == Some(Encoding::Ktx2) {
        let reader = ktx2_reader(bytes)?;
        let (w, h, _, _) = ktx2_layout(&reader)?;
        return Ok((w as u32, h as u32));
    }
    dimensions(bytes)
}

/// The image's pixels as sRGB-encoded RGBA8, row by row from the top: `(width, height, rgba8)`.
pub fn decode_rgba8(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    match Encoding::of(bytes) {
        None => Err(format!("not {ACCEPTED} (unrecognised header)")),
        Some(Encoding::Ktx2) => decode_ktx2(bytes),
        Some(e) => {
            let format = e.image_format().expect("not KTX2");
            let img = image::load_from_memory_with_format(bytes, format)
                .map_err(|e| format!("the header reads but the pixels do not ({e})"))?
                .to_rgba8();
            Ok((img.width(), img.height(), img.into_raw()))
        }
    }
}

fn ktx2_reader(bytes: &[u8]) -> Result<ktx2::Reader<&[u8]>, String> {
    ktx2::Reader::new(bytes).map_err(|e| format!("a broken KTX2 container ({e})"))
}

/// (width, height, channels, sRGB) of a KTX2 that [`decode_ktx2`] decodes.
fn ktx2_layout(reader: &ktx2::Reader<&[u8]>) -> Result<(usize, usize, usize, bool), String> {
    use ktx2::Format;
    let h = reader.header();
    if let Some(scheme) = h.supercompression_scheme {
        return Err(format!(
            "KTX2 supercompressed with {scheme:?} (Basis Universal is not transcoded)"
        ));
    }
    let (channels, srgb) = match h.format {
        Some(Format::R8G8B8A8_SRGB) => (4, true),
        Some(Format::R8G8B8A8_UNORM) => (4, false),
        Some(Format::R8G8B8_SRGB) => (3, true),
        Some(Format::R8G8B8_UNORM) => (3, false),
        None => return Err("KTX2 in Basis Universal UASTC (not transcoded)".into()),
        Some(f) => return Err(format!("KTX2 in {f:?} (only 8-bit RGB/RGBA is decoded)")),
    };
    let (w, ht) = (h.pixel_width as usize, h.pixel_height.max(1) as usize);
    let level = reader
        .levels()
        .next()
        .ok_or("a KTX2 container without levels")?;
    if h.pixel_depth > 1 || w == 0 || level.data.len() < w * ht * channels {
        return Err(format!(
            "a KTX2 level 0 of {} bytes for {w}x{ht} (3D or truncated)",
            level.data.len()
        ));
    }
    Ok((w, ht, channels, srgb))
}

/// Level 0 of an uncompressed 8-bit RGB(A) KTX2, layer 0, face 0.
fn decode_ktx2(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    let reader = ktx2_reader(bytes)?;
    let (w, ht, channels, srgb) = ktx2_layout(&reader)?;
    let need = w * ht * channels;
    let level = reader.levels().next().expect("checked by ktx2_layout");
    // UNORM holds linear values: re-encode them, as everything downstream reads sRGB.
    let lut: Vec<u8> = (0..=255u8)
        .map(|c| match srgb {
            true => c,
            false => (linear_to_srgb(c as f32 / 255.0) * 255.0).round() as u8,
        })
        .collect();
    let mut rgba8 = Vec::with_capacity(w * ht * 4);
    for px in level.data[..need].chunks_exact(channels) {
        rgba8.extend([
            lut[px[0] as usize],
            lut[px[1] as usize],
            lut[px[2] as usize],
        ]);
        rgba8.push(if channels == 4 { px[3] } else { 255 });
    }
    Ok((w as u32, ht as u32, rgba8))
}

/// An uncompressed `R8G8B8A8_SRGB` KTX2 (one level, no supercompression) for tests: the
/// container path without a Basis encoder.
#[cfg(test)]
pub fn ktx2_rgba8_for_tests(width: u32, height: u32, rgba8: &[u8], format: u32) -> Vec<u8> {
    assert_eq!(rgba8.len(), (width * height * 4) as usize);
    // Header (80 bytes) + index (sgd fields 0) + one level index entry (24) = 104; DFD after.
    let dfd = basic_dfd_rgba8(format == 43);
    let dfd_offset = 80 + 24;
    let data_offset = (dfd_offset + dfd.len()).next_multiple_of(16);
    let mut out = Vec::new();
    out.extend(KTX2_MAGIC);
    for v in [format, 1, width, height, 0, 0, 1, 1, 0] {
        out.extend(u32::to_le_bytes(v));
    }
    for v in [dfd_offset as u32, dfd.len() as u32, 0, 0] {
        out.extend(u32::to_le_bytes(v));
    }
    out.extend(0u64.to_le_bytes());
    out.extend(0u64.to_le_bytes());
    for v in [data_offset as u64, rgba8.len() as u64, rgba8.len() as u64] {
        out.extend(v.to_le_bytes());
    }
    out.extend(&dfd);
    out.resize(data_offset, 0);
    out.extend(rgba8);
    out
}

/// The Khronos basic data format descriptor of 8-bit RGBA (KDF 1.3, 5.6).
#[cfg(test)]
fn basic_dfd_rgba8(srgb: bool) -> Vec<u8> {
    let mut block = Vec::new();
    let block_size: u32 = 24 + 16 * 4;
    block.extend(0u32.to_le_bytes()); // vendor 0, descriptor type 0
    block.extend((2u32 | (block_size << 16)).to_le_bytes()); // version 2, size
                                                             // model RGBSDA (1), primaries BT709 (1), transfer sRGB (2) or linear (1), flags 0
    block.extend([1, 1, if srgb { 2 } else { 1 }, 0]);
    block.extend([0, 0, 0, 0]); // texel block dimensions 1x1x1x1
    block.extend([4, 0, 0, 0, 0, 0, 0, 0]); // bytes plane 0 = 4
    for (i, channel) in [0u8, 1, 2, 15].into_iter().enumerate() {
        let qualifiers = if channel == 15 { 0x40 } else { 0 }; // alpha: linear
        block.extend(((i as u16) * 8).to_le_bytes()); // bit offset
        block.extend([7, channel | qualifiers]); // bit length - 1, channel type
        block.extend([0, 0, 0, 0]); // sample position
        block.extend(0u32.to_le_bytes()); // lower
        block.extend(255u32.to_le_bytes()); // upper
    }
    let mut dfd = ((block.len() + 4) as u32).to_le_bytes().to_vec();
    dfd.extend(block);
    dfd
}

#[cfg(test)]
mod tests {
    use super::*;

    fn webp(w: u32, h: u32, rgba: [u8; 4]) -> Vec<u8> {
        let img = image::RgbaImage::from_pixel(w, h, image::Rgba(rgba));
        let mut out = Vec::new();
        img.write_to(
            &mut std::io::Cursor::new(&mut out),
            image::ImageFormat::WebP,
        )
        .unwrap();
        out
    }

    #[test]
    fn webp_decodes() {
        let bytes = webp(5, 3, [200, 100, 50, 255]);
        assert_eq!(Encoding::of(&bytes), Some(Encoding::Webp));
        assert_eq!(dimensions(&bytes).unwrap(), (5, 3));
        let (w, h, px) = decode_rgba8(&bytes).unwrap();
        assert_eq!((w, h), (5, 3));
        assert_eq!(&px[..4], &[200, 100, 50, 255]);
    }

    #[test]
    fn an_uncompressed_ktx2_decodes_and_a_basis_one_is_named() {
        let px: Vec<u8> = (0..2 * 2)
            .flat_map(|i| [10 * i as u8, 20, 30, 255])
            .collect();
        let bytes = ktx2_rgba8_for_tests(2, 2, &px, 43);
        assert_eq!(Encoding::of(&bytes), Some(Encoding::Ktx2));
        assert_eq!(dimensions(&bytes).unwrap(), (2, 2));
        assert_eq!(decode_rgba8(&bytes).unwrap(), (2, 2, px.clone()));
        // UNORM is linear: re-encoded as sRGB.
        let unorm = decode_rgba8(&ktx2_rgba8_for_tests(2, 2, &px, 37))
            .unwrap()
            .2;
        assert!(unorm[1] > 20 && unorm[3] == 255, "{unorm:?}");
        // Format 0 (VK_FORMAT_UNDEFINED) is how Basis Universal UASTC/ETC1S is stored.
        let basis = ktx2_rgba8_for_tests(2, 2, &px, 0);
        let e = decode_rgba8(&basis).unwrap_err();
        assert!(e.contains("Basis Universal"), "{e}");
        assert_eq!(decodable_dimensions(&basis).unwrap_err(), e);
        assert_eq!(dimensions(&basis).unwrap(), (2, 2));
        // A truncated container is an error, not a panic.
        let e = decode_rgba8(&bytes[..40]).unwrap_err();
        assert!(e.contains("KTX2"), "{e}");
    }
}
