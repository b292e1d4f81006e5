//! Support for the GPU tests of this crate and of the crates built on it (the study), so the
//! skip-or-fail rule and the test sphere are written once.

use furbake_core::{demo, format::NoiseKind, pipeline::Input, BakeParams, Length, Shells};

use crate::gpu::Gpu;
use crate::mesh::ViewMesh;

/// Whether `FURBAKE_REQUIRE_GPU=1`: CI (with lavapipe or a GPU), where a GPU test must run.
pub fn gpu_required() -> bool {
    std::env::var("FURBAKE_REQUIRE_GPU").as_deref() == Ok("1")
}

/// A headless device, or `None` (with a printed reason) when there is no adapter. With
/// `FURBAKE_REQUIRE_GPU=1` a missing adapter panics instead, so CI cannot silently skip.
pub fn gpu_or_skip(test: &str) -> Option<Gpu> {
    match Gpu::headless() {
        Ok(g) => Some(g),
        Err(e) => {
            if gpu_required() {
                panic!("{test}: FURBAKE_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("SKIPPED {test}: {e} (set FURBAKE_REQUIRE_GPU=1 to make this a failure)");
            None
        }
    }
}

/// The tests' small furry sphere: the core's demo sphere (radius 1, 32 segments, 16 rings),
/// baked with `shells` shells of fur 0.3 long and a 128-texel noise of `kind`, read back from
/// its file ([`crate::source::bake`]): the tests draw what the baker writes. `strands` gives
/// long visible strands (their layers reach up to the strand height), `classic` the technique's
/// alpha fit (visible only below layer 0.4).
pub fn small_sphere(kind: NoiseKind, shells: u32) -> ViewMesh {
    let params = BakeParams {
        shells: Shells::Fixed(shells),
        length: Length::Absolute(0.3),
        noise_kind: kind,
        noise_size: Some(128),
        // Not a `demo:` spec: a reload must not re-bake it as the full-size demo.
        source: "test:small_sphere".into(),
        ..BakeParams::default()
    };
    crate::source::bake(Input::Mesh(demo::sphere(1.0, 32, 16)), &params)
        .expect("the demo sphere bakes")
}
