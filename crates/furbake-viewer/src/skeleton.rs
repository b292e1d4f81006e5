//! Skinned files: the baked file's node hierarchy, skin and animations (read by the core's
//! `load::rig::read`, the very reader the baker uses on its input), evaluated on the CPU into
//! one skinning matrix per joint (`world(joint) × inverse_bind(joint)`, glTF 2.0 §3.7.3), and
//! the per-joint movement lag the fur shader turns into per-vertex motion.

use furbake_core::rig::{Rig, RigSampler};
use glam::{Mat4, Quat, Vec3, Vec4};

use crate::error::{Result, ViewerError};
use crate::motion::SpringDamper;

/// One skinned file's rig plus what evaluation needs precomputed (the node order).
#[derive(Debug, Clone)]
pub struct Skeleton {
    pub rig: Rig,
    /// Every node reachable from the roots, parents before children, with its parent.
    order: Vec<(usize, Option<usize>)>,
}

/// A named animation's index and length.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimationInfo {
    pub index: usize,
    pub name: String,
    pub duration: f32,
}

impl Skeleton {
    pub fn new(rig: Rig) -> Result<Skeleton> {
        let n = rig.nodes.len();
        let bad = |m: String| Err(ViewerError::BadMesh(m));
        if let Some(&j) = rig.joints.iter().find(|&&j| j as usize >= n) {
            return bad(format!("skin joint {j} is not one of the {n} nodes"));
        }
        if rig.inverse_bind_matrices.len() < rig.joints.len() {
            return bad(format!(
                "{} inverse bind matrices for {} joints",
                rig.inverse_bind_matrices.len(),
                rig.joints.len()
            ));
        }
        let mut order = Vec::with_capacity(n);
        let mut seen = vec![false; n];
        // Iterative DFS from the scene roots; a node met twice (a malformed graph) is an error
        // rather than an endless loop.
        let mut stack: Vec<(usize, Option<usize>)> = rig
            .roots
            .iter()
            .rev()
            .map(|&r| (r as usize, None))
            .collect();
        while let Some((node, parent)) = stack.pop() {
            if node >= n {
                return bad(format!("node {node} is not one of the {n} nodes"));
            }
            if std::mem::replace(&mut seen[node], true) {
                return bad(format!(
                    "node {node} has two parents (the hierarchy is not a tree)"
                ));
            }
            order.push((node, parent));
            for &c in rig.nodes[node].children.iter().rev() {
                stack.push((c as usize, Some(node)));
            }
        }
        if let Some(&j) = rig.joints.iter().find(|&&j| !seen[j as usize]) {
            return bad(format!("skin joint {j} is not in the scene"));
        }
        for a in &rig.animations {
            for c in &a.channels {
                if c.node as usize >= n || c.sampler as usize >= a.samplers.len() {
                    return bad(format!(
                        "animation {:?}: a channel targets node {} / sampler {}",
                        a.name, c.node, c.sampler
                    ));
                }
            }
        }
        Ok(Skeleton { rig, order })
    }

    pub fn joint_count(&self) -> usize {
        self.rig.joints.len()
    }

