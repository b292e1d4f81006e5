//! Colour measures shared by the picture tests (stock viewer, three.js port): hue and
//! saturation of a mean colour, a material factor as the sRGB bytes a picture shows, the
//! fraction of pale (unsaturated) and orange pixels, which tells the Fox's textured fur (white
//! chest and tail tip) from fur of one colour, and the check that a part's fur has its
//! material's colour.

/// Hue (degrees, 0..360) and saturation (HSV, 0..1) of an RGB colour (any scale).
pub fn hue_saturation(c: [f64; 3]) -> (f64, f64) {
    let max = c[0].max(c[1]).max(c[2]);
    let min = c[0].min(c[1]).min(c[2]);
    let d = max - min;
    if max <= 0.0 || d <= 0.0 {
        return (0.0, 0.0);
    }
    let h = if max == c[0] {
        ((c[1] - c[2]) / d).rem_euclid(6.0)
    } else if max == c[1] {
        (c[2] - c[0]) / d + 2.0
    } else {
        (c[0] - c[1]) / d + 4.0
    };
    (h * 60.0, d / max)
}

/// Angle between two hues (degrees, 0..=180).
pub fn hue_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// A linear colour in [0, 1] as sRGB bytes (0..255, unrounded).
pub fn linear_to_srgb8(c: [f64; 3]) -> [f64; 3] {
    c.map(|x| {
        let x = x.clamp(0.0, 1.0);
        255.0
            * if x <= 0.0031308 {
                12.92 * x
            } else {
                1.055 * x.powf(1.0 / 2.4) - 0.055
            }
    })
}

/// Pale, unsaturated fur (the Fox's white chest and tail tip, darkened toward the roots by the
/// root shadow): every channel at least this fraction of the largest...
pub const PALE_BALANCE: f64 = 0.75;
/// ...and the largest at least this (not the near-black of shadowed roots).
pub const PALE_MIN: i32 = 60;

/// Fraction of `px` (sRGB bytes) that is pale, and fraction that is orange (red at least 1.4 ×
/// blue and above green).
pub fn pale_and_orange(px: &[[i32; 3]]) -> (f64, f64) {
    let n = px.len().max(1) as f64;
    let pale = px
        .iter()
        .filter(|p| {
            let (max, min) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
            max >= PALE_MIN && min as f64 >= PALE_BALANCE * max as f64
        })
        .count() as f64
        / n;
    let orange = px
        .iter()
        .filter(|p| p[0] as f64 >= 1.4 * p[2] as f64 && p[0] > p[1])
        .count() as f64
        / n;
    (pale, orange)
}

/// The base colour factors of a glTF file's materials, by name (linear RGB).
pub fn material_factors(path: &std::path::Path) -> Vec<(String, [f64; 3])> {
    let gltf = gltf::Gltf::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    gltf.materials()
        .map(|m| {
            let f = m.pbr_metallic_roughness().base_color_factor();
            (
                m.name().unwrap_or_default().to_string(),
                [f[0] as f64, f[1] as f64, f[2] as f64],
            )
        })
        .collect()
}

/// The mean sRGB colour of a PNG's texels.
pub fn mean_png(png: &[u8]) -> [f64; 3] {
    let img = image::load_from_memory(png).unwrap().to_rgba8();
    let mut s = [0f64; 3];
    for p in img.pixels() {
        for c in 0..3 {
            s[c] += p[c] as f64;
        }
    }
    s.map(|v| v / img.pixels().len() as f64)
}

/// How far (degrees) the mean hue of a part's fur may be from its material's: the root shadow
/// (a brown tint toward the roots) and the lights shift it.
pub const MAX_HUE_ERROR: f64 = 20.0;
/// A material at most this saturated is grey: its hue means nothing.
const GREY_SATURATION: f64 = 0.3;

/// Asserts that a part's fur, `n` px of mean sRGB colour `mean`, has its material's colour
/// `want` (sRGB bytes): it covers over 200 px, and its hue is within [`MAX_HUE_ERROR`] of
/// `want`'s with a saturation over `min_saturation(want's)`; fur of a grey material need only
/// be no more than 0.15 more saturated than it.
pub fn assert_fur_colour(
    who: &str,
    (mean, n): ([f64; 3], usize),
    want: [f64; 3],
    min_saturation: impl Fn(f64) -> f64,
) {
    let (want_hue, want_sat) = hue_saturation(want);
    let (hue, sat) = hue_saturation(mean);
    println!(
        "{who}: fur alone {n} px, mean sRGB {mean:.0?} (hue {hue:.0}, saturation {sat:.2}); material {want:.0?} (hue {want_hue:.0}, saturation {want_sat:.2})"
    );
    assert!(n > 200, "{who}: its fur covers only {n} px");
    if want_sat > GREY_SATURATION {
        let least = min_saturation(want_sat);
        assert!(
            hue_distance(hue, want_hue) < MAX_HUE_ERROR && sat > least,
            "{who}: its fur is not its material's colour: hue {hue:.0} vs {want_hue:.0}, saturation {sat:.2} (at least {least:.2})"
        );
    } else {
        assert!(
            sat < want_sat + 0.15,
            "{who}: a grey material's fur has colour: saturation {sat:.2} vs {want_sat:.2}"
        );
    }
}

/// An sRGB byte as linear light in [0, 1].
pub fn srgb8_to_linear(b: f64) -> f64 {
    let x = (b / 255.0).clamp(0.0, 1.0);
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// CIE L*a*b* (D65) of a linear sRGB colour.
pub fn linear_to_lab(c: [f64; 3]) -> [f64; 3] {
    let [r, g, b] = c;
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    let f = |t: f64| {
        if t > 216.0 / 24389.0 {
            t.cbrt()
        } else {
            (24389.0 / 27.0 * t + 16.0) / 116.0
        }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// CIE76 colour difference of two linear sRGB colours (1 is about the smallest visible step).
pub fn delta_e(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (p, q) = (linear_to_lab(a), linear_to_lab(b));
    (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt()
}
