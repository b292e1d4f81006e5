//! The look of a whole-object render, as the shell count changes (README "The look does not
//! change with the shell count"): how much of the object the fur covers, and its mean colour.
//! The viewer's study test and the ports' tests measure the same way, so their figures compare.

use image::{Rgba, RgbaImage};

/// Summed RGB difference (0..765) above which a pixel counts as changed.
pub const CHANGED: i32 = 12;

/// The largest relative change of coverage or mean colour against the densest count that a
/// count of at least [`MIN_SHELLS`] may show (issue 24: 16 shells look as 128).
pub const TOLERANCE: f64 = 0.05;
/// The fewest shells held to [`TOLERANCE`].
pub const MIN_SHELLS: u32 = 16;

fn diff(a: &Rgba<u8>, b: &Rgba<u8>) -> i32 {
    (0..3).map(|c| (a[c] as i32 - b[c] as i32).abs()).sum()
}

/// The object's pixels: anything off the background `bg` in the skin-only render or in the
/// densest fur render.
pub fn object_mask(skin: &RgbaImage, densest: &RgbaImage, bg: [u8; 3]) -> Vec<bool> {
    let bg = Rgba([bg[0], bg[1], bg[2], 255]);
    skin.pixels()
        .zip(densest.pixels())
        .map(|(a, b)| diff(a, &bg) > CHANGED || diff(b, &bg) > CHANGED)
        .collect()
}

/// What a render looks like over the object's pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// Share of the object's pixels where the fur changes the skin-only render.
    pub coverage: f64,
    /// Mean sRGB colour (0..1) over the object's pixels.
    pub mean: [f64; 3],
}

/// The look of `img` over `mask`, against the skin-only render `skin`.
pub fn look(img: &RgbaImage, skin: &RgbaImage, mask: &[bool]) -> Look {
    let (mut covered, mut count, mut sum) = (0usize, 0usize, [0f64; 3]);
    for ((i, p), s) in img.pixels().enumerate().zip(skin.pixels()) {
        if !mask[i] {
            continue;
        }
        count += 1;
        covered += (diff(p, s) > CHANGED) as usize;
        for c in 0..3 {
            sum[c] += p[c] as f64 / 255.0;
        }
    }
    let n = count.max(1) as f64;
    Look {
        coverage: covered as f64 / n,
        mean: sum.map(|s| s / n),
    }
}

impl Look {
    /// (relative coverage change, relative mean-colour distance) against `reference`.
    pub fn against(&self, reference: &Look) -> (f64, f64) {
        let rel = (self.coverage - reference.coverage).abs() / reference.coverage.max(1e-9);
        let d = (0..3)
            .map(|c| (self.mean[c] - reference.mean[c]).powi(2))
            .sum::<f64>()
            .sqrt();
        let n = reference.mean.iter().map(|v| v * v).sum::<f64>().sqrt();
        (rel, d / n.max(1e-9))
    }
}
