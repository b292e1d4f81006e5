//! furbake for Bevy: draw baked shell fur (FORMAT.md version 2) with the technique's shader
//! on top of Bevy's PBR lighting.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use furbake_bevy::FurPlugin;
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, FurPlugin))
//!     .add_systems(Startup, |mut commands: Commands, assets: Res<AssetServer>| {
//!         commands.spawn(WorldAssetRoot(assets.load("fox_fur.glb#Scene0")));
//!     })
//!     .run();
//! ```
//!
//! Bevy's glTF loader loads the file as any glTF (skins, materials, textures, skins,
//! animations); [`FurPlugin`] hooks into it to build each fur primitive's mesh from the
//! format's attributes (`load.rs`), then gives each fur a [`FurMaterial`] with the file's
//! `shader_defaults` and its skin material's colour. [`FurOverrides`] on the entity or any
//! ancestor changes the parameters; each fur entity's spring-filtered world motion drives its
//! lag.

pub mod attributes;
pub mod load;
pub mod loader;
pub mod lod;
pub mod material;
mod morph;
pub mod motion;
pub mod preview;

use std::sync::Arc;

use bevy::gltf::extensions::GltfExtensionHandlers;
use bevy::gltf::GltfMeshExtras;
use bevy::gltf::GltfPlugin;
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::render_resource::TextureFormat;
use bevy::render::{Render, RenderApp, RenderSystems};
use bevy::shader::Shader;
use furbake_core::{FurExtras, ShaderDefaults};

pub use load::{FurPrimitive, FurbakeInstance, FurbakePart};
pub use lod::{FurLevels, FurbakeLods};
pub use material::{FurExtension, FurMaterial, FurUniform, SkinExtension, SkinMaterial};
pub use motion::FurMotion;

/// Draws furbake files: builds the fur meshes as Bevy loads a glTF, gives each fur its
/// material and drives its motion. Add it after `DefaultPlugins` (it needs the glTF plugin).
pub struct FurPlugin;

impl Plugin for FurPlugin {
    fn build(&self, app: &mut App) {
        let gltf = app.get_added_plugins::<GltfPlugin>();
        let Some(gltf) = gltf.first() else {
            panic!(
                "furbake_bevy::FurPlugin needs Bevy's glTF loader: add DefaultPlugins (or \
                 GltfPlugin) before FurPlugin"
            );
        };
        let extension = load::FurGltfExtension::new(gltf.convert_coordinates.rotate_meshes);
        app.world_mut()
            .resource_mut::<GltfExtensionHandlers>()
            .0
            .write_blocking()
            .push(Box::new(extension));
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
        let _ = shaders.insert(
            &material::SKIN_SHADER,
            Shader::from_wgsl(material::SKIN_WGSL, "furbake/skin.wgsl"),
        );
        app.add_plugins(MaterialPlugin::<FurMaterial>::default())
            .add_plugins(MaterialPlugin::<SkinMaterial>::default())
            .init_resource::<LinearNoise>()
            .add_systems(
                PostUpdate,
                (attach_fur, lod::choose_levels, update_fur)
                    .chain()
                    .after(TransformSystems::Propagate),
            );
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app.add_systems(
                Render,
                morph::reextract_morphed_instances
                    .in_set(RenderSystems::PrepareMeshes)
                    .after(bevy::pbr::collect_meshes_for_gpu_building),
            );
        }
    }

    /// After `GltfPlugin::finish` (plugins finish in the order they were added): the plugin's
    /// loader (`loader.rs`) wraps a `GltfLoader` built as Bevy builds its own, and, registered
    /// after it, is the one Bevy picks for `.glb` and `.gltf`.
    fn finish(&self, app: &mut App) {
        use bevy::gltf::{DefaultGltfImageSampler, GltfLoader};
        use bevy::image::{CompressedImageFormatSupport, CompressedImageFormats};
        let gltf = app.get_added_plugins::<GltfPlugin>();
        let Some(gltf) = gltf.first() else {
            return; // build() said it.
        };
        let world = app.world();
        let loader = GltfLoader {
            supported_compressed_formats: world
                .get_resource::<CompressedImageFormatSupport>()
                .map_or(CompressedImageFormats::NONE, |r| r.0),
            custom_vertex_attributes: gltf.custom_vertex_attributes.clone(),
            default_sampler: match world.get_resource::<DefaultGltfImageSampler>() {
                Some(s) => s.get_internal(),
                None => DefaultGltfImageSampler::new(&gltf.default_sampler).get_internal(),
            },
            default_convert_coordinates: gltf.convert_coordinates,
            extensions: world.resource::<GltfExtensionHandlers>().0.clone(),
            default_skinned_mesh_bounds_policy: gltf.skinned_mesh_bounds_policy,
        };
        app.register_asset_loader(loader::FurGltfLoader { gltf: loader });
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
    /// A fixed wind clock (s) instead of the app's elapsed time (stills, tests).
    pub time: Option<f32>,
}

