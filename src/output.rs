//! Writing results: every file goes through a temporary beside it and is renamed into place, so
//! a failure never leaves a half-written file. Images are PNG (8-bit sRGB) or OpenEXR (linear,
//! with named extra channels: the AOVs); [`open_rgb8`] reads either back for comparison.

use anyhow::{Context, Result};
use std::path::Path;

/// Runs `write` on a temporary path beside `path` (creating its folder), then renames it.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = path.with_file_name(format!(".{name}.partial"));
    write(&tmp)?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot move {} to {}", tmp.display(), path.display()))
}

/// Saves an image as PNG.
pub fn save_png<P, C>(path: &Path, image: &image::ImageBuffer<P, C>) -> Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    write_atomically(path, |tmp| {
        image
            .save_with_format(tmp, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))
    })
}

/// Saves text (JSON, CSV, Markdown).
pub fn save_text(path: &Path, text: &str) -> Result<()> {
    write_atomically(path, |tmp| {
        std::fs::write(tmp, text).with_context(|| format!("cannot write {}", path.display()))
    })
}

/// One channel of an OpenEXR image: its name ("R", "normal.X", "depth.Z", …) and a value per
/// pixel, row by row, stored in half floats (colours) or full floats (depth).
pub struct ExrChannel {
    pub name: String,
    pub values: Vec<f32>,
    pub full_float: bool,
}

impl ExrChannel {
    pub fn half(name: &str, values: Vec<f32>) -> ExrChannel {
        ExrChannel {
            name: name.to_string(),
            values,
            full_float: false,
        }
    }

    pub fn float(name: &str, values: Vec<f32>) -> ExrChannel {
        ExrChannel {
            full_float: true,
            ..ExrChannel::half(name, values)
        }
    }
}

/// Saves `channels` (each `width × height` values) as one single-part OpenEXR image, losslessly
/// compressed; channels named `layer.X` are the layers other tools show.
pub fn save_exr(path: &Path, width: u32, height: u32, channels: Vec<ExrChannel>) -> Result<()> {
    use exr::prelude::*;
    let size = (width as usize, height as usize);
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
        .into_iter()
        .map(|c| {
            assert_eq!(
                c.values.len(),
                size.0 * size.1,
                "channel {} has one value per pixel",
                c.name
            );
            let samples = if c.full_float {
                FlatSamples::F32(c.values)
            } else {
                FlatSamples::F16(c.values.into_iter().map(f16::from_f32).collect())
            };
            AnyChannel::new(c.name.as_str(), samples)
        })
        .collect();
    let layer = Layer::new(
        size,
        LayerAttributes::default(),
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(list),
    );
    write_atomically(path, |tmp| {
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .with_context(|| format!("cannot write {}", path.display()))
    })
}

/// Reads an image for comparison as 8-bit sRGB: a PNG (or other 8-bit format) as it is, an
/// OpenEXR's R, G, B (linear) encoded to sRGB as the renderer encodes its output.
pub fn open_rgb8(path: &Path) -> Result<image::RgbImage> {
    let is_exr = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if !is_exr {
        // The decoders' default limits (512 MiB) bound what a corrupt or huge file can allocate.
        return Ok(image::open(path)
            .with_context(|| format!("cannot read image {}", path.display()))?
            .to_rgb8());
    }
    // Bounded work: the size the header declares, before anything is allocated for it.
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .with_context(|| format!("cannot read OpenEXR image {}", path.display()))?;
    if let Some(h) = meta.headers.first()
        && h.layer_size.area() > 1 << 28
    {
        anyhow::bail!(
            "{}: a {}×{} OpenEXR image is beyond what compare reads (2^28 pixels)",
            path.display(),
            h.layer_size.width(),
            h.layer_size.height()
        );
    }
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| image::RgbImage::new(resolution.width() as u32, resolution.height() as u32),
        |img, pos, (r, g, b, _): (f32, f32, f32, f32)| {
            let c = crate::color::encode_srgb8(glam::Vec3::new(r, g, b));
            img.put_pixel(pos.x() as u32, pos.y() as u32, image::Rgb(c));
        },
    )
    .with_context(|| format!("cannot read OpenEXR image {}", path.display()))?;
    Ok(image.layer_data.channel_data.pixels)
}

/// The image format an output path names: `.png` or `.exr`; anything else is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    Exr,
}

impl ImageFormat {
    pub fn of(path: &Path) -> Result<ImageFormat> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(ImageFormat::Png),
            Some("exr") => Ok(ImageFormat::Exr),
            _ => anyhow::bail!(
                "{}: the image format is chosen by the extension, .png (8-bit sRGB) or .exr (linear OpenEXR)",
                path.display()
            ),
        }
    }
}
