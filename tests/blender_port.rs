//! The Blender port (engines/blender): the add-on imports baked files through its operator in
//! pip's `bpy` (Blender 5 as a Python module, installed by tests/blender/setup.sh) and renders
//! them in Cycles on the CPU. The checks themselves are Python scripts in tests/blender/; each
//! asserts, prints one `FURBAKE_RESULT {json}` line, and exits non-zero on failure.
//!
//! Without `bpy` these tests say why and pass, unless `FURBAKE_REQUIRE_BLENDER=1` (or
//! `FURBAKE_REQUIRE_STOCK=1`, which CI sets), where they fail. `FURBAKE_PYTHON` picks the
//! interpreter (default `python3`). The Fox part needs ../shared/assets/Fox.glb (required with
//! `FURBAKE_REQUIRE_ASSETS=1`). Renders go to a temporary folder (the Fox never into the
//! repository); `FURBAKE_BLENDER_OUT=DIR` keeps them.
//!
//! Run: `FURBAKE_REQUIRE_BLENDER=1 cargo test --test blender_port -- --nocapture`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

mod common;

/// Blender runs one check at a time: each one uses every core for Cycles.
static BLENDER: Mutex<()> = Mutex::new(());

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn python() -> String {
    std::env::var("FURBAKE_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn flag(name: &str) -> bool {
    std::env::var(name).as_deref() == Ok("1")
}

/// True when `bpy` imports; otherwise skips (prints why) or, when required, fails.
fn bpy_available() -> bool {
    let out = Command::new(python())
        .args(["-c", "import bpy; print(bpy.app.version_string)"])
        .output();
    let why = match out {
        Ok(o) if o.status.success() => return true,
        Ok(o) => format!(
            "`{} -c 'import bpy'` failed: {}",
            python(),
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
        ),
        Err(e) => format!("cannot run {}: {e}", python()),
    };
    if flag("FURBAKE_REQUIRE_BLENDER") || flag("FURBAKE_REQUIRE_STOCK") {
        panic!("Blender test cannot run: {why} (FURBAKE_REQUIRE_BLENDER/STOCK=1; run `bash tests/blender/setup.sh`)");
    }
    eprintln!("SKIPPED Blender test: {why} (run `bash tests/blender/setup.sh`; FURBAKE_REQUIRE_BLENDER=1 makes this a failure)");
    false
}

fn fox_or_skip() -> Option<PathBuf> {
    let fox = root().join("../shared/assets/Fox.glb");
    if fox.is_file() {
        return Some(fox);
    }
    assert!(
        !flag("FURBAKE_REQUIRE_ASSETS"),
        "FURBAKE_REQUIRE_ASSETS=1 but {} is missing",
        fox.display()
    );
    eprintln!("SKIPPED the Fox: {} is missing", fox.display());
    None
}

fn out_dir(name: &str) -> (PathBuf, Option<tempfile::TempDir>) {
    if let Ok(dir) = std::env::var("FURBAKE_BLENDER_OUT") {
        let d = PathBuf::from(dir).join(name);
        std::fs::create_dir_all(&d).unwrap();
        return (d, None);
    }
    let t = tempfile::tempdir().unwrap();
    (t.path().to_path_buf(), Some(t))
}

fn bake(args: &[&str], output: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_furbake"))
        .arg("bake")
        .args(args)
        .arg("-o")
        .arg(output)
        .arg("--quiet")
        .output()
        .expect("run furbake");
    assert!(
        out.status.success(),
        "furbake bake {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs a check script with `bpy`; returns its FURBAKE_RESULT object, or the failure.
fn run_check(
    script: &str,
    args: &[&Path],
    envs: &[(&str, &str)],
) -> Result<serde_json::Value, String> {
    let started = std::time::Instant::now();
    let out = Command::new(python())
        .arg(root().join("tests/blender").join(script))
        .args(args)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .envs(envs.iter().copied())
        .output()
        .expect("run python");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let result = stdout
        .lines()
        .find_map(|l| l.strip_prefix("FURBAKE_RESULT "))
        .map(|j| serde_json::from_str(j).expect("FURBAKE_RESULT is JSON"));
    eprintln!(
        "{script} {envs:?}: {:.1} s",
        started.elapsed().as_secs_f64()
    );
    match (out.status.success(), result) {
        (true, Some(r)) => Ok(r),
        (ok, r) => {
            let tail: Vec<&str> = stderr
                .lines()
                .chain(stdout.lines())
                .filter(|l| !l.starts_with("Fra:"))
                .collect();
            let tail = tail[tail.len().saturating_sub(25)..].join("\n");
            Err(format!(
                "{script} failed (exit ok: {ok}, result: {r:?}):\n{tail}"
            ))
        }
    }
}

fn check(script: &str, args: &[&Path]) -> serde_json::Value {
    let r = run_check(script, args, &[]).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{script}: {r}");
    r
}

/// Our viewer's screenshot of `glb` at 200 px and the camera 30,15 (plus `extra`), for a look
/// beside Cycles: `None` without a GPU adapter (which `FURBAKE_REQUIRE_GPU=1` refuses).
fn viewer_shot(glb: &Path, png: &Path, extra: &[&str]) -> Option<PathBuf> {
    let shot = Command::new(env!("CARGO_BIN_EXE_furbake"))
        .arg("view")
        .arg(glb)
        .arg("--screenshot")
        .arg(png)
        .args(["--size", "200x200", "--camera", "30,15"])
        .args(extra)
        .output()
        .expect("run furbake view");
    if shot.status.success() {
        return Some(png.to_path_buf());
    }
    let err = String::from_utf8_lossy(&shot.stderr);
    assert!(
        !flag("FURBAKE_REQUIRE_GPU"),
        "no viewer screenshot with FURBAKE_REQUIRE_GPU=1: {err}"
    );
    eprintln!("SKIPPED the comparison with our viewer (no GPU adapter): {err}");
    None
}

/// Runs `script` with `args`, then our viewer's picture when there is one.
fn check_against_viewer(script: &str, args: &[&Path], viewer: Option<PathBuf>) {
    let mut all = args.to_vec();
    if let Some(v) = &viewer {
        all.push(v);
    }
    check(script, &all);
}

/// The shared assets, each as `furbake bake` takes it (the input file): the Fox, alien.glb,
/// speeder/ (a .gltf with an external .bin) and alligator.obj. Missing ones skip, unless
/// `FURBAKE_REQUIRE_ASSETS=1`.
fn shared_assets_or_skip() -> Vec<PathBuf> {
    let dir = root().join("../shared/assets");
    let mut found = Vec::new();
    for name in common::SHARED_ASSETS {
        let path = dir.join(name);
        if path.is_file() {
            found.push(path);
        } else {
            assert!(
                !flag("FURBAKE_REQUIRE_ASSETS"),
                "FURBAKE_REQUIRE_ASSETS=1 but {} is missing",
                path.display()
            );
            eprintln!("SKIPPED {}: missing", path.display());
        }
    }
    found
}

/// Format-version-2 files import on every hash seed, with Blender's own importer and through
/// the operator: the default bakes of the demo sphere and the shared assets (no flags), each
/// with its `_FUR` attribute (layers on k / N, unit directions), every fur material rebuilt
/// with its own skin's colour, and every input object with all its faces per material, and
/// every input material, present. A control keeps the operator's work-around for Blender
/// 5.0's custom-attribute bug tested: the sphere with a second `_` attribute on its skin,
/// which the stock importer fails on some seeds and the operator imports on all.
#[test]
fn imports_on_every_hash_seed() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("seeds");
    let sphere = dir.join("sphere.glb");
    bake(&[], &sphere);
    let control = dir.join("sphere_two_custom_attributes.glb");
    let made = Command::new(python())
        .arg(root().join("tests/blender/check_import.py"))
        .arg("--add-custom-attribute")
        .args([&sphere, &control])
        .output()
        .expect("run check_import.py");
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let mut args = vec![sphere.display().to_string()];
    for input in shared_assets_or_skip() {
        let stem = input.file_stem().unwrap().to_str().unwrap();
        let out = dir.join(format!("{stem}_fur.glb"));
        bake(&[input.to_str().unwrap()], &out);
        args.push(format!("{}={}", out.display(), input.display()));
    }
    let assets = args.len() - 1;
    args.push(control.display().to_string());
    let args: Vec<&Path> = args.iter().map(Path::new).collect();
    let control_name = control.file_name().unwrap().to_str().unwrap();
    let mut control_stock_failures = 0;
    for seed in 0..10 {
        let s = seed.to_string();
        let r = run_check("check_import.py", &args, &[("PYTHONHASHSEED", &s)])
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let files = r["files"].as_object().unwrap();
        assert_eq!(files.len(), args.len(), "seed {seed}: {r}");
        for (name, entry) in files {
            assert_eq!(entry["furbake"], true, "seed {seed}, {name}: {entry}");
            assert_eq!(
                entry["problems"],
                serde_json::json!([]),
                "seed {seed}, {name}: {entry}"
            );
            assert_eq!(entry["layer_max"], 1.0, "seed {seed}, {name}: {entry}");
            assert!(
                entry["fur_objects"].as_u64().unwrap() >= 1,
                "seed {seed}, {name}: {entry}"
            );
            // The joint lag on the skinned Fox's fur object, the object's lag alone elsewhere.
            let skinned = name.starts_with("Fox_fur");
            let joint_lag = entry["joint_lag"].as_array().unwrap();
            assert!(
                joint_lag.iter().all(|j| j.as_bool() == Some(skinned)),
                "seed {seed}, {name}: {entry}"
            );
            if name == control_name {
                if entry["stock"] == false {
                    control_stock_failures += 1;
                }
            } else {
                // One custom attribute: Blender's own importer reads version 2 on every seed.
                assert_eq!(entry["stock"], true, "seed {seed}, {name}: {entry}");
            }
        }
    }
    eprintln!(
        "operator: {} of {} imports ({assets} shared assets); Blender's own importer: every \
         version-2 file, and the two-attribute control failed {control_stock_failures} of 10",
        10 * args.len(),
        10 * args.len()
    );
    // The pinned bpy (5.0.1) has the bug: without a failing control the work-around is untested.
    assert!(
        control_stock_failures > 0,
        "the stock importer never failed on two custom attributes: is the set-order bug fixed in this bpy?"
    );
}

/// The options a user bakes with import as well, through the same checks (one hash seed):
/// `--quantize` (KHR_mesh_quantization; the factors as normalized shorts), `--fur-colour`
/// (every fur material takes the override instead of its skin's colour) and a `.gltf` output
/// with its `.bin`, noise and images beside it: on the demo sphere and, where present, the
/// Fox (quantized), alien.glb (recoloured) and speeder/ (as .gltf); and a quad whose texture
/// has a `KHR_texture_transform`, which the fur must not apply again at TEXCOORD_3.
#[test]
fn quantized_recoloured_and_gltf_bakes_import() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("options");
    let recolour = ["--fur-colour", "0.2,0.4,0.9"];
    let mut args = Vec::new();
    for (name, flags) in [
        ("sphere_quantized.glb", &["--quantize"][..]),
        ("sphere_recoloured.gltf", &recolour[..]),
    ] {
        let out = dir.join(name);
        bake(flags, &out);
        args.push(out.display().to_string());
    }
    let quad = common::scene::write_surface(&dir, common::scene::Surface::TransformedQuad);
    let quad_fur = dir.join("transformed_quad_fur.glb");
    bake(&[quad.to_str().unwrap()], &quad_fur);
    args.push(format!("{}={}", quad_fur.display(), quad.display()));
    for input in shared_assets_or_skip() {
        let file = input.file_name().unwrap().to_str().unwrap();
        let (name, flags) = match file {
            "Fox.glb" => ("fox_quantized.glb", &["--quantize"][..]),
            "alien.glb" => ("alien_recoloured.glb", &recolour[..]),
            "craft_speederD.gltf" => ("speeder_fur.gltf", &[][..]),
            _ => continue,
        };
        let out = dir.join(name);
        let mut all = vec![input.to_str().unwrap()];
        all.extend_from_slice(flags);
        bake(&all, &out);
        args.push(format!("{}={}", out.display(), input.display()));
    }
    let args: Vec<&Path> = args.iter().map(Path::new).collect();
    let r = run_check("check_import.py", &args, &[("PYTHONHASHSEED", "0")])
        .unwrap_or_else(|e| panic!("{e}"));
    let files = r["files"].as_object().unwrap();
    assert_eq!(files.len(), args.len(), "{r}");
    for (name, entry) in files {
        assert_eq!(entry["problems"], serde_json::json!([]), "{name}: {entry}");
        assert_eq!(entry["stock"], true, "{name}: {entry}");
    }
    eprintln!("check_import.py: {r}");
}

/// The demo sphere, strands and classic noise: Cycles shows the fur (not black, beyond the
/// skin's silhouette, in the skin's colour), with our viewer's silhouette (IoU > 0.9 of the
/// object masks, fur included) and look under the add-on's preview rig (luminance within 15 %,
/// mean colour within ΔE76 6, chromaticity within 0.03; the old darkening fails them);
/// gravity pulls it down, the lag trails the motion, and Cycles' default 8 transparent bounces
/// (kept on request) render it black, with a warning.
#[test]
fn demo_sphere_renders_in_cycles() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("sphere");
    let strands = dir.join("sphere_strands.glb");
    let classic = dir.join("sphere_classic.glb");
    bake(&["--noise", "strands"], &strands);
    bake(&["--noise", "classic"], &classic);
    // Our viewer's picture at the same size and camera, for the side-by-side comparison.
    let viewer = viewer_shot(&strands, &dir.join("viewer.png"), &[]);
    check_against_viewer("check_sphere.py", &[&strands, &classic, &dir], viewer);
}

