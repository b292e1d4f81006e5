//! The shader's functions equal the CPU reference to 1e-5.
//!
//! A compute shader made of fur_functions.wgsl (the very text the render shader starts with)
//! plus a small entry point evaluates every function on random inputs; the results are read
//! back and compared with `furbake_core::technique` (the technique's formulas) and
//! `furbake_viewer::reference` (the viewer's lighting additions). Tolerance: |gpu - cpu| <=
//! 1e-5 * max(1, |cpu|), i.e. 1e-5 absolute for values up to 1 and relative above (the GGX and
//! strand specular lobes exceed 1 near their peaks). One documented exception: the strand
//! specular lobe is sin^p with p up to ~200 at low roughness, and pow amplifies a 1-ulp
//! difference in its argument p-fold, so that one value is held to max(1e-5, 2e-7 * p)
//! relative (1e-5 for roughness >= ~0.42, i.e. p <= 50).

mod common;

use furbake_core::{technique, NoiseKind};
use furbake_viewer::params::FurParams;
use furbake_viewer::reference::{self, SkyGradient};
use glam::{Vec3, Vec4};
use wgpu::util::DeviceExt;

const SLOTS: usize = 16;
const OUTS: usize = 19;

const ENTRY: &str = r#"
struct Case { v: array<vec4<f32>, 16> }
struct Sh { c: array<vec4<f32>, 9> }
@group(0) @binding(0) var<storage, read> cases: array<Case>;
@group(0) @binding(1) var<storage, read_write> outs: array<vec4<f32>>;
@group(0) @binding(2) var<uniform> shb: Sh;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= arrayLength(&cases)) { return; }
    let c = cases[i].v;
    let n_noise = c[0].x; let l = c[0].y; let d = c[0].z; let h = c[0].w;
    let dist = c[1].x; let g = c[1].y; let scale = c[1].z; let shift = c[1].w;
    let nrm = c[2].xyz; let rough = c[2].w;
    let ldir = c[3].xyz; let distortion = c[3].w;
    let v = c[4].xyz; let intensity = c[4].w;
    let t = c[5].xyz; let fur_length = c[5].w;
    let offset = c[6].xyz; let range = c[6].w;
    let vel = c[7].xyz; let tint = c[7].w;
    let colour = c[8].xyz; let spec_strength = c[8].w;
    let shadow = c[9].xyz; let growth = c[9].w;
    let dir = c[10].xyz;
    let pos = c[11].xyz;
    let flip = c[12].xyz;
    let down = c[13].xyz;
    let light_colour = c[14].xyz;
    let time = c[15].x; let strength = c[15].y; let gust_hz = c[15].z; let eddy = c[15].w;
    let p = FurParams(flip, d, shadow, g, colour, scale, down, strength, distortion, intensity,
                      range, spec_strength, shift, rough, gust_hz, eddy, growth, 0.0, 0.0, 0.0);
    let o = i * 19u;
    outs[o + 0u] = vec4<f32>(alpha_fit(n_noise, l, d), strand_alpha(h, dist, l, d), occlusion(l),
                             back_sss(nrm, ldir, v, distortion, intensity));
    // A shell count in 1..=128 from an input both sides see (the reference count is 32).
    let shells = 1.0 + floor(dist * 127.0);
    outs[o + 1u] = vec4<f32>(gravity(l, down, g), slab_alpha(n_noise, 32.0, shells));
    outs[o + 2u] = vec4<f32>(movement(l, offset), slab_centre(l, shells));
    outs[o + 3u] = vec4<f32>(movement_offset(vel, scale, flip), slab_floor(l, shells));
    // Shell `layer` of `shells` (1..=128, so every sub-slab count from 32 down to 1 occurs).
    // Its layer is compared weighted by its opacity, as it reaches the picture (alone it is
    // ill-conditioned where the opacity is near 0).
    let classic = shell_slab(NOISE_CLASSIC, n_noise, dist, l, d, 32.0, shells);
    let strands = shell_slab(NOISE_STRANDS, h, dist, l, d, 32.0, shells);
    outs[o + 4u] = vec4<f32>(displace(pos, dir, fur_length, l, offset, false), classic.alpha);
    outs[o + 5u] = vec4<f32>(displace(pos, dir, fur_length, l, offset, true),
                              classic.alpha * classic.layer);
    outs[o + 6u] = vec4<f32>(strand_tangent(dir, fur_length, l, offset), strands.alpha);
    outs[o + 7u] = vec4<f32>(root_shadow(colour, shadow, l, range),
                              strands.alpha * strands.layer);
    outs[o + 8u] = vec4<f32>(occluded_ambient(colour, shadow, l, range), classic.peak);
    outs[o + 9u] = vec4<f32>(ibl_diffuse(colour, light_colour - vec3<f32>(0.5)), strands.peak);
    outs[o + 10u] = vec4<f32>(sh_eval(shb.c, nrm), 0.0);
    outs[o + 11u] = vec4<f32>(hair_specular(t, nrm, v, ldir, shift, rough),
                              ggx_specular(nrm, v, ldir, rough, 0.04), spec_exponent(rough), 0.0);
    outs[o + 12u] = vec4<f32>(tonemap_aces(colour * 4.0 * light_colour), 0.0);
    let sh = sh_eval(shb.c, nrm);
    outs[o + 13u] = vec4<f32>(shade_fur(p, nrm, v, ldir, t, l, light_colour, sh, tint), 0.0);
    outs[o + 14u] = vec4<f32>(shade_skin(p, nrm, v, ldir, light_colour, sh), 0.0);
    outs[o + 15u] = vec4<f32>(bound_offset(offset, dir, fur_length * l), 0.0);
    let phase = 2.0 * PI * gust_hz * time;
    outs[o + 16u] = vec4<f32>(wind(l, pos, time, down, strength, gust_hz, eddy),
                              wind_turbulence(pos, phase, eddy));
    outs[o + 17u] = vec4<f32>(grow(pos, dir, fur_length, l, growth), wind_gust(phase));
    // A fragment's derivatives: two independent directions in the surface, so the UV's
    // gradient is well conditioned; and a column whose sub-slabs all differ.
    let dp_dx = normalize(cross(nrm, t)) * 0.01;
    let dp_dy = cross(nrm, dp_dx) + 0.3 * dp_dx;
    let drift = slab_drift(v, nrm, dir * fur_length, dp_dx, dp_dy, vel.xy * 0.02, pos.xy * 0.02);
    var column: array<vec2<f32>, MAX_SLAB_SAMPLES>;
    for (var j = 0u; j < MAX_SLAB_SAMPLES; j++) {
        column[j] = vec2<f32>(fract(h + 0.37 * f32(j)), fract(dist + 0.61 * f32(j)));
    }
    let oblique = shell_slab_column(NOISE_STRANDS, column, l, d, 32.0, shells);
    outs[o + 18u] = vec4<f32>(drift, oblique.alpha, oblique.alpha * oblique.layer);
}
"#;

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 40) as f32) / (1u64 << 24) as f32
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.f()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if v.length() > 0.2 && v.length() < 1.0 {
                return v.normalize();
            }
        }
    }
    fn v3(&mut self, a: f32, b: f32) -> Vec3 {
        Vec3::new(self.range(a, b), self.range(a, b), self.range(a, b))
    }
}

