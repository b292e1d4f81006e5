//! `FurParams` as the GPU reads it: the one Rust mirror of the WGSL struct in
//! `fur_functions.wgsl`, for every renderer that binds it (the viewer uploads its bytes; the Bevy
//! plugin, whose uniforms are `encase` types, uploads [`FurParamsGpu::rows`]). The viewer's
//! `render/uniforms.rs` tests every field's offset against naga's layout of the WGSL.

use crate::params::ShaderDefaults;

/// Mirror of the WGSL `FurParams` struct: the file's `shader_defaults`, ordered so every vec3 is
/// followed by an f32 (no hidden padding), padded to whole 16-byte rows.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FurParamsGpu {
    pub movement_flip: [f32; 3],
    pub density: f32,
    pub shadow_colour: [f32; 3],
    pub gravity_force: f32,
    pub base_colour: [f32; 3],
    pub movement_scale: f32,
    pub wind_direction: [f32; 3],
    pub wind_strength: f32,
    pub sss_distortion: f32,
    pub sss_intensity: f32,
    pub shadow_range: f32,
    pub specular_strength: f32,
    pub specular_shift: f32,
    pub roughness: f32,
    pub wind_gust_hz: f32,
    pub wind_turbulence_scale: f32,
    pub growth: f32,
    pub _pad0: f32,
    pub _pad1: f32,
    pub _pad2: f32,
}

/// How many 16-byte rows [`FurParamsGpu`] fills.
pub const FUR_PARAMS_ROWS: usize = std::mem::size_of::<FurParamsGpu>() / 16;

impl FurParamsGpu {
    /// The same bytes as `vec4` rows: a WGSL struct of 16-byte rows with no hidden padding has
    /// the layout of `array<vec4<f32>, FUR_PARAMS_ROWS>`, which any uniform writer can lay out.
    pub fn rows(&self) -> [[f32; 4]; FUR_PARAMS_ROWS] {
        bytemuck::cast(*self)
    }
}

impl From<&ShaderDefaults> for FurParamsGpu {
    fn from(p: &ShaderDefaults) -> Self {
        FurParamsGpu {
            movement_flip: p.movement_flip,
            density: p.density,
            shadow_colour: p.shadow_colour,
            gravity_force: p.gravity_force,
            base_colour: p.base_colour,
            movement_scale: p.movement_scale,
            wind_direction: p.wind_direction,
            wind_strength: p.wind_strength,
            sss_distortion: p.sss_distortion,
            sss_intensity: p.sss_intensity,
            shadow_range: p.shadow_range,
            specular_strength: p.specular_strength,
            specular_shift: p.specular_shift,
            roughness: p.roughness,
            wind_gust_hz: p.wind_gust_hz,
            wind_turbulence_scale: p.wind_turbulence_scale,
            growth: p.growth,
            _pad0: 0.0,
            _pad1: 0.0,
            _pad2: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::PARAMS;

    #[test]
    fn fills_whole_rows() {
        assert_eq!(std::mem::size_of::<FurParamsGpu>() % 16, 0);
        assert_eq!(FUR_PARAMS_ROWS, 7);
    }

    #[test]
    fn every_parameter_reaches_its_gpu_field() {
        // Distinct values per parameter, so a swapped pair of fields shows.
        let mut p = ShaderDefaults::default();
        for (i, row) in PARAMS.iter().enumerate() {
            let x = i as f32 + 1.0;
            let text = if row.ty.is_vec3() {
                format!("{x},{},{}", x + 0.25, x + 0.5)
            } else {
                format!("{x}")
            };
            p.set_str(row.name, &text).unwrap();
        }
        let g = FurParamsGpu::from(&p);
        let gpu_floats: &[f32] = bytemuck::cast_slice(std::slice::from_ref(&g));
        // Every parameter's value sits in the GPU struct once, padding aside.
        for row in PARAMS.iter() {
            let want: Vec<f32> = match p.get(row.name).unwrap() {
                crate::params::ParamValue::Scalar(x) => vec![x],
                crate::params::ParamValue::Vec3(v) => v.to_vec(),
            };
            let found = gpu_floats
                .windows(want.len())
                .filter(|w| *w == &want[..])
                .count();
            assert_eq!(found, 1, "{} ({want:?}) in {g:?}", row.name);
        }
        assert_eq!(
            g.rows()[0],
            [
                g.movement_flip[0],
                g.movement_flip[1],
                g.movement_flip[2],
                g.density
            ]
        );
    }
}
