//! `strands`: cellular noise of round strands. The texture is divided into `cells × cells`
//! (wrapping) cells, each holding one strand at a jittered centre with its own height; strand heights are also modulated by low-frequency Perlin noise (tileable, 4D torus)
//! so that fur grows in clumps of similar length. Channel layout in FORMAT.md.
//!
//! `--clump AMOUNT` groups the strands into clump cells [`CLUMP_STRANDS`] strands across and
//! draws each strand's centre, and its height, towards its clump's: the fur reads as wet or
//! coarse. Each strand keeps its own round footprint (the A channel), so clumped strands
//! still taper to points. At 0 the texture is exactly the unclumped one.

use std::f64::consts::TAU;

use noise::{NoiseFn, Perlin};
use rayon::prelude::*;

use super::texture::NoiseTexture;

/// A strand's radius as a fraction of its cell.
const STRAND_RADIUS: f32 = 0.45;

/// SplitMix64: a well-mixed, seedable hash for the per-cell random values.
fn hash(seed: u32, cell: u32, salt: u32) -> f32 {
    let mut z = ((seed as u64) << 40) ^ ((cell as u64) << 8) ^ salt as u64;
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 40) as f32 / (1u64 << 24) as f32
}

/// Strands across a clump cell.
const CLUMP_STRANDS: u32 = 5;
/// How far `--clump 1` draws a strand towards its clump's centre (a fraction of the way): less
/// than all the way, so the strands of a clump pack tightly but stay apart.
const CLUMP_PULL: f32 = 0.6;
/// How far `--clump 1` draws a strand's height towards its clump's mean, so clumps read as units.
const CLUMP_HEIGHT_PULL: f32 = 0.5;

struct Strand {
    centre: (f32, f32),
    height: f32,
}

/// `amount`: `--clump`, in [0, 1] (checked by the caller, `params::check_clump`).
pub fn generate(size: u32, frequency: f32, seed: u32, amount: f32) -> NoiseTexture {
    let cells = (frequency.round() as u32).clamp(1, size);
    let clumps = Perlin::new(seed ^ 0x5EED);
    let clump_radius = 4.0 / TAU; // four clumps across the texture
                                  // Strands and texels are each independent of the others: computed in parallel, in order.
    let mut strands: Vec<Strand> = (0..cells * cells)
        .into_par_iter()
        .map(|c| {
            let (cx, cy) = (c % cells, c / cells);
            // Anywhere in its cell: strands may crowd or leave gaps, as real fur does; each
            // texel belongs to the nearest centre.
            let centre = (cx as f32 + hash(seed, c, 1), cy as f32 + hash(seed, c, 2));
            let (u, v) = (
                centre.0 as f64 / cells as f64 * TAU,
                centre.1 as f64 / cells as f64 * TAU,
            );
            let p = [
                clump_radius * u.cos(),
                clump_radius * u.sin(),
                clump_radius * v.cos(),
                clump_radius * v.sin(),
            ];
            let clump = (clumps.get(p) as f32 * 0.5 + 0.5).clamp(0.0, 1.0);
            let height = (0.35 + 0.4 * hash(seed, c, 3) + 0.25 * clump).clamp(0.05, 1.0);
            Strand { centre, height }
        })
        .collect();
    // How many cells a strand may have moved: the texel search widens by as much.
    let reach = if amount > 0.0 {
        gather_into_clumps(&mut strands, cells, seed, amount)
    } else {
        0
    };
    NoiseTexture {
        size,
        rgba: render(&strands, cells, size, reach),
    }
}

