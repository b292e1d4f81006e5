//! Combing at bake time (`--comb`, issue 25): combed fur leans the way the flow map says, a flat
//! map bakes the uncombed file byte for byte, and every combed bake of the shared assets passes
//! the validator and the inspected format rules, keeps what the input had and does not fold.

mod common;

use std::path::Path;

use common::scene::{write_surface, write_textured_scene, Surface};
use common::*;
use furbake_core::format::COMB_MAX_LEAN_DEG;
use furbake_core::inspect;

/// A flow map of `size` px, each quadrant one flow (R, G as painted: 128 neutral).
fn write_flow_map(path: &Path, size: u32, quadrants: [[u8; 2]; 4]) {
    let img = image::RgbImage::from_fn(size, size, |x, y| {
        let q = (x >= size / 2) as usize + 2 * (y >= size / 2) as usize;
        image::Rgb([quadrants[q][0], quadrants[q][1], 128])
    });
    img.save(path).unwrap();
}

fn bake(input: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--json",
        "--shells",
        "8",
    ];
    args.extend_from_slice(extra);
    serde_json::from_str(&furbake_ok(&args)).unwrap()
}

#[test]
fn combed_fur_leans_the_way_the_map_says() {
    let dir = tempfile::tempdir().unwrap();
    // The 1 x 1 grid in the XY plane facing +Z: U runs along +X, V along -Y, so a flow's R
    // (towards +U) is +X and its G (towards the top of the image, -V) is +Y.
    let input = write_surface(dir.path(), Surface::TransformedQuad);
    let map = dir.path().join("flow.png");
    // Top left: +U; top right: up the image; bottom left: down and left, at 0.7 each;
    // bottom right: neutral.
    let painted: [[f32; 2]; 4] = [[1.0, 0.0], [0.0, 1.0], [-0.7, -0.7], [0.0, 0.0]];
    write_flow_map(&map, 64, [[255, 128], [128, 255], [38, 38], [128, 128]]);
    let out = dir.path().join("combed.glb");
    let strength = 0.8;
    let summary = bake(
        &input,
        &out,
        &[
            "--comb",
            map.to_str().unwrap(),
            "--comb-strength",
            &strength.to_string(),
        ],
    );
    assert_whole(&input, &out, "combed quad");
    assert!(summary["inverted_fraction"].as_f64().unwrap() < 0.005);
    let f = inspect::read_baked(&out).unwrap();
    let record = f.extras.comb.as_ref().expect("the file records its comb");
    assert_eq!(record.source, map.to_str().unwrap());
    assert_eq!(record.strength, strength);
    // The shells as a stock viewer draws them: each base vertex's POSITION on the innermost
    // and the outermost shell (FORMAT.md "Layout": shell k at first_vertex + (k - 1) * V).
    let (view, shells) = (&f.furs[0], f.extras.shells as usize);
    let base = view.record.base_vertex_count as usize;
    let at =
        |k: usize, j: usize| glam::Vec3::from(f.positions[view.first_vertex + (k - 1) * base + j]);
    let mut checked = [0usize; 4];
    for j in 0..base {
        let (inner, outer) = (at(1, j), at(shells, j));
        let d = (outer - inner).normalize();
        // What the renderers extrude along is what the shells show.
        let fur = glam::Vec3::from(f.directions[view.first_vertex + j]);
        assert!(
            fur.distance(d) < 1e-3,
            "base vertex {j}: _FUR {fur} but the shells run {d}"
        );
        let (u, v) = (inner.x + 0.5, 0.5 - inner.y);
        // Marked texels: well inside a quadrant (the sampling blends across its edges).
        let inside = |c: f32| (0.1..0.4).contains(&c) || (0.6..0.9).contains(&c);
        if !(inside(u) && inside(v)) {
            continue;
        }
        let q = (u >= 0.5) as usize + 2 * (v >= 0.5) as usize;
        checked[q] += 1;
        let [x, y] = painted[q];
        let magnitude = x.hypot(y).min(1.0);
        let lean = d.angle_between(glam::Vec3::Z).to_degrees();
        if magnitude == 0.0 {
            assert!(lean < 1e-2, "neutral texel at ({u}, {v}) leans {lean}°");
            continue;
        }
        // The shells' direction across the surface, against the painted one.
        let across = glam::Vec2::new(d.x, d.y);
        let off = across.angle_to(glam::Vec2::new(x, y)).to_degrees().abs();
        assert!(off <= 10.0, "({u}, {v}): {off}° from the painted direction");
        let asked = strength * magnitude * COMB_MAX_LEAN_DEG;
        assert!(
            (lean - asked).abs() < 2.0,
            "({u}, {v}): leans {lean}°, asked {asked}°"
        );
    }
    assert!(
        checked.iter().all(|&n| n >= 4),
        "texels checked: {checked:?}"
    );
}

