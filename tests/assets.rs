//! Users' assets, baked with no flags (issue 10): the shared Fox, alien, speeder and alligator,
//! and a generated scene with everything an asset may carry, come back whole (every node, mesh,
//! primitive, material, texture, image and animation, byte for byte, also with `--quantize` and
//! as `.gltf`), pass the validator with nothing new, grow one fur primitive per surface in its
//! own colour, keep strands one size (spread ≤ 0.25) and do not fold (< 0.5 % inverted, mean
//! length ≥ 80 %).

mod common;

use std::path::Path;

use common::scene::{write_textured_scene, BLUE_FACTOR};
use common::*;
use furbake_core::inspect;

/// Triangle primitives of a glTF input (the surfaces that grow fur by default).
fn triangle_primitives(input: &Path) -> usize {
    let (doc, _, _) = gltf::import(input).unwrap();
    doc.meshes()
        .flat_map(|m| m.primitives())
        .filter(|p| p.mode() == gltf::mesh::Mode::Triangles)
        .count()
}

/// Bake `input` with no flags but `extra`, into `dir/name`; check the output the way a user
/// would need it; return the `--json` summary.
fn bake_whole(input: &Path, dir: &Path, name: &str, extra: &[&str]) -> serde_json::Value {
    let out = dir.join(name);
    let json = bake_file(input, &out, &[&["--json"], extra].concat());
    let summary: serde_json::Value = serde_json::from_str(&json).unwrap();
    let gltf_input = input.extension().is_some_and(|e| e != "obj");
    if gltf_input {
        assert_whole(input, &out, name);
        let selected = extra
            .iter()
            .any(|a| ["--mesh", "--material", "--exclude"].contains(a));
        assert!(
            selected
                || summary["fur_primitives"].as_u64().unwrap() as usize
                    == triangle_primitives(input),
            "{name}: one fur primitive per surface"
        );
    } else {
        let report = inspect::check(&out).unwrap();
        assert!(report.problems.is_empty(), "{name}: {:?}", report.problems);
        assert_valid(&[&out]);
    }
    summary
}

/// The defaults hold on this asset: one strand size, no folds, the length kept.
fn assert_defaults_look_like_fur(name: &str, s: &serde_json::Value) {
    let spread = s["fur_uv_spread"].as_f64().unwrap();
    let inverted = s["inverted_fraction"].as_f64().unwrap();
    let length = s["mean_length_factor"].as_f64().unwrap();
    assert!(spread <= 0.25, "{name}: strand size spread {spread}");
    assert!(
        inverted < 0.005,
        "{name}: {inverted} of the outer shell inverted"
    );
    assert!(length >= 0.8, "{name}: mean length {length} of the request");
    assert_eq!(
        s["warnings"].as_array().unwrap().len(),
        0,
        "{name}: {:?}",
        s["warnings"]
    );
}

#[test]
fn shared_assets_come_back_whole_in_every_output_form() {
    let dir = tempfile::tempdir().unwrap();
    for file in common::SHARED_ASSETS {
        let Some(input) = shared(file) else { continue };
        let stem = Path::new(file)
            .file_stem()
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        let s = bake_whole(&input, dir.path(), &format!("{stem}.glb"), &[]);
        assert_defaults_look_like_fur(file, &s);
        bake_whole(&input, dir.path(), &format!("{stem}.gltf"), &[]);
        bake_whole(
            &input,
            dir.path(),
            &format!("{stem}_q.glb"),
            &["--quantize"],
        );
        bake_whole(
            &input,
            dir.path(),
            &format!("{stem}_q.gltf"),
            &["--quantize"],
        );
    }
}

/// Mean COLOR_0 of the root shell of each fur part, by its skin material's name.
fn fur_colours(out: &Path) -> Vec<(String, [f32; 3])> {
    let f = inspect::read_baked(out).unwrap();
    let mut colours = Vec::new();
    for (part, view) in f
        .parts
        .iter()
        .filter(|p| p.kind == inspect::PartKind::Fur)
        .zip(&f.furs)
    {
        let v = view.record.base_vertex_count as usize;
        let root = &f.colors[view.first_vertex..view.first_vertex + v];
        let mean: [f32; 3] =
            std::array::from_fn(|c| root.iter().map(|x| x[c]).sum::<f32>() / v as f32);
        colours.push((f.materials[part.material].name.clone(), mean));
    }
    colours
}

/// Whether `a` has the hue of `b` (the largest channel, and the smallest, are the same).
fn same_hue(a: [f32; 3], b: [f32; 3]) -> bool {
    let order = |c: [f32; 3]| {
        let mut i = [0, 1, 2];
        i.sort_by(|&x, &y| c[y].total_cmp(&c[x]));
        (i[0], i[2])
    };
    order(a) == order(b)
}

