//! `--budget SIZE`: the most shells whose output fits SIZE bytes. Entry point: [`fit`], on one
//! [`Prepared`] bake (the load and preparation run once).
//!
//! A file's bytes are close to affine in the shell count for a fixed input, so a few bakes in
//! memory (sized by `write::output_bytes`, nothing written) suffice: 1 shell (the least
//! possible; over the budget it is refused), then a count predicted from the first bake's fur
//! bytes per shell, then secant predictions through the measured counts nearest the budget, each
//! bounded by the counts known to fit and not to fit, until a count fits and the next is
//! measured over the budget. Sizes are not monotonic in the count (a power of two compresses
//! better than its neighbours), so the next power of two is tried too when it could fit.

use std::path::Path;

use crate::error::{Error, Result};
use crate::format::MAX_SHELLS;
use crate::pipeline::{Baked, Prepared, Progress, Stage};
use crate::{byte_size, write};

/// Bakes guided by the secant before the search halves what is left between a count that
/// fits and one that does not (a bound on the bakes however the sizes bend).
const SECANT_BAKES: usize = 5;

/// A power of two is tried above the count found when the trend through the other counts puts
/// it under this many budgets. With `--compress`, a power of two is much smaller than its
/// neighbours (presumably as its layer heights are exact binary fractions, which delta-encode
/// well): on the demo at `--quantize --compress` with a 64 px noise, 32 shells write 1.39 MB
/// where 31 write 1.63 MB (the trend puts 32 at 1.66 MB), and 256 write 5.96 MB, 192 6.59 MB.
const POWER_OF_TWO_REACH: f64 = 1.25;

/// What [`fit`] chose.
pub struct Choice {
    /// The bake at the chosen count, ready to write.
    pub baked: Baked,
    pub shells: u32,
    /// The bytes it writes ([`write::output_bytes`]).
    pub bytes: u64,
    /// Every count baked and its bytes, in the order baked.
    pub measured: Vec<(u32, u64)>,
}

/// The encoding flags `params` bake with, as the command line spells them.
pub fn encoding(params: &crate::params::BakeParams) -> &'static str {
    match (params.quantize, params.compress) {
        (true, true) => "--quantize --compress",
        (true, false) => "--quantize",
        (false, true) => "--compress",
        (false, false) => "float, uncompressed",
    }
}

/// Records a trial bake's warnings and notes (only the chosen bake's are told), and passes
/// its stages on so a progress bar moves.
struct Trial<'a> {
    outer: &'a mut dyn Progress,
    warnings: Vec<String>,
    notes: Vec<String>,
}

impl Progress for Trial<'_> {
    fn stage(&mut self, stage: Stage) {
        self.outer.stage(stage)
    }
    fn warning(&mut self, message: &str) {
        self.warnings.push(message.into())
    }
    fn note(&mut self, message: &str) {
        self.notes.push(message.into())
    }
}

