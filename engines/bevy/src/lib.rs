//! furbake for Bevy: draw baked shell fur (FORMAT.md) with the technique's shader on top of
//! Bevy's PBR lighting.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use furbake_bevy::FurPlugin;
//!
//! App::new()
//!     .add_plugins(DefaultPlugins.set(furbake_bevy::gltf_plugin()))
//!     .add_plugins(FurPlugin)
//!     .add_systems(Startup, |mut commands: Commands, assets: Res<AssetServer>| {
//!         commands.spawn(WorldAssetRoot(assets.load("fox_fur.glb#Scene0")));
//!     })
//!     .run();
//! ```
//!
//! The glTF loader learns the format's attributes from [`gltf_plugin`]; [`FurPlugin`] swaps
//! the material of every `furbake_fur` and `furbake_skin` primitive for a [`FurMaterial`]
//! with the file's `shader_defaults`, which [`FurOverrides`] on the entity or any ancestor
//! can change, and feeds each fur entity's spring-filtered world motion to its shader.

pub mod attributes;
pub mod material;
pub mod motion;
pub mod preview;

use std::sync::Arc;

use bevy::gltf::{GltfMaterialName, GltfMeshExtras, GltfPlugin};
use bevy::prelude::*;
use bevy::shader::Shader;
use furbake_core::{FurExtras, ShaderDefaults};

pub use attributes::{ATTRIBUTE_FUR_DIRECTION, ATTRIBUTE_FUR_LAYER, ATTRIBUTE_FUR_MASK};
pub use material::{FurExtension, FurMaterial, FurUniform};
pub use motion::FurMotion;

/// Material names of the format's two primitives (FORMAT.md "Meshes and primitives").
pub const SKIN_MATERIAL: &str = "furbake_skin";
pub const FUR_MATERIAL: &str = "furbake_fur";

/// Registers the format's custom vertex attributes with a glTF plugin.
pub fn register_attributes(mut plugin: GltfPlugin) -> GltfPlugin {
    for (name, attribute, _) in attributes::CUSTOM_ATTRIBUTES {
        // The gltf crate names a custom semantic without its leading underscore; Bevy's loader
        // looks that name up. Both spellings, so either convention finds it.
        plugin = plugin.add_custom_vertex_attribute(name, attribute);
        plugin = plugin.add_custom_vertex_attribute(name.trim_start_matches('_'), attribute);
    }
    plugin
}

/// Bevy's glTF plugin with the format's attributes: `DefaultPlugins.set(gltf_plugin())`.
pub fn gltf_plugin() -> GltfPlugin {
    register_attributes(GltfPlugin::default())
}

/// Draws furbake files: swaps the fur and skin primitives' materials and drives their motion.
pub struct FurPlugin;

impl Plugin for FurPlugin {
    fn build(&self, app: &mut App) {
        let registered = app.get_added_plugins::<GltfPlugin>().iter().any(|p| {
            attributes::CUSTOM_ATTRIBUTES
                .iter()
                .all(|(name, _, _)| p.custom_vertex_attributes.contains_key(*name))
        });
        assert!(
            registered,
            "furbake_bevy::FurPlugin: the glTF loader does not know furbake's vertex attributes; \
             add the default plugins as DefaultPlugins.set(furbake_bevy::gltf_plugin()) \
             (or pass your GltfPlugin through furbake_bevy::register_attributes) before FurPlugin"
        );
        let mut shaders = app.world_mut().resource_mut::<Assets<Shader>>();
        let _ = shaders.insert(
            &material::FUNCTIONS_SHADER,
            Shader::from_wgsl(
                material::functions_module_source(),
                "furbake/fur_functions.wgsl",
            ),
        );
        let _ = shaders.insert(
            &material::FUR_SHADER,
            Shader::from_wgsl(material::FUR_WGSL, "furbake/fur.wgsl"),
        );
        app.add_plugins(MaterialPlugin::<FurMaterial>::default())
            .add_systems(
                PostUpdate,
                (attach_fur, update_fur)
                    .chain()
                    .after(TransformSystems::Propagate),
            );
    }
}

/// What the user may change per entity: the technique's parameters (FORMAT.md
/// `shader_defaults`, defaulted from the file) and how the fur is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct FurSettings {
    pub params: ShaderDefaults,
    /// Draw the fins near silhouettes (files baked with `--fins`).
    pub fins: bool,
    /// Exponent k of the fin weight (1 - |V.N|)^k.
    pub fin_power: f32,
    /// Bend strands about their roots instead of adding the offset (which stretches them).
    pub length_preserving: bool,
    /// Coverage below which a fur fragment casts no shadow.
    pub shadow_cutoff: f32,
    /// World-space gravity direction.
    pub down: Vec3,
}

