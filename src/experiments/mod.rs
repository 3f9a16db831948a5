//! The paper's evaluation (§4) as one command, `srrt bench`: Table 1 and Figure 5 (A-buffer
//! memory), Tables 2–3 (per-stage milliseconds of the three scenarios and their speed-ups),
//! Figures 6–7 (ray-tracing time against screen coverage) and Figure 8 (the method against the
//! exact reference), and beyond the paper the peers table (the method beside a GPU BVH and
//! Embree on the same rays, on static views and a flythrough in motion), written as CSV, JSON,
//! charts and a `report.md`.
//!
//! Measured as the paper measures (§4.3.1): a static camera, pools pre-grown by warm-up frames
//! (which also compile the shaders), each figure the median of R frames.

pub mod fit;
pub mod paper;
mod plot;
mod report;
pub mod summary;
mod table;
mod tables;

use crate::gpu::Gpu;
use crate::metrics::Comparison;
use crate::output::{save_png, save_text};
use crate::reference::{self, ReferenceSettings};
use crate::render::Refresh;
use crate::render::frame::stats::Pass;
use crate::render::representation::abuffer::AbufferLayout;
use crate::render::trace::TraceStats;
use crate::render::{FrameStats, RenderSettings, Renderer, Scenario};
use crate::scene::Camera;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `srrt bench` runs.
#[derive(Clone, Debug, Serialize)]
pub struct BenchSettings {
    pub scenes: Vec<String>,
    pub width: u32,
    pub height: u32,
    /// A-buffer resolution M.
    pub abuffer: u32,
    /// The layout of the main measurements (the layouts table measures both).
    pub layout: AbufferLayout,
    /// Voxel resolution N for every scene; `None`: each scene's own (the paper's 64 / 64 / 256).
    pub voxels: Option<u32>,
    pub warmup: u32,
    pub repeat: u32,
    /// The screen-coverage sweep runs in steps of 1/`coverage_steps` of the screen (the paper: 32).
    pub coverage_steps: u32,
    /// The scenario of the coverage sweep (Figures 6–7) and of Figure 8 (the paper's:
    /// `selective`; `bvh` and `full` measure the others the same way).
    pub scenario: Scenario,
    /// A moving scene whose view `flythrough` (else its first) the peers table also measures in
    /// motion, and over how many frames (spread over [`FLYTHROUGH_SECONDS`]); 0 frames: none.
    pub flythrough: String,
    pub flythrough_frames: u32,
    /// Every frame's first bounce on the screen first (`--screen-space on`; the paper: off).
    pub screen_space: bool,
    /// Rays per glossy pixel and the denoiser (`--glossy-rays`, `--denoise`).
    pub glossy_rays: u32,
    pub denoise: bool,
    /// `quick` or `paper`.
    pub preset: String,
}

/// The stretch of animation the flythrough's frames are spread over.
pub const FLYTHROUGH_SECONDS: f32 = 10.0;

impl BenchSettings {
    /// The paper's settings (§4): 1920×1080, A-buffers 1024², the scenes' own voxel grids,
    /// median of 5, coverage in 1/32 steps.
    pub fn paper(scenes: Vec<String>) -> BenchSettings {
        BenchSettings {
            scenes,
            width: 1920,
            height: 1080,
            abuffer: crate::render::DEFAULT_ABUFFER,
            layout: AbufferLayout::Packed,
            voxels: None,
            warmup: 1,
            repeat: 5,
            coverage_steps: 32,
            scenario: Scenario::Selective,
            flythrough: "sponza-animated".into(),
            flythrough_frames: 5,
            screen_space: false,
            glossy_rays: 1,
            denoise: true,
            preset: "paper".into(),
        }
    }

    /// Small enough to finish in a few minutes on a CPU (a smoke test, not a measurement).
    pub fn quick(scenes: Vec<String>) -> BenchSettings {
        BenchSettings {
            width: 320,
            height: 180,
            abuffer: 256,
            voxels: Some(32),
            repeat: 1,
            flythrough: "sphere-animated".into(),
            flythrough_frames: 2,
            preset: "quick".into(),
            ..BenchSettings::paper(scenes)
        }
    }