impl FurSettings {
    pub fn from_file(params: &ShaderDefaults) -> Self {
        FurSettings {
            params: *params,
            fins: true,
            fin_power: furbake_technique::constants::DEFAULT_FIN_POWER,
            length_preserving: false,
            shadow_cutoff: furbake_technique::constants::SHADOW_COVERAGE_CUTOFF,
            down: Vec3::NEG_Y,
            time: None,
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

/// A furbake mesh's primitive the plugin leaves as Bevy loaded it (a skin, or a fur it
/// cannot draw, logged).
#[derive(Component, Debug, Clone, Copy)]
pub struct NotFur;

/// On a fur entity: the skin it grows on (whose material follows the fur's settings).
#[derive(Component, Debug, Clone, Copy)]
pub struct FurOf {
    pub skin: Entity,
}

/// Each noise texture's linear copy (several furs of a file share one noise).
#[derive(Resource, Default)]
struct LinearNoise(HashMap<AssetId<Image>, Handle<Image>>);

type NewFur<'a> = (
    Entity,
    &'a FurbakePart,
    &'a GltfMeshExtras,
    &'a MeshMaterial3d<StandardMaterial>,
    &'a ChildOf,
    (&'a Mesh3d, Option<&'a FurbakeLods>),
);

/// Gives each new fur primitive its FurMaterial: the noise from its own glTF material, the
/// colour from its skin's (the sibling primitive `record.skin` of the same mesh), and its
/// levels of detail their meshes.
#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource it uses
fn attach_fur(
    mut commands: Commands,
    new: Query<NewFur, (Without<FurPrimitive>, Without<NotFur>)>,
    parts: Query<(&FurbakePart, &MeshMaterial3d<StandardMaterial>)>,
    children: Query<&Children>,
    standard: Res<Assets<StandardMaterial>>,
    mut images: ResMut<Assets<Image>>,
    mut linear: ResMut<LinearNoise>,
    mut fur_materials: ResMut<Assets<FurMaterial>>,
    mut skin_materials: ResMut<Assets<SkinMaterial>>,
    mut meshes: ResMut<Assets<Mesh>>,
) {
    for (entity, part, extras, standard_handle, parent, (mesh, lods)) in &new {
        // Errors were said when the file loaded (load.rs).
        let fur = FurExtras::from_extras_json(&extras.value)
            .ok()
            .flatten()
            .and_then(|e| load::record_in(e, part.primitive).ok().flatten());
        let Some(fur) = fur else {
            // A skin, or a primitive furbake did not bake: Bevy draws it as it is.
            commands.entity(entity).insert(NotFur);
            continue;
        };
        // The glTF's materials and images load with the scene; retry next frame until in.
        let Some(base) = standard.get(&standard_handle.0) else {
            continue;
        };
        let skin = children
            .get(parent.parent())
            .into_iter()
            .flat_map(|c| c.iter())
            .filter_map(|e| parts.get(e).ok().map(|(p, m)| (e, p, m)))
            .find(|(_, p, _)| p.mesh == part.mesh && p.primitive == fur.record.skin as usize)
            .and_then(|(e, _, m)| standard.get(&m.0).map(|m| (e, m)));
        let Some((skin_entity, skin)) = skin else {
            continue;
        };
        let Some(noise) = base.base_color_texture.as_ref() else {
            error!("furbake: {entity}: the fur material has no noise texture; drawn as glTF");
            commands.entity(entity).insert(NotFur);
            continue;
        };
        let noise = match linear.0.get(&noise.id()) {
            Some(h) => h.clone(),
            None => {
                let Some(image) = images.get(noise) else {
                    continue;
                };
                let mut data = image.clone();
                // The noise is data, not colour: sampled as stored.
                data.texture_descriptor.format = match data.texture_descriptor.format {
                    TextureFormat::Rgba8UnormSrgb => TextureFormat::Rgba8Unorm,
                    other => other.remove_srgb_suffix(),
                };
                let id = noise.id();
                let handle = images.add(data);
                linear.0.insert(id, handle.clone());
                handle
            }
        };
        let mut uniform =
            FurUniform::new(&fur.extras, &fur.extras.shader_defaults, fur.record.length);
        uniform.colour_factor = Vec4::from_array(skin.base_color.to_linear().to_f32_array());
        let material = material::fur_material(
            base.clone(),
            uniform,
            noise,
            skin.base_color_texture.clone(),
        );
        let handle = fur_materials.add(material);
        let skin_material = skin_materials.add(SkinMaterial {
            base: skin.clone(),
            extension: SkinExtension {
                skin: (&fur.extras.shader_defaults).into(),
            },
        });
        commands
            .entity(skin_entity)
            .remove::<MeshMaterial3d<StandardMaterial>>()
            .insert(MeshMaterial3d(skin_material));
        commands
            .entity(entity)
            .remove::<MeshMaterial3d<StandardMaterial>>()
            .insert((
                MeshMaterial3d(handle),
                FurOf { skin: skin_entity },
                FurMotion::default(),
            ));
        match lods.map(|l| lod::levels_of(&mesh.0, &fur, l, &mut meshes)) {
            Some(Ok(Some(levels))) => {
                commands.entity(entity).insert(levels);
            }
            Some(Err(e)) => error!("furbake: {entity}: {e}; drawn at level 0 only"),
            _ => {}
        }
        commands.entity(entity).insert(fur);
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

/// A fur entity as `update_fur` reads it.
type FurEntity<'a> = (
    Entity,
    &'a FurPrimitive,
    &'a mut FurMotion,
    &'a GlobalTransform,
    &'a MeshMaterial3d<FurMaterial>,
    &'a FurOf,
    Option<&'a FurLevels>,
);

/// Each frame: the entity's motion into its spring, and settings + velocity (and the level
/// drawn) into its uniform.
fn update_fur(
    time: Res<Time>,
    mut fur: Query<FurEntity>,
    parents: Query<&ChildOf>,
    overrides: Query<&FurOverrides>,
    skins: Query<&MeshMaterial3d<SkinMaterial>>,
    mut materials: ResMut<Assets<FurMaterial>>,
    mut skin_materials: ResMut<Assets<SkinMaterial>>,
) {
    let dt = time.delta_secs();
    for (entity, primitive, mut motion, transform, handle, of, levels) in &mut fur {
        motion.advance(transform.translation(), dt);
        let s = settings_for(
            entity,
            &primitive.extras.shader_defaults,
            &parents,
            &overrides,
        );
        let Some(current) = materials.get(&handle.0).map(|m| m.extension.fur) else {
            continue;
        };
        // The level drawn: its shells (each has its slab's opacity) and density.
        let (shells, density_factor) =
            levels.map_or((primitive.extras.shells, 1.0), FurLevels::drawn);
        let mut params = s.params;
        params.density *= density_factor;
        let mut uniform = FurUniform::new(&primitive.extras, &params, primitive.record.length);
        uniform.shells = shells as f32;
        uniform.colour_factor = current.colour_factor;
        uniform.velocity = motion.velocity();
        uniform.down = s.down.normalize_or(Vec3::NEG_Y);
        uniform.fin_mode = if s.fins {
            furbake_technique::constants::fin_mode::ON
        } else {
            furbake_technique::constants::fin_mode::OFF
        };
        uniform.fin_power = s.fin_power;
        uniform.length_preserving = s.length_preserving as u32;
        uniform.shadow_cutoff = s.shadow_cutoff;
        uniform.time = match s.time {
            Some(t) => t,
            None if s.params.wind_strength != 0.0 => time.elapsed_secs(),
            None => 0.0,
        };
        // Only a real change touches the asset (a touched material is re-uploaded).
        if current != uniform {
            if let Some(mut m) = materials.get_mut(&handle.0) {
                m.extension.fur = uniform;
            }
        }
        let skin_uniform = material::SkinUniform::from(&s.params);
        if let Ok(skin) = skins.get(of.skin) {
            if skin_materials
                .get(&skin.0)
                .is_some_and(|m| m.extension.skin != skin_uniform)
            {
                if let Some(mut m) = skin_materials.get_mut(&skin.0) {
                    m.extension.skin = skin_uniform;
                }
            }
        }
    }
}

/// Sets one technique parameter by its FORMAT.md `shader_defaults` name from text (`0.5`, or
/// `x,y,z` for a vec3): the names are the technique's table, so there is no second list.
pub fn set_param(params: &mut ShaderDefaults, name: &str, value: &str) -> Result<(), String> {
    use furbake_technique::params::{names, SetError};
    params.set_str(name, value).map_err(|e| match e {
        SetError::Unknown => format!("unknown shader parameter `{name}` (known: {})", names()),
        SetError::Bad(m) => format!("`{name}`: {m}"),
    })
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
        let e = furbake_core::FurExtras::from_extras_json(&extras)
            .unwrap()
            .unwrap();
        assert!(e.shells > 0 && e.length > 0.0);
        assert!(
            matches!(e.primitives, furbake_core::format::Primitives::List(ref l) if !l.is_empty())
        );
    }

    #[test]
    fn wgsl_mirrors_have_the_wgsl_sizes() {
        use bevy::render::render_resource::ShaderType;
        // fur_functions.wgsl FurParams: 112 bytes; fur.wgsl FurUniform: 112 + 5 rows of 16.
        assert_eq!(
            std::mem::size_of::<furbake_technique::gpu::FurParamsGpu>(),
            112
        );
        assert_eq!(FurUniform::min_size().get(), 192);
    }
}
