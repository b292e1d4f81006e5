//! Fins and levels of detail on real bakes (the core's `--fins --lods`, baked in a temporary
//! file and read back): fins show only near silhouettes, each level draws the shells it
//! claims, and a coarser level keeps the fur's coverage. Renders are 128x128 on lavapipe.

mod common;

use common::*;
use furbake_viewer::{BlendMode, FinMode, FrameMotion, FurDraw, Offscreen, ViewMesh, ViewSettings};

fn bake(mesh: &furbake_core::mesh::Mesh, shells: u32) -> ViewMesh {
    let params = furbake_core::BakeParams {
        shells: furbake_core::Shells::Fixed(shells),
        fins: true,
        lods: true,
        length: furbake_core::Length::Relative(0.05),
        source: "test".into(),
        ..Default::default()
    };
    let input = furbake_core::pipeline::Input::Mesh(mesh.clone());
    furbake_viewer::source::bake(input, &params).unwrap()
}

/// Camera on +Z looking at the origin.
fn front(mesh: &ViewMesh, azimuth: f32) -> ViewSettings {
    let mut s = ViewSettings::for_mesh(mesh);
    s.camera.azimuth_deg = azimuth;
    s.camera.elevation_deg = 0.0;
    s.camera.target = glam::Vec3::ZERO;
    s.params.gravity_force = 0.0;
    s
}

/// Pixels the fins cover: the fins-only debug view draws them magenta over the skin.
fn fin_pixels(off: &mut Offscreen, s: &ViewSettings) -> Vec<(u32, u32)> {
    let mut fins = s.clone();
    fins.fins = FinMode::Only;
    let (img, _) = off
        .render(&fins, &FrameMotion::default(), FurDraw::Merged)
        .unwrap();
    img.enumerate_pixels()
        .filter(|(_, _, p)| {
            let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
            r - g > 60 && b - g > 60
        })
        .map(|(x, y, _)| (x, y))
        .collect()
}

#[test]
fn fins_show_at_the_silhouette_not_in_the_middle() {
    let Some(gpu) = gpu_or_skip("fins_show_at_the_silhouette_not_in_the_middle") else {
        return;
    };
    let sphere = bake(&furbake_core::demo::sphere(1.0, 32, 16), 16);
    let fins = sphere
        .extras
        .fins
        .clone()
        .expect("a --fins bake has extras.fins");
    assert!(fins.edges > 0);
    assert!(
        sphere.kinds[fins.first_vertex as usize..]
            .iter()
            .all(|&k| k == 1.0),
        "every vertex after first_vertex is a fin"
    );
    assert!(sphere.kinds[..fins.first_vertex as usize]
        .iter()
        .all(|&k| k == 0.0));
    let s = front(&sphere, 0.0);
    let mut off = Offscreen::new(gpu, &sphere, SIZE, SIZE, BlendMode::Blend).unwrap();
    let px = fin_pixels(&mut off, &s);
    let (skin, _) = off
        .render(&s, &FrameMotion::default(), FurDraw::SkinOnly)
        .unwrap();
    let disk = covered(&skin);
    let (cx, cy) = centroid(&disk);
    let radius = (disk.len() as f32 / std::f32::consts::PI).sqrt();
    let r =
        |p: &(u32, u32)| ((p.0 as f32 - cx).powi(2) + (p.1 as f32 - cy).powi(2)).sqrt() / radius;
    let centre = px.iter().filter(|p| r(p) < 0.6).count();
    let rim = px.iter().filter(|p| r(p) > 0.85).count();
    println!(
        "sphere radius {radius:.1} px: {} fin pixels, {centre} inside 0.6 r, {rim} beyond 0.85 r",
        px.len()
    );
    // Tolerances: fins do show (> 100 px at the rim, measured ~700); inside 0.6 r (where
    // |V.N| > 0.8, so the weight is below 0.2^4 = 0.0016) not one fin pixel.
    assert!(rim > 100, "fins at the silhouette: {rim}");
    assert_eq!(centre, 0, "no fins facing the viewer");
}

