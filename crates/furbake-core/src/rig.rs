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

impl Rig {
    /// Where the skin puts its mesh with every node at rest: the first joint's world transform
    /// (from the nodes' own transforms) times its inverse bind matrix. A skinned mesh ignores
    /// its node's transform (glTF 2.0 § 3.7.3), so this is what sizes it in the scene. For a
    /// file whose rest pose is its bind pose every joint gives the same matrix; quantizers such
    /// as gltfpack fold their dequantization into the inverse bind matrices, so the mesh's own
    /// units can be far from the scene's.
    pub fn rest_transform(&self) -> glam::Mat4 {
        let (Some(&joint), Some(ibm)) = (self.joints.first(), self.inverse_bind_matrices.first())
        else {
            return glam::Mat4::IDENTITY;
        };
        let mut parent = vec![None; self.nodes.len()];
        for (i, n) in self.nodes.iter().enumerate() {
            for &c in &n.children {
                if let Some(p) = parent.get_mut(c as usize) {
                    *p = Some(i);
                }
            }
        }
        let local = |i: usize| {
            let n = &self.nodes[i];
            glam::Mat4::from_scale_rotation_translation(
                n.scale.into(),
                glam::Quat::from_array(n.rotation),
                n.translation.into(),
            )
        };
        let mut world = glam::Mat4::IDENTITY;
        let mut at = Some(joint as usize).filter(|&i| i < self.nodes.len());
        // The loader refused cycles; the bound only guards a rig built elsewhere.
        for _ in 0..self.nodes.len() {
            let Some(i) = at else { break };
            world = local(i) * world;
            at = parent[i];
        }
        let m = world * glam::Mat4::from_cols_array(ibm);
        if m.is_finite() && m.determinant() != 0.0 {
            m
        } else {
            glam::Mat4::IDENTITY
        }
    }
}
