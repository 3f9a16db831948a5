//! RGBA8 textures with a full mip chain, built once on the CPU so that the GPU and the reference
//! tracer filter the very same levels.

use crate::color::{encode_srgb8, linear_to_srgb, srgb_to_linear};
use anyhow::{Context, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq)]
pub struct MipLevel {
    pub width: u32,
    pub height: u32,
    /// Tightly packed RGBA8, row-major, top row first.
    pub rgba: Vec<u8>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub name: String,
    /// Colour textures are sRGB-encoded (filtered in linear space); masks are linear.
    pub srgb: bool,
    /// Level 0 first, down to 1×1.
    pub levels: Vec<MipLevel>,
}

impl Texture {
    pub fn from_rgba(name: impl Into<String>, width: u32, height: u32, rgba: Vec<u8>, srgb: bool) -> Texture {
        assert_eq!(rgba.len(), (width * height * 4) as usize);
        let mut levels = vec![MipLevel { width, height, rgba }];
        while let Some(last) = levels.last() {
            if last.width == 1 && last.height == 1 {
                break;
            }
            let next = downsample(last, srgb);
            levels.push(next);
        }
        Texture {
            name: name.into(),
            srgb,
            levels,
        }
    }

    pub fn load(path: &Path, srgb: bool) -> Result<Texture> {
        // As `image::open`: the format by the file's extension (TGA has no signature).
        let decode = || -> Result<image::DynamicImage> {
            let mut reader = image::ImageReader::new(std::io::Cursor::new(super::files::read(path)?));
            reader.set_format(image::ImageFormat::from_path(path)?);
            Ok(reader.decode()?)
        };
        let img = decode().with_context(|| format!("cannot read texture {}", path.display()))?;
        let rgba = img.to_rgba8();
        let (w, h) = rgba.dimensions();
        Ok(Texture::from_rgba(
            path.display().to_string(),
            w,
            h,
            rgba.into_raw(),
            srgb,
        ))
    }

    /// A two-colour checkerboard of `tiles`×`tiles` squares (linear colours).
    pub fn checker(name: &str, a: [f32; 3], b: [f32; 3], tiles: u32) -> Texture {
        let cell = 16u32;
        let size = (tiles.max(1) * cell).min(4096);
        let (a, b) = (encode_srgb8(a.into()), encode_srgb8(b.into()));
        let mut rgba = Vec::with_capacity((size * size * 4) as usize);
        for y in 0..size {
            for x in 0..size {
                let c = if ((x / cell) + (y / cell)).is_multiple_of(2) {
                    a
                } else {
                    b
                };
                rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
            }
        }
        Texture::from_rgba(name, size, size, rgba, true)
    }

    /// The mip chain of this texture as a `size`×`size` square (for the layers of one texture
    /// array): its own levels from the one of that size on, else level 0 resampled.
    pub fn square_levels(&self, size: u32) -> Vec<MipLevel> {
        if let Some(k) = self.levels.iter().position(|l| l.width == size && l.height == size) {
            return self.levels[k..].to_vec();
        }
        let l = &self.levels[0];
        let img = image::RgbaImage::from_raw(l.width, l.height, l.rgba.clone()).expect("a level holds w·h texels");
        let square = image::imageops::resize(&img, size, size, image::imageops::FilterType::Triangle);
        Texture::from_rgba(self.name.clone(), size, size, square.into_raw(), self.srgb).levels
    }

    pub fn width(&self) -> u32 {
        self.levels[0].width
    }
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }
}

/// 2×2 box filter (clamped at odd edges), in linear space for sRGB colour channels.
fn downsample(src: &MipLevel, srgb: bool) -> MipLevel {
    let w = (src.width / 2).max(1);
    let h = (src.height / 2).max(1);
    let decode: Vec<f32> = (0..256)
        .map(|v| {
            let f = v as f32 / 255.0;
            if srgb { srgb_to_linear(f) } else { f }
        })
        .collect();
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0f32; 4];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let sx = (2 * x + dx).min(src.width - 1);
                let sy = (2 * y + dy).min(src.height - 1);
                let i = ((sy * src.width + sx) * 4) as usize;
                for c in 0..3 {
                    acc[c] += decode[src.rgba[i + c] as usize];
                }
                acc[3] += src.rgba[i + 3] as f32 / 255.0;
            }
            for (c, a) in acc.iter().enumerate() {
                let mut v = a * 0.25;
                if c < 3 && srgb {
                    v = linear_to_srgb(v);
                }
                rgba.push((v * 255.0 + 0.5).clamp(0.0, 255.0) as u8);
            }
        }
    }
    MipLevel {
        width: w,
        height: h,
        rgba,
    }
}

/// Loads each texture file once, however many materials name it. A file that cannot be read is
/// reported and left out, so the material falls back to its plain colour.
#[derive(Default)]
pub struct TextureCache {
    loaded: HashMap<(PathBuf, bool), Option<usize>>,
}

impl TextureCache {
    pub fn get(&mut self, builder: &mut crate::scene::SceneBuilder, path: &Path, srgb: bool) -> Option<usize> {
        if let Some(&slot) = self.loaded.get(&(path.to_path_buf(), srgb)) {
            return slot;
        }
        let slot = match Texture::load(path, srgb) {
            Ok(t) => Some(builder.add_texture(t)),
            Err(e) => {
                log::warn!("{e:#}; using the material's plain colour instead");
                builder.report.missing_textures.push(path.display().to_string());
                None
            }
        };
        self.loaded.insert((path.to_path_buf(), srgb), slot);
        slot
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mips_average_in_linear_space() {
        // Black and white texels average to linear 0.5, which is sRGB 188, not 128.
        let t = Texture::from_rgba("bw", 2, 1, vec![0, 0, 0, 255, 255, 255, 255, 255], true);
        assert_eq!(t.levels.len(), 2);
        assert_eq!(t.levels[1].rgba, vec![188, 188, 188, 255]);
        let mask = Texture::from_rgba("mask", 2, 1, vec![0, 0, 0, 0, 255, 255, 255, 255], false);
        assert_eq!(mask.levels[1].rgba, vec![128, 128, 128, 128], "masks average as stored");
    }

    #[test]
    fn odd_sizes_go_down_to_one_texel() {
        let t = Texture::from_rgba("odd", 5, 3, vec![7; 5 * 3 * 4], false);
        let sizes: Vec<(u32, u32)> = t.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(5, 3), (2, 1), (1, 1)]);
        assert!(t.levels.iter().all(|l| l.rgba.iter().all(|&v| v == 7)));
    }

    #[test]
    fn square_levels_keep_the_texture_s_own_levels_where_they_fit() {
        let t = Texture::checker("c", [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], 8); // 128×128
        assert_eq!(t.square_levels(128), t.levels);
        assert_eq!(t.square_levels(32), t.levels[2..].to_vec());
        // No level of that size: level 0 resampled, then its own chain down to 1×1.
        let up = t.square_levels(192);
        let sizes: Vec<u32> = up.iter().map(|l| l.width).collect();
        assert_eq!(sizes, vec![192, 96, 48, 24, 12, 6, 3, 1]);
        assert!(
            up.iter()
                .all(|l| l.width == l.height && l.rgba.len() == (l.width * l.width * 4) as usize)
        );
    }
}
