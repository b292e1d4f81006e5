//! The technique's runtime parameters: ONE table ([`PARAMS`]) of name, type, default, range,
//! unit and meaning, and the struct that holds their values ([`ShaderDefaults`], the file's
//! `extras.furbake.shader_defaults`; `furbake_core::format` re-exports it and reads and writes
//! it through the table). Every name and default the renderers use comes from here: the
//! viewer's `--set` and keys, the Bevy plugin's overrides, and the generated JS and Python
//! modules of the three.js and Blender ports ([`crate::ports`]).

/// How a parameter is stored and edited.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    /// One `f32`.
    Scalar,
    /// Three `f32`, edited as numbers (`x,y,z`).
    Vec3,
    /// Three `f32`, a linear RGB colour (a port may offer a colour picker).
    Colour,
}

impl ParamType {
    /// Whether the value has three components.
    pub fn is_vec3(self) -> bool {
        !matches!(self, ParamType::Scalar)
    }
    /// The type's name in FORMAT.md's `shader_defaults` table.
    pub fn format_name(self) -> &'static str {
        match self {
            ParamType::Scalar => "f32",
            ParamType::Vec3 | ParamType::Colour => "vec3",
        }
    }
}

/// One parameter's value. A scalar is stored in `.0[0]`.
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

/// One row of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// The uniform's name: FORMAT.md's `shader_defaults` key, the WGSL `FurParams` field.
    pub name: &'static str,
    pub ty: ParamType,
    /// The value of [`ShaderDefaults::default`], what a reader uses when a file lacks it.
    pub default: ParamValue,
    /// When set, the bake records `per_length * length` instead of [`Param::default`]
    /// (FORMAT.md's `0.3 * length`): the parameter is in scene units and scales with the fur.
    pub per_length: Option<f32>,
    /// The range an editor offers (a slider); values outside it stay legal.
    pub range: (f32, f32),
    /// Its unit, or `""` when it has none.
    pub unit: &'static str,
    /// What it does, in one line (FORMAT.md's "technique parameter" column).
    pub meaning: &'static str,
    /// The row came after files were baked without it: a reader takes [`Param::default`]
    /// when a file lacks the key (FORMAT.md "Reading files without the newer parameters").
    /// A row without it is required.
    pub optional: bool,
}

const fn scalar(
    name: &'static str,
    default: f32,
    range: (f32, f32),
    unit: &'static str,
    meaning: &'static str,
) -> Param {
    Param {
        name,
        ty: ParamType::Scalar,
        default: ParamValue::Scalar(default),
        per_length: None,
        range,
        unit,
        meaning,
        optional: false,
    }
}

const fn vec3(
    name: &'static str,
    ty: ParamType,
    default: [f32; 3],
    range: (f32, f32),
    meaning: &'static str,
) -> Param {
    Param {
        name,
        ty,
        default: ParamValue::Vec3(default),
        per_length: None,
        range,
        unit: "",
        meaning,
        optional: false,
    }
}

/// The bake's default `gravity_force`: this times the fur length (FORMAT.md `0.3 * length`).
pub const GRAVITY_PER_LENGTH: f32 = 0.3;
/// The bake's default `movement_scale`: this times the fur length (FORMAT.md `0.5 * length`).
pub const MOVEMENT_PER_LENGTH: f32 = 0.5;

/// A row the bake records as `k × length` (its `default` is then the fallback without a length).
const fn per_length(k: f32, p: Param) -> Param {
    Param {
        per_length: Some(k),
        ..p
    }
}

/// A row added without a format version change: a file without it reads its default, and the
/// writer leaves it out at its default (FORMAT.md "Reading files without the newer parameters").
const fn optional(p: Param) -> Param {
    Param {
        optional: true,
        ..p
    }
}

