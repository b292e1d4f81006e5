//! Image error between a render and its reference: NVIDIA's FLIP (Andersson et al. 2020, the
//! `nv-flip` crate: a perceptual difference of the colour images, the metric the knee is found
//! on), and on luminance (what a viewer sees most) `1 - SSIM` (Wang et al. 2004, 11-tap
//! Gaussian window, sigma 1.5) and RMSE, all in [0, 1].
//!
//! FLIP is fed what a viewer sees: the 8-bit **sRGB-encoded** RGB of the render (FLIP's LDR
//! mode linearises sRGB itself), at [`FLIP_PIXELS_PER_DEGREE`].
//!
//! Both are taken over the bounding box of the pixels that differ from the background in
//! either image (grown by the SSIM window), so a small object on a large empty frame does not
//! dilute the error towards zero.

use image::RgbaImage;

/// Luminance of an sRGB-encoded pixel in [0, 1] (Rec. 709 weights on the encoded values: a
/// perceptually even scale, like the 8-bit image a viewer looks at).
pub fn luma(p: &image::Rgba<u8>) -> f32 {
    (0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32) / 255.0
}

/// FLIP's observer: pixels per degree of visual angle. The FLIP paper's default (a 0.7 m
/// distance from a 0.7 m wide, 3840-px monitor).
pub const FLIP_PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// The error of `img` against `reference`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageError {
    /// Mean FLIP error over the compared region (0: identical).
    pub flip: f32,
    /// `1 - mean SSIM` over the compared region.
    pub dssim: f32,
    /// Root mean square luminance difference over the compared region.
    pub rmse: f32,
    /// Compared region (pixels).
    pub pixels: usize,
}

impl ImageError {
    /// The `flip`, `dssim` and `rmse` columns of row `r` of a study table (`pixels` is 0: the
    /// compared region's size is not in the tables).
    pub fn from_row(t: &crate::csv::Table, r: usize) -> anyhow::Result<ImageError> {
        Ok(ImageError {
            flip: t.get(r, "flip")?,
            dssim: t.get(r, "dssim")?,
            rmse: t.get(r, "rmse")?,
            pixels: 0,
        })
    }
}

/// A rectangle `x0..x1, y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

const RADIUS: i32 = 5;
const SIGMA: f32 = 1.5;

/// The bounding box of the pixels that differ from the background (taken as `background`),
/// in either image, grown by the SSIM window radius. `None` when both are empty.
pub fn content_region(a: &RgbaImage, b: &RgbaImage, background: [u8; 3]) -> Option<Region> {
    let (w, h) = a.dimensions();
    let mut r: Option<Region> = None;
    for y in 0..h {
        for x in 0..w {
            let differs = |img: &RgbaImage| {
                let p = img.get_pixel(x, y);
                (0..3)
                    .map(|c| (p[c] as i32 - background[c] as i32).abs())
                    .sum::<i32>()
                    > 3
            };
            if differs(a) || differs(b) {
                r = Some(match r {
                    None => Region {
                        x0: x,
                        y0: y,
                        x1: x + 1,
                        y1: y + 1,
                    },
                    Some(r) => Region {
                        x0: r.x0.min(x),
                        y0: r.y0.min(y),
                        x1: r.x1.max(x + 1),
                        y1: r.y1.max(y + 1),
                    },
                });
            }
        }
    }
    r.map(|r| Region {
        x0: r.x0.saturating_sub(RADIUS as u32),
        y0: r.y0.saturating_sub(RADIUS as u32),
        x1: (r.x1 + RADIUS as u32).min(w),
        y1: (r.y1 + RADIUS as u32).min(h),
    })
}

fn gaussian_blur(src: &[f32], w: usize, h: usize, kernel: &[f32]) -> Vec<f32> {
    let rows = blur_pass(src, w, h, kernel, true);
    blur_pass(&rows, w, h, kernel, false)
}