/// EEVEE renders the demo sphere headless (pip's `bpy` on Mesa's llvmpipe through EGL, shadows
/// off): fur beyond the skin's silhouette, not black, with our viewer's silhouette (IoU > 0.9).
#[test]
fn demo_sphere_renders_in_eevee() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("eevee");
    let sphere = dir.join("sphere.glb");
    bake(&[], &sphere);
    let viewer = viewer_shot(&sphere, &dir.join("viewer.png"), &[]);
    check_against_viewer("check_eevee.py", &[&sphere, &dir], viewer);
}

/// The shared Fox: the fur takes the skin's texture, the Walk deforms skin and fur together,
/// the Cycles render shows fur in the Fox's colours at two times of the Walk, and its rest
/// pose looks as our viewer's (the sphere's limits and control).
#[test]
fn fox_walks_with_fur_in_cycles() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let Some(fox) = fox_or_skip() else { return };
    let (dir, _keep) = out_dir("fox");
    let fox_fur = dir.join("fox_fur.glb");
    bake(&[fox.to_str().unwrap()], &fox_fur);
    // Our viewer's picture of the rest pose, for the look under the same rig.
    let viewer = viewer_shot(
        &fox_fur,
        &dir.join("fox_viewer.png"),
        &["--animation", "none"],
    );
    check_against_viewer("check_fox.py", &[&fox_fur, &dir], viewer);
}