/// Every runtime parameter, in FORMAT.md's order (the order `shader_defaults` is written in):
/// (name, default, range, unit, meaning), one row each.
#[rustfmt::skip]
pub const PARAMS: [Param; 17] = [
    scalar("density", 1.0, (0.05, 4.0), "", "fur density `d` in the alpha fit"),
    per_length(GRAVITY_PER_LENGTH, scalar("gravity_force", 0.0, (-0.2, 0.2), "scene units", "gravity `g` (scene units at the tips)")),
    per_length(MOVEMENT_PER_LENGTH, scalar("movement_scale", 0.0, (0.0, 0.5), "scene units per (unit/s)", "scales the velocity into the movement offset `m`")),
    vec3("movement_flip", ParamType::Vec3, [1.0, 1.0, 1.0], (-1.0, 1.0), "flip x / y / z (each ±1)"),
    scalar("sss_distortion", 0.5, (0.0, 2.0), "", "back SSS distortion"),
    scalar("sss_intensity", 0.6, (0.0, 2.0), "", "SSS intensity"),
    vec3("shadow_colour", ParamType::Colour, [0.13, 0.13, 0.13], (0.0, 1.0), "shadow colour: grey, so the root shadow darkens without changing hue"),
    scalar("shadow_range", 1.0, (0.0, 2.0), "", "shadow range"),
    vec3("base_colour", ParamType::Colour, [0.8, 0.5, 0.3], (0.0, 1.0), "base colour (linear): the fur of skins without a material, or `--fur-colour`"),
    scalar("specular_strength", 0.3, (0.0, 1.0), "", "hair specular weight"),
    scalar("specular_shift", 0.1, (-1.0, 1.0), "", "hair specular shift along the tangent"),
    scalar("roughness", 0.6, (0.05, 1.0), "", "skin / hair roughness"),
    // Wind and growth (docs/technique.md "Wind" and "Growth"): the defaults leave the fur
    // still and at full length, as files from before these rows show it.
    optional(vec3("wind_direction", ParamType::Vec3, [1.0, 0.0, 0.0], (-1.0, 1.0), "world direction the wind blows towards (its length scales the strength)")),
    optional(scalar("wind_strength", 0.0, (0.0, 0.2), "scene units", "wind `w` (scene units at the tips in a full gust)")),
    optional(scalar("wind_gust_hz", 0.5, (0.0, 4.0), "Hz", "gust frequency: how fast the wind and its turbulence change (0: steady)")),
    optional(scalar("wind_turbulence_scale", 0.0, (0.0, 2.0), "scene units", "size of the turbulence eddies (0: the same wind everywhere)")),
    optional(scalar("growth", 1.0, (0.0, 1.0), "", "visible fraction of the fur length (0: bare skin, 1: full length)")),
];

/// The row of a name, or `None` when no parameter has it.
pub fn param(name: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.name == name)
}

/// Every name, comma-separated (for error messages).
pub fn names() -> String {
    PARAMS.map(|p| p.name).join(", ")
}

/// Every runtime parameter's value, one field per row of [`PARAMS`] (FORMAT.md
/// `shader_defaults`). Its `Default` is the table's defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaderDefaults {
    pub density: f32,
    pub gravity_force: f32,
    pub movement_scale: f32,
    pub movement_flip: [f32; 3],
    pub sss_distortion: f32,
    pub sss_intensity: f32,
    pub shadow_colour: [f32; 3],
    pub shadow_range: f32,
    pub base_colour: [f32; 3],
    pub specular_strength: f32,
    pub specular_shift: f32,
    pub roughness: f32,
    pub wind_direction: [f32; 3],
    pub wind_strength: f32,
    pub wind_gust_hz: f32,
    pub wind_turbulence_scale: f32,
    pub growth: f32,
}

/// A field of [`ShaderDefaults`], found by name.
pub enum Slot<'a> {
    Scalar(&'a mut f32),
    Vec3(&'a mut [f32; 3]),
}

impl Default for ShaderDefaults {
    fn default() -> Self {
        let mut d = ShaderDefaults {
            density: 0.0,
            gravity_force: 0.0,
            movement_scale: 0.0,
            movement_flip: [0.0; 3],
            sss_distortion: 0.0,
            sss_intensity: 0.0,
            shadow_colour: [0.0; 3],
            shadow_range: 0.0,
            base_colour: [0.0; 3],
            specular_strength: 0.0,
            specular_shift: 0.0,
            roughness: 0.0,
            wind_direction: [0.0; 3],
            wind_strength: 0.0,
            wind_gust_hz: 0.0,
            wind_turbulence_scale: 0.0,
            growth: 0.0,
        };
        for p in &PARAMS {
            d.set(p.name, p.default).expect("every row names a field");
        }
        d
    }
}

impl ShaderDefaults {
    /// The field a name stands for: the only place that maps names to fields.
    pub fn slot(&mut self, name: &str) -> Option<Slot<'_>> {
        Some(match name {
            "density" => Slot::Scalar(&mut self.density),
            "gravity_force" => Slot::Scalar(&mut self.gravity_force),
            "movement_scale" => Slot::Scalar(&mut self.movement_scale),
            "movement_flip" => Slot::Vec3(&mut self.movement_flip),
            "sss_distortion" => Slot::Scalar(&mut self.sss_distortion),
            "sss_intensity" => Slot::Scalar(&mut self.sss_intensity),
            "shadow_colour" => Slot::Vec3(&mut self.shadow_colour),
            "shadow_range" => Slot::Scalar(&mut self.shadow_range),
            "base_colour" => Slot::Vec3(&mut self.base_colour),
            "specular_strength" => Slot::Scalar(&mut self.specular_strength),
            "specular_shift" => Slot::Scalar(&mut self.specular_shift),
            "roughness" => Slot::Scalar(&mut self.roughness),
            "wind_direction" => Slot::Vec3(&mut self.wind_direction),
            "wind_strength" => Slot::Scalar(&mut self.wind_strength),
            "wind_gust_hz" => Slot::Scalar(&mut self.wind_gust_hz),
            "wind_turbulence_scale" => Slot::Scalar(&mut self.wind_turbulence_scale),
            "growth" => Slot::Scalar(&mut self.growth),
            _ => return None,
        })
    }

    /// The value of a parameter by name.
    pub fn get(&self, name: &str) -> Option<ParamValue> {
        let mut copy = *self;
        Some(match copy.slot(name)? {
            Slot::Scalar(x) => ParamValue::Scalar(*x),
            Slot::Vec3(v) => ParamValue::Vec3(*v),
        })
    }

    /// Sets a parameter by name. Errors name the parameter: unknown, or a scalar given for a
    /// vec3 (or the reverse).
    pub fn set(&mut self, name: &str, value: ParamValue) -> Result<(), String> {
        match (self.slot(name), value) {
            (None, _) => Err(format!(
                "unknown shader parameter `{name}` (known: {})",
                names()
            )),
            (Some(Slot::Scalar(x)), ParamValue::Scalar(v)) => {
                *x = v;
                Ok(())
            }
            (Some(Slot::Vec3(x)), ParamValue::Vec3(v)) => {
                *x = v;
                Ok(())
            }
            (Some(Slot::Scalar(_)), _) => Err(format!("`{name}` is a number, not a vec3")),
            (Some(Slot::Vec3(_)), _) => Err(format!("`{name}` is a vec3 (x,y,z)")),
        }
    }

    /// Sets a parameter from text: `0.5` for a scalar, `x,y,z` for a vec3 (the `--set`
    /// syntax). Errors say what is wrong with the text, without the name.
    pub fn set_str(&mut self, name: &str, text: &str) -> Result<(), SetError> {
        let row = param(name).ok_or(SetError::Unknown)?;
        let number = |s: &str| -> Result<f32, SetError> {
            let x: f32 = s
                .trim()
                .parse()
                .map_err(|_| SetError::Bad(format!("`{s}` is not a number")))?;
            if !x.is_finite() {
                return Err(SetError::Bad(format!("`{s}` is not finite")));
            }
            Ok(x)
        };
        let value = if row.ty.is_vec3() {
            let parts: Vec<&str> = text.split(',').collect();
            if parts.len() != 3 {
                return Err(SetError::Bad(format!(
                    "`{text}` is not a vec3; write it as x,y,z"
                )));
            }
            ParamValue::Vec3([number(parts[0])?, number(parts[1])?, number(parts[2])?])
        } else {
            ParamValue::Scalar(number(text)?)
        };
        self.set(name, value).map_err(SetError::Bad)
    }
}