#[test]
fn a_textured_multi_material_scene_comes_back_whole_with_fur_in_its_own_colours() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_textured_scene(dir.path());
    let before = std::fs::read_dir(dir.path()).unwrap().count();
    let s = bake_whole(&input, dir.path(), "out.glb", &[]);
    assert_eq!(
        s["fur_primitives"], 3,
        "three triangle primitives, the lines carried"
    );
    bake_whole(&input, dir.path(), "out.gltf", &[]);
    bake_whole(&input, dir.path(), "q.glb", &["--quantize"]);
    bake_whole(&input, dir.path(), "q.gltf", &["--quantize"]);
    // The .gltf outputs carry the input's image file beside them, byte for byte.
    assert_eq!(
        std::fs::read(dir.path().join("out_0_red.png")).unwrap(),
        std::fs::read(dir.path().join("red.png")).unwrap()
    );
    assert!(std::fs::read_dir(dir.path()).unwrap().count() > before);

    // Each fur part takes its own skin material's colour: red texture, blue factor, green data URI.
    let out = dir.path().join("out.glb");
    let colours = fur_colours(&out);
    let by = |name: &str| colours.iter().find(|(n, _)| n == name).unwrap().1;
    assert!(same_hue(by("red"), [0.8, 0.1, 0.02]), "{colours:?}");
    assert!(
        same_hue(by("blue"), [BLUE_FACTOR[0], BLUE_FACTOR[1], BLUE_FACTOR[2]]),
        "{colours:?}"
    );
    assert!(same_hue(by("green"), [0.01, 0.6, 0.02]), "{colours:?}");

    // The fur of the morphing mesh has the skin's target (one per primitive of the mesh).
    let (doc, buffers, _) = gltf::import(&out).unwrap();
    let blue = doc.meshes().find(|m| m.name() == Some("blue_box")).unwrap();
    let prims: Vec<_> = blue.primitives().collect();
    assert_eq!(prims.len(), 4, "two skins, two furs");
    for fur in &prims[2..] {
        assert_eq!(fur.morph_targets().count(), 1);
        let reader = fur.reader(|b| Some(&buffers[b.index()]));
        let (positions, _, _) = reader.read_morph_targets().next().unwrap();
        let lift: Vec<[f32; 3]> = positions.unwrap().collect();
        // Tips follow the top's lift: some vertices rise by 0.3, the rest stay.
        assert!(lift.iter().any(|d| (d[1] - 0.3).abs() < 1e-6));
        assert!(lift
            .iter()
            .all(|d| d[1] == 0.0 || (d[1] - 0.3).abs() < 1e-6));
    }
}

#[test]
fn fur_colour_overrides_every_material() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_textured_scene(dir.path());
    bake_whole(
        &input,
        dir.path(),
        "green.glb",
        &["--fur-colour", "#00ff00"],
    );
    let f = inspect::read_baked(&dir.path().join("green.glb")).unwrap();
    assert!(f.fur_colour_override);
    for (_, c) in fur_colours(&dir.path().join("green.glb")) {
        assert!(c[1] > 0.1 && c[0] < 1e-3 && c[2] < 1e-3, "{c:?}");
    }
}

#[test]
fn mesh_material_and_exclude_pick_the_parts_that_grow_fur() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_textured_scene(dir.path());
    let only_red = bake_whole(&input, dir.path(), "m.glb", &["--material", "red"]);
    assert_eq!(only_red["fur_primitives"], 1);
    let blue_mesh = bake_whole(&input, dir.path(), "b.glb", &["--mesh", "blue_box"]);
    assert_eq!(blue_mesh["fur_primitives"], 2);
    let not_green = bake_whole(&input, dir.path(), "e.glb", &["--exclude", "green"]);
    assert_eq!(not_green["fur_primitives"], 2);
    // A name that matches nothing is refused, listing the names there are; nothing is written.
    let out = dir.path().join("never.glb");
    let o = furbake(&[
        "bake",
        input.to_str().unwrap(),
        "--material",
        "gold",
        "-o",
        out.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{e}");
    assert!(
        e.contains("scene.gltf") && e.contains("--material gold") && e.contains("red, blue, green"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn a_required_extension_furbake_does_not_know_is_refused_by_name() {
    // (Compressed and quantized geometry is read: tests/shipped.rs. What furbake cannot know,
    // it cannot promise to keep valid.)
    let dir = tempfile::tempdir().unwrap();
    let input = write_textured_scene(dir.path());
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&input).unwrap()).unwrap();
    json["extensionsUsed"] = serde_json::json!(["ACME_geometry"]);
    json["extensionsRequired"] = serde_json::json!(["ACME_geometry"]);
    std::fs::write(&input, serde_json::to_vec(&json).unwrap()).unwrap();
    let out = dir.path().join("never.glb");
    let o = furbake(&["bake", input.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("ACME_geometry") && e.contains("Unsupported extension"),
        "{e}"
    );
    assert!(e.contains("scene.gltf"), "{e}");
    assert!(!out.exists());
}

#[test]
fn a_gltf_output_is_written_as_one_group_or_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_textured_scene(dir.path());
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    // The noise file's name is taken by a folder: that file cannot be written, so none is.
    std::fs::create_dir(out.join("g_noise.png")).unwrap();
    let o = furbake(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.join("g.gltf").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["g_noise.png"], "a partial group was left behind");
}
