//! Shipped glTF in (issue 21): the shared assets as users ship them, made here by the tools that
//! make them (`gltf-transform quantize | meshopt | draco | webp`, `gltfpack -c | -cc -ce khr`,
//! installed by `tests/shipped/setup.sh`), bake with no flags; every output passes `inspect`,
//! keeps its input whole (decoded elements equal: `inspect::kept`), passes the validator with
//! nothing new, and keeps the input's compression as it came: the same compressed views, the
//! same compressed bytes, the same Draco primitives, the same required extensions.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use serde_json::Value;

/// Run one of the shipping tools from `tests/shipped/node_modules/.bin`.
fn tool(name: &str, args: &[&str]) {
    let bin = repo_root()
        .join("tests/shipped/node_modules/.bin")
        .join(name);
    assert!(
        bin.exists(),
        "{name} is not installed: run `bash tests/setup.sh` (npm ci in tests/shipped)"
    );
    let out = Command::new(&bin).args(args).output().expect("run node");
    assert!(
        out.status.success(),
        "{name} {args:?} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `gltf-transform COMMAND input output [args]`, into `dir`.
fn gltf_transform(input: &Path, dir: &Path, command: &str, args: &[&str]) -> PathBuf {
    let stem = input.file_stem().unwrap().to_str().unwrap();
    let out = dir.join(format!("{stem}_{command}.glb"));
    let mut all = vec![command, input.to_str().unwrap(), out.to_str().unwrap()];
    all.extend_from_slice(args);
    tool("gltf-transform", &all);
    out
}

/// `gltfpack -i input -o output FLAGS`, into `dir`, keeping nodes and materials (as a user who
/// ships a whole asset does).
fn gltfpack(input: &Path, dir: &Path, tag: &str, flags: &[&str]) -> PathBuf {
    let stem = input.file_stem().unwrap().to_str().unwrap();
    let out = dir.join(format!("{stem}_gltfpack_{tag}.glb"));
    let mut all = vec!["-i", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
    all.extend_from_slice(flags);
    tool("gltfpack", &all);
    out
}

fn json_of(path: &Path) -> Value {
    furbake_core::load::json_of(&std::fs::read(path).unwrap()).unwrap()
}

fn list<'a>(json: &'a Value, key: &str) -> &'a [Value] {
    json.get(key)
        .and_then(Value::as_array)
        .map_or(&[], Vec::as_slice)
}

/// The compression an input shipped with: per meshopt view its mode, filter and compressed
/// length; per Draco primitive its mesh, primitive and data length; the required extensions.
#[derive(Debug, PartialEq)]
struct Compression {
    meshopt: Vec<(usize, String, String, u64)>,
    draco: Vec<(usize, usize, u64)>,
    required: Vec<String>,
}

fn compression(path: &Path) -> Compression {
    let json = json_of(path);
    let views = list(&json, "bufferViews");
    let meshopt = views
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            let e = v.get("extensions")?;
            let e = e
                .get("EXT_meshopt_compression")
                .or_else(|| e.get("KHR_meshopt_compression"))?;
            Some((
                i,
                e["mode"].as_str()?.to_string(),
                e["filter"].as_str().unwrap_or("NONE").to_string(),
                e["byteLength"].as_u64()?,
            ))
        })
        .collect();
    let draco = list(&json, "meshes")
        .iter()
        .enumerate()
        .flat_map(|(m, mesh)| {
            list(mesh, "primitives")
                .iter()
                .enumerate()
                .filter_map(move |(p, prim)| {
                    let d = prim.get("extensions")?.get("KHR_draco_mesh_compression")?;
                    let view = d["bufferView"].as_u64()? as usize;
                    Some((m, p, view))
                })
        })
        .map(|(m, p, view)| (m, p, views[view]["byteLength"].as_u64().unwrap()))
        .collect();
    let mut required: Vec<String> = list(&json, "extensionsRequired")
        .iter()
        .filter_map(|e| e.as_str().map(String::from))
        .collect();
    required.sort();
    Compression {
        meshopt,
        draco,
        required,
    }
}

