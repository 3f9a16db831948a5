//! srrt in the browser: the library's renderer on the page's WebGPU device, which has no
//! ray-tracing API. The page (`index.html`, `main.js`) owns the loop and the controls; this
//! crate holds the scene, the renderer and the camera, and renders one frame per call. Every
//! readback inside a frame is awaited (`Renderer::render_async`): a page cannot block.

use srrt::render::RenderSettings;
use srrt::render::representation::abuffer::AbufferLayout;
use srrt::scene::control::{CameraControl, Mode};
use srrt::{AdapterChoice, Camera, Gpu, Renderer, Scenario, Scene};
use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// The page's state behind [`Page`]'s handle.
struct State {
    /// One device for the page's lifetime (a renderer borrows it).
    gpu: &'static Gpu,
    scene: Scene,
    settings: RenderSettings,
    scenario: Scenario,
    /// Built on the first frame after the scene, size or layout changed.
    renderer: Option<Renderer<'static>>,
    control: CameraControl,
    time: f32,
    /// The last frame, RGBA8 holding sRGB values.
    pixels: Vec<u8>,
}

#[wasm_bindgen]
pub struct Page {
    /// Taken out while a frame renders: JavaScript awaits each frame before it calls again,
    /// and a call meanwhile is refused ("busy") rather than interleaved.
    state: Rc<RefCell<Option<State>>>,
}

const BUSY: &str = "busy: a frame is rendering (await render() first)";

fn error(e: anyhow::Error) -> JsError {
    JsError::new(&format!("{e:#}"))
}

fn parse<T: clap::ValueEnum>(what: &str, name: &str) -> Result<T, JsError> {
    T::from_str(name, true).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        JsError::new(&format!("{what} '{name}': expected one of {}", names.join(", ")))
    })
}

impl State {
    fn set_scene(&mut self, scene: Scene) {
        let size = scene.bounds().diagonal();
        self.control = CameraControl::new(&scene.views[0], size);
        self.scene = scene;
        self.renderer = None;
        self.time = 0.0;
    }

    async fn render(&mut self) -> anyhow::Result<String> {
        if self.renderer.is_none() {
            self.renderer = Some(Renderer::with_settings(self.gpu, &self.scene, self.settings)?);
        }
        let renderer = self.renderer.as_mut().expect("built above");
        let view = &self.scene.views[0];
        let shown = self.control.view(view, self.time);
        renderer.set_time(self.time);
        let camera = Camera::new(
            &shown,
            self.settings.width,
            self.settings.height,
            self.scene.bounds_at(self.time),
        );
        let stats = renderer.render_async(&camera, &view.name, self.scenario).await?;
        self.pixels = renderer.read_output_async().await?.into_raw();
        Ok(serde_json::to_string(&stats)?)
    }
}

/// Hands the scene loaders a file the page fetched (a browser has no file system): Sponza's
/// OBJ, MTL and textures before `load_builtin("sponza:DIR")`.
#[wasm_bindgen]
pub fn provide_file(path: &str, bytes: Vec<u8>) {
    srrt::scene::files::provide(Path::new(path), bytes);
}

/// Lets the provided files go, once their scene is loaded.
#[wasm_bindgen]
pub fn forget_files() {
    srrt::scene::files::forget_provided();
}

#[wasm_bindgen]
impl Page {
    /// Opens the browser's WebGPU device and loads the built-in scene `scene`.
    pub async fn open(scene: String, width: u32, height: u32) -> Result<Page, JsError> {
        console_error_panic_hook::set_once();
        let _ = log::set_logger(&CONSOLE).map(|()| log::set_max_level(log::LevelFilter::Info));
        let gpu = Gpu::new_async(&AdapterChoice::default()).await.map_err(error)?;
        let scene = srrt::scene::load(&scene).map_err(error)?;
        let control = CameraControl::new(&scene.views[0], scene.bounds().diagonal());
        let state = State {
            gpu: Box::leak(Box::new(gpu)),
            scene,
            settings: RenderSettings::new(width, height),
            scenario: Scenario::Selective,
            renderer: None,
            control,
            time: 0.0,
            pixels: Vec::new(),
        };
        Ok(Page {
            state: Rc::new(RefCell::new(Some(state))),
        })
    }

