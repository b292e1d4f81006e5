//! Support for the GPU tests of this crate and of the crates built on it (the study), so the
//! skip-or-fail rule is written once.

use crate::gpu::Gpu;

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
