//! `furbake bake --compress` (issue 22): the fur's vertex and index data as
//! EXT_meshopt_compression views. Decoded (by furbake's own reader, which renumbers the
//! by-vertex order by shell), a compressed bake is the plain bake of the same input and flags,
//! exactly; it passes `inspect` and keeps its input whole, passes the Khronos validator with
//! nothing new, gltf-transform reads it, it is much smaller, and `furbake view` draws it as the
//! plain file.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use furbake_core::bake::compress::triangles_from_smallest_corner;
use furbake_core::format::VertexOrder;
use furbake_core::inspect::{read_baked, BakedFile};

fn bake(input: &Path, dir: &Path, name: &str, flags: &[&str]) -> PathBuf {
    let out = dir.join(name);
    bake_file(input, &out, &[&["-q"], flags].concat());
    out
}

/// Every decoded array and record of `a` equals `b`'s, but the fur's vertex order; with
/// `filtered` (a quantized bake: FORMAT.md "Compressed files"), each position within 1/32768 of
/// its component's largest magnitude.
fn assert_same_arrays(a: &BakedFile, b: &BakedFile, what: &str, filtered: bool) {
    macro_rules! same {
        ($($field:ident)*) => {$(
            assert!(a.$field == b.$field, "{what}: {} differs", stringify!($field));
        )*};
    }
    if filtered {
        assert_eq!(a.positions.len(), b.positions.len());
        for c in 0..3 {
            let largest = b
                .positions
                .iter()
                .map(|p| p[c].abs())
                .fold(0.0f32, f32::max);
            let worst = a
                .positions
                .iter()
                .zip(&b.positions)
                .map(|(p, q)| (p[c] - q[c]).abs())
                .fold(0.0f32, f32::max);
            assert!(
                worst <= largest / 32768.0,
                "{what}: a position moved by {worst} (largest {largest})"
            );
        }
    } else {
        same!(positions);
    }
    same!(normals uvs texcoord1 layers directions colors joints weights masks
          colour_uvs vertex_colours skin_indices instances);
    // The same triangles in the same order (meshopt's index codec may start one at another
    // corner: FORMAT.md "Compressed files").
    assert_eq!(
        triangles_from_smallest_corner(&a.fur_indices),
        triangles_from_smallest_corner(&b.fur_indices),
        "{what}: fur triangles"
    );
    assert_eq!(a.lod_indices.len(), b.lod_indices.len());
    for (x, y) in a.lod_indices.iter().zip(&b.lod_indices) {
        assert_eq!(
            triangles_from_smallest_corner(x),
            triangles_from_smallest_corner(y),
            "{what}: LOD triangles"
        );
    }
    // The file's record, but the primitives' vertex order (compared below).
    let (mut x, mut y) = (a.extras.clone(), b.extras.clone());
    x.primitives = Default::default();
    y.primitives = Default::default();
    assert_eq!(x, y, "{what}: the record differs");
    assert_eq!(a.furs.len(), b.furs.len());
    for (x, y) in a.furs.iter().zip(&b.furs) {
        let mut x = x.record.clone();
        x.vertex_order = y.record.vertex_order;
        assert_eq!(x, y.record, "{what}: a fur record differs");
    }
}

/// The bytes the fur primitive's vertex and index views (LODs included) take in the file: their
/// compressed streams where they are compressed.
fn fur_bytes(path: &Path) -> f64 {
    let json = json_of(path);
    let fur = &json["meshes"][0]["primitives"][1];
    let mut accessors: Vec<u64> = fur["attributes"]
        .as_object()
        .unwrap()
        .values()
        .map(|a| a.as_u64().unwrap())
        .collect();
    accessors.push(fur["indices"].as_u64().unwrap());
    let record = &json["meshes"][0]["extras"]["furbake"]["primitives"][0];
    for lod in record["lods"].as_array().into_iter().flatten() {
        accessors.push(lod["accessor"].as_u64().unwrap());
    }
    accessors.sort();
    accessors.dedup();
    accessors
        .iter()
        .map(|&a| {
            let view = &json["bufferViews"][json["accessors"][a as usize]["bufferView"]
                .as_u64()
                .unwrap() as usize];
            let ext = &view["extensions"]["EXT_meshopt_compression"];
            let bytes = if ext.is_object() {
                &ext["byteLength"]
            } else {
                &view["byteLength"]
            };
            bytes.as_u64().unwrap() as f64
        })
        .sum()
}

fn json_of(path: &Path) -> serde_json::Value {
    furbake_core::load::json_of(&std::fs::read(path).unwrap()).unwrap()
}