/// The Fox's Walk at 0.35 s (`check_joint_lag.py`): the add-on's per-joint lag displaces the
/// fur as our viewer's maths do (`SkinMotion`: each joint's spring-filtered skinning-matrix
/// rate, blended by the vertex's weights and applied to its root), on the legs and on the body;
/// a leg's fur lags against that leg's own motion, the legs' fur differently from the body's,
/// which no object-level lag (one offset for every vertex) does. Controls: the joint lag off,
/// and the best single offset for all vertices, must both miss the viewer on the legs.
#[test]
fn fox_fur_lags_per_joint_as_the_viewer() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let Some(fox) = fox_or_skip() else { return };
    const TIME: f32 = 0.35;
    let (dir, _keep) = out_dir("fox_joint_lag");
    let fox_fur = dir.join("fox_fur.glb");
    bake(&[fox.to_str().unwrap()], &fox_fur);
    // The viewer's CPU side: what its shader's joint buffer holds at TIME into the Walk.
    let mesh = furbake_viewer::mesh::load_view_mesh(&fox_fur).expect("the viewer reads the bake");
    let skeleton = mesh.skeleton.clone().expect("the baked Fox keeps its skin");
    let walk = skeleton.find_animation("Walk").expect("the Fox has a Walk");
    let mut motion = furbake_viewer::SkinMotion::with_lag_unit(
        skeleton.clone(),
        Some(walk.clone()),
        mesh.bounding_radius(),
    );
    motion.advance_to(TIME);
    let joints: Vec<serde_json::Value> = motion
        .joints()
        .iter()
        .zip(&skeleton.rig.joints)
        .map(|(pose, &node)| {
            serde_json::json!({
                "name": skeleton.rig.nodes[node as usize].name,
                "lag": pose.lag.to_cols_array(),
                "skin": pose.skin.to_cols_array(),
            })
        })
        .collect();
    let viewer = dir.join("viewer_joint_lag.json");
    let facts = serde_json::json!({
        "time": TIME,
        "animation": walk.name,
        "duration": walk.duration,
        "lag_unit": motion.lag_unit,
        "joints": joints,
    });
    std::fs::write(&viewer, facts.to_string()).unwrap();
    check("check_joint_lag.py", &[&fox_fur, &viewer]);
}

