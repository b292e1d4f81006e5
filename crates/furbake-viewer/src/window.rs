//! The interactive viewer (winit 0.30 `ApplicationHandler`). Key bindings are listed in the
//! window title, which also shows the selected parameter's live value:
//!
//! | key | action |
//! |---|---|
//! | drag / wheel | orbit / zoom |
//! | Tab, Shift+Tab | select the next / previous scalar parameter |
//! | Up / Down | raise / lower the selected parameter by 10 % of its scale |
//! | Space | pause / resume motion |
//! | M | cycle motion none → demo → orbit |
//! | B | cycle blend → alpha-test → a2c |
//! | P | toggle length-preserving bend / stretch |
//! | F | toggle the fur (skin only) |
//! | N | cycle fins on → off → only |
//! | L | cycle level of detail auto → 0 → 1 → … |
//! | A | cycle the animation (skinned files): each clip, then the rest pose |
//! | W | toggle the wind (`wind_strength` 0 / 0.3 × the fur length) and select its strength |
//! | G | select `growth` (Up / Down grow or shrink the fur by 0.1) |
//! | R | re-bake / reload (extras.source or the file) |
//! | Esc, Q | quit |

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, ModifiersState, NamedKey};
use winit::window::{Window, WindowId};

use crate::error::{Result, ViewerError};
use crate::gpu::{make_instance, Gpu};
use crate::headless::frame_motion;
use crate::mesh::ViewMesh;
use crate::motion::{MotionMode, MotionState};
use crate::options::ViewOptions;
use crate::params::ParamValue;
use crate::render::{
    AuxTargets, BlendMode, FinMode, FurDraw, GpuMesh, JointGpu, Renderer, ViewSettings,
};
use crate::skeleton::SkinMotion;
use furbake_technique::params::PARAMS;

struct Live {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    renderer: Renderer,
    gpu_mesh: GpuMesh,
    aux: AuxTargets,
}

struct App {
    opts: ViewOptions,
    file: PathBuf,
    mesh: ViewMesh,
    settings: ViewSettings,
    motion: MotionState,
    /// The skinned file's animation and per-joint lag (None: unskinned).
    skin: Option<SkinMotion>,
    /// The level drawn last frame (for the LOD selection's hysteresis).
    lod_current: Option<usize>,
    blend: BlendMode,
    paused: bool,
    show_fur: bool,
    selected: usize,
    modifiers: ModifiersState,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    last_frame: Instant,
    started: Instant,
    fps: f32,
    status: String,
    live: Option<Live>,
    error: Option<ViewerError>,
}

/// The parameters the keys nudge: every scalar of the technique's table, in its order.
fn scalars() -> Vec<&'static str> {
    PARAMS
        .iter()
        .filter(|p| !p.ty.is_vec3())
        .map(|p| p.name)
        .collect()
}

/// The wind strength W turns on, per unit of fur length: as strong as the bake's default
/// gravity (`furbake_technique::params::GRAVITY_PER_LENGTH`), so a gust visibly sways the tips.
const WIND_KEY_PER_LENGTH: f32 = furbake_technique::params::GRAVITY_PER_LENGTH;

