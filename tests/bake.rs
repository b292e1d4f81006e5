//! End-to-end tests of `furbake bake` / `inspect` / `noise` through the binary, checked against
//! FORMAT.md, the gltf reader and the Khronos validator.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use common::*;
use furbake_core::inspect::{self, BakedFile};

/// Bake through the binary into `dir/name`. Every file baked here also passes the Khronos
/// validator with no errors and no warnings.
fn bake_to(dir: &Path, name: &str, args: &[&str]) -> std::path::PathBuf {
    let out = dir.join(name);
    let mut all = vec!["bake", "--quiet", "-o", out.to_str().unwrap()];
    all.extend_from_slice(args);
    furbake_ok(&all);
    assert_valid(&[&out]);
    out
}

/// Shells do not tear: fur vertices whose base positions coincide (their roots, `POSITION -
/// direction * length * layer * length factor`, within a millionth of the size) stay together
/// on every shell, no further apart than their roots are. A shell torn at a hard edge or a UV
/// seam would open a gap of the order of the fur length.
fn assert_crack_free(f: &BakedFile) {
    let n = f.extras.shells as usize;
    let dist = |a: [f32; 3], b: [f32; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    for view in &f.furs {
        let v = view.record.base_vertex_count as usize;
        let first = view.first_vertex;
        let extent = f.positions[first..first + v]
            .iter()
            .flat_map(|p| p.iter().map(|c| c.abs()))
            .fold(0.0f32, f32::max);
        let quantum = 1e-6 * extent.max(1e-6);
        let root = |i: usize| -> [f32; 3] {
            let m = f.masks.as_ref().map_or(1.0, |m| m[i][0]);
            std::array::from_fn(|c| {
                f.positions[i][c] - f.directions[i][c] * view.record.length * f.layers[i] * m
            })
        };
        let mut by_base: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for i in 0..v {
            let cell = root(first + i).map(|c| (c / quantum).round() as i64);
            by_base.entry(cell).or_default().push(i);
        }
        assert!(
            by_base.values().any(|g| g.len() > 1),
            "no shared base positions to test"
        );
        for group in by_base.values().filter(|g| g.len() > 1) {
            let roots: Vec<_> = group.iter().map(|&i| root(first + i)).collect();
            let spread = |p: &[[f32; 3]]| {
                p.iter()
                    .flat_map(|a| p.iter().map(move |b| (a, b)))
                    .map(|(a, b)| dist(*a, *b))
                    .fold(0.0f32, f32::max)
            };
            let base_gap = spread(&roots);
            for k in 1..=n {
                let at: Vec<_> = group
                    .iter()
                    .map(|&i| f.positions[first + (k - 1) * v + i])
                    .collect();
                let gap = spread(&at);
                assert!(
                    gap <= base_gap + 4.0 * quantum,
                    "shell {k}: vertices sharing a base position split by {gap} (base {base_gap})"
                );
            }
        }
    }
}

fn assert_contract(path: &Path) {
    let report = inspect::check(path).expect("inspect");
    assert!(
        report.problems.is_empty(),
        "{}: {:?}",
        path.display(),
        report.problems
    );
}

#[test]
fn demo_bake_meets_the_contract_and_validates() {
    let dir = tempfile::tempdir().unwrap();
    let out = bake_to(dir.path(), "demo.glb", &["--shells", "16"]);
    assert_contract(&out);
    let f = inspect::read_baked(&out).unwrap();
    assert_eq!(f.extras.shells, 16);
    // The demo's skin is its base surface ("shell 0"), then 16 shells.
    assert_eq!(f.positions.len(), f.extras.base_vertex_count as usize * 17);
    assert_eq!(f.furs[0].first_vertex, f.extras.base_vertex_count as usize);
    assert_valid(&[&out]);
}

#[test]
fn fur_triangles_are_ordered_shell_by_shell_innermost_first() {
    let dir = tempfile::tempdir().unwrap();
    let out = bake_to(dir.path(), "order.glb", &["--shells", "8"]);
    let f = inspect::read_baked(&out).unwrap();
    let v = f.extras.base_vertex_count as usize;
    let shells: Vec<usize> = f.fur_indices.chunks(3).map(|t| t[0] as usize / v).collect();
    let per_shell = f.skin_indices.len() / 3;
    for (t, &k) in shells.iter().enumerate() {
        assert_eq!(k, 1 + t / per_shell, "triangle {t} is on shell {k}");
    }
    // Every shell repeats the skin's (meshopt-optimised) triangle order exactly.
    for k in 1..=8 {
        let shell = &f.fur_indices[(k - 1) * f.skin_indices.len()..k * f.skin_indices.len()];
        for (a, b) in shell.iter().zip(&f.skin_indices) {
            assert_eq!(*a as usize, *b as usize + k * v);
        }
    }
    // Layers rise with the shell, and every index is in range.
    for &i in f.fur_indices.iter().chain(&f.skin_indices) {
        assert!((i as usize) < f.positions.len());
    }
    assert!(f.layers.windows(2).all(|w| w[0] <= w[1]));
}

#[test]
fn hard_edged_cube_shells_do_not_crack() {
    let dir = tempfile::tempdir().unwrap();
    let cube = repo_root().join("assets/cube.obj");
    let out = bake_to(
        dir.path(),
        "cube.glb",
        &[cube.to_str().unwrap(), "--shells", "8", "--length", "0.2"],
    );
    let f = inspect::read_baked(&out).unwrap();
    assert_eq!(
        f.extras.base_vertex_count, 24,
        "the cube keeps its split vertices"
    );
    assert_crack_free(&f);
    // Corners extrude diagonally: the outer shell's corner is at 0.5 + 0.2/sqrt(3) per axis.
    let (_, hi) = f.position_min_max.unwrap();
    let expected = 0.5 + 0.2 / 3f32.sqrt();
    assert!(
        (hi[0] - expected).abs() < 1e-5,
        "outer corner at {} (expected {expected})",
        hi[0]
    );
    // Shading normals stay as authored (axis-aligned), only the extrusion is averaged.
    for n in &f.normals {
        assert_eq!(
            n.iter().filter(|c| c.abs() == 1.0).count(),
            1,
            "normal {n:?} is not a face normal"
        );
    }
    assert_contract(&out);
    assert_valid(&[&out]);
}

#[test]
fn shared_fox_soup_bakes_crack_free_and_valid() {
    let fox = shared_fox();
    assert!(
        fox.exists(),
        "{} missing: the shared assets are beside the checkout",
        fox.display()
    );
    let dir = tempfile::tempdir().unwrap();
    let out = bake_to(
        dir.path(),
        "fox.glb",
        &[
            fox.to_str().unwrap(),
            "--shells",
            "8",
            "--length-rel",
            "0.02",
        ],
    );
    let f = inspect::read_baked(&out).unwrap();
    assert_crack_free(&f);
    // The Fox has no normals: they are computed, unit length.
    for n in &f.normals {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-4);
    }
    let diag = {
        let (lo, hi) = f.position_min_max.unwrap();
        ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
    };
    assert!(
        f.extras.length > 0.01 * diag && f.extras.length < 0.03 * diag,
        "relative length"
    );
    assert_contract(&out);
    assert_valid(&[&out]);
}