/// The zip that engines/blender/build_zip.py writes installs as a Blender extension and
/// registers the operator.
#[test]
fn addon_zip_installs_as_an_extension() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("install");
    let zip = dir.join("furbake_blender.zip");
    let built = Command::new(python())
        .arg(root().join("engines/blender/build_zip.py"))
        .arg(&zip)
        .output()
        .expect("run build_zip.py");
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    let user = dir.join("blender-user");
    std::fs::create_dir_all(&user).unwrap();
    let r = check("check_install.py", &[&zip, &user]);
    assert_eq!(r["enabled"], true, "{r}");
}

/// The generated placements scene (`furbake_core::demo::placements_scene`): the add-on gives
/// every node and every `EXT_mesh_gpu_instancing` instance its fur (Blender's importer makes
/// an object of each, sharing the mesh): a fur object at each placement, its fur material
/// rebuilt and its motion modifier added, the mirrored one mirrored. (Its bounds hold the fur
/// as the modifier droops it: their centre sits ~0.04 below the sphere's.)
#[test]
fn every_node_and_instance_gets_its_fur() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("placements");
    let input = dir.join("placements.glb");
    std::fs::write(&input, furbake_core::demo::placements_scene()).unwrap();
    let baked = dir.join("placements_fur.glb");
    bake(&[input.to_str().unwrap()], &baked);
    let r = check("check_placements.py", &[&baked]);
    let objects = r["objects"].as_array().expect("objects");
    let centres = furbake_core::demo::PLACED_CENTRES;
    assert_eq!(
        objects.len(),
        centres.len(),
        "one fur object per placement: {r}"
    );
    for (k, c) in centres.iter().enumerate() {
        let at: Vec<&serde_json::Value> = objects
            .iter()
            .filter(|o| {
                let p = o["centre"].as_array().unwrap();
                (0..3).all(|i| (p[i].as_f64().unwrap() - c[i] as f64).abs() < 0.15)
            })
            .collect();
        assert_eq!(at.len(), 1, "placement {c:?}: fur objects there: {at:?}");
        let o = at[0];
        assert_eq!(o["fur_rebuilt"], true, "{o}");
        assert_eq!(o["motion"], true, "{o}");
        // The second placement is the mirrored node.
        assert_eq!(o["mirrored"], k == 1, "{o}");
    }
}