/// Bake `prepared` at the most shells (1..=256) whose output at `output` (GLB, or a `.gltf` and
/// its files) is at most `budget` bytes, with the encoding its parameters ask for. Refuses,
/// naming the budget and the smallest size possible, when 1 shell does not fit.
pub fn fit(
    prepared: &Prepared,
    budget: u64,
    output: &Path,
    progress: &mut dyn Progress,
) -> Result<Choice> {
    let mut measured: Vec<(u32, u64)> = Vec::new();
    // The best count known to fit, its bake and what it told.
    let mut best: Option<(Baked, Vec<String>, Vec<String>)> = None;
    // The noise texture's bytes: the same at every shell count.
    let mut noise_bytes = 0u64;
    let mut bake = |n: u32,
                    measured: &mut Vec<(u32, u64)>,
                    best: &mut Option<(Baked, Vec<String>, Vec<String>)>,
                    progress: &mut dyn Progress|
     -> Result<u64> {
        let mut trial = Trial {
            outer: progress,
            warnings: Vec::new(),
            notes: Vec::new(),
        };
        let baked = prepared.bake(n, &mut trial)?;
        let bytes = write::output_bytes(output, &baked.scene)?;
        noise_bytes = baked.scene.noise_png.len() as u64;
        measured.push((n, bytes));
        if bytes <= budget && best.as_ref().is_none_or(|b| b.0.scene.extras.shells < n) {
            *best = Some((baked, trial.warnings, trial.notes));
        }
        Ok(bytes)
    };

    let one = bake(1, &mut measured, &mut best, progress)?;
    if one > budget {
        // On a small input the noise texture is most of the file: say so, and what shrinks it.
        let noise = if 2 * noise_bytes > one {
            format!(
                "; its noise texture alone is {}: a smaller one (--noise-size, fewer texels per \
                 strand; or --noise-frequency, fewer strands before the texture repeats) leaves \
                 room for the fur",
                byte_size::show(noise_bytes)
            )
        } else {
            String::new()
        };
        return Err(Error::Refused {
            path: output.into(),
            message: format!(
                "--budget {} ({budget} bytes) is under the smallest output possible: 1 shell, {}, is {} ({one} bytes){noise}",
                byte_size::show(budget),
                encoding(prepared.params()),
                byte_size::show(one),
            ),
        });
    }
    // Counts known to fit (lo) and not to (hi; MAX_SHELLS + 1 until one is measured).
    let (mut lo, mut hi) = (1u32, MAX_SHELLS + 1);
    // The first guess: every further shell costs what the first's fur did.
    let first_fur: usize = best.as_ref().map_or(1, |b| {
        b.0.scene
            .furs
            .iter()
            .map(|f| f.asset.compressed_len())
            .sum()
    });
    let mut slope = (first_fur as f64).max(1.0);
    loop {
        while hi > lo + 1 {
            // Halving needs a count known not to fit; above the last fitting one it would
            // bake 148 shells to place 41.
            let n = if measured.len() < SECANT_BAKES || hi > MAX_SHELLS {
                let f_lo = size_at(&measured, lo);
                let guess = lo as f64 + (budget - f_lo) as f64 / slope;
                (guess.floor() as i64).clamp(lo as i64 + 1, hi as i64 - 1) as u32
            } else {
                lo + (hi - lo) / 2
            };
            if bake(n, &mut measured, &mut best, progress)? <= budget {
                lo = n;
            } else {
                hi = n;
            }
            slope = secant(&measured, budget).unwrap_or(slope);
        }
        // `lo` fits and `lo + 1` does not; a power of two above may still (see POWER_OF_TWO_REACH).
        let p = (lo + 1).next_power_of_two();
        let trend = size_at(&measured, lo) as f64 + slope * (p - lo) as f64;
        if p > MAX_SHELLS
            || measured.iter().any(|m| m.0 == p)
            || trend > budget as f64 * POWER_OF_TWO_REACH
        {
            break;
        }
        if bake(p, &mut measured, &mut best, progress)? > budget {
            break;
        }
        lo = p;
        hi = measured
            .iter()
            .filter(|m| m.0 > p && m.1 > budget)
            .map(|m| m.0)
            .min()
            .unwrap_or(MAX_SHELLS + 1);
    }
    let (baked, warnings, notes) = best.expect("1 shell fits");
    for w in &warnings {
        progress.warning(w);
    }
    for n in &notes {
        progress.note(n);
    }
    Ok(Choice {
        shells: lo,
        bytes: size_at(&measured, lo),
        baked,
        measured,
    })
}

fn size_at(measured: &[(u32, u64)], n: u32) -> u64 {
    measured
        .iter()
        .find(|m| m.0 == n)
        .expect("a measured count")
        .1
}

/// Bytes per shell between the two measured counts whose sizes lie nearest `budget`.
fn secant(measured: &[(u32, u64)], budget: u64) -> Option<f64> {
    let mut by_distance = measured.to_vec();
    by_distance.sort_by_key(|m| m.1.abs_diff(budget));
    let (a, b) = (by_distance.first()?, by_distance.get(1)?);
    let slope = (b.1 as f64 - a.1 as f64) / (b.0 as f64 - a.0 as f64);
    (slope > 0.0).then_some(slope)
}

