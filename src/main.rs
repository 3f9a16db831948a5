//! The `srrt` command line: see `srrt --help`.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use srrt::output::{ExrChannel, ImageFormat, save_exr, save_png, save_text};
use srrt::render::abuffer::AbufferLayout;
use srrt::render::debug::DebugPicture;
use srrt::render::stats::{Refresh, SequenceTimings};
use srrt::render::trace::{MAX_CHUNK_RAYS, TRACE_CHUNK_RAYS};
use srrt::render::{DEFAULT_ABUFFER, RenderSettings};
use srrt::{AdapterChoice, Camera, Gpu, Renderer, Scenario};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "srrt",
    version,
    about = "Real-time reflections by selective rasterized ray tracing (Frid Kastrati & Goswami, STAG 2016)",
    long_about = "Renders a scene with deferred shading and ray-traced reflections through a scene \
                  representation that the GPU rasterizer rebuilds every frame. Runs headless on any \
                  Vulkan device; without a GPU it uses Mesa's software Vulkan (lavapipe).\n\n\
                  SCENE is a built-in name (sphere, teapot, sponza, or sponza:PATH), a scene file \
                  (.toml) or a mesh (.obj, .gltf, .glb).",
    after_help = "Environment:\n  \
                  SRRT_ADAPTER        use the adapter whose name contains this text (as --adapter)\n  \
                  SRRT_SCENES         the folder holding crytek-sponza/ (default: ../shared/scenes)\n  \
                  SRRT_NO_TIMESTAMPS  1: time passes by the wall clock even where the GPU has timestamps; \
                  0: use timestamps even on a CPU adapter\n  \
                  RUST_LOG            log filter (default: srrt=info,warn), e.g. RUST_LOG=srrt=debug"
)]
struct Cli {
    /// Use the adapter whose name contains this text (also: SRRT_ADAPTER). Default: the best
    /// GPU, else lavapipe.
    #[arg(long, global = true)]
    adapter: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render one image of a scene.
    Render(RenderArgs),
    /// Print the adapter, the features the renderer uses and the limits it depends on.
    Info,
    /// Render the exact ground truth on the CPU (Embree; obvhs in a build without the `embree`
    /// feature): same camera, shading and textures.
    Reference(ReferenceArgs),
    /// Compare two images: Yee's perceptible pixels, FLIP mean, PSNR.
    Compare(CompareArgs),
    /// Run the paper's experiments (§4: Tables 1–3, Figures 5–8) and write tables (CSV, JSON),
    /// charts and report.md into a folder.
    Bench(BenchArgs),
    /// Open a window on a scene: fly or orbit, switch scenario, resolutions, bounces and the
    /// representation's debug pictures, play the animation, read the per-pass timings.
    View(ViewArgs),
    /// Gather the runs of scripts/gpu-bench.sh into one Markdown table: each run's per-pass
    /// milliseconds (NAME.stats.json from `render --stats`) and, where NAME.compare.json (from
    /// `compare --json`) lies beside it, its perceptible pixels against the bound. A run whose
    /// statistics are missing failed; its row gives the last error of NAME.log. Exits non-zero
    /// when a run failed or an image is over the bound, after writing the table.
    Summary(SummaryArgs),
}