/// `--compress` (EXT_meshopt_compression, required; FORMAT.md "Compressed files"): Blender 5's
/// glTF importer cannot decode it, so the add-on refuses such a file before importing, naming
/// the file and the extension and saying to bake without `--compress`, and imports nothing;
/// the same sphere baked without it imports with its fur (the refusal is the extension's).
#[test]
fn compressed_bake_is_refused_with_a_way_out() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("compressed");
    let compressed = dir.join("sphere_compressed.glb");
    let plain = dir.join("sphere_plain.glb");
    bake(&["--compress"], &compressed);
    bake(&[], &plain);
    let r = check("check_compressed.py", &[&compressed, &plain]);
    let refused = r["refused"]
        .as_str()
        .unwrap_or_else(|| panic!("the operator imported a --compress file: {r}"));
    for part in [
        furbake_core::format::EXT_MESHOPT_COMPRESSION,
        "without --compress",
        compressed.file_name().unwrap().to_str().unwrap(),
    ] {
        assert!(
            refused.contains(part),
            "the refusal does not say {part:?}: {refused}"
        );
    }
    assert_eq!(r["objects_after_refusal"], 0, "{r}");
    // Blender's own importer: if it ever decodes the extension, the add-on should import it.
    assert!(
        r["stock_error"]
            .as_str()
            .is_some_and(|e| e.contains(furbake_core::format::EXT_MESHOPT_COMPRESSION)),
        "Blender's glTF importer no longer refuses EXT_meshopt_compression: import --compress \
         files instead of refusing them: {r}"
    );
    assert!(r["plain_fur_objects"].as_u64().unwrap() >= 1, "{r}");
}

