//! The issue-10 figures on the shared real assets (`../shared/assets`, beside the repository):
//! strand-size spread of the fur UVs, and the inverted fraction of the outermost shell with the
//! default length before and after concave shortening. Run with `--nocapture` to see the table.
//! A missing asset skips, unless `FURBAKE_REQUIRE_ASSETS=1`.

use std::path::{Path, PathBuf};

use furbake_core::{
    bake::MAX_INVERTED_AREA,
    load,
    pipeline::{run, Input, Silent},
    prepare::{spread_of, Spread, SpreadPart},
    BakeParams,
};

const ASSETS: [&str; 4] = [
    "Fox.glb",
    "alien.glb",
    "speeder/craft_speederD.gltf",
    "alligator.obj",
];

fn asset(name: &str) -> Option<PathBuf> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets")
        .join(name);
    if path.exists() {
        return Some(path);
    }
    assert!(
        std::env::var("FURBAKE_REQUIRE_ASSETS").as_deref() != Ok("1"),
        "FURBAKE_REQUIRE_ASSETS=1 but {} is missing",
        path.display()
    );
    eprintln!("skipping {name}: {} is missing", path.display());
    None
}

struct Figures {
    /// The spread of the input's own UVs over every surface (`None`: it has none).
    input_spread: Option<Spread>,
    fur_spread: Spread,
    fur_primitives: usize,
    inverted_full_length: f32,
    inverted_shortened: f32,
    mean_length: f32,
    /// What the output keeps of the input.
    kept: String,
}

/// Bake with the defaults (and once without shortening); what the bake reports and keeps.
fn figures(path: &Path) -> Figures {
    let loaded = load::load(path, &load::LoadOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let surfaces: Vec<_> = if loaded.surfaces.is_empty() {
        vec![(loaded.mesh.clone(), 1.0)]
    } else {
        loaded
            .surfaces
            .iter()
            .map(|s| (s.mesh.clone(), s.scale()))
            .collect()
    };
    let parts: Option<Vec<SpreadPart>> = surfaces
        .iter()
        .map(|(m, scale)| {
            Some((
                m.positions.as_slice(),
                m.indices.as_slice(),
                m.uvs.as_deref()?,
                *scale,
            ))
        })
        .collect();
    let input_spread = parts.map(|p| spread_of(&p));
    let params = BakeParams {
        noise_kind: furbake_core::NoiseKind::Strands,
        ..BakeParams::default()
    };
    let baked = run(Input::File(path.into()), &params, &mut Silent).unwrap();
    let full = run(
        Input::File(path.into()),
        &BakeParams {
            concave_shortening: false,
            ..params.clone()
        },
        &mut Silent,
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.glb");
    furbake_core::write::write(&out, &baked.scene).unwrap();
    let kept = if loaded.carried.is_none() {
        let m = &loaded.mesh;
        format!(
            "everything: {} vertices, {} triangles{}",
            m.vertex_count(),
            m.triangle_count(),
            if m.uvs.is_none() {
                " (no UVs, no normals: both made)"
            } else {
                ""
            }
        )
    } else {
        let lost = furbake_core::inspect::kept(path, &out).unwrap();
        assert!(lost.is_empty(), "{}: lost {lost:?}", path.display());
        let json = &baked.scene.carried.json;
        let count = |k: &str| json.get(k).and_then(|v| v.as_array()).map_or(0, Vec::len);
        let primitives: usize = json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m["primitives"].as_array().unwrap().len())
            .sum();
        format!(
            "everything: {} nodes, {} meshes, {primitives} primitives, {} materials, {} images, {} skins, {} animations",
            count("nodes"),
            count("meshes"),
            count("materials"),
            count("images"),
            count("skins"),
            count("animations"),
        )
    };
    Figures {
        input_spread,
        fur_spread: baked.asset_spread.expect("fur UVs of its own"),
        fur_primitives: baked.scene.furs.len(),
        inverted_full_length: full.inverted_fraction,
        inverted_shortened: baked.inverted_fraction,
        mean_length: baked.mean_length_factor,
        kept,
    }
}

#[test]
fn shared_assets_get_even_strands_and_fur_that_does_not_fold() {
    eprintln!(
        "| asset | fur primitives | spread, input UVs | spread, fur UVs | inverted, full length | inverted, shortened | mean length | kept |"
    );
    eprintln!("|---|---|---|---|---|---|---|---|");
    for name in ASSETS {
        let Some(path) = asset(name) else { continue };
        let f = figures(&path);
        let input = f
            .input_spread
            .map_or("no UVs".to_string(), |s| format!("{:.3}", s.cv));
        eprintln!(
            "| {name} | {} | {input} | {:.3} | {:.2} % | {:.3} % | {:.1} % | {} |",
            f.fur_primitives,
            f.fur_spread.cv,
            100.0 * f.inverted_full_length,
            100.0 * f.inverted_shortened,
            100.0 * f.mean_length,
            f.kept
        );
        assert!(f.fur_spread.cv <= 0.25, "{name}: spread {:?}", f.fur_spread);
        assert_eq!(f.fur_spread.degenerate_area, 0.0, "{name}");
        assert!(
            f.inverted_shortened < MAX_INVERTED_AREA,
            "{name}: {} inverted",
            f.inverted_shortened
        );
        assert!(
            f.mean_length >= 0.8,
            "{name}: mean length {}",
            f.mean_length
        );
    }
}
