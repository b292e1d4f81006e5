//! Renders a furbake file with FurPlugin offscreen (no window, no display: lavapipe works) and
//! writes a PNG, with the camera convention of `furbake view --screenshot`.
//!
//! screenshot FILE.glb OUT.png [--size WxH] [--camera AZ,EL[,DIST]] [--time T]
//!            [--animation NAME|none] [--set NAME=VALUE]... [--velocity X,Y,Z] [--shadows]
//!            [--report REPORT.json] [--convert-coordinates scene|meshes|both]
//!
//! `--report` writes what was drawn: per fur primitive, its draw calls in the transparent
//! pass and its index count (the tests check "one draw call per fur primitive").
//! `--convert-coordinates` loads the file with Bevy's glTF coordinate conversion
//! (`GltfConvertCoordinates`: `scene` turns the scene entity, `meshes` the mesh data, `both`).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bevy::app::{AppExit, ScheduleRunnerPlugin};
use bevy::asset::AssetPlugin;
use bevy::camera::RenderTarget;
use bevy::core_pipeline::core_3d::Transparent3d;
use bevy::gltf::convert_coordinates::GltfConvertCoordinates;
use bevy::gltf::{Gltf, GltfLoaderSettings};
use bevy::prelude::*;
use bevy::render::render_phase::{PhaseItem, ViewSortedRenderPhases};
use bevy::render::render_resource::{PipelineCache, TextureFormat, TextureUsages};
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::render::{Render, RenderApp, RenderSystems};
use bevy::time::TimeUpdateStrategy;
use bevy::window::ExitCondition;
use bevy::winit::WinitPlugin;
use furbake_bevy::preview::{self, Orbit};
use furbake_bevy::{FurMotion, FurOverrides, FurPlugin, FurPrimitive, FurbakePart, NotFur};

#[derive(Debug, Clone, Resource)]
struct Args {
    file: PathBuf,
    out: PathBuf,
    size: (u32, u32),
    camera: Option<(f32, f32, Option<f32>)>,
    time: f32,
    animation: Option<String>,
    set: Vec<(String, String)>,
    velocity: Option<Vec3>,
    shadows: bool,
    report: Option<PathBuf>,
    convert: Option<GltfConvertCoordinates>,
}

fn usage() -> &'static str {
    "usage: screenshot FILE.glb OUT.png [--size WxH] [--camera AZ,EL[,DIST]] [--time T] \
     [--animation NAME|none] [--set NAME=VALUE]... [--velocity X,Y,Z] [--shadows] [--report FILE.json] \
     [--convert-coordinates scene|meshes|both]"
}