impl FurSettings {
    pub fn from_file(params: &ShaderDefaults) -> Self {
        FurSettings {
            params: params.clone(),
            fins: true,
            fin_power: 4.0,
            length_preserving: false,
            shadow_cutoff: 0.25,
            down: Vec3::NEG_Y,
        }
    }
}

/// Per-entity overrides of the file's settings, on a fur entity or any ancestor (e.g. the
/// scene root): `FurOverrides::new(|s| s.params.gravity_force = 0.02)`. The nearest one wins.
#[derive(Component, Clone)]
pub struct FurOverrides(pub Arc<dyn Fn(&mut FurSettings) + Send + Sync>);

impl FurOverrides {
    pub fn new(f: impl Fn(&mut FurSettings) + Send + Sync + 'static) -> Self {
        FurOverrides(Arc::new(f))
    }
}

/// Marks a primitive the plugin drives: the file's extras and which primitive it is.
#[derive(Component, Debug, Clone)]
pub struct FurPrimitive {
    pub extras: FurExtras,
    pub is_skin: bool,
}

/// A primitive with a furbake material name whose extras could not be read (logged once).
#[derive(Component, Debug, Clone, Copy)]
pub struct NotFur;

/// Reads the `extras.furbake` object of a glTF mesh's extras.
pub fn parse_extras(json: &str) -> Result<FurExtras, String> {
    let value: serde_json::Value =
        serde_json::from_str(json).map_err(|e| format!("mesh extras are not JSON: {e}"))?;
    let furbake = value
        .get("furbake")
        .ok_or_else(|| "mesh extras have no `furbake` object".to_string())?;
    serde_json::from_value(furbake.clone())
        .map_err(|e| format!("extras.furbake does not match FORMAT.md: {e}"))
}

fn noise_kind_id(kind: &str) -> u32 {
    match kind {
        "strands" => 1,
        _ => 0,
    }
}

type NewPrimitive<'a> = (
    Entity,
    &'a GltfMaterialName,
    Option<&'a GltfMeshExtras>,
    &'a MeshMaterial3d<StandardMaterial>,
    Option<&'a Name>,
);

/// Swaps the StandardMaterial of each new furbake primitive for a FurMaterial.
fn attach_fur(
    mut commands: Commands,
    new: Query<NewPrimitive, (Without<FurPrimitive>, Without<NotFur>)>,
    standard: Res<Assets<StandardMaterial>>,
    mut fur_materials: ResMut<Assets<FurMaterial>>,
) {
    for (entity, material_name, extras, standard_handle, name) in &new {
        let is_skin = match material_name.0.as_str() {
            SKIN_MATERIAL => true,
            FUR_MATERIAL => false,
            _ => continue,
        };
        let describe = || {
            name.map(|n| n.to_string())
                .unwrap_or_else(|| format!("{entity}"))
        };
        let parsed = match extras {
            Some(extras) => parse_extras(&extras.value),
            None => Err("its mesh has no extras".to_string()),
        };
        let extras = match parsed {
            Ok(e) => e,
            Err(message) => {
                // Said once, then left as glTF made it: the stock-viewer fallback still shows.
                error!(
                    "furbake: {} has material `{}` but {message}; drawn with its stock material",
                    describe(),
                    material_name.0
                );
                commands.entity(entity).insert(NotFur);
                continue;
            }
        };
        // The glTF's materials load with the scene; retry next frame if this one is not in yet.
        let Some(base) = standard.get(&standard_handle.0) else {
            continue;
        };
        let uniform = FurUniform::new(
            &extras.shader_defaults,
            extras.length,
            noise_kind_id(&extras.noise_kind),
            is_skin,
        );
        let handle = fur_materials.add(material::fur_material(base.clone(), uniform));
        commands
            .entity(entity)
            .remove::<MeshMaterial3d<StandardMaterial>>()
            .insert((
                MeshMaterial3d(handle),
                FurPrimitive { extras, is_skin },
                FurMotion::default(),
            ));
    }
}

/// The settings of one fur entity: the file's, changed by the nearest FurOverrides.
fn settings_for(
    entity: Entity,
    file: &ShaderDefaults,
    parents: &Query<&ChildOf>,
    overrides: &Query<&FurOverrides>,
) -> FurSettings {
    let mut settings = FurSettings::from_file(file);
    let mut at = Some(entity);
    while let Some(e) = at {
        if let Ok(o) = overrides.get(e) {
            (o.0)(&mut settings);
            break;
        }
        at = parents.get(e).ok().map(|c| c.parent());
    }
    settings
}