    /// Progress units (frames, and one for each reference image) that one scene takes.
    fn units_per_scene(&self) -> u64 {
        // None, full and selective, full and selective in the other layout, bvh, selective
        // with --refresh moving, selective and bvh with the screen-space stage switched; Embree.
        let scenarios = 9 * (self.warmup + self.repeat) as u64 + 1;
        let sweep = self.warmup as u64 + (self.coverage_steps as u64 + 1) * self.repeat as u64;
        scenarios + sweep + 1
    }

    /// Progress units of the flythrough: six runs' frames (and warm-up).
    fn units_of_flythrough(&self) -> u64 {
        match self.flythrough_frames {
            0 => 0,
            n => FLYTHROUGH_RUNS.len() as u64 * (self.warmup + n) as u64,
        }
    }
}

/// The machine a run measured, for the report.
#[derive(Clone, Debug, Serialize)]
pub struct Machine {
    pub cpu: String,
    pub cores: usize,
    pub memory_gib: f64,
    pub os: String,
    pub adapter: String,
    pub adapter_type: String,
    pub driver: String,
}

impl Machine {
    fn describe(gpu: &Gpu) -> Machine {
        let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
        let field = |text: &str, key: &str| {
            text.lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split(':').nth(1))
                .map(|v| v.trim().to_string())
        };
        let cpuinfo = read("/proc/cpuinfo");
        let memory_kib = field(&read("/proc/meminfo"), "MemTotal")
            .and_then(|v| v.trim_end_matches("kB").trim().parse::<f64>().ok())
            .unwrap_or(0.0);
        let os = read("/etc/os-release")
            .lines()
            .find_map(|l| l.strip_prefix("PRETTY_NAME=").map(str::to_string))
            .unwrap_or_else(|| std::env::consts::OS.to_string());
        Machine {
            cpu: field(&cpuinfo, "model name").unwrap_or_else(|| "unknown CPU".into()),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            memory_gib: memory_kib / (1024.0 * 1024.0),
            os: os.trim_matches('"').to_string(),
            adapter: gpu.info.name.clone(),
            adapter_type: format!("{:?}", gpu.info.device_type),
            driver: format!("{} {}", gpu.info.driver, gpu.info.driver_info)
                .trim()
                .to_string(),
        }
    }
}

/// One step of the screen-coverage sweep (Figures 6–7).
#[derive(Clone, Debug, Serialize)]
pub struct CoveragePoint {
    pub scene: String,
    pub step: u32,
    /// The region's share of the screen, %.
    pub region_percent: f64,
    pub traced_pixels: u64,
    /// Traced pixels / screen pixels, %: the x of the plot.
    pub coverage_percent: f64,
    pub trace_ms: f64,
}

/// Everything measured on one scene.
#[derive(Clone, Debug, Serialize)]
pub struct SceneResults {
    pub scene: String,
    pub view: String,
    pub none: FrameStats,
    pub full: FrameStats,
    pub selective: FrameStats,
    /// `selective` with `--refresh moving`: frames after the first keep the representation.
    pub selective_kept: FrameStats,
    /// Full and selective in the other layout than `settings.layout`.
    pub other_layout: LayoutRun,
    pub coverage: Vec<CoveragePoint>,
    pub coverage_fit: fit::Line,
    /// Selective against the reference: all pixels, then the reflective ones.
    pub quality_all: Comparison,
    pub quality_reflective: Comparison,
    pub reference_seconds: f64,
    /// The method and its peers on this static view.
    pub peers: Peers,
}

/// How the peers table names a run with the screen-space stage on or off.
fn screen_label(on: bool) -> &'static str {
    if on { "screen space on" } else { "screen space off" }
}

