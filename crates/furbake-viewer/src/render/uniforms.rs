//! The GPU-side structs the shader binds, together: the per-frame `Frame` (binding 0), the
//! technique's `FurParams` (binding 1), the skin's `Joint` array (binding 4), the placements'
//! `Instance` array (binding 6) and each part's
//! `Material` (group 1). Each is a byte-for-byte mirror of its WGSL struct; the tests compare
//! every field's offset with the offsets naga gives the WGSL (not only the total size).

/// Mirror of the WGSL `Frame` struct (fur.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    pub view_proj: [[f32; 4]; 4],
    pub model: [[f32; 4]; 4],
    pub camera_pos: [f32; 3],
    pub time: f32,
    pub light_dir: [f32; 3],
    pub fur_length: f32,
    pub light_colour: [f32; 3],
    pub exposure: f32,
    pub velocity: [f32; 3],
    pub alpha_cutoff: f32,
    pub down: [f32; 3],
    pub noise_kind: u32,
    pub sh: [[f32; 4]; 9],
    pub alpha_mode: u32,
    pub length_preserving: u32,
    pub fin_mode: u32,
    pub fin_power: f32,
    pub shells: f32,
    pub reference_shells: f32,
    pub _pad0: f32,
    pub _pad1: f32,
}

/// The WGSL `FurParams` mirror is the technique's, one for every renderer.
pub use furbake_technique::gpu::FurParamsGpu;

/// Mirror of the WGSL `Material` struct (fur.wgsl, group 1): one part's material.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialGpu {
    /// `baseColorFactor`, linear RGBA.
    pub base_colour_factor: [f32; 4],
    /// 1: a fur part's colour is this material's base colour (factor × texture); 0: the
    /// shader's `base_colour` (`--fur-colour`, version-1 files).
    pub fur_uses_material: u32,
    /// MASK: a skin fragment whose base colour alpha is below this is discarded (0: none).
    pub alpha_cutoff: f32,
    pub _pad0: f32,
    pub _pad1: f32,
}

/// Mirror of the WGSL `Joint` struct (fur.wgsl): the skinning matrix and the spring-filtered
/// rate of change of that matrix (columns' xyz; the bottom row of a rate is zero because the
/// bottom row of an affine matrix is constant).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct JointGpu {
    pub skin: [[f32; 4]; 4],
    pub lag: [[f32; 4]; 4],
}

impl JointGpu {
    pub const IDENTITY: JointGpu = JointGpu {
        skin: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ],
        lag: [[0.0; 4]; 4],
    };
}

impl From<&crate::skeleton::JointPose> for JointGpu {
    fn from(p: &crate::skeleton::JointPose) -> Self {
        JointGpu {
            skin: p.skin.to_cols_array_2d(),
            lag: p.lag.to_cols_array_2d(),
        }
    }
}

/// Mirror of the WGSL `Instance` struct (fur.wgsl, binding 6): where one placement of a mesh
/// shows the merged view's data (`model`) and the inverse transpose of its linear part
/// (`normal`, in a mat4 for the layout; its fourth row and column unused), which carries
/// normals there and, transposed, the world's gravity and motion back into the data's space.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct InstanceGpu {
    pub model: [[f32; 4]; 4],
    pub normal: [[f32; 4]; 4],
}

impl InstanceGpu {
    pub fn new(model: glam::Mat4) -> InstanceGpu {
        let normal = glam::Mat3::from_mat4(model).inverse().transpose();
        InstanceGpu {
            model: model.to_cols_array_2d(),
            normal: glam::Mat4::from_mat3(normal).to_cols_array_2d(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::wgsl_reflect;
    use std::mem::{offset_of, size_of};

    /// `(field name, Rust byte offset)` of each named field.
    macro_rules! offsets {
        ($t:ty: $($f:ident),+ $(,)?) => {
            vec![$((stringify!($f), offset_of!($t, $f) as u32)),+]
        };
    }

    /// Every WGSL member of `wgsl` has a Rust field of the same name at the same offset, in
    /// the same order, and the sizes agree.
    fn check(wgsl: &str, rust: Vec<(&str, u32)>, rust_size: usize) {
        let module = wgsl_reflect::render_module();
        let (members, span) = wgsl_reflect::struct_layout(&module, wgsl);
        let names: Vec<&str> = members.iter().map(|(n, _)| n.as_str()).collect();
        let rust_names: Vec<&str> = rust.iter().map(|(n, _)| *n).collect();
        assert_eq!(
            names, rust_names,
            "{wgsl}: the same fields in the same order"
        );
        for ((name, wgsl_offset), (_, rust_offset)) in members.iter().zip(&rust) {
            assert_eq!(
                wgsl_offset, rust_offset,
                "{wgsl}.{name}: WGSL offset vs Rust offset"
            );
        }
        assert_eq!(span as usize, rust_size, "{wgsl}: size");
    }

    #[test]
    fn frame_fields_sit_where_the_wgsl_reads_them() {
        check(
            "Frame",
            offsets!(FrameUniform: view_proj, model, camera_pos, time, light_dir, fur_length,
                light_colour, exposure, velocity, alpha_cutoff, down, noise_kind, sh,
                alpha_mode, length_preserving, fin_mode, fin_power, shells,
                reference_shells, _pad0, _pad1),
            size_of::<FrameUniform>(),
        );
    }

    #[test]
    fn fur_params_fields_sit_where_the_wgsl_reads_them() {
        check(
            "FurParams",
            offsets!(FurParamsGpu: movement_flip, density, shadow_colour, gravity_force,
                base_colour, movement_scale, wind_direction, wind_strength, sss_distortion,
                sss_intensity, shadow_range, specular_strength, specular_shift, roughness,
                wind_gust_hz, wind_turbulence_scale, growth, _pad0, _pad1, _pad2),
            size_of::<FurParamsGpu>(),
        );
    }

    #[test]
    fn material_fields_sit_where_the_wgsl_reads_them() {
        check(
            "Material",
            offsets!(MaterialGpu: base_colour_factor, fur_uses_material, alpha_cutoff, _pad0,
                _pad1),
            size_of::<MaterialGpu>(),
        );
    }

    #[test]
    fn joint_fields_sit_where_the_wgsl_reads_them() {
        check(
            "Joint",
            offsets!(JointGpu: skin, lag),
            size_of::<JointGpu>(),
        );
    }

    #[test]
    fn instance_fields_sit_where_the_wgsl_reads_them() {
        check(
            "Instance",
            offsets!(InstanceGpu: model, normal),
            size_of::<InstanceGpu>(),
        );
        // The identity stays exact: a mesh shown once draws as it did before instances.
        let i = InstanceGpu::new(glam::Mat4::IDENTITY);
        assert_eq!(i.model, i.normal);
        assert_eq!(i.model, glam::Mat4::IDENTITY.to_cols_array_2d());
    }
}
