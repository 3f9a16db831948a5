//! `srrt view`: the renderer in a window (winit), with a panel (egui) to switch scenario,
//! representation resolutions, bounces, the debug pictures of the representation, the camera
//! and the animation, and to read the frame's per-pass milliseconds, reflective coverage and
//! A-buffer memory. The frame is rendered at its own size and shown scaled into the window.

use crate::gpu::{AdapterChoice, Gpu};
use crate::render::frame::debug::DebugPicture;
use crate::render::representation::abuffer::AbufferLayout;
use crate::render::trace::MAX_GLOSSY_RAYS;
use crate::render::{FrameStats, RenderSettings, Renderer, Scenario};
use crate::scene::control::{CameraControl, Mode};
use crate::scene::{Camera, Scene};
use anyhow::{Context, Result, anyhow};
use glam::Vec3;
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

/// What `srrt view` was asked for.
pub struct ViewerOptions {
    pub adapter: AdapterChoice,
    pub view: Option<String>,
    pub scenario: Scenario,
    pub settings: RenderSettings,
    /// Render this many frames, save the last one's image here, and exit.
    pub screenshot: Option<(PathBuf, u32)>,
}

/// Opens the window and runs until it is closed (or the screenshot is taken).
pub fn run(scene: Scene, options: ViewerOptions) -> Result<()> {
    let event_loop = EventLoop::new().context("cannot open a window (no display? under X11 set DISPLAY)")?;
    let mut app = App {
        scene,
        options,
        state: None,
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| anyhow!("window event loop: {e}"))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct App {
    scene: Scene,
    options: ViewerOptions,
    state: Option<State>,
    error: Option<anyhow::Error>,
}

/// Everything that exists while the window is open.
struct State {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: &'static Gpu,
    renderer: Renderer<'static>,
    frame_texture: egui::TextureId,
    debug_texture: Option<egui::TextureHandle>,
    egui: egui_winit::State,
    painter: egui_wgpu::Renderer,
    // What the panel controls.
    view_index: usize,
    scenario: Scenario,
    settings: RenderSettings,
    /// The picture shown instead of the image, if any.
    debug: Option<DebugPicture>,
    camera: CameraControl,
    playing: bool,
    /// Print the camera as a scene file's `[[view]]` block after the next frame (key C).
    print_camera: bool,
    time: f32,
    // Input and bookkeeping.
    keys: HashSet<KeyCode>,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    last: Instant,
    frames: u32,
    stats: Option<FrameStats>,
    /// Why the last frame failed.
    problem: Option<String>,
    /// Why the last change of settings could not be made.
    settings_problem: Option<String>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match State::new(event_loop, &self.scene, &self.options) {
            Ok(state) => self.state = Some(state),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(state) = &mut self.state else { return };
        let consumed = state.egui.on_window_event(&state.window, &event).consumed;
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => state.resize(size.width, size.height),
            WindowEvent::KeyboardInput { event, .. } if !consumed => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    if event.state == ElementState::Pressed {
                        state.keys.insert(code);
                        if code == KeyCode::Space && !event.repeat {
                            state.playing = !state.playing;
                        }
                        if code == KeyCode::KeyC && !event.repeat {
                            state.print_camera = true;
                        }
                    } else {
                        state.keys.remove(&code);
                    }
                }
            }
            WindowEvent::MouseInput {
                state: s,
                button: MouseButton::Left,
                ..
            } => {
                state.dragging = s == ElementState::Pressed && !consumed;
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some((x, y))) = (state.dragging, state.cursor) {
                    state.camera.drag((position.x - x) as f32, (position.y - y) as f32);
                }
                state.cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                state.camera.zoom(steps);
            }
            WindowEvent::RedrawRequested => match state.redraw(&self.scene, &self.options) {
                Ok(true) => event_loop.exit(),
                Ok(false) => {}
                Err(e) => {
                    self.error = Some(e);
                    event_loop.exit();
                }
            },
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(state) = &self.state {
            state.window.request_redraw();
        }
    }
}

