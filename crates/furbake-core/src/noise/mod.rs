//! The fur noise texture: seeded, tileable, square RGBA8 (channel layout in FORMAT.md).

mod classic;
mod strands;

use crate::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NoiseKind {
    #[default]
    Classic,
    Strands,
}

impl NoiseKind {
    pub fn name(self) -> &'static str {
        match self {
            NoiseKind::Classic => "classic",
            NoiseKind::Strands => "strands",
        }
    }
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "classic" => Some(NoiseKind::Classic),
            "strands" => Some(NoiseKind::Strands),
            _ => None,
        }
    }
}

pub const MIN_SIZE: u32 = 64;
pub const MAX_SIZE: u32 = 4096;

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

/// Generate the noise texture. `frequency` is the number of noise features (strands for
/// `strands`, noise cells for `classic`) across the texture.
pub fn generate(kind: NoiseKind, size: u32, frequency: f32, seed: u32) -> Result<NoiseTexture> {
    if !(MIN_SIZE..=MAX_SIZE).contains(&size) {
        return Err(Error::Param(format!(
            "noise size {size} is outside {MIN_SIZE}..={MAX_SIZE} px"
        )));
    }
    if !(frequency.is_finite() && frequency >= 1.0 && frequency <= size as f32) {
        return Err(Error::Param(format!(
            "noise frequency {frequency} must be between 1 and the texture size ({size})"
        )));
    }
    Ok(match kind {
        NoiseKind::Classic => classic::generate(size, frequency, seed),
        NoiseKind::Strands => strands::generate(size, frequency, seed),
    })
}
