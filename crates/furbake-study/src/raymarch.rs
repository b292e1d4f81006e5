//! The independent reference for the demo sphere: a CPU ray-march of the continuous fur volume
//! that the shells discretise, written apart from the shell renderer (no mesh, no shells, no
//! GPU). See docs/study.md, "Reference".
//!
//! - **Geometry**: the exact sphere (`centre`, `radius`), not its 64 x 32 tessellation. The fur
//!   fills the shell between `radius` and `radius + length`; a point at distance `r` from the
//!   centre is at layer `l = (r - radius) / length`, its strand direction and normal are radial
//!   (the demo's `_FUR_DIRECTION` is its normal), and its UV is the demo sphere's own mapping
//!   (`furbake_core::demo::sphere`: `u = 2 phi / 2 pi`, `v = theta / pi`).
//! - **Noise**: the bake's own texture, sampled bilinearly with wrapping, as the viewer's
//!   sampler does (`Repeat`, `Linear`, no mipmaps).
//! - **Opacity**: the continuous volume whose slabs the shells are. A slab of the layer range
//!   `dl` lets through `(1 - alpha)^(N_ref * dl)` (`technique::slab_alpha` is this for
//!   `dl = 1 / N`), whatever the angle a ray crosses it at: a shell is a sheet whose opacity does
//!   not depend on the view angle, and so is its limit. Along a ray the optical depth is
//!   therefore counted per layer crossed, `N_ref * -ln(1 - alpha) * |dl/ds| ds`, over the whole
//!   ray through the fur: down into it and, past the ray's closest approach, up out of it.
//! - **Colour**: the viewer's own shading functions (`furbake_viewer::reference::shade_fur` /
//!   `shade_skin`, built on `furbake_core::technique`), tone-mapped as the shader's output, and
//!   composited front to back in linear light; the pixel is then sRGB-encoded to 8 bits, like
//!   the viewer's `Rgba8UnormSrgb` target. One ray through each pixel's centre (the rasteriser's
//!   sample point).
//!
//! The integral is evaluated by marching each ray in steps of `length / steps_per_length` (the
//! midpoint rule in arc length, so grazing rays get more steps per layer), stopping once the
//! transmittance is below [`MIN_TRANSMITTANCE`].

use furbake_core::technique;
use furbake_core::NoiseKind;
use furbake_viewer::reference::{self, Sh9};
use furbake_viewer::{ViewMesh, ViewSettings};

use crate::metrics::{srgb8, srgb8_to_linear};
use glam::{Mat4, Vec3, Vec4};
use image::RgbaImage;
use rayon::prelude::*;

/// Transmittance below which a ray stops: what is left could change the pixel by under 0.03
/// of an 8-bit step.
pub const MIN_TRANSMITTANCE: f32 = 1e-4;

/// The demo sphere's fur as a continuous volume.
#[derive(Debug, Clone)]
pub struct SphereVolume {
    pub centre: Vec3,
    pub radius: f32,
    /// Fur length (`extras.furbake.length`).
    pub length: f32,
    /// `extras.furbake.reference_shells`: the stack whose look the volume is.
    pub reference_shells: f32,
    pub noise_kind: NoiseKind,
    /// The bake's noise texture (square RGBA8, FORMAT.md channel layout).
    pub noise_size: u32,
    pub noise: Vec<u8>,
}

impl SphereVolume {
    /// The volume of a baked sphere of `radius` about `centre` (the file's fur length, noise and
    /// `reference_shells`).
    pub fn of_bake(m: &ViewMesh, centre: Vec3, radius: f32) -> anyhow::Result<SphereVolume> {
        let noise_kind = m
            .extras
            .noise()
            .ok_or_else(|| anyhow::anyhow!("unknown noise kind `{}`", m.extras.noise_kind))?;
        Ok(SphereVolume {
            centre,
            radius,
            length: m.extras.length,
            reference_shells: m.extras.reference_shells as f32,
            noise_kind,
            noise_size: m.noise.size,
            noise: m.noise.rgba.clone(),
        })
    }

    /// The demo sphere's UV of a unit direction from the centre (`demo::sphere`'s mapping).
    pub fn uv(dir: Vec3) -> (f32, f32) {
        let theta = dir.y.clamp(-1.0, 1.0).acos();
        let mut phi = (-dir.z).atan2(dir.x);
        if phi < 0.0 {
            phi += std::f32::consts::TAU;
        }
        (phi / std::f32::consts::PI, theta / std::f32::consts::PI)
    }

