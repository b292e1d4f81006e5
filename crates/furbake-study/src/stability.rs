//! The sweeps where shells fail (docs/study.md "Stability"): each writes a CSV and a figure,
//! and each has a regression test in `tests/`.
//!
//! 1. [`grazing_sweep`]: error against the reference as the view angle goes to 90 degrees.
//! 2. [`curvature_sweep`]: flipped shell triangles as the fur outgrows a concave radius.
//! 3. [`motion_sweep`]: tip penetration and strand stretch under huge velocity, gravity and
//!    frame times (the viewer's bounded offset and spring-damper).
//! 4. [`seam_sweep`]: the largest gap between shell vertices that share a position.
//! 5. [`degenerate_cases`]: bad input gives a clear error or a finite bake.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use furbake_core::{bake, demo, mesh::Mesh, params::Length, BakeParams};
use furbake_viewer::{
    motion::SpringDamper, reference, BlendMode, FrameMotion, FurDraw, Gpu, Offscreen,
};
use glam::Vec3;

use crate::metrics::{self, ImageError};
use crate::plot::{self, Panel, Series};
use crate::scene::{self, Scene};

// ---------------------------------------------------------------------------------------------
// 1. Grazing views

#[derive(Debug, Clone)]
pub struct GrazingRow {
    pub angle_deg: f32,
    pub shells: u32,
    pub fins: bool,
    pub error: ImageError,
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
    let fins_list = if scene::FINS_IN_CORE {
        vec![false, true]
    } else {
        vec![false]
    };
    for fins in fins_list {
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

// ---------------------------------------------------------------------------------------------
// 2. Fur longer than the curvature radius

#[derive(Debug, Clone)]
pub struct CurvatureRow {
    pub mesh: String,
    /// Fur length over the mesh's tightest concave radius (the torus' `major - minor`), or
    /// over the bounding-box diagonal for the Fox.
    pub length_ratio: f32,
    pub length: f32,
    pub shells: u32,
    pub tip_flipped_fraction: f32,
    pub shells_with_flips: u32,
    pub first_shell: Option<u32>,
    pub inversion_length: Option<f32>,
}

/// The torus (`major` 1, `minor` 0.3: concave radius 0.7 at the inner equator) and, when given,
/// another mesh, over a sweep of fur lengths.
pub fn curvature_sweep(extra: Option<&Scene>, shells: u32) -> anyhow::Result<Vec<CurvatureRow>> {
    let mut rows = Vec::new();
    let torus =
        furbake_core::prepare::prepare(demo::torus(1.0, 0.3, 96, 32), Default::default(), "torus")?;
    let gap = 0.7f32;
    for ratio in [
        0.1f32, 0.25, 0.5, 0.75, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5, 2.0, 3.0,
    ] {
        let length = gap * ratio;
        let r = bake::curvature::fold_report(&torus, length, shells);
        rows.push(row("torus", ratio, length, shells, &r));
    }
    if let Some(sc) = extra {
        let p = furbake_core::prepare::prepare(sc.mesh.clone(), sc.params.uv, &sc.name)?;
        let diag = p.mesh.diagonal();
        for ratio in [0.005f32, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3] {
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

// ---------------------------------------------------------------------------------------------
// 3. Extreme motion

#[derive(Debug, Clone)]
pub struct MotionRow {
    pub speed: f32,
    pub gravity_over_length: f32,
    pub frame_dt: f32,
    pub preserve: bool,
    /// Smallest `(p - root) . dir / height` over every direction and layer: the tip's height
    /// above the skin as a fraction of its rest height (negative: through the skin).
    pub min_height_fraction: f32,
    /// Largest `|p - root| / height`: 1 is the rest length.
    pub max_stretch: f32,
    pub all_finite: bool,
}

/// Fur directions of a unit sphere, and the layers of 32 shells.
fn motion_probe() -> (Vec<Vec3>, Vec<f32>) {
    let dirs: Vec<Vec3> = demo::sphere(1.0, 24, 12)
        .positions
        .iter()
        .map(|p| p.normalize())
        .collect();
    let layers: Vec<f32> = (1..=32).map(|k| k as f32 / 32.0).collect();
    (dirs, layers)
}

/// One point of the motion sweep: the object moves at `speed` (mesh units / s, along a fixed
/// oblique axis) after rest; the spring-damper takes one frame of `dt` (and then two more);
/// the shader's offset (gravity + movement, bounded) is applied to every probe vertex.
pub fn motion_point(
    length: f32,
    speed: f32,
    gravity_over_length: f32,
    dt: f32,
    preserve: bool,
) -> MotionRow {
    let (dirs, layers) = motion_probe();
    let mut spring = SpringDamper::default();
    let target = Vec3::new(1.0, -0.6, 0.3).normalize() * speed;
    for _ in 0..3 {
        spring.step(target, dt);
    }
    let scale = 0.5 * length; // the bake's default movement_scale
    let g = gravity_over_length * length;
    let m = reference::movement_offset(spring.value, scale, Vec3::ONE);
    let mut min_h = f32::INFINITY;
    let mut max_s: f32 = 0.0;
    let mut finite = spring.value.is_finite();
    for &d in &dirs {
        for &l in &layers {
            let offset = furbake_core::technique::gravity(l, -Vec3::Y, g)
                + furbake_core::technique::movement(l, m);
            let root = d; // unit sphere
            let h = length * l;
            let pos = root + d * h;
            let p = reference::displace(pos, d, length, l, offset, preserve);
            finite &= p.is_finite();
            min_h = min_h.min((p - root).dot(d) / h);
            max_s = max_s.max((p - root).length() / h);
        }
    }
    MotionRow {
        speed,
        gravity_over_length,
        frame_dt: dt,
        preserve,
        min_height_fraction: min_h,
        max_stretch: max_s,
        all_finite: finite,
    }
}

pub const SPEEDS: [f32; 9] = [0.0, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0, 1e4, 1e8];
pub const GRAVITIES: [f32; 5] = [0.0, 0.3, 3.0, 30.0, 1e6];
pub const FRAME_DTS: [f32; 4] = [1.0 / 60.0, 0.5, 60.0, 1e7];

pub fn motion_sweep(length: f32) -> Vec<MotionRow> {
    let mut rows = Vec::new();
    for preserve in [false, true] {
        for &dt in &FRAME_DTS {
            for &g in &GRAVITIES {
                for &v in &SPEEDS {
                    rows.push(motion_point(length, v, g, dt, preserve));
                }
            }
        }
    }
    rows
}

/// GPU check of the bound: the demo sphere at a huge speed and gravity, rendered from the side;
/// returns the largest distance of a covered pixel from the image centre over the bound's
/// radius in pixels (`<= 1`: no fur outside `radius + (1 + BEND_CAP) * length`), and whether
/// any fur pixel shows at all.
pub fn motion_render_check(
    gpu: Gpu,
    size: u32,
    speed: f32,
    gravity_over_length: f32,
) -> anyhow::Result<(f32, usize)> {
    let sc = scene::sphere_scene();
    let b = scene::bake_scene(&sc, 16, false)?;
    let mut s = furbake_viewer::ViewSettings::for_mesh(&b.view);
    s.camera.azimuth_deg = 0.0;
    s.camera.elevation_deg = 0.0;
    let len = b.view.extras.length;
    s.params.gravity_force = gravity_over_length * len;
    let motion = FrameMotion {
        time: 0.0,
        object_position: Vec3::ZERO,
        fur_velocity: Vec3::new(1.0, -0.6, 0.3).normalize() * speed,
    };
    let mut off = Offscreen::new(gpu, &b.view, size, size, BlendMode::Blend)?;
    let (img, _) = off.render(&s, &motion, FurDraw::Merged)?;
    let bg = metrics::background_srgb(s.clear_colour);
    // Projected radius of a sphere of radius R at distance D, fov f: screen half-height
    // covers D tan(f/2), and a sphere's silhouette is at R / sqrt(D^2 - R^2) in tan units.
    let bound = 1.0 + (1.0 + reference::BEND_CAP) * len;
    let d = s.camera.distance;
    let tan_half = (s.camera.fov_y_deg.to_radians() * 0.5).tan();
    let r_px = bound / (d * d - bound * bound).sqrt() / tan_half * size as f32 * 0.5;
    let c = size as f32 * 0.5;
    let mut worst: f32 = 0.0;
    let mut covered = 0;
    for (x, y, p) in img.enumerate_pixels() {
        let diff: i32 = (0..3).map(|k| (p[k] as i32 - bg[k] as i32).abs()).sum();
        if diff > 6 {
            covered += 1;
            let r = ((x as f32 + 0.5 - c).powi(2) + (y as f32 + 0.5 - c).powi(2)).sqrt();
            worst = worst.max(r / r_px);
        }
    }
    Ok((worst, covered))
}

// ---------------------------------------------------------------------------------------------
// 4. Hard edges, UV seams and soups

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
/// position (exactly: positions compared bit for bit), for furbake's bake and for the naive
/// extrusion along `NORMAL`.
pub fn seam_sweep(meshes: &[(String, Mesh)], shells: u32) -> anyhow::Result<Vec<SeamRow>> {
    let mut rows = Vec::new();
    for (name, mesh) in meshes {
        let params = BakeParams {
            shells: furbake_core::Shells::Fixed(shells),
            length: Length::Relative(0.05),
            max_output_bytes: u64::MAX,
            ..BakeParams::default()
        };
        let b = scene::bake_mesh(mesh, &params, name)?;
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

// ---------------------------------------------------------------------------------------------
// 5. Degenerate input

#[derive(Debug, Clone)]
pub struct DegenerateRow {
    pub case: String,
    /// `Ok(summary)` for a bake, `Err(message)` for a refusal.
    pub outcome: Result<String, String>,
    /// For a bake: every float in the output is finite and every NORMAL and `_FUR_DIRECTION`
    /// has unit length.
    pub output_sound: bool,
}

fn grid_triangle() -> Mesh {
    Mesh {
        name: "one_triangle".into(),
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        normals: Some(vec![Vec3::Z; 3]),
        uvs: Some(vec![glam::Vec2::ZERO, glam::Vec2::X, glam::Vec2::Y]),
        indices: vec![0, 1, 2],
        ..Mesh::default()
    }
}

/// The degenerate inputs and shell counts of the issue, each baked and read back.
pub fn degenerate_cases() -> Vec<DegenerateRow> {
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
    cases.push(("one-triangle mesh".into(), grid_triangle(), 16));
    let mut m = grid_triangle();
    m.positions = vec![Vec3::ZERO; 3];
    cases.push(("one triangle, all vertices at one point".into(), m, 16));
    cases.push(("N = 1".into(), sphere.clone(), 1));
    cases.push(("N = 256".into(), sphere.clone(), 256));
    cases.push(("N = 0".into(), sphere.clone(), 0));
    cases.push(("N = 257".into(), sphere.clone(), 257));
    cases
        .into_iter()
        .map(|(case, mesh, shells)| {
            let params = BakeParams {
                shells: furbake_core::Shells::Fixed(shells),
                ..BakeParams::default()
            };
            match scene::bake_mesh(&mesh, &params, "degenerate") {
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

// ---------------------------------------------------------------------------------------------
// Running everything

fn write(path: &Path, text: &str, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    std::fs::write(path, text)?;
    out.push(path.to_path_buf());
    Ok(())
}

/// Runs every sweep, writing CSVs and figures under `out`.
pub fn run_all(out: &Path, size: u32, log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let fox = scene::fox_scene(&scene::fox_path(Path::new("."))).ok();

    // 1. grazing
    let angles = [0.0f32, 30.0, 50.0, 60.0, 70.0, 75.0, 80.0, 84.0, 87.0, 89.0];
    let shells = [8u32, 32, 128];
    let rows = grazing_sweep(
        Gpu::headless()?,
        &scene::sphere_scene(),
        &angles,
        &shells,
        1024,
        size.min(160),
    )?;
    let mut csv = String::from("angle_deg,shells,fins,dssim,rmse\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{:.6},{:.6}",
            r.angle_deg, r.shells, r.fins, r.error.dssim, r.error.rmse
        );
    }
    write(&out.join("stability_grazing.csv"), &csv, &mut written)?;
    let mut panel = Panel {
        title: "sphere close-up: error vs view angle from the normal".into(),
        x_label: "view angle from the surface normal (degrees)".into(),
        y_label: "1 − SSIM vs 1024-shell reference".into(),
        ..Panel::default()
    };
    for (i, &n) in shells.iter().enumerate() {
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
    written.extend(plot::write_figure(
        &out.join("stability_grazing"),
        "1. Grazing views (fins as the current viewer draws them: no silhouette weight)",
        &[panel],
        1,
    )?);
    log("grazing sweep done");

    // 2. curvature
    let rows = curvature_sweep(fox.as_ref(), 32)?;
    let mut csv = String::from("mesh,length_ratio,length,shells,tip_flipped_fraction,shells_with_flips,first_shell,inversion_length\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{:.6},{},{:.6},{},{},{}",
            r.mesh,
            r.length_ratio,
            r.length,
            r.shells,
            r.tip_flipped_fraction,
            r.shells_with_flips,
            r.first_shell.map_or(String::new(), |s| s.to_string()),
            r.inversion_length
                .map_or(String::new(), |s| format!("{s:.6}"))
        );
    }
    write(&out.join("stability_curvature.csv"), &csv, &mut written)?;
    let mut panels = Vec::new();
    for (mesh, xl) in [
        ("torus", "fur length / concave radius (major − minor = 0.7)"),
        ("fox", "fur length / bounding-box diagonal"),
    ] {
        let pts: Vec<&CurvatureRow> = rows.iter().filter(|r| r.mesh == mesh).collect();
        if pts.is_empty() {
            continue;
        }
        panels.push(Panel {
            title: format!("{mesh}: flipped triangles (32 shells)"),
            x_label: xl.into(),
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
                    label: "shells with a flip / 32".into(),
                    points: pts
                        .iter()
                        .map(|r| (r.length_ratio as f64, r.shells_with_flips as f64 / 32.0))
                        .collect(),
                    colour: 0,
                    dashed: true,
                },
            ],
            ..Panel::default()
        });
    }
    written.extend(plot::write_figure(
        &out.join("stability_curvature"),
        "2. Fur longer than the concave radius",
        &panels,
        2,
    )?);
    log("curvature sweep done");

    // 3. motion
    let length = 0.1;
    let rows = motion_sweep(length);
    let mut csv = String::from("speed,gravity_over_length,frame_dt,preserve_length,min_height_fraction,max_stretch,all_finite\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{:.6},{:.6},{}",
            r.speed,
            r.gravity_over_length,
            r.frame_dt,
            r.preserve,
            r.min_height_fraction,
            r.max_stretch,
            r.all_finite
        );
    }
    write(&out.join("stability_motion.csv"), &csv, &mut written)?;
    let mut panels = Vec::new();
    for (preserve, mode) in [(false, "stretch (technique)"), (true, "length-preserving")] {
        for (what, yl) in [
            ("height", "min tip height / rest height"),
            ("stretch", "max strand length / rest length"),
        ] {
            let mut p = Panel {
                title: format!("{mode}: {what}, every frame time"),
                x_label: "object speed + 1 (mesh units / s)".into(),
                y_label: yl.into(),
                log_x: true,
                ..Panel::default()
            };
            for (gi, &g) in GRAVITIES.iter().enumerate() {
                // worst over frame times
                let pts: Vec<(f64, f64)> = SPEEDS
                    .iter()
                    .map(|&v| {
                        let sel = rows.iter().filter(|r| {
                            r.preserve == preserve && r.gravity_over_length == g && r.speed == v
                        });
                        let y = if what == "height" {
                            sel.map(|r| r.min_height_fraction as f64)
                                .fold(f64::INFINITY, f64::min)
                        } else {
                            sel.map(|r| r.max_stretch as f64).fold(0.0, f64::max)
                        };
                        (v as f64 + 1.0, y)
                    })
                    .collect();
                p.series.push(Series {
                    label: format!("gravity {g} × length"),
                    points: pts,
                    colour: gi,
                    dashed: false,
                });
            }
            panels.push(p);
        }
    }
    written.extend(plot::write_figure(&out.join("stability_motion"), "3. Extreme motion: bounded offset (floor 0.1, cap 2 × height), worst over dt ∈ {1/60, 0.5, 60, 1e7} s", &panels, 2)?);
    let (worst, covered) = motion_render_check(Gpu::headless()?, size.min(160), 1e8, 1e6)?;
    log(&format!("motion sweep done; GPU render at speed 1e8, gravity 1e6 x length: fur reaches {:.3} of the bound radius ({covered} pixels covered)", worst));

    // 4. seams
    let mut meshes = vec![
        ("cube".to_string(), demo::cube(0.5)),
        ("sphere".to_string(), demo::sphere(1.0, 32, 16)),
        ("sphere_soup".to_string(), soup(&demo::sphere(1.0, 32, 16))),
        ("torus".to_string(), demo::torus(1.0, 0.3, 32, 12)),
    ];
    if let Some(f) = &fox {
        meshes.push(("fox".into(), f.mesh.clone()));
    }
    let rows = seam_sweep(&meshes, 16)?;
    let mut csv =
        String::from("mesh,layer,gap_furbake_over_length,gap_naive_over_length,split_groups\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{:e},{:.6},{}",
            r.mesh, r.layer, r.gap_furbake, r.gap_naive, r.split_groups
        );
    }
    write(&out.join("stability_seams.csv"), &csv, &mut written)?;
    let mut p = Panel {
        title: "largest gap between shell vertices sharing a skin position".into(),
        x_label: "layer".into(),
        y_label: "gap / fur length".into(),
        ..Panel::default()
    };
    for (i, (name, _)) in meshes.iter().enumerate() {
        let sel: Vec<&SeamRow> = rows.iter().filter(|r| &r.mesh == name).collect();
        p.series.push(Series {
            label: format!("{name}: along NORMAL (naive)"),
            points: sel
                .iter()
                .map(|r| (r.layer as f64, r.gap_naive as f64))
                .collect(),
            colour: i,
            dashed: true,
        });
        p.series.push(Series {
            label: format!("{name}: furbake (_FUR_DIRECTION)"),
            points: sel
                .iter()
                .map(|r| (r.layer as f64, r.gap_furbake as f64))
                .collect(),
            colour: i,
            dashed: false,
        });
    }
    written.extend(plot::write_figure(
        &out.join("stability_seams"),
        "4. Hard edges, UV seams, soups (16 shells, fur 5 % of the diagonal)",
        &[p],
        1,
    )?);
    log("seam sweep done");

    // 5. degenerate input
    let rows = degenerate_cases();
    let mut md = String::from("| input | outcome | output finite, unit normals |\n|---|---|---|\n");
    let mut csv = String::from("case,outcome,message,output_sound\n");
    for r in &rows {
        let (kind, msg) = match &r.outcome {
            Ok(m) => ("bake", m.clone()),
            Err(m) => ("error", m.clone()),
        };
        let _ = writeln!(
            md,
            "| {} | {}: {} | {} |",
            r.case,
            kind,
            msg.replace('|', "/"),
            if r.output_sound { "yes" } else { "NO" }
        );
        let _ = writeln!(
            csv,
            "\"{}\",{},\"{}\",{}",
            r.case,
            kind,
            msg.replace('"', "'"),
            r.output_sound
        );
    }
    write(&out.join("stability_degenerate.csv"), &csv, &mut written)?;
    write(&out.join("stability_degenerate.md"), &md, &mut written)?;
    log("degenerate cases done");
    Ok(written)
}
