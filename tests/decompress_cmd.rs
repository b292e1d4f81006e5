//! `furbake decompress` (issue 22 item 5): a `--compress` bake as the plain GLB it encodes,
//! which reads back as the compressed file does and needs no meshopt decoder.

mod common;

use common::*;
use furbake_core::inspect::read_baked;

#[test]
fn decompress_writes_the_plain_file_a_compressed_bake_encodes() {
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let (compressed, plain) = (path("c.glb"), path("plain.glb"));
    furbake_ok(&[
        "bake",
        "-o",
        &compressed,
        "-q",
        "--shells",
        "4",
        "--fins",
        "--lods",
        "--compress",
    ]);
    furbake_ok(&["decompress", &compressed, "-o", &plain]);

    let bytes = std::fs::read(&plain).unwrap();
    let json = furbake_core::load::json_of(&bytes).unwrap();
    assert!(!json.to_string().contains("meshopt"), "{json}");
    assert_eq!(json["buffers"].as_array().unwrap().len(), 1);
    let (c, p) = (
        read_baked(compressed.as_ref()).unwrap(),
        read_baked(plain.as_ref()).unwrap(),
    );
    assert!(c.positions == p.positions && c.normals == p.normals && c.layers == p.layers);
    assert!(c.fur_indices == p.fur_indices && c.lod_indices == p.lod_indices);
    let record = &json["meshes"][0]["extras"]["furbake"]["primitives"][0];
    assert!(
        record["lods"].as_array().is_some_and(|l| !l.is_empty()),
        "{record}"
    );
    let out = furbake(&["inspect", &plain]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );

    // Refused, each naming the problem and the file.
    let err = |args: &[&str]| String::from_utf8_lossy(&furbake(args).stderr).to_string();
    let e = err(&["decompress", &plain, "-o", &path("again.glb")]);
    assert!(e.contains("plain.glb: uses no meshopt compression"), "{e}");
    let e = err(&["decompress", &compressed, "-o", &path("out.gltf")]);
    assert!(e.contains("out.gltf: the output is a GLB"), "{e}");
    let e = err(&["decompress", &compressed, "-o", &compressed]);
    assert!(e.contains("c.glb"), "{e}");
    let e = err(&["decompress", &path("missing.glb"), "-o", &path("x.glb")]);
    assert!(e.contains("missing.glb: cannot read"), "{e}");
}
