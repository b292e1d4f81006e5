//! Recording a frame: the uniforms for these settings, the level of detail, then one render
//! pass with one draw call per part, each binding its material: the skin parts (opaque)
//! first, then each fur part's shells (its range in the chosen level of detail) in one draw.
//! A draw's instance range is the part's placements (GPU instancing); a culled skin part
//! shown mirrored somewhere takes a second draw for those placements.
//! Every draw goes through [`Pass::draw`], which records it, so [`FrameStats`] lists the
//! draws that were actually encoded.

use std::ops::Range;

use glam::Mat4;

use crate::error::{Result, ViewerError};
use crate::gpu::Gpu;
use crate::mesh::PartKind;
use crate::params::FurParams;
use crate::render::gpu_mesh::GpuMesh;
use crate::render::lod;
use crate::render::pipelines::Renderer;
use crate::render::settings::{FrameMotion, ViewSettings};
use crate::render::targets::FrameTargets;
use crate::render::uniforms::{FrameUniform, FurParamsGpu, JointGpu};

/// How the fur is submitted. `Merged` is furbake's; `Instanced` is the technique's original
/// (the base mesh drawn N times with a per-instance layer), kept for the benchmark.
/// `SkinOnly` leaves the fur out (the window's fur toggle; the tests' reference mask).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FurDraw {
    #[default]
    Merged,
    Instanced,
    SkinOnly,
}

/// Which pipeline a draw used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrawKind {
    Skin,
    Fur,
    FurInstanced,
}

/// One draw call as encoded: its pipeline, index range, instance range and the material it
/// bound (an index into the mesh's materials).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EncodedDraw {
    pub kind: DrawKind,
    pub indices: Range<u32>,
    pub instances: Range<u32>,
    pub material: usize,
}

/// What one frame encoded.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameStats {
    /// Every draw call, in encoding order.
    pub draws: Vec<EncodedDraw>,
    /// The level of detail drawn (its position in [`GpuMesh::lods`]).
    pub lod: u32,
}

impl FrameStats {
    fn is_fur(d: &EncodedDraw) -> bool {
        d.kind != DrawKind::Skin
    }

    /// Draw calls of the fur.
    pub fn draw_calls_fur(&self) -> usize {
        self.draws.iter().filter(|d| Self::is_fur(d)).count()
    }

    /// Every draw call of the frame.
    pub fn draw_calls_total(&self) -> usize {
        self.draws.len()
    }

    /// Fur indices drawn (index count times instances, summed over the fur draws).
    pub fn fur_indices(&self) -> u32 {
        self.draws
            .iter()
            .filter(|d| Self::is_fur(d))
            .map(|d| d.indices.len() as u32 * d.instances.len() as u32)
            .sum()
    }
}

/// A render pass that records each draw it encodes.
struct Pass<'p, 'e> {
    pass: &'p mut wgpu::RenderPass<'e>,
    draws: Vec<EncodedDraw>,
}

impl Pass<'_, '_> {
    fn draw(
        &mut self,
        pipeline: &wgpu::RenderPipeline,
        kind: DrawKind,
        (material, bind_group): (usize, &wgpu::BindGroup),
        indices: Range<u32>,
        instances: Range<u32>,
    ) {
        if indices.is_empty() || instances.is_empty() {
            return;
        }
        self.pass.set_pipeline(pipeline);
        self.pass.set_bind_group(1, bind_group, &[]);
        self.pass
            .draw_indexed(indices.clone(), 0, instances.clone());
        self.draws.push(EncodedDraw {
            kind,
            indices,
            instances,
            material,
        });
    }
}

impl Renderer {
    /// The frame uniform for these settings.
    pub fn frame_uniform(
        &mut self,
        mesh: &GpuMesh,
        s: &ViewSettings,
        motion: &FrameMotion,
        aspect: f32,
    ) -> FrameUniform {
        let sh = match &self.sh_cache {
            Some((sky, sh)) if *sky == s.sky => *sh,
            _ => {
                let sh = s.sky.project_sh9();
                self.sh_cache = Some((s.sky, sh));
                sh
            }
        };
        // The camera follows the object so a moving object stays in frame.
        let mut cam = s.camera;
        cam.target += motion.object_position;
        FrameUniform {
            view_proj: cam.view_proj(aspect).to_cols_array_2d(),
            model: Mat4::from_translation(motion.object_position).to_cols_array_2d(),
            camera_pos: cam.eye().into(),
            time: motion.time,
            light_dir: s.light.direction().into(),
            fur_length: mesh.fur_length,
            light_colour: s.light.colour.into(),
            exposure: s.exposure,
            velocity: motion.fur_velocity.into(),
            alpha_cutoff: s.alpha_cutoff,
            down: [0.0, -1.0, 0.0],
            noise_kind: mesh.noise_code,
            sh: sh.to_gpu(),
            alpha_mode: self.blend.shader_code(),
            length_preserving: s.length_preserving as u32,
            fin_mode: s.fins.shader_code(),
            fin_power: s.fin_power,
            shells: mesh.shells.max(1) as f32,
            reference_shells: mesh.reference_shells,
            _pad0: 0.0,
            _pad1: 0.0,
        }
    }