fn make_cases(count: usize) -> Vec<[Vec4; SLOTS]> {
    let mut r = Rng(0x9E3779B97F4A7C15);
    // The wind and growth inputs come from their own stream, so the other cases stay those
    // whose worst errors the module comment describes.
    let mut w = Rng(0xD1B54A32D192ED03);
    (0..count)
        .map(|i| {
            // Include the exact ends of the layer range: skin and tips.
            let l = match i % 10 {
                0 => 0.0,
                1 => 1.0,
                _ => r.f(),
            };
            let nrm = r.unit();
            // Keep l + v away from zero (the half vector is undefined there, on both sides).
            let (ldir, v) = loop {
                let (a, b) = (r.unit(), r.unit());
                if (a + b).length() > 0.2 && nrm.dot(b) > 0.05 {
                    break (a, b);
                }
            };
            let dir = r.unit();
            let flip = Vec3::new(
                if r.f() < 0.5 { -1.0 } else { 1.0 },
                if r.f() < 0.5 { -1.0 } else { 1.0 },
                if r.f() < 0.5 { -1.0 } else { 1.0 },
            );
            let mut c = [Vec4::ZERO; SLOTS];
            c[0] = Vec4::new(r.f(), l, r.range(0.2, 3.0), r.f());
            c[1] = Vec4::new(
                r.f(),
                r.range(0.0, 0.5),
                r.range(0.0, 0.5),
                r.range(-0.3, 0.3),
            );
            c[2] = nrm.extend(r.range(0.3, 1.0));
            c[3] = ldir.extend(r.range(0.0, 1.0));
            c[4] = v.extend(r.range(0.0, 1.0));
            c[5] = r.unit().extend(r.range(0.01, 0.5));
            c[6] = r.v3(-0.6, 0.6).extend(r.range(0.0, 1.5));
            c[7] = r.v3(-3.0, 3.0).extend(r.range(0.8, 1.2));
            c[8] = r.v3(0.0, 1.0).extend(r.range(0.0, 0.6));
            // Growth past both ends of [0, 1] (clamped below at 0).
            c[9] = r.v3(0.0, 1.0).extend(w.range(-0.2, 1.2));
            c[10] = dir.extend(0.0);
            c[11] = r.v3(-2.0, 2.0).extend(0.0);
            c[12] = flip.extend(0.0);
            c[13] = if i % 2 == 0 { Vec3::NEG_Y } else { r.unit() }.extend(0.0);
            c[14] = r.v3(0.0, 3.0).extend(0.0);
            // Time, wind strength, gust frequency, eddy size (0 in a third: no turbulence).
            let eddy = if i % 3 == 0 { 0.0 } else { w.range(0.05, 2.0) };
            c[15] = Vec4::new(
                w.range(0.0, 4.0),
                w.range(0.0, 0.5),
                w.range(0.0, 2.0),
                eddy,
            );
            c
        })
        .collect()
}