/// Why [`ShaderDefaults::set_str`] refused a value.
#[derive(Debug, Clone, PartialEq)]
pub enum SetError {
    /// No parameter has the name ([`names`] lists them).
    Unknown,
    /// The text is not a value of the parameter's type.
    Bad(String),
}

/// The value the bake records for a parameter when it is not given: `per_length * length` for
/// a length-scaled one, the table's default otherwise.
pub fn baked_default(p: &Param, length: f32) -> ParamValue {
    match p.per_length {
        Some(k) => ParamValue::Scalar(k * length),
        None => p.default,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_names_one_field_of_its_type_and_every_field_has_a_row() {
        let mut d = ShaderDefaults::default();
        let mut components = 0;
        for p in &PARAMS {
            match d.slot(p.name) {
                Some(Slot::Scalar(_)) => assert_eq!(p.ty, ParamType::Scalar, "{}", p.name),
                Some(Slot::Vec3(_)) => assert!(p.ty.is_vec3(), "{}", p.name),
                None => panic!("{} has no field", p.name),
            }
            assert_eq!(d.get(p.name), Some(p.default), "{}", p.name);
            components += if p.ty.is_vec3() { 3 } else { 1 };
            assert!(p.range.0 < p.range.1, "{}", p.name);
            assert!(!p.meaning.is_empty());
        }
        // A field without a row would make the struct larger than the table's components.
        assert_eq!(std::mem::size_of::<ShaderDefaults>(), components * 4);
        let mut names: Vec<_> = PARAMS.iter().map(|p| p.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), PARAMS.len(), "no name twice");
    }

    #[test]
    fn set_by_name_and_text_with_clear_errors() {
        let mut d = ShaderDefaults::default();
        d.set_str("base_colour", "0.25, 0.5,0.75").unwrap();
        assert_eq!(d.base_colour, [0.25, 0.5, 0.75]);
        d.set_str("density", " 2.5").unwrap();
        assert_eq!(d.density, 2.5);
        assert_eq!(d.set_str("gravity", "1"), Err(SetError::Unknown));
        let bad = |r| match r {
            Err(SetError::Bad(m)) => m,
            other => panic!("{other:?}"),
        };
        assert!(bad(d.set_str("base_colour", "1,2")).contains("x,y,z"));
        assert!(bad(d.set_str("density", "abc")).contains("not a number"));
        assert!(bad(d.set_str("density", "inf")).contains("not finite"));
        let e = d.set("gravity", ParamValue::Scalar(1.0)).unwrap_err();
        assert!(e.contains("gravity_force"), "lists the known names: {e}");
        assert!(d.set("density", ParamValue::Vec3([1.0; 3])).is_err());
    }

    #[test]
    fn the_bake_scales_gravity_and_movement_with_the_length() {
        let g = param("gravity_force").unwrap();
        assert_eq!(baked_default(g, 2.0), ParamValue::Scalar(0.6));
        let d = param("density").unwrap();
        assert_eq!(baked_default(d, 2.0), d.default);
    }
}