    /// The noise texture at `uv`, bilinear with wrapping, channels in [0, 1].
    pub fn sample(&self, u: f32, v: f32) -> Vec4 {
        let s = self.noise_size as i64;
        let (x, y) = (u * s as f32 - 0.5, v * s as f32 - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |xi: i64, yi: i64| {
            let (xi, yi) = (xi.rem_euclid(s), yi.rem_euclid(s));
            let i = ((yi * s + xi) * 4) as usize;
            Vec4::new(
                self.noise[i] as f32,
                self.noise[i + 1] as f32,
                self.noise[i + 2] as f32,
                self.noise[i + 3] as f32,
            ) / 255.0
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = texel(x0, y0).lerp(texel(x0 + 1, y0), fx);
        let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }

    /// The technique's alpha and the strand tint at layer `l` for a texel, as fs_fur computes
    /// them before the slab opacity (the continuous volume has no slabs).
    pub fn alpha(&self, texel: Vec4, l: f32, density: f32) -> (f32, f32) {
        match self.noise_kind {
            NoiseKind::Classic => (technique::alpha_fit(texel.x, l, density), 1.0),
            NoiseKind::Strands => {
                let h = texel.x;
                let dist = if h > 0.0 {
                    (1.0 - texel.w / h.max(1e-4)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                (reference::strand_alpha(h, dist, l, density), 0.8 + 0.4 * h)
            }
        }
    }
}

/// A ray-march's settings.
#[derive(Debug, Clone, Copy)]
pub struct March {
    /// Steps per fur length along the ray.
    pub steps_per_length: u32,
    /// Integrate the whole ray through the fur (true: the volume), or stop at its closest
    /// approach to the centre (false: a diagnostic, roughly what unsorted, depth-written shells
    /// show of the fur behind the silhouette).
    pub far_side: bool,
    /// Rays per pixel along each axis, on the centres of a `k x k` grid of sub-pixels (the
    /// sample points of a render `k` times larger), averaged in linear light: the ray-march of a
    /// shell render supersampled by `k` and box-filtered ([`crate::metrics::downsample`]).
    pub samples_per_axis: u32,
}

impl Default for March {
    fn default() -> Self {
        March {
            steps_per_length: 1024,
            far_side: true,
            samples_per_axis: 1,
        }
    }
}

/// The lighting and camera of one frame, as the viewer sets them (encode.rs `frame_uniform`).
struct Frame {
    eye: Vec3,
    inv_view_proj: Mat4,
    light_dir: Vec3,
    light_colour: Vec3,
    exposure: f32,
    sh: Sh9,
    clear: Vec3,
}

/// The entry and exit distances of the ray `o + t d` (unit `d`) through the sphere, if it hits.
fn sphere_hit(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<(f32, f32)> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    if disc < 0.0 {
        return None;
    }
    let q = disc.sqrt();
    Some((-b - q, -b + q))
}

/// Renders the volume as the viewer would show it with `settings` (camera, light, sky, fur
/// parameters, clear colour) in a `width` x `height` image.
pub fn render(
    vol: &SphereVolume,
    settings: &ViewSettings,
    width: u32,
    height: u32,
    march: March,
) -> RgbaImage {
    let cam = &settings.camera;
    let frame = Frame {
        eye: cam.eye(),
        inv_view_proj: cam.view_proj(width as f32 / height as f32).inverse(),
        light_dir: settings.light.direction(),
        light_colour: settings.light.colour,
        exposure: settings.exposure,
        sh: settings.sky.project_sh9(),
        clear: Vec3::new(
            settings.clear_colour[0] as f32,
            settings.clear_colour[1] as f32,
            settings.clear_colour[2] as f32,
        ),
    };
    let p = &settings.params;
    let k = march.samples_per_axis.max(1);
    let pixels: Vec<[u8; 4]> = (0..width * height)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % width, i / width);
            let mut sum = Vec3::ZERO;
            for sy in 0..k {
                for sx in 0..k {
                    let fx = x as f32 + (sx as f32 + 0.5) / k as f32;
                    let fy = y as f32 + (sy as f32 + 0.5) / k as f32;
                    let ndc = glam::Vec2::new(
                        fx / width as f32 * 2.0 - 1.0,
                        1.0 - fy / height as f32 * 2.0,
                    );
                    let far = frame.inv_view_proj.project_point3(ndc.extend(1.0));
                    let d = (far - frame.eye).normalize();
                    // The 8-bit target holds each sample before the filter averages them.
                    let c = trace(vol, p, &frame, frame.eye, d, march);
                    sum += Vec3::new(
                        srgb8_to_linear(srgb8(c.x)),
                        srgb8_to_linear(srgb8(c.y)),
                        srgb8_to_linear(srgb8(c.z)),
                    );
                }
            }
            let c = sum / (k * k) as f32;
            [srgb8(c.x), srgb8(c.y), srgb8(c.z), 255]
        })
        .collect();
    RgbaImage::from_fn(width, height, |x, y| {
        image::Rgba(pixels[(y * width + x) as usize])
    })
}

fn tonemapped(c: Vec3, exposure: f32) -> Vec3 {
    reference::tonemap_aces(c * exposure)
}

/// The linear colour seen along the ray `o + t d`.
fn trace(
    vol: &SphereVolume,
    p: &furbake_viewer::params::FurParams,
    f: &Frame,
    o: Vec3,
    d: Vec3,
    march: March,
) -> Vec3 {
    let outer = vol.radius + vol.length;
    let Some((t_in, t_out)) = sphere_hit(o, d, vol.centre, outer) else {
        return f.clear;
    };
    let skin = sphere_hit(o, d, vol.centre, vol.radius)
        .map(|(t, _)| t)
        .filter(|&t| t > 0.0);
    let t0 = t_in.max(0.0);
    let mut t1 = skin.unwrap_or(t_out);
    if !march.far_side {
        // Stop at the ray's closest approach to the centre.
        t1 = t1.min(-(o - vol.centre).dot(d));
    }
    let mut colour = Vec3::ZERO;
    let mut through = 1.0f32;
    if t1 > t0 {
        let ds = vol.length / march.steps_per_length as f32;
        let steps = ((t1 - t0) / ds).ceil().max(1.0) as u32;
        let ds = (t1 - t0) / steps as f32;
        let layer_at = |t: f32| ((o + d * t - vol.centre).length() - vol.radius) / vol.length;
        let mut l_prev = layer_at(t0);
        for k in 0..steps {
            let t = t0 + (k as f32 + 1.0) * ds;
            let l_next = layer_at(t);
            let dl = (l_next - l_prev).abs();
            l_prev = l_next;
            let pm = o + d * (t - 0.5 * ds);
            let radial = pm - vol.centre;
            let r = radial.length();
            let l = ((r - vol.radius) / vol.length).clamp(0.0, 1.0);
            let n = radial / r;
            let (u, v) = SphereVolume::uv(n);
            let (alpha, tint) = vol.alpha(vol.sample(u, v), l, p.density);
            if alpha <= 0.0 || dl <= 0.0 {
                continue;
            }
            let a = 1.0 - (1.0 - alpha.clamp(0.0, 1.0)).powf(vol.reference_shells * dl);
            if a <= 0.0 {
                continue;
            }
            let view = (f.eye - pm).normalize();
            let sh = f.sh.eval(n);
            // Still frame: the strand tangent is the direction (strand_tangent, no offset).
            let c = reference::shade_fur(p, n, view, f.light_dir, n, l, f.light_colour, sh, tint);
            colour += through * a * tonemapped(c, f.exposure);
            through *= 1.0 - a;
            if through < MIN_TRANSMITTANCE {
                return colour;
            }
        }
    }
    let behind = match skin {
        Some(t) => {
            let ps = o + d * t;
            let n = (ps - vol.centre).normalize();
            let view = (f.eye - ps).normalize();
            let c = reference::shade_skin(p, n, view, f.light_dir, f.light_colour, f.sh.eval(n));
            tonemapped(c, f.exposure)
        }
        None => f.clear,
    };
    colour + through * behind
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_is_the_demo_spheres_mapping() {
        // demo::sphere: n = (sin t cos p, cos t, -sin t sin p), uv = (2 p / 2pi, t / pi).
        for (t, p) in [(0.3f32, 0.2f32), (1.5, 3.0), (2.9, 6.0)] {
            let n = Vec3::new(t.sin() * p.cos(), t.cos(), -t.sin() * p.sin());
            let (u, v) = SphereVolume::uv(n);
            assert!((u - p / std::f32::consts::PI).abs() < 1e-4, "{u}");
            assert!((v - t / std::f32::consts::PI).abs() < 1e-4, "{v}");
        }
    }

    #[test]
    fn the_study_sphere_is_the_exact_sphere_it_names() {
        let sc = crate::scene::sphere_scene();
        let (c, r) = sc.exact_sphere.unwrap();
        let normals = sc.mesh.normals.as_ref().unwrap();
        let uvs = sc.mesh.uvs.as_ref().unwrap();
        for ((p, n), uv) in sc.mesh.positions.iter().zip(normals).zip(uvs) {
            assert!(((*p - c).length() - r).abs() < 1e-5, "{p}");
            assert!((*n - (*p - c) / r).length() < 1e-5, "{n}");
            // The mapping the ray-march uses, except on the seam column (u = 0 or 2) and the
            // poles, where the mesh duplicates vertices.
            let (u, v) = SphereVolume::uv(*n);
            if uv.x > 1e-4 && uv.x < 2.0 - 1e-4 && uv.y > 1e-4 && uv.y < 1.0 - 1e-4 {
                assert!(
                    (u - uv.x).abs() < 1e-4 && (v - uv.y).abs() < 1e-4,
                    "{uv} vs {u} {v}"
                );
            }
        }
    }

    #[test]
    fn bilinear_sampling_hits_texel_centres_and_wraps() {
        let mut noise = vec![0u8; 2 * 2 * 4];
        noise[0] = 255; // texel (0, 0) red = 1
        let vol = SphereVolume {
            centre: Vec3::ZERO,
            radius: 1.0,
            length: 0.1,
            reference_shells: 32.0,
            noise_kind: NoiseKind::Classic,
            noise_size: 2,
            noise,
        };
        assert!((vol.sample(0.25, 0.25).x - 1.0).abs() < 1e-6);
        assert!(vol.sample(0.75, 0.75).x.abs() < 1e-6);
        // Halfway between texel 0 and its wrapped neighbour on the left.
        assert!((vol.sample(0.0, 0.25).x - 0.5).abs() < 1e-6);
    }
}