#[derive(clap::Args)]
struct SummaryArgs {
    /// The runs' statistics files (NAME.stats.json), in the order of the table's rows.
    #[arg(required = true)]
    stats: Vec<PathBuf>,
    /// Perceptible pixels (Yee), % of the image, that an image may differ by from its expected
    /// one (the tests' bound against the reference: 0.55, the paper's Figure 8).
    #[arg(long, default_value_t = 0.55)]
    bound: f64,
    /// A text file (the adapter, the settings) shown above the table.
    #[arg(long)]
    info: Option<PathBuf>,
    /// Where to write the table (Markdown).
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
// The viewer's defaults are smaller, to stay interactive on a CPU.
#[command(mut_arg("width", |a| a.default_value("640")), mut_arg("height", |a| a.default_value("360")))]
#[command(mut_arg("abuffer", |a| a.default_value("512")))]
struct ViewArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// The scenario to start in (switchable in the window): none, full, selective or bvh, as
    /// for `render`.
    #[arg(long, value_enum, default_value_t = Scenario::Selective)]
    scenario: Scenario,
    /// The frames' size (they are shown scaled into the window).
    #[command(flatten)]
    size: SizeArgs,
    #[command(flatten)]
    representation: RepresentationArgs,
    /// Render --frames frames in the window, save the last frame's image here (PNG) and exit.
    #[arg(long, requires = "frames")]
    screenshot: Option<PathBuf>,
    /// With --screenshot: how many frames to render first.
    #[arg(long)]
    frames: Option<u32>,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Small settings (320×180, A-buffers 256², voxels 32³, one measured frame each) that
    /// finish in minutes on a CPU: a smoke test, not a measurement. Default: the paper's
    /// settings (1920×1080, A-buffers 1024², the scenes' own voxel grids, median of 5).
    #[arg(long)]
    quick: bool,
    /// Scenes to run, comma-separated (built-in names, scene files or meshes).
    #[arg(long, value_delimiter = ',', default_value = "sphere,teapot,sponza")]
    scenes: Vec<String>,
    /// Measured frames per figure (each figure is their median).
    #[arg(long)]
    repeat: Option<u32>,
    /// Frames rendered and discarded before measuring each scenario (they grow the pools).
    #[arg(long)]
    warmup: Option<u32>,
    /// Override the preset's image width.
    #[arg(long)]
    width: Option<u32>,
    /// Override the preset's image height.
    #[arg(long)]
    height: Option<u32>,
    /// Override the preset's A-buffer resolution M.
    #[arg(long)]
    abuffer: Option<u32>,
    /// Override the voxel resolution N of every scene.
    #[arg(long)]
    voxels: Option<u32>,
    /// The coverage sweep's steps (Figures 6–7): 1/N of the screen each (the paper: 32).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    coverage_steps: Option<u32>,
    /// The A-buffer layout of the tables and figures that use one (Table 1 and Figure 5 show
    /// both layouts, and the layouts table compares them, whichever is chosen).
    #[arg(long, value_enum, default_value_t = AbufferLayout::Packed)]
    layout: AbufferLayout,
    /// The scenario of the coverage sweep (Figures 6–7) and of Figure 8: selective (the
    /// paper's), full or bvh. The peers table measures every scenario whichever is chosen.
    #[arg(long, value_enum, default_value_t = Scenario::Selective)]
    scenario: Scenario,
    /// A moving scene whose view `flythrough` (else its first) the peers table measures in
    /// motion. Default: sponza-animated (quick: sphere-animated).
    #[arg(long)]
    flythrough: Option<String>,
    /// Frames of the flythrough, spread over its first 10 seconds; 0 leaves it out. Default: 5
    /// (quick: 2).
    #[arg(long)]
    flythrough_frames: Option<u32>,
    /// Output folder (created; existing files in it are replaced).
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
struct ReferenceArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    camera: CameraArgs,
    #[command(flatten)]
    size: SizeArgs,
    /// Samples per pixel on a regular grid (1: the pixel centre, exactly as the rasterizer).
    #[arg(long, default_value_t = 1)]
    spp: u32,
    /// Reflection bounces (the paper: 1).
    #[arg(long, default_value_t = 1)]
    bounces: u32,
    /// Seconds into the animation (moving objects and camera paths), as `render --time`.
    #[arg(long, default_value_t = 0.0)]
    time: f32,
    /// Instead of an image: trace exactly the reflection rays that `render --scenario
    /// selective` traces (made from the G-buffer, rendered on the GPU at this size) with Embree (or obvhs)
    /// on every core, closest hits only, and report rays per second.
    #[arg(long)]
    reflection_rays: bool,
    /// With --reflection-rays: A-buffer resolution M of the render whose rays are traced (the
    /// rays start a fixed fraction of an A-buffer texel off their surface).
    #[arg(long, default_value_t = DEFAULT_ABUFFER, requires = "reflection_rays")]
    abuffer: u32,
    /// With --reflection-rays: also write the figures as JSON here.
    #[arg(long, requires = "reflection_rays")]
    stats: Option<PathBuf>,
    /// Output image: .png (8-bit sRGB) or .exr (linear OpenEXR, full floats).
    #[arg(long, required_unless_present = "reflection_rays")]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
struct CompareArgs {
    /// The reference image (e.g. from `srrt reference`): PNG, or OpenEXR (linear; encoded to
    /// sRGB as the renderer encodes its output).
    reference: PathBuf,
    /// The image to judge (PNG or OpenEXR).
    test: PathBuf,
    /// Compare only where this image is white (e.g. the reflective pixels).
    #[arg(long)]
    mask: Option<PathBuf>,
    /// Write FLIP's error map here (PNG).
    #[arg(long)]
    diff: Option<PathBuf>,
    /// Write where the perceptible pixels are here (PNG): the test image in grey, Yee's
    /// perceptibly different pixels in red.
    #[arg(long)]
    perceptible: Option<PathBuf>,
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    camera: CameraArgs,
    /// none: deferred shading only; full: Hu et al. 2014, every pixel traced; selective: the
    /// paper, reflective pixels only; bvh: the peer, the reflective pixels traced through a BVH
    /// (built on the CPU, traversed on the GPU) instead of the rasterized representation.
    #[arg(long, value_enum, default_value_t = Scenario::Selective)]
    scenario: Scenario,
    #[command(flatten)]
    size: SizeArgs,
    #[command(flatten)]
    representation: RepresentationArgs,
    /// Also write pictures of the representation: `voxels` (occupancy coloured by dominant
    /// axis, seen down x, y and z) or `abuffer` (per-axis list-length heat maps), next to --out.
    #[arg(long, value_enum)]
    debug: Vec<DebugPicture>,
    /// Frames rendered and discarded first, so timings exclude shader compilation.
    #[arg(long, default_value_t = 1)]
    warmup: u32,
    /// Measured frames (static camera); the statistics report each pass's median.
    #[arg(long, default_value_t = 1)]
    repeat: u32,
    /// Frames of animation to render: writes OUT_0000.png, OUT_0001.png, … and, with --stats,
    /// one JSON line of statistics per frame.
    #[arg(long, default_value_t = 1)]
    frames: u32,
    /// Frames per second of animation time (frame i is at --time + i / fps seconds).
    #[arg(long, default_value_t = 30.0)]
    fps: f32,
    /// Seconds into the animation of the first frame.
    #[arg(long, default_value_t = 0.0)]
    time: f32,
    /// Output image: .png (8-bit sRGB) or .exr (OpenEXR: the linear frame before sRGB encoding,
    /// half floats, with the --aov buffers as extra channels).
    #[arg(long)]
    out: PathBuf,
    /// Also write these buffers, comma-separated, as OpenEXR channels: into --out when it is
    /// .exr, else into OUT_aov.exr beside it (with the linear colour).
    #[arg(long, value_enum, value_delimiter = ',')]
    aov: Vec<srrt::render::aov::Aov>,
    /// Also write the frame's statistics (timings, memory, pixel counts) as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Also write the reflective pixels as a white-on-black mask (for `compare --mask`).
    #[arg(long)]
    reflective_mask: Option<PathBuf>,
}

/// The scene and its view (`render`, `view`, `reference`).
#[derive(clap::Args)]
struct SceneArgs {
    /// Scene: sphere, teapot, sponza (moving: sphere-animated, teapot-animated,
    /// sponza-animated), sponza:PATH, a .toml scene file or an .obj/.gltf/.glb mesh.
    #[arg(long, default_value = "sphere")]
    scene: String,
    /// Named view of the scene (default: its first).
    #[arg(long)]
    view: Option<String>,
}

impl SceneArgs {
    fn load(&self) -> Result<srrt::Scene> {
        srrt::scene::load(&self.scene)
    }
}

/// The image size (`render`, `view`, `reference`).
#[derive(clap::Args)]
struct SizeArgs {
    /// Image width, pixels (the paper: 1920).
    #[arg(long, default_value_t = 1920)]
    width: u32,
    /// Image height, pixels (the paper: 1080).
    #[arg(long, default_value_t = 1080)]
    height: u32,
}

/// How the representation is built and traced (`render`, `view`).
#[derive(clap::Args)]
struct RepresentationArgs {
    /// Voxel grid resolution N (default: the scene's; 64, or 256 for Sponza, as the paper).
    #[arg(long)]
    voxels: Option<u32>,
    /// A-buffer resolution M (M² texels per axis).
    #[arg(long, default_value_t = DEFAULT_ABUFFER)]
    abuffer: u32,
    /// A-buffer layout: packed (ours: contiguous per texel, sorted by depth, exact memory) or
    /// paged (the paper's linked lists of 4-entry pages).
    #[arg(long, value_enum, default_value_t = AbufferLayout::Packed)]
    layout: AbufferLayout,
    /// Reflection bounces per traced pixel (the paper: 1).
    #[arg(long, default_value_t = 1)]
    bounces: u32,
    /// What each frame rebuilds of the voxels and A-buffers: all (every frame, as the paper
    /// measures) or moving (the static meshes' part is built once and kept, whatever the camera
    /// does; each frame rebuilds only the moving meshes' part).
    #[arg(long, value_enum, default_value_t = Refresh::Moving)]
    refresh: Refresh,
    /// Rays per submission of the trace: a long trace is split into submissions of at most
    /// this many rays, so that none runs for seconds on a GPU with a watchdog (64 to 4194240).
    #[arg(long, default_value_t = TRACE_CHUNK_RAYS, value_parser = clap::value_parser!(u32).range(64..=MAX_CHUNK_RAYS as i64))]
    trace_chunk: u32,
}

impl RepresentationArgs {
    fn settings(&self, size: &SizeArgs) -> RenderSettings {
        RenderSettings {
            voxels: self.voxels,
            abuffer: self.abuffer,
            layout: self.layout,
            bounces: self.bounces,
            refresh: self.refresh,
            trace_chunk: self.trace_chunk,
            ..RenderSettings::new(size.width, size.height)
        }
    }
}

impl From<&RenderArgs> for RenderSettings {
    fn from(args: &RenderArgs) -> RenderSettings {
        args.representation.settings(&args.size)
    }
}

impl From<&ViewArgs> for RenderSettings {
    fn from(args: &ViewArgs) -> RenderSettings {
        args.representation.settings(&args.size)
    }
}

/// The camera from the command line, over the scene's view.
#[derive(clap::Args)]
struct CameraArgs {
    /// Put the camera here instead of the view's eye (world units; the view's path is dropped).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point)]
    eye: Option<glam::Vec3>,
    /// Look at this point instead of the view's target (the view's path is dropped).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point)]
    target: Option<glam::Vec3>,
    /// Vertical field of view, degrees (0 to 180), instead of the view's.
    #[arg(long, value_name = "DEGREES")]
    fov: Option<f32>,
}

impl CameraArgs {
    /// `view` with what the command line sets.
    fn apply(&self, view: &srrt::View) -> Result<srrt::View> {
        let mut v = view.clone();
        if self.eye.is_some() || self.target.is_some() {
            v.path = None;
        }
        v.eye = self.eye.unwrap_or(v.eye);
        v.target = self.target.unwrap_or(v.target);
        if let Some(fov) = self.fov {
            if !(fov > 0.0 && fov < 180.0) {
                anyhow::bail!("--fov must be between 0 and 180 degrees, not {fov}");
            }
            v.fov_y_deg = fov;
        }
        if (v.target - v.eye).length() <= 0.0 {
            anyhow::bail!("the camera's eye and target are the same point ({})", v.eye);
        }
        Ok(v)
    }
}

/// "X,Y,Z" → a point.
fn parse_point(text: &str) -> std::result::Result<glam::Vec3, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let numbers: Vec<f32> = parts.iter().filter_map(|p| p.parse().ok()).collect();
    match numbers[..] {
        [x, y, z] if parts.len() == 3 && numbers.iter().all(|n| n.is_finite()) => Ok(glam::Vec3::new(x, y, z)),
        _ => Err(format!("expected three numbers X,Y,Z (say 0,1.5,4), not '{text}'")),
    }
}

