//! The fur's lag: each fur entity's world-space velocity, followed through a damped spring so
//! the fur overshoots and settles instead of snapping (the viewer's `motion::SpringDamper`:
//! same constants, same backward-Euler step).

use bevy::prelude::*;

/// A damped spring that makes `value` follow a moving target (backward Euler, sub-stepped,
/// unconditionally stable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// Stiffness (1/s^2).
    pub stiffness: f32,
    /// Damping (1/s).
    pub damping: f32,
    pub value: Vec3,
    pub rate: Vec3,
}

impl Default for Spring {
    fn default() -> Self {
        // 1.5 Hz natural frequency, damping ratio 0.35 (the viewer's).
        let w = 2.0 * std::f32::consts::PI * 1.5;
        Spring {
            stiffness: w * w,
            damping: 2.0 * 0.35 * w,
            value: Vec3::ZERO,
            rate: Vec3::ZERO,
        }
    }
}

impl Spring {
    pub const MAX_SUBSTEP: f32 = 1.0 / 240.0;
    pub const MAX_SUBSTEPS: u32 = 480;

    fn implicit_step(&mut self, target: Vec3, h: f32) {
        let (k, c) = (self.stiffness, self.damping);
        self.rate = (self.rate + h * k * (target - self.value)) / (1.0 + h * c + h * h * k);
        self.value += h * self.rate;
    }

    /// Advances by `dt` seconds towards `target`; a non-finite or non-positive `dt` is ignored.
    pub fn step(&mut self, target: Vec3, dt: f32) {
        if !(dt.is_finite() && dt > 0.0 && target.is_finite()) {
            return;
        }
        let n = ((dt / Self::MAX_SUBSTEP).ceil() as u32).clamp(1, Self::MAX_SUBSTEPS);
        let h = (dt / n as f32).min(Self::MAX_SUBSTEP);
        for _ in 0..n {
            self.implicit_step(target, h);
        }
        let rest = dt - h * n as f32;
        if rest > 0.0 {
            self.implicit_step(target, rest);
        }
    }
}

/// Motion state of one fur entity: where it was last frame and the spring-filtered velocity
/// its shader receives. Added by the plugin; insert it yourself to preset a velocity.
#[derive(Component, Debug, Clone, Default)]
pub struct FurMotion {
    pub last_position: Option<Vec3>,
    pub spring: Spring,
    /// A fixed world velocity that replaces the measured one (tests, stills).
    pub fixed_velocity: Option<Vec3>,
}

impl FurMotion {
    /// The velocity the shader sees.
    pub fn velocity(&self) -> Vec3 {
        self.spring.value
    }

    /// One frame: measures the entity's velocity from its world position and steps the spring.
    pub fn advance(&mut self, position: Vec3, dt: f32) {
        let measured = match (self.fixed_velocity, self.last_position) {
            (Some(v), _) => v,
            (None, Some(last)) if dt > 0.0 => (position - last) / dt,
            _ => Vec3::ZERO,
        };
        self.last_position = Some(position);
        if self.fixed_velocity.is_some() && self.spring.value == Vec3::ZERO {
            // A preset velocity holds from the first frame (a still, not a start-up).
            self.spring.value = measured;
        }
        self.spring.step(measured, dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_converges_and_survives_long_frames() {
        let target = Vec3::new(1.0, -2.0, 0.5);
        for dt in [1e-4, 1.0 / 60.0, 0.5, 10.0] {
            let mut s = Spring::default();
            let mut t = 0.0;
            while t < 20.0 {
                s.step(target, dt);
                t += dt;
                assert!(s.value.is_finite() && s.value.length() < 10.0, "dt {dt}");
            }
            assert!((s.value - target).length() < 1e-2, "dt {dt}: {}", s.value);
        }
    }

    #[test]
    fn moving_entity_lags_then_settles() {
        let mut m = FurMotion::default();
        let dt = 1.0 / 60.0;
        let mut peak: f32 = 0.0;
        for i in 0..240 {
            m.advance(Vec3::new(i as f32 * dt * 2.0, 0.0, 0.0), dt);
            peak = peak.max(m.velocity().x);
        }
        assert!(
            peak > 2.05,
            "underdamped: overshoots the 2 u/s motion, {peak}"
        );
        assert!((m.velocity().x - 2.0).abs() < 0.05, "{}", m.velocity());
    }
}
