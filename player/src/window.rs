//! The interactive window (winit 0.30): orbit, zoom, pan, band and outline keys, the line in
//! pixels and the zoom, animation playback (play/pause, next animation, speed, scrub),
//! screenshots, the animation's name and time and the fps in the title bar, fps on stdout once
//! a second.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, ModifiersState, NamedKey};
use winit::window::{Window, WindowId};

use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::model::Model;
use crate::render::{Bands, Renderer, Settings};

/// Key help, printed at start.
pub const KEYS: &str = "keys: B bands off/color/shading, O outlines on/off, 1/2 t1 -/+, 3/4 t2 -/+, \
L line in pixels on/off, ,/. line 0.5 px thinner/wider, -/= zoom out/in, \
F fast mode for screenshots, R reset view, P screenshot, Esc quit; Space play/pause, N next animation, \
[ ] slower/faster, Left/Right scrub; drag: orbit, right/middle-drag or shift-drag: pan, wheel: zoom";

/// The line width in pixels that L turns on when none was given.
pub const DEFAULT_LINE_PX: f32 = 3.0;
/// How much one press of `-` or `=` moves the camera away or closer.
pub const ZOOM_STEP: f32 = 1.25;

/// Where the window starts: the view direction, the zoom (camera distance as a factor of the
/// framing distance), the animation and its time.
pub struct Start {
    /// View direction from the model's centre towards the eye.
    pub view: Vec3,
    /// Camera distance as a factor of the framing distance.
    pub zoom: f32,
    /// The animation played.
    pub animation: Option<usize>,
    /// Its time at the start, seconds.
    pub time: f32,
}

/// Seconds one press of Left or Right moves the animation.
pub const SCRUB_STEP: f32 = 0.1;

struct State {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    renderer: Renderer,
    camera: Camera,
}

struct App {
    model: Model,
    file: PathBuf,
    settings: Settings,
    size: (u32, u32),
    view: Vec3,
    zoom: f32,
    /// The width L turns the line in pixels back on at.
    line_px: f32,
    state: Option<State>,
    error: Option<Error>,
    drag: Option<(MouseButton, f64, f64)>,
    cursor: (f64, f64),
    mods: ModifiersState,
    frames: u32,
    frame_ms: f64,
    since: Instant,
    shots: u32,
    playback: Playback,
    fps_line: String,
    title_at: Instant,
}

/// The animation being shown and where in it.
struct Playback {
    animation: Option<usize>,
    time: f32,
    playing: bool,
    speed: f32,
    last: Instant,
}

impl Playback {
    fn end(&self, model: &Model) -> f32 {
        self.animation
            .and_then(|a| model.rig.animations.get(a))
            .map_or(0.0, |a| a.end)
    }

    /// Time moves on by the wall time since the last frame, times the speed, looping.
    fn advance(&mut self, model: &Model) {
        let now = Instant::now();
        let dt = (now - self.last).as_secs_f32();
        self.last = now;
        if self.playing {
            self.time += dt * self.speed;
        }
        self.wrap(model);
    }

    fn wrap(&mut self, model: &Model) {
        let end = self.end(model);
        self.time = if end > 0.0 {
            self.time.rem_euclid(end)
        } else {
            0.0
        };
    }

    fn describe(&self, model: &Model) -> String {
        match self.animation {
            Some(a) => format!(
                "{} {:.2} / {:.2} s, x{}{}",
                model.animation_name(a),
                self.time,
                self.end(model),
                self.speed,
                if self.playing { "" } else { ", paused" }
            ),
            None => "no animation".into(),
        }
    }
}

