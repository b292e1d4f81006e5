//! The viewer shows the file as it is: every node that uses a mesh, and every
//! `EXT_mesh_gpu_instancing` instance, is drawn with its fur (the core's generated
//! `demo::placements_scene`, baked), in one draw per part; a skinned file is framed in the
//! pose shown. Renders are 160x120 on lavapipe.

mod common;

use common::*;
use furbake_core::demo::{placements_scene, PLACED_CENTRES, PLACED_RADIUS};
use furbake_viewer::render::DrawKind;
use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Offscreen, ViewMesh, ViewOptions};
use glam::Vec3;

const W: u32 = 160;
const H: u32 = 120;

/// The generated scene, baked through the core and read back as a file.
fn baked_placements() -> ViewMesh {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("placements.glb");
    std::fs::write(&input, placements_scene()).unwrap();
    let params = furbake_core::BakeParams {
        length: furbake_core::Length::Relative(0.05),
        shells: furbake_core::Shells::Fixed(12),
        source: input.display().to_string(),
        ..Default::default()
    };
    furbake_viewer::source::bake_source(input.to_str().unwrap(), &params).expect("baking")
}

#[test]
fn every_node_and_instance_is_drawn_with_its_fur() {
    let Some(gpu) = gpu_or_skip("every_node_and_instance_is_drawn_with_its_fur") else {
        return;
    };
    let mesh = baked_placements();
    // Seen from +Z, centred on the scene, from a fixed distance (not the framing's).
    let mut s = furbake_viewer::ViewSettings::for_mesh(&mesh);
    s.camera.target = Vec3::ZERO;
    s.camera.azimuth_deg = 0.0;
    s.camera.elevation_deg = 0.0;
    s.camera.distance = 8.0;
    s.params.gravity_force = 0.0;
    s.exposure = 4.0;
    let mut off = Offscreen::new(gpu, &mesh, W, H, BlendMode::AlphaTest).unwrap();
    let still = FrameMotion::default();
    let (skin, _) = off.render(&s, &still, FurDraw::SkinOnly).unwrap();
    let (furry, stats) = off.render(&s, &still, FurDraw::Merged).unwrap();
    let view_proj = s.camera.view_proj(W as f32 / H as f32);
    let to_px = |p: Vec3| {
        let c = view_proj.project_point3(p);
        ((c.x + 1.0) * 0.5 * W as f32, (1.0 - c.y) * 0.5 * H as f32)
    };
    // Pixels the fur adds or changes, and pixels the skin covers.
    let fur = diff_pixels(&furry, &skin, 30);
    let skin_px = covered(&skin);
    let reach = {
        let (a, b) = (to_px(Vec3::ZERO), to_px(Vec3::X * PLACED_RADIUS * 1.5));
        b.0 - a.0
    };
    let near = |px: &[(u32, u32)], c: (f32, f32)| {
        px.iter()
            .filter(|&&(x, y)| {
                let (dx, dy) = (x as f32 + 0.5 - c.0, y as f32 + 0.5 - c.1);
                dx * dx + dy * dy < reach * reach
            })
            .count()
    };
    let counts: Vec<(usize, usize)> = PLACED_CENTRES
        .iter()
        .map(|&c| {
            let at = to_px(Vec3::from(c));
            (near(&skin_px, at), near(&fur, at))
        })
        .collect();
    println!("(skin, fur) pixels at each placement: {counts:?} (disc radius {reach:.1} px)");
    for (c, (skin, fur)) in PLACED_CENTRES.iter().zip(&counts) {
        assert!(*skin > 100, "no skin drawn at {c:?}: {skin} pixels");
        assert!(*fur > 100, "no fur drawn at {c:?}: {fur} pixels");
    }
    // One fur draw per fur part, each covering every placement of its mesh (GPU instancing).
    let fur_draws: Vec<_> = stats
        .draws
        .iter()
        .filter(|d| d.kind == DrawKind::Fur)
        .collect();
    assert_eq!(fur_draws.len(), 2, "{:?}", stats.draws);
    let placed: u32 = fur_draws.iter().map(|d| d.instances.len() as u32).sum();
    assert_eq!(placed as usize, PLACED_CENTRES.len(), "{:?}", stats.draws);
    // The skins: shared (its kept and its mirrored placement, one draw each), instanced.
    assert_eq!(
        stats
            .draws
            .iter()
            .filter(|d| d.kind == DrawKind::Skin)
            .count(),
        3,
        "{:?}",
        stats.draws
    );
}

#[test]
fn the_framing_holds_every_placement() {
    let mesh = baked_placements();
    let (lo, hi) = mesh.bounds();
    for c in PLACED_CENTRES {
        let c = Vec3::from(c);
        for p in [
            c - Vec3::splat(PLACED_RADIUS),
            c + Vec3::splat(PLACED_RADIUS),
        ] {
            assert!(
                p.cmpge(lo - 1e-4).all() && p.cmple(hi + 1e-4).all(),
                "{p} outside the bounds {lo}..{hi}"
            );
        }
    }
}

#[test]
fn a_skinned_file_is_framed_whole_in_the_pose_shown() {
    let Some(gpu) = gpu_or_skip("a_skinned_file_is_framed_whole_in_the_pose_shown") else {
        return;
    };
    let Some(fox) = fox_or_skip("a_skinned_file_is_framed_whole_in_the_pose_shown") else {
        return;
    };
    let mut off = Offscreen::new(gpu, &fox, W, H, BlendMode::AlphaTest).unwrap();
    for (animation, time) in [("Walk", 0.4), ("Run", 0.3), ("none", 0.0)] {
        let opts = ViewOptions {
            animation: Some(animation.into()),
            time,
            ..ViewOptions::new("Fox.glb")
        };
        let s = opts.settings(&fox).unwrap();
        if let Some(mut skin) = opts.skin_motion(&fox).unwrap() {
            skin.advance_to(time);
            off.set_joints(&skin.joints()).unwrap();
        }
        let (img, _) = off
            .render(&s, &FrameMotion::default(), FurDraw::Merged)
            .unwrap();
        let px = covered(&img);
        let (x0, y0, x1, y1) = bbox(&px);
        println!("{animation} at {time} s: silhouette {x0}..={x1} x {y0}..={y1} in {W}x{H}");
        assert!(
            px.len() > 500,
            "{animation}: the fox is {} pixels",
            px.len()
        );
        assert!(
            x0 > 0 && y0 > 0 && x1 < W - 1 && y1 < H - 1,
            "{animation}: the silhouette touches the frame's edge"
        );
        // Centred: the silhouette's box centre within a tenth of the frame of its centre.
        let (cx, cy) = ((x0 + x1) as f32 * 0.5, (y0 + y1) as f32 * 0.5);
        assert!(
            (cx - W as f32 * 0.5).abs() < W as f32 * 0.1
                && (cy - H as f32 * 0.5).abs() < H as f32 * 0.1,
            "{animation}: centred at ({cx}, {cy})"
        );
    }
}
