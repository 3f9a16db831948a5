//! `srrt view`: the renderer in a window.

use super::args::{RepresentationArgs, SceneArgs, SizeArgs, frame_count};
use anyhow::Result;
use srrt::{AdapterChoice, Scenario};
use std::path::PathBuf;

#[derive(clap::Args)]
// The viewer's defaults are smaller, to stay interactive on a CPU.
#[command(mut_arg("width", |a| a.default_value("640")), mut_arg("height", |a| a.default_value("360")))]
#[command(mut_arg("abuffer", |a| a.default_value("512")))]
pub struct ViewArgs {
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
    /// With --screenshot: how many frames to render first (at least 1).
    #[arg(long, value_parser = frame_count())]
    frames: Option<u32>,
}

pub fn run(choice: AdapterChoice, args: ViewArgs) -> Result<()> {
    let scene = args.scene.load()?;
    scene.view(args.scene.view.as_deref())?;
    let options = srrt::viewer::ViewerOptions {
        adapter: choice,
        settings: args.representation.settings(&args.size),
        view: args.scene.view,
        scenario: args.scenario,
        screenshot: args.screenshot.map(|p| (p, args.frames.unwrap_or(1))),
    };
    srrt::viewer::run(scene, options)
}