fn numbers(s: &str, what: &str) -> Result<Vec<f32>, String> {
    s.split(',')
        .map(|x| {
            x.trim()
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{what}: `{s}` is not a list of numbers"))
        })
        .collect()
}

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut positional = Vec::new();
    let mut a = Args {
        file: PathBuf::new(),
        out: PathBuf::new(),
        size: (1024, 768),
        camera: None,
        time: 0.0,
        animation: None,
        set: Vec::new(),
        velocity: None,
        shadows: false,
        report: None,
        convert: None,
    };
    while let Some(arg) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .ok_or_else(|| format!("{name} needs a value\n{}", usage()))
        };
        match arg.as_str() {
            "--size" => {
                let v = value("--size")?;
                let (w, h) = v
                    .split_once('x')
                    .ok_or_else(|| format!("--size: `{v}` is not WxH"))?;
                let (w, h) = (w.parse::<u32>(), h.parse::<u32>());
                match (w, h) {
                    (Ok(w), Ok(h)) if (1..=8192).contains(&w) && (1..=8192).contains(&h) => {
                        a.size = (w, h)
                    }
                    _ => return Err(format!("--size: `{v}` is not WxH within 1..=8192")),
                }
            }
            "--camera" => {
                let v = numbers(&value("--camera")?, "--camera")?;
                a.camera = match v.as_slice() {
                    [az, el] => Some((*az, *el, None)),
                    [az, el, d] if *d > 0.0 => Some((*az, *el, Some(*d))),
                    _ => return Err("--camera: write AZ,EL or AZ,EL,DIST (DIST > 0)".into()),
                };
            }
            "--time" => {
                let v = numbers(&value("--time")?, "--time")?;
                a.time = match v.as_slice() {
                    [t] if *t >= 0.0 => *t,
                    _ => return Err("--time: one number >= 0".into()),
                };
            }
            "--animation" => a.animation = Some(value("--animation")?),
            "--set" => {
                let v = value("--set")?;
                let (n, x) = v
                    .split_once('=')
                    .ok_or_else(|| format!("--set: `{v}` is not NAME=VALUE"))?;
                a.set.push((n.trim().to_string(), x.to_string()));
            }
            "--velocity" => {
                let v = numbers(&value("--velocity")?, "--velocity")?;
                a.velocity = match v.as_slice() {
                    [x, y, z] => Some(Vec3::new(*x, *y, *z)),
                    _ => return Err("--velocity: write X,Y,Z".into()),
                };
            }
            "--shadows" => a.shadows = true,
            "--report" => a.report = Some(PathBuf::from(value("--report")?)),
            "--convert-coordinates" => {
                let v = value("--convert-coordinates")?;
                let (scene, meshes) = match v.as_str() {
                    "scene" => (true, false),
                    "meshes" => (false, true),
                    "both" => (true, true),
                    _ => {
                        return Err(format!(
                            "--convert-coordinates: `{v}` is not scene, meshes or both"
                        ))
                    }
                };
                a.convert = Some(GltfConvertCoordinates {
                    rotate_scene_entity: scene,
                    rotate_meshes: meshes,
                });
            }
            "-h" | "--help" => return Err(usage().into()),
            s if s.starts_with("--") => return Err(format!("unknown option {s}\n{}", usage())),
            _ => positional.push(PathBuf::from(arg)),
        }
    }
    let [file, out] = <[PathBuf; 2]>::try_from(positional).map_err(|_| usage().to_string())?;
    if !file.is_file() {
        return Err(format!("{}: no such file", file.display()));
    }
    if out
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        != Some("png".into())
    {
        return Err(format!("{}: the output must be a .png", out.display()));
    }
    // Refuse bad parameter names before starting the renderer.
    let mut check = furbake_core::ShaderDefaults::default();
    for (n, x) in &a.set {
        furbake_bevy::set_param(&mut check, n, x)?;
    }
    a.file = file;
    a.out = out;
    Ok(a)
}

fn main() -> AppExit {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("screenshot: {e}");
            return AppExit::from_code(2);
        }
    };
    let file = std::fs::canonicalize(&args.file).expect("checked above");
    let dir = file.parent().expect("a file has a folder").to_path_buf();
    let name = file
        .file_name()
        .expect("a file has a name")
        .to_string_lossy()
        .to_string();

    let draws = DrawLog::default();
    let ready = PipelinesReady::default();
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(AssetPlugin {
                file_path: dir.to_string_lossy().to_string(),
                ..default()
            })
            .set(WindowPlugin {
                primary_window: None,
                exit_condition: ExitCondition::DontExit,
                close_when_requested: false,
                ..default()
            })
            .disable::<WinitPlugin>(),
    )
    // No window: a plain loop drives the frames.
    .add_plugins(ScheduleRunnerPlugin::run_loop(Duration::from_millis(1)))
    .add_plugins(FurPlugin)
    // Fixed 1/60 s frames: the spring and the animation advance the same on every machine.
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )))
    .insert_resource(preview::clear_colour())
    .insert_resource(args.clone())
    .insert_resource(SceneFile(name))
    .insert_resource(draws.clone())
    .insert_resource(ready.clone())
    .init_resource::<Progress>()
    .add_systems(Startup, setup)
    .add_systems(Update, drive);
    app.sub_app_mut(RenderApp)
        .insert_resource(draws)
        .insert_resource(ready)
        .add_systems(
            Render,
            (log_draws, check_pipelines).in_set(RenderSystems::Cleanup),
        );
    app.run()
}

#[derive(Resource)]
struct SceneFile(String);

/// Transparent-pass draws per fur entity, written by the render world.
#[derive(Resource, Clone, Default)]
struct DrawLog(Arc<Mutex<Vec<(Entity, u32)>>>);

/// Whether every pipeline has compiled (pipelines compile in the background).
#[derive(Resource, Clone, Default)]
struct PipelinesReady(Arc<Mutex<bool>>);

#[derive(Resource, Default)]
struct Progress {
    gltf: Handle<Gltf>,
    target: Handle<Image>,
    camera: Option<Entity>,
    scene: Option<Entity>,
    animated: bool,
    framed: bool,
    settled_frames: u32,
    requested: bool,
    frames: u32,
}