    /// Writes the frame and parameter uniforms for drawing level `lod` (its density factor
    /// scales `density`, FORMAT.md "Levels of detail").
    pub fn write_uniforms(
        &self,
        gpu: &Gpu,
        mesh: &GpuMesh,
        frame: &FrameUniform,
        params: &FurParams,
        lod: usize,
    ) {
        // The level's own shell count sets each shell's slab (FORMAT.md `reference_shells`).
        let mut frame = *frame;
        frame.shells = mesh.lods.get(lod).map_or(mesh.shells, |l| l.shells).max(1) as f32;
        gpu.queue
            .write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&frame));
        let mut p = FurParamsGpu::from(&params.0);
        p.density *= mesh.lods.get(lod).map_or(1.0, |l| l.density_factor);
        gpu.queue
            .write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&p));
    }

    /// Uploads this frame's joints (skinning matrices and their lag, one per skin joint).
    pub fn write_joints(&self, gpu: &Gpu, mesh: &GpuMesh, joints: &[JointGpu]) -> Result<()> {
        if joints.len() != mesh.joint_count {
            return Err(ViewerError::BadValue {
                name: "joints".into(),
                message: format!(
                    "{} joint matrices for a mesh with {} joints",
                    joints.len(),
                    mesh.joint_count
                ),
            });
        }
        gpu.queue
            .write_buffer(&mesh.joint_buf, 0, bytemuck::cast_slice(joints));
        Ok(())
    }

    /// The level to draw for this frame (see [`lod::select_lod`]).
    pub fn choose_lod(
        &self,
        mesh: &GpuMesh,
        s: &ViewSettings,
        motion: &FrameMotion,
        viewport_h: u32,
        current: Option<usize>,
    ) -> usize {
        let mut cam = s.camera;
        cam.target += motion.object_position;
        let px = lod::projected_sphere_px(
            &cam,
            mesh.centre + motion.object_position,
            mesh.radius,
            viewport_h,
        );
        let levels: Vec<u32> = mesh.lods.iter().map(|l| l.level).collect();
        lod::select_lod(&levels, &mesh.lod_thresholds_px(), s.lod, px, current)
    }

    /// Records the frame: one draw per part, in the mesh's order (skin parts, opaque, first;
    /// then each fur part in one draw call at level `lod`).
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        mesh: &GpuMesh,
        targets: &FrameTargets<'_>,
        clear: [f64; 3],
        draw: FurDraw,
        lod: usize,
    ) -> FrameStats {
        let lod = lod.min(mesh.lods.len() - 1);
        let mut render_pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("furbake frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: targets.color,
                depth_slice: None,
                resolve_target: targets.resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: clear[0],
                        g: clear[1],
                        b: clear[2],
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        render_pass.set_bind_group(0, &mesh.bind_group, &[]);
        render_pass.set_vertex_buffer(0, mesh.vertex_buf.slice(..));
        render_pass.set_index_buffer(mesh.index_buf.slice(..), wgpu::IndexFormat::Uint32);
        let mut pass = Pass {
            pass: &mut render_pass,
            draws: Vec::new(),
        };
        let material = |i: usize| (i, &mesh.materials[i].bind_group);
        for part in &mesh.parts {
            let range = mesh.part_range(part, lod);
            match part.kind {
                PartKind::Skin if mesh.materials[part.material].double_sided => pass.draw(
                    &self.skin_double_sided,
                    DrawKind::Skin,
                    material(part.material),
                    range,
                    part.instances.clone(),
                ),
                // Culled: the placements that mirror it wind the other way, in a second draw.
                PartKind::Skin => {
                    let (kept, mirrored) = (
                        part.instances.start..part.mirrored_from,
                        part.mirrored_from..part.instances.end,
                    );
                    let m = material(part.material);
                    pass.draw(&self.skin, DrawKind::Skin, m, range.clone(), kept);
                    pass.draw(&self.skin_mirrored, DrawKind::Skin, m, range, mirrored);
                }
                // furbake's point: every shell of the part, inner to outer, in one plain draw
                // of its range in one level of detail's index list, at every placement
                // (GPU instancing; no culling, so mirroring ones need no draw of their own).
                PartKind::Fur if draw == FurDraw::Merged => pass.draw(
                    &self.fur,
                    DrawKind::Fur,
                    material(part.material),
                    range,
                    part.instances.clone(),
                ),
                PartKind::Fur => {}
            }
        }
        if draw == FurDraw::Instanced {
            // The technique's way: the skin triangles once per shell, layer per instance, in
            // the first fur part's material (the benchmark's and the study's one-part meshes).
            let fur_material = mesh
                .parts
                .iter()
                .find(|p| p.kind == PartKind::Fur)
                .map_or(0, |p| p.material);
            pass.pass
                .set_vertex_buffer(1, mesh.instance_layers.slice(..));
            pass.draw(
                &self.fur_instanced,
                DrawKind::FurInstanced,
                material(fur_material),
                mesh.skin_range.clone(),
                0..mesh.shells,
            );
        }
        FrameStats {
            draws: pass.draws,
            lod: lod as u32,
        }
    }
}
