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

    /// Whether every texel is grey (R = G = B), as both kinds' are (FORMAT.md).
    pub fn is_grey(&self) -> bool {
        self.rgba
            .chunks_exact(4)
            .all(|p| p[0] == p[1] && p[1] == p[2])
    }

    /// PNG bytes of the texture, compact: a grey texture is stored as grey + alpha (8 bits
    /// each; a decoder gives back R = G = B = grey, the same RGBA texels), any other as RGBA,
    /// then optimised by oxipng (filters per row, libdeflate; it may store the same texels
    /// in a smaller colour type, e.g. a palette). Lossless, and the same bytes for the same
    /// texels: oxipng's options are fixed here and its choice among trials is deterministic.
    pub fn to_png(&self) -> Vec<u8> {
        use oxipng::{BitDepth, ColorType, Options, RawImage};
        let (colour, data) = if self.is_grey() {
            let la = self
                .rgba
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[3]])
                .collect();
            (ColorType::GrayscaleAlpha, la)
        } else {
            (ColorType::RGBA, self.rgba.clone())
        };
        RawImage::new(self.size, self.size, colour, BitDepth::Eight, data)
            .and_then(|raw| raw.create_optimized_png(&Options::from_preset(PNG_PRESET)))
            .expect("encoding a well-formed 8-bit buffer into memory cannot fail")
    }
}

/// oxipng's effort: preset 2, its default (a few filter strategies, libdeflate level 11).
const PNG_PRESET: u8 = 2;

#[cfg(test)]
mod tests {
    use super::*;

    fn decoded(png: &[u8]) -> NoiseTexture {
        let img = image::load_from_memory_with_format(png, image::ImageFormat::Png)
            .unwrap()
            .to_rgba8();
        NoiseTexture {
            size: img.width(),
            rgba: img.into_raw(),
        }
    }

    #[test]
    fn the_png_gives_back_the_texels_and_is_compact() {
        use crate::noise::{generate, NoiseKind};
        for kind in [NoiseKind::Classic, NoiseKind::Strands] {
            let t = generate(kind, 128, 32.0, 4, 0.0).unwrap();
            let png = t.to_png();
            assert_eq!(decoded(&png), t, "{kind:?}");
            // Same texels, same bytes.
            assert_eq!(png, t.to_png());
            // Two channels' worth at most: RGBA8 would be 64 KiB raw.
            assert!(png.len() < 128 * 128 * 2, "{kind:?}: {} bytes", png.len());
        }
        // A texture that is not grey keeps its colours.
        let mut t = generate(NoiseKind::Strands, 64, 16.0, 4, 0.0).unwrap();
        t.rgba[0] = t.rgba[0].wrapping_add(7);
        t.rgba[6] = 200;
        assert!(!t.is_grey());
        assert_eq!(decoded(&t.to_png()), t);
    }
}
