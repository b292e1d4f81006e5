//! Skinned, animated files: the shared Fox (baked through the core in a temporary file)
//! plays its Walk, the GPU skinning equals the CPU reference, and the per-joint movement lag
//! moves the fur where the rig moves. Renders are 160x120 on lavapipe; the Fox is seen from
//! its side (camera azimuth 90: image x = world -z, image y = world -y).

mod common;

use common::*;
use furbake_viewer::reference;
use furbake_viewer::{
    BlendMode, FrameMotion, FurDraw, Offscreen, SkinMotion, ViewMesh, ViewSettings,
};
use glam::{Mat4, Vec3, Vec4};

const W: u32 = 160;
const H: u32 = 120;

fn side(mesh: &ViewMesh) -> ViewSettings {
    let mut s = ViewSettings::for_mesh(mesh);
    s.camera.azimuth_deg = 90.0;
    s.camera.elevation_deg = 5.0;
    s
}

fn walk(mesh: &ViewMesh, t: f32) -> SkinMotion {
    let sk = mesh.skeleton.clone().expect("the baked Fox keeps its skin");
    let walk = sk.find_animation("Walk").expect("the Fox has Walk");
    let mut m = SkinMotion::with_lag_unit(sk, Some(walk), mesh.bounding_radius());
    m.advance_to(t);
    m
}

fn render_at(off: &mut Offscreen, s: &ViewSettings, m: &SkinMotion) -> image::RgbaImage {
    off.set_joints(&m.joints()).unwrap();
    off.render(s, &FrameMotion::default(), FurDraw::Merged)
        .unwrap()
        .0
}

#[test]
fn walk_moves_the_legs_more_than_the_back() {
    let Some(gpu) = gpu_or_skip("walk_moves_the_legs_more_than_the_back") else {
        return;
    };
    let Some(fox) = fox_or_skip("walk_moves_the_legs_more_than_the_back") else {
        return;
    };
    let names: Vec<String> = fox
        .skeleton
        .as_ref()
        .unwrap()
        .animations()
        .iter()
        .map(|a| a.name.clone())
        .collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    // Silhouettes, not colours: an exposure so high every fur pixel is white (the shading
    // of a turning surface changes everywhere, its outline only where it moves).
    let mut s = side(&fox);
    s.exposure = 200.0;
    let mut off = Offscreen::new(gpu, &fox, W, H, BlendMode::AlphaTest).unwrap();
    let a = render_at(&mut off, &s, &walk(&fox, 0.0));
    let b = render_at(&mut off, &s, &walk(&fox, 0.35));
    let (ma, mb) = (covered(&a), covered(&b));
    let set_a: std::collections::HashSet<_> = ma.iter().copied().collect();
    let set_b: std::collections::HashSet<_> = mb.iter().copied().collect();
    let changed: Vec<(u32, u32)> = set_a.symmetric_difference(&set_b).copied().collect();
    let mut both = ma.clone();
    both.extend(&mb);
    let (_, y0, _, y1) = bbox(&both);
    let third = (y1 - y0) as f32 / 3.0;
    let band = |k: f32| {
        changed
            .iter()
            .filter(|p| {
                let r = (p.1 - y0) as f32;
                r >= k * third && r < (k + 1.0) * third
            })
            .count()
    };
    let (top, middle, bottom) = (band(0.0), band(1.0), band(2.0));
    println!(
        "fox rows {y0}..={y1}; silhouette changed at {} pixels: top third {top}, middle \
         {middle}, bottom third {bottom} (coverage {} / {})",
        changed.len(),
        ma.len(),
        mb.len()
    );
    // The legs are the bottom third (the back, head and ears the top): tolerance, the bottom
    // third changes at least twice as many pixels as the top (measured ~3.4x).
    assert!(
        changed.len() > 200,
        "the pose changed: {} pixels",
        changed.len()
    );
    assert!(bottom > 2 * top, "legs {bottom} vs back {top}");
}

/// Every vertex skinned on the CPU (reference::skin_shell, the mirror of the WGSL function)
/// into a plain, unskinned mesh.
fn cpu_skinned(mesh: &ViewMesh, joints: &[furbake_viewer::JointPose]) -> ViewMesh {
    let skins: Vec<Mat4> = joints.iter().map(|j| j.skin).collect();
    let mut out = mesh.clone();
    let mut max_stretch: f32 = 0.0;
    let (jv, wv) = (
        mesh.joints.as_ref().unwrap(),
        mesh.weights.as_ref().unwrap(),
    );
    for i in 0..mesh.positions.len() {
        let w = Vec4::from(wv[i]);
        let w = w / w.element_sum();
        let m = reference::blend_joints(jv[i].map(|j| skins[j as usize]), w);
        let k = reference::skin_shell(
            mesh.positions[i].into(),
            mesh.normals[i].into(),
            mesh.directions[i].into(),
            mesh.extras.length,
            mesh.layers[i],
            m,
            Mat4::ZERO,
        );
        max_stretch = max_stretch.max((k.stretch - 1.0).abs());
        out.positions[i] = k.position.into();
        out.normals[i] = k.normal.into();
        out.directions[i] = k.direction.into();
    }
    println!("largest |stretch - 1| of the skinned fur: {max_stretch}");
    out.joints = None;
    out.weights = None;
    out.skeleton = None;
    out
}