/// Groomed fur in Cycles: combed sideways at bake time, then a steady wind down and half the
/// length through the motion modifier, looks as our viewer draws it with the same parameters
/// (the sphere's look limits), and its fringe beyond the bare skin is the viewer's. The
/// control, the same file calm and at full length, has another fringe.
#[test]
fn groomed_fur_in_cycles_matches_the_viewer() {
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("groomed");
    let combed = dir.join("combed.glb");
    bake(&common::COMBED_SIDEWAYS, &combed);
    let length = common::fur_extras(&combed)["length"]
        .as_f64()
        .expect("extras.furbake.length");
    let groom = common::groom_settings(length);
    fn set(values: &[String]) -> Vec<&str> {
        values.iter().flat_map(|v| ["--set", v.as_str()]).collect()
    }
    let Some(groomed) = viewer_shot(&combed, &dir.join("viewer_groomed.png"), &set(&groom)) else {
        return;
    };
    let skin = viewer_shot(
        &combed,
        &dir.join("viewer_skin.png"),
        &set(&["growth=0".to_string()]),
    )
    .expect("furbake view renders (it did for the groomed view)");
    let strength = format!("{length}");
    check(
        "check_groomed.py",
        &[&combed, Path::new(&strength), &groomed, &skin, &dir],
    );
}

