//! The study's fixed scenes (the project's demo sphere and the shared Fox), their bakes at any
//! shell count, and the views every chart uses.

use std::path::{Path, PathBuf};

use anyhow::Context;
use furbake_core::pipeline::{self, Input};
use furbake_core::{demo, load, mesh::Mesh, BakeParams, Length, NoiseKind};
use furbake_viewer::{camera::OrbitCamera, ViewMesh, ViewSettings};
use glam::Vec3;

/// A mesh and the bake parameters every shell count shares (noise, seed, length, density).
#[derive(Debug, Clone)]
pub struct Scene {
    pub name: String,
    pub mesh: Mesh,
    pub params: BakeParams,
    /// The exact sphere (centre, radius) the mesh tessellates, when it is one: its reference is
    /// then the ray-marched volume (`crate::raymarch`), not a shell render.
    pub exact_sphere: Option<(Vec3, f32)>,
}

/// The demo sphere's radius (`demo::default_demo`).
pub const DEMO_RADIUS: f32 = 1.0;

/// The built-in demo sphere with the demo's noise (`furbake demo`: strands, seed 1, length
/// 3 % of the diagonal).
pub fn sphere_scene() -> Scene {
    Scene {
        name: "sphere".into(),
        mesh: demo::default_demo(),
        params: BakeParams {
            noise_kind: demo::DEMO_NOISE,
            // The study was calibrated with the noise on the input's UVs (its figures in docs/).
            strand_width: None,
            source: demo::DEMO_SOURCE.into(),
            ..BakeParams::default()
        },
        exact_sphere: Some((Vec3::ZERO, DEMO_RADIUS)),
    }
}

/// Where the shared Fox lives beside a checkout (never copied into the repository).
pub fn fox_path(repo_root: &Path) -> PathBuf {
    repo_root.join("../shared/assets/Fox.glb")
}

/// The shared Fox (CC BY 4.0, see shared/assets/README.md), fur 2 % of its diagonal.
pub fn fox_scene(path: &Path) -> anyhow::Result<Scene> {
    let loaded = load::load(path, &load::LoadOptions::default())
        .with_context(|| format!("loading {}", path.display()))?;
    let mut mesh = loaded.mesh;
    // The viewer draws the bind pose; the rig is irrelevant to the study.
    mesh.rig = None;
    mesh.joints = None;
    mesh.weights = None;
    Ok(Scene {
        name: "fox".into(),
        mesh,
        params: BakeParams {
            noise_kind: NoiseKind::Strands,
            length: Length::Relative(0.02),
            strand_width: None,
            source: path.display().to_string(),
            ..BakeParams::default()
        },
        exact_sphere: None,
    })
}

/// One bake of a scene at a shell count.
pub struct Baked {
    pub view: ViewMesh,
    /// GLB size in bytes.
    pub file_bytes: usize,
    /// The fur's vertex and index bytes as a renderer uploads them (decoded: the baked
    /// layout's total, whatever the file's encoding).
    pub fur_gpu_bytes: usize,
    pub fur_vertices: usize,
    pub bake_seconds: f64,
}

/// Bakes `scene` with `shells` shells (and fins, when asked); see [`bake_mesh`].
pub fn bake_scene(scene: &Scene, shells: u32, fins: bool) -> anyhow::Result<Baked> {
    let params = BakeParams {
        shells: furbake_core::Shells::Fixed(shells),
        fins,
        ..scene.params.clone()
    };
    bake_mesh(&scene.mesh, &params)
}

/// The reference: the same bake drawn with `shells` shells through the viewer's instanced path
/// (`FurDraw::Instanced`: the skin's triangles once per shell, layer `k / shells` per instance,
/// extruded in the vertex shader along the same `_FUR_DIRECTION` by the same length). Same
/// noise, seed, length, density and shader: only the shell count differs, and it is not bound
/// by the bake's `MAX_SHELLS` because no vertex buffer of that size is built. This is the
/// study-only path to a reference of 8x the largest charted count.
pub fn reference_mesh(baked: &ViewMesh, shells: u32) -> ViewMesh {
    let mut m = baked.clone();
    m.extras.shells = shells;
    m.extras.shell_spacing = m.extras.length / shells as f32;
    // The shader's slab opacity follows the drawn level's shell count (level 0 here).
    for l in m.lods.iter_mut().filter(|l| l.level == 0) {
        l.shells = shells;
    }
    m
}

/// Shell 0 of a baked mesh (base positions and fur directions).
pub fn base_vertices(m: &ViewMesh) -> (Vec<Vec3>, Vec<Vec3>) {
    let v = m.extras.base_vertex_count as usize;
    (
        m.positions[..v].iter().map(|p| Vec3::from(*p)).collect(),
        m.directions[..v].iter().map(|p| Vec3::from(*p)).collect(),
    )
}

