//! Bake throughput: a ~1 M-vertex sphere into 32 shells, against a memcpy of the same number
//! of bytes into a fresh buffer, measured in the same run.
//!
//! `cargo bench -p furbake-core --bench bake`; both report throughput in bytes/s, and the
//! ratio of the two times is the figure to quote (the machine is noisy; the ratio less so).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use furbake_core::{bake, demo, noise, params::UvMode, prepare, BakeParams};

fn bench(c: &mut Criterion) {
    let mesh = demo::sphere(1.0, 1414, 707); // 1415 × 708 ≈ 1.0 M vertices
    let prepared = prepare::prepare(mesh, UvMode::Input, "bench").unwrap();
    let params = BakeParams {
        shells: 32,
        max_output_bytes: u64::MAX,
        ..BakeParams::default()
    };
    let length = bake::resolve_length(params.length, &prepared.mesh).unwrap();
    let texture = noise::generate(
        params.noise_kind,
        params.noise_size,
        params.noise_frequency,
        params.seed,
    )
    .unwrap();
    let bytes = bake::bake_prepared(&prepared, length, texture.clone(), &params)
        .unwrap()
        .layout
        .total;
    eprintln!(
        "input: {} vertices, {} triangles; output: {} bytes ({} vertices)",
        prepared.mesh.vertex_count(),
        prepared.mesh.triangle_count(),
        bytes,
        prepared.mesh.vertex_count() * 33
    );

    let mut group = c.benchmark_group("bake_1M_vertices_32_shells");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(bytes as u64));
    group.bench_function("bake", |b| {
        b.iter(|| {
            black_box(bake::bake_prepared(&prepared, length, texture.clone(), &params).unwrap())
        })
    });
    let source = vec![0x5Au8; bytes];
    group.bench_function("memcpy_baseline", |b| {
        b.iter(|| {
            let mut dest = vec![0u8; bytes];
            dest.copy_from_slice(black_box(&source));
            black_box(dest)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