#[test]
fn accessor_bounds_are_exact_and_the_gltf_reader_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let out = bake_to(dir.path(), "rt.glb", &["--shells", "4"]);
    let (doc, buffers, images) = gltf::import(&out).expect("the gltf crate reads our output");
    assert_eq!(images.len(), 1);
    let mesh = doc.meshes().next().unwrap();
    let prims: Vec<_> = mesh.primitives().collect();
    assert_eq!(prims.len(), 2, "the skin, then its fur");
    let reader = prims[1].reader(|b| Some(&buffers[b.index()]));
    let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    let bounds = prims[1].bounding_box();
    for axis in 0..3 {
        let lo = positions
            .iter()
            .map(|p| p[axis])
            .fold(f32::INFINITY, f32::min);
        let hi = positions
            .iter()
            .map(|p| p[axis])
            .fold(f32::NEG_INFINITY, f32::max);
        assert_eq!(
            (bounds.min[axis], bounds.max[axis]),
            (lo, hi),
            "axis {axis}"
        );
    }
    let ours = inspect::read_baked(&out).unwrap();
    assert_eq!(ours.positions[ours.furs[0].first_vertex..], positions);
    // The fur has accessors of its own, and exactly one custom attribute.
    let names = |p: &gltf::Primitive| {
        p.attributes()
            .map(|(s, _)| s.to_string())
            .collect::<Vec<_>>()
    };
    assert!(names(&prims[0]).iter().all(|n| !n.starts_with('_')));
    assert_eq!(
        names(&prims[1])
            .iter()
            .filter(|n| n.starts_with('_'))
            .collect::<Vec<_>>(),
        ["_FUR"]
    );
    assert!(prims[0]
        .attributes()
        .all(|(_, a)| prims[1].attributes().all(|(_, b)| a.index() != b.index())));
    assert_eq!(
        prims[0].material().alpha_mode(),
        gltf::material::AlphaMode::Opaque
    );
    assert_eq!(
        prims[1].material().alpha_mode(),
        gltf::material::AlphaMode::Mask
    );
}

#[test]
fn identical_input_and_seed_give_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let a = bake_to(dir.path(), "a.glb", &["--seed", "7", "--shells", "6"]);
    let b = bake_to(dir.path(), "b.glb", &["--seed", "7", "--shells", "6"]);
    let c = bake_to(dir.path(), "c.glb", &["--seed", "8", "--shells", "6"]);
    let (a, b, c) = (
        std::fs::read(a).unwrap(),
        std::fs::read(b).unwrap(),
        std::fs::read(c).unwrap(),
    );
    assert!(a == b, "same seed, different bytes");
    assert!(a != c, "the seed changes nothing");
}

#[test]
fn gltf_output_writes_three_valid_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = bake_to(
        dir.path(),
        "split.gltf",
        &["--shells", "4", "--noise", "strands"],
    );
    assert!(dir.path().join("split.bin").exists() && dir.path().join("split_noise.png").exists());
    assert_contract(&out);
    assert_valid(&[&out]);
}