/// The method and its peers on one scene: the representation's scenarios in each layout, the
/// GPU BVH, and Embree on the CPU tracing the same rays as `selective`.
#[derive(Clone, Debug, Serialize)]
pub struct Peers {
    pub scene: String,
    pub view: String,
    /// Frames measured: a static view's median, or a flythrough's mean over its frames.
    pub frames: u32,
    pub moving: bool,
    pub runs: Vec<PeerRun>,
}

/// One peer's figures (per frame).
#[derive(Clone, Debug, Serialize)]
pub struct PeerRun {
    /// `full (packed)`, `selective (paged)`, `bvh`, `embree`, …
    pub peer: String,
    /// Where it ran: the adapter, or the CPU's threads.
    pub device: String,
    /// Building what the rays run through, per frame (a static BVH: 0 after its first frame).
    pub construction_ms: f64,
    pub trace_ms: f64,
    /// The whole frame (none for Embree, which only traces).
    pub total_ms: Option<f64>,
    pub rays: u64,
    /// What the rays run through: voxels, A-buffers and offsets; the BVH (Embree does not say);
    /// the depth pyramid where the screen-space stage ran.
    pub memory_bytes: Option<u64>,
    /// One build of the BVH (GPU BVH, Embree), whether or not a frame repeats it.
    pub build_ms: Option<f64>,
    /// The trace's work (Embree does not count it), over the `work_rays` rays of the frame or
    /// frames behind this run.
    pub work: Option<TraceStats>,
    pub work_rays: u64,
}

impl PeerRun {
    fn of_frame(peer: String, f: &FrameStats) -> PeerRun {
        let bvh = f.scenario == Scenario::Bvh;
        let traversed = if bvh {
            f.bvh.bytes
        } else {
            f.refresh.representation_bytes
        };
        // With the screen-space stage on, rays run through the depth pyramid too.
        let pyramid = f
            .timings_ms
            .get(Pass::DepthPyramid.name())
            .map_or(0, |_| f.depth_pyramid_bytes);
        PeerRun {
            peer,
            device: f.adapter.clone(),
            construction_ms: f.table2_ms.construction,
            trace_ms: f.table2_ms.ray_tracing,
            total_ms: Some(f.table2_ms.total),
            rays: f.traced_pixels,
            memory_bytes: Some(traversed + pyramid),
            build_ms: bvh.then_some(f.bvh.build_ms),
            work: Some(f.trace.clone()),
            work_rays: f.traced_pixels,
        }
    }

    fn of_embree(stats: &reference::RayTraceStats, rebuilt: bool) -> PeerRun {
        PeerRun {
            // "embree", or "obvhs" in a build without Embree.
            peer: reference::accel::ENGINE.to_lowercase(),
            device: format!("CPU, {} threads", stats.threads),
            construction_ms: if rebuilt { stats.build_ms } else { 0.0 },
            trace_ms: stats.trace_ms,
            total_ms: None,
            rays: stats.rays,
            memory_bytes: None,
            build_ms: Some(stats.build_ms),
            work: None,
            work_rays: 0,
        }
    }

    /// The mean of one peer's frames.
    fn mean(runs: &[PeerRun]) -> PeerRun {
        let n = runs.len().max(1) as f64;
        let mean = |f: fn(&PeerRun) -> f64| runs.iter().map(f).sum::<f64>() / n;
        let mean_opt = |f: fn(&PeerRun) -> Option<f64>| runs.iter().map(f).sum::<Option<f64>>().map(|v| v / n);
        PeerRun {
            peer: runs[0].peer.clone(),
            device: runs[0].device.clone(),
            construction_ms: mean(|r| r.construction_ms),
            trace_ms: mean(|r| r.trace_ms),
            total_ms: mean_opt(|r| r.total_ms),
            rays: (runs.iter().map(|r| r.rays).sum::<u64>() as f64 / n).round() as u64,
            memory_bytes: runs.iter().filter_map(|r| r.memory_bytes).max(),
            build_ms: mean_opt(|r| r.build_ms),
            work: runs.iter().map(|r| r.work.clone()).sum(),
            work_rays: runs.iter().map(|r| r.work_rays).sum(),
        }
    }
}

