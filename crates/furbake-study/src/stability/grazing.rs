//! 1. Grazing views: error against the reference as the view angle goes to 90 degrees.

use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Gpu, Offscreen};
use glam::Vec3;

use super::{Context, SweepOutput};
use crate::csv::{Record, Table};
use crate::metrics::{self, ImageError};
use crate::plot::{Figure, Panel, Series};
use crate::scene::{self, Scene};

pub const ANGLES: [f32; 10] = [0.0, 30.0, 50.0, 60.0, 70.0, 75.0, 80.0, 84.0, 87.0, 89.0];
pub const SHELLS: [u32; 3] = [8, 32, 128];
pub const REFERENCE_SHELLS: u32 = 1024;

#[derive(Debug, Clone)]
pub struct GrazingRow {
    pub angle_deg: f32,
    pub shells: u32,
    pub fins: bool,
    pub error: ImageError,
}

impl Record for GrazingRow {
    const COLUMNS: &'static [&'static str] = &["angle_deg", "shells", "fins", "dssim", "rmse"];
    fn fields(&self) -> Vec<String> {
        vec![
            self.angle_deg.to_string(),
            self.shells.to_string(),
            self.fins.to_string(),
            format!("{:.6}", self.error.dssim),
            format!("{:.6}", self.error.rmse),
        ]
    }
}

/// Renders the sphere's grazing close-up at each angle from the normal, for each shell count,
/// against the `reference_shells` instanced reference at the same angle.
pub fn grazing_sweep(
    gpu: Gpu,
    scene: &Scene,
    angles: &[f32],
    shells: &[u32],
    reference_shells: u32,
    size: u32,
) -> anyhow::Result<Vec<GrazingRow>> {
    let largest = *shells.iter().max().unwrap_or(&1);
    let base = scene::bake_scene(scene, largest, false)?;
    let (pos, dirs) = scene::base_vertices(&base.view);
    let s0 = scene::settings(
        &base.view,
        furbake_viewer::ViewSettings::for_mesh(&base.view).camera,
    );
    // The surface point most facing the default camera, as in the chart's grazing view.
    let w = (s0.camera.eye() - s0.camera.target).normalize();
    let i = (0..pos.len())
        .max_by(|&a, &b| dirs[a].dot(w).total_cmp(&dirs[b].dot(w)))
        .unwrap_or(0);
    let (lo, hi) = base.view.bounds();
    let radius = (hi - lo).length() * 0.5;
    let cams: Vec<_> = angles
        .iter()
        .map(|&a| scene::grazing_camera(pos[i], dirs[i], Vec3::Y, a, 0.35 * radius))
        .collect();
    let still = FrameMotion::default();
    let reference = scene::reference_mesh(&base.view, reference_shells);
    let mut off = Offscreen::new(gpu, &reference, size, size, BlendMode::Blend)?;
    let refs: Vec<_> = cams
        .iter()
        .map(|c| {
            off.render(&scene::settings(&reference, *c), &still, FurDraw::Instanced)
                .map(|r| r.0)
        })
        .collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for fins in [false, true] {
        for &n in shells {
            let b = scene::bake_scene(scene, n, fins)?;
            off.mesh = off.renderer.upload(&off.gpu, &b.view)?;
            for (ci, c) in cams.iter().enumerate() {
                let s = scene::settings(&b.view, *c);
                let (img, _) = off.render(&s, &still, FurDraw::Merged)?;
                rows.push(GrazingRow {
                    angle_deg: angles[ci],
                    shells: n,
                    fins,
                    error: metrics::compare(
                        &img,
                        &refs[ci],
                        metrics::background_srgb(s.clear_colour),
                    ),
                });
            }
        }
    }
    Ok(rows)
}

pub fn figure(rows: &[GrazingRow], reference_shells: u32) -> Figure {
    let mut counts: Vec<u32> = rows.iter().map(|r| r.shells).collect();
    counts.sort();
    counts.dedup();
    let mut panel = Panel {
        title: "sphere close-up: error vs view angle from the normal".into(),
        x_label: "view angle from the surface normal (degrees)".into(),
        y_label: format!("1 − SSIM vs {reference_shells}-shell reference"),
        ..Panel::default()
    };
    for (i, &n) in counts.iter().enumerate() {
        for fins in [false, true] {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.shells == n && r.fins == fins)
                .map(|r| (r.angle_deg as f64, r.error.dssim as f64))
                .collect();
            if !pts.is_empty() {
                panel.series.push(Series {
                    label: format!("{n} shells{}", if fins { " + fins" } else { "" }),
                    points: pts,
                    colour: i,
                    dashed: fins,
                });
            }
        }
    }
    Figure {
        title: "1. Grazing views (fins weighted towards the silhouette)".into(),
        panels: vec![panel],
        cols: 1,
    }
}

pub fn run(ctx: &Context) -> anyhow::Result<SweepOutput> {
    let rows = grazing_sweep(
        Gpu::headless()?,
        &scene::sphere_scene(),
        &ANGLES,
        &SHELLS,
        REFERENCE_SHELLS,
        ctx.size.min(160),
    )?;
    Ok(SweepOutput {
        stem: "stability_grazing",
        table: Table::of(&rows),
        figure: Some(figure(&rows, REFERENCE_SHELLS)),
        markdown: None,
        note: None,
    })
}
