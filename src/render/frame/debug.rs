//! Pictures of the representation, so a user can look at what the rays will see, and of
//! which rays the screen-space stage answered.

use super::Representation;
use crate::gpu::Gpu;
use crate::render::representation::grid::{dominant_axis, from_uvw, voxel_count, voxel_index};
use crate::render::representation::packed::AbufferReadback;
use anyhow::Result;
use glam::UVec3;
use image::{Rgb, RgbImage};

/// Which picture of the representation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DebugPicture {
    /// Occupancy coloured by dominant axis, seen down x, y and z.
    Voxels,
    /// Per-axis list-length heat maps.
    Abuffer,
    /// The traced pixels: green where the screen-space stage found the first bounce's hit,
    /// orange where the world-space trace did (`--screen-space on`).
    ScreenSpace,
}

impl DebugPicture {
    /// The suffix of its file beside the image (`OUT_voxels.png`).
    pub fn name(self) -> &'static str {
        match self {
            DebugPicture::Voxels => "voxels",
            DebugPicture::Abuffer => "abuffer",
            DebugPicture::ScreenSpace => "screen_space",
        }
    }

    /// The picture of `rep` as the GPU holds it now (not [`DebugPicture::ScreenSpace`]: that
    /// one is [`screen_space_picture`]'s).
    pub fn draw(self, gpu: &Gpu, rep: &Representation) -> Result<RgbImage> {
        Ok(match self {
            DebugPicture::Voxels => voxel_picture(&rep.voxels.read_states(gpu)?, rep.voxels.resolution),
            DebugPicture::Abuffer => abuffer_picture(&rep.abuffers.read_back(gpu)?, rep.abuffers.resolution),
            DebugPicture::ScreenSpace => anyhow::bail!("the screen-space picture is of the frame's rays"),
        })
    }
}

/// Which rays the screen answered, over the frame in grey: per pixel `traced` (the trace's
/// list), the trace's reflections, whose alpha says where the hit came from (`trace.wgsl`:
/// negative the screen, positive the world-space trace), and the frame's own colour.
pub fn screen_space_picture(
    width: u32,
    traced: &[bool],
    reflections: &[[f32; 4]],
    frame: &image::RgbaImage,
) -> RgbImage {
    let height = (traced.len() as u32).div_ceil(width.max(1));
    RgbImage::from_fn(width, height, |x, y| {
        let i = (y * width + x) as usize;
        let grey = frame.get_pixel(x, y).0.iter().take(3).map(|&c| c as u32).sum::<u32>() / 3 / 3;
        match (traced[i], reflections[i][3] < 0.0) {
            (true, true) => Rgb([40, 200, 70]),
            (true, false) => Rgb([230, 140, 30]),
            (false, _) => Rgb([grey as u8; 3]),
        }
    })
}

/// Axis colours: x red, y green, z blue.
const AXIS_COLOURS: [[f32; 3]; 3] = [[0.9, 0.25, 0.2], [0.3, 0.85, 0.3], [0.25, 0.45, 0.95]];

/// The voxel grid seen down x, y and z side by side: each pixel shows the first filled voxel of
/// its column, coloured by that voxel's dominant axis and darker with depth.
pub fn voxel_picture(states: &[u32], n: u32) -> RgbImage {
    let mut img = RgbImage::new(3 * n, n);
    for axis in 0..3 {
        for v in 0..n {
            for u in 0..n {
                let first = (0..n).find_map(|w| {
                    let s = states[voxel_index(from_uvw(UVec3::new(u, v, w), axis), n)];
                    (voxel_count(s) > 0).then_some((w, s))
                });
                let px = match first {
                    None => Rgb([0, 0, 0]),
                    Some((w, s)) => {
                        let shade = 1.0 - 0.7 * w as f32 / n as f32;
                        Rgb(AXIS_COLOURS[dominant_axis(s)].map(|c| (c * shade * 255.0) as u8))
                    }
                };
                img.put_pixel(axis as u32 * n + u, v, px);
            }
        }
    }
    enlarge(img, n)
}

/// Nearest-neighbour enlargement of small grids, so that each view is at least 256 pixels.
fn enlarge(img: RgbImage, n: u32) -> RgbImage {
    let k = (256 / n.max(1)).max(1);
    if k == 1 {
        return img;
    }
    image::imageops::resize(
        &img,
        img.width() * k,
        img.height() * k,
        image::imageops::FilterType::Nearest,
    )
}

/// Per-axis list lengths as heat maps side by side (black empty, then blue → red → yellow up to
/// the longest list).
pub fn abuffer_picture(lists: &AbufferReadback, m: u32) -> RgbImage {
    let texels = (m * m) as usize;
    let lengths: Vec<u32> = (0..3 * texels).map(|t| lists.len(t)).collect();
    let longest = lengths.iter().copied().max().unwrap_or(0).max(1) as f32;
    let mut img = RgbImage::new(3 * m, m);
    for (t, &len) in lengths.iter().enumerate() {
        let (axis, i) = (t / texels, t % texels);
        let (u, v) = ((i % m as usize) as u32, (i / m as usize) as u32);
        let px = if len == 0 {
            Rgb([0, 0, 0])
        } else {
            let x = (len as f32 / longest).sqrt();
            let c = [
                (2.0 * x).min(1.0),
                (2.0 * x - 1.0).clamp(0.0, 1.0),
                (1.0 - 2.0 * x).max(0.0),
            ];
            Rgb(c.map(|c| (c * 255.0) as u8))
        };
        img.put_pixel(axis as u32 * m + u, v, px);
    }
    img
}
