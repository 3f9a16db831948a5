//! `srrt compare`: two images side by side by Yee's perceptible pixels, FLIP mean and PSNR.

use super::args::png_path;
use anyhow::{Context, Result};
use srrt::output::save_png;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct CompareArgs {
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

pub fn run(args: CompareArgs) -> Result<()> {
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
