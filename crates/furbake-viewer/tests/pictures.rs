//! Pictures that change the right way when a parameter changes. Every assertion is on a
//! measured image statistic (coverage centroid, pixel counts, mean luminance of a region),
//! with the tolerance stated next to it; no golden images. Renders are 128x128 on lavapipe.
//!
//! Geometry of the views: a unit sphere with fur length 0.3, camera on +Z at distance 4.5
//! (image x = world +x, image y = world -y); at 128 px the fur is ~5-8 px long.

mod common;

use common::*;
use furbake_viewer::mesh::NoiseKind;
use furbake_viewer::{BlendMode, FrameMotion, ViewSettings};
use glam::Vec3;

fn still() -> FrameMotion {
    FrameMotion::default()
}

/// Still, at time `t` (s): what the wind's clock reads.
fn at(t: f32) -> FrameMotion {
    FrameMotion {
        time: t,
        ..Default::default()
    }
}

/// The wind tests' renders: alpha-tested, fur and skin in one draw.
fn render_tested(
    gpu: furbake_viewer::Gpu,
    mesh: &furbake_viewer::ViewMesh,
    runs: &[(ViewSettings, FrameMotion)],
) -> Vec<image::RgbaImage> {
    render(
        gpu,
        mesh,
        BlendMode::AlphaTest,
        runs,
        furbake_viewer::FurDraw::Merged,
    )
    .into_iter()
    .map(|(img, _)| img)
    .collect()
}

/// For coverage measurements: an exposure so high that every fur pixel, lit or not, tone
/// maps to near white, so a mask does not depend on where the fur is lit (the clear colour
/// is not exposed).
fn mask_view(s: &ViewSettings) -> ViewSettings {
    let mut s = s.clone();
    s.exposure = 200.0;
    s
}

#[allow(dead_code)]
/// Mean luminance of covered pixels whose distance from the coverage centroid, as a fraction
/// of the farthest covered pixel, lies in `band`. The centre and radius come from `frame`
/// so two renders are compared over the same pixels.
fn band_luma(img: &image::RgbaImage, frame: &image::RgbaImage, band: (f32, f32)) -> f32 {
    let px = covered(frame);
    let (cx, cy) = centroid(&px);
    let r_max = px
        .iter()
        .map(|&(x, y)| ((x as f32 - cx).powi(2) + (y as f32 - cy).powi(2)).sqrt())
        .fold(0.0, f32::max);
    let sel: Vec<f32> = px
        .iter()
        .filter(|&&(x, y)| {
            let r = ((x as f32 - cx).powi(2) + (y as f32 - cy).powi(2)).sqrt() / r_max;
            r >= band.0 && r <= band.1
        })
        .map(|&(x, y)| luma(img.get_pixel(x, y)))
        .collect();
    assert!(sel.len() > 20, "band {band:?} has {} pixels", sel.len());
    sel.iter().sum::<f32>() / sel.len() as f32
}

#[test]
fn gravity_moves_the_fur_down() {
    let Some(gpu) = gpu_or_skip("gravity_moves_the_fur_down") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 24);
    let off = side_view(&mesh);
    let mut on = off.clone();
    on.params.gravity_force = 0.4;
    let out = render_fur(
        gpu,
        &mesh,
        BlendMode::AlphaTest,
        &[(mask_view(&off), still()), (mask_view(&on), still())],
    );
    let (a, b) = (centroid(&out[0].1), centroid(&out[1].1));
    println!(
        "fur-pixel centroid without gravity {a:?} ({} px), with {b:?} ({} px)",
        out[0].1.len(),
        out[1].1.len()
    );
    // The fur past the skin's silhouette (the technique's additive offset): the top fur
    // shortens, the side fur droops, the bottom fur hangs longer, so its centroid drops.
    // Tolerance: > 1 px (measured ~2 px; still renders are deterministic).
    assert!(b.1 > a.1 + 1.0, "centroid y {} -> {}", a.1, b.1);
    // Sideways: the noise is not mirror-symmetric, so the centroid moves a little either way
    // (1.08 px measured since strands shells test at their slab's floor, issue 12).
    assert!(
        (b.0 - a.0).abs() < 1.5,
        "no sideways drift: x {} -> {}",
        a.0,
        b.0
    );
}