/// The Fox (skinned) at 8 shells with LODs and fins, float and quantized, GLB and `.gltf`.
#[test]
fn compressed_fox_decodes_to_the_plain_bake() {
    let Some(fox) = fox_or_skip("compressed_fox_decodes_to_the_plain_bake") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let common = ["--shells", "8", "--lods", "--fins"];
    for (tag, extra, ratio) in [
        ("float", &[][..], 0.5),
        ("quantized", &["--quantize"][..], 0.5),
    ] {
        let flags: Vec<&str> = common.iter().chain(extra).copied().collect();
        let plain = bake(&fox, dir.path(), &format!("{tag}.glb"), &flags);
        let mut with = flags.clone();
        with.push("--compress");
        for name in [format!("{tag}_c.glb"), format!("{tag}_c.gltf")] {
            let packed = bake(&fox, dir.path(), &name, &with);
            let (a, b) = (read_baked(&packed).unwrap(), read_baked(&plain).unwrap());
            let quantized = !extra.is_empty();
            assert_same_arrays(&a, &b, &name, quantized);
            // POSITION is filtered (EXPONENTIAL) exactly when the bake is quantized.
            let filter = |json: &serde_json::Value| {
                let fur = &json["meshes"][0]["primitives"][1];
                let view = json["accessors"]
                    [fur["attributes"]["POSITION"].as_u64().unwrap() as usize]["bufferView"]
                    .as_u64()
                    .unwrap() as usize;
                json["bufferViews"][view]["extensions"]["EXT_meshopt_compression"]["filter"]
                    .as_str()
                    .map(String::from)
            };
            assert_eq!(
                filter(&json_of(&packed)).as_deref(),
                quantized.then_some("EXPONENTIAL"),
                "{name}"
            );
            assert!(a
                .furs
                .iter()
                .all(|f| f.record.vertex_order == VertexOrder::ByVertex));
            // Every fur view is compressed and the file requires the extension.
            let json = json_of(&packed);
            let required = json["extensionsRequired"].as_array().unwrap();
            assert!(
                required.iter().any(|e| e == "EXT_meshopt_compression"),
                "{name}"
            );
            let views = json["bufferViews"].as_array().unwrap();
            let compressed = views
                .iter()
                .filter(|v| v["extensions"]["EXT_meshopt_compression"].is_object())
                .count();
            let fur = &json["meshes"][0]["primitives"][1];
            let lods = b.furs[0].record.lods.iter().filter(|l| l.level > 0).count();
            assert_eq!(
                compressed,
                fur["attributes"].as_object().unwrap().len() + 1 + lods,
                "{name}: every fur attribute and index list is compressed"
            );
            assert_whole(&fox, &packed, &name);
        }
        // The fur's bytes in the file: compressed, a small part of the plain ones.
        let packed = dir.path().join(format!("{tag}_c.glb"));
        let (fur_plain, fur_packed) = (fur_bytes(&plain), fur_bytes(&packed));
        assert!(
            fur_packed < ratio * fur_plain,
            "{tag}: the fur takes {fur_packed} bytes compressed, {fur_plain} plain"
        );
        // `inspect`'s size budget counts what the fur takes in the file, compressed: every fur
        // attribute and index list, as the JSON says.
        for (path, bytes) in [(&plain, fur_plain), (&packed, fur_packed)] {
            let budget: u64 = read_baked(path)
                .unwrap()
                .size_budget
                .iter()
                .filter(|(name, _)| !name.starts_with("noise"))
                .map(|(_, b)| b)
                .sum();
            assert_eq!(budget as f64, bytes, "{tag}: {}", path.display());
        }
        // Khronos' validator: nothing at all.
        assert_valid(&[&packed]);
    }
}

/// gltf-transform (its own meshopt decoder) reads a compressed bake: `inspect` names the fur
/// primitive's vertex count.
#[test]
fn gltf_transform_reads_a_compressed_bake() {
    let Some(fox) = fox_or_skip("gltf_transform_reads_a_compressed_bake") else {
        return;
    };
    let bin = repo_root().join("tests/shipped/node_modules/.bin/gltf-transform");
    assert!(
        bin.exists(),
        "gltf-transform is not installed: run `bash tests/setup.sh` (npm ci in tests/shipped)"
    );
    let dir = tempfile::tempdir().unwrap();
    let packed = bake(
        &fox,
        dir.path(),
        "c.glb",
        &["--shells", "4", "--quantize", "--compress"],
    );
    let copy = dir.path().join("copy.glb");
    let out = Command::new(&bin)
        .args(["copy", packed.to_str().unwrap(), copy.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "gltf-transform copy failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // What it wrote back holds the same fur (gltf-transform re-encodes or decodes it).
    let (a, b) = (read_baked(&copy).unwrap(), read_baked(&packed).unwrap());
    assert_eq!(a.positions.len(), b.positions.len());
    let out = Command::new(&bin)
        .args(["inspect", packed.to_str().unwrap(), "--format", "csv"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "gltf-transform inspect failed: {text}"
    );
    // Its mesh table lists the mesh's vertices: the skin's and the fur's.
    let count = format!(",{},", b.positions.len());
    assert!(
        text.contains(&count),
        "gltf-transform inspect does not list {count} vertices:\n{text}"
    );
}

/// `furbake view` draws a compressed bake as the plain one (quantized: its positions filtered,
/// within a pixel's fraction), and a bake with other strands (another seed) does not.
#[test]
fn view_draws_a_compressed_bake_as_the_plain_one() {
    let dir = tempfile::tempdir().unwrap();
    let flags = ["--shells", "6", "--quantize"];
    let demo = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["bake", "-o", out.to_str().unwrap(), "-q"];
        args.extend_from_slice(&flags);
        args.extend_from_slice(extra);
        furbake_ok(&args);
        out
    };
    let plain = demo("plain.glb", &[]);
    let Some(a) = render_or_skip(&plain, &dir.path().join("plain.png"), "96x96") else {
        return;
    };
    let render =
        |glb: PathBuf, png: &str| render_or_skip(&glb, &dir.path().join(png), "96x96").unwrap();
    let packed = render(demo("packed.glb", &["--compress"]), "packed.png");
    let other = render(demo("other.glb", &["--seed", "2"]), "other.png");
    let (same, control) = (rmse(&a, &packed), rmse(&a, &other));
    assert!(same < 0.01, "rmse {same}");
    assert!(
        control > 3.0 * 0.01,
        "the control differs by only {control}"
    );
}
