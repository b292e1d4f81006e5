//! Levels of detail without other vertices: level `k` draws every `2^k`-th shell through its own
//! index list (FORMAT.md, "Levels of detail"). Each shell shows its slab
//! ([`technique::shell_slab`] with the level's own shell count), which already keeps the look;
//! the coverage model here measures what sampling error is left and trims the density by it.

use crate::{format::NoiseKind, noise::NoiseTexture, technique};

// Which shells each level draws is the format's rule (FORMAT.md, "Levels of detail":
// `format::lod_level_shells`).

/// Noise samples the coverage model averages over: (value, strand height, distance).
fn samples(noise: &NoiseTexture) -> Vec<(f32, f32, f32)> {
    let step = ((noise.size * noise.size) as usize / 4096).max(1);
    noise
        .rgba
        .chunks_exact(4)
        .step_by(step)
        .map(|p| {
            let (n, a) = (p[0] as f32 / 255.0, p[3] as f32 / 255.0);
            let dist = if n > 0.0 {
                (1.0 - a / n).clamp(0.0, 1.0)
            } else {
                1.0
            };
            (n, n, dist)
        })
        .collect()
}

/// Average coverage of a pixel looking down through the given layers (a stack of
/// `layers.len()` shells, each showing its slab of a look authored at `reference_shells`, as
/// the viewer draws them, [`technique::shell_slab`]): 1 - Π(1 - α).
fn coverage(
    kind: NoiseKind,
    samples: &[(f32, f32, f32)],
    layers: &[f32],
    density: f32,
    reference_shells: f32,
) -> f64 {
    let count = layers.len() as f32;
    let total: f64 = samples
        .iter()
        .map(|&(n, h, dist)| {
            let through: f64 = layers
                .iter()
                .map(|&l| {
                    let value = match kind {
                        NoiseKind::Classic => n,
                        NoiseKind::Strands => h,
                    };
                    let slab = technique::shell_slab(
                        kind,
                        value,
                        dist,
                        l,
                        density,
                        reference_shells,
                        count,
                    );
                    1.0 - slab.alpha as f64
                })
                .product();
            1.0 - through
        })
        .sum();
    total / samples.len().max(1) as f64
}

/// The density at which `shells` (1-based, of `n`) cover as much as all `n` shells at `density`.
pub fn matched_density(
    kind: NoiseKind,
    noise: &NoiseTexture,
    n: usize,
    shells: &[usize],
    density: f32,
    reference_shells: u32,
) -> f32 {
    let r = reference_shells as f32;
    let s = samples(noise);
    let layer = |k: &usize| *k as f32 / n as f32;
    let all: Vec<f32> = (1..=n).map(|k| layer(&k)).collect();
    let some: Vec<f32> = shells.iter().map(layer).collect();
    let target = coverage(kind, &s, &all, density, r);
    // The slab opacities leave a small error either way: search below and above.
    let (mut lo, mut hi) = (density / 8.0, density * 8.0);
    if coverage(kind, &s, &some, hi, r) < target {
        return hi;
    }
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if coverage(kind, &s, &some, mid, r) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{lod_level_count as level_count, lod_level_shells as level_shells};
    use crate::noise;

    #[test]
    fn levels_halve_the_shells() {
        assert_eq!(level_shells(8, 1), vec![2, 4, 6, 8]);
        assert_eq!(level_shells(8, 0).len(), 8);
        assert_eq!(level_count(32), 4); // 32, 16, 8, 4
        assert_eq!(level_count(4), 1);
    }

    #[test]
    fn slab_opacity_leaves_only_a_small_density_trim() {
        for kind in NoiseKind::ALL {
            let t = noise::generate(kind, 64, 32.0, 1, 0.0).unwrap();
            let s = samples(&t);
            let all: Vec<f32> = (1..=32).map(|k| k as f32 / 32.0).collect();
            let half: Vec<f32> = level_shells(32, 1)
                .iter()
                .map(|&k| k as f32 / 32.0)
                .collect();
            let (a, b) = (
                coverage(kind, &s, &all, 1.0, 32.0),
                coverage(kind, &s, &half, 1.0, 32.0),
            );
            // Without the trim, half the shells already cover within 5 % of all of them.
            assert!((a - b).abs() < 0.05 * a, "{kind:?}: {a} vs {b}");
            let d = matched_density(kind, &t, 32, &level_shells(32, 1), 1.0, 32);
            let b = coverage(kind, &s, &half, d, 32.0);
            assert!((a - b).abs() < 2e-3, "{kind:?}: {a} vs {b} at {d}");
        }
    }
}
