//! `strands`: cellular noise of round strands. The texture is divided into `cells × cells`
//! (wrapping) cells, each holding one strand at a jittered centre with its own height; strand heights are also modulated by low-frequency Perlin noise (tileable, 4D torus)
//! so that fur grows in clumps of similar length. Channel layout in FORMAT.md.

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

struct Strand {
    centre: (f32, f32),
    height: f32,
}

pub fn generate(size: u32, frequency: f32, seed: u32) -> NoiseTexture {
    let cells = (frequency.round() as u32).clamp(1, size);
    let clumps = Perlin::new(seed ^ 0x5EED);
    let clump_radius = 4.0 / TAU; // four clumps across the texture
                                  // Strands and texels are each independent of the others: computed in parallel, in order.
    let strands: Vec<Strand> = (0..cells * cells)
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
                for dy in -1..=1 {
                    for dx in -1..=1 {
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
                let (d, s) = best.expect("3x3 neighbourhood is never empty");
                let dist = (d / STRAND_RADIUS).min(1.0);
                let h = if dist < 1.0 { s.height } else { 0.0 };
                let mask = h * (1.0 - dist);
                let i = x as usize * 4;
                // Grey RGB (the height) so a stock viewer's base colour is only shaded, not tinted.
                let h8 = unorm(h);
                row[i..i + 4].copy_from_slice(&[h8, h8, h8, unorm(mask)]);
            }
        });
    NoiseTexture { size, rgba }
}

fn unorm(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}