fn main() {
    quiet_missing_runtime_dir();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("srrt=info,warn,usvg=error"))
        .format_timestamp(None)
        .init();
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    let choice = AdapterChoice::from_env_or(cli.adapter);
    match cli.command {
        Command::Info => {
            let gpu = Gpu::new(&choice)?;
            println!("{}", gpu.describe());
            Ok(())
        }
        Command::Render(args) => render(&choice, args),
        Command::Compare(args) => compare(args),
        Command::Reference(args) if args.reflection_rays => reflection_rays(&choice, args),
        Command::Reference(args) => reference(args),
        Command::Bench(args) => bench(&choice, args),
        Command::Summary(args) => summary(args),
        Command::View(args) => {
            let scene = args.scene.load()?;
            scene.view(args.scene.view.as_deref())?;
            let options = srrt::viewer::ViewerOptions {
                adapter: choice,
                settings: RenderSettings::from(&args),
                view: args.scene.view,
                scenario: args.scenario,
                screenshot: args.screenshot.map(|p| (p, args.frames.unwrap_or(1).max(1))),
            };
            srrt::viewer::run(scene, options)
        }
    }
}

/// Mesa's Vulkan drivers (through libwayland) print "error: XDG_RUNTIME_DIR is invalid or not
/// set in the environment." on a machine without a desktop session, though nothing is wrong
/// for a headless renderer: point it at the temporary directory so that a clean run prints no
/// error. A desktop session's own directory is kept.
fn quiet_missing_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none_or(|d| !std::path::Path::new(&d).is_dir()) {
        // SAFETY: called first thing in main, before any other thread exists.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
    }
}

