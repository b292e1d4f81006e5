//! Each part in its own material's colour: a textured skin shows its texture, a fur part takes
//! its material's base colour (factor × texture at the root's UV) unless `--fur-colour`, and
//! the shared Fox shows its texture on the skin and in the fur. Fresh bakes are read as the
//! writer writes them; a version-1 file (a fixture) keeps its version-1 look.

mod common;

use common::*;
use furbake_viewer::mesh::{ColourImage, NoiseKind, PartKind};
use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Offscreen, ViewMesh, ViewSettings};

/// A PNG whose top half is red and bottom half blue.
fn red_over_blue_png(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(w, h, |_, y| {
        if y < h / 2 {
            image::Rgba([230, 20, 20, 255])
        } else {
            image::Rgba([20, 20, 230, 255])
        }
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// The core's demo sphere with a red-over-blue base colour texture, baked (16 shells,
/// `strands`) into a file and read back as the viewer reads any file.
fn textured_sphere() -> ViewMesh {
    let mut mesh = furbake_core::demo::sphere(1.0, 48, 24);
    mesh.base_colour_texture = Some(furbake_core::mesh::Texture {
        bytes: red_over_blue_png(32, 16),
        mime_type: "image/png".into(),
        width: 32,
        height: 16,
    });
    bake_strands(furbake_core::pipeline::Input::Mesh(mesh), 0.2)
}

/// Bakes `input` as this file's fresh bakes are: 16 shells of `strands` fur `length` long, a
/// 128-texel noise, read back as the viewer reads any file.
fn bake_strands(input: furbake_core::pipeline::Input, length: f32) -> ViewMesh {
    let params = furbake_core::BakeParams {
        shells: furbake_core::Shells::Fixed(16),
        length: furbake_core::Length::Absolute(length),
        noise_kind: furbake_core::format::NoiseKind::Strands,
        noise_size: Some(128),
        ..Default::default()
    };
    furbake_viewer::source::bake(input, &params).unwrap()
}

/// The fur in its skin's material, as a version-2 file has it (FORMAT.md "Colour"). A
/// version-1 file is made to draw that way: the fur part takes the skin's material and every
/// shell vertex samples the texture at its root's (shell 0's) UV.
fn textured_fur(mut m: ViewMesh) -> ViewMesh {
    if m.extras.format_version == 1 {
        let material = m
            .parts
            .iter()
            .find(|p| p.kind == PartKind::Skin)
            .unwrap()
            .material;
        let v = m.extras.base_vertex_count as usize;
        let shells = (m.extras.shells as usize + 1) * v;
        for j in v..shells.min(m.colour_uvs.len()) {
            m.colour_uvs[j] = m.colour_uvs[j % v];
        }
        for p in m.parts.iter_mut().filter(|p| p.kind == PartKind::Fur) {
            p.material = material;
        }
        m.fur_colour_override = false;
    }
    let fur = m.parts.iter().find(|p| p.kind == PartKind::Fur).unwrap();
    assert!(!m.fur_colour_override);
    assert!(m.materials[fur.material].base_colour_texture.is_some());
    m
}

/// The fur in one flat colour, the shader's `base_colour` (`--fur-colour`; version 1).
fn flat_fur(mut m: ViewMesh) -> ViewMesh {
    m.fur_colour_override = true;
    m
}

fn front_view(m: &ViewMesh) -> ViewSettings {
    let mut s = side_view(m);
    s.camera.distance = 4.0;
    s
}

/// Mean linear-ish (r, g, b) in [0, 1] of some pixels.
fn mean_rgb(img: &image::RgbaImage, px: &[(u32, u32)]) -> [f32; 3] {
    let n = px.len().max(1) as f32;
    let mut sum = [0.0; 3];
    for &(x, y) in px {
        let p = img.get_pixel(x, y);
        for c in 0..3 {
            sum[c] += p[c] as f32 / 255.0;
        }
    }
    sum.map(|s| s / n)
}

/// The mesh's expectation: is the top of the sphere (y > 0.3) where the texture's top half
/// (red, v < 0.5) lands? From the UVs its skin vertices sample at.
fn top_samples_red(m: &ViewMesh) -> bool {
    let top: Vec<f32> = m
        .skin_indices
        .iter()
        .map(|&i| i as usize)
        .filter(|&i| m.positions[i][1] > 0.3)
        .map(|i| m.colour_uvs[i][1].rem_euclid(1.0))
        .collect();
    assert!(!top.is_empty());
    top.iter().filter(|&&t| t < 0.5).count() * 2 > top.len()
}

type Pixels = Vec<(u32, u32)>;

/// Pixels of `px` above and below the image row `y`.
fn split_rows(px: &[(u32, u32)], y: u32) -> (Pixels, Pixels) {
    px.iter().partition(|&&(_, py)| py < y)
}

#[test]
fn a_textured_skin_shows_its_texture() {
    let Some(gpu) = gpu_or_skip("a_textured_skin_shows_its_texture") else {
        return;
    };
    let m = textured_sphere();
    let skin = &m.materials[m.parts[0].material];
    let t: &ColourImage = skin
        .base_colour_texture
        .as_ref()
        .expect("skin texture read");
    assert_eq!((t.width, t.height), (32, 16));
    let top_red = top_samples_red(&m);
    let mut off = Offscreen::new(gpu, &m, SIZE, SIZE, BlendMode::Blend).unwrap();
    let (img, stats) = off
        .render(&front_view(&m), &FrameMotion::default(), FurDraw::SkinOnly)
        .unwrap();
    assert_eq!(stats.draws.len(), 1);
    let px = covered(&img);
    assert!(px.len() > 2000, "{} skin pixels", px.len());
    // Leave out a band at the equator, where the halves meet.
    let (top, _) = split_rows(&px, SIZE / 2 - 6);
    let (_, bottom) = split_rows(&px, SIZE / 2 + 6);
    let (t, b) = (mean_rgb(&img, &top), mean_rgb(&img, &bottom));
    println!("top half of the skin {t:?}, bottom half {b:?} (top samples red: {top_red})");
    let (red, blue) = if top_red { (t, b) } else { (b, t) };
    assert!(red[0] > 2.0 * red[2], "the red half is red: {red:?}");
    assert!(blue[2] > 2.0 * blue[0], "the blue half is blue: {blue:?}");
}

#[test]
fn a_version_1_file_shows_its_texture_on_the_skin_and_its_base_colour_in_the_fur() {
    let Some(gpu) = gpu_or_skip("a_version_1_file_shows_its_texture_on_the_skin") else {
        return;
    };
    // Written by the version-1 writer (furbake-core's look_tests): a red-over-blue texture.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../furbake-core/tests/data/v1/textured.glb");
    let m = furbake_viewer::source::load_source(&path).unwrap();
    assert_eq!(m.extras.format_version, 1);
    assert!(m.fur_colour_override, "version 1: the fur is base_colour");
    let top_red = top_samples_red(&m);
    let mut s = front_view(&m);
    let mut off = Offscreen::new(gpu, &m, SIZE, SIZE, BlendMode::Blend).unwrap();
    let (skin, _) = off
        .render(&s, &FrameMotion::default(), FurDraw::SkinOnly)
        .unwrap();
    let px = covered(&skin);
    let (top, _) = split_rows(&px, SIZE / 2 - 6);
    let (_, bottom) = split_rows(&px, SIZE / 2 + 6);
    let (t, b) = (mean_rgb(&skin, &top), mean_rgb(&skin, &bottom));
    println!("version-1 skin: top {t:?}, bottom {b:?}");
    let (red, blue) = if top_red { (t, b) } else { (b, t) };
    assert!(red[0] > 2.0 * red[2], "the red half is red: {red:?}");
    assert!(blue[2] > 2.0 * blue[0], "the blue half is blue: {blue:?}");
    // The fur follows `--set base_colour`, as version 1's only fur colour.
    let (a, _) = off
        .render(&s, &FrameMotion::default(), FurDraw::Merged)
        .unwrap();
    s.params.base_colour = [0.1, 0.9, 0.1];
    let (green, _) = off
        .render(&s, &FrameMotion::default(), FurDraw::Merged)
        .unwrap();
    let fur: Vec<_> = diff_pixels(&a, &green, 30);
    assert!(fur.len() > 500, "base_colour changed {} pixels", fur.len());
    let [r, g, _] = mean_rgb(&green, &fur);
    assert!(g > r, "green fur where it changed: {r} {g}");
}

#[test]
fn a_fur_part_takes_its_material_factor_unless_the_colour_is_overridden() {
    let Some(gpu) = gpu_or_skip("a_fur_part_takes_its_material_factor") else {
        return;
    };
    let mut mesh = sphere(NoiseKind::Strands, 16);
    let s = side_view(&mesh);
    let still = FrameMotion::default();
    // The bake gives the skin and its fur one material: the fur takes a copy of its own, so
    // its factor changes the fur alone.
    let fur_material = mesh.materials.len();
    mesh.materials
        .push(mesh.materials[mesh.parts[1].material].clone());
    mesh.parts[1].material = fur_material;
    let mut off = Offscreen::new(gpu, &mesh, SIZE, SIZE, BlendMode::Blend).unwrap();
    let (bare, _) = off.render(&s, &still, FurDraw::SkinOnly).unwrap();
    let skin: std::collections::HashSet<_> = covered(&bare).into_iter().collect();
    // (factor, override) -> the render and the mean colour of the fur past the skin.
    let mut runs = Vec::new();
    for factor in [[0.9, 0.4, 0.1, 1.0], [0.1, 0.4, 0.9, 1.0]] {
        mesh.materials[fur_material].base_colour_factor = factor;
        for over in [false, true] {
            mesh.fur_colour_override = over;
            off.mesh = off.renderer.upload(&off.gpu, &mesh).unwrap();
            let (img, stats) = off.render(&s, &still, FurDraw::Merged).unwrap();
            assert_eq!(stats.draw_calls_fur(), 1);
            let fur: Vec<_> = covered(&img)
                .into_iter()
                .filter(|p| !skin.contains(p))
                .collect();
            assert!(fur.len() > 300, "{} fur pixels", fur.len());
            let rgb = mean_rgb(&img, &fur);
            runs.push((factor, over, img, rgb));
        }
    }
    for (factor, over, _, rgb) in &runs {
        println!("factor {factor:?}, override {over}: mean fur {rgb:?}");
    }
    // The fur past the silhouette blends over the grey background, which pulls every mean
    // towards grey: compare red against blue. (Measured on lavapipe: +0.21 and -0.13.)
    let (orange, blue) = (runs[0].3, runs[2].3);
    assert!(
        orange[0] - orange[2] > 0.1,
        "an orange factor: orange fur {orange:?}"
    );
    assert!(blue[2] - blue[0] > 0.06, "a blue factor: blue fur {blue:?}");
    // With the override the fur takes the shader's base_colour: the factor changes nothing.
    assert!(runs[1].2 == runs[3].2, "override: the factor is ignored");
    assert!(runs[0].2 != runs[2].2, "no override: the factor shows");
}

/// Pearson correlation of two samples.
fn correlation(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len() as f32;
    let (ma, mb) = (a.iter().sum::<f32>() / n, b.iter().sum::<f32>() / n);
    let cov: f32 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f32 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f32 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt().max(1e-12)
}

/// Per pixel covered in both renders, (r - b) of the fur render against (r - b) of the
/// skin-only render: how far the fur's colour follows the skin texture under it.
fn chroma_follows_skin(fur: &image::RgbaImage, skin: &image::RgbaImage) -> f32 {
    let skin_px: std::collections::HashSet<_> = covered(skin).into_iter().collect();
    let both: Vec<_> = covered(fur)
        .into_iter()
        .filter(|p| skin_px.contains(p))
        .collect();
    let chroma = |img: &image::RgbaImage, &(x, y): &(u32, u32)| {
        let p = img.get_pixel(x, y);
        p[0] as f32 - p[2] as f32
    };
    let a: Vec<f32> = both.iter().map(|p| chroma(fur, p)).collect();
    let b: Vec<f32> = both.iter().map(|p| chroma(skin, p)).collect();
    correlation(&a, &b)
}

#[test]
fn fur_in_a_textured_material_samples_the_texture_at_its_roots() {
    let Some(gpu) = gpu_or_skip("fur_in_a_textured_material_samples_the_texture_at_its_roots")
    else {
        return;
    };
    let baked = textured_sphere();
    let top_red = top_samples_red(&baked);
    let (flat, textured) = (flat_fur(baked.clone()), textured_fur(baked));
    let s = front_view(&flat);
    let still = FrameMotion::default();
    let mut off = Offscreen::new(gpu, &flat, SIZE, SIZE, BlendMode::Blend).unwrap();
    let (skin, _) = off.render(&s, &still, FurDraw::SkinOnly).unwrap();
    let (flat_img, _) = off.render(&s, &still, FurDraw::Merged).unwrap();
    off.mesh = off.renderer.upload(&off.gpu, &textured).unwrap();
    let (tex_img, stats) = off.render(&s, &still, FurDraw::Merged).unwrap();
    assert_eq!(stats.draw_calls_fur(), 1);
    save_for_review(&tex_img, "textured_sphere_fur.png");
    // The fur's halves: red where its roots sample red, blue where they sample blue.
    let px = covered(&tex_img);
    let (top, _) = split_rows(&px, SIZE / 2 - 6);
    let (_, bottom) = split_rows(&px, SIZE / 2 + 6);
    let (t, b) = (mean_rgb(&tex_img, &top), mean_rgb(&tex_img, &bottom));
    println!("textured fur: top {t:?}, bottom {b:?}");
    let (red, blue) = if top_red { (t, b) } else { (b, t) };
    assert!(red[0] > 1.5 * red[2], "the red half's fur is red: {red:?}");
    assert!(
        blue[2] > 1.5 * blue[0],
        "the blue half's fur is blue: {blue:?}"
    );
    // Per pixel, the textured fur follows the skin under it; the flat (version-1) fur not.
    let (follows, flat_follows) = (
        chroma_follows_skin(&tex_img, &skin),
        chroma_follows_skin(&flat_img, &skin),
    );
    println!("chroma correlation with the skin: textured {follows:.2}, flat {flat_follows:.2}");
    assert!(follows > 0.8, "{follows}");
    assert!(follows > flat_follows + 0.3, "{follows} vs {flat_follows}");
}

#[test]
fn a_double_sided_skin_is_drawn_from_behind() {
    let Some(gpu) = gpu_or_skip("a_double_sided_skin_is_drawn_from_behind") else {
        return;
    };
    // From inside the sphere every skin triangle faces away from the camera.
    let mut mesh = sphere(NoiseKind::Classic, 4);
    let mut s = side_view(&mesh);
    s.camera.distance = 0.3;
    let skin_material = mesh.parts[0].material;
    let mut off = Offscreen::new(gpu, &mesh, SIZE, SIZE, BlendMode::Blend).unwrap();
    let mut counts = Vec::new();
    for double_sided in [false, true] {
        mesh.materials[skin_material].double_sided = double_sided;
        off.mesh = off.renderer.upload(&off.gpu, &mesh).unwrap();
        let (img, _) = off
            .render(&s, &FrameMotion::default(), FurDraw::SkinOnly)
            .unwrap();
        counts.push(covered(&img).len());
    }
    println!(
        "skin pixels seen from inside: single-sided {}, double-sided {}",
        counts[0], counts[1]
    );
    assert!(
        counts[0] < (SIZE * SIZE / 50) as usize,
        "culled: {}",
        counts[0]
    );
    assert!(
        counts[1] > (SIZE * SIZE * 9 / 10) as usize,
        "drawn: {}",
        counts[1]
    );
}

#[test]
fn the_fox_shows_its_texture_on_the_skin_and_in_the_fur() {
    let Some(gpu) = gpu_or_skip("the_fox_shows_its_texture_on_the_skin_and_in_the_fur") else {
        return;
    };
    let Some(fox) = fox_or_skip("the_fox_shows_its_texture_on_the_skin_and_in_the_fur") else {
        return;
    };
    let skin_look = &fox.materials[fox.parts[0].material];
    let t = skin_look
        .base_colour_texture
        .as_ref()
        .expect("the Fox's texture");
    assert!(t.width >= 64 && t.height >= 64, "{}x{}", t.width, t.height);
    let textured = textured_fur(fox.clone());
    let fox = flat_fur(fox);
    let mut s = ViewSettings::for_mesh(&fox);
    s.camera.azimuth_deg = 60.0;
    s.camera.elevation_deg = 10.0;
    let still = FrameMotion::default();
    let (w, h) = (256, 192);
    let mut off = Offscreen::new(gpu, &fox, w, h, BlendMode::Blend).unwrap();
    let (skin, _) = off.render(&s, &still, FurDraw::SkinOnly).unwrap();
    let (flat, _) = off.render(&s, &still, FurDraw::Merged).unwrap();
    off.mesh = off.renderer.upload(&off.gpu, &textured).unwrap();
    let (fur, _) = off.render(&s, &still, FurDraw::Merged).unwrap();
    save_for_review(&skin, "fox_skin.png");
    save_for_review(&fur, "fox_fur_textured.png");
    // The skin has the texture's spread of colours: its chest is pale, its legs dark, its
    // body orange. A flat colour would give one hue under the lighting.
    let px = covered(&skin);
    let chroma: Vec<f32> = px
        .iter()
        .map(|&(x, y)| {
            let p = skin.get_pixel(x, y);
            (p[0] as f32 - p[2] as f32) / (p[0] as f32 + p[2] as f32 + 1.0)
        })
        .collect();
    let mean = chroma.iter().sum::<f32>() / chroma.len() as f32;
    let spread =
        (chroma.iter().map(|c| (c - mean).powi(2)).sum::<f32>() / chroma.len() as f32).sqrt();
    println!(
        "Fox skin: {} pixels, chroma mean {mean:.2}, spread {spread:.3}",
        px.len()
    );
    assert!(
        spread > 0.1,
        "the skin shows the texture's colours: {spread}"
    );
    let (follows, flat_follows) = (
        chroma_follows_skin(&fur, &skin),
        chroma_follows_skin(&flat, &skin),
    );
    println!(
        "Fox fur chroma correlation with the skin: textured {follows:.2}, flat {flat_follows:.2}"
    );
    assert!(follows > 0.6, "{follows}");
    assert!(follows > flat_follows + 0.2, "{follows} vs {flat_follows}");
}

/// Saves a render under `$FURBAKE_REVIEW_DIR` when set (for looking at, not for the repo).
fn save_for_review(img: &image::RgbaImage, name: &str) {
    if let Ok(dir) = std::env::var("FURBAKE_REVIEW_DIR") {
        let path = std::path::Path::new(&dir).join(name);
        img.save(&path).unwrap();
        println!("wrote {}", path.display());
    }
}

/// The per-face colours (linear) of [`colour_box`]: +X red, +Y green, +Z blue, and the hidden
/// faces in between hues.
const FACE_COLOURS: [(usize, f32, [f32; 3]); 6] = [
    (0, 1.0, [0.8, 0.04, 0.04]),
    (1, 1.0, [0.04, 0.7, 0.04]),
    (2, 1.0, [0.04, 0.04, 0.8]),
    (0, -1.0, [0.6, 0.6, 0.04]),
    (1, -1.0, [0.04, 0.6, 0.6]),
    (2, -1.0, [0.6, 0.04, 0.6]),
];

/// A unit box (the core's demo cube) whose colour is its `COLOR_0` alone (VEC3 FLOAT, one
/// colour per face; white material, no texture: `demo::vertex_coloured_glb`), baked (16
/// shells, `strands`) and read back as the viewer reads any file.
fn colour_box(dir: &std::path::Path) -> ViewMesh {
    let cube = furbake_core::demo::cube(0.5);
    let normals = cube.normals.clone().expect("the cube's face normals");
    let n: Vec<[f32; 3]> = normals.iter().map(|v| v.to_array()).collect();
    let c: Vec<[f32; 3]> = n
        .iter()
        .map(|normal| {
            let face = FACE_COLOURS
                .into_iter()
                .find(|&(axis, sign, _)| normal[axis] == sign);
            face.expect("a colour for every face").2
        })
        .collect();
    let input = dir.join("box.glb");
    std::fs::write(&input, furbake_core::demo::vertex_coloured_glb(&cube, &c)).unwrap();
    bake_strands(furbake_core::pipeline::Input::File(input), 0.15)
}

/// Which of red, green, blue dominates a pixel, when one does by a clear margin.
fn dominant(p: &image::Rgba<u8>) -> Option<usize> {
    let c = [p[0] as i32, p[1] as i32, p[2] as i32];
    let k = (0..3).max_by_key(|&k| c[k]).unwrap();
    let second = (0..3).filter(|&j| j != k).map(|j| c[j]).max().unwrap();
    (c[k] > second + 24).then_some(k)
}

#[test]
fn a_colour_0_box_shows_each_face_colour_on_the_skin_and_in_the_fur() {
    let Some(gpu) = gpu_or_skip("a_colour_0_box_shows_each_face_colour") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let m = colour_box(dir.path());
    assert!(
        m.vertex_colours.is_some(),
        "the skin's COLOR_0 and the fur's COLOR_1 read"
    );
    // Seen from (+X, +Y, +Z): the red, green and blue faces.
    let mut s = ViewSettings::for_mesh(&m);
    s.camera.azimuth_deg = 45.0;
    s.camera.elevation_deg = 35.0;
    s.params.gravity_force = 0.0;
    let still = FrameMotion::default();
    let mut off = Offscreen::new(gpu, &m, SIZE, SIZE, BlendMode::Blend).unwrap();
    let (skin, _) = off.render(&s, &still, FurDraw::SkinOnly).unwrap();
    let (fur, _) = off.render(&s, &still, FurDraw::Merged).unwrap();
    save_for_review(&skin, "colour_box_skin.png");
    save_for_review(&fur, "colour_box_fur.png");
    // The skin: every covered pixel is one of the three faces' hues, and each shows.
    let skin_px = covered(&skin);
    assert!(skin_px.len() > 1500, "{} skin pixels", skin_px.len());
    let mut faces = [0usize; 3];
    let mut unclear = 0;
    for &(x, y) in &skin_px {
        match dominant(skin.get_pixel(x, y)) {
            Some(k) => faces[k] += 1,
            None => unclear += 1,
        }
    }
    println!("skin pixels by dominant channel {faces:?}, no clear hue {unclear}");
    assert!(
        faces.iter().all(|&f| f * 8 > skin_px.len()),
        "each face shows its colour: {faces:?} of {}",
        skin_px.len()
    );
    assert!(unclear * 10 < skin_px.len(), "{unclear} grey skin pixels");
    // The fur over each face has that face's hue, per pixel: the fur render's dominant
    // channel is the skin's under it (pixels where the fur changed the picture).
    let over: Vec<_> = diff_pixels(&skin, &fur, 30)
        .into_iter()
        .filter(|&(x, y)| dominant(skin.get_pixel(x, y)).is_some())
        .collect();
    assert!(over.len() > 500, "{} fur pixels over the faces", over.len());
    // Tips catch the highlight (white): count the fur pixels with a clear hue, which fur of a
    // uniform colour (white here) would not have.
    let hued: Vec<_> = over
        .iter()
        .filter(|&&(x, y)| dominant(fur.get_pixel(x, y)).is_some())
        .collect();
    let same = hued
        .iter()
        .filter(|&&&(x, y)| dominant(fur.get_pixel(x, y)) == dominant(skin.get_pixel(x, y)))
        .count();
    println!(
        "fur pixels over the faces: {}, of a clear hue {}, of the face's hue {same}",
        over.len(),
        hued.len()
    );
    assert!(
        hued.len() * 2 > over.len(),
        "the fur has its faces' hues: {} of {} fur pixels have a clear hue",
        hued.len(),
        over.len()
    );
    assert!(
        same * 100 > hued.len() * 95,
        "the fur takes its face's colour: {same} of {}",
        hued.len()
    );
}
