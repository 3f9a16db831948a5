//! Image comparison: Yee's perceptual difference (`yee.rs`), FLIP (NVIDIA's, through the
//! `nv-flip` crate), PSNR; optionally restricted to a mask (say, the reflective pixels: the
//! only pixels where the methods can differ).

pub mod yee;

use anyhow::{Result, bail};
use image::{GrayImage, RgbImage};
use serde::Serialize;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Comparison {
    pub width: u32,
    pub height: u32,
    /// Pixels compared (those in the mask, or all).
    pub pixels: u64,
    /// Pixels whose difference is perceptible by Yee's metric.
    pub perceptible: u64,
    pub perceptible_percent: f64,
    /// Mean FLIP error over the compared pixels, in [0, 1].
    pub flip_mean: f64,
    /// Peak signal-to-noise ratio over the compared pixels, dB (`None`: identical).
    pub psnr_db: Option<f64>,
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let psnr = self
            .psnr_db
            .map(|p| format!("{p:.2} dB"))
            .unwrap_or_else(|| "∞ (identical)".into());
        write!(
            f,
            "{}×{}, {} pixels compared\nperceptible (Yee): {} pixels, {:.4}%\nFLIP mean:         {:.5}\nPSNR:              {psnr}",
            self.width, self.height, self.pixels, self.perceptible, self.perceptible_percent, self.flip_mean
        )
    }
}

/// The pictures of a comparison.
#[derive(Debug)]
pub struct DifferenceImages {
    /// FLIP's error map (magma colours), every pixel.
    pub flip: RgbImage,
    /// Where the figures' perceptible pixels are: the test image in dim grey, the pixels Yee's
    /// metric finds perceptibly different (among those compared) in red.
    pub perceptible: RgbImage,
}

/// Compares `test` with `reference`; `mask` (white = compared) restricts every figure. Returns
/// the figures and their pictures.
pub fn compare(
    reference: &RgbImage,
    test: &RgbImage,
    mask: Option<&GrayImage>,
) -> Result<(Comparison, DifferenceImages)> {
    let (w, h) = reference.dimensions();
    if test.dimensions() != (w, h) {
        bail!(
            "the images differ in size: {}×{} and {}×{}",
            w,
            h,
            test.width(),
            test.height()
        );
    }
    if let Some(m) = mask
        && m.dimensions() != (w, h)
    {
        bail!("the mask is {}×{}, the images {}×{}", m.width(), m.height(), w, h);
    }
    let included = |i: usize| mask.is_none_or(|m| m.as_raw()[i] > 127);
    let pixels = |img: &RgbImage| -> Vec<[u8; 3]> { img.pixels().map(|p| p.0).collect() };
    let (a, b) = (pixels(reference), pixels(test));
    let perceptible_map = yee::perceptible(&a, &b, w as usize, h as usize, &yee::YeeSettings::default());

    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, reference.as_raw()),
        nv_flip::FlipImageRgb8::with_data(w, h, test.as_raw()),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let map = error.apply_color_lut(&nv_flip::magma_lut());
    let error = error.to_vec();

    let (mut n, mut perceptible, mut flip_sum, mut squared) = (0u64, 0u64, 0f64, 0f64);
    for i in (0..a.len()).filter(|&i| included(i)) {
        n += 1;
        perceptible += perceptible_map[i] as u64;
        flip_sum += error[i] as f64;
        squared += (0..3).map(|c| (a[i][c] as f64 - b[i][c] as f64).powi(2)).sum::<f64>();
    }
    let mse = squared / (3 * n.max(1)) as f64;
    let comparison = Comparison {
        width: w,
        height: h,
        pixels: n,
        perceptible,
        perceptible_percent: 100.0 * perceptible as f64 / n.max(1) as f64,
        flip_mean: flip_sum / n.max(1) as f64,
        psnr_db: (mse > 0.0).then(|| 10.0 * (255.0 * 255.0 / mse).log10()),
    };
    let flip = RgbImage::from_raw(w, h, map.to_vec()).expect("FLIP map size");
    let perceptible = RgbImage::from_fn(w, h, |x, y| {
        let i = (y * w + x) as usize;
        if included(i) && perceptible_map[i] {
            image::Rgb([255, 0, 0])
        } else {
            let grey = (b[i].iter().map(|&c| c as u32).sum::<u32>() / 6) as u8;
            image::Rgb([grey; 3])
        }
    });
    Ok((comparison, DifferenceImages { flip, perceptible }))
}