impl State {
    fn new(event_loop: &ActiveEventLoop, scene: &Scene, options: &ViewerOptions) -> Result<State> {
        let (w, h) = (options.settings.width, options.settings.height);
        let attributes = Window::default_attributes()
            .with_title(format!("srrt — {}", scene.name))
            .with_inner_size(winit::dpi::PhysicalSize::new(w + 300, (h + 120).max(600)));
        let window = Arc::new(event_loop.create_window(attributes).context("cannot create a window")?);
        let instance = Gpu::instance();
        let surface = instance
            .create_surface(window.clone())
            .context("cannot draw into the window")?;
        let gpu: &'static Gpu = Box::leak(Box::new(Gpu::for_surface(&options.adapter, &instance, &surface)?));
        log::info!("adapter: {} ({:?})", gpu.info.name, gpu.info.device_type);
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&gpu.adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| anyhow!("the adapter cannot present to this window"))?;
        // egui blends in gamma space: it prefers a framebuffer that does not encode sRGB.
        let formats = surface.get_capabilities(&gpu.adapter).formats;
        if let Some(&plain) = formats.iter().find(|f| !f.is_srgb()) {
            config.format = plain;
        }
        surface.configure(&gpu.device, &config);
        let egui_ctx = egui::Context::default();
        let egui = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.limits.max_texture_dimension_2d as usize),
        );
        let mut painter = egui_wgpu::Renderer::new(&gpu.device, config.format, Default::default());
        let renderer = Renderer::with_settings(gpu, scene, options.settings)?;
        let frame_texture = register(&mut painter, gpu, &renderer);
        let view_index = match &options.view {
            Some(name) => scene.views.iter().position(|v| &v.name == name).unwrap_or(0),
            None => 0,
        };
        let camera = CameraControl::new(&scene.views[view_index], scene.bounds().diagonal());
        Ok(State {
            window,
            surface,
            config,
            gpu,
            renderer,
            frame_texture,
            debug_texture: None,
            egui,
            painter,
            view_index,
            scenario: options.scenario,
            settings: options.settings,
            debug: None,
            camera,
            playing: scene.is_animated(),
            print_camera: false,
            time: 0.0,
            keys: HashSet::new(),
            dragging: false,
            cursor: None,
            last: Instant::now(),
            frames: 0,
            stats: None,
            problem: None,
            settings_problem: None,
        })
    }

    fn resize(&mut self, width: u32, height: u32) {
        if width > 0 && height > 0 {
            self.config.width = width;
            self.config.height = height;
            self.surface.configure(&self.gpu.device, &self.config);
        }
    }

    /// One window frame: input, a rendered frame, the panel. Returns true when it is time to
    /// exit (the screenshot was taken).
    fn redraw(&mut self, scene: &Scene, options: &ViewerOptions) -> Result<bool> {
        let dt = self.last.elapsed().as_secs_f32().min(0.5);
        self.last = Instant::now();
        let key = |k| self.keys.contains(&k) as i32 as f32;
        let along = Vec3::new(
            key(KeyCode::KeyD) - key(KeyCode::KeyA),
            key(KeyCode::KeyE) - key(KeyCode::KeyQ),
            key(KeyCode::KeyW) - key(KeyCode::KeyS),
        );
        self.camera.fly(along, dt);
        if self.playing {
            self.time += dt;
        }

        // The frame.
        let view = &scene.views[self.view_index];
        let shown = self.camera.view(view, self.time);
        if std::mem::take(&mut self.print_camera) {
            println!("{}", shown.toml_block());
        }
        self.renderer.set_time(self.time);
        let camera = Camera::new(
            &shown,
            self.settings.width,
            self.settings.height,
            scene.bounds_at(self.time),
        );
        match self.renderer.render(&camera, &view.name, self.scenario) {
            Ok(stats) => {
                self.stats = Some(stats);
                self.problem = None;
            }
            Err(e) => self.problem = Some(format!("{e:#}")),
        }
        self.frames += 1;
        if let Some((path, frames)) = &options.screenshot
            && self.frames >= *frames
        {
            crate::output::save_png(path, &self.renderer.read_output()?)?;
            println!("{}: screenshot after {} frames", path.display(), self.frames);
            return Ok(true);
        }
        self.update_debug_picture()?;

        // The panel and the picture.
        let input = self.egui.take_egui_input(&self.window);
        let ctx = self.egui.egui_ctx().clone();
        let mut changed = None;
        let output = ctx.run_ui(input, |ui| changed = self.panel(ui, scene));
        self.egui.handle_platform_output(&self.window, output.platform_output);
        if let Some(settings) = changed {
            // On failure say so and keep the current renderer (say, a grid too large for the
            // adapter).
            self.settings_problem = self.rebuild(scene, settings).err().map(|e| format!("{e:#}"));
        }
        let pixels_per_point = output.pixels_per_point;
        let jobs = ctx.tessellate(output.shapes, pixels_per_point);
        self.paint(&jobs, output.textures_delta, pixels_per_point)
    }

    /// The debug picture of the representation, when one is asked for (read back each frame).
    fn update_debug_picture(&mut self) -> Result<()> {
        // Only the scenarios that build it (`bvh` and `none` have none to show).
        let Some(picture) = self
            .debug
            .map(|w| self.renderer.debug_picture(w))
            .transpose()?
            .flatten()
        else {
            self.debug_texture = None;
            return Ok(());
        };
        let image = egui::ColorImage::from_rgb([picture.width() as usize, picture.height() as usize], picture.as_raw());
        match &mut self.debug_texture {
            Some(t) => t.set(image, egui::TextureOptions::NEAREST),
            None => {
                let ctx = self.egui.egui_ctx();
                self.debug_texture = Some(ctx.load_texture("debug", image, egui::TextureOptions::NEAREST));
            }
        }
        Ok(())
    }

    /// The controls and the figures; returns new settings when the representation must be
    /// rebuilt.
    fn panel(&mut self, ui: &mut egui::Ui, scene: &Scene) -> Option<RenderSettings> {
        let mut settings = self.settings;
        egui::Panel::left("controls")
            .resizable(false)
            .default_size(280.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui, scene, &mut settings));
            });
        egui::CentralPanel::default().show(ui, |ui| {
            let (id, size) = match &self.debug_texture {
                Some(t) => (t.id(), t.size_vec2()),
                None => (
                    self.frame_texture,
                    egui::vec2(self.settings.width as f32, self.settings.height as f32),
                ),
            };
            let available = ui.available_size();
            let scale = (available.x / size.x).min(available.y / size.y).max(0.05);
            ui.image(egui::load::SizedTexture::new(id, size * scale));
        });
        if settings.screen_space != self.settings.screen_space {
            // The stage needs no rebuild: the next frame asks the screen first, or not.
            self.renderer.set_screen_space(settings.screen_space);
            self.settings.screen_space = settings.screen_space;
        }
        if (settings.glossy_rays, settings.denoise) != (self.settings.glossy_rays, self.settings.denoise) {
            // Nor the glossy rays: the next frame draws as many (the denoiser starts anew).
            self.renderer.set_glossy(settings.glossy_rays, settings.denoise);
            (self.settings.glossy_rays, self.settings.denoise) = (settings.glossy_rays, settings.denoise);
        }
        (settings.voxels != self.settings.voxels
            || settings.abuffer != self.settings.abuffer
            || settings.bounces != self.settings.bounces
            || settings.layout != self.settings.layout)
            .then_some(settings)
    }

    /// The panel's controls and figures (`settings` collects changes that need a rebuild).
    fn controls(&mut self, ui: &mut egui::Ui, scene: &Scene, settings: &mut RenderSettings) {
        ui.heading(&scene.name);
        ui.label("Scenario");
        ui.horizontal(|ui| {
            ui.radio_value(&mut self.scenario, Scenario::None, "none");
            ui.radio_value(&mut self.scenario, Scenario::Full, "full");
            ui.radio_value(&mut self.scenario, Scenario::Selective, "selective");
            ui.radio_value(&mut self.scenario, Scenario::Bvh, "bvh");
        });
        ui.separator();
        let voxels = settings.voxels.unwrap_or(scene.voxels);
        let mut voxel_choice = voxels;
        egui::ComboBox::from_label("voxels N³")
            .selected_text(voxels.to_string())
            .show_ui(ui, |ui| {
                for n in [16, 32, 64, 128, 256] {
                    ui.selectable_value(&mut voxel_choice, n, n.to_string());
                }
            });
        if voxel_choice != voxels {
            settings.voxels = Some(voxel_choice);
        }
        egui::ComboBox::from_label("A-buffers M²")
            .selected_text(settings.abuffer.to_string())
            .show_ui(ui, |ui| {
                for m in [256, 512, 1024, 2048] {
                    ui.selectable_value(&mut settings.abuffer, m, m.to_string());
                }
            });
        ui.horizontal(|ui| {
            ui.label("layout");
            ui.radio_value(&mut settings.layout, AbufferLayout::Packed, "packed");
            ui.radio_value(&mut settings.layout, AbufferLayout::Paged, "paged");
        });
        ui.add(egui::Slider::new(&mut settings.bounces, 1..=4).text("bounces"));
        ui.checkbox(&mut settings.screen_space, "screen space first (the first bounce)");
        if scene.materials.iter().any(|m| m.fresnel) {
            // glTF's rough surfaces (e.g. the built-in `glossy`).
            ui.add(egui::Slider::new(&mut settings.glossy_rays, 1..=MAX_GLOSSY_RAYS).text("glossy rays"));
            ui.checkbox(&mut settings.denoise, "denoise glossy reflections");
        }
        ui.horizontal(|ui| {
            ui.label("show");
            ui.radio_value(&mut self.debug, None, "image");
            ui.radio_value(&mut self.debug, Some(DebugPicture::Voxels), "voxels");
            ui.radio_value(&mut self.debug, Some(DebugPicture::Abuffer), "A-buffers");
            ui.radio_value(&mut self.debug, Some(DebugPicture::ScreenSpace), "screen");
        });
        ui.separator();
        let mut view_index = self.view_index;
        egui::ComboBox::from_label("view")
            .selected_text(scene.views[view_index].name.clone())
            .show_ui(ui, |ui| {
                for (i, v) in scene.views.iter().enumerate() {
                    ui.selectable_value(&mut view_index, i, v.name.clone());
                }
            });
        if view_index != self.view_index {
            self.view_index = view_index;
            self.camera = CameraControl::new(&scene.views[view_index], scene.bounds().diagonal());
        }
        let mut mode = self.camera.mode;
        ui.horizontal(|ui| {
            ui.label("camera");
            ui.radio_value(&mut mode, Mode::Orbit, "orbit");
            ui.radio_value(&mut mode, Mode::Fly, "fly");
            ui.radio_value(&mut mode, Mode::Path, "path");
        });
        if mode != self.camera.mode {
            let current = self.camera.view(&scene.views[self.view_index], self.time);
            self.camera.set_mode(mode, &current);
        }
        ui.label("drag: look / orbit · WASD, Q/E: fly · wheel: zoom · space: play · C: print the camera as a [[view]]");
        ui.horizontal(|ui| {
            let label = if self.playing { "pause" } else { "play" };
            if ui.button(label).clicked() {
                self.playing = !self.playing;
            }
            ui.label(format!("t = {:.2} s", self.time));
            if ui.button("restart").clicked() {
                self.time = 0.0;
            }
        });
        ui.separator();
        for problem in self.problem.iter().chain(&self.settings_problem) {
            ui.colored_label(egui::Color32::LIGHT_RED, problem);
        }
        if let Some(s) = &self.stats {
            figures(ui, s);
        }
    }

    fn rebuild(&mut self, scene: &Scene, settings: RenderSettings) -> Result<()> {
        let renderer = Renderer::with_settings(self.gpu, scene, settings)?;
        self.painter.free_texture(&self.frame_texture);
        self.renderer = renderer;
        self.frame_texture = register(&mut self.painter, self.gpu, &self.renderer);
        self.settings = settings;
        Ok(())
    }

    fn paint(
        &mut self,
        jobs: &[egui::ClippedPrimitive],
        mut textures: egui::TexturesDelta,
        pixels_per_point: f32,
    ) -> Result<bool> {
        let device = &self.gpu.device;
        let queue = &self.gpu.queue;
        // egui's texture changes apply whether or not this frame reaches the screen.
        for (id, deltas) in &textures.set {
            for delta in deltas {
                self.painter.update_texture(device, queue, *id, delta);
            }
        }
        for id in &textures.free {
            self.painter.free_texture(id);
        }
        textures.clear();
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            _ => {
                // Lost or outdated (a resize in flight): configure again and skip this frame.
                self.surface.configure(device, &self.config);
                return Ok(false);
            }
        };
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.config.width, self.config.height],
            pixels_per_point,
        };
        let mut encoder = device.create_command_encoder(&Default::default());
        let extra = self.painter.update_buffers(device, queue, &mut encoder, jobs, &screen);
        let view = frame.texture.create_view(&Default::default());
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("viewer"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            self.painter.render(&mut pass.forget_lifetime(), jobs, &screen);
        }
        queue.submit(extra.into_iter().chain([encoder.finish()]));
        queue.present(frame);
        Ok(false)
    }
}

