//! The object's motion and the fur's lagging velocity.
//!
//! The shader turns a velocity into the technique's movement offset
//! (`m = -velocity * movement_scale * movement_flip`). Feeding it the raw velocity would make
//! the fur snap with every change of motion; instead the velocity the shader sees follows the
//! object's velocity through the technique's spring-damper, so the fur overshoots and settles.

use glam::Vec3;

/// How the object moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MotionMode {
    /// See [`MotionMode::CHOICES`].
    #[default]
    None,
    Demo,
    Orbit,
}

impl MotionMode {
    /// Every mode with its command-line name and what it does.
    pub const CHOICES: [(MotionMode, &'static str, &'static str); 3] = [
        (MotionMode::None, "none", "Still"),
        (
            MotionMode::Demo,
            "demo",
            "The technique's demo path: velocity (0.5 sin(pi t / 2), 0.5 sin(pi t / 2), 0)",
        ),
        (
            MotionMode::Orbit,
            "orbit",
            "A horizontal circle of radius 0.5 (mesh units scaled by the model radius), one \
             turn every 4 s",
        ),
    ];
}

/// Position and velocity of the object at time `t` (s). `scale` sizes the path to the model.
pub fn object_state(mode: MotionMode, t: f32, scale: f32) -> (Vec3, Vec3) {
    use std::f32::consts::PI;
    match mode {
        MotionMode::None => (Vec3::ZERO, Vec3::ZERO),
        MotionMode::Demo => {
            // The integral of demo_velocity from 0: -(1/pi) cos(pi t / 2) + 1/pi per axis.
            let v = furbake_technique::reference::demo_velocity(t) * scale;
            let s = (1.0 - (0.5 * PI * t).cos()) / PI * scale;
            (Vec3::new(s, s, 0.0), v)
        }
        MotionMode::Orbit => {
            let w = 2.0 * PI / 4.0;
            let r = 0.5 * scale;
            let (s, c) = (w * t).sin_cos();
            (
                Vec3::new(r * c - r, 0.0, r * s),
                Vec3::new(-r * w * s, 0.0, r * w * c),
            )
        }
    }
}

/// The spring-damper the fur's velocity follows: the technique crate's, shared with the Bevy
/// plugin.
pub use furbake_technique::spring::SpringDamper;

/// The motion the renderer needs each frame: where the object is and the lagged velocity.
#[derive(Debug, Clone)]
pub struct MotionState {
    pub mode: MotionMode,
    /// Scales the path to the model (its bounding radius).
    pub scale: f32,
    /// A fixed velocity that replaces the mode's, for tests and stills (`--velocity`).
    pub fixed_velocity: Option<Vec3>,
    pub spring: SpringDamper,
    pub time: f32,
}

impl MotionState {
    pub fn new(mode: MotionMode, scale: f32, fixed_velocity: Option<Vec3>) -> Self {
        let mut s = MotionState {
            mode,
            scale,
            fixed_velocity,
            spring: SpringDamper::default(),
            time: 0.0,
        };
        s.spring.value = s.target_velocity(0.0);
        s
    }

    fn target_velocity(&self, t: f32) -> Vec3 {
        self.fixed_velocity
            .unwrap_or_else(|| object_state(self.mode, t, self.scale).1)
    }

    /// Advances the spring to absolute time `t`, deterministically in steps of 1/60 s (so a
    /// screenshot at `--time T` is the same however it is reached).
    pub fn advance_to(&mut self, t: f32) {
        use furbake_technique::spring::SPRING_FRAME as FRAME;
        while self.time + FRAME <= t {
            self.time += FRAME;
            let target = self.target_velocity(self.time);
            self.spring.step(target, FRAME);
        }
        if t > self.time {
            let target = self.target_velocity(t);
            self.spring.step(target, t - self.time);
            self.time = t;
        }
    }

    /// Advances by a real frame time (the window).
    pub fn advance_by(&mut self, dt: f32) {
        self.time += dt.max(0.0);
        let target = self.target_velocity(self.time);
        self.spring.step(target, dt);
    }

    /// Object translation at the current time.
    pub fn position(&self) -> Vec3 {
        if self.fixed_velocity.is_some() {
            // A fixed velocity is shown as if the camera travelled with the object.
            return Vec3::ZERO;
        }
        object_state(self.mode, self.time, self.scale).0
    }

    /// The velocity the shader receives.
    pub fn fur_velocity(&self) -> Vec3 {
        self.spring.value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demo_path_position_is_the_integral_of_the_velocity() {
        let (mut p, dt) = (Vec3::ZERO, 1e-4);
        for i in 0..30000 {
            p += object_state(MotionMode::Demo, (i as f32 + 0.5) * dt, 1.0).1 * dt;
        }
        let (q, _) = object_state(MotionMode::Demo, 3.0, 1.0);
        assert!((p - q).length() < 1e-3, "{p} vs {q}");
        let (mut p, dt) = (Vec3::ZERO, 1e-4);
        for i in 0..30000 {
            p += object_state(MotionMode::Orbit, (i as f32 + 0.5) * dt, 1.0).1 * dt;
        }
        let (q, _) = object_state(MotionMode::Orbit, 3.0, 1.0);
        assert!((p - q).length() < 1e-3, "{p} vs {q}");
    }

    #[test]
    fn screenshot_time_is_reproducible() {
        let mut a = MotionState::new(MotionMode::Demo, 1.0, None);
        a.advance_to(2.3);
        let mut b = MotionState::new(MotionMode::Demo, 1.0, None);
        b.advance_to(1.0);
        b.advance_to(2.3);
        assert!((a.fur_velocity() - b.fur_velocity()).length() < 1e-5);
    }
}