impl Choice {
    /// The report: "budget 500 KB: 12 shells, --quantize --compress, 487 KB; the study's
    /// sphere at 12 shells: FLIP …".
    pub fn describe(&self, budget: u64) -> String {
        let fins = self.baked.scene.furs[0].asset.layout.fins > 0;
        format!(
            "budget {}: {} shell{}, {}, {} ({} bytes; {} bakes measured); {}",
            byte_size::show(budget),
            self.shells,
            if self.shells == 1 { "" } else { "s" },
            encoding_of(&self.baked),
            byte_size::show(self.bytes),
            self.bytes,
            self.measured.len(),
            crate::bake::flip_chart::describe(self.shells, fins),
        )
    }
}

/// The encoding a bake has, as the command line spells it.
fn encoding_of(baked: &Baked) -> &'static str {
    let asset = &baked.scene.furs[0].asset;
    encoding(&crate::params::BakeParams {
        quantize: asset.quantization.is_some(),
        compress: asset.compression.is_some(),
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{BakeParams, Shells};
    use crate::pipeline::{prepare, Input, Silent};

    fn lean() -> BakeParams {
        BakeParams {
            shells: Shells::Fixed(1),
            noise_size: Some(64),
            noise_frequency: 8.0,
            quantize: true,
            compress: true,
            ..BakeParams::default()
        }
    }

    /// The chosen count fits and one more does not, in a few bakes.
    #[test]
    fn the_chosen_count_fits_and_one_more_would_not() {
        let out = Path::new("demo.glb");
        let prepared = prepare(Input::Demo, &lean(), &mut Silent).unwrap();
        let size = |n| {
            let b = prepared.bake(n, &mut Silent).unwrap();
            write::output_bytes(out, &b.scene).unwrap()
        };
        let (f1, f40) = (size(1), size(40));
        for budget in [f1 + (f40 - f1) / 3, f40 - 1, f40 + 7] {
            let c = fit(&prepared, budget, out, &mut Silent).unwrap();
            assert!(c.bytes <= budget, "{budget}: {} bytes", c.bytes);
            assert_eq!(c.bytes, size(c.shells));
            assert_eq!(c.baked.scene.extras.shells, c.shells);
            assert!(size(c.shells + 1) > budget, "{budget}: {} shells", c.shells);
            // A few bakes, most under the chosen count (not a bisection of 8).
            assert!(c.measured.len() <= 6, "{:?}", c.measured);
            assert!(c.baked.scene.furs[0].asset.compression.is_some());
        }
    }

    /// A power of two compresses better than its neighbours: where 32 fits and 31 does not,
    /// 32 is chosen.
    #[test]
    fn a_power_of_two_that_fits_above_counts_that_do_not_is_found() {
        let out = Path::new("demo.glb");
        let prepared = prepare(Input::Demo, &lean(), &mut Silent).unwrap();
        let size = |n| {
            let b = prepared.bake(n, &mut Silent).unwrap();
            write::output_bytes(out, &b.scene).unwrap()
        };
        let (f31, f32) = (size(31), size(32));
        assert!(
            f31 > f32,
            "the premise: 31 shells ({f31}) are larger than 32 ({f32})"
        );
        let c = fit(&prepared, f32, out, &mut Silent).unwrap();
        assert_eq!((c.shells, c.bytes), (32, f32), "{:?}", c.measured);
    }

    #[test]
    fn a_budget_that_takes_every_shell_gets_256() {
        let out = Path::new("demo.glb");
        let prepared = prepare(Input::Demo, &lean(), &mut Silent).unwrap();
        let c = fit(&prepared, u64::MAX / 2, out, &mut Silent).unwrap();
        assert_eq!(c.shells, MAX_SHELLS);
    }

    #[test]
    fn a_budget_under_one_shell_is_refused_with_the_smallest_size() {
        let out = Path::new("out/demo.glb");
        let prepared = prepare(Input::Demo, &lean(), &mut Silent).unwrap();
        let one = write::output_bytes(out, &prepared.bake(1, &mut Silent).unwrap().scene).unwrap();
        let e = fit(&prepared, one - 1, out, &mut Silent)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("out/demo.glb")
                && e.contains(&format!("({} bytes)", one - 1))
                && e.contains(&format!("({one} bytes)"))
                && e.contains("--quantize --compress"),
            "{e}"
        );
        assert!(fit(&prepared, one, out, &mut Silent).is_ok());
    }
}
