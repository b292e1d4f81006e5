//! 5. Degenerate input: each case bakes to a finite, sound file or is refused with a clear
//!    error. A table rather than a figure.

use furbake_core::{demo, mesh::Mesh, BakeParams};
use glam::Vec3;

use super::{Context, SweepOutput};
use crate::csv::{Record, Table};
use crate::scene;

#[derive(Debug, Clone)]
pub struct DegenerateRow {
    pub case: String,
    /// `Ok(summary)` for a bake, `Err(message)` for a refusal.
    pub outcome: Result<String, String>,
    /// For a bake: every float in the output is finite and every NORMAL and `_FUR_DIRECTION`
    /// has unit length.
    pub output_sound: bool,
}

impl DegenerateRow {
    fn kind_and_message(&self) -> (&'static str, &str) {
        match &self.outcome {
            Ok(m) => ("bake", m),
            Err(m) => ("error", m),
        }
    }
}

impl Record for DegenerateRow {
    const COLUMNS: &'static [&'static str] = &["case", "outcome", "message", "output_sound"];
    fn fields(&self) -> Vec<String> {
        let (kind, message) = self.kind_and_message();
        vec![
            self.case.clone(),
            kind.into(),
            message.into(),
            self.output_sound.to_string(),
        ]
    }
}

fn one_triangle() -> Mesh {
    Mesh {
        name: "one_triangle".into(),
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        normals: Some(vec![Vec3::Z; 3]),
        uvs: Some(vec![glam::Vec2::ZERO, glam::Vec2::X, glam::Vec2::Y]),
        indices: vec![0, 1, 2],
        ..Mesh::default()
    }
}

/// The degenerate inputs and shell counts: (case, mesh, shells).
pub fn cases() -> Vec<(String, Mesh, u32)> {
    let sphere = demo::sphere(1.0, 16, 8);
    let mut cases: Vec<(String, Mesh, u32)> = Vec::new();
    let mut m = sphere.clone();
    m.positions.push(Vec3::new(2.0, 0.0, 0.0));
    m.positions.push(Vec3::new(3.0, 0.0, 0.0));
    m.positions.push(Vec3::new(4.0, 0.0, 0.0));
    let n = m.positions.len() as u32;
    m.normals.as_mut().unwrap().extend([Vec3::Y; 3]);
    m.uvs.as_mut().unwrap().extend([glam::Vec2::ZERO; 3]);
    m.indices.extend([n - 3, n - 2, n - 1]);
    cases.push((
        "zero-area triangle (collinear, distinct vertices)".into(),
        m,
        16,
    ));
    let mut m = sphere.clone();
    m.indices.extend([0, 0, 1]);
    cases.push(("triangle repeating a vertex".into(), m, 16));
    let mut m = sphere.clone();
    m.normals = Some(vec![Vec3::ZERO; m.positions.len()]);
    cases.push(("all normals zero".into(), m, 16));
    let mut m = sphere.clone();
    m.normals.as_mut().unwrap()[5] = Vec3::NAN;
    cases.push(("one NaN normal".into(), m, 16));
    let mut m = sphere.clone();
    m.positions[7] = Vec3::new(f32::NAN, 0.0, 0.0);
    cases.push(("NaN position".into(), m, 16));
    let mut m = sphere.clone();
    m.positions[7] = Vec3::new(f32::INFINITY, 0.0, 0.0);
    cases.push(("Inf position".into(), m, 16));
    let mut m = sphere.clone();
    m.uvs.as_mut().unwrap()[3] = glam::Vec2::new(f32::NAN, 0.0);
    cases.push(("NaN UV".into(), m, 16));
    cases.push(("one-triangle mesh".into(), one_triangle(), 16));
    let mut m = one_triangle();
    m.positions = vec![Vec3::ZERO; 3];
    cases.push(("one triangle, all vertices at one point".into(), m, 16));
    cases.push(("N = 1".into(), sphere.clone(), 1));
    cases.push(("N = 256".into(), sphere.clone(), 256));
    cases.push(("N = 0".into(), sphere.clone(), 0));
    cases.push(("N = 257".into(), sphere, 257));
    cases
}

/// Every case baked and read back.
pub fn degenerate_cases() -> Vec<DegenerateRow> {
    cases()
        .into_iter()
        .map(|(case, mesh, shells)| {
            let params = BakeParams {
                shells: furbake_core::Shells::Fixed(shells),
                ..BakeParams::default()
            };
            match scene::bake_mesh(&mesh, &params).map(|b| b.view) {
                Err(e) => DegenerateRow {
                    case,
                    outcome: Err(format!("{e:#}")),
                    output_sound: true,
                },
                Ok(b) => {
                    let floats = b
                        .positions
                        .iter()
                        .flatten()
                        .chain(b.normals.iter().flatten())
                        .chain(b.directions.iter().flatten())
                        .chain(b.uvs.iter().flatten())
                        .chain(b.layers.iter());
                    let finite = floats.clone().all(|x| x.is_finite());
                    let unit = |v: &[f32; 3]| (Vec3::from(*v).length() - 1.0).abs() < 1e-3;
                    let units = b.normals.iter().all(unit) && b.directions.iter().all(unit);
                    DegenerateRow {
                        case,
                        outcome: Ok(format!(
                            "baked: {} shells, {} vertices",
                            b.extras.shells,
                            b.positions.len()
                        )),
                        output_sound: finite && units,
                    }
                }
            }
        })
        .collect()
}

/// The Markdown table of the outcomes.
pub fn markdown(rows: &[DegenerateRow]) -> String {
    let mut md = String::from("| input | outcome | output finite, unit normals |\n|---|---|---|\n");
    for r in rows {
        let (kind, message) = r.kind_and_message();
        md += &format!(
            "| {} | {kind}: {} | {} |\n",
            r.case,
            message.replace('|', "/"),
            if r.output_sound { "yes" } else { "NO" }
        );
    }
    md
}

pub fn run(_ctx: &Context) -> anyhow::Result<SweepOutput> {
    let rows = degenerate_cases();
    Ok(SweepOutput {
        stem: "stability_degenerate",
        table: Table::of(&rows),
        figure: None,
        markdown: Some(markdown(&rows)),
        note: None,
    })
}