#[test]
fn cube_fins_show_at_grazing_views_only() {
    let Some(gpu) = gpu_or_skip("cube_fins_show_at_grazing_views_only") else {
        return;
    };
    // Each face's diagonal is an edge between two coplanar triangles: its fin's normal is
    // the face normal. Seen face-on the fin faces the viewer (weight 0), so fins show only
    // along the outline (the side faces' diagonals, seen edge-on); with the front face 70
    // degrees away its diagonal's fin stands across the line of sight (weight
    // (1 - cos 70)^4 = 0.19) inside the cube's outline.
    let cube = bake(&furbake_core::demo::cube(1.0), 16);
    let mut off = Offscreen::new(gpu, &cube, SIZE, SIZE, BlendMode::Blend).unwrap();
    let mut counts = Vec::new();
    for az in [0.0, 70.0] {
        let s = front(&cube, az);
        let fins = fin_pixels(&mut off, &s);
        let (skin, _) = off
            .render(&s, &FrameMotion::default(), FurDraw::SkinOnly)
            .unwrap();
        let skin: std::collections::HashSet<(i32, i32)> = covered(&skin)
            .into_iter()
            .map(|(x, y)| (x as i32, y as i32))
            .collect();
        // Interior: the skin covers the whole 7x7 neighbourhood (3 px from the outline).
        let interior = fins
            .iter()
            .filter(|&&(x, y)| {
                (-3..=3).all(|dy| (-3..=3).all(|dx| skin.contains(&(x as i32 + dx, y as i32 + dy))))
            })
            .count();
        println!(
            "cube at azimuth {az}: {} fin pixels, {interior} inside the outline",
            fins.len()
        );
        counts.push((fins.len(), interior));
    }
    // Tolerances (measured: face-on 8 pixels, all on the outline; at 70 degrees 290, 37
    // inside): none inside face-on, > 20 inside and 4x as many in all at the grazing view.
    assert!(counts[1].0 > 4 * counts[0].0.max(1), "{counts:?}");
    assert_eq!(counts[0].1, 0, "face-on: no fin inside the outline");
    assert!(
        counts[1].1 > 20,
        "grazing: the front diagonal's fin shows inside"
    );
}

#[test]
fn each_level_draws_its_shells_and_keeps_the_coverage() {
    let Some(gpu) = gpu_or_skip("each_level_draws_its_shells_and_keeps_the_coverage") else {
        return;
    };
    let sphere = bake(&furbake_core::demo::sphere(1.0, 32, 16), 32);
    let v = sphere.extras.base_vertex_count as usize;
    let n = sphere.extras.shells as usize;
    let fins = sphere.extras.fins.clone().unwrap();
    assert!(sphere.lods.len() >= 3, "{} levels", sphere.lods.len());
    for l in &sphere.lods {
        // The shells a level's indices reach, and its fins.
        let mut shells: Vec<usize> = l
            .indices
            .iter()
            .filter(|&&i| i < fins.first_vertex)
            .map(|&i| i as usize / v)
            .collect();
        shells.dedup();
        let step = 1 << l.level;
        let claimed: Vec<usize> = (step..=n).step_by(step).collect();
        assert_eq!(
            shells, claimed,
            "level {} draws shells 2^k, 2*2^k, ...",
            l.level
        );
        assert_eq!(shells.len() as u32, l.shells);
        assert!(
            l.indices.iter().any(|&i| i >= fins.first_vertex),
            "level {} keeps the fins",
            l.level
        );
    }
    // Coverage counted in the rendered image (fur pixels past the skin), not with the core's
    // coverage model that chose the densities.
    let mut off = Offscreen::new(gpu, &sphere, SIZE, SIZE, BlendMode::AlphaTest).unwrap();
    let fur_pixels = |off: &mut Offscreen, level: u32, density_scale: f32| {
        let mut s = front(&sphere, 0.0);
        s.lod = Some(level);
        s.fins = FinMode::Off;
        s.params.density *= density_scale;
        let m = FrameMotion::default();
        let (img, stats) = off.render(&s, &m, FurDraw::Merged).unwrap();
        let (skin, _) = off.render(&s, &m, FurDraw::SkinOnly).unwrap();
        let skin: std::collections::HashSet<_> = covered(&skin).into_iter().collect();
        let fur = covered(&img).iter().filter(|p| !skin.contains(p)).count();
        (fur, stats)
    };
    let mut coverage = Vec::new();
    for l in &sphere.lods {
        let (fur, stats) = fur_pixels(&mut off, l.level, 1.0);
        assert_eq!(
            stats.draw_calls_fur(),
            sphere.fur_part_count(),
            "one draw per fur part at every level"
        );
        let range = &stats.draws[1].indices;
        assert_eq!(
            range.len(),
            l.indices.len(),
            "level {} draws its own indices",
            l.level
        );
        assert_eq!(
            stats.fur_indices() as usize,
            l.indices.len(),
            "level {}",
            l.level
        );
        coverage.push(fur);
    }
    // Control: level 1 at level 0's density (its own density factor undone).
    let factor = sphere.lods[1].density_factor(&sphere.lods[0]);
    let (unmatched, _) = fur_pixels(&mut off, sphere.lods[1].level, 1.0 / factor);
    println!(
        "fur pixels past the skin by level: {coverage:?}; level 1 at level 0's density \
         (factor {factor:.3} undone): {unmatched}"
    );
    // Tolerances: every level within 15 % of level 0's fur pixels.
    let c0 = coverage[0] as f32;
    assert!(c0 > 100.0, "{coverage:?}");
    for (k, &c) in coverage.iter().enumerate() {
        assert!(
            (c as f32 - c0).abs() <= 0.15 * c0,
            "level {k}: {c} fur pixels vs level 0's {c0}"
        );
    }
    // Each level's shells have the slab opacity of its own shell count (FORMAT.md "Shell
    // opacity"), which keeps the look by itself: the density factor is only a small trim, and
    // level 1 without it still covers like level 0.
    assert!(
        factor > 0.8 && factor < 1.25,
        "the density trim should be small: {factor}"
    );
    // (Measured on lavapipe: level 1 matched 320, unmatched 313.)
    assert!(
        (unmatched as f32 - c0).abs() <= 0.15 * c0,
        "level 1 at level 0's density: {unmatched} vs level 0's {c0}"
    );
}

