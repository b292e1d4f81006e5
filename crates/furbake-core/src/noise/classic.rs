//! `classic`: the technique's per-texel noise map, value noise made tileable by sampling it on a
//! 4D torus, then equalised so `n` is uniform in [0, 1] (the fraction of texels that survive a
//! cut at `n` is then exactly `1 - n`, which keeps density predictable across seeds).

use std::f64::consts::TAU;

use noise::{NoiseFn, Value};
use rayon::prelude::*;

use super::texture::NoiseTexture;

pub fn generate(size: u32, frequency: f32, seed: u32) -> NoiseTexture {
    let field = Value::new(seed);
    // A circle of circumference `frequency` lattice units per axis: one noise cell per
    // `size / frequency` texels, and the texture wraps exactly.
    let radius = frequency as f64 / TAU;
    // Texels are independent: sampled in parallel, in order.
    let mut values: Vec<(f64, u32)> = (0..size * size)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % size, i / size);
            let (u, v) = (x as f64 / size as f64 * TAU, y as f64 / size as f64 * TAU);
            let p = [
                radius * u.cos(),
                radius * u.sin(),
                radius * v.cos(),
                radius * v.sin(),
            ];
            (field.get(p), i)
        })
        .collect();
    // Equalise by rank; ties broken by texel index so the result is deterministic.
    values.par_sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut rgba = vec![0u8; (size * size * 4) as usize];
    let last = (values.len() - 1).max(1) as f64;
    for (rank, &(_, texel)) in values.iter().enumerate() {
        let n = (rank as f64 / last * 255.0).round() as u8;
        let i = texel as usize * 4;
        rgba[i..i + 4].copy_from_slice(&[n, n, n, n]);
    }
    NoiseTexture { size, rgba }
}