/// Each texel shows the strand nearest it among those whose cells lie within `1 + reach`
/// cells of its own.
fn render(strands: &[Strand], cells: u32, size: u32, reach: i64) -> Vec<u8> {
    let scale = cells as f32 / size as f32;
    let mut rgba = vec![0u8; (size * size * 4) as usize];
    let row_bytes = size as usize * 4;
    rgba.par_chunks_mut(row_bytes)
        .enumerate()
        .for_each(|(y, row)| {
            let y = y as u32;
            for x in 0..size {
                // Texel centre in cell units.
                let p = ((x as f32 + 0.5) * scale, (y as f32 + 0.5) * scale);
                let (cx, cy) = (p.0.floor() as i64, p.1.floor() as i64);
                let mut best: Option<(f32, &Strand)> = None;
                let r = 1 + reach;
                for dy in -r..=r {
                    for dx in -r..=r {
                        let (nx, ny) = (cx + dx, cy + dy);
                        let wrapped = (nx.rem_euclid(cells as i64), ny.rem_euclid(cells as i64));
                        let s = &strands[(wrapped.1 * cells as i64 + wrapped.0) as usize];
                        // The neighbour's centre, unwrapped next to this cell.
                        let centre = (
                            s.centre.0 + (nx - wrapped.0) as f32,
                            s.centre.1 + (ny - wrapped.1) as f32,
                        );
                        let d = ((p.0 - centre.0).powi(2) + (p.1 - centre.1).powi(2)).sqrt();
                        if best.is_none_or(|(bd, _)| d < bd) {
                            best = Some((d, s));
                        }
                    }
                }
                let (d, s) = best.expect("the neighbourhood is never empty");
                let dist = (d / STRAND_RADIUS).min(1.0);
                let h = if dist < 1.0 { s.height } else { 0.0 };
                let mask = h * (1.0 - dist);
                let i = x as usize * 4;
                // Grey RGB (the height) so a stock viewer's base colour is only shaded, not tinted.
                let h8 = unorm(h);
                row[i..i + 4].copy_from_slice(&[h8, h8, h8, unorm(mask)]);
            }
        });
    rgba
}

/// Draw each strand's centre towards its clump's centre by `amount * CLUMP_PULL` of the way,
/// and its height towards its clump's mean. Clump centres lie one anywhere in each of
/// `clumps × clumps` cells tiling the texture (wrapping); a strand belongs to the nearest, so
/// clumps are irregular cells of their own, not a visible grid. Returns how many cells a strand
/// moved at most along either axis (rounded up): a strand within reach of a texel then lies
/// in its `(1 + reach)`-cell neighbourhood.
fn gather_into_clumps(strands: &mut [Strand], cells: u32, seed: u32, amount: f32) -> i64 {
    let clumps = ((cells as f32 / CLUMP_STRANDS as f32).round() as u32).max(1);
    let side = cells as f32 / clumps as f32; // a clump cell's side, in strand cells
    let salt = 0xC1u32 << 16;
    let centres: Vec<(f32, f32)> = (0..clumps * clumps)
        .map(|k| {
            (
                ((k % clumps) as f32 + hash(seed, k, salt + 1)) * side,
                ((k / clumps) as f32 + hash(seed, k, salt + 2)) * side,
            )
        })
        .collect();
    // The nearest clump centre to a strand (wrapping), and the way to it.
    let nearest = |p: (f32, f32)| {
        let cell = |v: f32| ((v / side).floor() as i64).clamp(0, clumps as i64 - 1);
        let (kx, ky) = (cell(p.0), cell(p.1));
        let mut best = (f32::INFINITY, 0usize, (0.0, 0.0));
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (nx, ny) = (kx + dx, ky + dy);
                let w = (nx.rem_euclid(clumps as i64), ny.rem_euclid(clumps as i64));
                let k = (w.1 * clumps as i64 + w.0) as usize;
                let c = centres[k];
                let to = (
                    c.0 + (nx - w.0) as f32 * side - p.0,
                    c.1 + (ny - w.1) as f32 * side - p.1,
                );
                let d = to.0.hypot(to.1);
                if d < best.0 {
                    best = (d, k, to);
                }
            }
        }
        (best.1, best.2)
    };
    let owners: Vec<(usize, (f32, f32))> = strands.par_iter().map(|s| nearest(s.centre)).collect();
    let mut sums = vec![(0.0f32, 0u32); centres.len()];
    for (s, &(k, _)) in strands.iter().zip(&owners) {
        sums[k] = (sums[k].0 + s.height, sums[k].1 + 1);
    }
    let pull = amount * CLUMP_PULL;
    let mut moved = 0.0f32;
    for (s, &(k, to)) in strands.iter_mut().zip(&owners) {
        s.centre = (s.centre.0 + pull * to.0, s.centre.1 + pull * to.1);
        moved = moved.max(pull * to.0.abs()).max(pull * to.1.abs());
        let mean = sums[k].0 / sums[k].1 as f32;
        s.height += amount * CLUMP_HEIGHT_PULL * (mean - s.height);
    }
    moved.ceil() as i64
}

