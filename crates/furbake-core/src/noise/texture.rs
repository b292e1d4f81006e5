//! The texture every noise kind fills (channel layout per kind in FORMAT.md).

/// A square RGBA8 texture, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseTexture {
    pub size: u32,
    pub rgba: Vec<u8>,
}

impl NoiseTexture {
    pub fn texel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.size + x) * 4) as usize;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// PNG bytes of the texture: the fast deflate (fdeflate) with adaptive filters, named
    /// here rather than left to the image crate's default, which has changed between
    /// versions. Lossless, and the same bytes for the same pixels.
    pub fn to_png(&self) -> Vec<u8> {
        use image::codecs::png::{CompressionType, FilterType, PngEncoder};
        let mut out = Vec::new();
        let encoder =
            PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive);
        image::ImageEncoder::write_image(
            encoder,
            &self.rgba,
            self.size,
            self.size,
            image::ExtendedColorType::Rgba8,
        )
        .expect("encoding a well-formed RGBA8 buffer into memory cannot fail");
        out
    }
}
