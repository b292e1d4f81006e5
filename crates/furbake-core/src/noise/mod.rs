//! The fur noise texture: seeded, tileable, square RGBA8 (channel layout in FORMAT.md).

mod classic;
mod strands;
mod texture;

use crate::error::Result;

pub use crate::format::NoiseKind;
pub use crate::format::{NOISE_MAX_SIZE as MAX_SIZE, NOISE_MIN_SIZE as MIN_SIZE};
pub use texture::NoiseTexture;

use crate::format::{NOISE_DEFAULT_MAX_SIZE, NOISE_TEXELS_PER_STRAND};

/// The texture side when `--noise-size` is not given (the rule lives with the parameters).
pub use crate::params::default_noise_size as default_size;

/// What [`default_size`] chose and why, for the bake's notes (as `--shells auto` says its
/// count).
pub fn default_size_note(frequency: f32) -> String {
    let size = default_size(frequency);
    let per = size as f32 / frequency;
    let why = if per + 1e-3 < NOISE_TEXELS_PER_STRAND as f32 {
        format!(
            "the largest default; {per:.1} texels per strand, fewer than {NOISE_TEXELS_PER_STRAND}"
        )
    } else {
        format!(
            "the smallest power of two in {MIN_SIZE}..={NOISE_DEFAULT_MAX_SIZE} giving each strand at least {NOISE_TEXELS_PER_STRAND} texels: {per:.1}"
        )
    };
    format!("noise texture {size} px: {frequency} strands across ({why}); --noise-size sets it")
}