/// One pass of the separable blur, along x or along y, the edges clamped.
fn blur_pass(src: &[f32], w: usize, h: usize, kernel: &[f32], along_x: bool) -> Vec<f32> {
    let mut out = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (k, &g) in kernel.iter().enumerate() {
                let d = k as i32 - RADIUS;
                let i = if along_x {
                    y * w + (x as i32 + d).clamp(0, w as i32 - 1) as usize
                } else {
                    (y as i32 + d).clamp(0, h as i32 - 1) as usize * w + x
                };
                s += g * src[i];
            }
            out[y * w + x] = s;
        }
    }
    out
}

/// Mean SSIM of two luminance planes (same size), Gaussian-weighted local statistics.
pub fn ssim(a: &[f32], b: &[f32], w: usize, h: usize) -> f32 {
    assert_eq!(a.len(), w * h);
    assert_eq!(b.len(), w * h);
    let mut kernel: Vec<f32> = (-RADIUS..=RADIUS)
        .map(|i| (-(i * i) as f32 / (2.0 * SIGMA * SIGMA)).exp())
        .collect();
    let sum: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= sum);
    let blur = |v: &[f32]| gaussian_blur(v, w, h, &kernel);
    let aa: Vec<f32> = a.iter().map(|x| x * x).collect();
    let bb: Vec<f32> = b.iter().map(|x| x * x).collect();
    let ab: Vec<f32> = a.iter().zip(b).map(|(x, y)| x * y).collect();
    let (ma, mb) = (blur(a), blur(b));
    let (saa, sbb, sab) = (blur(&aa), blur(&bb), blur(&ab));
    let (c1, c2) = (0.01f32 * 0.01, 0.03f32 * 0.03);
    let mut total = 0.0f64;
    for i in 0..w * h {
        let va = (saa[i] - ma[i] * ma[i]).max(0.0);
        let vb = (sbb[i] - mb[i] * mb[i]).max(0.0);
        let cov = sab[i] - ma[i] * mb[i];
        let s = ((2.0 * ma[i] * mb[i] + c1) * (2.0 * cov + c2))
            / ((ma[i] * ma[i] + mb[i] * mb[i] + c1) * (va + vb + c2));
        total += s as f64;
    }
    (total / (w * h).max(1) as f64) as f32
}

fn plane(img: &RgbaImage, r: Region) -> Vec<f32> {
    let mut v = Vec::with_capacity(((r.x1 - r.x0) * (r.y1 - r.y0)) as usize);
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            v.push(luma(img.get_pixel(x, y)));
        }
    }
    v
}

/// FLIP, `1 - SSIM` and RMSE of `img` against `reference` over their content region.
pub fn compare(img: &RgbaImage, reference: &RgbaImage, background: [u8; 3]) -> ImageError {
    assert_eq!(
        img.dimensions(),
        reference.dimensions(),
        "image sizes differ"
    );
    let Some(r) = content_region(img, reference, background) else {
        return ImageError {
            flip: 0.0,
            dssim: 0.0,
            rmse: 0.0,
            pixels: 0,
        };
    };
    compare_in(img, reference, r)
}

/// The 8-bit sRGB RGB of `img` inside `r`, tightly packed (what FLIP reads).
fn rgb8(img: &RgbaImage, r: Region) -> Vec<u8> {
    let mut v = Vec::with_capacity(((r.x1 - r.x0) * (r.y1 - r.y0) * 3) as usize);
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            v.extend_from_slice(&img.get_pixel(x, y).0[..3]);
        }
    }
    v
}

/// Mean FLIP of `img` against `reference` over `r`, on their 8-bit sRGB colour.
pub fn flip_in(img: &RgbaImage, reference: &RgbaImage, r: Region) -> f32 {
    let (w, h) = (r.x1 - r.x0, r.y1 - r.y0);
    if w == 0 || h == 0 {
        return 0.0;
    }
    let test = nv_flip::FlipImageRgb8::with_data(w, h, &rgb8(img, r));
    let refr = nv_flip::FlipImageRgb8::with_data(w, h, &rgb8(reference, r));
    let map = nv_flip::flip(refr, test, FLIP_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&map).mean()
}

