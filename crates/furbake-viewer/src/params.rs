//! The technique's runtime parameters as the shader sees them: one uniform field per
//! FORMAT.md `shader_defaults` name, defaulted from the file's extras, settable by name
//! (`--set name=value`, the window's key bindings).

use furbake_core::ShaderDefaults;
pub use furbake_technique::params::ParamValue;
use furbake_technique::params::{self, SetError, Slot};

use crate::error::{Result, ViewerError};

/// The parameters, under their FORMAT.md names: the technique's `ShaderDefaults`, named by
/// its one table (`furbake_technique::params::PARAMS`), with the viewer's errors for `--set`
/// and the window.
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

impl From<&ShaderDefaults> for FurParams {
    fn from(d: &ShaderDefaults) -> Self {
        FurParams(*d)
    }
}

fn unknown(name: &str) -> ViewerError {
    ViewerError::UnknownParam {
        name: name.to_string(),
        known: params::names(),
    }
}

impl FurParams {
    /// The current value of a parameter by its FORMAT.md name.
    pub fn get(&self, name: &str) -> Result<ParamValue> {
        self.0.get(name).ok_or_else(|| unknown(name))
    }

    /// Sets a parameter by name from text: `0.5` for a scalar, `x,y,z` for a vec3.
    pub fn set_str(&mut self, name: &str, value: &str) -> Result<()> {
        self.0.set_str(name, value).map_err(|e| match e {
            SetError::Unknown => unknown(name),
            SetError::Bad(message) => ViewerError::BadValue {
                name: name.to_string(),
                message,
            },
        })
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
        match self.0.slot(name) {
            Some(Slot::Scalar(x)) => {
                *x += delta;
                Ok(*x)
            }
            Some(Slot::Vec3(_)) => Err(ViewerError::BadValue {
                name: name.to_string(),
                message: "a vec3 cannot be nudged".into(),
            }),
            None => Err(unknown(name)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use furbake_technique::params::PARAMS;

    #[test]
    fn every_format_name_is_settable_and_readable() {
        let mut p = FurParams::default();
        for (name, is_vec3) in PARAMS.map(|p| (p.name, p.ty.is_vec3())) {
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
