//! The fur's lag: each fur entity's world-space velocity, followed through a damped spring so
//! the fur overshoots and settles instead of snapping (`furbake_technique::spring`, the
//! viewer's own spring-damper).

use bevy::prelude::*;

/// The technique's spring-damper (one copy, the viewer's too). It works on the technique's
/// glam, not Bevy's: [`FurMotion`] converts through arrays.
pub use furbake_technique::spring::SpringDamper as Spring;

/// A Bevy vector as the technique's.
fn to_technique(v: Vec3) -> furbake_technique::spring::Vec3 {
    furbake_technique::spring::Vec3::from_array(v.to_array())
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
        Vec3::from_array(self.spring.value.to_array())
    }

    /// One frame: measures the entity's velocity from its world position and steps the spring.
    pub fn advance(&mut self, position: Vec3, dt: f32) {
        let measured = to_technique(match (self.fixed_velocity, self.last_position) {
            (Some(v), _) => v,
            (None, Some(last)) if dt > 0.0 => (position - last) / dt,
            _ => Vec3::ZERO,
        });
        self.last_position = Some(position);
        if self.fixed_velocity.is_some() && self.spring.value.to_array() == [0.0; 3] {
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
