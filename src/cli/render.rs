//! `srrt render`: one image of a scene, or a numbered sequence of an animation.

use super::args::{CameraArgs, RepresentationArgs, SceneArgs, SizeArgs, frame_count, parse_seconds, png_path};
use anyhow::{Context, Result};
use srrt::output::{ImageFormat, save_exr, save_png, save_text};
use srrt::render::RenderSettings;
use srrt::render::frame::debug::DebugPicture;
use srrt::render::frame::stats::SequenceTimings;
use srrt::{AdapterChoice, Camera, Gpu, Renderer, Scenario};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct RenderArgs {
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
    /// axis, seen down x, y and z) or `abuffer` (per-axis list-length heat maps), or of the
    /// rays: `screen-space` (green where the screen found the hit, orange where the world-space
    /// trace did), next to --out.
    #[arg(long, value_enum)]
    debug: Vec<DebugPicture>,
    /// Frames rendered and discarded first, so timings exclude shader compilation.
    #[arg(long, default_value_t = 1)]
    warmup: u32,
    /// Measured frames (static camera), at least 1; the statistics report each pass's median.
    #[arg(long, default_value_t = 1, value_parser = frame_count())]
    repeat: u32,
    /// Frames of animation to render, at least 1: writes OUT_0000.png, OUT_0001.png, … and,
    /// with --stats, one JSON line of statistics per frame.
    #[arg(long, default_value_t = 1, value_parser = frame_count())]
    frames: u32,
    /// Frames per second of animation time (frame i is at --time + i / fps seconds).
    #[arg(long, default_value_t = 30.0)]
    fps: f32,
    /// Seconds into the animation of the first frame (a finite number).
    #[arg(long, default_value_t = 0.0, value_parser = parse_seconds)]
    time: f32,
    /// Output image: .png (8-bit sRGB) or .exr (OpenEXR: the linear frame before sRGB encoding,
    /// half floats, with the --aov buffers as extra channels).
    #[arg(long)]
    out: PathBuf,
    /// Also write these buffers, comma-separated, as OpenEXR channels: into --out when it is
    /// .exr, else into OUT_aov.exr beside it (with the linear colour).
    #[arg(long, value_enum, value_delimiter = ',')]
    aov: Vec<srrt::render::frame::aov::Aov>,
    /// Also write the frame's statistics (timings, memory, pixel counts) as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Also write the reflective pixels as a white-on-black mask (for `compare --mask`).
    #[arg(long)]
    reflective_mask: Option<PathBuf>,
}

impl From<&RenderArgs> for RenderSettings {
    fn from(args: &RenderArgs) -> RenderSettings {
        args.representation.settings(&args.size)
    }
}

pub fn run(choice: &AdapterChoice, args: RenderArgs) -> Result<()> {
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
    let frames = args.frames;
    let sequence = frames > 1;
    // A frame is seconds on a CPU: show the frames (warm-up and measured) as they go.
    let total = args.warmup + frames * args.repeat;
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
        let channels = srrt::render::frame::aov::exr_channels(renderer, camera, &args.aov)?;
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
            anyhow::bail!(
                "--debug {} needs a scenario that {}",
                which.name(),
                if which == DebugPicture::ScreenSpace {
                    "traces (full, selective or bvh)"
                } else {
                    "builds the representation (full or selective)"
                }
            );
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