fn bench(choice: &AdapterChoice, args: BenchArgs) -> Result<()> {
    use srrt::experiments::BenchSettings;
    let mut settings = if args.quick {
        BenchSettings::quick(args.scenes)
    } else {
        BenchSettings::paper(args.scenes)
    };
    settings.repeat = args.repeat.unwrap_or(settings.repeat).max(1);
    settings.warmup = args.warmup.unwrap_or(settings.warmup);
    settings.width = args.width.unwrap_or(settings.width);
    settings.height = args.height.unwrap_or(settings.height);
    settings.abuffer = args.abuffer.unwrap_or(settings.abuffer);
    settings.voxels = args.voxels.or(settings.voxels);
    settings.coverage_steps = args.coverage_steps.unwrap_or(settings.coverage_steps);
    settings.layout = args.layout;
    settings.scenario = args.scenario;
    settings.flythrough = args.flythrough.unwrap_or(settings.flythrough);
    settings.flythrough_frames = args.flythrough_frames.unwrap_or(settings.flythrough_frames);
    let gpu = Gpu::new(choice)?;
    log::info!("adapter: {} ({:?})", gpu.info.name, gpu.info.device_type);
    let command: Vec<String> = std::env::args().collect();
    let results = srrt::experiments::run(&gpu, &settings, &command.join(" "), &args.out)?;
    println!(
        "{}: report of {} scene(s) in {:.1} min",
        args.out.join("report.md").display(),
        results.scenes.len(),
        results.seconds / 60.0
    );
    Ok(())
}