/// The renderer's output, sampled as the sRGB it holds, as an egui texture.
fn register(painter: &mut egui_wgpu::Renderer, gpu: &Gpu, renderer: &Renderer) -> egui::TextureId {
    let view = renderer.output_texture().create_view(&wgpu::TextureViewDescriptor {
        format: Some(wgpu::TextureFormat::Rgba8UnormSrgb),
        usage: Some(wgpu::TextureUsages::TEXTURE_BINDING),
        ..Default::default()
    });
    painter.register_native_texture(&gpu.device, &view, wgpu::FilterMode::Linear)
}

/// The frame's figures: per-pass milliseconds, reflective coverage, A-buffer memory.
fn figures(ui: &mut egui::Ui, s: &FrameStats) {
    let pixels = s.width as f64 * s.height as f64;
    ui.label(format!(
        "{}×{}: reflective {:.1}%, traced {:.1}%",
        s.width,
        s.height,
        100.0 * s.reflective_pixels as f64 / pixels,
        100.0 * s.traced_pixels as f64 / pixels
    ));
    egui::Grid::new("passes").striped(true).show(ui, |ui| {
        for (name, ms) in &s.timings_ms.passes {
            ui.label(name);
            ui.label(format!("{ms:.2} ms"));
            ui.end_row();
        }
        ui.label("total");
        ui.label(format!("{:.2} ms", s.timings_ms.total));
        ui.end_row();
    });
    if s.abuffer.resolution > 0 {
        ui.label(s.abuffer.summary());
        ui.label(format!("voxels {}³: {} filled", s.voxels.resolution, s.voxels.filled));
    }
    if s.bvh.nodes > 0 {
        ui.label(s.bvh.summary());
    }
    if s.traced_pixels > 0 {
        ui.label(s.trace.summary(s.traced_pixels));
    }
}