#[test]
fn gpu_skinning_renders_like_the_cpu_reference() {
    let Some(gpu) = gpu_or_skip("gpu_skinning_renders_like_the_cpu_reference") else {
        return;
    };
    let Some(fox) = fox_or_skip("gpu_skinning_renders_like_the_cpu_reference") else {
        return;
    };
    let pose = walk(&fox, 0.35);
    let cpu = cpu_skinned(&fox, &pose.joints());
    // No gravity and no movement: displacement is then exactly the skinned shell position,
    // so any difference is the skinning itself (positions, normals, strand tangents).
    let mut s = side(&fox);
    s.params.gravity_force = 0.0;
    s.params.movement_scale = 0.0;
    let mut off = Offscreen::new(gpu, &fox, W, H, BlendMode::Blend).unwrap();
    let a = render_at(&mut off, &s, &pose);
    let mut plain = Offscreen::new(
        furbake_viewer::Gpu::headless().unwrap(),
        &cpu,
        W,
        H,
        BlendMode::Blend,
    )
    .unwrap();
    let (b, _) = plain
        .render(&s, &FrameMotion::default(), FurDraw::Merged)
        .unwrap();
    let strong = diff_pixels(&a, &b, 30).len();
    let mean = a
        .pixels()
        .zip(b.pixels())
        .map(|(p, q)| {
            (0..3)
                .map(|c| (p[c] as i32 - q[c] as i32).abs())
                .sum::<i32>()
        })
        .sum::<i32>() as f32
        / (W * H) as f32;
    println!("GPU vs CPU skinning: mean |diff| {mean} (sum of RGB, 0..765), {strong} pixels > 30");
    // Tolerance: float rounding of the two skinning orders moves a few strand edges.
    assert!(mean < 0.5, "mean abs difference {mean}");
    assert!(
        strong < (W * H / 200) as usize,
        "{strong} pixels differ strongly"
    );
    // And the pose is not the rest pose (else this compares nothing).
    let rest = cpu_skinned(&fox, &walk(&fox, 0.0).joints());
    let moved = rest
        .positions
        .iter()
        .zip(&cpu.positions)
        .map(|(p, q)| Vec3::from(*p).distance(Vec3::from(*q)))
        .fold(0.0, f32::max);
    assert!(
        moved > 1.0,
        "Walk at 0.35 s moves vertices (by up to {moved})"
    );
    // The comparison can fail: the rest pose's picture differs from Walk's.
    let (c, _) = Offscreen::new(
        furbake_viewer::Gpu::headless().unwrap(),
        &rest,
        W,
        H,
        BlendMode::Blend,
    )
    .unwrap()
    .render(&s, &FrameMotion::default(), FurDraw::Merged)
    .unwrap();
    let other = diff_pixels(&a, &c, 30).len();
    assert!(
        other > 10 * strong.max(10),
        "rest pose vs Walk: {other} pixels differ"
    );
}

#[test]
fn legs_and_tail_lag_on_their_own() {
    let Some(fox) = fox_or_skip("legs_and_tail_lag_on_their_own") else {
        return;
    };
    // The lag velocity of each joint's own bind position: feet and tail tip swing, the hip
    // rides along at walking speed at most.
    let sk = fox.skeleton.clone().unwrap();
    let pose = walk(&fox, 0.5);
    let speed = |name: &str| {
        let k = sk
            .rig
            .joints
            .iter()
            .position(|&j| sk.rig.nodes[j as usize].name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("joint {name}"));
        let bind = Mat4::from_cols_array(&sk.rig.inverse_bind_matrices[k]).inverse();
        let lag = pose.joints()[k].lag;
        (lag * bind.w_axis).truncate().length()
    };
    let (hip, foot, tail) = (
        speed("b_Hip_01"),
        speed("b_LeftFoot01_017"),
        speed("b_Tail03_014"),
    );
    println!("lag speed (bounding radii / s): hip {hip}, left foot {foot}, tail tip {tail}");
    // Tolerance: the foot lags at least twice as fast as the hip (measured ~15x).
    assert!(foot > 2.0 * hip, "foot {foot} vs hip {hip}");
    assert!(tail > 0.0);

    let Some(gpu) = gpu_or_skip("legs_and_tail_lag_on_their_own") else {
        return;
    };
    // On screen: movement on vs off changes the silhouette mostly at the legs.
    let mut still = side(&fox);
    still.exposure = 200.0;
    still.params.movement_scale = 0.0;
    let mut moving = still.clone();
    // The Fox's fur is short on screen: 8x the file's movement_scale makes where the lag
    // acts measurable (the test is about where, not how much).
    moving.params.movement_scale = 8.0 * fox.extras.shader_defaults.movement_scale;
    // Twice the other tests' size: the fur is ~3 px long.
    let mut off = Offscreen::new(gpu, &fox, 2 * W, 2 * H, BlendMode::AlphaTest).unwrap();
    let a = render_at(&mut off, &still, &pose);
    let b = render_at(&mut off, &moving, &pose);
    let changed = diff_pixels(&a, &b, 60);
    let (_, y0, _, y1) = bbox(&covered(&a));
    let third = (y1 - y0) as f32 / 3.0;
    let bottom = changed
        .iter()
        .filter(|p| (p.1 - y0.min(p.1)) as f32 >= 2.0 * third)
        .count();
    let top = changed
        .iter()
        .filter(|p| ((p.1.max(y0) - y0) as f32) < third)
        .count();
    println!(
        "movement on vs off: {} pixels change, top third {top}, bottom third {bottom}",
        changed.len()
    );
    // Tolerances: the lag shows (> 50 pixels) and mostly at the legs (bottom third at least
    // twice the top third): not the whole body shifting.
    assert!(changed.len() > 50, "{} pixels", changed.len());
    assert!(bottom > 2 * top, "legs {bottom} vs back {top}");
}
