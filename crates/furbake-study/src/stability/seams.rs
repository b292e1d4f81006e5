//! 4. Hard edges, UV seams and soups: the largest gap between shell vertices that share a
//!    skin position, for furbake's bake and for the naive extrusion along `NORMAL`.

use furbake_core::{demo, mesh::Mesh, params::Length, BakeParams};
use glam::Vec3;

use super::{Context, SweepOutput};
use crate::csv::{Record, Table};
use crate::plot::{Figure, Panel, Series};
use crate::scene;

pub const SHELLS: u32 = 16;
/// Fur length over the bounding-box diagonal.
pub const LENGTH_REL: f32 = 0.05;

#[derive(Debug, Clone)]
pub struct SeamRow {
    pub mesh: String,
    pub layer: f32,
    /// Largest change, from the skin to this shell, of the separation of two vertices whose
    /// skin positions coincide (to 1e-5 of the diagonal), over the fur length: 0 when the
    /// shells do not tear.
    pub gap_furbake: f32,
    /// The same if the shells were extruded along the shading normal (the naive way).
    pub gap_naive: f32,
    /// Position groups with more than one vertex (seams, hard edges, soup corners).
    pub split_groups: usize,
}

impl Record for SeamRow {
    const COLUMNS: &'static [&'static str] = &[
        "mesh",
        "layer",
        "gap_furbake_over_length",
        "gap_naive_over_length",
        "split_groups",
    ];
    fn fields(&self) -> Vec<String> {
        vec![
            self.mesh.clone(),
            self.layer.to_string(),
            format!("{:e}", self.gap_furbake),
            format!("{:.6}", self.gap_naive),
            self.split_groups.to_string(),
        ]
    }
}

/// A triangle soup: every triangle its own three vertices, faceted normals.
pub fn soup(mesh: &Mesh) -> Mesh {
    let mut out = Mesh {
        name: format!("{}_soup", mesh.name),
        ..Mesh::default()
    };
    let (mut normals, mut uvs) = (Vec::new(), Vec::new());
    let src_uvs = mesh.uvs.as_ref();
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|i| mesh.positions[t[i] as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        for i in 0..3 {
            out.indices.push(out.positions.len() as u32);
            out.positions.push(p[i]);
            normals.push(n);
            uvs.push(src_uvs.map_or(glam::Vec2::ZERO, |u| u[t[i] as usize]));
        }
    }
    out.normals = Some(normals);
    out.uvs = Some(uvs);
    out
}

/// Bakes each mesh and measures the largest gap per shell between vertices that share a skin
/// position, for furbake's bake and for the naive extrusion along `NORMAL`.
pub fn seam_sweep(meshes: &[(String, Mesh)], shells: u32) -> anyhow::Result<Vec<SeamRow>> {
    let mut rows = Vec::new();
    for (name, mesh) in meshes {
        let params = BakeParams {
            shells: furbake_core::Shells::Fixed(shells),
            length: Length::Relative(LENGTH_REL),
            max_output_bytes: u64::MAX,
            ..BakeParams::default()
        };
        let b = scene::bake_mesh(mesh, &params)?.view;
        let v = b.extras.base_vertex_count as usize;
        let len = b.extras.length;
        // Skin vertices that share a position, up to 1e-5 of the diagonal (seams of
        // procedural meshes differ in the last bits).
        let (lo, hi) = b.bounds();
        let q = (hi - lo).length() * 1e-5;
        let mut groups: std::collections::HashMap<[i64; 3], Vec<usize>> = Default::default();
        for i in 0..v {
            let key = b.positions[i].map(|c| (c / q).round() as i64);
            groups.entry(key).or_default().push(i);
        }
        let split: Vec<Vec<usize>> = groups.into_values().filter(|g| g.len() > 1).collect();
        for k in 0..=shells as usize {
            let layer = k as f32 / shells as f32;
            let (mut gap, mut naive) = (0.0f32, 0.0f32);
            let p = |k: usize, i: usize| Vec3::from(b.positions[k * v + i]);
            let nrm = |i: usize| Vec3::from(b.normals[i]);
            for g in &split {
                let i = g[0];
                for &j in &g[1..] {
                    // How far the pair drifts apart from its skin separation.
                    let skin = p(0, j) - p(0, i);
                    gap = gap.max((p(k, j) - p(k, i) - skin).length());
                    let (ni, nj) = (
                        p(0, i) + nrm(i) * len * layer,
                        p(0, j) + nrm(j) * len * layer,
                    );
                    naive = naive.max((nj - ni - skin).length());
                }
            }
            rows.push(SeamRow {
                mesh: name.clone(),
                layer,
                gap_furbake: gap / len,
                gap_naive: naive / len,
                split_groups: split.len(),
            });
        }
    }
    Ok(rows)
}

/// The meshes of the sweep: a hard-edged cube, a UV sphere, its soup, a torus and, when
/// given, the Fox.
pub fn meshes(ctx: &Context) -> Vec<(String, Mesh)> {
    let mut meshes = vec![
        ("cube".to_string(), demo::cube(0.5)),
        ("sphere".to_string(), demo::sphere(1.0, 32, 16)),
        ("sphere_soup".to_string(), soup(&demo::sphere(1.0, 32, 16))),
        ("torus".to_string(), demo::torus(1.0, 0.3, 32, 12)),
    ];
    if let Some(f) = &ctx.fox {
        meshes.push((f.name.clone(), f.mesh.clone()));
    }
    meshes
}

pub fn figure(rows: &[SeamRow]) -> Figure {
    let mut p = Panel {
        title: "largest gap between shell vertices sharing a skin position".into(),
        x_label: "layer".into(),
        y_label: "gap / fur length".into(),
        ..Panel::default()
    };
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.mesh.as_str()) {
            names.push(&r.mesh);
        }
    }
    for (i, name) in names.iter().enumerate() {
        let sel: Vec<&SeamRow> = rows.iter().filter(|r| r.mesh == *name).collect();
        // The naive extrusion dashed, furbake's solid.
        for (what, naive) in [
            ("along NORMAL (naive)", true),
            ("furbake (_FUR_DIRECTION)", false),
        ] {
            let gap = |r: &SeamRow| if naive { r.gap_naive } else { r.gap_furbake };
            p.series.push(Series {
                label: format!("{name}: {what}"),
                points: sel
                    .iter()
                    .map(|r| (r.layer as f64, gap(r) as f64))
                    .collect(),
                colour: i,
                dashed: naive,
            });
        }
    }
    Figure {
        title: format!(
            "4. Hard edges, UV seams, soups ({SHELLS} shells, fur {:.0} % of the diagonal)",
            LENGTH_REL * 100.0
        ),
        panels: vec![p],
        cols: 1,
    }
}

pub fn run(ctx: &Context) -> anyhow::Result<SweepOutput> {
    let rows = seam_sweep(&meshes(ctx), SHELLS)?;
    Ok(SweepOutput {
        stem: "stability_seams",
        table: Table::of(&rows),
        figure: Some(figure(&rows)),
        markdown: None,
        note: None,
    })
}