/// Give the glTF surface at `path` a `TANGENT` of `tangent` on every vertex.
fn add_tangents(path: &Path, tangent: [f32; 4]) {
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let uri = json["buffers"][0]["uri"].as_str().unwrap().to_string();
    let (_, data) = uri.split_once("base64,").unwrap();
    let mut bin = base64::decode(data).unwrap();
    let count = json["accessors"][0]["count"].as_u64().unwrap() as usize;
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let offset = bin.len();
    for _ in 0..count {
        bin.extend(tangent.iter().flat_map(|c| c.to_le_bytes()));
    }
    let views = json["bufferViews"].as_array_mut().unwrap();
    views.push(serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": count * 16, "target": 34962}));
    let view = views.len() - 1;
    let accessors = json["accessors"].as_array_mut().unwrap();
    accessors.push(serde_json::json!({"bufferView": view, "componentType": 5126, "count": count, "type": "VEC4"}));
    let accessor = accessors.len() - 1;
    json["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = serde_json::json!(accessor);
    json["buffers"][0]["byteLength"] = serde_json::json!(bin.len());
    json["buffers"][0]["uri"] = serde_json::json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::encode(&bin)
    ));
    std::fs::write(path, serde_json::to_vec(&json).unwrap()).unwrap();
}

#[test]
fn a_flow_map_follows_the_input_s_tangents() {
    let dir = tempfile::tempdir().unwrap();
    // The quad's UVs put +U along +X; its TANGENT says +U is +Y (bitangent cross(Z, Y) = -X
    // up the image): a flow towards +U combs along the tangent, not the UVs.
    let input = write_surface(dir.path(), Surface::TransformedQuad);
    add_tangents(&input, [0.0, 1.0, 0.0, 1.0]);
    let map = dir.path().join("flow.png");
    write_flow_map(&map, 8, [[255, 128]; 4]);
    let out = dir.path().join("combed.glb");
    bake(&input, &out, &["--comb", map.to_str().unwrap()]);
    assert_whole(&input, &out, "combed quad with tangents");
    let f = inspect::read_baked(&out).unwrap();
    let mut checked = 0;
    for i in (0..f.positions.len()).filter(|&i| f.layers[i] == 1.0) {
        let d = glam::Vec3::from(f.directions[i]);
        let off = glam::Vec2::new(d.x, d.y)
            .angle_to(glam::Vec2::Y)
            .to_degrees()
            .abs();
        assert!(off <= 10.0, "vertex {i}: {off}° from the tangent");
        checked += 1;
    }
    assert!(checked > 0);
}

