//! The sweeps where shells fail (docs/study.md "Stability"), one file each. Every sweep
//! returns its rows as a [`Table`] and its figure (or a Markdown table); [`run_all`] writes
//! them all the same way, and each sweep has a regression test in `tests/study.rs`.
//!
//! 1. [`grazing`]: error against the reference as the view angle goes to 90 degrees.
//! 2. [`curvature`]: flipped shell triangles as the fur outgrows a concave radius.
//! 3. [`motion`]: tip penetration and strand stretch under huge velocity, gravity and frame
//!    times (the viewer's bounded offset and spring-damper).
//! 4. [`seams`]: the largest gap between shell vertices that share a position.
//! 5. [`degenerate`]: bad input gives a clear error or a finite bake.

pub mod curvature;
pub mod degenerate;
pub mod grazing;
pub mod motion;
pub mod seams;

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use crate::csv::{self, Table};
use crate::plot::Figure;
use crate::scene::Scene;

pub use curvature::{curvature_sweep, CurvatureRow};
pub use degenerate::{degenerate_cases, DegenerateRow};
pub use grazing::{grazing_sweep, GrazingRow};
pub use motion::{motion_point, motion_render_check, motion_sweep, MotionRow};
pub use seams::{seam_sweep, soup, SeamRow};

/// What every sweep may use.
pub struct Context {
    /// Render size (square), pixels; the GPU sweeps cap it at 160.
    pub size: u32,
    /// The shared Fox, when it is there.
    pub fox: Option<Scene>,
}

/// What one sweep writes under the output folder: `STEM.csv`, and `STEM.svg` + `STEM.png`
/// or `STEM.md`.
pub struct SweepOutput {
    pub stem: &'static str,
    pub table: Table,
    pub figure: Option<Figure>,
    pub markdown: Option<String>,
    /// A line for the log (a figure the CSV does not hold).
    pub note: Option<String>,
}

impl SweepOutput {
    pub fn write(&self, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
        let mut written = Vec::new();
        csv::write(
            &out.join(format!("{}.csv", self.stem)),
            &self.table,
            &mut written,
        )?;
        if let Some(f) = &self.figure {
            written.extend(f.write(&out.join(self.stem))?);
        }
        if let Some(md) = &self.markdown {
            let path = out.join(format!("{}.md", self.stem));
            std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;
            written.push(path);
        }
        Ok(written)
    }
}

type Sweep = (&'static str, fn(&Context) -> anyhow::Result<SweepOutput>);

/// Every sweep, in the order of docs/study.md.
pub const SWEEPS: [Sweep; 5] = [
    ("grazing", grazing::run),
    ("curvature", curvature::run),
    ("motion", motion::run),
    ("seam", seams::run),
    ("degenerate", degenerate::run),
];

/// Runs every sweep, writing CSVs and figures under `out`.
pub fn run_all(
    out: &Path,
    ctx: &Context,
    log: &mut dyn FnMut(&str),
) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (name, sweep) in SWEEPS {
        let output = sweep(ctx).with_context(|| format!("the {name} sweep"))?;
        match &output.note {
            Some(note) => log(&format!("{name} sweep done; {note}")),
            None => log(&format!("{name} sweep done")),
        }
        written.extend(output.write(out)?);
    }
    Ok(written)
}
