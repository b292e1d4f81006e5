#![no_main]
//! Fuzz target: `in.obj` through the loader and the whole bake.

#[path = "harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::run("in.obj", data));
