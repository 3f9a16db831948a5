//! `srrt bench`: the paper's experiments (§4) into a folder of tables, charts and report.md.

use super::args::{GlossyArgs, Switch, frame_count};
use anyhow::Result;
use srrt::experiments::BenchSettings;
use srrt::render::representation::abuffer::AbufferLayout;
use srrt::{AdapterChoice, Gpu, Scenario};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Small settings (320×180, A-buffers 256², voxels 32³, one measured frame each) that
    /// finish in minutes on a CPU: a smoke test, not a measurement. Default: the paper's
    /// settings (1920×1080, A-buffers 1024², the scenes' own voxel grids, median of 5).
    #[arg(long)]
    quick: bool,
    /// Scenes to run, comma-separated (built-in names, scene files or meshes).
    #[arg(long, value_delimiter = ',', default_value = "sphere,teapot,sponza")]
    scenes: Vec<String>,
    /// Measured frames per figure, at least 1 (each figure is their median).
    #[arg(long, value_parser = frame_count())]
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
    /// Screen space first in every frame (`render --screen-space`): on or off (the paper's).
    #[arg(long, value_enum, default_value_t = Switch::Off)]
    screen_space: Switch,
    #[command(flatten)]
    glossy: GlossyArgs,
    /// Output folder (created; existing files in it are replaced).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(choice: &AdapterChoice, args: BenchArgs) -> Result<()> {
    let mut settings = if args.quick {
        BenchSettings::quick(args.scenes)
    } else {
        BenchSettings::paper(args.scenes)
    };
    settings.repeat = args.repeat.unwrap_or(settings.repeat);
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
    settings.screen_space = args.screen_space == Switch::On;
    settings.glossy_rays = args.glossy.glossy_rays;
    settings.denoise = args.glossy.denoise == Switch::On;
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
