//! A window on a furbake file drawn by FurPlugin: orbit camera, animation playback, motion.
//!
//! view FILE.glb [--animation NAME]
//!
//! Drag: orbit. Wheel: zoom. Space: pause / play the animation. M: move the model round a
//! circle (the fur lags, spring-damped). G / Shift+G: more / less gravity. F: fins on / off.
//! S: shadows on / off. Esc: quit.

use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;
use furbake_bevy::preview::{self, Orbit};
use furbake_bevy::{FurOverrides, FurPlugin, FurPrimitive};

#[derive(Resource)]
struct Viewing {
    file: String,
    animation: Option<String>,
    gltf: Handle<Gltf>,
    root: Option<Entity>,
    framed: bool,
    animated: bool,
    moving: bool,
    phase: f32,
    radius: f32,
    gravity_scale: f32,
    fins: bool,
}

use bevy::gltf::Gltf;

fn main() -> AppExit {
    let mut args = std::env::args().skip(1);
    let mut file = None;
    let mut animation = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--animation" => animation = args.next(),
            s if s.starts_with("--") => {
                eprintln!("view: unknown option {s}\nusage: view FILE.glb [--animation NAME]");
                return AppExit::from_code(2);
            }
            _ => file = Some(a),
        }
    }
    let Some(file) = file else {
        eprintln!("usage: view FILE.glb [--animation NAME]");
        return AppExit::from_code(2);
    };
    let path = match std::fs::canonicalize(&file) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("view: {file}: {e}");
            return AppExit::from_code(2);
        }
    };
    let dir = path.parent().unwrap().to_string_lossy().to_string();
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    App::new()
        .add_plugins(
            DefaultPlugins
                .set(AssetPlugin {
                    file_path: dir,
                    ..default()
                })
                .set(WindowPlugin {
                    primary_window: Some(Window {
                        title: format!("furbake-bevy: {file}"),
                        ..default()
                    }),
                    ..default()
                }),
        )
        .add_plugins(FurPlugin)
        .insert_resource(preview::clear_colour())
        .insert_resource(Viewing {
            file: name,
            animation,
            gltf: Handle::default(),
            root: None,
            framed: false,
            animated: false,
            moving: false,
            phase: 0.0,
            radius: 1.0,
            gravity_scale: 1.0,
            fins: true,
        })
        .add_systems(Startup, setup)
        .add_systems(Update, (load, controls, orbit_camera, move_model))
        .run()
}

fn setup(mut commands: Commands, assets: Res<AssetServer>, mut viewing: ResMut<Viewing>) {
    viewing.gltf = assets.load(viewing.file.clone());
    commands.spawn(preview::camera_bundle(Orbit::framing(Vec3::ZERO, 1.0)));
    commands.spawn(preview::sun_bundle(true));
}

fn overrides(viewing: &Viewing) -> FurOverrides {
    let (g, fins) = (viewing.gravity_scale, viewing.fins);
    FurOverrides::new(move |s| {
        s.params.gravity_force *= g;
        s.fins = fins;
    })
}