#[test]
fn velocity_to_plus_x_moves_the_tips_to_minus_x() {
    let Some(gpu) = gpu_or_skip("velocity_to_plus_x_moves_the_tips_to_minus_x") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 24);
    let mut s = side_view(&mesh);
    s.params.movement_scale = 0.15;
    let moving = FrameMotion {
        fur_velocity: Vec3::new(2.0, 0.0, 0.0),
        ..Default::default()
    };
    let mut flipped = s.clone();
    flipped.params.movement_flip = [-1.0, 1.0, 1.0];
    let (s, flipped) = (mask_view(&s), mask_view(&flipped));
    let out = render_fur(
        gpu,
        &mesh,
        BlendMode::AlphaTest,
        &[(s.clone(), still()), (s, moving), (flipped, moving)],
    );
    let c: Vec<(f32, f32)> = out.iter().map(|(_, fur)| centroid(fur)).collect();
    println!("fur-pixel centroids still / +x / +x flipped: {c:?}");
    // Tolerance > 1 px each way (measured ~2 px).
    assert!(
        c[1].0 < c[0].0 - 1.0,
        "tips lag opposite to the motion: x {} -> {}",
        c[0].0,
        c[1].0
    );
    assert!(
        c[2].0 > c[0].0 + 1.0,
        "movement_flip x reverses it: x {} -> {}",
        c[0].0,
        c[2].0
    );
}

#[test]
fn back_sss_brightens_a_back_lit_rim() {
    let Some(gpu) = gpu_or_skip("back_sss_brightens_a_back_lit_rim") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 24);
    let mut s = side_view(&mesh);
    // Light from behind the sphere, a little to the right and above.
    s.light.azimuth_deg = 160.0;
    s.light.elevation_deg = 15.0;
    s.params.sss_intensity = 0.0;
    let mut sss = s.clone();
    sss.params.sss_intensity = 1.0;
    let out = render_fur(
        gpu,
        &mesh,
        BlendMode::Blend,
        &[(s, still()), (sss, still())],
    );
    // The rim: fur past the skin's silhouette (the same pixels in both renders).
    let rim = &out[0].1;
    let (a, b) = (mean_luma(&out[0].0, rim), mean_luma(&out[1].0, rim));
    let centre: Vec<(u32, u32)> = (54..74)
        .flat_map(|y| (54..74).map(move |x| (x, y)))
        .collect();
    let (ca, cb) = (mean_luma(&out[0].0, &centre), mean_luma(&out[1].0, &centre));
    println!(
        "rim luma {a} -> {b} ({} px); centre {ca} -> {cb}",
        rim.len()
    );
    // The rim gains at least 10 % (measured: see the printout); the centre, whose fur faces
    // away from the light (N.L = 0 there, and the technique multiplies SSS by N.L), changes
    // by less than 1/255.
    assert!(b > a * 1.1, "rim {a} -> {b}");
    assert!((cb - ca).abs() < 1.0 / 255.0, "centre {ca} -> {cb}");
}

#[test]
fn shadow_darkens_the_roots_more_than_the_tips() {
    let Some(gpu) = gpu_or_skip("shadow_darkens_the_roots_more_than_the_tips") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 24);
    // The centre of the skin's disk, lit from near the camera, seen through sparse fur (the
    // view reaches the roots between strands) and through dense fur (it stops near the tips):
    // the same light and normal, so the ratio shadowed / plain differs only by the layers seen.
    let view = |density: f32, shadow_colour: Option<[f32; 3]>, range: f32| {
        let mut s = side_view(&mesh);
        s.params.density = density;
        s.params.shadow_colour = shadow_colour.unwrap_or(s.params.shadow_colour);
        s.params.shadow_range = range;
        (s, still())
    };
    let plain = Some([1.0, 1.0, 1.0]);
    let runs = vec![
        view(0.4, plain, 1.0),
        view(0.4, None, 1.0),
        view(3.0, plain, 1.0),
        view(3.0, None, 1.0),
        view(0.4, None, 0.3),
    ];
    let out = render_fur(gpu, &mesh, BlendMode::AlphaTest, &runs);
    let centre: Vec<(u32, u32)> = (50..78)
        .flat_map(|y| (50..78).map(move |x| (x, y)))
        .collect();
    let rim = out[0].1.clone();
    let l = |i: usize, px: &[(u32, u32)]| mean_luma(&out[i].0, px);
    let (roots, tips) = (l(1, &centre) / l(0, &centre), l(3, &centre) / l(2, &centre));
    println!(
        "shadowed / plain at the centre: sparse fur (roots) {roots}, dense fur (tips) {tips}; \
         rim at range 1 {} vs 0.3 {}",
        l(1, &rim),
        l(4, &rim)
    );
    // Tolerances: 10 % darkening of the roots, 0.1 separation, 10 % for the range.
    assert!(roots < 0.9, "roots darken: ratio {roots}");
    assert!(
        roots < tips - 0.1,
        "roots darken more than tips: {roots} vs {tips}"
    );
    // A shorter shadow range keeps the darkening further up the strands.
    assert!(
        l(4, &rim) < l(1, &rim) * 0.9,
        "range 0.3 rim {} vs range 1 {}",
        l(4, &rim),
        l(1, &rim)
    );
}

