//! Shared helpers of the GPU tests: adapter-or-skip, image statistics, a compute runner.
#![allow(dead_code)]

use furbake_viewer::{
    BlendMode, FrameMotion, FrameStats, FurDraw, Gpu, Offscreen, ViewMesh, ViewSettings,
};

pub use furbake_viewer::testing::gpu_or_skip;
/// The tests' sphere, as the core bakes it (not every test file draws it).
#[allow(unused_imports)]
pub use furbake_viewer::testing::small_sphere as sphere;

pub const SIZE: u32 = 128;

/// Side view from +Z (image x = world x, image y = world -y), light from the camera side.
pub fn side_view(mesh: &ViewMesh) -> ViewSettings {
    let mut s = ViewSettings::for_mesh(mesh);
    s.camera.azimuth_deg = 0.0;
    s.camera.elevation_deg = 0.0;
    s.camera.distance = 4.5;
    s.light.azimuth_deg = 20.0;
    s.light.elevation_deg = 20.0;
    s.params.gravity_force = 0.0;
    s
}

pub fn render(
    gpu: Gpu,
    mesh: &ViewMesh,
    blend: BlendMode,
    runs: &[(ViewSettings, FrameMotion)],
    draw: FurDraw,
) -> Vec<(image::RgbaImage, FrameStats)> {
    let mut off = Offscreen::new(gpu, mesh, SIZE, SIZE, blend).expect("offscreen target");
    runs.iter()
        .map(|(s, m)| off.render(s, m, draw).expect("render"))
        .collect()
}

/// Linear-ish luminance in [0, 1] of an sRGB pixel (the tests compare relative changes).
pub fn luma(p: &image::Rgba<u8>) -> f32 {
    (0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32) / 255.0
}

/// Pixels that differ from the clear colour (the top-left pixel is background in every test
/// view) by more than 6/255 summed over RGB.
pub fn covered(img: &image::RgbaImage) -> Vec<(u32, u32)> {
    let bg = *img.get_pixel(0, 0);
    img.enumerate_pixels()
        .filter(|(_, _, p)| {
            (0..3)
                .map(|c| (p[c] as i32 - bg[c] as i32).abs())
                .sum::<i32>()
                > 6
        })
        .map(|(x, y, _)| (x, y))
        .collect()
}

pub fn centroid(px: &[(u32, u32)]) -> (f32, f32) {
    let n = px.len().max(1) as f32;
    let (sx, sy) = px
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x as f32, b + y as f32));
    (sx / n, sy / n)
}

/// Renders each settings with the fur and once skin-only, and returns per run the image and
/// the fur-only pixels (covered with fur, not covered by the skin alone).
pub fn render_fur(
    gpu: Gpu,
    mesh: &ViewMesh,
    blend: BlendMode,
    runs: &[(ViewSettings, FrameMotion)],
) -> Vec<(image::RgbaImage, Vec<(u32, u32)>)> {
    let mut off = Offscreen::new(gpu, mesh, SIZE, SIZE, blend).expect("offscreen target");
    runs.iter()
        .map(|(s, m)| {
            let (img, stats) = off.render(s, m, FurDraw::Merged).expect("render");
            assert_eq!(stats.draw_calls_fur(), mesh.fur_part_count());
            let (skin, _) = off.render(s, m, FurDraw::SkinOnly).expect("render");
            let skin: std::collections::HashSet<(u32, u32)> = covered(&skin).into_iter().collect();
            let fur = covered(&img)
                .into_iter()
                .filter(|p| !skin.contains(p))
                .collect();
            (img, fur)
        })
        .collect()
}

pub fn mean_luma(img: &image::RgbaImage, px: &[(u32, u32)]) -> f32 {
    px.iter()
        .map(|&(x, y)| luma(img.get_pixel(x, y)))
        .sum::<f32>()
        / px.len().max(1) as f32
}

/// The shared Fox (`../shared/assets/Fox.glb` from the repository root), baked through the
/// core library (`source::bake_source`, in a temporary file) with fur 2 % of its size; None
/// (with a printed reason) when the asset is not there, a failure with
/// `FURBAKE_REQUIRE_ASSETS=1`.
pub fn fox_or_skip(test: &str) -> Option<ViewMesh> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets/Fox.glb");
    if !path.is_file() {
        if std::env::var("FURBAKE_REQUIRE_ASSETS").as_deref() == Ok("1") {
            panic!(
                "{test}: FURBAKE_REQUIRE_ASSETS=1 but {} is missing",
                path.display()
            );
        }
        eprintln!("SKIPPED {test}: {} is missing", path.display());
        return None;
    }
    let params = furbake_core::BakeParams {
        length: furbake_core::Length::Relative(0.02),
        source: path.display().to_string(),
        ..Default::default()
    };
    Some(
        furbake_viewer::source::bake_source(path.to_str().expect("utf-8 path"), &params)
            .expect("baking the Fox"),
    )
}

/// Bounding box (x0, y0, x1, y1) of pixels.
pub fn bbox(px: &[(u32, u32)]) -> (u32, u32, u32, u32) {
    px.iter()
        .fold((u32::MAX, u32::MAX, 0, 0), |(a, b, c, d), &(x, y)| {
            (a.min(x), b.min(y), c.max(x), d.max(y))
        })
}

/// Pixels whose RGB differs by more than `threshold` (summed over channels).
pub fn diff_pixels(a: &image::RgbaImage, b: &image::RgbaImage, threshold: i32) -> Vec<(u32, u32)> {
    a.enumerate_pixels()
        .filter(|(x, y, p)| {
            let q = b.get_pixel(*x, *y);
            (0..3)
                .map(|c| (p[c] as i32 - q[c] as i32).abs())
                .sum::<i32>()
                > threshold
        })
        .map(|(x, y, _)| (x, y))
        .collect()
}