    pub fn animations(&self) -> Vec<AnimationInfo> {
        self.rig
            .animations
            .iter()
            .enumerate()
            .map(|(index, a)| AnimationInfo {
                index,
                name: a
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("animation {index}")),
                duration: a
                    .samplers
                    .iter()
                    .filter_map(|s| s.input.last().copied())
                    .fold(0.0, f32::max),
            })
            .collect()
    }

    /// An animation by name (exact, then case-insensitive), or by index as text. The error
    /// lists the names there are.
    pub fn find_animation(&self, name: &str) -> Result<AnimationInfo> {
        let all = self.animations();
        let hit = all
            .iter()
            .find(|a| a.name == name)
            .or_else(|| all.iter().find(|a| a.name.eq_ignore_ascii_case(name)))
            .or_else(|| name.parse::<usize>().ok().and_then(|i| all.get(i)));
        hit.cloned().ok_or_else(|| ViewerError::BadValue {
            name: "animation".into(),
            message: format!(
                "no animation `{name}`; this file has {}",
                if all.is_empty() {
                    "none".to_string()
                } else {
                    all.iter()
                        .map(|a| a.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            ),
        })
    }

    /// Skinning matrices (mesh bind space to world) of every joint, with `animation` sampled
    /// at `time` seconds (wrapped into the clip: animations loop), or the authored rest pose.
    pub fn skin_matrices(&self, animation: Option<usize>, time: f32) -> Vec<Mat4> {
        let rig = &self.rig;
        let mut local: Vec<(Vec3, Quat, Vec3)> = rig
            .nodes
            .iter()
            .map(|n| {
                (
                    Vec3::from(n.translation),
                    Quat::from_array(n.rotation),
                    Vec3::from(n.scale),
                )
            })
            .collect();
        if let Some(a) = animation.and_then(|i| rig.animations.get(i)) {
            let duration = a
                .samplers
                .iter()
                .filter_map(|s| s.input.last().copied())
                .fold(0.0, f32::max);
            let t = wrap_time(time, duration);
            for c in &a.channels {
                let s = &a.samplers[c.sampler as usize];
                let v = sample(s, t);
                let slot = &mut local[c.node as usize];
                match c.path.as_str() {
                    "translation" => slot.0 = Vec3::new(v[0], v[1], v[2]),
                    "rotation" => {
                        slot.1 = Quat::from_xyzw(v[0], v[1], v[2], v[3]).normalize();
                    }
                    "scale" => slot.2 = Vec3::new(v[0], v[1], v[2]),
                    _ => {}
                }
            }
        }
        let mut world = vec![Mat4::IDENTITY; rig.nodes.len()];
        for &(node, parent) in &self.order {
            let (t, r, s) = local[node];
            let m = Mat4::from_scale_rotation_translation(s, r, t);
            world[node] = match parent {
                Some(p) => world[p] * m,
                None => m,
            };
        }
        rig.joints
            .iter()
            .zip(&rig.inverse_bind_matrices)
            .map(|(&j, ibm)| world[j as usize] * Mat4::from_cols_array(ibm))
            .collect()
    }
}

/// Loops time into `[0, duration]`.
pub fn wrap_time(t: f32, duration: f32) -> f32 {
    if duration > 0.0 && t.is_finite() {
        t.rem_euclid(duration)
    } else {
        0.0
    }
}

/// A sampler's value at time `t` (glTF 2.0 Appendix C: LINEAR lerps, slerps rotations;
/// STEP holds; CUBICSPLINE is the Hermite spline on in-tangent, value, out-tangent
/// triples). Before the first key the first value, after the last the last.
pub fn sample(s: &RigSampler, t: f32) -> Vec<f32> {
    let c = s.components;
    let cubic = s.interpolation == "CUBICSPLINE";
    let stride = if cubic { 3 * c } else { c };
    let value = |k: usize| -> &[f32] {
        let o = k * stride + if cubic { c } else { 0 };
        &s.output[o..o + c]
    };
    let keys = &s.input;
    let last = keys.len() - 1;
    if t <= keys[0] || last == 0 {
        return value(0).to_vec();
    }
    if t >= keys[last] {
        return value(last).to_vec();
    }
    // The key interval holding t.
    let k = keys
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(last - 1);
    let (t0, t1) = (keys[k], keys[k + 1]);
    let dt = t1 - t0;
    let u = if dt > 0.0 { (t - t0) / dt } else { 0.0 };
    let (a, b) = (value(k), value(k + 1));
    let mut out: Vec<f32> = match s.interpolation.as_str() {
        "STEP" => a.to_vec(),
        "CUBICSPLINE" => {
            let out_tangent = &s.output[k * stride + 2 * c..k * stride + 3 * c];
            let in_tangent = &s.output[(k + 1) * stride..(k + 1) * stride + c];
            let (u2, u3) = (u * u, u * u * u);
            (0..c)
                .map(|i| {
                    (2.0 * u3 - 3.0 * u2 + 1.0) * a[i]
                        + (u3 - 2.0 * u2 + u) * dt * out_tangent[i]
                        + (-2.0 * u3 + 3.0 * u2) * b[i]
                        + (u3 - u2) * dt * in_tangent[i]
                })
                .collect()
        }
        _ if c == 4 => {
            // Rotations: spherical interpolation along the shorter arc.
            let qa = Quat::from_slice(a);
            let qb = Quat::from_slice(b);
            qa.slerp(qb, u).to_array().to_vec()
        }
        _ => (0..c).map(|i| a[i] + (b[i] - a[i]) * u).collect(),
    };
    if c == 4 {
        let q = Vec4::from_slice(&out).normalize_or_zero();
        out = q.to_array().to_vec();
    }
    out
}

/// One joint's pose for the shader: its skinning matrix (bind space to world) and the
/// spring-filtered rate of change of that matrix (columns' xyz; the bottom row of a rate is
/// zero because the bottom row of an affine matrix is constant). The GPU layout is
/// `render::uniforms::JointGpu`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointPose {
    pub skin: Mat4,
    pub lag: Mat4,
}