/// Opens a window showing `model` until it is closed, from `start`.
pub fn run(
    model: Model,
    file: PathBuf,
    settings: Settings,
    size: (u32, u32),
    start: Start,
) -> Result<()> {
    let Start {
        view,
        zoom,
        animation,
        time,
    } = start;
    let el = EventLoop::new().map_err(|e| Error::msg(format!("cannot open a window: {e}")))?;
    el.set_control_flow(ControlFlow::Poll);
    println!("{KEYS}");
    let mut app = App {
        model,
        file,
        line_px: if settings.line_px > 0.0 {
            settings.line_px
        } else {
            DEFAULT_LINE_PX
        },
        settings,
        size,
        view,
        zoom,
        state: None,
        error: None,
        drag: None,
        cursor: (0.0, 0.0),
        mods: ModifiersState::empty(),
        frames: 0,
        frame_ms: 0.0,
        since: Instant::now(),
        shots: 0,
        playback: Playback {
            animation,
            time,
            playing: true,
            speed: 1.0,
            last: Instant::now(),
        },
        fps_line: String::new(),
        title_at: Instant::now(),
    };
    el.run_app(&mut app)
        .map_err(|e| Error::msg(format!("window event loop failed: {e}")))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

impl App {
    fn init(&mut self, el: &ActiveEventLoop) -> Result<State> {
        let attrs = Window::default_attributes()
            .with_title("celhull-player")
            .with_inner_size(PhysicalSize::new(self.size.0, self.size.1));
        let window = Arc::new(
            el.create_window(attrs)
                .map_err(|e| Error::msg(format!("cannot create a window: {e}")))?,
        );
        let instance = crate::gpu::instance();
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| Error::msg(format!("cannot create a surface: {e}")))?;
        let gpu = Gpu::new(instance, Some(&surface))?;
        let inner = window.inner_size();
        let (w, h) = (inner.width.max(1), inner.height.max(1));
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| Error::msg("the surface offers no format"))?;
        // Immediate when offered: the fps shown is then what the renderer does, not the display.
        let present_mode = if caps.present_modes.contains(&wgpu::PresentMode::Immediate) {
            wgpu::PresentMode::Immediate
        } else {
            wgpu::PresentMode::Fifo
        };
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: w,
            height: h,
            present_mode,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: Default::default(),
        };
        surface.configure(&gpu.device, &config);
        let renderer = Renderer::new(&gpu.device, &gpu.queue, &self.model, (w, h))?;
        println!("adapter: {}", gpu.describe());
        Ok(State {
            window,
            surface,
            config,
            gpu,
            renderer,
            camera: self.framing(),
        })
    }

    /// A camera that keeps the whole of the current animation in view, at the zoom.
    fn framing(&self) -> Camera {
        Camera::framing(
            self.model.animation_bounds(self.playback.animation),
            self.view,
        )
        .zoomed(self.zoom)
    }

    /// The line's width and the camera's distance as the title and stdout say them.
    fn line_and_zoom(&self) -> String {
        let line = if self.settings.line_px > 0.0 {
            format!("line {} px", self.settings.line_px)
        } else {
            "line as baked".to_string()
        };
        let framing = Camera::framing(
            self.model.animation_bounds(self.playback.animation),
            self.view,
        );
        let zoom = self
            .state
            .as_ref()
            .map_or(self.zoom, |st| st.camera.distance / framing.distance);
        format!("{line}, zoom {zoom:.2}")
    }

    fn redraw(&mut self) {
        let Some(st) = &mut self.state else { return };
        let start = Instant::now();
        let frame = match st.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                st.surface.configure(&st.gpu.device, &st.config);
                return;
            }
            _ => return,
        };
        let view = frame.texture.create_view(&Default::default());
        self.playback.advance(&self.model);
        if self.playback.animation.is_some() {
            let posed = self.model.pose(self.playback.animation, self.playback.time);
            st.renderer.set_pose(&st.gpu.queue, &self.model, &posed);
        }
        let mut enc = st.gpu.device.create_command_encoder(&Default::default());
        st.renderer.render(
            &st.gpu.device,
            &st.gpu.queue,
            &mut enc,
            &crate::render::Output {
                view: &view,
                format: st.config.format,
                storage: None,
            },
            &st.camera,
            &self.settings,
            None,
        );
        st.gpu.queue.submit([enc.finish()]);
        st.gpu.queue.present(frame);
        let _ = st.gpu.device.poll(wgpu::PollType::wait_indefinitely());
        self.frames += 1;
        self.frame_ms += start.elapsed().as_secs_f64() * 1000.0;
        let el = self.since.elapsed();
        if el >= Duration::from_secs(1) {
            let fps = self.frames as f64 / el.as_secs_f64();
            let ms = self.frame_ms / self.frames as f64;
            let (w, h) = (st.config.width, st.config.height);
            let line = format!(
                "{:.1} fps, {ms:.2} ms/frame, {w}x{h}, bands {:?}, t1 {:.2}, t2 {:.2}, outlines {}, {}",
                fps,
                self.settings.bands,
                self.settings.t1,
                self.settings.t2,
                if self.settings.hulls { "on" } else { "off" },
                self.line_and_zoom()
            );
            println!("{line}");
            self.fps_line = line;
            self.frames = 0;
            self.frame_ms = 0.0;
            self.since = Instant::now();
        }
        // The animation's time moves every frame: refresh the title ten times a second.
        if self.title_at.elapsed() >= Duration::from_millis(100) {
            self.set_title();
        }
    }

    fn set_title(&mut self) {
        let Some(st) = &self.state else { return };
        st.window.set_title(&format!(
            "celhull-player: {} - {} - {} - {}",
            self.file.display(),
            self.playback.describe(&self.model),
            self.line_and_zoom(),
            self.fps_line
        ));
        self.title_at = Instant::now();
    }

    fn key(&mut self, key: &Key) -> bool {
        let s = &mut self.settings;
        let pb = &mut self.playback;
        let animations = self.model.rig.animations.len();
        match key {
            Key::Named(NamedKey::Escape) => return false,
            Key::Named(NamedKey::Space) => pb.playing = !pb.playing,
            Key::Named(NamedKey::ArrowLeft) => {
                pb.time -= SCRUB_STEP;
                pb.wrap(&self.model);
            }
            Key::Named(NamedKey::ArrowRight) => {
                pb.time += SCRUB_STEP;
                pb.wrap(&self.model);
            }
            Key::Character(c) => match c.as_str() {
                "b" | "B" => {
                    s.bands = match s.bands {
                        Bands::Off => Bands::Color,
                        Bands::Color => Bands::Shading,
                        Bands::Shading => Bands::Off,
                    }
                }
                "o" | "O" => s.hulls = !s.hulls,
                // The surface takes no storage writes, so the window always runs the exact
                // path; F only affects screenshots taken with P.
                "f" | "F" => s.previous_minmax = !s.previous_minmax,
                "1" => s.t1 = (s.t1 - 0.05).max(0.0),
                "2" => s.t1 = (s.t1 + 0.05).min(s.t2),
                "3" => s.t2 = (s.t2 - 0.05).max(s.t1),
                "4" => s.t2 = (s.t2 + 0.05).min(1.0),
                "l" | "L" | "," | "<" | "." | ">" | "-" | "_" | "=" | "+" => {
                    self.line_and_zoom_key(c.as_str())
                }
                "r" | "R" => {
                    let cam = self.framing();
                    if let Some(st) = &mut self.state {
                        st.camera = cam;
                    }
                }
                "p" | "P" => self.screenshot(),
                "n" | "N" if animations > 0 => {
                    pb.animation = Some(pb.animation.map_or(0, |a| (a + 1) % animations));
                    pb.time = 0.0;
                }
                "[" => pb.speed = (pb.speed / 2.0).max(1.0 / 16.0),
                "]" => pb.speed = (pb.speed * 2.0).min(16.0),
                _ => {}
            },
            _ => {}
        }
        self.set_title();
        true
    }

    /// The line and zoom keys: L the line in pixels on and off, `,` and `.` 0.5 px thinner and
    /// wider (turning it on), `-` and `=` the camera [`ZOOM_STEP`] times farther or closer.
    fn line_and_zoom_key(&mut self, c: &str) {
        let s = &mut self.settings;
        match c {
            "l" | "L" => {
                if s.line_px > 0.0 {
                    self.line_px = s.line_px;
                    s.line_px = 0.0;
                } else {
                    s.line_px = self.line_px;
                }
            }
            "," | "<" => {
                let n = if s.line_px > 0.0 {
                    s.line_px
                } else {
                    self.line_px
                };
                s.line_px = (n - 0.5).max(0.5);
            }
            "." | ">" => {
                let n = if s.line_px > 0.0 {
                    s.line_px
                } else {
                    self.line_px
                };
                s.line_px = (n + 0.5).min(100.0);
            }
            "-" | "_" | "=" | "+" => {
                let out = matches!(c, "-" | "_");
                let step = if out { ZOOM_STEP } else { 1.0 / ZOOM_STEP };
                self.zoom *= step;
                if let Some(st) = &mut self.state {
                    st.camera.distance *= step;
                }
            }
            _ => {}
        }
    }

    fn screenshot(&mut self) {
        let Some(st) = &self.state else { return };
        let size = (st.config.width, st.config.height);
        let mut shots = match crate::Shots::new(&st.gpu, &self.model, size) {
            Ok(s) => s,
            Err(e) => return eprintln!("error: {e}"),
        };
        shots.pose(
            &st.gpu,
            &self.model,
            self.playback.animation,
            self.playback.time,
        );
        let shot = shots.render(
            &st.gpu,
            &st.camera,
            &self.settings,
            self.settings.previous_minmax,
        );
        let path = PathBuf::from(format!("celhull-shot-{}.png", self.shots));
        self.shots += 1;
        match shot.and_then(|px| crate::write_png(&path, &px, size)) {
            Ok(()) => println!("wrote {}", path.display()),
            Err(e) => eprintln!("error: {e}"),
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match self.init(el) {
            Ok(s) => {
                s.window.request_redraw();
                self.state = Some(s);
            }
            Err(e) => {
                self.error = Some(e);
                el.exit();
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(sz) => {
                if let Some(st) = &mut self.state {
                    st.config.width = sz.width.max(1);
                    st.config.height = sz.height.max(1);
                    st.surface.configure(&st.gpu.device, &st.config);
                    st.renderer
                        .resize(&st.gpu.device, (st.config.width, st.config.height));
                }
            }
            WindowEvent::RedrawRequested => {
                self.redraw();
                if let Some(st) = &self.state {
                    st.window.request_redraw();
                }
            }
            WindowEvent::ModifiersChanged(m) => self.mods = m.state(),
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && !self.key(&event.logical_key) =>
            {
                el.exit()
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed).then_some((
                    button,
                    self.cursor.0,
                    self.cursor.1,
                ));
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor = (position.x, position.y);
                if let (Some((b, x0, y0)), Some(st)) = (self.drag, &mut self.state) {
                    let (dx, dy) = ((position.x - x0) as f32, (position.y - y0) as f32);
                    let pan = b != MouseButton::Left || self.mods.shift_key();
                    if pan {
                        st.camera.pan(dx, dy, st.config.height as f32);
                    } else {
                        st.camera.orbit(dx, dy);
                    }
                    self.drag = Some((b, position.x, position.y));
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                if let Some(st) = &mut self.state {
                    let steps = match delta {
                        MouseScrollDelta::LineDelta(_, y) => y,
                        MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                    };
                    st.camera.zoom(steps);
                }
            }
            _ => {}
        }
    }
}
