//! 2. Fur longer than the curvature radius: flipped shell triangles as the fur outgrows a
//!    concave radius (`furbake_core::bake::curvature`).

use furbake_core::{bake, demo};

use super::{Context, SweepOutput};
use crate::csv::{self, Record, Table};
use crate::plot::{Figure, Panel, Series};
use crate::scene::Scene;

/// The torus' fur lengths, over its concave radius.
pub const TORUS_RATIOS: [f32; 13] = [
    0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5, 2.0, 3.0,
];
/// Another mesh's fur lengths, over its bounding-box diagonal.
pub const MESH_RATIOS: [f32; 10] = [0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3];
/// The torus' concave radius at the inner equator (`major - minor`).
pub const TORUS_CONCAVE_RADIUS: f32 = 0.7;
pub const SHELLS: u32 = 32;

#[derive(Debug, Clone)]
pub struct CurvatureRow {
    pub mesh: String,
    /// Fur length over the mesh's tightest concave radius (the torus' `major - minor`), or
    /// over the bounding-box diagonal for another mesh.
    pub length_ratio: f32,
    pub length: f32,
    pub shells: u32,
    pub tip_flipped_fraction: f32,
    pub shells_with_flips: u32,
    pub first_shell: Option<u32>,
    pub inversion_length: Option<f32>,
}

impl Record for CurvatureRow {
    const COLUMNS: &'static [&'static str] = &[
        "mesh",
        "length_ratio",
        "length",
        "shells",
        "tip_flipped_fraction",
        "shells_with_flips",
        "first_shell",
        "inversion_length",
    ];
    fn fields(&self) -> Vec<String> {
        vec![
            self.mesh.clone(),
            self.length_ratio.to_string(),
            format!("{:.6}", self.length),
            self.shells.to_string(),
            format!("{:.6}", self.tip_flipped_fraction),
            self.shells_with_flips.to_string(),
            csv::opt(self.first_shell, |s| s.to_string()),
            csv::opt(self.inversion_length, |s| format!("{s:.6}")),
        ]
    }
}

/// The torus (`major` 1, `minor` 0.3: concave radius 0.7 at the inner equator) and, when given,
/// another mesh, over a sweep of fur lengths.
pub fn curvature_sweep(extra: Option<&Scene>, shells: u32) -> anyhow::Result<Vec<CurvatureRow>> {
    let mut rows = Vec::new();
    let torus = furbake_core::prepare::prepare(
        demo::torus(1.0, 0.3, 96, 32),
        Default::default(),
        None,
        "torus",
    )?;
    for ratio in TORUS_RATIOS {
        let length = TORUS_CONCAVE_RADIUS * ratio;
        let r = bake::curvature::fold_report(&torus, length, shells);
        rows.push(row("torus", ratio, length, shells, &r));
    }
    if let Some(sc) = extra {
        let p = furbake_core::prepare::prepare(sc.mesh.clone(), sc.params.uv, None, &sc.name)?;
        let diag = p.mesh.diagonal();
        for ratio in MESH_RATIOS {
            let r = bake::curvature::fold_report(&p, diag * ratio, shells);
            rows.push(row(&sc.name, ratio, diag * ratio, shells, &r));
        }
    }
    Ok(rows)
}

fn row(
    mesh: &str,
    ratio: f32,
    length: f32,
    shells: u32,
    r: &bake::curvature::FoldReport,
) -> CurvatureRow {
    CurvatureRow {
        mesh: mesh.into(),
        length_ratio: ratio,
        length,
        shells,
        tip_flipped_fraction: r.tip_fraction(),
        shells_with_flips: r.flipped.iter().filter(|&&f| f > 0).count() as u32,
        first_shell: r.worst.map(|w| w.first_shell),
        inversion_length: r.worst.map(|w| w.inversion_length),
    }
}

pub fn figure(rows: &[CurvatureRow]) -> Figure {
    let mut meshes: Vec<&str> = Vec::new();
    for r in rows {
        if !meshes.contains(&r.mesh.as_str()) {
            meshes.push(&r.mesh);
        }
    }
    let panels = meshes
        .into_iter()
        .map(|mesh| {
            let pts: Vec<&CurvatureRow> = rows.iter().filter(|r| r.mesh == mesh).collect();
            let shells = pts[0].shells;
            let x_label = if mesh == "torus" {
                format!("fur length / concave radius (major − minor = {TORUS_CONCAVE_RADIUS})")
            } else {
                "fur length / bounding-box diagonal".into()
            };
            Panel {
                title: format!("{mesh}: flipped triangles ({shells} shells)"),
                x_label,
                y_label: "fraction of triangles".into(),
                series: vec![
                    Series {
                        label: "flipped in the outermost shell".into(),
                        points: pts
                            .iter()
                            .map(|r| (r.length_ratio as f64, r.tip_flipped_fraction as f64))
                            .collect(),
                        colour: 1,
                        dashed: false,
                    },
                    Series {
                        label: format!("shells with a flip / {shells}"),
                        points: pts
                            .iter()
                            .map(|r| {
                                (
                                    r.length_ratio as f64,
                                    r.shells_with_flips as f64 / r.shells as f64,
                                )
                            })
                            .collect(),
                        colour: 0,
                        dashed: true,
                    },
                ],
                ..Panel::default()
            }
        })
        .collect();
    Figure {
        title: "2. Fur longer than the concave radius".into(),
        panels,
        cols: 2,
    }
}

pub fn run(ctx: &Context) -> anyhow::Result<SweepOutput> {
    let rows = curvature_sweep(ctx.fox.as_ref(), SHELLS)?;
    Ok(SweepOutput {
        stem: "stability_curvature",
        table: Table::of(&rows),
        figure: Some(figure(&rows)),
        markdown: None,
        note: None,
    })
}
