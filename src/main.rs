//! The `srrt` command line: see `srrt --help`. Each command is a file of `cli/`; this one
//! parses the line and hands it to the command's `run`.

mod cli;

use clap::{Parser, Subcommand};
use srrt::AdapterChoice;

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
                  SRRT_LIMITS         adapter or webgpu (as --limits)\n  \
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
    /// Open the device with all the adapter's limits (`adapter`, the default) or with exactly
    /// WebGPU's default limits and only WebGPU's features (`webgpu`: what a browser guarantees;
    /// also: SRRT_LIMITS).
    #[arg(long, global = true, value_name = "adapter|webgpu", value_parser = parse_limits)]
    limits: Option<srrt::gpu::DeviceLimits>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render one image of a scene.
    Render(cli::render::RenderArgs),
    /// Print the adapter, the features the renderer uses and the limits it depends on.
    Info,
    /// Render the exact ground truth on the CPU (Embree; obvhs in a build without the `embree`
    /// feature): same camera, shading and textures.
    Reference(cli::reference::ReferenceArgs),
    /// Compare two images: Yee's perceptible pixels, FLIP mean, PSNR.
    Compare(cli::compare::CompareArgs),
    /// Run the paper's experiments (§4: Tables 1–3, Figures 5–8) and write tables (CSV, JSON),
    /// charts and report.md into a folder.
    Bench(cli::bench::BenchArgs),
    /// Open a window on a scene: fly or orbit, switch scenario, resolutions, bounces and the
    /// representation's debug pictures, play the animation, read the per-pass timings.
    View(cli::view::ViewArgs),
    /// Gather the runs of scripts/gpu-bench.sh into one Markdown table: each run's per-pass
    /// milliseconds (NAME.stats.json from `render --stats`) and, where NAME.compare.json (from
    /// `compare --json`) lies beside it, its perceptible pixels against the bound. A run whose
    /// statistics are missing failed; its row gives the last error of NAME.log. Exits non-zero
    /// when a run failed or an image is over the bound, after writing the table.
    Summary(cli::summary::SummaryArgs),
}

fn parse_limits(s: &str) -> Result<srrt::gpu::DeviceLimits, String> {
    srrt::gpu::DeviceLimits::parse(s).map_err(|e| e.to_string())
}

fn main() {
    quiet_missing_runtime_dir();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("srrt=info,warn,usvg=error"))
        .format_timestamp(None)
        .init();
    let cli = Cli::parse();
    let choice = match AdapterChoice::from_env_or(cli.adapter, cli.limits) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(2);
        }
    };
    let done = match cli.command {
        Command::Render(args) => cli::render::run(&choice, args),
        Command::Info => cli::info::run(&choice),
        Command::Reference(args) => cli::reference::run(&choice, args),
        Command::Compare(args) => cli::compare::run(args),
        Command::Bench(args) => cli::bench::run(&choice, args),
        Command::View(args) => cli::view::run(choice, args),
        Command::Summary(args) => cli::summary::run(args),
    };
    if let Err(e) = done {
        eprintln!("error: {e:#}");
        std::process::exit(1);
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
}