fn summary(args: SummaryArgs) -> Result<()> {
    let info = args
        .info
        .as_deref()
        .map(|p| std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display())))
        .transpose()?;
    let s = srrt::experiments::summary::summarize(&args.stats, args.bound, info.as_deref())?;
    save_text(&args.out, &s.markdown)?;
    println!("{}: {} runs", args.out.display(), args.stats.len());
    if !s.problems.is_empty() {
        anyhow::bail!(
            "{} of {} runs: {}",
            s.problems.len(),
            args.stats.len(),
            s.problems.join("; ")
        );
    }
    Ok(())
}

fn reference(args: ReferenceArgs) -> Result<()> {
    let t0 = Instant::now();
    let scene = args.scene.load()?.at(args.time);
    let view = args.camera.apply(scene.view(args.scene.view.as_deref())?)?;
    let settings = srrt::reference::ReferenceSettings {
        width: args.size.width,
        height: args.size.height,
        spp: args.spp,
        bounces: args.bounces,
    };
    let out = args.out.expect("clap requires --out without --reflection-rays");
    match ImageFormat::of(&out)? {
        ImageFormat::Png => save_png(&out, &srrt::reference::render(&scene, &view, &settings, true)?)?,
        ImageFormat::Exr => {
            let linear = srrt::reference::render_linear(&scene, &view, &settings, true)?;
            let channel = |c: usize| linear.iter().map(|p| p[c]).collect();
            let rgb = ["R", "G", "B"].iter().enumerate();
            let channels = rgb.map(|(c, name)| ExrChannel::float(name, channel(c))).collect();
            save_exr(&out, args.size.width, args.size.height, channels)?;
        }
    }
    println!(
        "{}: reference of {} {}×{}, {} spp, {} bounce(s), in {:.1} s",
        out.display(),
        scene.name,
        args.size.width,
        args.size.height,
        args.spp,
        args.bounces,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `reference --reflection-rays`: the CPU ray tracer on the rays the renderer traces.
fn reflection_rays(choice: &AdapterChoice, args: ReferenceArgs) -> Result<()> {
    let scene = args.scene.load()?;
    let view = args
        .camera
        .apply(scene.view(args.scene.view.as_deref())?)?
        .at(args.time);
    let gpu = Gpu::new(choice)?;
    let settings = RenderSettings {
        abuffer: args.abuffer,
        ..RenderSettings::new(args.size.width, args.size.height)
    };
    let mut renderer = Renderer::with_settings(&gpu, &scene, settings)?;
    renderer.set_time(args.time);
    let camera = Camera::new(&view, args.size.width, args.size.height, scene.bounds_at(args.time));
    // The G-buffer is the same in every scenario; `none` makes it without tracing.
    renderer.render(&camera, &view.name, Scenario::None)?;
    let rays = renderer.reflection_rays()?;
    let (_, stats) = srrt::reference::trace_rays(&scene.at(args.time), &rays)?;
    println!(
        "{} {}×{}: {} reflection rays traced by {} on {} threads in {:.1} ms ({:.2} Mrays/s; BVH built in {:.1} ms), {} hit",
        scene.name,
        args.size.width,
        args.size.height,
        stats.rays,
        srrt::reference::accel::ENGINE,
        stats.threads,
        stats.trace_ms,
        stats.mrays_per_s,
        stats.build_ms,
        stats.hits
    );
    if let Some(path) = &args.stats {
        save_text(path, &serde_json::to_string_pretty(&stats)?)?;
    }
    Ok(())
}

/// A picture written only as PNG must be named so.
fn png_path(path: &Path) -> Result<()> {
    if ImageFormat::of(path)? != ImageFormat::Png {
        anyhow::bail!("{}: this picture is written as PNG; name it .png", path.display());
    }
    Ok(())
}

fn compare(args: CompareArgs) -> Result<()> {
    for path in args.diff.iter().chain(&args.perceptible) {
        png_path(path)?;
    }
    let reference = srrt::output::open_rgb8(&args.reference)?;
    let test = srrt::output::open_rgb8(&args.test)?;
    let open = |p: &Path| image::open(p).with_context(|| format!("cannot read image {}", p.display()));
    let mask = args.mask.as_deref().map(open).transpose()?.map(|m| m.to_luma8());
    let (comparison, images) = srrt::metrics::compare(&reference, &test, mask.as_ref())
        .with_context(|| format!("comparing {} with {}", args.test.display(), args.reference.display()))?;
    if let Some(path) = &args.diff {
        save_png(path, &images.flip)?;
    }
    if let Some(path) = &args.perceptible {
        save_png(path, &images.perceptible)?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&comparison)?);
    } else {
        println!("{comparison}");
    }
    Ok(())
}