/// Generate the noise texture. `frequency` is the number of noise features (strands for
/// `strands`, noise cells for `classic`) across the texture; `clump` is `--clump AMOUNT`
/// (strands only; 0: no clumps).
pub fn generate(
    kind: NoiseKind,
    size: u32,
    frequency: f32,
    seed: u32,
    clump: f32,
) -> Result<NoiseTexture> {
    crate::params::check_noise(size, frequency)?;
    crate::params::check_clump(kind, clump)?;
    Ok(match kind {
        NoiseKind::Classic => classic::generate(size, frequency, seed),
        NoiseKind::Strands => strands::generate(size, frequency, seed, clump),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean absolute difference of channel `c` between columns `a` and `b`.
    fn column_gap(t: &NoiseTexture, a: u32, b: u32, c: usize) -> f64 {
        (0..t.size)
            .map(|y| (t.texel(a, y)[c] as f64 - t.texel(b, y)[c] as f64).abs())
            .sum::<f64>()
            / t.size as f64
    }
    fn row_gap(t: &NoiseTexture, a: u32, b: u32, c: usize) -> f64 {
        (0..t.size)
            .map(|x| (t.texel(x, a)[c] as f64 - t.texel(x, b)[c] as f64).abs())
            .sum::<f64>()
            / t.size as f64
    }

    /// Across the border the texture changes no more than between neighbouring texels inside;
    /// between unrelated columns it changes far more (so the test can fail).
    fn assert_tiles(t: &NoiseTexture, c: usize, check_far: bool) {
        let s = t.size;
        let inside: f64 = (1..s).map(|x| column_gap(t, x - 1, x, c)).sum::<f64>() / (s - 1) as f64;
        let wrap = column_gap(t, s - 1, 0, c);
        let far = column_gap(t, 0, s / 2, c);
        assert!(
            wrap < inside * 1.6 + 1.0,
            "wrap gap {wrap} vs neighbour gap {inside}"
        );
        if check_far {
            assert!(
                far > wrap * 2.0,
                "unrelated columns ({far}) look like neighbours ({wrap})"
            );
        }
        let inside_rows: f64 =
            (1..s).map(|y| row_gap(t, y - 1, y, c)).sum::<f64>() / (s - 1) as f64;
        assert!(row_gap(t, s - 1, 0, c) < inside_rows * 1.6 + 1.0);
    }

    #[test]
    fn both_kinds_tile_across_the_border() {
        assert_tiles(
            &generate(NoiseKind::Classic, 128, 16.0, 3, 0.0).unwrap(),
            0,
            true,
        );
        // Strand heights jump between neighbouring strands anyway; the mask falls off smoothly
        // inside strands, so it also tells a wrap from an unrelated column.
        let strands = generate(NoiseKind::Strands, 128, 16.0, 3, 0.0).unwrap();
        for c in [0, 3] {
            assert_tiles(&strands, c, c == 3);
        }
    }

    #[test]
    fn deterministic_per_seed() {
        for kind in [NoiseKind::Classic, NoiseKind::Strands] {
            let a = generate(kind, 64, 16.0, 5, 0.0).unwrap();
            assert_eq!(a, generate(kind, 64, 16.0, 5, 0.0).unwrap());
            assert_ne!(a, generate(kind, 64, 16.0, 6, 0.0).unwrap());
        }
    }

    #[test]
    fn classic_noise_is_uniform() {
        let t = generate(NoiseKind::Classic, 128, 32.0, 1, 0.0).unwrap();
        let above = t.rgba.chunks(4).filter(|p| p[0] >= 192).count() as f64 / (128.0 * 128.0);
        assert!(
            (above - 0.25).abs() < 0.01,
            "{above} of texels have n >= 0.75"
        );
    }

    #[test]
    fn strands_are_round_and_tapered() {
        let t = generate(NoiseKind::Strands, 256, 16.0, 2, 0.0).unwrap();
        // 16x16 strands of radius 0.45 cells, jittered, overlapping where they crowd: a bit
        // under pi * 0.45^2 = 64% of texels lie in a strand.
        let inside = t.rgba.chunks(4).filter(|p| p[0] > 0).count() as f64 / (256.0 * 256.0);
        assert!(inside > 0.4 && inside < 0.64, "strand coverage {inside}");
        for p in t.rgba.chunks(4) {
            assert!(
                p[0] == p[1] && p[1] == p[2],
                "RGB is the grey strand height: {p:?}"
            );
            assert!(
                p[3] <= p[0],
                "the mask h * (1 - dist) never exceeds h: {p:?}"
            );
        }
        // Round strands: the mask peaks at the centre (dist 0, mask = h) and falls off.
        let centre = t
            .rgba
            .chunks(4)
            .filter(|p| p[0] > 0 && p[3] as i32 >= p[0] as i32 - 8)
            .count();
        let outer = t
            .rgba
            .chunks(4)
            .filter(|p| p[0] > 0 && (p[3] as f32) < p[0] as f32 * 0.5)
            .count();
        assert!(
            centre > 0 && outer > centre,
            "centres {centre}, outer halves {outer}"
        );
    }

    #[test]
    fn the_default_size_gives_each_strand_enough_texels() {
        use crate::format::DEFAULT_NOISE_FREQUENCY;
        // Today's default: 128 strands across, 4 texels each.
        assert_eq!(default_size(DEFAULT_NOISE_FREQUENCY), 512);
        for f in [1.0, 8.0, 16.0, 17.0, 33.0, 64.0, 100.0, 200.0, 256.0] {
            let s = default_size(f);
            assert!(s.is_power_of_two(), "{f}: {s}");
            assert!(s as f32 >= f * NOISE_TEXELS_PER_STRAND as f32, "{f}: {s}");
            // The smallest such power of two, within the bounds.
            let half = s / 2;
            assert!(
                s == MIN_SIZE || (half as f32) < f * NOISE_TEXELS_PER_STRAND as f32,
                "{f}: {s} is not the smallest"
            );
        }
        assert_eq!(default_size(16.0), 64);
        assert_eq!(default_size(64.0), 256);
        assert_eq!(default_size(65.0), 512);
        // Capped: more strands get fewer texels, and the note says so.
        assert_eq!(default_size(300.0), NOISE_DEFAULT_MAX_SIZE);
        assert!(default_size_note(300.0).contains("fewer than 4"));
        assert!(default_size_note(128.0).contains("512 px"));
        // Nonsense never panics here (the parameter check refuses it).
        for f in [f32::NAN, f32::INFINITY, -3.0, 1e30] {
            let s = default_size(f);
            assert!((MIN_SIZE..=NOISE_DEFAULT_MAX_SIZE).contains(&s));
        }
    }

    #[test]
    fn sizes_outside_the_range_are_refused() {
        assert!(generate(NoiseKind::Classic, 32, 8.0, 1, 0.0).is_err());
        assert!(generate(NoiseKind::Classic, 8192, 8.0, 1, 0.0).is_err());
        assert!(generate(NoiseKind::Strands, 64, f32::NAN, 1, 0.0).is_err());
    }
}
