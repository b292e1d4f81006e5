//! The issue-10 figures on the shared real assets (`../shared/assets`, beside the repository):
//! strand-size spread of the fur UVs, and the inverted fraction of the outermost shell with the
//! default length before and after concave shortening. Run with `--nocapture` to see the table.
//! A missing asset skips, unless `FURBAKE_REQUIRE_ASSETS=1`.

use std::path::{Path, PathBuf};

use furbake_core::{
    bake::concave,
    load,
    params::Length,
    prepare::{fur_uv, normals, optimize, validate, weld},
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
    input_spread: Option<fur_uv::Spread>,
    fur_spread: fur_uv::Spread,
    islands: usize,
    charts: usize,
    shortening: concave::Shortening,
}

/// The stages of `prepare`, with fur UVs where the bake will make them (after the normals, so a
/// split vertex keeps its smooth normal) and without needing input UVs.
fn figures(path: &Path) -> Figures {
    let mut mesh = load::load(path, &load::LoadOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .mesh;
    validate::drop_degenerate_triangles(&mut mesh);
    if mesh.normals.is_none() {
        mesh.normals = Some(normals::angle_weighted(&mesh));
    }
    let input_spread = mesh
        .uvs
        .as_ref()
        .map(|uv| fur_uv::spread(&mesh.positions, &mesh.indices, uv));
    let strand = fur_uv::StrandWidth::default().resolve(mesh.diagonal());
    let fur = fur_uv::apply(&mut mesh, strand * 128.0);
    let fur_spread = fur_uv::spread(&mesh.positions, &mesh.indices, &fur.uvs);
    optimize::optimize(&mut mesh);
    let directions = weld::fur_directions(&mesh);
    let length = match Length::default() {
        Length::Relative(r) => r * mesh.diagonal(),
        Length::Absolute(l) => l,
    };
    let shortening = concave::shorten(&mesh.positions, &directions, &mesh.indices, length, None);
    Figures {
        input_spread,
        fur_spread,
        islands: fur.islands,
        charts: fur.charts,
        shortening,
    }
}

#[test]
fn shared_assets_get_even_strands_and_fur_that_does_not_fold() {
    eprintln!(
        "| asset | input UV spread | fur UV spread | islands / charts | inverted before | inverted after | mean length |"
    );
    eprintln!("|---|---|---|---|---|---|---|");
    for name in ASSETS {
        let Some(path) = asset(name) else { continue };
        let f = figures(&path);
        let input = f.input_spread.map_or("no UVs".to_string(), |s| {
            format!(
                "{:.3} ({:.1} % no UV area)",
                s.cv,
                100.0 * s.degenerate_area
            )
        });
        let s = &f.shortening;
        eprintln!(
            "| {name} | {input} | {:.3} | {} / {} | {:.2} % | {:.3} % | {:.1} % |",
            f.fur_spread.cv,
            f.islands,
            f.charts,
            100.0 * s.inverted_before,
            100.0 * s.inverted_after,
            100.0 * s.mean_length
        );
        assert!(f.fur_spread.cv <= 0.25, "{name}: spread {:?}", f.fur_spread);
        assert_eq!(f.fur_spread.degenerate_area, 0.0, "{name}");
        assert!(
            s.inverted_after < concave::MAX_INVERTED_AREA,
            "{name}: {} inverted",
            s.inverted_after
        );
        assert!(
            s.mean_length >= 0.8,
            "{name}: mean length {}",
            s.mean_length
        );
    }
}
