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

    /// PNG bytes of the texture.
    pub fn to_png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let encoder = image::codecs::png::PngEncoder::new(&mut out);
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