fn unorm(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pearson autocorrelation of the height channel (R) at a lag of `lag` texels, along x
    /// and y together (wrapping: the texture tiles).
    fn autocorrelation(t: &NoiseTexture, lag: u32) -> f64 {
        let s = t.size;
        let h = |x: u32, y: u32| t.texel(x % s, y % s)[0] as f64;
        let n = (s * s) as f64;
        let mean = (0..s * s).map(|i| h(i % s, i / s)).sum::<f64>() / n;
        let var = (0..s * s)
            .map(|i| (h(i % s, i / s) - mean).powi(2))
            .sum::<f64>()
            / n;
        let cov = (0..s * s)
            .map(|i| {
                let (x, y) = (i % s, i / s);
                let d = h(x, y) - mean;
                d * (h(x + lag, y) - mean) + d * (h(x, y + lag) - mean)
            })
            .sum::<f64>()
            / (2.0 * n);
        cov / var
    }

    /// The autocorrelation averaged over lags of one to two strand spacings.
    fn strand_scale_autocorrelation(seed: u32, clump: f32) -> f64 {
        let (size, cells) = (256, 32.0); // 8 texels per strand
        let t = generate(size, cells, seed, clump);
        let lags = [8, 10, 12, 14, 16];
        lags.iter().map(|&l| autocorrelation(&t, l)).sum::<f64>() / lags.len() as f64
    }

    #[test]
    fn clumps_raise_the_autocorrelation_at_the_strand_scale() {
        let plain = strand_scale_autocorrelation(1, 0.0);
        let clumped = strand_scale_autocorrelation(1, 0.8);
        // The control: another seed, no clumps. Seeds alone move the measure far less than
        // the clumps do.
        let others: Vec<f64> = (2..5)
            .map(|seed| strand_scale_autocorrelation(seed, 0.0))
            .collect();
        let seed_gap = others.iter().map(|o| (plain - o).abs()).fold(0.0, f64::max);
        let margin = 0.1;
        eprintln!(
            "autocorrelation: plain {plain:.3}, seeds 2..5 {others:.3?}, clump 0.8 {clumped:.3}"
        );
        assert!(
            clumped > plain + margin,
            "clumps should raise it: {plain:.3} -> {clumped:.3}"
        );
        assert!(
            seed_gap < margin,
            "another seed moved it by {seed_gap:.3}, the clumps' margin {margin}"
        );
    }

    #[test]
    fn the_widened_search_finds_every_moved_strand() {
        // Against a search over every strand (a reach as wide as the texture), for the
        // strongest clump and a few frequencies, clump cells dividing them or not.
        for (cells, seed) in [(8u32, 1u32), (16, 2), (23, 3)] {
            let mut strands: Vec<Strand> = (0..cells * cells)
                .map(|c| Strand {
                    centre: (
                        (c % cells) as f32 + hash(seed, c, 1),
                        (c / cells) as f32 + hash(seed, c, 2),
                    ),
                    height: 0.5,
                })
                .collect();
            let reach = gather_into_clumps(&mut strands, cells, seed, 1.0);
            assert!(
                reach >= 1,
                "the strongest clump moves strands a cell or more"
            );
            let size = cells * 6;
            assert!(
                render(&strands, cells, size, reach) == render(&strands, cells, size, cells as i64),
                "{cells} cells: a texel missed its strand"
            );
            // The control: today's 3x3 search misses moved strands.
            assert!(
                render(&strands, cells, size, 0) != render(&strands, cells, size, cells as i64)
            );
        }
    }

    #[test]
    fn clumped_strands_still_taper() {
        let plain = generate(128, 16.0, 4, 0.0);
        let clumped = generate(128, 16.0, 4, 0.8);
        assert_ne!(plain, clumped, "the clump changes the texture");
        // Every strand still peaks at its centre (mask = h) and falls off: the taper is per
        // strand.
        let peaks = |t: &NoiseTexture| {
            t.rgba
                .chunks(4)
                .filter(|p| p[0] > 0 && p[3] as i32 >= p[0] as i32 - 8)
                .count()
        };
        let outer = clumped
            .rgba
            .chunks(4)
            .filter(|p| p[0] > 0 && (p[3] as f32) < p[0] as f32 * 0.5)
            .count();
        assert!(peaks(&clumped) > 0 && outer > peaks(&clumped));
        for p in clumped.rgba.chunks(4) {
            assert!(p[3] <= p[0] && p[0] == p[1] && p[1] == p[2], "{p:?}");
        }
    }
}