/// Skinning matrices over time and their movement lag.
///
/// The fur of a vertex should lag behind that vertex's own motion. Its velocity is
/// `Σ w_i · dS_i/dt · p` (skinning is linear in the matrices, `p` the vertex's bind-space
/// root is constant). The spring-damper is a linear filter, so filtering each joint's
/// `dS_i/dt` and blending the filtered rates in the shader gives exactly the per-vertex
/// spring-filtered velocity, at the cost of one spring per joint matrix column: legs and
/// tail lag on their own. `dS_i/dt` is the finite difference of this and the previous
/// frame's matrices.
///
/// Units: the lag reaches the shader as a velocity in *bounding radii* per second
/// ([`SkinMotion::lag_unit`], the mesh's bounding radius by [`SkinMotion::with_lag_unit`]), so the file's
/// `movement_scale` (0.5 × fur length by default) bends the fur of a 180-unit fox's running
/// legs (~1.7 radii/s) by about its length, as it does for a unit sphere moving at ~1 unit/s,
/// instead of pinning every moving strand at the displacement bound.
#[derive(Debug, Clone)]
pub struct SkinMotion {
    pub skeleton: Skeleton,
    pub animation: Option<AnimationInfo>,
    /// Mesh units per unit of lag velocity (the bounding radius; 1 in [`SkinMotion::new`]).
    pub lag_unit: f32,
    /// Four springs (the xyz of the four matrix columns) per joint.
    springs: Vec<[SpringDamper; 4]>,
    pub time: f32,
}

/// The step of the deterministic advance (and of the finite difference): one 60 Hz frame.
pub const FRAME: f32 = furbake_technique::spring::SPRING_FRAME;

fn columns(m: &Mat4) -> [Vec3; 4] {
    [
        m.x_axis.truncate(),
        m.y_axis.truncate(),
        m.z_axis.truncate(),
        m.w_axis.truncate(),
    ]
}

impl SkinMotion {
    pub fn new(skeleton: Skeleton, animation: Option<AnimationInfo>) -> SkinMotion {
        let n = skeleton.joint_count();
        let mut s = SkinMotion {
            skeleton,
            animation,
            lag_unit: 1.0,
            springs: vec![[SpringDamper::default(); 4]; n],
            time: 0.0,
        };
        // Start at rest relative to the motion (as MotionState does): the fur is not flung
        // on the first frame.
        let rates = s.rates(0.0, FRAME);
        for (sp, r) in s.springs.iter_mut().zip(rates) {
            for (c, v) in sp.iter_mut().zip(r) {
                c.value = v;
            }
        }
        s
    }

    /// As [`SkinMotion::new`], with the lag measured in units of `lag_unit` (the mesh's
    /// bounding radius) per second.
    pub fn with_lag_unit(
        skeleton: Skeleton,
        animation: Option<AnimationInfo>,
        lag_unit: f32,
    ) -> SkinMotion {
        let mut s = SkinMotion::new(skeleton, animation);
        s.lag_unit = lag_unit.max(1e-6);
        s
    }

    fn matrices(&self, t: f32) -> Vec<Mat4> {
        self.skeleton
            .skin_matrices(self.animation.as_ref().map(|a| a.index), t)
    }

    /// dS/dt of every joint at time `t` from two poses `h` apart. Inside the clip (never
    /// across its loop point, where the pose may jump): backward from `t`, or forward at the
    /// clip's very start.
    fn rates(&self, t: f32, h: f32) -> Vec<[Vec3; 4]> {
        let Some(a) = &self.animation else {
            return vec![[Vec3::ZERO; 4]; self.skeleton.joint_count()];
        };
        let h = h.clamp(1e-4, (a.duration * 0.5).max(1e-4));
        let tc = wrap_time(t, a.duration);
        let (t0, t1) = if tc >= h { (tc - h, tc) } else { (tc, tc + h) };
        let (m0, m1) = (self.matrices(t0), self.matrices(t1));
        m0.iter()
            .zip(&m1)
            .map(|(a, b)| {
                let (ca, cb) = (columns(a), columns(b));
                [0, 1, 2, 3].map(|i| (cb[i] - ca[i]) / h)
            })
            .collect()
    }

    fn step(&mut self, dt: f32) {
        let rates = self.rates(self.time, dt);
        for (sp, r) in self.springs.iter_mut().zip(rates) {
            for (c, v) in sp.iter_mut().zip(r) {
                c.step(v, dt);
            }
        }
    }

    /// Advances to absolute time `t` in 1/60 s steps (a screenshot at `--time T` is the same
    /// however it is reached).
    pub fn advance_to(&mut self, t: f32) {
        while self.time + FRAME <= t {
            self.time += FRAME;
            self.step(FRAME);
        }
        if t > self.time {
            let dt = t - self.time;
            self.time = t;
            self.step(dt);
        }
    }

    /// Advances by a real frame time (the window).
    pub fn advance_by(&mut self, dt: f32) {
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        self.time += dt;
        self.step(dt);
    }