#[test]
fn a_morph_target_styles_the_fur_of_its_mesh() {
    let dir = tempfile::tempdir().unwrap();
    // The blue box's morph target lifts its top vertices (+Y); the red box has none.
    let input = write_textured_scene(dir.path());
    let (plain, combed) = (dir.path().join("plain.glb"), dir.path().join("morph.glb"));
    bake(&input, &plain, &[]);
    let s = bake(
        &input,
        &combed,
        &["--comb", "morph:0", "--comb-strength", "1"],
    );
    assert_whole(&input, &combed, "morph-combed scene");
    let warnings: Vec<&str> = s["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("red_box") && w.contains("no morph target 0")),
        "{warnings:?}"
    );
    let (a, b) = (
        inspect::read_baked(&plain).unwrap(),
        inspect::read_baked(&combed).unwrap(),
    );
    assert_eq!(a.positions.len(), b.positions.len());
    let (mut lifted, mut upright) = (0, 0);
    for (v, (p, c)) in a.directions.iter().zip(&b.directions).enumerate() {
        if p == c {
            upright += 1;
            continue;
        }
        // Every bent direction turned towards the lift.
        assert!(c[1] > p[1] + 0.1, "vertex {v}: {p:?} -> {c:?}");
        lifted += 1;
    }
    assert!(
        lifted > 0 && upright > 0,
        "{lifted} lifted, {upright} upright"
    );
    // A target no surface has is refused, naming the input.
    let out = furbake(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        dir.path().join("none.glb").to_str().unwrap(),
        "--comb",
        "morph:1",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("no surface has a morph target 1") && err.contains("scene.gltf"),
        "{err}"
    );
}

#[test]
fn a_flat_map_bakes_the_file_without_a_comb_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_surface(dir.path(), Surface::WhiteSphere);
    let map = dir.path().join("flat.png");
    // 128 and 127 are both the neutral 0.5 of an 8-bit map.
    write_flow_map(&map, 16, [[128, 128], [127, 128], [128, 127], [127, 127]]);
    let plain = dir.path().join("plain.glb");
    let combed = dir.path().join("combed.glb");
    bake(&input, &plain, &[]);
    let summary = bake(
        &input,
        &combed,
        &["--comb", map.to_str().unwrap(), "--comb-strength", "1"],
    );
    assert!(
        std::fs::read(&plain).unwrap() == std::fs::read(&combed).unwrap(),
        "a flat map changed the bake"
    );
    // The user is told the comb did nothing.
    let warnings = summary["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("bent no fur direction")),
        "{warnings:?}"
    );
}

#[test]
fn combed_shared_assets_are_valid_and_do_not_fold() {
    let dir = tempfile::tempdir().unwrap();
    let flow = dir.path().join("flow.png");
    write_flow_map(&flow, 64, [[255, 128], [128, 255], [38, 38], [200, 60]]);
    let combs: [(&str, &[&str]); 4] = [
        ("down", &["--comb", "down", "--comb-strength", "1"]),
        (
            "down_quantized",
            &["--comb", "down", "--comb-strength", "1", "--quantize"],
        ),
        (
            "vector",
            &["--comb", "0.3,-1,0.5", "--comb-strength", "0.6"],
        ),
        ("flow", &["--comb", flow.to_str().unwrap()]),
    ];
    for file in common::SHARED_ASSETS {
        let Some(input) = shared(file) else { continue };
        for (name, args) in combs {
            let obj = file.ends_with(".obj");
            // The OBJ has no UVs of its own: a flow map needs them.
            let mut args = args.to_vec();
            if obj && name == "flow" {
                args.extend(["--uv", "box"]);
            }
            let out = dir.path().join(format!("{name}.glb"));
            let s = bake(&input, &out, &args);
            let label = format!("{file} --comb {name}");
            if obj {
                let report = inspect::check(&out).unwrap();
                assert!(report.problems.is_empty(), "{label}: {:?}", report.problems);
                assert_valid(&[&out]);
            } else {
                assert_whole(&input, &out, &label);
            }
            let inverted = s["inverted_fraction"].as_f64().unwrap();
            assert!(
                inverted < 0.005,
                "{label}: {inverted} of the outer shell inverted"
            );
            let f = inspect::read_baked(&out).unwrap();
            assert!(f.extras.comb.is_some(), "{label}: no comb recorded");
        }
    }
}