#[test]
fn more_density_covers_more_pixels() {
    let Some(gpu) = gpu_or_skip("more_density_covers_more_pixels") else {
        return;
    };
    let mesh = sphere(NoiseKind::Classic, 24);
    let mut thin = side_view(&mesh);
    thin.params.density = 0.3;
    let mut thick = side_view(&mesh);
    thick.params.density = 3.0;
    // Alpha test makes coverage a yes/no per pixel, so the count is the coverage.
    let out = render_fur(
        gpu,
        &mesh,
        BlendMode::AlphaTest,
        &[(mask_view(&thin), still()), (mask_view(&thick), still())],
    );
    let (a, b) = (out[0].1.len(), out[1].1.len());
    println!("fur pixels past the skin: density 0.3 -> {a}, 3.0 -> {b}");
    // Tolerance: at least 20 % more fur pixels.
    assert!(b as f32 > a as f32 * 1.2, "{a} -> {b}");
}

#[test]
fn length_preserving_bend_keeps_strands_from_stretching() {
    let Some(gpu) = gpu_or_skip("length_preserving_bend_keeps_strands_from_stretching") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 24);
    let off = mask_view(&side_view(&mesh));
    let mut stretch = off.clone();
    stretch.params.gravity_force = 1.0;
    let mut bend = stretch.clone();
    bend.length_preserving = true;
    let out = render_fur(
        gpu,
        &mesh,
        BlendMode::AlphaTest,
        &[(off, still()), (stretch, still()), (bend, still())],
    );
    let lowest = |i: usize| covered(&out[i].0).iter().map(|p| p.1).max().unwrap_or(0) as i32;
    println!(
        "lowest covered row: no gravity {}, stretch {}, bend {}",
        lowest(0),
        lowest(1),
        lowest(2)
    );
    // Gravity 1.0 is >3x the fur length: stretched bottom fur hangs far lower (bounded at
    // BEND_CAP x its height), bent fur only reaches as far as its own length allows.
    // Tolerances: stretch >= 4 px lower; bend within 1 px of no gravity.
    assert!(
        lowest(1) >= lowest(0) + 4,
        "stretch {} vs {}",
        lowest(1),
        lowest(0)
    );
    assert!(
        lowest(2) <= lowest(0) + 1,
        "bend {} vs {}",
        lowest(2),
        lowest(0)
    );
}

#[test]
fn steady_wind_displaces_the_tips_as_the_reference_says() {
    let Some(gpu) = gpu_or_skip("steady_wind_displaces_the_tips_as_the_reference_says") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 24);
    let off = side_view(&mesh);
    // A steady wind blowing down: no gusts (phase 0) and no turbulence, so by the CPU
    // reference its offset is gravity's with g = strength * wind_gust(0).
    let mut wind = off.clone();
    wind.params.wind_direction = [0.0, -1.0, 0.0];
    wind.params.wind_strength = 0.4;
    wind.params.wind_gust_hz = 0.0;
    let mut gravity = off.clone();
    gravity.params.gravity_force = 0.4 * furbake_viewer::reference::wind_gust(0.0);
    let out = render_tested(
        gpu,
        &mesh,
        &[
            (off, at(0.0)),
            (wind.clone(), at(0.0)),
            (wind, at(1.7)),
            (gravity, at(0.0)),
        ],
    );
    let moved = diff_pixels(&out[0], &out[1], 6).len();
    let vs_reference = diff_pixels(&out[1], &out[3], 6).len();
    let steady = diff_pixels(&out[1], &out[2], 0).len();
    println!("wind vs none: {moved} px; wind vs the reference's gravity: {vs_reference} px");
    // The wind moves the fur (4488 pixels measured), exactly as far as the reference's gravity
    // (the same offset, up to float rounding: at most 2 pixels), and a steady wind is the same
    // at every time.
    assert!(moved > 50, "{moved}");
    assert!(vs_reference <= 2, "{vs_reference}");
    assert_eq!(steady, 0);
}