/// FLIP, `1 - SSIM` and RMSE over a given region.
pub fn compare_in(img: &RgbaImage, reference: &RgbaImage, r: Region) -> ImageError {
    let (a, b) = (plane(img, r), plane(reference, r));
    let (w, h) = ((r.x1 - r.x0) as usize, (r.y1 - r.y0) as usize);
    let s = ssim(&a, &b, w, h);
    let mse: f64 = a
        .iter()
        .zip(&b)
        .map(|(x, y)| ((x - y) as f64).powi(2))
        .sum::<f64>()
        / a.len().max(1) as f64;
    ImageError {
        flip: flip_in(img, reference, r),
        dssim: (1.0 - s).max(0.0),
        rmse: mse.sqrt() as f32,
        pixels: a.len(),
    }
}

/// An 8-bit sRGB value in linear light.
pub fn srgb8_to_linear(v: u8) -> f32 {
    furbake_core::technique::srgb_to_linear(v as f32 / 255.0)
}

/// `img` box-filtered by `k` in each axis, in linear light (a render `k` times larger seen at
/// the display size: supersampling). `k = 1` returns a copy.
pub fn downsample(img: &RgbaImage, k: u32) -> RgbaImage {
    let k = k.max(1);
    let (w, h) = (img.width() / k, img.height() / k);
    RgbaImage::from_fn(w, h, |x, y| {
        let mut sum = [0f32; 3];
        for sy in 0..k {
            for sx in 0..k {
                let p = img.get_pixel(x * k + sx, y * k + sy);
                for c in 0..3 {
                    sum[c] += srgb8_to_linear(p[c]);
                }
            }
        }
        let n = (k * k) as f32;
        let enc = |v: f32| srgb8(v / n);
        image::Rgba([enc(sum[0]), enc(sum[1]), enc(sum[2]), 255])
    })
}

/// A linear value (clamped to [0, 1]) as an 8-bit sRGB value.
pub fn srgb8(c: f32) -> u8 {
    (furbake_core::technique::linear_to_srgb(c.clamp(0.0, 1.0)) * 255.0).round() as u8
}

/// The background colour of a render as 8-bit sRGB, from the clear colour (linear).
pub fn background_srgb(clear: [f64; 3]) -> [u8; 3] {
    clear.map(|c| srgb8(c as f32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_planes_have_ssim_one_and_noise_lowers_it() {
        let (w, h) = (32, 32);
        let a: Vec<f32> = (0..w * h)
            .map(|i| ((i * 7919) % 101) as f32 / 100.0)
            .collect();
        assert!((ssim(&a, &a, w, h) - 1.0).abs() < 1e-5);
        let b: Vec<f32> = a
            .iter()
            .enumerate()
            .map(|(i, x)| if i % 3 == 0 { 1.0 - x } else { *x })
            .collect();
        let s = ssim(&a, &b, w, h);
        assert!(s < 0.9, "{s}");
        let flat = vec![0.5; w * h];
        assert!(ssim(&a, &flat, w, h) < 0.2);
    }

    #[test]
    fn flip_is_zero_for_identical_images_and_grows_with_the_difference() {
        let img = RgbaImage::from_fn(48, 48, |x, y| {
            image::Rgba([(x * 5) as u8, (y * 5) as u8, ((x + y) * 2) as u8, 255])
        });
        let r = Region {
            x0: 0,
            y0: 0,
            x1: 48,
            y1: 48,
        };
        assert!(flip_in(&img, &img, r) < 1e-6);
        let shifted = |d: u8| {
            RgbaImage::from_fn(48, 48, |x, y| {
                let p = img.get_pixel(x, y).0;
                if (x / 4 + y / 4) % 2 == 0 {
                    image::Rgba([p[0].saturating_add(d), p[1], p[2].saturating_add(d), 255])
                } else {
                    image::Rgba(p)
                }
            })
        };
        let (small, large) = (
            flip_in(&shifted(10), &img, r),
            flip_in(&shifted(80), &img, r),
        );
        assert!(small > 0.0 && large > small, "{small} {large}");
        assert!(large <= 1.0);
    }
}