/// Opens the window and runs until it is closed (or `--quit-after` elapses).
pub fn run_window(opts: &ViewOptions, mesh: ViewMesh) -> Result<()> {
    let settings = opts.settings(&mesh)?;
    let motion = opts.motion_state(&mesh);
    let mut skin = opts.skin_motion(&mesh)?;
    if let Some(s) = skin.as_mut() {
        s.advance_to(opts.time.max(0.0));
    }
    let event_loop =
        EventLoop::new().map_err(|e| ViewerError::Window(format!("no display? {e}")))?;
    let mut app = App {
        opts: opts.clone(),
        file: opts.file.clone(),
        mesh,
        settings,
        motion,
        skin,
        lod_current: None,
        blend: opts.blend,
        paused: false,
        show_fur: true,
        selected: 1,
        modifiers: ModifiersState::empty(),
        dragging: false,
        cursor: None,
        last_frame: Instant::now(),
        started: Instant::now(),
        fps: 0.0,
        status: String::new(),
        live: None,
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| ViewerError::Window(e.to_string()))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

impl App {
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<Live> {
        let (w, h) = self.opts.size;
        let attrs = Window::default_attributes()
            .with_title("furbake view")
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| ViewerError::Window(e.to_string()))?,
        );
        let instance = make_instance();
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| ViewerError::Window(e.to_string()))?;
        let gpu = Gpu::with_instance(instance, Some(&surface))?;
        let caps = surface.get_capabilities(&gpu.adapter);
        // The shader writes linear colour and relies on an sRGB target for the transfer curve.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| ViewerError::Window("the surface supports no formats".into()))?;
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: Default::default(),
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        surface.configure(&gpu.device, &config);
        let renderer = Renderer::new(&gpu, format, self.blend)?;
        let gpu_mesh = renderer.upload(&gpu, &self.mesh)?;
        let aux = AuxTargets::new(
            &gpu,
            config.width,
            config.height,
            format,
            self.blend.sample_count(),
        );
        Ok(Live {
            window,
            surface,
            config,
            gpu,
            renderer,
            gpu_mesh,
            aux,
        })
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: ViewerError) {
        self.error = Some(e);
        event_loop.exit();
    }

    fn title(&self) -> String {
        let name = scalars()[self.selected];
        let value = self
            .settings
            .params
            .get(name)
            .map(|v| v.to_string())
            .unwrap_or_default();
        let lod = match (self.lod_current, &self.live) {
            (Some(k), Some(live)) => {
                let l = &live.gpu_mesh.lods()[k];
                format!(
                    "LOD {} ({} shells, {})",
                    l.level,
                    l.shells,
                    if self.settings.lod.is_some() {
                        "forced"
                    } else {
                        "auto"
                    }
                )
            }
            _ => "LOD -".into(),
        };
        let anim = match &self.skin {
            Some(s) => match &s.animation {
                Some(a) => format!(" | [A] {}", a.name),
                None => " | [A] rest pose".into(),
            },
            None => String::new(),
        };
        format!(
            "furbake view {} | [Tab] {name}={value} [Up/Down] | [Space] {} | [M] motion {:?} | [B] {:?} | [P] {} | [F] fur | [N] fins {:?} | [L] {lod}{anim} | [W] wind [G] growth | [R] rebake | {:.0} fps{}",
            self.file.display(),
            if self.paused { "paused" } else { "playing" },
            self.motion.mode,
            self.blend,
            if self.settings.length_preserving { "bend" } else { "stretch" },
            self.settings.fins,
            self.fps,
            if self.status.is_empty() { String::new() } else { format!(" | {}", self.status) },
        )
    }

    /// Makes a scalar parameter the one Up / Down edit.
    fn select(&mut self, name: &str) {
        if let Some(i) = scalars().iter().position(|n| *n == name) {
            self.selected = i;
        }
    }

    fn nudge(&mut self, sign: f32) {
        let name = scalars()[self.selected];
        let default = crate::params::FurParams::from(&self.mesh.extras.shader_defaults);
        let scale = match (self.settings.params.get(name), default.get(name)) {
            (Ok(ParamValue::Scalar(v)), Ok(ParamValue::Scalar(d))) => {
                v.abs().max(d.abs()).max(0.01)
            }
            _ => 0.1,
        };
        let _ = self.settings.params.nudge(name, sign * 0.1 * scale);
    }

    fn rebuild_pipelines(&mut self) -> Result<()> {
        let Some(live) = self.live.as_mut() else {
            return Ok(());
        };
        live.renderer = Renderer::new(&live.gpu, live.config.format, self.blend)?;
        live.gpu_mesh = live.renderer.upload(&live.gpu, &self.mesh)?;
        live.aux = AuxTargets::new(
            &live.gpu,
            live.config.width,
            live.config.height,
            live.config.format,
            self.blend.sample_count(),
        );
        Ok(())
    }

    fn reload(&mut self) {
        match crate::source::reload(&self.file, &self.mesh) {
            Ok(mesh) => {
                self.mesh = mesh;
                // The rig may have changed with the file: restart its motion on the same clip.
                let wanted = self.skin.as_ref().map(|s| s.animation.clone());
                self.skin = self.mesh.skeleton.clone().map(|sk| {
                    let anim = match wanted {
                        Some(Some(a)) => sk.find_animation(&a.name).ok(),
                        Some(None) => None,
                        None => sk.animations().into_iter().next(),
                    };
                    SkinMotion::with_lag_unit(sk, anim, self.mesh.bounding_radius())
                });
                self.lod_current = None;
                if self
                    .settings
                    .lod
                    .is_some_and(|k| !self.mesh.lods.iter().any(|l| l.level == k))
                {
                    self.settings.lod = None;
                }
                // Keep live edits; pick up the new file's geometry and noise.
                match self.rebuild_pipelines() {
                    Ok(()) => self.status = "reloaded".into(),
                    Err(e) => self.status = format!("reload failed: {e}"),
                }
            }
            Err(e) => self.status = format!("reload failed: {e}"),
        }
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, key: &Key) {
        match key {
            Key::Named(NamedKey::Escape) => event_loop.exit(),
            Key::Named(NamedKey::Space) => self.paused = !self.paused,
            Key::Named(NamedKey::Tab) => {
                let n = scalars().len();
                self.selected = if self.modifiers.shift_key() {
                    (self.selected + n - 1) % n
                } else {
                    (self.selected + 1) % n
                };
            }
            Key::Named(NamedKey::ArrowUp) => self.nudge(1.0),
            Key::Named(NamedKey::ArrowDown) => self.nudge(-1.0),
            Key::Character(c) => match c.to_lowercase().as_str() {
                "q" => event_loop.exit(),
                "m" => {
                    let next = match self.motion.mode {
                        MotionMode::None => MotionMode::Demo,
                        MotionMode::Demo => MotionMode::Orbit,
                        MotionMode::Orbit => MotionMode::None,
                    };
                    self.motion = MotionState::new(next, self.motion.scale, None);
                }
                "b" => {
                    self.blend = match self.blend {
                        BlendMode::Blend => BlendMode::AlphaTest,
                        BlendMode::AlphaTest => BlendMode::A2c,
                        BlendMode::A2c => BlendMode::Blend,
                    };
                    if let Err(e) = self.rebuild_pipelines() {
                        self.status = format!("{e}");
                        self.blend = BlendMode::Blend;
                        let _ = self.rebuild_pipelines();
                    }
                }
                "p" => self.settings.length_preserving = !self.settings.length_preserving,
                "f" => self.show_fur = !self.show_fur,
                "n" => {
                    self.settings.fins = match self.settings.fins {
                        FinMode::On => FinMode::Off,
                        FinMode::Off => FinMode::Only,
                        FinMode::Only => FinMode::On,
                    }
                }
                "l" => {
                    let levels: Vec<u32> = self.mesh.lods.iter().map(|l| l.level).collect();
                    self.settings.lod = match self.settings.lod {
                        None => levels.first().copied(),
                        Some(k) => levels
                            .iter()
                            .position(|&l| l == k)
                            .and_then(|i| levels.get(i + 1).copied()),
                    };
                }
                "a" => {
                    if let Some(s) = &self.skin {
                        let all = s.skeleton.animations();
                        let next = match &s.animation {
                            None => all.first().cloned(),
                            Some(a) => all.get(a.index + 1).cloned(),
                        };
                        self.skin = Some(SkinMotion::with_lag_unit(
                            s.skeleton.clone(),
                            next,
                            self.mesh.bounding_radius(),
                        ));
                    }
                }
                "w" => {
                    let w = &mut self.settings.params.wind_strength;
                    *w = if *w == 0.0 {
                        WIND_KEY_PER_LENGTH * self.mesh.extras.length
                    } else {
                        0.0
                    };
                    self.select("wind_strength");
                }
                "g" => self.select("growth"),
                "r" => self.reload(),
                _ => {}
            },
            _ => {}
        }
    }

    fn redraw(&mut self) -> Result<()> {
        let now = Instant::now();
        let dt = now.duration_since(self.last_frame).as_secs_f32();
        self.last_frame = now;
        if dt > 0.0 {
            self.fps = 0.9 * self.fps + 0.1 / dt;
        }
        if !self.paused {
            self.motion.advance_by(dt);
            if let Some(s) = self.skin.as_mut() {
                s.advance_by(dt);
            }
        }
        let title = self.title();
        let Some(live) = self.live.as_mut() else {
            return Ok(());
        };
        live.window.set_title(&title);
        let frame = match live.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                live.surface.configure(&live.gpu.device, &live.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let view = frame.texture.create_view(&Default::default());
        let aspect = live.config.width as f32 / live.config.height as f32;
        let motion = frame_motion(&self.motion);
        let lod = live.renderer.choose_lod(
            &live.gpu_mesh,
            &self.settings,
            &motion,
            live.config.height,
            self.lod_current,
        );
        self.lod_current = Some(lod);
        if let Some(s) = &self.skin {
            let joints: Vec<JointGpu> = s.joints().iter().map(JointGpu::from).collect();
            live.renderer
                .write_joints(&live.gpu, &live.gpu_mesh, &joints)?;
        }
        let uniform = live
            .renderer
            .frame_uniform(&live.gpu_mesh, &self.settings, &motion, aspect);
        live.renderer.write_uniforms(
            &live.gpu,
            &live.gpu_mesh,
            &uniform,
            &self.settings.params,
            lod,
        );
        let mut enc = live.gpu.device.create_command_encoder(&Default::default());
        let draw = if self.show_fur {
            FurDraw::Merged
        } else {
            FurDraw::SkinOnly
        };
        live.renderer.encode(
            &mut enc,
            &live.gpu_mesh,
            &live.aux.targets(&view),
            self.settings.clear_colour,
            draw,
            lod,
        );
        live.gpu.queue.submit([enc.finish()]);
        live.gpu.queue.present(frame);
        live.gpu.check_errors()
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.live.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(live) => {
                self.live = Some(live);
                self.started = Instant::now();
                self.last_frame = Instant::now();
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                let blend = self.blend;
                if let Some(live) = self.live.as_mut() {
                    live.config.width = size.width.max(1);
                    live.config.height = size.height.max(1);
                    live.surface.configure(&live.gpu.device, &live.config);
                    live.aux = AuxTargets::new(
                        &live.gpu,
                        live.config.width,
                        live.config.height,
                        live.config.format,
                        blend.sample_count(),
                    );
                }
            }
            WindowEvent::ModifiersChanged(m) => self.modifiers = m.state(),
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                self.key(event_loop, &event.logical_key)
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.dragging = state == ElementState::Pressed;
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some((x, y))) = (self.dragging, self.cursor) {
                    self.settings
                        .camera
                        .orbit((position.x - x) as f32, (position.y - y) as f32);
                }
                self.cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.settings.camera.zoom(steps);
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.fail(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if let Some(limit) = self.opts.quit_after {
            if self.started.elapsed().as_secs_f32() >= limit {
                event_loop.exit();
                return;
            }
        }
        if let Some(live) = &self.live {
            live.window.request_redraw();
        }
    }
}