#[test]
fn strands_noise_stock_mask_tracks_the_taper() {
    // COLOR_0.a = cutoff / slab floor for strands (FORMAT.md: the shell at layer k/N tests at
    // (k-1)/N, as the viewer does): a stock viewer keeps a texel while A >= that floor.
    let dir = tempfile::tempdir().unwrap();
    let out = bake_to(
        dir.path(),
        "strands.glb",
        &["--shells", "10", "--noise", "strands"],
    );
    let f = inspect::read_baked(&out).unwrap();
    let (v, first) = (f.extras.base_vertex_count as usize, f.furs[0].first_vertex);
    for k in 1..=10 {
        let l = (k - 1) as f32 / 10.0;
        let a = f.colors[first + (k - 1) * v][3];
        assert!(
            (a - 0.02 / l.max(0.02)).abs() < 1e-4,
            "shell {k}: alpha {a}"
        );
    }
    assert_eq!(f.colors[0], [1.0; 4], "the skin is not tinted");
}

#[test]
fn missing_uvs_need_a_projection() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("nouv.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    // The fur has UVs of its own: a mesh without UVs bakes with no flag at all.
    let own = bake_to(
        dir.path(),
        "own.glb",
        &[obj.to_str().unwrap(), "--shells", "2"],
    );
    assert_valid(&[&own]);
    // Only fur laid on the input's UVs needs them.
    let out = furbake(&[
        "bake",
        obj.to_str().unwrap(),
        "--input-uvs-for-fur",
        "-o",
        dir.path().join("x.glb").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nouv.obj") && err.contains("--uv"), "{err}");
    assert!(!dir.path().join("x.glb").exists());
    let fixed = bake_to(
        dir.path(),
        "y.glb",
        &[obj.to_str().unwrap(), "--uv", "box", "--shells", "2"],
    );
    assert_contract(&fixed);
    assert_valid(&[&fixed]);
}

#[test]
fn output_equal_to_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let src = bake_to(dir.path(), "in.glb", &["--shells", "2"]);
    let before = std::fs::read(&src).unwrap();
    let spelled = dir.path().join(".").join("in.glb");
    let out = furbake(&[
        "bake",
        src.to_str().unwrap(),
        "-o",
        spelled.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("never overwrites its input"));
    assert_eq!(std::fs::read(&src).unwrap(), before);
}

#[test]
fn json_summary_and_inspect_agree() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("j.glb");
    let summary = furbake_ok(&[
        "bake",
        "--json",
        "--shells",
        "5",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_valid(&[&out]);
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let report: serde_json::Value =
        serde_json::from_str(&furbake_ok(&["inspect", "--json", out.to_str().unwrap()])).unwrap();
    assert_eq!(s["shells"], 5);
    assert_eq!(s["vertices"], report["fur_vertices"]);
    assert_eq!(s["triangles"], report["fur_triangles"]);
    assert_eq!(s["bytes"], report["bytes"]);
    assert_eq!(report["problems"].as_array().unwrap().len(), 0);
}

#[test]
fn bad_parameters_fail_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("never.glb");
    for (mut args, fragment) in [
        (vec!["bake", "--shells", "0"], "--shells must be in 1..=256"),
        (
            vec!["bake", "--shells", "257"],
            "--shells must be in 1..=256",
        ),
        (
            vec!["bake", "--length=-1"],
            "fur length must be positive and finite, got -1 (--length)",
        ),
        (
            vec!["bake", "--length=0"],
            "fur length must be positive and finite, got 0 (--length)",
        ),
        (vec!["bake", "--density=nan"], "--density must be positive"),
        (vec!["bake", "--noise-size", "32"], "noise size 32"),
        (vec!["bake", "/nonexistent/fox.glb"], "/nonexistent/fox.glb"),
        (vec!["bake", "mesh.fbx"], "unsupported file type"),
    ] {
        args.extend(["-o", target.to_str().unwrap()]);
        let out = furbake(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(!target.exists(), "{args:?} wrote an output");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(fragment), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    }
}

#[test]
fn noise_command_tiles_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n);
    for (name, kind, seed) in [
        ("a.png", "strands", "7"),
        ("b.png", "strands", "7"),
        ("c.png", "strands", "8"),
        ("d.png", "classic", "7"),
    ] {
        furbake_ok(&[
            "noise",
            "-o",
            path(name).to_str().unwrap(),
            "--size",
            "256",
            "--kind",
            kind,
            "--seed",
            seed,
        ]);
    }
    let read = |n: &str| std::fs::read(path(n)).unwrap();
    assert_eq!(read("a.png"), read("b.png"));
    assert_ne!(read("a.png"), read("c.png"));
    let img = image::open(path("d.png")).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (256, 256));
}

#[test]
fn every_file_in_baked_validates() {
    let dir = repo_root().join("baked");
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("glb" | "gltf")))
        .collect();
    assert!(!files.is_empty(), "baked/ holds no example output");
    let refs: Vec<&Path> = files.iter().map(|p| p.as_path()).collect();
    assert_valid(&refs);
    for f in &files {
        assert_contract(f);
    }
}