    fn state(&self) -> Result<std::cell::RefMut<'_, State>, JsError> {
        std::cell::RefMut::filter_map(self.state.borrow_mut(), Option::as_mut).map_err(|_| JsError::new(BUSY))
    }

    /// The adapter's name, and whether passes are timed on the GPU.
    pub fn adapter(&self) -> Result<String, JsError> {
        let s = self.state()?;
        let timing = if s.gpu.has_timestamps() {
            "GPU timestamps"
        } else {
            "wall clock"
        };
        Ok(format!("{} ({timing})", s.gpu.info.name))
    }

    /// A built-in scene: `sphere`, `teapot`, `sphere-animated`, `teapot-animated`, `glossy`,
    /// or `sponza:DIR` once its files are provided.
    pub fn load_builtin(&self, name: &str) -> Result<(), JsError> {
        let scene = srrt::scene::load(name).map_err(error)?;
        self.state()?.set_scene(scene);
        Ok(())
    }

    /// A glTF file's bytes (GLB, or `.gltf` with its buffers and images embedded).
    pub fn load_gltf(&self, name: &str, bytes: &[u8]) -> Result<(), JsError> {
        let path = Path::new(name);
        let scene = srrt::scene::gltf::load_bytes(bytes, path, None)
            .and_then(|b| b.finish(path.file_stem().and_then(|s| s.to_str()).unwrap_or(name), path))
            .map_err(error)?;
        self.state()?.set_scene(scene);
        Ok(())
    }

    /// `none`, `full`, `selective` or `bvh`.
    pub fn set_scenario(&self, name: &str) -> Result<(), JsError> {
        let scenario = parse("scenario", name)?;
        self.state()?.scenario = scenario;
        Ok(())
    }

    /// `packed` or `paged`.
    pub fn set_layout(&self, name: &str) -> Result<(), JsError> {
        let layout: AbufferLayout = parse("layout", name)?;
        let mut s = self.state()?;
        if s.settings.layout != layout {
            s.settings.layout = layout;
            s.renderer = None;
        }
        Ok(())
    }

    /// The frame's size in pixels.
    pub fn set_size(&self, width: u32, height: u32) -> Result<(), JsError> {
        let mut s = self.state()?;
        if (s.settings.width, s.settings.height) != (width, height) {
            (s.settings.width, s.settings.height) = (width, height);
            s.renderer = None;
        }
        Ok(())
    }

    /// Snap the G-buffer's vertices to 1/16 pixel (as `srrt render --snap-vertices`), so that
    /// the page's frames can be compared with lavapipe's pixel for pixel.
    pub fn set_snap_vertices(&self, on: bool) -> Result<(), JsError> {
        let mut s = self.state()?;
        if s.settings.snap_vertices != on {
            s.settings.snap_vertices = on;
            s.renderer = None;
        }
        Ok(())
    }

    /// `orbit`, `fly` or `path` (the view's own camera path, moved by the time).
    pub fn set_camera(&self, mode: &str) -> Result<(), JsError> {
        let mode = match mode {
            "orbit" => Mode::Orbit,
            "fly" => Mode::Fly,
            "path" => Mode::Path,
            _ => return Err(JsError::new(&format!("camera '{mode}': expected orbit, fly or path"))),
        };
        let mut s = self.state()?;
        let current = s.control.view(&s.scene.views[0], s.time);
        s.control.set_mode(mode, &current);
        Ok(())
    }

    /// A mouse drag of `(dx, dy)` pixels turns the camera; `zoom` steps (> 0: closer) move an
    /// orbit camera.
    pub fn turn(&self, dx: f32, dy: f32, zoom: f32) -> Result<(), JsError> {
        let mut s = self.state()?;
        s.control.drag(dx, dy);
        s.control.zoom(zoom);
        Ok(())
    }

    /// Moves a fly camera: `(right, up, forward)` in −1..1, for `dt` seconds.
    pub fn fly(&self, right: f32, up: f32, forward: f32, dt: f32) -> Result<(), JsError> {
        self.state()?.control.fly(glam::Vec3::new(right, up, forward), dt);
        Ok(())
    }

    /// The animation's time in seconds (the moving meshes, a camera path).
    pub fn set_time(&self, t: f32) -> Result<(), JsError> {
        self.state()?.time = t;
        Ok(())
    }

    /// Whether the scene moves (its meshes or its view's camera path).
    pub fn animated(&self) -> Result<bool, JsError> {
        let s = self.state()?;
        Ok(s.scene.is_animated() || s.scene.views[0].path.is_some())
    }

    /// Renders one frame; resolves to its statistics (`srrt render --stats`'s JSON).
    pub fn render(&self) -> js_sys::Promise {
        let state = self.state.clone();
        wasm_bindgen_futures::future_to_promise(async move {
            let mut s = state.borrow_mut().take().ok_or_else(|| JsError::new(BUSY))?;
            let frame = s.render().await;
            *state.borrow_mut() = Some(s);
            Ok(JsValue::from_str(&frame.map_err(error)?))
        })
    }

    /// The last frame's pixels, RGBA8 (sRGB), row by row from the top.
    pub fn pixels(&self) -> Result<Vec<u8>, JsError> {
        Ok(self.state()?.pixels.clone())
    }
}

/// `log` into the browser's console.
struct Console;
static CONSOLE: Console = Console;

impl log::Log for Console {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Info
    }

    fn log(&self, record: &log::Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let line = JsValue::from_str(&format!("{}: {}", record.target(), record.args()));
        match record.level() {
            log::Level::Error => web_sys::console::error_1(&line),
            log::Level::Warn => web_sys::console::warn_1(&line),
            _ => web_sys::console::log_1(&line),
        }
    }

    fn flush(&self) {}
}
