//! A skinned input's rig: the node hierarchy, the skin and the animations, carried from the
//! input into the baked file unchanged, so an engine plays the input's animations with fur on.

/// One node of the input, as authored (local transform, children by index).
#[derive(Debug, Clone, PartialEq)]
pub struct RigNode {
    pub name: Option<String>,
    pub children: Vec<u32>,
    pub translation: [f32; 3],
    pub rotation: [f32; 4],
    pub scale: [f32; 3],
}

/// One animation sampler's keyframes: `output` holds `components` floats per key (times three
/// for CUBICSPLINE).
#[derive(Debug, Clone, PartialEq)]
pub struct RigSampler {
    pub input: Vec<f32>,
    pub output: Vec<f32>,
    pub components: usize,
    pub interpolation: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RigChannel {
    pub sampler: u32,
    pub node: u32,
    /// "translation", "rotation" or "scale".
    pub path: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RigAnimation {
    pub name: Option<String>,
    pub samplers: Vec<RigSampler>,
    pub channels: Vec<RigChannel>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    /// Every node of the input, in input order (indices stay valid).
    pub nodes: Vec<RigNode>,
    /// The default scene's root nodes.
    pub roots: Vec<u32>,
    /// The node that carries the skinned mesh; it carries the fur mesh in the output.
    pub mesh_node: u32,
    pub skin_name: Option<String>,
    pub joints: Vec<u32>,
    pub skeleton: Option<u32>,
    /// Column-major 4×4 inverse bind matrices, one per joint.
    pub inverse_bind_matrices: Vec<[f32; 16]>,
    pub animations: Vec<RigAnimation>,
}

impl Rig {
    /// Bytes the rig's arrays take in the buffer (every array 4-byte aligned: all are f32).
    pub fn byte_len(&self) -> usize {
        let samplers: usize = self
            .animations
            .iter()
            .flat_map(|a| &a.samplers)
            .map(|s| 4 * (s.input.len() + s.output.len()))
            .sum();
        64 * self.inverse_bind_matrices.len() + samplers
    }

    /// The rig's arrays in buffer order: inverse bind matrices, then each sampler's input and
    /// output, animation by animation.
    pub fn arrays(&self) -> Vec<&[f32]> {
        let mut out: Vec<&[f32]> = vec![bytemuck::cast_slice(&self.inverse_bind_matrices)];
        for s in self.animations.iter().flat_map(|a| &a.samplers) {
            out.push(&s.input);
            out.push(&s.output);
        }
        out
    }
}