#[test]
fn fox_keeps_its_skin_and_animations() {
    let dir = tempfile::tempdir().unwrap();
    let fox = shared_fox();
    let out = bake_to(
        dir.path(),
        "fox_rig.glb",
        &[
            fox.to_str().unwrap(),
            "--shells",
            "4",
            "--length-rel",
            "0.02",
        ],
    );
    let (doc, _, _) = gltf::import(&out).unwrap();
    let (src, _, _) = gltf::import(&fox).unwrap();
    assert_eq!(doc.skins().count(), 1);
    assert_eq!(
        doc.skins().next().unwrap().joints().count(),
        src.skins().next().unwrap().joints().count()
    );
    let names: Vec<_> = doc
        .animations()
        .map(|a| a.name().unwrap_or("").to_string())
        .collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    assert_eq!(doc.nodes().count(), src.nodes().count());
    let skinned: Vec<_> = doc.nodes().filter(|n| n.skin().is_some()).collect();
    assert_eq!(skinned.len(), 1);
    assert!(
        skinned[0].mesh().is_some(),
        "the fur mesh hangs on the skinned node"
    );
    // The skin primitive is the input's, untouched; the fur primitive joins its mesh.
    let (m, s) = (doc.meshes().next().unwrap(), src.meshes().next().unwrap());
    assert_eq!(m.primitives().count(), s.primitives().count() + 1);
    // Every shell vertex has the joints and weights of its base vertex.
    let f = inspect::read_baked(&out).unwrap();
    let (joints, weights) = (f.joints.unwrap(), f.weights.unwrap());
    let view = &f.furs[0];
    let (first, v) = (view.first_vertex, view.record.base_vertex_count as usize);
    for i in 0..view.record.vertex_count as usize
        - 4 * view.record.fins.as_ref().map_or(0, |f| f.edges as usize)
    {
        assert_eq!(joints[first + i], joints[first + i % v]);
        assert_eq!(weights[first + i], weights[first + i % v]);
    }
    assert!(
        joints.iter().any(|j| j.iter().any(|&x| x > 0)),
        "joints are not all zero"
    );
    assert_valid(&[&out]);
}

#[test]
fn fins_and_lods_meet_the_contract_and_validate() {
    let dir = tempfile::tempdir().unwrap();
    let cube = repo_root().join("assets/cube.obj");
    let out = bake_to(
        dir.path(),
        "cube_fins.glb",
        &[cube.to_str().unwrap(), "--shells", "16", "--fins", "--lods"],
    );
    assert_contract(&out);
    assert_valid(&[&out]);
    let f = inspect::read_baked(&out).unwrap();
    let fins = f.extras.fins.clone().expect("fins in extras");
    // The cube's 12 edges and 6 face diagonals, welded across the split vertices.
    assert_eq!(fins.edges, 18);
    assert_eq!(fins.first_vertex as usize, 24 * 17);
    for i in fins.first_vertex as usize..f.positions.len() {
        assert_eq!(f.texcoord1[i][1], 1.0, "fin vertex {i} untagged");
    }
    // Levels: 16, 8, 4 shells. Each shell has its slab's opacity (FORMAT.md, "Shell opacity"),
    // so a level keeps the look by itself: its density is only a small trim of the base one.
    let shells: Vec<u32> = f.extras.lods.iter().map(|l| l.shells).collect();
    assert_eq!(shells, [16, 8, 4]);
    let base = f.extras.shader_defaults.density;
    for l in &f.extras.lods {
        let trim = l.density / base;
        assert!(
            trim > 0.8 && trim < 1.25,
            "level of {} shells: density trim {trim}",
            l.shells
        );
    }
    assert_eq!(f.lod_indices.len(), 2);
    // Fins and levels add no vertices beyond the 4 per fin.
    assert_eq!(f.positions.len(), 24 * 17 + 4 * 18);
}

