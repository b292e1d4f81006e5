//! What the CLI benches share: their settings, their input GLB, and a child process's wall time
//! and peak RSS.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use furbake_core::format::Attribute;
use furbake_core::mesh::Mesh;

/// A plain GLB of `mesh`: POSITION, NORMAL, TEXCOORD_0, u32 indices.
pub fn write_glb(mesh: &Mesh, path: &Path) {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push = |bytes: &[u8], target: u32| {
        views.push(format!(
            r#"{{"buffer":0,"byteOffset":{},"byteLength":{},"target":{target}}}"#,
            bin.len(),
            bytes.len()
        ));
        bin.extend_from_slice(bytes);
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
    };
    let n = mesh.positions.len();
    let normals = mesh.normals.as_ref().expect("demo meshes have normals");
    let uvs = mesh.uvs.as_ref().expect("demo meshes have UVs");
    push(bytemuck::cast_slice(&mesh.positions), 34962);
    push(bytemuck::cast_slice(normals), 34962);
    push(bytemuck::cast_slice(uvs), 34962);
    push(bytemuck::cast_slice(&mesh.indices), 34963);
    let (lo, hi) = mesh.positions.iter().fold(
        ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [lo[0].min(p.x), lo[1].min(p.y), lo[2].min(p.z)],
                [hi[0].max(p.x), hi[1].max(p.y), hi[2].max(p.z)],
            )
        },
    );
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"{position}":0,"{normal}":1,"{uv}":2}},"indices":3}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":{lo:?},"max":{hi:?}}},
{{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}},
{{"bufferView":2,"componentType":5126,"count":{n},"type":"VEC2"}},
{{"bufferView":3,"componentType":5125,"count":{},"type":"SCALAR"}}],
"bufferViews":[{}],"buffers":[{{"byteLength":{}}}]}}"#,
        mesh.indices.len(),
        views.join(","),
        bin.len(),
        position = Attribute::Position.name(),
        normal = Attribute::Normal.name(),
        uv = Attribute::Texcoord0.name(),
    );
    let out = furbake_core::format::glb_container(json.as_bytes(), bin);
    std::fs::write(path, out).unwrap();
}

/// Wall time and peak RSS (bytes) of a child process, from `wait4`.
pub fn run_timed(cmd: &mut Command) -> (Duration, u64) {
    let t = Instant::now();
    let child = cmd.spawn().expect("furbake starts");
    let mut status = 0;
    // SAFETY: zeroed rusage is a valid out-parameter; the pid is our child's.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    let elapsed = t.elapsed();
    assert_eq!(pid, child.id() as i32, "wait4");
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "the command failed: {cmd:?}"
    );
    (elapsed, usage.ru_maxrss as u64 * 1024)
}

pub fn median<T: PartialOrd + Copy>(mut v: Vec<T>) -> T {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// `FURBAKE_BENCH_RUNS`: how many times each case runs, `default` unless set (cli.rs picks
/// per case).
#[allow(dead_code)]
pub fn runs(default: usize) -> usize {
    std::env::var("FURBAKE_BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// `FURBAKE_BENCH_DIR`, or `target/<name>` in the repository, created.
pub fn bench_dir(name: &str) -> PathBuf {
    let dir = std::env::var_os("FURBAKE_BENCH_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("target")
                .join(name)
        });
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shell count the lean and three.js benches bake at.
#[allow(dead_code)]
pub const SHELLS: u32 = 32;

/// The flag sets the lean and three.js benches compare, plain first (the baseline of every
/// ratio).
#[allow(dead_code)]
pub const FLAGS: [(&str, &[&str]); 4] = [
    ("plain", &[]),
    ("quantize", &["--quantize"]),
    ("compress", &["--compress"]),
    ("quantize+compress", &["--quantize", "--compress"]),
];