fn setup(
    mut commands: Commands,
    assets: Res<AssetServer>,
    args: Res<Args>,
    file: Res<SceneFile>,
    mut images: ResMut<Assets<Image>>,
    mut progress: ResMut<Progress>,
) {
    let (w, h) = args.size;
    let mut image = Image::new_target_texture(w, h, TextureFormat::Rgba8UnormSrgb, None);
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    progress.target = images.add(image);
    progress.gltf = match args.convert {
        // The file's own loader settings, with the conversion on (the plugin's loader and
        // its glTF hook read them as Bevy's loader does).
        Some(convert) => assets
            .load_builder()
            .with_settings(move |s: &mut GltfLoaderSettings| s.convert_coordinates = Some(convert))
            .load(file.0.clone()),
        None => assets.load(file.0.clone()),
    };
    let orbit = Orbit::framing(Vec3::ZERO, 1.0);
    progress.camera = Some(
        commands
            .spawn((
                preview::camera_bundle(orbit),
                RenderTarget::Image(progress.target.clone().into()),
            ))
            .id(),
    );
    commands.spawn(preview::sun_bundle(args.shadows));
}

#[allow(clippy::too_many_arguments)]
fn drive(
    mut commands: Commands,
    args: Res<Args>,
    gltfs: Res<Assets<Gltf>>,
    assets: Res<AssetServer>,
    mut progress: ResMut<Progress>,
    mut graphs: ResMut<Assets<AnimationGraph>>,
    mut players: Query<(Entity, &mut AnimationPlayer)>,
    fur: Query<(Entity, &FurPrimitive, &Mesh3d, &GlobalTransform, &Transform), Without<Orbit>>,
    scene_entity: Query<(&Children, Option<&GlobalTransform>)>,
    unswapped: Query<(), (With<FurbakePart>, Without<FurPrimitive>, Without<NotFur>)>,
    mut cameras: Query<(&mut Transform, &mut Projection, &mut Orbit)>,
    meshes: Res<Assets<Mesh>>,
    ready: Res<PipelinesReady>,
    draws: Res<DrawLog>,
    mut exit: MessageWriter<AppExit>,
) {
    progress.frames += 1;
    if progress.frames > 3000 {
        eprintln!(
            "screenshot: gave up after 3000 frames (file not loaded or pipelines not compiled)"
        );
        exit.write(AppExit::from_code(1));
        return;
    }
    if let Some(bevy::asset::LoadState::Failed(e)) = assets.get_load_state(&progress.gltf) {
        eprintln!("screenshot: {}: {e}", args.file.display());
        exit.write(AppExit::from_code(1));
        return;
    }
    let Some(gltf) = gltfs.get(&progress.gltf) else {
        return;
    };
    if progress.scene.is_none() {
        let Some(scene) = gltf
            .default_scene
            .clone()
            .or_else(|| gltf.scenes.first().cloned())
        else {
            eprintln!("screenshot: {}: no scene", args.file.display());
            exit.write(AppExit::from_code(1));
            return;
        };
        // Validated in parse_args; applied on top of each file's own defaults.
        // --time is also the wind's clock, as the viewer's --time.
        let (set, time) = (args.set.clone(), args.time);
        let mut root = commands.spawn(WorldAssetRoot(scene));
        root.insert(FurOverrides::new(move |s| {
            for (n, x) in &set {
                furbake_bevy::set_param(&mut s.params, n, x).expect("checked in parse_args");
            }
            s.time = Some(time);
        }));
        progress.scene = Some(root.id());
        return;
    }
    // Every primitive of a furbake mesh is either drawn as fur or left as it is.
    if fur.is_empty() || !unswapped.is_empty() {
        return;
    }
    if !progress.animated {
        progress.animated = true;
        let wanted = args.animation.as_deref();
        let clip = match wanted {
            Some("none") => None,
            Some(name) => match gltf.named_animations.get(name) {
                Some(c) => Some(c.clone()),
                None => {
                    let mut names: Vec<_> = gltf
                        .named_animations
                        .keys()
                        .map(|k| k.to_string())
                        .collect();
                    names.sort();
                    eprintln!(
                        "screenshot: {}: no animation `{name}` (it has: {})",
                        args.file.display(),
                        if names.is_empty() {
                            "none".to_string()
                        } else {
                            names.join(", ")
                        }
                    );
                    exit.write(AppExit::from_code(1));
                    return;
                }
            },
            None => gltf.animations.first().cloned(),
        };
        if let Some(clip) = clip {
            let (graph, node) = AnimationGraph::from_clip(clip);
            let graph = graphs.add(graph);
            for (entity, mut player) in &mut players {
                // Paused at --time (looping, as the viewer's --time into the animation).
                player.play(node).repeat().seek_to(args.time);
                player.pause_all();
                commands
                    .entity(entity)
                    .insert(AnimationGraphHandle(graph.clone()));
            }
        }
        if let Some(v) = args.velocity {
            for (entity, ..) in &fur {
                commands.entity(entity).insert(FurMotion {
                    fixed_velocity: Some(v),
                    ..default()
                });
            }
        }
        return;
    }
    if !progress.framed {
        // The glTF scene entity: the root's child (turned by `--convert-coordinates scene`).
        let scene = progress
            .scene
            .and_then(|root| scene_entity.get(root).ok())
            .and_then(|(children, _)| children.first().copied())
            .and_then(|e| scene_entity.get(e).ok().and_then(|(_, t)| t.copied()))
            .unwrap_or_default();
        let Some((centre, radius)) =
            preview::fur_bounds(fur.iter().filter_map(|(_, _, mesh, world, local)| {
                let bind_pose = preview::bind_pose_placement(&scene, local);
                meshes.get(&mesh.0).map(|m| (m, *world, bind_pose))
            }))
        else {
            return;
        };
        let mut orbit = Orbit::framing(centre, radius);
        if let Some((az, el, d)) = args.camera {
            orbit.azimuth_deg = az;
            orbit.elevation_deg = el;
            if let Some(d) = d {
                orbit.distance = d;
            }
        }
        for (mut t, mut p, mut o) in &mut cameras {
            *t = orbit.transform();
            *p = orbit.projection();
            *o = orbit;
        }
        progress.framed = true;
        return;
    }
    // Pipelines compile in the background: shoot once they all are, and the frame after.
    if !*ready.0.lock().unwrap() {
        progress.settled_frames = 0;
        return;
    }
    progress.settled_frames += 1;
    if progress.settled_frames < 5 || progress.requested {
        return;
    }
    progress.requested = true;
    let out = args.out.clone();
    let report = args.report.clone().map(|path| {
        let log = draws.0.lock().unwrap().clone();
        let entries: Vec<serde_json::Value> = fur
            .iter()
            .map(|(entity, _, mesh, ..)| {
                let draw_calls = log.iter().filter(|(e, _)| *e == entity).count();
                let instances: u32 = log
                    .iter()
                    .filter(|(e, _)| *e == entity)
                    .map(|(_, n)| n)
                    .sum();
                let indices = meshes
                    .get(&mesh.0)
                    .and_then(|m| m.indices())
                    .map(|i| i.len())
                    .unwrap_or(0);
                serde_json::json!({
                    "entity": format!("{entity}"),
                    "draw_calls": draw_calls,
                    "instances": instances,
                    "indices": indices,
                })
            })
            .collect();
        (path, serde_json::json!({ "fur_primitives": entries }))
    });
    commands
        .spawn(Screenshot::image(progress.target.clone()))
        .observe(
            move |captured: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
                let code = match save(&captured.image, &out) {
                    Ok(()) => {
                        if let Some((path, json)) = &report {
                            if let Err(e) = std::fs::write(path, json.to_string()) {
                                eprintln!("screenshot: {}: {e}", path.display());
                            }
                        }
                        0
                    }
                    Err(e) => {
                        eprintln!("screenshot: {}: {e}", out.display());
                        1
                    }
                };
                exit.write(AppExit::from_code(code));
            },
        );
}

fn save(image: &Image, out: &Path) -> Result<(), String> {
    let rgba = image
        .clone()
        .try_into_dynamic()
        .map_err(|e| format!("cannot convert the frame: {e}"))?
        .to_rgba8();
    // Written next to the target, then renamed: never a half-written PNG.
    let tmp = out.with_extension("png.tmp");
    rgba.save_with_format(&tmp, image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    std::fs::rename(&tmp, out).map_err(|e| e.to_string())
}

/// Render world: the transparent-pass draws of this frame, per main-world entity.
fn log_draws(phases: Res<ViewSortedRenderPhases<Transparent3d>>, log: Res<DrawLog>) {
    let mut entries = Vec::new();
    for phase in phases.0.values() {
        for (_, item) in phase.items.iter() {
            let r = item.batch_range();
            entries.push((item.main_entity().id(), r.end - r.start));
        }
    }
    if !entries.is_empty() {
        *log.0.lock().unwrap() = entries;
    }
}

fn check_pipelines(cache: Res<PipelineCache>, ready: Res<PipelinesReady>) {
    *ready.0.lock().unwrap() = cache.waiting_pipelines().next().is_none();
}