#[test]
fn shells_auto_picks_the_fewest_shells_under_the_gap_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auto.glb");
    // 41 px of fur at the default 2-px gap: 21 shells.
    let o = furbake(&[
        "bake",
        "--shells",
        "auto",
        "--target-px",
        "41",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--shells auto chose 21"), "{err}");
    assert_eq!(inspect::read_baked(&out).unwrap().extras.shells, 21);
    assert_valid(&[&out]);
    let o = furbake(&["bake", "--shells", "auto", "-o", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--target-px"));
}

#[test]
fn quantized_output_validates_and_shrinks_the_vertex_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let cube = repo_root().join("assets/cube.obj");
    let float = bake_to(
        dir.path(),
        "f.glb",
        &[cube.to_str().unwrap(), "--shells", "8"],
    );
    let summary = furbake_ok(&[
        "bake",
        "--json",
        cube.to_str().unwrap(),
        "--shells",
        "8",
        "--quantize",
        "-o",
        dir.path().join("q.glb").to_str().unwrap(),
    ]);
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let (q, f) = (
        s["bytes_per_vertex"].as_u64().unwrap(),
        s["float_bytes_per_vertex"].as_u64().unwrap(),
    );
    // 48 of 68 bytes: POSITION (the fur shares the skin's node, which cannot dequantise it),
    // _FUR (Blender imports only FLOAT custom attributes) and TEXCOORD_0 (the fur's own UVs
    // run past [0, 1]) stay FLOAT.
    assert!(
        q <= 48 && 4 * q <= 3 * f,
        "{q} bytes per vertex quantised, {f} float"
    );
    let quant = dir.path().join("q.glb");
    assert_contract(&quant);
    assert_valid(&[&quant]);
    // Every attribute the format promises is still there, the layer (TEXCOORD_1.x) the
    // nearest 16-bit step to the float file's k / N.
    let (a, b) = (
        inspect::read_baked(&float).unwrap(),
        inspect::read_baked(&quant).unwrap(),
    );
    assert_eq!(a.attribute_names, b.attribute_names);
    assert_eq!(a.layers.len(), b.layers.len());
    for (x, y) in a.layers.iter().zip(&b.layers) {
        assert!(
            (x - y).abs() <= 0.5 / 65535.0 + 1e-7,
            "layer {x} quantised to {y}"
        );
    }
    for (p, r) in a.positions.iter().zip(&b.positions) {
        let err = (0..3).map(|i| (p[i] - r[i]).abs()).fold(0.0, f32::max);
        assert!(err < 1e-4, "quantisation error {err}");
    }
}

/// Renders through `furbake view`; on a machine without a GPU adapter this skips, unless
/// FURBAKE_REQUIRE_GPU=1 (CI), where it must run.
#[test]
fn quantized_output_renders_like_the_float_output() {
    let dir = tempfile::tempdir().unwrap();
    let float = bake_to(dir.path(), "f.glb", &["--shells", "16"]);
    let quant = bake_to(dir.path(), "q.glb", &["--shells", "16", "--quantize"]);
    let Some(a) = render_or_skip(&float, &dir.path().join("f.png"), "160x160") else {
        return;
    };
    let b = render_or_skip(&quant, &dir.path().join("q.png"), "160x160")
        .expect("the float file rendered");
    let rmse = rmse(&a, &b);
    // Measured 0.0009 at 300 px; 16-bit positions move edges by well under a pixel.
    assert!(rmse < 0.01, "quantised render differs: RMSE {rmse}");
}

/// A 64×64 greyscale PNG whose right half is white, left half black.
fn half_mask_png(path: &Path) {
    let img =
        image::GrayImage::from_fn(64, 64, |x, _| image::Luma([if x >= 32 { 255 } else { 0 }]));
    img.save(path).unwrap();
}

#[test]
fn masked_bake_has_no_fur_where_the_mask_is_zero() {
    let dir = tempfile::tempdir().unwrap();
    let mask = dir.path().join("half.png");
    half_mask_png(&mask);
    // The demo sphere: its UVs run twice around, so the mask makes four bald and furry bands.
    let full = bake_to(dir.path(), "full.glb", &["--shells", "8", "--fins"]);
    let out = bake_to(
        dir.path(),
        "masked.glb",
        &[
            "--shells",
            "8",
            "--fins",
            "--length-mask",
            mask.to_str().unwrap(),
        ],
    );
    assert_contract(&out);
    assert_valid(&[&out]);
    let (a, b) = (
        inspect::read_baked(&full).unwrap(),
        inspect::read_baked(&out).unwrap(),
    );
    let m = b.masks.as_ref().expect("_FUR_MASK present");
    // No fur triangle whose corners are all bald; fewer fur triangles than unmasked.
    for t in b.fur_indices.chunks(3) {
        assert!(
            t.iter().any(|&i| m[i as usize][0] > 0.0),
            "fur triangle {t:?} is bald"
        );
    }
    let (fa, fb) = (a.fur_indices.len() as f64, b.fur_indices.len() as f64);
    assert!(
        fb < 0.7 * fa && fb > 0.4 * fa,
        "half the sphere is bald: {fb} of {fa} fur indices"
    );
    // The skin is complete, and bald vertices do not move.
    assert_eq!(a.skin_indices.len(), b.skin_indices.len());
    let v = b.extras.base_vertex_count as usize;
    for i in 0..v {
        if m[i][0] == 0.0 {
            assert_eq!(
                b.positions[8 * v + i],
                b.positions[i],
                "bald vertex {i} extruded"
            );
        }
    }
    assert_crack_free(&b);
}

#[test]
fn a_colour_mask_needs_colour() {
    let dir = tempfile::tempdir().unwrap();
    let out = furbake(&[
        "bake",
        "--length-mask",
        "color",
        "-o",
        dir.path().join("x.glb").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no COLOR_0"));
}

/// The demo sphere baked twice with 16 shells into `dir`: `plain.glb` with fur 10 % of the
/// diagonal, and `masked.glb` with fur `masked_length_rel` long under `mask_flag` set to a
/// uniform greyscale mask of `value`.
fn plain_and_masked(
    dir: &Path,
    masked_length_rel: &str,
    mask_flag: &str,
    value: u8,
) -> (PathBuf, PathBuf) {
    let mask = dir.join("mask.png");
    image::GrayImage::from_pixel(8, 8, image::Luma([value]))
        .save(&mask)
        .unwrap();
    let shells = ["--shells", "16", "--length-rel"];
    let plain = bake_to(dir, "plain.glb", &[&shells[..], &["0.1"]].concat());
    let mask = mask.to_str().unwrap();
    let masked_args = [&shells[..], &[masked_length_rel, mask_flag, mask]].concat();
    (plain, bake_to(dir, "masked.glb", &masked_args))
}

/// The viewer honours `_FUR_MASK.y`: a black density mask leaves the skin and removes the fur
/// halo around it. Skips without a GPU adapter unless FURBAKE_REQUIRE_GPU=1.
#[test]
fn the_viewer_applies_the_density_mask() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, masked) = plain_and_masked(dir.path(), "0.1", "--density-mask", 0);
    let covered = |img: image::RgbaImage| -> usize {
        let bg = *img.get_pixel(0, 0);
        img.pixels()
            .filter(|p| (0..3).any(|c| (p[c] as i32 - bg[c] as i32).abs() > 8))
            .count()
    };
    let Some(a) = render_or_skip(&plain, &dir.path().join("plain.png"), "128x128") else {
        return;
    };
    let a = covered(a);
    let b = covered(
        render_or_skip(&masked, &dir.path().join("masked.png"), "128x128")
            .expect("the plain file rendered"),
    );
    // The fur halo (10 % of the diagonal) adds a ring of covered pixels around the skin.
    assert!(
        b < a,
        "density 0 still draws fur: {b} vs {a} covered pixels"
    );
    assert!(b > a / 3, "the skin itself vanished: {b} vs {a}");
}

/// The viewer scales droop and lag by `_FUR_MASK.x`: fur of length 0.2 masked to a half, under
/// gravity g, must look like unmasked fur of length 0.1 under g / 2 (same strands, the same
/// droop at the tips), not like it under g. Skips without a GPU adapter unless
/// FURBAKE_REQUIRE_GPU=1.
#[test]
fn the_viewer_scales_motion_by_the_length_mask() {
    let dir = tempfile::tempdir().unwrap();
    // 128/255 is not exactly a half; the droop differs from the control by far more.
    let (short, masked) = plain_and_masked(dir.path(), "0.2", "--length-mask", 128);
    let render = |glb: &Path, name: &str, gravity: &str| {
        let set = format!("gravity_force={gravity}");
        render_with(glb, &dir.path().join(name), "128x128", &["--set", &set])
    };
    // Compare how much gravity changes each picture, so whatever else differs between the two
    // bakes (their extras' lengths) cancels out.
    let Some(short_still) = render(&short, "short0.png", "0") else {
        eprintln!("SKIPPED the_viewer_scales_motion_by_the_length_mask: no GPU adapter");
        return;
    };
    let short_half = render(&short, "short3.png", "0.3").unwrap();
    let short_full = render(&short, "short6.png", "0.6").unwrap();
    let masked_still = render(&masked, "masked0.png", "0").unwrap();
    let masked_full = render(&masked, "masked6.png", "0.6").unwrap();
    let (masked_droop, half_droop, full_droop) = (
        rmse(&masked_full, &masked_still),
        rmse(&short_half, &short_still),
        rmse(&short_full, &short_still),
    );
    // Measured: 0.0221 masked, 0.0216 short at g / 2, 0.0319 short at g.
    assert!(
        (masked_droop - half_droop).abs() < 0.5 * (full_droop - half_droop),
        "masked fur droops {masked_droop}, short fur {half_droop} at g/2 and {full_droop} at g"
    );
}

#[test]
fn an_all_black_length_mask_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let black = dir.path().join("black.png");
    image::GrayImage::from_pixel(4, 4, image::Luma([0]))
        .save(&black)
        .unwrap();
    let out = dir.path().join("bald.glb");
    let o = furbake(&[
        "bake",
        "--length-mask",
        black.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no fur to bake"));
    assert!(!out.exists());
}

/// Issue 21: flat and slab surfaces that their nodes stretch unevenly (a 4-vertex quad without
/// NORMAL stretched into a floor, a double-sided unit cube squashed into a 1 × 1 × 0.01 slab),
/// in one file: every fur vertex stays on its extrusion line as the renderer places it, float
/// and quantised, and the output validates.
#[test]
fn unevenly_scaled_flat_and_slab_surfaces_meet_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push = |bytes: &[u8], target: u32| {
        views.push(serde_json::json!({"buffer": 0, "byteOffset": bin.len(),
            "byteLength": bytes.len(), "target": target}));
        bin.extend_from_slice(bytes);
        bin.resize(bin.len().div_ceil(4) * 4, 0);
        views.len() - 1
    };
    let floats =
        |v: &[[f32; 3]]| -> Vec<u8> { v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect() };
    let shorts = |v: &[u16]| -> Vec<u8> { v.iter().flat_map(|i| i.to_le_bytes()).collect() };
    let quad = [
        [-0.5, 0.0, -0.5],
        [0.5, 0.0, -0.5],
        [0.5, 0.0, 0.5],
        [-0.5, 0.0, 0.5],
    ];
    let (mut cube, mut normals, mut cube_indices) = (Vec::new(), Vec::new(), Vec::new());
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let base = cube.len() as u16;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let (mut q, mut n) = ([0.0f32; 3], [0.0f32; 3]);
                q[axis] = sign * 0.5;
                q[u] = a * 0.5;
                q[v] = b * 0.5 * sign;
                n[axis] = sign;
                cube.push(q);
                normals.push(n);
            }
            cube_indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    let views_of = [
        push(&floats(&quad), 34962),
        push(&shorts(&[0, 2, 1, 0, 3, 2]), 34963),
        push(&floats(&cube), 34962),
        push(&floats(&normals), 34962),
        push(&shorts(&cube_indices), 34963),
    ];
    let vec3 = |view: usize, n: usize, bounds: bool| {
        let mut a = serde_json::json!({"bufferView": view, "componentType": 5126, "count": n,
            "type": "VEC3"});
        if bounds {
            a["min"] = serde_json::json!([-0.5, if n == 4 { 0.0 } else { -0.5 }, -0.5]);
            a["max"] = serde_json::json!([0.5, if n == 4 { 0.0 } else { 0.5 }, 0.5]);
        }
        a
    };
    let scalars = |view: usize, n: usize| serde_json::json!({"bufferView": view, "componentType": 5123, "count": n, "type": "SCALAR"});
    let input = dir.path().join("flat.gltf");
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [
            {"name": "floor", "mesh": 0, "scale": [3.0, 1.0, 1.0]},
            {"name": "slab", "mesh": 1, "translation": [0.0, 1.0, 0.0], "scale": [1.0, 1.0, 0.01]}
        ],
        "meshes": [
            {"name": "quad", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]},
            {"name": "cube", "primitives": [{"attributes": {"POSITION": 2, "NORMAL": 3},
                "indices": 4, "material": 0}]}
        ],
        "materials": [{"name": "card", "doubleSided": true}],
        "accessors": [
            vec3(views_of[0], 4, true),
            scalars(views_of[1], 6),
            vec3(views_of[2], 24, true),
            vec3(views_of[3], 24, false),
            scalars(views_of[4], 36)
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len(), "uri": format!(
            "data:application/octet-stream;base64,{}", base64::encode(&bin))}]
    });
    std::fs::write(&input, serde_json::to_vec(&doc).unwrap()).unwrap();
    assert_valid(&[&input]);
    let input = input.to_str().unwrap();
    for (name, extra) in [("float.glb", None), ("quantized.glb", Some("--quantize"))] {
        let mut args = vec![input, "--shells", "8"];
        args.extend(extra);
        let out = bake_to(dir.path(), name, &args);
        let report = inspect::check(&out).unwrap();
        assert_eq!(report.problems, Vec::<String>::new(), "{name}");
        assert_eq!(report.quantized, extra.is_some(), "{name}");
        // Both surfaces grew fur that stands off them (the rule has lines to check).
        let f = inspect::read_baked(&out).unwrap();
        assert_eq!(f.furs.len(), 2, "{name}");
        for view in &f.furs {
            let v = view.record.base_vertex_count as usize;
            let tip = view.first_vertex + (f.extras.shells as usize - 1) * v;
            let (a, b) = (f.positions[view.first_vertex], f.positions[tip]);
            assert!((0..3).any(|c| a[c] != b[c]), "{name}: a flat fur primitive");
        }
        // And `furbake inspect` itself says so, given the input.
        let printed = furbake_ok(&["inspect", out.to_str().unwrap(), "--input", input]);
        assert!(printed.contains("format contract ok"), "{name}: {printed}");
    }
}