/// Splits a one-part mesh into two skin parts and two fur parts (each list cut at a triangle
/// near its middle), the second of each in a copy of the first's material.
fn split_in_two(m: &mut ViewMesh) {
    use furbake_viewer::mesh::{PartKind, ViewPart};
    let half = |len: usize| (len / 6) * 3;
    let (skin, fur) = (m.parts[0].clone(), m.parts[1].clone());
    assert_eq!((skin.kind, fur.kind), (PartKind::Skin, PartKind::Fur));
    let copy = |m: &mut ViewMesh, i: usize| {
        let mut look = m.materials[i].clone();
        look.name += " (copy)";
        m.materials.push(look);
        m.materials.len() - 1
    };
    let (skin_copy, fur_copy) = (copy(m, skin.material), copy(m, fur.material));
    let cut = |r: &std::ops::Range<usize>| {
        let mid = r.start + half(r.len());
        (r.start..mid, mid..r.end)
    };
    let (s0, s1) = cut(&skin.ranges[0]);
    let (f0, f1): (Vec<_>, Vec<_>) = fur.ranges.iter().map(cut).unzip();
    m.parts = vec![
        ViewPart {
            ranges: vec![s0],
            ..skin.clone()
        },
        ViewPart {
            ranges: vec![s1],
            material: skin_copy,
            ..skin
        },
        ViewPart {
            ranges: f0,
            ..fur.clone()
        },
        ViewPart {
            ranges: f1,
            material: fur_copy,
            ..fur
        },
    ];
}

#[test]
fn each_part_is_one_draw_in_its_material_at_every_level() {
    use furbake_viewer::render::{DrawKind, EncodedDraw};
    let Some(gpu) = gpu_or_skip("each_part_is_one_draw_in_its_material_at_every_level") else {
        return;
    };
    let whole = bake(&furbake_core::demo::sphere(1.0, 32, 16), 16);
    assert!(whole.lods.len() >= 2, "{} levels", whole.lods.len());
    let mut parts = whole.clone();
    split_in_two(&mut parts);
    assert_eq!(parts.fur_part_count(), 2);
    let still = FrameMotion::default();
    let mut off = Offscreen::new(gpu, &whole, SIZE, SIZE, BlendMode::Blend).unwrap();
    let mut whole_images = Vec::new();
    for l in &whole.lods {
        let mut s = front(&whole, 30.0);
        s.lod = Some(l.level);
        whole_images.push(off.render(&s, &still, FurDraw::Merged).unwrap().0);
    }
    off.mesh = off.renderer.upload(&off.gpu, &parts).unwrap();
    for (k, l) in parts.lods.iter().enumerate() {
        let mut s = front(&parts, 30.0);
        s.lod = Some(l.level);
        let (img, stats) = off.render(&s, &still, FurDraw::Merged).unwrap();
        // The index buffer holds the skin list, then each level's list.
        let level_start = off.mesh.lods()[k].range.start as usize;
        let draw = |kind, r: &std::ops::Range<usize>, start: usize, material| EncodedDraw {
            kind,
            indices: (start + r.start) as u32..(start + r.end) as u32,
            instances: 0..1,
            material,
        };
        let p = &parts.parts;
        assert_eq!(
            stats.draws,
            vec![
                draw(DrawKind::Skin, &p[0].ranges[0], 0, p[0].material),
                draw(DrawKind::Skin, &p[1].ranges[0], 0, p[1].material),
                draw(DrawKind::Fur, &p[2].ranges[k], level_start, p[2].material),
                draw(DrawKind::Fur, &p[3].ranges[k], level_start, p[3].material),
            ],
            "level {}: the skin parts, then each fur part's range in this level",
            l.level
        );
        assert_eq!(stats.fur_indices() as usize, l.indices.len());
        // The same triangles in the same order and the same colours: the same picture.
        assert!(
            img == whole_images[k],
            "level {}: two parts in equal materials draw like one",
            l.level
        );
    }
    // A different colour on the second fur part shows.
    let fur_copy = parts.parts[3].material;
    parts.materials[fur_copy].base_colour_factor = [0.1, 0.2, 0.9, 1.0];
    parts.fur_colour_override = false;
    off.mesh = off.renderer.upload(&off.gpu, &parts).unwrap();
    let (img, _) = off
        .render(&front(&parts, 30.0), &still, FurDraw::Merged)
        .unwrap();
    // The second part is the outer half of the shells: the thin tips, a few hundred pixels at
    // most; without its material's colour, none would change.
    let changed = diff_pixels(&img, &whole_images[0], 6).len();
    assert!(changed > 50, "the blue fur part changed {changed} pixels");
}