/// A named camera.
#[derive(Debug, Clone)]
pub struct View {
    pub name: &'static str,
    pub camera: OrbitCamera,
}

fn angles_of(w: Vec3) -> (f32, f32) {
    let w = w.normalize();
    (
        w.x.atan2(w.z).to_degrees(),
        w.y.clamp(-1.0, 1.0).asin().to_degrees(),
    )
}

/// A camera looking at `target` from direction `towards_eye` (unit), at `distance`.
pub fn camera_at(target: Vec3, towards_eye: Vec3, distance: f32, fov: f32) -> OrbitCamera {
    let (az, el) = angles_of(towards_eye);
    OrbitCamera {
        azimuth_deg: az,
        elevation_deg: el,
        distance,
        target,
        fov_y_deg: fov,
    }
}

/// A camera that sees the surface at `point` (normal `normal`) at `angle_deg` from the normal,
/// tilting towards `tilt` (a direction not parallel to the normal), `distance` away.
pub fn grazing_camera(
    point: Vec3,
    normal: Vec3,
    tilt: Vec3,
    angle_deg: f32,
    distance: f32,
) -> OrbitCamera {
    let n = normal.normalize();
    let t = (tilt - n * tilt.dot(n)).normalize();
    let a = angle_deg.to_radians();
    camera_at(point, n * a.cos() + t * a.sin(), distance, 30.0)
}

/// The study's three views of a baked mesh, derived from its base vertices so that every mesh
/// gets the same kind of view:
/// - `front`: the default framing (azimuth 30, elevation 15), the whole object;
/// - `grazing`: a close-up of the surface point most facing the default camera, seen at 80
///   degrees from its normal;
/// - `silhouette`: a close-up of the rim, centred on the point furthest to the right of the
///   default camera's image.
pub fn views(m: &ViewMesh) -> Vec<View> {
    let s = ViewSettings::for_mesh(m);
    let cam = s.camera;
    let (pos, dirs) = base_vertices(m);
    let (lo, hi) = pos.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let radius = (hi - lo).length() * 0.5;
    let w = (cam.eye() - cam.target).normalize();
    let right = Vec3::Y.cross(w).normalize();
    let up = w.cross(right);
    // grazing: the vertex whose direction is closest to the view direction, near the middle.
    let centre = (lo + hi) * 0.5;
    let facing = (0..pos.len())
        .max_by(|&a, &b| {
            let score = |i: usize| dirs[i].dot(w) + (pos[i] - centre).normalize_or_zero().dot(w);
            score(a).total_cmp(&score(b))
        })
        .unwrap_or(0);
    let len = m.extras.length;
    let grazing = grazing_camera(pos[facing], dirs[facing], up, 80.0, 0.35 * radius);
    // silhouette: the extreme vertex to the right of the image.
    let rim = (0..pos.len())
        .max_by(|&a, &b| pos[a].dot(right).total_cmp(&pos[b].dot(right)))
        .unwrap_or(0);
    let rim_target = pos[rim] + right * (0.5 * len);
    let mut silhouette = cam;
    silhouette.target = rim_target;
    silhouette.distance = (cam.distance * 0.15).max(len * 6.0);
    vec![
        View {
            name: "front",
            camera: cam,
        },
        View {
            name: "grazing",
            camera: grazing,
        },
        View {
            name: "silhouette",
            camera: silhouette,
        },
    ]
}

/// The settings the study renders with: the file's defaults, still (no gravity, no motion),
/// the given camera.
pub fn settings(m: &ViewMesh, camera: OrbitCamera) -> ViewSettings {
    let mut s = ViewSettings::for_mesh(m);
    s.camera = camera;
    s.params.gravity_force = 0.0;
    s
}

/// Bakes `mesh` through the core's one pipeline (`pipeline::run`, as `furbake bake` does) and
/// reads it back as its file, as the viewer does (`furbake_viewer::source::read_back`).
pub fn bake_mesh(mesh: &Mesh, params: &BakeParams) -> anyhow::Result<Baked> {
    let t = std::time::Instant::now();
    let baked = pipeline::run(Input::Mesh(mesh.clone()), params, &mut pipeline::Silent)?;
    let bake_seconds = t.elapsed().as_secs_f64();
    let (view, file_bytes) = furbake_viewer::source::read_back(&baked.scene)?;
    Ok(Baked {
        view,
        file_bytes: file_bytes as usize,
        fur_gpu_bytes: baked.scene.fur_bytes(),
        fur_vertices: baked.scene.fur_vertex_count(),
        bake_seconds,
    })
}
