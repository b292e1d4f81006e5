//! Reading a glTF skin, its node hierarchy and its animations into a [`Rig`].

use gltf::animation::util::ReadOutputs;

use super::document::{check_accessor, check_storage};
use crate::rig::{Rig, RigAnimation, RigChannel, RigNode, RigSampler};
use gltf::accessor::{DataType, Dimensions};

pub fn read(
    gltf: &gltf::Gltf,
    buffers: &[Vec<u8>],
    mesh_node: usize,
    skin: &gltf::Skin,
    roots: &[usize],
    warnings: &mut Vec<String>,
) -> Result<Rig, String> {
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(Vec::as_slice);
    let nodes = gltf
        .nodes()
        .map(|n| {
            let (translation, rotation, scale) = n.transform().decomposed();
            RigNode {
                name: n.name().map(String::from),
                children: n.children().map(|c| c.index() as u32).collect(),
                translation,
                rotation,
                scale,
            }
        })
        .collect();
    let joints: Vec<u32> = skin.joints().map(|j| j.index() as u32).collect();
    let inverse_bind_matrices: Vec<[f32; 16]> = match skin.inverse_bind_matrices() {
        Some(accessor) => {
            let what = format!("skin {} inverse bind matrices", skin.index());
            check_storage(&accessor, &[DataType::F32], Dimensions::Mat4, &what)?;
            check_accessor(&accessor, buffers, &what)?;
            let m: Vec<[f32; 16]> = skin
                .reader(get)
                .read_inverse_bind_matrices()
                .ok_or("cannot read the inverse bind matrices")?
                .map(|m| bytemuck::cast(m))
                .collect();
            if m.len() < joints.len() {
                return Err(format!(
                    "skin {} has {} inverse bind matrices for {} joints",
                    skin.index(),
                    m.len(),
                    joints.len()
                ));
            }
            m
        }
        None => vec![bytemuck::cast(glam::Mat4::IDENTITY.to_cols_array()); joints.len()],
    };
    let mut animations = Vec::new();
    for animation in gltf.animations() {
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        for channel in animation.channels() {
            let label = format!(
                "animation {} channel {}",
                animation.index(),
                channel.index()
            );
            let sampler = channel.sampler();
            check_storage(
                &sampler.input(),
                &[DataType::F32],
                Dimensions::Scalar,
                &format!("{label} key times"),
            )?;
            check_accessor(&sampler.input(), buffers, &label)?;
            {
                use gltf::animation::Property;
                let normalized = [
                    DataType::F32,
                    DataType::I8,
                    DataType::U8,
                    DataType::I16,
                    DataType::U16,
                ];
                let (types, dims): (&[DataType], Dimensions) = match channel.target().property() {
                    Property::Translation | Property::Scale => (&[DataType::F32], Dimensions::Vec3),
                    Property::Rotation => (&normalized, Dimensions::Vec4),
                    Property::MorphTargetWeights => (&normalized, Dimensions::Scalar),
                };
                check_storage(
                    &sampler.output(),
                    types,
                    dims,
                    &format!("{label} key values"),
                )?;
            }
            check_accessor(&sampler.output(), buffers, &label)?;
            let reader = channel.reader(get);
            let input: Vec<f32> = reader
                .read_inputs()
                .ok_or(format!("{label}: cannot read key times"))?
                .collect();
            let (path, components, output): (&str, usize, Vec<f32>) = match reader.read_outputs() {
                Some(ReadOutputs::Translations(t)) => ("translation", 3, t.flatten().collect()),
                Some(ReadOutputs::Rotations(r)) => {
                    ("rotation", 4, r.into_f32().flatten().collect())
                }
                Some(ReadOutputs::Scales(s)) => ("scale", 3, s.flatten().collect()),
                Some(ReadOutputs::MorphTargetWeights(_)) => {
                    warnings.push(format!("{label}: morph target weights are dropped"));
                    continue;
                }
                None => return Err(format!("{label}: cannot read key values")),
            };
            let interpolation = match sampler.interpolation() {
                gltf::animation::Interpolation::Linear => "LINEAR",
                gltf::animation::Interpolation::Step => "STEP",
                gltf::animation::Interpolation::CubicSpline => "CUBICSPLINE",
            };
            let per_key = if interpolation == "CUBICSPLINE" {
                3 * components
            } else {
                components
            };
            if input.is_empty()
                || output.len() != input.len() * per_key
                || input.iter().any(|t| !t.is_finite())
            {
                return Err(format!(
                    "{label}: {} key times do not match {} values",
                    input.len(),
                    output.len()
                ));
            }
            samplers.push(RigSampler {
                input,
                output,
                components,
                interpolation: interpolation.into(),
            });
            channels.push(RigChannel {
                sampler: samplers.len() as u32 - 1,
                node: channel.target().node().index() as u32,
                path: path.into(),
            });
        }
        if !channels.is_empty() {
            animations.push(RigAnimation {
                name: animation.name().map(String::from),
                samplers,
                channels,
            });
        }
    }
    Ok(Rig {
        nodes,
        roots: roots.iter().map(|&r| r as u32).collect(),
        mesh_node: mesh_node as u32,
        skin_name: skin.name().map(String::from),
        joints,
        skeleton: skin.skeleton().map(|s| s.index() as u32),
        inverse_bind_matrices,
        animations,
    })
}