/// README "The look does not change with the shell count", in Cycles: the demo sphere whole,
/// front view, 128 px, at 16 and 128 shells for both noise kinds, its coverage and mean colour
/// measured as the viewer's study test and the three.js port's test measure them
/// (`furbake_study::look`, against the skin alone: growth 0). At 16 shells both stay within
/// `look::TOLERANCE` of 128 shells'. A strands shell at 16 integrates 2 sub-slabs, the second
/// read where the view ray crosses it; the control reads it at the fragment's own texel (the
/// add-on before, as a node tree has no screen-space derivatives): it loses strands towards
/// the rim, past the tolerance and measurably worse than the ray.
#[test]
fn cycles_looks_at_16_shells_as_at_128() {
    use furbake_study::look;
    let _one = BLENDER.lock().unwrap_or_else(|e| e.into_inner());
    if !bpy_available() {
        return;
    }
    let (dir, _keep) = out_dir("shell_count");
    let mut files = Vec::new();
    for kind in ["classic", "strands"] {
        for n in ["16", "128"] {
            let glb = dir.join(format!("{kind}_{n}.glb"));
            bake(&["--noise", kind, "--shells", n], &glb);
            files.push(glb);
        }
    }
    // Cycles on the CPU: small, and 16 samples (a mean over the object's ~10k pixels).
    let (size, samples) = (Path::new("128"), Path::new("16"));
    let mut args = vec![size, samples, dir.as_path()];
    args.extend(files.iter().map(PathBuf::as_path));
    let r = check("check_shell_count.py", &args);
    let strands_16 = &r["strands_16"];
    assert_eq!(strands_16["sub_slabs"], 2, "{r}");
    assert_eq!(strands_16["view_ray"], true, "{r}");
    assert_eq!(strands_16["drift_attributes"], true, "{r}");
    // The column's strand is as grown: the material reads the object's own Growth.
    assert_eq!(r["strands_16_growth_read"], 0.75, "{r}");
    // The strands stand along the sphere's normal, as long as the fur.
    let length = common::fur_extras(&files[2])["length"].as_f64().unwrap();
    assert!(
        strands_16["strand_cos_normal"].as_f64().unwrap() > 0.99,
        "the strand attribute is not along the normal: {r}"
    );
    // The UV frame grows as Blender's own tangents say u and v do (MikkTSpace).
    for name in [
        "furbake_dp_du_cos_mikktspace",
        "furbake_dp_dv_cos_mikktspace",
    ] {
        assert!(
            strands_16[name].as_f64().unwrap() > 0.95,
            "the UV frame is not the UV map's: {name}: {r}"
        );
    }
    for end in strands_16["strand_length"].as_array().unwrap() {
        let l = end.as_f64().unwrap();
        assert!(
            (l - length).abs() < 0.02 * length,
            "strand length {l} against {length}: {r}"
        );
    }
    let png = |name: &str| {
        let path = dir.join(format!("{name}.png"));
        image::open(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .to_rgba8()
    };
    for kind in ["classic", "strands"] {
        let skin = png(&format!("{kind}_128_skin"));
        let densest = png(&format!("{kind}_128_fur"));
        let bg = skin.get_pixel(0, 0);
        let mask = look::object_mask(&skin, &densest, [bg[0], bg[1], bg[2]]);
        let reference = look::look(&densest, &skin, &mask);
        assert!(
            reference.coverage > 0.2,
            "{kind}: the fur covers the sphere"
        );
        // (relative coverage change, signed; relative mean-colour distance) against 128 shells.
        let change = |name: &str| {
            let l = look::look(&png(name), &png(&format!("{kind}_16_skin")), &mask);
            let (dc, dm) = l.against(&reference);
            (dc * (l.coverage - reference.coverage).signum(), dm)
        };
        let (c, m) = change(&format!("{kind}_16_fur"));
        eprintln!(
            "Cycles, {kind}, 16 shells against 128: coverage {:+.1} %, mean colour {:.1} % off",
            100.0 * c,
            100.0 * m
        );
        assert!(
            c.abs() <= look::TOLERANCE && m <= look::TOLERANCE,
            "{kind}: the look at 16 shells is not the look at 128 (coverage {c:+.3}, mean {m:.3})"
        );
        if kind == "strands" {
            let (cc, cm) = change("strands_16_one_texel");
            eprintln!(
                "Cycles, strands control (every sub-slab at one texel): coverage {:+.1} %, mean \
                 colour {:.1} % off",
                100.0 * cc,
                100.0 * cm
            );
            assert!(
                cc.abs() > look::TOLERANCE || cm > look::TOLERANCE,
                "the one-texel control is within the tolerance: the measure cannot fail"
            );
            assert!(
                cm > m + 0.01,
                "reading along the view ray is not measurably better than one texel"
            );
        }
    }
}
