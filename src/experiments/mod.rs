//! The paper's evaluation (§4) as one command, `srrt bench`: Table 1 and Figure 5 (A-buffer
//! memory), Tables 2–3 (per-stage milliseconds of the three scenarios and their speed-ups),
//! Figures 6–7 (ray-tracing time against screen coverage) and Figure 8 (the method against the
//! exact reference), written as CSV, JSON, charts and a `report.md`.
//!
//! Measured as the paper measures (§4.3.1): a static camera, pools pre-grown by warm-up frames
//! (which also compile the shaders), each figure the median of R frames.

pub mod fit;
pub mod paper;
mod plot;
mod report;
mod tables;

use crate::gpu::Gpu;
use crate::metrics::Comparison;
use crate::output::{save_png, save_text};
use crate::reference::{self, ReferenceSettings};
use crate::render::abuffer::AbufferLayout;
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
    /// `quick` or `paper`.
    pub preset: String,
}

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
            preset: "quick".into(),
            ..BenchSettings::paper(scenes)
        }
    }

    /// Progress units (frames, and one for each reference image) that one scene takes.
    fn units_per_scene(&self) -> u64 {
        // None, full and selective, then full and selective in the other layout.
        let scenarios = 5 * (self.warmup + self.repeat) as u64;
        let sweep = self.warmup as u64 + (self.coverage_steps as u64 + 1) * self.repeat as u64;
        scenarios + sweep + 1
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
    /// Full and selective in the other layout than `settings.layout`.
    pub other_layout: LayoutRun,
    pub coverage: Vec<CoveragePoint>,
    pub coverage_fit: fit::Line,
    /// Selective against the reference: all pixels, then the reflective ones.
    pub quality_all: Comparison,
    pub quality_reflective: Comparison,
    pub reference_seconds: f64,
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
    pub seconds: f64,
}

/// Runs the experiments on every scene of `settings`, writing all outputs into `out` after each
/// scene (so an interrupted run keeps what it finished).
pub fn run(gpu: &Gpu, settings: &BenchSettings, command: &str, out: &Path) -> Result<BenchResults> {
    let t0 = Instant::now();
    std::fs::create_dir_all(out.join("images")).with_context(|| format!("cannot create {}", out.display()))?;
    let bar = indicatif::ProgressBar::new(settings.units_per_scene() * settings.scenes.len() as u64).with_style(
        indicatif::ProgressStyle::with_template("{msg:32} {bar:30} {pos}/{len} ({elapsed}, eta {eta})")
            .expect("valid template"),
    );
    let mut results = BenchResults {
        command: command.to_string(),
        settings: settings.clone(),
        machine: Machine::describe(gpu),
        scenes: Vec::new(),
        seconds: 0.0,
    };
    for name in &settings.scenes {
        let scene =
            run_scene(gpu, settings, name, out, &bar).with_context(|| format!("benchmarking scene '{name}'"))?;
        results.scenes.push(scene);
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
    let render_settings = RenderSettings {
        voxels: settings.voxels,
        abuffer: settings.abuffer,
        layout: settings.layout,
        ..RenderSettings::new(settings.width, settings.height)
    };
    let mut renderer = Renderer::with_settings(gpu, &scene, render_settings)?;
    let frames = (settings.warmup, settings.repeat);
    let other = match settings.layout {
        AbufferLayout::Packed => AbufferLayout::Paged,
        AbufferLayout::Paged => AbufferLayout::Packed,
    };
    let image = |suffix: &str| out.join("images").join(format!("{}_{suffix}.png", scene.name));

    // Tables 1–3: the three scenarios of one static view.
    let measure = |renderer: &mut Renderer, scenario: Scenario| {
        bar.set_message(format!("{name}: {scenario}"));
        renderer.measure(&camera, &view.name, scenario, frames, || bar.inc(1))
    };
    let none = measure(&mut renderer, Scenario::None)?;
    let full = measure(&mut renderer, Scenario::Full)?;
    let selective = measure(&mut renderer, Scenario::Selective)?;
    let selective_image = image::DynamicImage::ImageRgba8(renderer.read_output()?).to_rgb8();
    let mask = renderer.read_gbuffer()?.reflective_mask();
    save_png(&image("selective"), &selective_image)?;
    save_png(&image("mask"), &mask)?;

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
            Scenario::Selective,
            (warmup, settings.repeat),
            || bar.inc(1),
        )?;
        coverage.push(CoveragePoint {
            scene: scene.name.clone(),
            step,
            region_percent: 100.0 * region,
            traced_pixels: stats.traced_pixels,
            coverage_percent: 100.0 * stats.traced_pixels as f64 / screen,
            trace_ms: stats.timings_ms.get("trace").unwrap_or(0.0),
        });
    }
    renderer.set_coverage_region(None);
    coverage.reverse();
    let xy: Vec<(f64, f64)> = coverage.iter().map(|p| (p.coverage_percent, p.trace_ms)).collect();
    let coverage_fit = fit::Line::least_squares(&xy);

    // Figure 8: the selective image against the exact reference.
    bar.set_message(format!("{name}: reference"));
    let t = Instant::now();
    let reference_settings = ReferenceSettings {
        width: settings.width,
        height: settings.height,
        spp: 1,
        bounces: 1,
    };
    let reference_image = reference::render(&scene, view, &reference_settings, false)?;
    let reference_seconds = t.elapsed().as_secs_f64();
    let (quality_all, pictures) = crate::metrics::compare(&reference_image, &selective_image, None)?;
    let (quality_reflective, _) = crate::metrics::compare(&reference_image, &selective_image, Some(&mask))?;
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
        other_layout,
        coverage,
        coverage_fit,
        quality_all,
        quality_reflective,
        reference_seconds,
    })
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
                used: mb(st.used_bytes),
                waste: mb(st.waste_bytes),
            })
        })
        .collect();
    plot::used_and_waste(
        &out.join("figure5"),
        "A-buffer memory per axis, dominant mode (Figure 5)",
        "MB",
        &bars,
    )?;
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

/// The coverage chart's file stem for a scene.
fn coverage_chart(scene: &str) -> PathBuf {
    PathBuf::from(format!("coverage_{scene}"))
}
