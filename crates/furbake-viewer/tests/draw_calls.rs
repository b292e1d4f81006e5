//! Each fur part is one draw call; the merged buffer renders what the technique's
//! instanced extrusion renders. The draw counts are the draws the renderer encoded
//! (`FrameStats::draws`, recorded at each `draw_indexed`), checked against the mesh's index
//! ranges, and every blend mode is compared with a skin-only render of the same view.

mod common;

use common::*;
use furbake_viewer::mesh::NoiseKind;
use furbake_viewer::render::{DrawKind, EncodedDraw};
use furbake_viewer::{BlendMode, FrameMotion, FurDraw};

#[test]
fn fur_is_one_draw_call_after_the_skin() {
    let Some(gpu) = gpu_or_skip("fur_is_one_draw_call_after_the_skin") else {
        return;
    };
    let mesh = sphere(NoiseKind::Classic, 24);
    let s = side_view(&mesh);
    let mut off = furbake_viewer::Offscreen::new(gpu, &mesh, SIZE, SIZE, BlendMode::Blend).unwrap();
    let (img, stats) = off
        .render(&s, &FrameMotion::default(), FurDraw::Merged)
        .unwrap();
    let skin = mesh.skin_indices.len() as u32;
    let fur = mesh.fur_indices().len() as u32;
    // Each draw binds its part's material (the bake gives the skin and its fur one).
    let (skin_material, fur_material) = (mesh.parts[0].material, mesh.parts[1].material);
    assert_eq!(
        stats.draws,
        vec![
            EncodedDraw {
                kind: DrawKind::Skin,
                indices: 0..skin,
                instances: 0..1,
                material: skin_material,
            },
            EncodedDraw {
                kind: DrawKind::Fur,
                indices: skin..skin + fur,
                instances: 0..1,
                material: fur_material,
            },
        ],
        "the skin, then all 24 shells in one draw"
    );
    assert_eq!(mesh.fur_part_count(), 1, "one material: one fur part");
    assert_eq!((stats.draw_calls_fur(), stats.draw_calls_total()), (1, 2));
    assert_eq!(stats.fur_indices(), fur);
    let (bare, bare_stats) = off
        .render(&s, &FrameMotion::default(), FurDraw::SkinOnly)
        .unwrap();
    assert_eq!(bare_stats.draws.len(), 1, "skin only: no fur draw encoded");
    assert_eq!(bare_stats.draw_calls_fur(), 0);
    // The one fur draw is what puts the fur on screen.
    let changed = diff_pixels(&img, &bare, 6).len();
    assert!(changed > 1000, "the fur draw changed {changed} pixels");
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
    assert_eq!(
        (sa.draw_calls_fur(), sb.draw_calls_fur()),
        (mesh.fur_part_count(), 1),
        "one merged draw per fur part; the instanced way is one instanced draw"
    );
    let skin = mesh.skin_indices.len() as u32;
    assert_eq!(
        sb.draws[1],
        EncodedDraw {
            kind: DrawKind::FurInstanced,
            indices: 0..skin,
            instances: 0..16,
            material: mesh.parts[1].material,
        },
        "the technique's way: the skin triangles once per shell"
    );
    assert_eq!(
        sa.fur_indices(),
        sb.fur_indices(),
        "the same triangles either way"
    );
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
        let mut off = furbake_viewer::Offscreen::new(gpu, &mesh, SIZE, SIZE, blend).unwrap();
        let m = FrameMotion::default();
        let (img, stats) = off.render(&s, &m, FurDraw::Merged).unwrap();
        assert_eq!(stats.draw_calls_fur(), mesh.fur_part_count(), "{blend:?}");
        let (bare, _) = off.render(&s, &m, FurDraw::SkinOnly).unwrap();
        // Fur past the silhouette (covered now, background skin-only), and every pixel the
        // fur changed (over the skin too).
        let skin: std::collections::HashSet<_> = covered(&bare).into_iter().collect();
        let halo = covered(&img).iter().filter(|p| !skin.contains(p)).count();
        let changed = diff_pixels(&img, &bare, 6).len();
        counts.push((blend, halo, changed));
    }
    println!("fur pixels past the skin, pixels changed by the fur: {counts:?}");
    // Tolerances: about half the counts measured on lavapipe at 128x128 (see the report
    // line above); a render without fur has 0 of both.
    for &(blend, halo, changed) in &counts {
        assert!(halo > 300, "{blend:?}: {halo} fur pixels past the skin");
        assert!(
            changed > 2000,
            "{blend:?}: the fur changed only {changed} pixels"
        );
    }
}
