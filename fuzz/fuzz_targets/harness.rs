//! Shared by every target: bake the bytes as `name` through the whole pipeline
//! (`furbake_core::pipeline::run`: load, prepare, noise, shells, quantise) and encode the GLB,
//! with small limits so a run stays fast. Any panic, abort, timeout or oversized allocation is
//! a finding.

use std::path::Path;

use furbake_core::{
    params::UvMode,
    pipeline::{self, Input, Silent},
    write, BakeParams, Shells,
};

/// A folder that does not exist: external URIs resolve, but read nothing.
const BASE: &str = "/nonexistent-furbake-fuzz";

/// 64 MiB: far above what a 4 KiB input legitimately loads into.
const LIMIT: u64 = 64 << 20;

pub fn run(name: &str, data: &[u8]) {
    let path = Path::new(BASE).join(name);
    let params = BakeParams {
        shells: Shells::Fixed(2),
        noise_size: Some(64),
        noise_frequency: 8.0,
        uv: UvMode::InputOrBox,
        max_output_bytes: LIMIT,
        // Every other input also goes through the quantiser.
        quantize: data.len() % 2 == 0,
        ..BakeParams::default()
    };
    let input = Input::Bytes {
        path,
        bytes: data.to_vec(),
    };
    if let Ok(baked) = pipeline::run(input, &params, &mut Silent) {
        let glb = write::glb_bytes(&baked.scene);
        assert!(glb.len() >= baked.scene.fur_bytes());
    }
}