/// Bake `input` with no flags; check the output as a user needs it; return it and the bake's
/// `--json` summary.
fn bake_shipped(input: &Path, dir: &Path) -> (PathBuf, Value) {
    let name = input.file_stem().unwrap().to_str().unwrap();
    let out = dir.join(format!("{name}_fur.glb"));
    let summary: Value = serde_json::from_str(&furbake_ok(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    assert!(
        summary["fur_primitives"].as_u64().unwrap() > 0,
        "{name}: no fur"
    );
    assert_whole(input, &out, name);
    // The input's compression, as it came; the fur adds only its own extension (quantization).
    let (a, mut b) = (compression(input), compression(&out));
    b.required
        .retain(|e| a.required.contains(e) || e != "KHR_mesh_quantization");
    assert_eq!(a, b, "{name}: the compression changed");
    (out, summary)
}

#[test]
fn quantized_inputs_bake_whole() {
    let dir = tempfile::tempdir().unwrap();
    for file in ["Fox.glb", "alien.glb", "speeder/craft_speederD.gltf"] {
        let Some(input) = shared(file) else { continue };
        let q = gltf_transform(&input, dir.path(), "quantize", &[]);
        assert!(compression(&q)
            .required
            .contains(&"KHR_mesh_quantization".to_string()));
        bake_shipped(&q, dir.path());
    }
}

#[test]
fn meshopt_inputs_bake_whole_and_stay_compressed() {
    let dir = tempfile::tempdir().unwrap();
    let Some(fox) = shared("Fox.glb") else { return };
    let inputs = [
        gltf_transform(&fox, dir.path(), "meshopt", &[]),
        gltfpack(&fox, dir.path(), "c", &["-c", "-kn", "-km"]),
        // Filters (octahedral, quaternion, exponential) and the KHR extension's version 1 codec.
        gltfpack(
            &fox,
            dir.path(),
            "cc_khr",
            &["-cc", "-ce", "khr", "-kn", "-km"],
        ),
    ];
    for input in inputs {
        let c = compression(&input);
        assert!(!c.meshopt.is_empty(), "{}: not compressed", input.display());
        let (out, _) = bake_shipped(&input, dir.path());
        // The skin stays compressed: its inverse bind matrices are still a compressed view.
        let json = json_of(&out);
        let ibm = json["skins"][0]["inverseBindMatrices"].as_u64().unwrap() as usize;
        let view = json["accessors"][ibm]["bufferView"].as_u64().unwrap() as usize;
        assert!(
            c.meshopt.iter().any(|(v, ..)| *v == view),
            "{}: the skin's matrices were decompressed",
            input.display()
        );
    }
    // Every shared asset, meshopt-compressed.
    for file in ["alien.glb", "speeder/craft_speederD.gltf"] {
        let Some(input) = shared(file) else { continue };
        bake_shipped(
            &gltf_transform(&input, dir.path(), "meshopt", &[]),
            dir.path(),
        );
    }
}

#[test]
fn draco_inputs_bake_whole_and_stay_compressed() {
    let dir = tempfile::tempdir().unwrap();
    for file in ["Fox.glb", "alien.glb", "speeder/craft_speederD.gltf"] {
        let Some(input) = shared(file) else { continue };
        let d = gltf_transform(&input, dir.path(), "draco", &[]);
        assert!(!compression(&d).draco.is_empty());
        let (out, _) = bake_shipped(&d, dir.path());
        if file == "Fox.glb" {
            // The skinned primitive's joints and weights are still in the Draco data.
            let json = json_of(&out);
            let primitive = &json["meshes"][0]["primitives"][0];
            let joints = primitive["attributes"]["JOINTS_0"].as_u64().unwrap() as usize;
            assert!(json["accessors"][joints].get("bufferView").is_none());
            assert!(
                primitive["extensions"]["KHR_draco_mesh_compression"]["attributes"]
                    .get("JOINTS_0")
                    .is_some()
            );
        }
    }
}

#[test]
fn webp_textures_bake_whole() {
    let dir = tempfile::tempdir().unwrap();
    let Some(fox) = shared("Fox.glb") else { return };
    let w = gltf_transform(&fox, dir.path(), "webp", &[]);
    assert!(compression(&w)
        .required
        .contains(&"EXT_texture_webp".to_string()));
    let (_, summary) = bake_shipped(&w, dir.path());
    assert_eq!(
        summary["warnings"].as_array().unwrap().len(),
        0,
        "{summary}"
    );
}

#[test]
fn ktx2_textures_bake_whole_and_the_bake_names_what_it_could_not_sample() {
    let dir = tempfile::tempdir().unwrap();
    let Some(fox) = shared("Fox.glb") else { return };
    // Basis Universal (UASTC) KTX2, made by basis_universal's encoder (tests/shipped/ktx2.mjs).
    let k = dir.path().join("Fox_ktx2.glb");
    let script = repo_root().join("tests/shipped/ktx2.mjs");
    let o = Command::new("node")
        .arg(&script)
        .arg(&fox)
        .arg(&k)
        .output()
        .expect("run node");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(compression(&k)
        .required
        .contains(&"KHR_texture_basisu".to_string()));
    let (_, summary) = bake_shipped(&k, dir.path());
    // The texture never fails the file; the fur takes the factor and the bake says which image.
    let warnings = summary["warnings"].to_string();
    assert!(
        warnings.contains("images[0]") && warnings.contains("baseColorFactor"),
        "{warnings}"
    );
}

/// The mean colour of what differs from the background (the top-left pixel), and how many
/// pixels that is.
fn subject_colour(image: &image::RgbaImage) -> ([f64; 3], usize) {
    let bg = *image.get_pixel(0, 0);
    let (mut sum, mut n) = ([0.0f64; 3], 0);
    for p in image.pixels() {
        let d: i32 = (0..3).map(|c| (p[c] as i32 - bg[c] as i32).abs()).sum();
        if d > 30 {
            (0..3).for_each(|c| sum[c] += p[c] as f64);
            n += 1;
        }
    }
    (sum.map(|s| s / n.max(1) as f64), n)
}

/// gltfpack stores a skinned mesh in quantized units and folds their scale into the inverse
/// bind matrices (the mesh node's transform is ignored for a skinned mesh). The fur must be sized
/// by where the skin puts the mesh: the same length, gravity and look as the Fox it came from.
/// (Sized in mesh units, the gravity was 106 times too strong and washed the fur white.)
#[test]
fn a_quantized_skinned_mesh_is_sized_and_drawn_as_the_scene_shows_it() {
    let dir = tempfile::tempdir().unwrap();
    let Some(fox) = shared("Fox.glb") else { return };
    let packed = gltfpack(&fox, dir.path(), "cc", &["-cc", "-kn", "-km"]);
    let (plain_out, plain) = bake_shipped(&fox, dir.path());
    let (packed_out, summary) = bake_shipped(&packed, dir.path());
    let (a, b) = (
        plain["length"].as_f64().unwrap(),
        summary["length"].as_f64().unwrap(),
    );
    assert!(
        (a - b).abs() < 1e-3 * a,
        "fur length {b} for the packed Fox, {a} for the Fox"
    );
    let gravity = |p: &Path| {
        json_of(p)["meshes"][0]["extras"]["furbake"]["shader_defaults"]["gravity_force"]
            .as_f64()
            .unwrap()
    };
    let (ga, gb) = (gravity(&plain_out), gravity(&packed_out));
    assert!(
        (ga - gb).abs() < 1e-3 * ga,
        "gravity {gb} for the packed Fox, {ga} for the Fox"
    );
    let render = |glb: &Path, name: &str| {
        render_or_skip(glb, &dir.path().join(name), "160x120").map(|i| subject_colour(&i))
    };
    let (Some((ca, na)), Some((cb, nb))) = (
        render(&plain_out, "plain.png"),
        render(&packed_out, "packed.png"),
    ) else {
        return;
    };
    assert!(
        na > 500 && (na as f64 - nb as f64).abs() < 0.05 * na as f64,
        "{na} vs {nb} pixels"
    );
    for c in 0..3 {
        assert!(
            (ca[c] - cb[c]).abs() < 8.0,
            "the packed Fox's fur is {cb:?} on average, the Fox's {ca:?}"
        );
    }
}
