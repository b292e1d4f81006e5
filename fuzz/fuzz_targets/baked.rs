#![no_main]
//! Fuzz target: bytes as a baked `.glb` through the reader of baked files
//! (`inspect::read_baked`: the streamed buffers of `load::buffers`, versions 1 and 2) and
//! the format rules (`inspect::check_baked`). Any panic, abort or timeout is a finding; an error is
//! not.

use std::path::PathBuf;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    // The reader takes a path: one file per fuzzing process, rewritten each run.
    let path: PathBuf =
        std::env::temp_dir().join(format!("furbake-fuzz-baked-{}.glb", std::process::id()));
    std::fs::write(&path, data).expect("the temporary folder is writable");
    if let Ok(baked) = furbake_core::inspect::read_baked(&path) {
        let _ = furbake_core::inspect::check_baked(&baked);
    }
});