#[allow(clippy::too_many_arguments)]
fn load(
    mut commands: Commands,
    mut viewing: ResMut<Viewing>,
    gltfs: Res<Assets<Gltf>>,
    meshes: Res<Assets<Mesh>>,
    fur: Query<(&FurPrimitive, &Mesh3d, &GlobalTransform)>,
    mut graphs: ResMut<Assets<AnimationGraph>>,
    mut players: Query<(Entity, &mut AnimationPlayer)>,
    mut cameras: Query<&mut Orbit>,
) {
    let Some(gltf) = gltfs.get(&viewing.gltf) else {
        return;
    };
    if viewing.root.is_none() {
        let Some(scene) = gltf
            .default_scene
            .clone()
            .or_else(|| gltf.scenes.first().cloned())
        else {
            error!("{}: no scene", viewing.file);
            return;
        };
        let o = overrides(&viewing);
        viewing.root = Some(
            commands
                .spawn((WorldAssetRoot(scene), Transform::default(), o))
                .id(),
        );
        return;
    }
    if !viewing.framed {
        if let Some((centre, radius)) = preview::fur_bounds(
            fur.iter()
                // Loaded without coordinate conversion, the root at the origin: a skinned
                // mesh's bind pose is where it is stored.
                .filter_map(|(_, m, t)| {
                    meshes.get(&m.0).map(|m| (m, *t, GlobalTransform::IDENTITY))
                }),
        ) {
            for mut o in &mut cameras {
                *o = Orbit::framing(centre, radius);
            }
            viewing.radius = radius;
            viewing.framed = true;
        }
    }
    if !viewing.animated && !players.is_empty() {
        viewing.animated = true;
        let clip = match viewing.animation.as_deref() {
            Some(name) => gltf.named_animations.get(name).cloned(),
            None => gltf.animations.first().cloned(),
        };
        match clip {
            Some(clip) => {
                let (graph, node) = AnimationGraph::from_clip(clip);
                let graph = graphs.add(graph);
                for (entity, mut player) in &mut players {
                    player.play(node).repeat();
                    commands
                        .entity(entity)
                        .insert(AnimationGraphHandle(graph.clone()));
                }
            }
            None => warn!("{}: no animation {:?}", viewing.file, viewing.animation),
        }
    }
}

fn controls(
    keys: Res<ButtonInput<KeyCode>>,
    mut viewing: ResMut<Viewing>,
    mut commands: Commands,
    mut players: Query<&mut AnimationPlayer>,
    mut lights: Query<&mut DirectionalLight>,
    mut exit: MessageWriter<AppExit>,
) {
    if keys.just_pressed(KeyCode::Escape) {
        exit.write(AppExit::Success);
    }
    if keys.just_pressed(KeyCode::Space) {
        for mut p in &mut players {
            if p.all_paused() {
                p.resume_all();
            } else {
                p.pause_all();
            }
        }
    }
    if keys.just_pressed(KeyCode::KeyM) {
        viewing.moving = !viewing.moving;
    }
    if keys.just_pressed(KeyCode::KeyS) {
        for mut l in &mut lights {
            l.shadow_maps_enabled = !l.shadow_maps_enabled;
        }
    }
    let shift = keys.pressed(KeyCode::ShiftLeft) || keys.pressed(KeyCode::ShiftRight);
    let mut changed = false;
    if keys.just_pressed(KeyCode::KeyG) {
        viewing.gravity_scale = if shift {
            (viewing.gravity_scale - 1.0).max(0.0)
        } else {
            viewing.gravity_scale + 1.0
        };
        info!("gravity x{}", viewing.gravity_scale);
        changed = true;
    }
    if keys.just_pressed(KeyCode::KeyF) {
        viewing.fins = !viewing.fins;
        changed = true;
    }
    if changed {
        if let Some(root) = viewing.root {
            commands.entity(root).insert(overrides(&viewing));
        }
    }
}

fn orbit_camera(
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    mut cameras: Query<(&mut Orbit, &mut Transform, &mut Projection)>,
) {
    for (mut o, mut t, mut p) in &mut cameras {
        if buttons.pressed(MouseButton::Left) {
            o.orbit(motion.delta.x, motion.delta.y);
        }
        if scroll.delta.y != 0.0 {
            o.zoom(scroll.delta.y);
        }
        *t = o.transform();
        *p = o.projection();
    }
}

/// M: the model runs round a circle of half its radius, one turn every 4 s (the viewer's
/// `--motion orbit`); the plugin measures the motion and the fur lags behind it.
fn move_model(time: Res<Time>, mut viewing: ResMut<Viewing>, mut roots: Query<&mut Transform>) {
    let Some(root) = viewing.root else {
        return;
    };
    if viewing.moving {
        viewing.phase += time.delta_secs() * std::f32::consts::TAU / 4.0;
    }
    let r = 0.5 * viewing.radius;
    if let Ok(mut t) = roots.get_mut(root) {
        let (s, c) = viewing.phase.sin_cos();
        t.translation = Vec3::new(r * c - r, 0.0, r * s);
    }
}