/// Each frame: the entity's motion into its spring, and settings + velocity into its uniform.
fn update_fur(
    time: Res<Time>,
    mut fur: Query<(
        Entity,
        &FurPrimitive,
        &mut FurMotion,
        &GlobalTransform,
        &MeshMaterial3d<FurMaterial>,
    )>,
    parents: Query<&ChildOf>,
    overrides: Query<&FurOverrides>,
    mut materials: ResMut<Assets<FurMaterial>>,
) {
    let dt = time.delta_secs();
    for (entity, primitive, mut motion, transform, handle) in &mut fur {
        motion.advance(transform.translation(), dt);
        let s = settings_for(
            entity,
            &primitive.extras.shader_defaults,
            &parents,
            &overrides,
        );
        let mut uniform = FurUniform::new(
            &s.params,
            primitive.extras.length,
            noise_kind_id(&primitive.extras.noise_kind),
            primitive.is_skin,
        );
        uniform.velocity = motion.velocity();
        uniform.down = s.down.normalize_or(Vec3::NEG_Y);
        uniform.fin_mode = s.fins as u32;
        uniform.fin_power = s.fin_power;
        uniform.length_preserving = s.length_preserving as u32;
        uniform.shadow_cutoff = s.shadow_cutoff;
        // Only a real change touches the asset (a touched material is re-uploaded).
        if materials
            .get(&handle.0)
            .is_some_and(|m| m.extension.fur != uniform)
        {
            if let Some(mut m) = materials.get_mut(&handle.0) {
                m.extension.fur = uniform;
            }
        }
    }
}

/// Sets one technique parameter by its FORMAT.md `shader_defaults` name from text (`0.5`, or
/// `x,y,z` for a vec3): the names are ShaderDefaults' own fields, so there is no second list.
pub fn set_param(params: &mut ShaderDefaults, name: &str, value: &str) -> Result<(), String> {
    let mut json = serde_json::to_value(&*params).map_err(|e| e.to_string())?;
    let fields = json
        .as_object_mut()
        .expect("ShaderDefaults serialises to an object");
    let known = || fields_list(params);
    let Some(slot) = fields.get_mut(name) else {
        return Err(format!(
            "unknown shader parameter `{name}` (known: {})",
            known()
        ));
    };
    let numbers: Result<Vec<f64>, _> = value.split(',').map(|s| s.trim().parse::<f64>()).collect();
    let numbers =
        numbers.map_err(|_| format!("`{value}` for `{name}` is not a number (vec3 as x,y,z)"))?;
    if numbers.iter().any(|x| !x.is_finite()) {
        return Err(format!("`{value}` for `{name}` is not finite"));
    }
    *slot = match (slot.is_array(), numbers.as_slice()) {
        (false, [x]) => serde_json::json!(x),
        (true, [x, y, z]) => serde_json::json!([x, y, z]),
        (true, _) => return Err(format!("`{name}` is a vec3: write it as x,y,z")),
        (false, _) => return Err(format!("`{name}` is a number, not `{value}`")),
    };
    *params = serde_json::from_value(json).map_err(|e| e.to_string())?;
    Ok(())
}

fn fields_list(params: &ShaderDefaults) -> String {
    match serde_json::to_value(params) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect::<Vec<_>>().join(", "),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_param_by_format_name() {
        let mut p = ShaderDefaults::default();
        set_param(&mut p, "gravity_force", "0.25").unwrap();
        assert_eq!(p.gravity_force, 0.25);
        set_param(&mut p, "base_colour", "0.1, 0.2,0.3").unwrap();
        assert_eq!(p.base_colour, [0.1, 0.2, 0.3]);
        let e = set_param(&mut p, "gravity", "1").unwrap_err();
        assert!(e.contains("unknown") && e.contains("gravity_force"), "{e}");
        assert!(set_param(&mut p, "base_colour", "1")
            .unwrap_err()
            .contains("x,y,z"));
        assert!(set_param(&mut p, "density", "abc").is_err());
        assert!(set_param(&mut p, "density", "inf").is_err());
    }

    #[test]
    fn extras_parse_from_a_baked_file() {
        let glb = std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../baked/demo_sphere.glb"
        ))
        .unwrap();
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        let doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
        let extras = doc["meshes"][0]["extras"].to_string();
        let e = parse_extras(&extras).unwrap();
        assert!(e.shells > 0 && e.length > 0.0);
        assert!(parse_extras("{}").unwrap_err().contains("no `furbake`"));
        assert!(parse_extras("{\"furbake\": {\"shells\": 1}}")
            .unwrap_err()
            .contains("FORMAT.md"));
    }

    #[test]
    fn wgsl_mirrors_have_the_wgsl_sizes() {
        use bevy::render::render_resource::ShaderType;
        // fur_functions.wgsl FurParams: 80 bytes; fur.wgsl FurUniform: 80 + 4 rows of 16.
        assert_eq!(material::FurParamsUniform::min_size().get(), 80);
        assert_eq!(FurUniform::min_size().get(), 144);
    }
}
