//! Shared by every target: load the bytes as `name`, then run the whole bake on what loads
//! (prepare, shells, GLB bytes), with small limits so a run stays fast. Any panic, abort,
//! timeout or oversized allocation is a finding.

use std::path::Path;
use std::sync::OnceLock;

use furbake_core::{bake, load, noise, params::UvMode, prepare, write, BakeParams};

/// A folder that does not exist: external URIs resolve, but read nothing.
const BASE: &str = "/nonexistent-furbake-fuzz";

/// 64 MiB: far above what a 4 KiB input legitimately loads into.
const LIMIT: u64 = 64 << 20;

pub fn run(name: &str, data: &[u8]) {
    let path = Path::new(BASE).join(name);
    let options = load::LoadOptions {
        max_bytes: LIMIT,
        ..load::LoadOptions::default()
    };
    let Ok(loaded) = load::load_bytes(&path, data, &options) else {
        return;
    };
    let uv = if loaded.mesh.uvs.is_some() {
        UvMode::Input
    } else {
        UvMode::Box
    };
    let params = BakeParams {
        shells: 2,
        noise_size: 64,
        noise_frequency: 8.0,
        uv,
        max_output_bytes: LIMIT,
        source: path.display().to_string(),
        ..BakeParams::default()
    };
    let Ok(prepared) = prepare::prepare(loaded.mesh, params.uv, &params.source) else {
        return;
    };
    let Ok(length) = bake::resolve_length(params.length, &prepared.mesh) else {
        return;
    };
    static NOISE: OnceLock<noise::NoiseTexture> = OnceLock::new();
    let texture = NOISE
        .get_or_init(|| {
            noise::generate(params.noise_kind, 64, 8.0, 1).expect("valid noise parameters")
        })
        .clone();
    if let Ok(asset) = bake::bake_prepared(&prepared, length, texture, &params) {
        let glb = write::glb_bytes(&asset);
        assert!(glb.len() >= asset.layout.total);
    }
}