    /// What the shader's joint buffer holds now.
    pub fn joints(&self) -> Vec<JointPose> {
        self.matrices(self.time)
            .iter()
            .zip(&self.springs)
            .map(|(m, sp)| {
                let col = |i: usize| (sp[i].value / self.lag_unit).extend(0.0);
                JointPose {
                    skin: *m,
                    lag: Mat4::from_cols(col(0), col(1), col(2), col(3)),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use furbake_core::rig::{RigAnimation, RigChannel, RigNode};

    fn node(children: Vec<u32>, t: [f32; 3]) -> RigNode {
        RigNode {
            name: None,
            children,
            translation: t,
            rotation: [0.0, 0.0, 0.0, 1.0],
            scale: [1.0; 3],
        }
    }

    /// Two joints in a chain; joint 1 sits 1 unit up +Y and its translation is animated
    /// along +X over 1 s.
    fn chain(interpolation: &str) -> Skeleton {
        let output = match interpolation {
            // (in-tangent, value, out-tangent) per key.
            "CUBICSPLINE" => vec![
                0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, //
                0.0, 0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0,
            ],
            _ => vec![0.0, 1.0, 0.0, 2.0, 1.0, 0.0],
        };
        let ibm1 = Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)).to_cols_array();
        Skeleton::new(Rig {
            nodes: vec![node(vec![1], [0.0; 3]), node(vec![], [0.0, 1.0, 0.0])],
            roots: vec![0],
            mesh_node: 0,
            skin_name: None,
            joints: vec![0, 1],
            skeleton: Some(0),
            inverse_bind_matrices: vec![Mat4::IDENTITY.to_cols_array(), ibm1],
            animations: vec![RigAnimation {
                name: Some("Slide".into()),
                samplers: vec![RigSampler {
                    input: vec![0.0, 1.0],
                    output,
                    components: 3,
                    interpolation: interpolation.into(),
                }],
                channels: vec![RigChannel {
                    sampler: 0,
                    node: 1,
                    path: "translation".into(),
                }],
            }],
        })
        .unwrap()
    }

    #[test]
    fn rest_pose_with_matching_bind_matrices_is_identity() {
        let s = chain("LINEAR");
        for m in s.skin_matrices(None, 0.0) {
            assert!(m.abs_diff_eq(Mat4::IDENTITY, 1e-6), "{m}");
        }
    }

    #[test]
    fn linear_step_and_cubic_sampling() {
        let at = |interp: &str, t: f32| s_x(&chain(interp), t);
        fn s_x(s: &Skeleton, t: f32) -> f32 {
            s.skin_matrices(Some(0), t)[1].w_axis.x
        }
        assert!((at("LINEAR", 0.25) - 0.5).abs() < 1e-6);
        assert_eq!(at("STEP", 0.75), 0.0);
        // Hermite with zero tangents: smoothstep, 3u^2 - 2u^3 at u = 0.25 is 0.15625.
        assert!((at("CUBICSPLINE", 0.25) - 2.0 * 0.15625).abs() < 1e-5);
        // Looping: 1.25 s plays like 0.25 s.
        assert!((at("LINEAR", 1.25) - 0.5).abs() < 1e-5);
    }

    #[test]
    fn rotations_slerp_along_the_short_arc() {
        let q0 = Quat::IDENTITY;
        let q1 = -Quat::from_rotation_z(1.0); // the same rotation, opposite hemisphere
        let s = RigSampler {
            input: vec![0.0, 1.0],
            output: [q0.to_array(), q1.to_array()].concat(),
            components: 4,
            interpolation: "LINEAR".into(),
        };
        let q = Quat::from_slice(&sample(&s, 0.5));
        assert!(q.angle_between(Quat::from_rotation_z(0.5)) < 1e-4, "{q}");
    }

    #[test]
    fn joint_lag_follows_the_joint_velocity_through_the_spring() {
        let s = chain("LINEAR");
        let info = s.find_animation("slide").unwrap();
        assert_eq!(info.duration, 1.0);
        let mut m = SkinMotion::new(s, Some(info));
        m.advance_to(0.5);
        let j = m.joints();
        // Joint 1 moves at 2 units/s along +X: its lag velocity of any point is ~ +2 x.
        let lag = j[1].lag;
        let v = lag * Vec4::new(0.3, 1.0, 0.0, 1.0);
        assert!((v.x - 2.0).abs() < 0.05 && v.y.abs() < 1e-3, "{v}");
        // Joint 0 does not move.
        let lag0 = j[0].lag;
        assert!(lag0.abs_diff_eq(Mat4::ZERO, 1e-6));
    }

    #[test]
    fn unknown_animation_names_the_known_ones() {
        let e = chain("LINEAR")
            .find_animation("Run")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no animation `Run`") && e.contains("Slide"),
            "{e}"
        );
    }
}