/// Scenarios `full` and `selective` in one A-buffer layout.
#[derive(Clone, Debug, Serialize)]
pub struct LayoutRun {
    pub layout: AbufferLayout,
    pub full: FrameStats,
    pub selective: FrameStats,
}

impl SceneResults {
    /// Full and selective in `layout` (the main run or the other one).
    pub fn layout(&self, layout: AbufferLayout) -> LayoutRun {
        if self.other_layout.layout == layout {
            return self.other_layout.clone();
        }
        LayoutRun {
            layout: self.selective.abuffer.layout,
            full: self.full.clone(),
            selective: self.selective.clone(),
        }
    }

    /// The selective view's reflective pixels, % of the screen.
    pub fn coverage_percent(&self) -> f64 {
        let s = &self.selective;
        100.0 * s.reflective_pixels as f64 / (s.width as f64 * s.height as f64)
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct BenchResults {
    pub command: String,
    pub settings: BenchSettings,
    pub machine: Machine,
    pub scenes: Vec<SceneResults>,
    /// The peers in motion (`settings.flythrough`), once measured.
    pub flythrough: Option<Peers>,
    /// Scenes (and the flythrough's scene) that could not be loaded, and why: the run goes on
    /// without them and the report says so.
    pub skipped: Vec<(String, String)>,
    pub seconds: f64,
}

/// Runs the experiments on every scene of `settings`, writing all outputs into `out` after each
/// scene (so an interrupted run keeps what it finished).
pub fn run(gpu: &Gpu, settings: &BenchSettings, command: &str, out: &Path) -> Result<BenchResults> {
    let t0 = Instant::now();
    std::fs::create_dir_all(out.join("images")).with_context(|| format!("cannot create {}", out.display()))?;
    if settings.scenario == Scenario::None {
        anyhow::bail!("--scenario none traces nothing: the coverage sweep and Figure 8 need full, selective or bvh");
    }
    // What cannot be loaded (a clone without Crytek Sponza) is found first, not after the
    // scenes before it have run for minutes.
    let mut skipped = Vec::new();
    let mut loadable = |name: &str| match crate::scene::load(name) {
        Ok(_) => true,
        Err(e) => {
            log::warn!("skipping scene '{name}': {e:#}");
            skipped.push((name.to_string(), format!("{e:#}")));
            false
        }
    };
    let scenes: Vec<&String> = settings.scenes.iter().filter(|n| loadable(n)).collect();
    let flythrough = settings.flythrough_frames > 0 && loadable(&settings.flythrough);
    if scenes.is_empty() {
        let why: Vec<String> = skipped.iter().map(|(n, e)| format!("{n}: {e}")).collect();
        anyhow::bail!("none of the scenes can be loaded ({})", why.join("; "));
    }
    let units =
        settings.units_per_scene() * scenes.len() as u64 + if flythrough { settings.units_of_flythrough() } else { 0 };
    let bar = indicatif::ProgressBar::new(units).with_style(
        indicatif::ProgressStyle::with_template("{msg:32} {bar:30} {pos}/{len} ({elapsed}, eta {eta})")
            .expect("valid template"),
    );
    let mut results = BenchResults {
        command: command.to_string(),
        settings: settings.clone(),
        machine: Machine::describe(gpu),
        scenes: Vec::new(),
        flythrough: None,
        skipped,
        seconds: 0.0,
    };
    for name in scenes {
        let scene =
            run_scene(gpu, settings, name, out, &bar).with_context(|| format!("benchmarking scene '{name}'"))?;
        results.scenes.push(scene);
        results.seconds = t0.elapsed().as_secs_f64();
        write_outputs(&results, out)?;
    }
    if flythrough {
        let name = &settings.flythrough;
        let peers = run_flythrough(gpu, settings, name, &bar)
            .with_context(|| format!("benchmarking the flythrough of '{name}'"))?;
        results.flythrough = Some(peers);
        results.seconds = t0.elapsed().as_secs_f64();
        write_outputs(&results, out)?;
    }
    bar.finish_and_clear();
    Ok(results)
}

fn run_scene(
    gpu: &Gpu,
    settings: &BenchSettings,
    name: &str,
    out: &Path,
    bar: &indicatif::ProgressBar,
) -> Result<SceneResults> {
    bar.set_message(format!("{name}: loading"));
    let scene = crate::scene::load(name)?;
    let view = scene.view(None)?;
    let camera = Camera::new(view, settings.width, settings.height, scene.bounds());
    // Every frame rebuilds the representation, as the paper measures it.
    let render_settings = RenderSettings {
        voxels: settings.voxels,
        abuffer: settings.abuffer,
        layout: settings.layout,
        refresh: Refresh::All,
        screen_space: settings.screen_space,
        glossy_rays: settings.glossy_rays,
        denoise: settings.denoise,
        ..RenderSettings::new(settings.width, settings.height)
    };
    let mut renderer = Renderer::with_settings(gpu, &scene, render_settings)?;
    let frames = (settings.warmup, settings.repeat);
    let other = other_layout(settings.layout);
    let image = |suffix: &str| out.join("images").join(format!("{}_{suffix}.png", scene.name));

    // Tables 1–3: the three scenarios of one static view.
    let measure = |renderer: &mut Renderer, scenario: Scenario| {
        bar.set_message(format!("{name}: {scenario}"));
        renderer.measure(&camera, &view.name, scenario, frames, || bar.inc(1))
    };
    let none = measure(&mut renderer, Scenario::None)?;
    let full = measure(&mut renderer, Scenario::Full)?;
    let bvh = measure(&mut renderer, Scenario::Bvh)?;
    let bvh_image = image::DynamicImage::ImageRgba8(renderer.read_output()?).to_rgb8();
    let selective = measure(&mut renderer, Scenario::Selective)?;
    let selective_image = image::DynamicImage::ImageRgba8(renderer.read_output()?).to_rgb8();
    // Table 2's refresh columns: the same view with `--refresh moving` (after one frame that
    // builds), then back to the paper's rebuild of every frame.
    renderer.set_refresh(Refresh::Moving);
    bar.set_message(format!("{name}: selective, refresh moving"));
    let selective_kept = renderer.measure(
        &camera,
        &view.name,
        Scenario::Selective,
        (settings.warmup.max(1), settings.repeat),
        || bar.inc(1),
    )?;
    renderer.set_refresh(Refresh::All);
    // The peers table's screen-space rows: selective and bvh with the stage switched the other
    // way from the run's `--screen-space`.
    let switched = !settings.screen_space;
    renderer.set_screen_space(switched);
    let selective_switched = measure(&mut renderer, Scenario::Selective)?;
    let bvh_switched = measure(&mut renderer, Scenario::Bvh)?;
    renderer.set_screen_space(settings.screen_space);
    // (The G-buffer, whose mask and rays follow, is every scenario's.)
    let mask = renderer.read_gbuffer()?.reflective_mask();
    save_png(&image("selective"), &selective_image)?;
    save_png(&image("bvh"), &bvh_image)?;
    save_png(&image("mask"), &mask)?;
    // Embree on the rays `selective` just traced (median of the measured repeats).
    bar.set_message(format!("{name}: {}", reference::accel::ENGINE));
    let rays = renderer.reflection_rays()?;
    let mut embree: Vec<reference::RayTraceStats> = (0..settings.repeat.max(1))
        .map(|_| reference::trace_rays(&scene, &rays).map(|(_, stats)| stats))
        .collect::<Result<_>>()?;
    embree.sort_by(|a, b| a.trace_ms.total_cmp(&b.trace_ms));
    let embree = embree.swap_remove(embree.len() / 2);
    bar.inc(1);
    let judged_image = match settings.scenario {
        Scenario::Selective => selective_image.clone(),
        Scenario::Bvh => bvh_image,
        other => {
            renderer.measure(&camera, &view.name, other, (0, 1), || ())?;
            image::DynamicImage::ImageRgba8(renderer.read_output()?).to_rgb8()
        }
    };

    // The same two scenarios in the other layout, side by side (the layouts table; Table 1
    // and Figure 5 take the paged one).
    let other_layout = {
        let mut r = Renderer::with_settings(
            gpu,
            &scene,
            RenderSettings {
                layout: other,
                ..render_settings
            },
        )?;
        let mut measure = |scenario: Scenario| {
            bar.set_message(format!("{name}: {scenario} ({other})"));
            r.measure(&camera, &view.name, scenario, frames, || bar.inc(1))
        };
        LayoutRun {
            layout: other,
            full: measure(Scenario::Full)?,
            selective: measure(Scenario::Selective)?,
        }
    };
    let layout_label = |scenario: Scenario, layout: AbufferLayout| format!("{scenario} ({layout})");
    let peers = Peers {
        scene: scene.name.clone(),
        view: view.name.clone(),
        frames: settings.repeat,
        moving: false,
        runs: vec![
            PeerRun::of_frame(layout_label(Scenario::Selective, settings.layout), &selective),
            PeerRun::of_frame(layout_label(Scenario::Full, settings.layout), &full),
            PeerRun::of_frame(layout_label(Scenario::Selective, other), &other_layout.selective),
            PeerRun::of_frame(layout_label(Scenario::Full, other), &other_layout.full),
            PeerRun::of_frame("bvh".into(), &bvh),
            PeerRun::of_embree(&embree, false),
            PeerRun::of_frame(
                format!(
                    "{}, {}",
                    layout_label(Scenario::Selective, settings.layout),
                    screen_label(switched)
                ),
                &selective_switched,
            ),
            PeerRun::of_frame(format!("bvh, {}", screen_label(switched)), &bvh_switched),
        ],
    };

    // Figures 6–7: every covered pixel of a growing region traced, as if all were reflective.
    let steps = settings.coverage_steps.max(1);
    let mut coverage = Vec::new();
    let screen = settings.width as f64 * settings.height as f64;
    for step in (0..=steps).rev() {
        bar.set_message(format!("{name}: coverage {step}/{steps}"));
        let region = step as f64 / steps as f64;
        renderer.set_coverage_region(Some((step, steps)));
        // One warm-up frame before the sweep: the region changes nothing else.
        let warmup = if step == steps { settings.warmup } else { 0 };
        let stats = renderer.measure(
            &camera,
            &view.name,
            settings.scenario,
            (warmup, settings.repeat),
            || bar.inc(1),
        )?;
        coverage.push(CoveragePoint {
            scene: scene.name.clone(),
            step,
            region_percent: 100.0 * region,
            traced_pixels: stats.traced_pixels,
            coverage_percent: 100.0 * stats.traced_pixels as f64 / screen,
            trace_ms: stats.timings_ms.get(Pass::Trace.name()).unwrap_or(0.0),
        });
    }
    renderer.set_coverage_region(None);
    coverage.reverse();
    let xy: Vec<(f64, f64)> = coverage.iter().map(|p| (p.coverage_percent, p.trace_ms)).collect();
    let coverage_fit = fit::Line::least_squares(&xy);

    // Figure 8: the image of `settings.scenario` (the paper's: selective) against the exact
    // reference.
    bar.set_message(format!("{name}: reference"));
    let t = Instant::now();
    let reference_settings = ReferenceSettings {
        width: settings.width,
        height: settings.height,
        spp: 1,
        antialias: false,
        bounces: 1,
    };
    let reference_image = reference::render(&scene, view, &reference_settings, false)?;
    let reference_seconds = t.elapsed().as_secs_f64();
    let (quality_all, pictures) = crate::metrics::compare(&reference_image, &judged_image, None)?;
    let (quality_reflective, _) = crate::metrics::compare(&reference_image, &judged_image, Some(&mask))?;
    save_png(&image("reference"), &reference_image)?;
    save_png(&image("flip"), &pictures.flip)?;
    save_png(&image("perceptible"), &pictures.perceptible)?;
    bar.inc(1);

    Ok(SceneResults {
        scene: scene.name.clone(),
        view: view.name.clone(),
        none,
        full,
        selective,
        selective_kept,
        other_layout,
        coverage,
        coverage_fit,
        quality_all,
        quality_reflective,
        reference_seconds,
        peers,
    })
}

/// What the flythrough runs, each with `--refresh all` (the paper: everything rebuilt every
/// frame) but the last, `selective` rebuilding only what moves: (in `settings.layout`, else
/// the other one; scenario; refresh).
const FLYTHROUGH_RUNS: [(bool, Scenario, Refresh); 6] = [
    (true, Scenario::Selective, Refresh::All),
    (true, Scenario::Full, Refresh::All),
    (false, Scenario::Selective, Refresh::All),
    (false, Scenario::Full, Refresh::All),
    (true, Scenario::Bvh, Refresh::All),
    (true, Scenario::Selective, Refresh::Moving),
];

/// The peers in motion: `settings.flythrough_frames` frames of the scene's flythrough (spread
/// over [`FLYTHROUGH_SECONDS`]) in every scenario that traces, each layout, `selective` with
/// `--refresh moving` too, and Embree rebuilding its BVH every frame for the rays `selective`
/// traced; each the mean over the frames.
fn run_flythrough(gpu: &Gpu, settings: &BenchSettings, name: &str, bar: &indicatif::ProgressBar) -> Result<Peers> {
    bar.set_message(format!("{name}: loading"));
    let scene = crate::scene::load(name)?;
    let view = scene.view(Some("flythrough")).or_else(|_| scene.view(None))?;
    let n = settings.flythrough_frames;
    let times: Vec<f32> = (0..n).map(|i| FLYTHROUGH_SECONDS * i as f32 / n as f32).collect();
    let base = RenderSettings {
        voxels: settings.voxels,
        abuffer: settings.abuffer,
        refresh: Refresh::All,
        screen_space: settings.screen_space,
        glossy_rays: settings.glossy_rays,
        denoise: settings.denoise,
        ..RenderSettings::new(settings.width, settings.height)
    };
    let other = other_layout(settings.layout);
    let mut runs = Vec::new();
    let mut embree = Vec::new();
    for (main_layout, scenario, refresh) in FLYTHROUGH_RUNS {
        let layout = if main_layout { settings.layout } else { other };
        let label = match (scenario, refresh) {
            (Scenario::Bvh, _) => "bvh".to_string(),
            (_, Refresh::All) => format!("{scenario} ({layout})"),
            (_, Refresh::Moving) => format!("{scenario} ({layout}), {}", REFRESH_MOVING_LABEL),
        };
        bar.set_message(format!("{name}: flythrough, {label}"));
        let mut renderer = Renderer::with_settings(
            gpu,
            &scene,
            RenderSettings {
                layout,
                refresh,
                ..base
            },
        )?;
        let camera_at = |t: f32| Camera::new(&view.at(t), settings.width, settings.height, scene.bounds_at(t));
        // Warm-up at a time that is not measured: every measured frame is one in motion (a
        // BVH kept from the warm-up would make the first one free).
        renderer.set_time(FLYTHROUGH_SECONDS);
        for _ in 0..settings.warmup {
            renderer.render(&camera_at(FLYTHROUGH_SECONDS), &view.name, scenario)?;
            bar.inc(1);
        }
        let mut frames = Vec::new();
        for &t in &times {
            renderer.set_time(t);
            let stats = renderer.render(&camera_at(t), &view.name, scenario)?;
            bar.inc(1);
            frames.push(PeerRun::of_frame(label.clone(), &stats));
            if scenario == Scenario::Selective && layout == settings.layout && refresh == Refresh::All {
                let rays = renderer.reflection_rays()?;
                embree.push(PeerRun::of_embree(&reference::trace_rays(&scene.at(t), &rays)?.1, true));
            }
        }
        runs.push(PeerRun::mean(&frames));
    }
    runs.push(PeerRun::mean(&embree));
    Ok(Peers {
        scene: scene.name.clone(),
        view: view.name.clone(),
        frames: n,
        moving: true,
        runs,
    })
}

/// How the peers table names a run with `--refresh moving`.
pub const REFRESH_MOVING_LABEL: &str = "refresh moving";

fn other_layout(layout: AbufferLayout) -> AbufferLayout {
    match layout {
        AbufferLayout::Packed => AbufferLayout::Paged,
        AbufferLayout::Paged => AbufferLayout::Packed,
    }
}

/// Writes every table (CSV and JSON), chart and the report for what has been measured so far.
fn write_outputs(results: &BenchResults, out: &Path) -> Result<()> {
    let paper = paper::paper();
    let tables = tables::Tables::new(results, &paper);
    tables.write(out)?;
    let mb = |b: u64| b as f64 / 1e6;
    let bars: Vec<plot::Bar> = results
        .scenes
        .iter()
        .flat_map(|s| {
            let a = &s.selective.abuffer;
            [("x", &a.x), ("y", &a.y), ("z", &a.z)].map(|(axis, st)| plot::Bar {
                label: format!("{} {axis}", s.scene),
                bottom: mb(st.used_bytes),
                top: mb(st.waste_bytes),
            })
        })
        .collect();
    plot::stacked_bars(
        &out.join("figure5"),
        "A-buffer memory per axis, dominant mode (Figure 5)",
        "MB",
        ["used", "waste (paging)"],
        &bars,
    )?;
    for peers in results.scenes.iter().map(|s| &s.peers).chain(&results.flythrough) {
        // The peers of `selective`, which trace its rays (`full` traces every covered pixel
        // and would dwarf them: it is in the table).
        let bars: Vec<plot::Bar> = peers
            .runs
            .iter()
            .filter(|r| !r.peer.starts_with("full"))
            .map(|r| plot::Bar {
                label: r.peer.clone(),
                bottom: r.construction_ms,
                top: r.trace_ms,
            })
            .collect();
        let what = if peers.moving {
            "flythrough, mean per frame"
        } else {
            "static view, median frame"
        };
        plot::stacked_bars(
            &out.join(peers_chart(&peers.scene)),
            &format!("{}: selective and its peers, the same rays ({what})", peers.scene),
            "ms per frame",
            ["construction", "ray tracing"],
            &bars,
        )?;
    }
    for s in &results.scenes {
        let points: Vec<(f64, f64)> = s.coverage.iter().map(|p| (p.coverage_percent, p.trace_ms)).collect();
        plot::points_and_line(
            &out.join(coverage_chart(&s.scene)),
            &format!(
                "{}: ray tracing against screen coverage (R² = {:.3})",
                s.scene, s.coverage_fit.r2
            ),
            ("screen coverage (%)", "ray-tracing time (ms)"),
            &points,
            (s.coverage_fit.slope, s.coverage_fit.intercept),
        )?;
    }
    save_text(&out.join("results.json"), &serde_json::to_string_pretty(results)?)?;
    save_text(&out.join("report.md"), &report::markdown(results, &tables, &paper))
}

/// The peers chart's file stem for a scene.
fn peers_chart(scene: &str) -> PathBuf {
    PathBuf::from(format!("peers_{scene}"))
}

/// The coverage chart's file stem for a scene.
fn coverage_chart(scene: &str) -> PathBuf {
    PathBuf::from(format!("coverage_{scene}"))
}
