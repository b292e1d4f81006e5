//! The fur's lag: the velocity the shader sees follows the object's through a damped spring,
//! so the fur overshoots and settles instead of snapping with every change of motion. One
//! copy, used by the viewer and the Bevy plugin; the JS and Python ports read its constants
//! from their generated modules ([`crate::ports`]).

/// The vector type the spring works on (this crate's glam), for a caller on another glam.
pub use glam::Vec3;

/// The spring's natural frequency (Hz).
pub const SPRING_HZ: f32 = 1.5;
/// Its damping ratio: a visible overshoot that settles in about a second.
pub const SPRING_DAMPING_RATIO: f32 = 0.35;
/// The longest sub-step (s), so normal frame rates get accurate dynamics.
pub const SPRING_MAX_SUBSTEP: f32 = 1.0 / 240.0;
/// Beyond this many sub-steps the remainder is taken as one (still stable) implicit step, so a
/// huge frame time costs bounded work.
pub const SPRING_MAX_SUBSTEPS: u32 = 480;
/// The step of a deterministic advance (s): one 60 Hz frame. The viewer steps its springs by
/// it to reach `--time T` the same way however it gets there, and takes a skinned joint's rate
/// of change as the difference of poses this far apart; the Blender add-on bakes its joint lag
/// at the same step, so both filter the same samples.
pub const SPRING_FRAME: f32 = 1.0 / 60.0;

/// A damped spring that makes `value` follow a moving target. Each step is a backward-Euler
/// update, which is unconditionally stable: a long frame converges towards the target instead
/// of overshooting without bound. Steps are split into sub-steps of at most
/// [`SPRING_MAX_SUBSTEP`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringDamper {
    /// Spring stiffness (1/s^2).
    pub stiffness: f32,
    /// Damping (1/s).
    pub damping: f32,
    pub value: Vec3,
    pub rate: Vec3,
}

impl Default for SpringDamper {
    fn default() -> Self {
        let w = 2.0 * std::f32::consts::PI * SPRING_HZ;
        SpringDamper {
            stiffness: w * w,
            damping: 2.0 * SPRING_DAMPING_RATIO * w,
            value: Vec3::ZERO,
            rate: Vec3::ZERO,
        }
    }
}

impl SpringDamper {
    fn implicit_step(&mut self, target: Vec3, h: f32) {
        // Backward Euler on x'' = k (target - x) - c x':
        // v1 (1 + h c + h^2 k) = v0 + h k (target - x0); x1 = x0 + h v1.
        let (k, c) = (self.stiffness, self.damping);
        self.rate = (self.rate + h * k * (target - self.value)) / (1.0 + h * c + h * h * k);
        self.value += h * self.rate;
    }

    /// Advances by `dt` seconds towards `target`. A non-finite or non-positive `dt`, or a
    /// non-finite target, is ignored.
    pub fn step(&mut self, target: Vec3, dt: f32) {
        if !(dt.is_finite() && dt > 0.0 && target.is_finite()) {
            return;
        }
        let n = ((dt / SPRING_MAX_SUBSTEP).ceil() as u32).clamp(1, SPRING_MAX_SUBSTEPS);
        let h = (dt / n as f32).min(SPRING_MAX_SUBSTEP);
        for _ in 0..n {
            self.implicit_step(target, h);
        }
        let rest = dt - h * n as f32;
        if rest > 0.0 {
            self.implicit_step(target, rest);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_converges_and_survives_a_ten_second_frame() {
        let target = Vec3::new(1.0, -2.0, 0.5);
        for dt in [1e-4, 1.0 / 60.0, 0.5, 10.0, 1e6] {
            let mut s = SpringDamper::default();
            let mut t = 0.0;
            while t < 20.0 {
                s.step(target, dt);
                t += dt;
                assert!(
                    s.value.is_finite() && s.value.length() < 10.0,
                    "dt {dt}: {}",
                    s.value
                );
            }
            assert!((s.value - target).length() < 1e-2, "dt {dt}: {}", s.value);
        }
    }

    #[test]
    fn spring_overshoots_at_normal_frame_rate() {
        let mut s = SpringDamper::default();
        let mut peak: f32 = 0.0;
        for _ in 0..120 {
            s.step(Vec3::X, 1.0 / 60.0);
            peak = peak.max(s.value.x);
        }
        assert!(peak > 1.05, "underdamped spring overshoots: {peak}");
    }

    #[test]
    fn bad_steps_change_nothing() {
        let mut s = SpringDamper::default();
        s.step(Vec3::X, 1.0 / 60.0);
        let before = s;
        s.step(Vec3::X, f32::NAN);
        s.step(Vec3::X, -1.0);
        s.step(Vec3::splat(f32::INFINITY), 0.1);
        assert_eq!(s, before);
    }
}
