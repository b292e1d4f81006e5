//! Frame time of furbake's merged single draw vs the technique's instanced draw (the base
//! mesh drawn N times with a per-instance layer, extruded in the vertex shader), on the same
//! device and scene, and frame time vs shell count.
//!
//! Run: `cargo bench -p furbake-viewer --bench frame --profile dev` (the dev profile reuses
//! the already-optimised dependency builds; the time is spent in the GPU driver, not in this
//! crate). Options via env: FURBAKE_BENCH_SIZE (default 512), FURBAKE_BENCH_FRAMES (20).
//! Each figure is the mean wall time of a submitted-and-waited frame after one warm-up.

use std::time::Duration;

use furbake_core::{pipeline::Input, BakeParams, Length, NoiseKind, Shells};
use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Gpu, Offscreen, ViewSettings};

fn env_u32(name: &str, default: u32) -> u32 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn main() {
    let size = env_u32("FURBAKE_BENCH_SIZE", 512);
    let frames = env_u32("FURBAKE_BENCH_FRAMES", 20);
    let gpu = match Gpu::headless() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("frame benchmark skipped: {e}");
            return;
        }
    };
    let device = gpu.describe();
    println!("device: {device}; {size}x{size}, {frames} frames per figure, blend mode");
    drop(gpu);

    let motion = FrameMotion {
        fur_velocity: glam::Vec3::new(0.3, 0.1, 0.0),
        ..Default::default()
    };
    println!(
        "{:>7} {:>9} {:>11} {:>14} {:>16}",
        "shells", "vertices", "merged ms", "instanced ms", "merged/instanced"
    );
    let mut merged_by_shells = Vec::new();
    for shells in [8u32, 16, 32, 64, 128] {
        // The demo sphere (64 segments, 32 rings) as the core bakes it.
        let params = BakeParams {
            shells: Shells::Fixed(shells),
            length: Length::Absolute(0.25),
            noise_kind: NoiseKind::Classic,
            noise_size: Some(512),
            ..BakeParams::default()
        };
        let mesh = furbake_viewer::source::bake(Input::Demo, &params).expect("the demo bakes");
        let mut s = ViewSettings::for_mesh(&mesh);
        s.params.gravity_force = 0.05;
        let gpu = Gpu::headless().expect("adapter found above");
        let mut off = Offscreen::new(gpu, &mesh, size, size, BlendMode::Blend).expect("offscreen");
        // Interleave A/B/A/B so drift (thermal, other load) hits both sides equally.
        let (mut merged, mut instanced) = (Duration::ZERO, Duration::ZERO);
        for _ in 0..2 {
            merged += off
                .time_frames(&s, &motion, FurDraw::Merged, frames / 2)
                .expect("frame");
            instanced += off
                .time_frames(&s, &motion, FurDraw::Instanced, frames / 2)
                .expect("frame");
        }
        let (m, i) = (merged / 2, instanced / 2);
        merged_by_shells.push((shells, m));
        println!(
            "{:>7} {:>9} {:>11.2} {:>14.2} {:>16.3}",
            shells,
            mesh.positions.len(),
            ms(m),
            ms(i),
            m.as_secs_f64() / i.as_secs_f64()
        );
    }
    let (s0, t0) = merged_by_shells[0];
    println!("\nmerged frame time relative to {s0} shells:");
    for (s, t) in &merged_by_shells {
        println!(
            "  {s:>4} shells: {:.2}x time for {:.0}x shells",
            t.as_secs_f64() / t0.as_secs_f64(),
            *s as f64 / s0 as f64
        );
    }
}