/// The CPU side of every output row of ENTRY.
fn expected(c: &[Vec4; SLOTS], sh: &reference::Sh9) -> [Vec4; OUTS] {
    let (n_noise, l, d, h) = (c[0].x, c[0].y, c[0].z, c[0].w);
    let (dist, g, scale, shift) = (c[1].x, c[1].y, c[1].z, c[1].w);
    let (nrm, rough) = (c[2].truncate(), c[2].w);
    let (ldir, distortion) = (c[3].truncate(), c[3].w);
    let (v, intensity) = (c[4].truncate(), c[4].w);
    let (t, fur_length) = (c[5].truncate(), c[5].w);
    let (offset, range) = (c[6].truncate(), c[6].w);
    let (vel, tint) = (c[7].truncate(), c[7].w);
    let (colour, spec_strength) = (c[8].truncate(), c[8].w);
    let (shadow, growth) = (c[9].truncate(), c[9].w);
    let dir = c[10].truncate();
    let pos = c[11].truncate();
    let flip = c[12].truncate();
    let down = c[13].truncate();
    let light_colour = c[14].truncate();
    let (time, strength, gust_hz, eddy) = (c[15].x, c[15].y, c[15].z, c[15].w);
    let p = FurParams(furbake_core::ShaderDefaults {
        density: d,
        gravity_force: g,
        movement_scale: scale,
        movement_flip: flip.into(),
        sss_distortion: distortion,
        sss_intensity: intensity,
        shadow_colour: shadow.into(),
        shadow_range: range,
        base_colour: colour.into(),
        specular_strength: spec_strength,
        specular_shift: shift,
        roughness: rough,
        wind_direction: down.into(),
        wind_strength: strength,
        wind_gust_hz: gust_hz,
        wind_turbulence_scale: eddy,
        growth,
    });
    let ambient = sh.eval(nrm);
    let shells = 1.0 + (dist * 127.0).floor();
    let e = |v: Vec3| v.extend(0.0);
    let phase = 2.0 * std::f32::consts::PI * gust_hz * time;
    let classic = technique::shell_slab(NoiseKind::Classic, n_noise, dist, l, d, 32.0, shells);
    let strands = technique::shell_slab(NoiseKind::Strands, h, dist, l, d, 32.0, shells);
    [
        Vec4::new(
            technique::alpha_fit(n_noise, l, d),
            reference::strand_alpha(h, dist, l, d),
            technique::occlusion(l),
            technique::back_sss(nrm, ldir, v, distortion, intensity),
        ),
        technique::gravity(l, down, g).extend(technique::slab_alpha(n_noise, 32.0, shells)),
        technique::movement(l, offset).extend(technique::slab_centre(l, shells)),
        reference::movement_offset(vel, scale, flip).extend(technique::slab_floor(l, shells)),
        reference::displace(pos, dir, fur_length, l, offset, false).extend(classic.alpha),
        reference::displace(pos, dir, fur_length, l, offset, true)
            .extend(classic.alpha * classic.layer),
        reference::strand_tangent(dir, fur_length, l, offset).extend(strands.alpha),
        technique::root_shadow(colour, shadow, l, range).extend(strands.alpha * strands.layer),
        technique::occluded_ambient(colour, shadow, l, range).extend(classic.peak),
        technique::ibl_diffuse(colour, light_colour - Vec3::splat(0.5)).extend(strands.peak),
        e(ambient),
        Vec4::new(
            reference::hair_specular(t, nrm, v, ldir, shift, rough),
            reference::ggx_specular(nrm, v, ldir, rough, 0.04),
            reference::spec_exponent(rough),
            0.0,
        ),
        e(reference::tonemap_aces(colour * 4.0 * light_colour)),
        e(reference::shade_fur(
            &p,
            nrm,
            v,
            ldir,
            t,
            l,
            light_colour,
            ambient,
            tint,
        )),
        e(reference::shade_skin(
            &p,
            nrm,
            v,
            ldir,
            light_colour,
            ambient,
        )),
        e(reference::bound_offset(offset, dir, fur_length * l)),
        technique::wind(l, pos, time, down, strength, gust_hz, eddy)
            .extend(technique::wind_turbulence(pos, phase, eddy)),
        technique::grow(pos, dir, fur_length, l, growth).extend(technique::wind_gust(phase)),
        {
            let dp_dx = nrm.cross(t).normalize() * 0.01;
            let dp_dy = nrm.cross(dp_dx) + 0.3 * dp_dx;
            let (duv_dx, duv_dy) = (vel.truncate() * 0.02, pos.truncate() * 0.02);
            let drift =
                technique::slab_drift(v, nrm, dir * fur_length, dp_dx, dp_dy, duv_dx, duv_dy);
            let fract = |x: f32| x - x.floor();
            let column = |j: u32| (fract(h + 0.37 * j as f32), fract(dist + 0.61 * j as f32));
            let oblique =
                technique::shell_slab_column(NoiseKind::Strands, column, l, d, 32.0, shells);
            Vec4::new(
                drift.x,
                drift.y,
                oblique.alpha,
                oblique.alpha * oblique.layer,
            )
        },
    ]
}

