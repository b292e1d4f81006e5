//! The fur primitive is one draw call; the merged buffer renders what the technique's
//! instanced extrusion renders.

mod common;

use common::*;
use furbake_viewer::mesh::NoiseKind;
use furbake_viewer::{BlendMode, FrameMotion, FurDraw};

#[test]
fn fur_is_one_draw_call_after_the_skin() {
    let Some(gpu) = gpu_or_skip("fur_is_one_draw_call_after_the_skin") else {
        return;
    };
    let mesh = sphere(NoiseKind::Classic, 24);
    let s = side_view(&mesh);
    let out = render(
        gpu,
        &mesh,
        BlendMode::Blend,
        &[(s, FrameMotion::default())],
        FurDraw::Merged,
    );
    let stats = out[0].1;
    assert_eq!(stats.draw_calls_fur, 1, "all 24 shells in one draw");
    assert_eq!(stats.draw_calls_total, 2, "skin + fur");
    assert!(covered(&out[0].0).len() > 1000, "the sphere is on screen");
}

#[test]
fn merged_buffer_renders_like_the_instanced_technique() {
    let Some(gpu) = gpu_or_skip("merged_buffer_renders_like_the_instanced_technique") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 16);
    let mut s = side_view(&mesh);
    s.params.gravity_force = 0.1;
    let m = FrameMotion {
        fur_velocity: glam::Vec3::new(0.5, 0.0, 0.0),
        ..Default::default()
    };
    let mut off = furbake_viewer::Offscreen::new(gpu, &mesh, SIZE, SIZE, BlendMode::Blend).unwrap();
    let (a, sa) = off.render(&s, &m, FurDraw::Merged).unwrap();
    let (b, sb) = off.render(&s, &m, FurDraw::Instanced).unwrap();
    assert_eq!((sa.draw_calls_fur, sb.draw_calls_fur), (1, 1));
    // Same geometry up to float rounding of the extrusion: allow a few differing pixels on
    // strand edges but no systematic difference.
    let diff: Vec<i32> = a
        .pixels()
        .zip(b.pixels())
        .map(|(p, q)| (0..3).map(|c| (p[c] as i32 - q[c] as i32).abs()).sum())
        .collect();
    let mean = diff.iter().sum::<i32>() as f32 / diff.len() as f32;
    let big = diff.iter().filter(|&&d| d > 30).count();
    assert!(mean < 0.5, "mean abs difference {mean}");
    assert!(
        big < (SIZE * SIZE / 200) as usize,
        "{big} pixels differ strongly"
    );
}

#[test]
fn every_blend_mode_renders_fur() {
    let Some(gpu) = gpu_or_skip("every_blend_mode_renders_fur") else {
        return;
    };
    let mesh = sphere(NoiseKind::Classic, 16);
    let s = side_view(&mesh);
    drop(gpu);
    let mut counts = Vec::new();
    for blend in [BlendMode::Blend, BlendMode::AlphaTest, BlendMode::A2c] {
        let gpu = furbake_viewer::Gpu::headless().unwrap();
        let out = render(
            gpu,
            &mesh,
            blend,
            &[(s.clone(), FrameMotion::default())],
            FurDraw::Merged,
        );
        assert_eq!(out[0].1.draw_calls_fur, 1, "{blend:?}");
        counts.push(covered(&out[0].0).len());
    }
    // The skin disk alone covers ~pi*(r_px)^2; each mode adds fur around it.
    for c in &counts {
        assert!(*c > 1500, "{counts:?}");
    }
}