#[test]
fn gusts_change_the_picture_with_time_and_nothing_else_does() {
    let Some(gpu) = gpu_or_skip("gusts_change_the_picture_with_time_and_nothing_else_does") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 24);
    let calm = side_view(&mesh);
    let mut windy = calm.clone();
    windy.params.wind_direction = [1.0, 0.0, 0.0];
    windy.params.wind_strength = 0.3;
    windy.params.wind_gust_hz = 0.5;
    windy.params.wind_turbulence_scale = 0.5;
    // The time of the largest gust change from t = 0 by the reference, within 2 s.
    let gust = |t: f32| furbake_viewer::reference::wind_gust(2.0 * std::f32::consts::PI * 0.5 * t);
    let t1 = (1..=40)
        .map(|i| i as f32 * 0.05)
        .max_by(|a, b| {
            (gust(*a) - gust(0.0))
                .abs()
                .total_cmp(&(gust(*b) - gust(0.0)).abs())
        })
        .unwrap();
    let out = render_tested(
        gpu,
        &mesh,
        &[
            (calm.clone(), at(0.0)),
            (calm, at(t1)),
            (windy.clone(), at(0.0)),
            (windy.clone(), at(t1)),
            (windy, at(0.0)),
        ],
    );
    let changed = diff_pixels(&out[2], &out[3], 6).len();
    println!(
        "gust factor {:.3} at 0 s, {:.3} at {t1} s: {changed} px change",
        gust(0.0),
        gust(t1)
    );
    // Without wind the time changes nothing; with it the tips sway (tens of pixels at a
    // gust change of >= 0.3) and the same time gives the same picture.
    assert_eq!(diff_pixels(&out[0], &out[1], 0).len(), 0, "calm");
    assert!(changed > 20, "{changed}");
    assert_eq!(diff_pixels(&out[2], &out[4], 0).len(), 0, "deterministic");
}

#[test]
fn growth_zero_is_the_bare_skin_and_growth_shortens_the_fur() {
    let Some(gpu) = gpu_or_skip("growth_zero_is_the_bare_skin_and_growth_shortens_the_fur") else {
        return;
    };
    let mesh = sphere(NoiseKind::Strands, 24);
    let full = mask_view(&side_view(&mesh));
    assert_eq!(
        full.params.growth, 1.0,
        "the default is today's full-length fur"
    );
    let grown = |g: f32| {
        let mut s = full.clone();
        s.params.growth = g;
        (s, still())
    };
    let mut off = furbake_viewer::Offscreen::new(gpu, &mesh, SIZE, SIZE, BlendMode::AlphaTest)
        .expect("offscreen target");
    let mut draw = |(s, m): (ViewSettings, FrameMotion), draw| off.render(&s, &m, draw).unwrap().0;
    let skin = draw((full.clone(), still()), furbake_viewer::FurDraw::SkinOnly);
    let out: Vec<_> = [grown(1.0), grown(0.5), grown(0.0)]
        .into_iter()
        .map(|run| {
            let img = draw(run, furbake_viewer::FurDraw::Merged);
            let fur = diff_pixels(&img, &skin, 6);
            (img, fur)
        })
        .collect();
    let fur_px: Vec<usize> = out.iter().map(|(_, fur)| fur.len()).collect();
    println!("pixels the fur changes at growth 1 / 0.5 / 0: {fur_px:?}");
    assert_eq!(
        diff_pixels(&out[2].0, &skin, 0).len(),
        0,
        "growth 0: bare skin"
    );
    // Half-grown fur reaches half as far past the silhouette: it changes fewer pixels than
    // full-length fur (past the silhouette, a ring of about half the area), but some.
    assert!(fur_px[1] > 0 && fur_px[1] < fur_px[0], "{fur_px:?}");
}
