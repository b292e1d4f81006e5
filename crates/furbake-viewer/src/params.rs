//! The technique's runtime parameters as the shader sees them: one uniform field per
//! FORMAT.md `shader_defaults` name, defaulted from the file's extras, settable by name
//! (`--set name=value`, the window's key bindings).

use furbake_core::ShaderDefaults;

use crate::error::{Result, ViewerError};

/// The parameters, under their FORMAT.md names: the core's `ShaderDefaults` (the one
/// definition of the contract's fields), with name-based access for `--set` and the window.
/// Defaults come from a file's `extras.furbake.shader_defaults`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FurParams(pub ShaderDefaults);

impl std::ops::Deref for FurParams {
    type Target = ShaderDefaults;
    fn deref(&self) -> &ShaderDefaults {
        &self.0
    }
}

impl std::ops::DerefMut for FurParams {
    fn deref_mut(&mut self) -> &mut ShaderDefaults {
        &mut self.0
    }
}

/// Every parameter name, in FORMAT.md's order, with whether it is a vec3.
pub const PARAM_NAMES: [(&str, bool); 12] = [
    ("density", false),
    ("gravity_force", false),
    ("movement_scale", false),
    ("movement_flip", true),
    ("sss_distortion", false),
    ("sss_intensity", false),
    ("shadow_colour", true),
    ("shadow_range", false),
    ("base_colour", true),
    ("specular_strength", false),
    ("specular_shift", false),
    ("roughness", false),
];

impl From<&ShaderDefaults> for FurParams {
    fn from(d: &ShaderDefaults) -> Self {
        FurParams(d.clone())
    }
}

/// A parameter's value: a scalar or a vec3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    Scalar(f32),
    Vec3([f32; 3]),
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Scalar(x) => write!(f, "{x:.4}"),
            ParamValue::Vec3([x, y, z]) => write!(f, "{x:.3},{y:.3},{z:.3}"),
        }
    }
}

fn known_names() -> String {
    PARAM_NAMES
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

fn unknown(name: &str) -> ViewerError {
    ViewerError::UnknownParam {
        name: name.to_string(),
        known: known_names(),
    }
}

impl FurParams {
    fn scalar_mut(&mut self, name: &str) -> Option<&mut f32> {
        Some(match name {
            "density" => &mut self.density,
            "gravity_force" => &mut self.gravity_force,
            "movement_scale" => &mut self.movement_scale,
            "sss_distortion" => &mut self.sss_distortion,
            "sss_intensity" => &mut self.sss_intensity,
            "shadow_range" => &mut self.shadow_range,
            "specular_strength" => &mut self.specular_strength,
            "specular_shift" => &mut self.specular_shift,
            "roughness" => &mut self.roughness,
            _ => return None,
        })
    }

    fn vec3_mut(&mut self, name: &str) -> Option<&mut [f32; 3]> {
        Some(match name {
            "movement_flip" => &mut self.movement_flip,
            "shadow_colour" => &mut self.shadow_colour,
            "base_colour" => &mut self.base_colour,
            _ => return None,
        })
    }

    /// The current value of a parameter by its FORMAT.md name.
    pub fn get(&self, name: &str) -> Result<ParamValue> {
        let mut copy = self.clone();
        if let Some(x) = copy.scalar_mut(name) {
            return Ok(ParamValue::Scalar(*x));
        }
        if let Some(v) = copy.vec3_mut(name) {
            return Ok(ParamValue::Vec3(*v));
        }
        Err(unknown(name))
    }

    /// Sets a parameter by name from text: `0.5` for a scalar, `x,y,z` for a vec3.
    pub fn set_str(&mut self, name: &str, value: &str) -> Result<()> {
        let bad = |message: String| ViewerError::BadValue {
            name: name.to_string(),
            message,
        };
        let parse = |s: &str| -> Result<f32> {
            let x: f32 = s
                .trim()
                .parse()
                .map_err(|_| bad(format!("`{s}` is not a number")))?;
            if !x.is_finite() {
                return Err(bad(format!("`{s}` is not finite")));
            }
            Ok(x)
        };
        if let Some(slot) = self.scalar_mut(name) {
            *slot = parse(value)?;
            return Ok(());
        }
        if self.vec3_mut(name).is_some() {
            let parts: Vec<&str> = value.split(',').collect();
            if parts.len() != 3 {
                return Err(bad(format!("`{value}` is not a vec3; write it as x,y,z")));
            }
            let v = [parse(parts[0])?, parse(parts[1])?, parse(parts[2])?];
            *self.vec3_mut(name).expect("checked above") = v;
            return Ok(());
        }
        Err(unknown(name))
    }

    /// Applies one `name=value` assignment (the `--set` syntax).
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<()> {
        let Some((name, value)) = assignment.split_once('=') else {
            return Err(ViewerError::BadValue {
                name: assignment.to_string(),
                message: "expected name=value (vec3 as name=x,y,z)".into(),
            });
        };
        self.set_str(name.trim(), value)
    }

    /// Adds `delta` to a scalar parameter (the window's key bindings).
    pub fn nudge(&mut self, name: &str, delta: f32) -> Result<f32> {
        let slot = self.scalar_mut(name).ok_or_else(|| unknown(name))?;
        *slot += delta;
        Ok(*slot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_format_name_is_settable_and_readable() {
        let mut p = FurParams::default();
        for (name, is_vec3) in PARAM_NAMES {
            let text = if is_vec3 { "0.25,0.5,0.75" } else { "0.125" };
            p.set_str(name, text).unwrap();
            let expect = if is_vec3 {
                ParamValue::Vec3([0.25, 0.5, 0.75])
            } else {
                ParamValue::Scalar(0.125)
            };
            assert_eq!(p.get(name).unwrap(), expect, "{name}");
        }
    }

    #[test]
    fn unknown_and_malformed_values_are_clear_errors() {
        let mut p = FurParams::default();
        let e = p.apply_assignment("gravity=1").unwrap_err().to_string();
        assert!(e.contains("unknown shader parameter `gravity`"), "{e}");
        assert!(e.contains("gravity_force"), "lists the known names: {e}");
        let e = p
            .apply_assignment("base_colour=1,2")
            .unwrap_err()
            .to_string();
        assert!(e.contains("x,y,z"), "{e}");
        let e = p.apply_assignment("density=abc").unwrap_err().to_string();
        assert!(e.contains("not a number"), "{e}");
        assert!(p.apply_assignment("density").is_err());
        p.apply_assignment(" density = 2.5").unwrap();
        assert_eq!(p.density, 2.5);
    }
}