const NAMES: [&str; OUTS] = [
    "alpha_fit | strand_alpha | occlusion | back_sss",
    "gravity | slab_alpha",
    "movement | slab_centre",
    "movement_offset | slab_floor",
    "displace (stretch) | shell_slab classic alpha",
    "displace (length preserving) | shell_slab classic alpha * layer",
    "strand_tangent | shell_slab strands alpha",
    "root_shadow | shell_slab strands alpha * layer",
    "occluded_ambient | shell_slab classic peak",
    "ibl_diffuse | shell_slab strands peak",
    "sh_eval",
    "hair_specular | ggx_specular | spec_exponent",
    "tonemap_aces",
    "shade_fur",
    "shade_skin",
    "bound_offset",
    "wind | wind_turbulence",
    "grow | wind_gust",
    "slab_drift | shell_slab_column strands alpha, alpha * layer",
];

#[test]
fn shader_functions_equal_the_cpu_reference() {
    let Some(gpu) = common::gpu_or_skip("shader_functions_equal_the_cpu_reference") else {
        return;
    };
    let cases = make_cases(4096);
    let sh = SkyGradient::default().project_sh9();
    let source = format!("{}\n{}", furbake_viewer::shader::functions_source(), ENTRY);
    let dev = &gpu.device;
    let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("fur_functions test"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let input = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&cases),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let out_size = (cases.len() * OUTS * 16) as u64;
    let output = dev.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: out_size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let read = dev.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: out_size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let shbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&sh.to_gpu()),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let bg = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: output.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: shbuf.as_entire_binding(),
            },
        ],
    });
    let mut enc = dev.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bg, &[]);
        pass.dispatch_workgroups((cases.len() as u32).div_ceil(64), 1, 1);
    }
    enc.copy_buffer_to_buffer(&output, 0, &read, 0, out_size);
    gpu.queue.submit([enc.finish()]);
    read.slice(..).map_async(wgpu::MapMode::Read, |_| {});
    dev.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    gpu.check_errors().unwrap();
    let data = read.slice(..).get_mapped_range().unwrap();
    let got: &[Vec4] = bytemuck::cast_slice(&data);

    let mut worst = [(0.0f32, 0usize); OUTS];
    for (i, c) in cases.iter().enumerate() {
        let want = expected(c, &sh);
        for k in 0..OUTS {
            let g = got[i * OUTS + k];
            for j in 0..4 {
                let mut err = (g[j] - want[k][j]).abs() / want[k][j].abs().max(1.0);
                if k == 11 && j == 0 {
                    // Rescale to the conditioning-limited bound (see the module comment).
                    err *= 1e-5 / (2e-7 * want[k][2]).max(1e-5);
                }
                assert!(
                    err.is_finite(),
                    "{}: case {i} component {j}: gpu {} cpu {}",
                    NAMES[k],
                    g[j],
                    want[k][j]
                );
                if err > worst[k].0 {
                    worst[k] = (err, i);
                }
            }
        }
    }
    for k in 0..OUTS {
        println!(
            "{:<48} worst error {:.2e} (case {})",
            NAMES[k], worst[k].0, worst[k].1
        );
    }
    for k in 0..OUTS {
        let (err, i) = worst[k];
        assert!(
            err <= 1e-5,
            "{}: error {err:.2e} at case {i}: gpu {:?} cpu {:?}",
            NAMES[k],
            got[i * OUTS + k],
            expected(&cases[i], &sh)[k]
        );
    }
}