/// Issue 22: a tiny model (tests/data/box.glb, 2 KB: 24 vertices, a 4x4 texture) must not ship
/// a texture that dwarfs it. The noise PNG is grey + alpha, optimised (it was 687,565 bytes of
/// fast-deflated RGBA at 512 px, 2.6 bytes a texel); its default size follows from the strands
/// across it (512 px at 128, 256 px at 64), and at 64 strands across the whole box at 32
/// shells is under 150 KB.
#[test]
fn a_tiny_box_carries_a_compact_noise_texture() {
    let dir = tempfile::tempdir().unwrap();
    let input = repo_root().join("tests/data/box.glb");
    assert!(
        std::fs::metadata(&input).unwrap().len() < 2200,
        "the box is tiny"
    );
    let noise_png = |report: &furbake_core::inspect::Report| {
        report
            .size_budget
            .iter()
            .find(|(name, _)| name.starts_with("noise image"))
            .map(|&(_, b)| b)
            .expect("the size budget lists the noise image")
    };
    let mut sizes = Vec::new();
    for (frequency, size) in [("128", 512u32), ("64", 256)] {
        let name = format!("box_{frequency}.glb");
        let out = dir.path().join(&name);
        let stderr = furbake(&[
            "bake",
            input.to_str().unwrap(),
            "--shells",
            "32",
            "--noise-frequency",
            frequency,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(stderr.status.success());
        // The bake says what it chose and why.
        let said = String::from_utf8_lossy(&stderr.stderr);
        assert!(
            said.contains(&format!(
                "noise texture {size} px: {frequency} strands across"
            )),
            "{said}"
        );
        assert_valid(&[&out]);
        let report = furbake_core::inspect::check(&out).unwrap();
        assert_eq!(report.noise_size, size);
        let png = noise_png(&report);
        // Under 1.25 bytes a texel: half of the fast RGBA encoding's.
        assert!(
            (png as f64) < 1.25 * (size * size) as f64,
            "{frequency}: {png} bytes of noise for {size}^2 texels"
        );
        sizes.push((report.bytes, png));
    }
    // The geometry is the same; only the noise differs (and the padding after it).
    let (big, small) = (sizes[0], sizes[1]);
    assert!((big.0 - big.1).abs_diff(small.0 - small.1) < 8, "{sizes:?}");
    assert!(
        small.0 < 150_000,
        "the box at 64 strands across: {} bytes",
        small.0
    );
}

/// Issue 21, in our viewer (stock three.js: `tests/stock_viewer.rs`): the fur has the colour the
/// surface shows. Each surface is baked with no flags and rendered twice by `furbake view`: with
/// fur, and bare (`--set density=0`: the alpha fit is zero everywhere, so only the skin draws).
/// Fur pixels are those that differ.
#[test]
fn our_viewer_shows_fur_of_the_colour_the_surface_shows() {
    use common::scene::{write_surface, Surface, HOLE_RADIUS};
    let dir = tempfile::tempdir().unwrap();
    let keep = std::env::var_os("FURBAKE_SURFACES_OUT").map(PathBuf::from);
    for surface in [
        Surface::TransformedQuad,
        Surface::CutOutPlane,
        Surface::WhiteSphere,
    ] {
        let name = format!("{surface:?}");
        let input = write_surface(dir.path(), surface);
        let out = dir.path().join(format!("{name}.glb"));
        furbake_ok(&[
            "bake",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        let png = |tag: &str| dir.path().join(format!("{name}_{tag}.png"));
        let view = ["--camera", "0,0"];
        let Some(fur) = render_with(&out, &png("fur"), "128x128", &view) else {
            return;
        };
        let bare = render_with(
            &out,
            &png("bare"),
            "128x128",
            &[&view[..], &["--set", "density=0"]].concat(),
        )
        .unwrap();
        if let Some(k) = &keep {
            std::fs::create_dir_all(k).unwrap();
            for tag in ["fur", "bare"] {
                std::fs::copy(png(tag), k.join(format!("{name}_{tag}.png"))).unwrap();
            }
        }
        let rgb = |p: &image::Rgba<u8>| [p[0] as i32, p[1] as i32, p[2] as i32];
        let background = rgb(bare.get_pixel(0, 0));
        let differs =
            |a: [i32; 3], b: [i32; 3]| (0..3).map(|c| (a[c] - b[c]).abs()).sum::<i32>() > 24;
        // (fur, bare, x, y) where the fur shows over the skin.
        let mut over_skin = Vec::new();
        let (mut lo, mut hi) = ([u32::MAX; 2], [0u32; 2]);
        for (x, y, b) in bare.enumerate_pixels() {
            let (f, b) = (rgb(fur.get_pixel(x, y)), rgb(b));
            if differs(b, background) {
                lo = [lo[0].min(x), lo[1].min(y)];
                hi = [hi[0].max(x), hi[1].max(y)];
                if differs(f, b) {
                    over_skin.push((f, b, x, y));
                }
            }
        }
        assert!(over_skin.len() > 1000, "{name}: {} fur px", over_skin.len());
        match surface {
            Surface::TransformedQuad => {
                // Blue over blue, red over red (the transform shifts the halves).
                let same = over_skin
                    .iter()
                    .filter(|(f, b, ..)| (f[2] > f[0]) == (b[2] > b[0]))
                    .count();
                println!(
                    "{name}: {same} of {} fur px of the half under them",
                    over_skin.len()
                );
                assert!(
                    same * 100 > over_skin.len() * 97,
                    "{name}: {same} of {}",
                    over_skin.len()
                );
            }
            Surface::CutOutPlane => {
                // No fur in the hole: well inside its disc (the plane spans the skin's bounds).
                let centre = [(lo[0] + hi[0]) as f32 / 2.0, (lo[1] + hi[1]) as f32 / 2.0];
                let radius = 0.8 * HOLE_RADIUS * (hi[0] - lo[0]) as f32;
                let inside =
                    |x: u32, y: u32| (x as f32 - centre[0]).hypot(y as f32 - centre[1]) < radius;
                let in_hole = fur
                    .enumerate_pixels()
                    .filter(|(x, y, p)| {
                        inside(*x, *y) && differs(rgb(p), rgb(bare.get_pixel(*x, *y)))
                    })
                    .count();
                println!(
                    "{name}: {in_hole} fur px in the hole, {} over the skin",
                    over_skin.len()
                );
                assert!(in_hole < 10, "{name}: {in_hole} fur px in the hole");
            }
            _ => {
                // A white material's fur is neutral: the root shadow darkens without a hue.
                let chroma = over_skin
                    .iter()
                    .map(|(f, ..)| {
                        (f.iter().max().unwrap() - f.iter().min().unwrap()) as f64 / 255.0
                    })
                    .sum::<f64>()
                    / over_skin.len() as f64;
                println!("{name}: mean fur chroma {chroma:.4}");
                assert!(chroma < 0.03, "{name}: fur chroma {chroma}");
            }
        }
    }
}
