//! `srrt reference`: the exact ground truth on the CPU, or (`--reflection-rays`) the CPU ray
//! tracer on exactly the rays the renderer traces.

use super::args::{CameraArgs, SceneArgs, SizeArgs, parse_seconds};
use anyhow::Result;
use srrt::output::{ExrChannel, ImageFormat, save_exr, save_png, save_text};
use srrt::render::{DEFAULT_ABUFFER, RenderSettings};
use srrt::{AdapterChoice, Camera, Gpu, Renderer, Scenario};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct ReferenceArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    camera: CameraArgs,
    #[command(flatten)]
    size: SizeArgs,
    /// Samples per pixel (1 to 4096), each a path through the pixel's centre, exactly as the
    /// rasterizer samples it, that draws its own directions from glTF surfaces' GGX lobes (Monte
    /// Carlo: the glossy model; a scene of mirrors needs one).
    #[arg(long, default_value_t = 1)]
    spp: u32,
    /// Spread the samples over a regular grid inside each pixel instead (the next square
    /// number of them): an antialiased image, which the renderer's is not.
    #[arg(long)]
    antialias: bool,
    /// Reflection bounces (the paper: 1).
    #[arg(long, default_value_t = 1)]
    bounces: u32,
    /// Seconds into the animation (moving objects and camera paths), as `render --time`.
    #[arg(long, default_value_t = 0.0, value_parser = parse_seconds)]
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

pub fn run(choice: &AdapterChoice, args: ReferenceArgs) -> Result<()> {
    if args.reflection_rays {
        return reflection_rays(choice, args);
    }
    let t0 = Instant::now();
    let scene = args.scene.load()?.at(args.time);
    let view = args.camera.apply(scene.view(args.scene.view.as_deref())?)?;
    let settings = srrt::reference::ReferenceSettings {
        width: args.size.width,
        height: args.size.height,
        spp: args.spp,
        antialias: args.antialias,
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