fn render(choice: &AdapterChoice, args: RenderArgs) -> Result<()> {
    let t0 = Instant::now();
    let format = ImageFormat::of(&args.out)?;
    if let Some(mask) = &args.reflective_mask {
        png_path(mask)?;
    }
    let scene = args.scene.load()?;
    log::info!(
        "scene '{}': {} triangles, {} materials, {} textures, {} lights (loaded in {:.1} s)",
        scene.name,
        scene.triangle_count(),
        scene.materials.len(),
        scene.textures.len(),
        scene.lights.len(),
        t0.elapsed().as_secs_f64()
    );
    if scene.report.degenerate_triangles > 0 {
        log::info!("skipped {} degenerate triangles", scene.report.degenerate_triangles);
    }
    let view = args.camera.apply(scene.view(args.scene.view.as_deref())?)?;
    if !(args.fps.is_finite() && args.fps > 0.0) {
        anyhow::bail!("--fps must be a positive number, not {}", args.fps);
    }
    let gpu = Gpu::new(choice)?;
    log::info!("adapter: {} ({:?})", gpu.info.name, gpu.info.device_type);
    let mut renderer = Renderer::with_settings(&gpu, &scene, RenderSettings::from(&args))?;
    let frames = args.frames.max(1);
    let sequence = frames > 1;
    // A frame is seconds on a CPU: show the frames (warm-up and measured) as they go.
    let total = args.warmup + frames * args.repeat.max(1);
    let bar = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template("frames {bar:30} {pos}/{len} ({elapsed}, eta {eta})")
            .expect("valid template"),
    );
    // A sequence's statistics go out a JSON line per frame as it is made: nothing is lost if a
    // later frame fails.
    let mut lines = match (&args.stats, sequence) {
        (Some(path), true) => Some(std::io::BufWriter::new(
            std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?,
        )),
        _ => None,
    };
    let mut times = SequenceTimings::default();
    for frame in 0..frames {
        let t = args.time + frame as f32 / args.fps;
        renderer.set_time(t);
        let camera = Camera::new(&view.at(t), args.size.width, args.size.height, scene.bounds_at(t));
        let warmup = if frame == 0 { args.warmup } else { 0 };
        let stats = renderer.measure(&camera, &view.name, args.scenario, (warmup, args.repeat), || bar.inc(1))?;
        let out = if sequence {
            numbered(&args.out, frame)
        } else {
            args.out.clone()
        };
        write_frame(&renderer, &camera, &args, format, &out)?;
        if let Some(w) = &mut lines {
            use std::io::Write;
            let mut line = serde_json::to_value(&stats)?;
            line["frame"] = frame.into();
            writeln!(w, "{}", serde_json::to_string(&line)?)?;
            w.flush()?;
        } else if let Some(path) = &args.stats {
            save_text(path, &serde_json::to_string_pretty(&stats)?)?;
        }
        times.add(&stats.timings_ms);
        if !sequence {
            bar.finish_and_clear();
            println!("{}: {}", out.display(), stats.report());
        }
    }
    bar.finish_and_clear();
    if sequence {
        println!(
            "{} … {}: {frames} frames of {} at {} fps from t = {} s",
            numbered(&args.out, 0).display(),
            numbered(&args.out, frames - 1).display(),
            scene.name,
            args.fps,
            args.time
        );
        println!("ms mean / p95: {}", times.summary());
    }
    Ok(())
}

/// `out.png` → `out_0007.png`: frame `i` of a sequence.
fn numbered(out: &Path, i: u32) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("out");
    let ext = out.extension().and_then(|s| s.to_str()).unwrap_or("png");
    out.with_file_name(format!("{stem}_{i:04}.{ext}"))
}

/// Writes a frame's image and the pictures asked for beside it (`OUT_voxels.png`, …).
fn write_frame(renderer: &Renderer, camera: &Camera, args: &RenderArgs, format: ImageFormat, out: &Path) -> Result<()> {
    let beside_as = |suffix: &str, ext: &str| {
        out.with_file_name(format!(
            "{}_{suffix}.{ext}",
            out.file_stem().and_then(|s| s.to_str()).unwrap_or("out")
        ))
    };
    let beside = |suffix: &str| beside_as(suffix, "png");
    let exr = |path: &Path| {
        let channels = srrt::render::aov::exr_channels(renderer, camera, &args.aov)?;
        save_exr(path, renderer.width(), renderer.height(), channels)
    };
    match format {
        ImageFormat::Exr => exr(out)?,
        ImageFormat::Png => {
            save_png(out, &renderer.read_output()?)?;
            if !args.aov.is_empty() {
                exr(&beside_as("aov", "exr"))?;
            }
        }
    }
    for &which in &args.debug {
        let Some(picture) = renderer.debug_picture(which)? else {
            anyhow::bail!("--debug needs a scenario that builds the representation (full or selective)");
        };
        let path = beside(which.name());
        save_png(&path, &picture)?;
        if args.frames <= 1 {
            println!("{}: {} debug picture", path.display(), which.name());
        }
    }
    if let Some(path) = &args.reflective_mask {
        let path = if args.frames > 1 { beside("mask") } else { path.clone() };
        save_png(&path, &renderer.read_gbuffer()?.reflective_mask())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// Every flag and argument of every command says what it is in `--help`.
    #[test]
    fn every_argument_has_a_help_line() {
        let cli = Cli::command();
        let mut missing = Vec::new();
        for command in std::iter::once(&cli).chain(cli.get_subcommands()) {
            for arg in command.get_arguments() {
                let builtin = matches!(arg.get_id().as_str(), "help" | "version");
                if !builtin && arg.get_help().is_none() && arg.get_long_help().is_none() {
                    missing.push(format!("{} --{}", command.get_name(), arg.get_id()));
                }
            }
        }
        assert!(missing.is_empty(), "no help line: {missing:?}");
    }

    #[test]
    fn points_parse_and_bad_ones_say_what_was_expected() {
        assert_eq!(parse_point("0, 1.5,-4").unwrap(), glam::Vec3::new(0.0, 1.5, -4.0));
        for bad in ["1,2", "1,2,3,4", "a,b,c", "1,NaN,2", ""] {
            let e = parse_point(bad).unwrap_err();
            assert!(e.contains("X,Y,Z") && e.contains(bad), "{e}");
        }
    }
}
