//! Argument groups that several commands share (the scene and its view, the image size, the
//! representation, the camera) and the checks on single values.

use anyhow::Result;
use srrt::output::ImageFormat;
use srrt::render::representation::abuffer::AbufferLayout;
use srrt::render::trace::{MAX_CHUNK_RAYS, MAX_GLOSSY_RAYS, TRACE_CHUNK_RAYS};
use srrt::render::{DEFAULT_ABUFFER, Refresh, RenderSettings};
use std::path::Path;

/// The scene and its view (`render`, `view`, `reference`).
#[derive(clap::Args)]
pub struct SceneArgs {
    /// Scene: sphere, teapot, sponza (moving: sphere-animated, teapot-animated,
    /// sponza-animated), sponza:PATH, a .toml scene file or an .obj/.gltf/.glb mesh.
    #[arg(long, default_value = "sphere")]
    pub scene: String,
    /// Named view of the scene (default: its first).
    #[arg(long)]
    pub view: Option<String>,
}

impl SceneArgs {
    pub fn load(&self) -> Result<srrt::Scene> {
        srrt::scene::load(&self.scene)
    }
}

/// The image size (`render`, `view`, `reference`).
#[derive(clap::Args)]
pub struct SizeArgs {
    /// Image width, pixels (the paper: 1920).
    #[arg(long, default_value_t = 1920)]
    pub width: u32,
    /// Image height, pixels (the paper: 1080).
    #[arg(long, default_value_t = 1080)]
    pub height: u32,
}

/// How the representation is built and traced (`render`, `view`).
#[derive(clap::Args)]
pub struct RepresentationArgs {
    /// Voxel grid resolution N (default: the scene's; 64, or 256 for Sponza, as the paper).
    #[arg(long)]
    pub voxels: Option<u32>,
    /// A-buffer resolution M (M² texels per axis).
    #[arg(long, default_value_t = DEFAULT_ABUFFER)]
    pub abuffer: u32,
    /// A-buffer layout: packed (ours: contiguous per texel, sorted by depth, exact memory) or
    /// paged (the paper's linked lists of 4-entry pages).
    #[arg(long, value_enum, default_value_t = AbufferLayout::Packed)]
    pub layout: AbufferLayout,
    /// Reflection bounces per traced pixel (the paper: 1).
    #[arg(long, default_value_t = 1)]
    pub bounces: u32,
    /// What each frame rebuilds of the voxels and A-buffers: all (every frame, as the paper
    /// measures) or moving (the static meshes' part is built once and kept, whatever the camera
    /// does; each frame rebuilds only the moving meshes' part).
    #[arg(long, value_enum, default_value_t = Refresh::Moving)]
    pub refresh: Refresh,
    /// Rays per submission of the trace: a long trace is split into submissions of at most
    /// this many rays, so that none runs for seconds on a GPU with a watchdog (64 to 4194240).
    #[arg(long, default_value_t = TRACE_CHUNK_RAYS, value_parser = clap::value_parser!(u32).range(64..=MAX_CHUNK_RAYS as i64))]
    pub trace_chunk: u32,
    /// Snap the G-buffer's vertices to 1/16 pixel, the coarsest sub-pixel grid Vulkan allows
    /// (SwiftShader's; lavapipe and most GPUs rasterize at 1/256), so that images from
    /// different drivers agree at silhouettes: for comparing devices. It moves edges by up to
    /// 1/32 pixel, away from the exact reference (Sponza 0.108% → 0.141% perceptible).
    #[arg(long)]
    pub snap_vertices: bool,
    /// Screen space first: march each first-bounce reflection ray across the screen over a
    /// depth pyramid, take the hit where the camera saw the way empty (the pixel's triangle met
    /// exactly), and trace in world space only the rays the screen cannot answer, from where
    /// the screen left them.
    #[arg(long, value_enum, default_value_t = Switch::Off)]
    pub screen_space: Switch,
    #[command(flatten)]
    pub glossy: GlossyArgs,
}

/// Glossy reflections: glTF's rough surfaces (`render`, `view`, `bench`).
#[derive(clap::Args)]
pub struct GlossyArgs {
    /// Rays per glossy pixel (a rough glTF surface's), each drawn from its GGX lobe's visible
    /// normals with a low-discrepancy sequence per pixel and frame (1 to 16); a mirror-like one
    /// (GGX α ≤ 0.001: roughness ≤ 0.032) traces its one mirror ray.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=MAX_GLOSSY_RAYS as i64))]
    pub glossy_rays: u32,
    /// Denoise the glossy reflections: the previous frames' reprojected (clamped where the
    /// camera moves), then an edge-aware filter over the lobe's footprint on the screen.
    #[arg(long, value_enum, default_value_t = Switch::On)]
    pub denoise: Switch,
}

impl GlossyArgs {
    pub fn apply(&self, settings: &mut RenderSettings) {
        settings.glossy_rays = self.glossy_rays;
        settings.denoise = self.denoise == Switch::On;
    }
}

/// A switch on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    On,
    Off,
}

impl RepresentationArgs {
    pub fn settings(&self, size: &SizeArgs) -> RenderSettings {
        let mut settings = RenderSettings {
            voxels: self.voxels,
            abuffer: self.abuffer,
            layout: self.layout,
            bounces: self.bounces,
            refresh: self.refresh,
            trace_chunk: self.trace_chunk,
            snap_vertices: self.snap_vertices,
            screen_space: self.screen_space == Switch::On,
            ..RenderSettings::new(size.width, size.height)
        };
        self.glossy.apply(&mut settings);
        settings
    }
}

/// The camera from the command line, over the scene's view.
#[derive(clap::Args)]
pub struct CameraArgs {
    /// Put the camera here instead of the view's eye (world units; the view's path is dropped).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point)]
    pub eye: Option<glam::Vec3>,
    /// Look at this point instead of the view's target (the view's path is dropped).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point)]
    pub target: Option<glam::Vec3>,
    /// Vertical field of view, degrees (0 to 180), instead of the view's.
    #[arg(long, value_name = "DEGREES")]
    pub fov: Option<f32>,
}

impl CameraArgs {
    /// `view` with what the command line sets.
    pub fn apply(&self, view: &srrt::View) -> Result<srrt::View> {
        let mut v = view.clone();
        if self.eye.is_some() || self.target.is_some() {
            v.path = None;
        }
        v.eye = self.eye.unwrap_or(v.eye);
        v.target = self.target.unwrap_or(v.target);
        if let Some(fov) = self.fov {
            if !(fov > 0.0 && fov < 180.0) {
                anyhow::bail!("--fov must be between 0 and 180 degrees, not {fov}");
            }
            v.fov_y_deg = fov;
        }
        if (v.target - v.eye).length() <= 0.0 {
            anyhow::bail!("the camera's eye and target are the same point ({})", v.eye);
        }
        Ok(v)
    }
}

/// "X,Y,Z" → a point.
pub fn parse_point(text: &str) -> std::result::Result<glam::Vec3, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let numbers: Vec<f32> = parts.iter().filter_map(|p| p.parse().ok()).collect();
    match numbers[..] {
        [x, y, z] if parts.len() == 3 && numbers.iter().all(|n| n.is_finite()) => Ok(glam::Vec3::new(x, y, z)),
        _ => Err(format!("expected three numbers X,Y,Z (say 0,1.5,4), not '{text}'")),
    }
}

/// A number of seconds (`--time`): finite, so that it cannot reach the animation as NaN or ∞.
pub fn parse_seconds(text: &str) -> std::result::Result<f32, String> {
    match text.trim().parse::<f32>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!("expected a finite number of seconds (say 2.5), not '{text}'")),
    }
}

/// A count of frames (`--frames`, `--repeat`): at least one.
pub fn frame_count() -> clap::builder::RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(1..)
}

/// A picture written only as PNG must be named so.
pub fn png_path(path: &Path) -> Result<()> {
    if ImageFormat::of(path)? != ImageFormat::Png {
        anyhow::bail!("{}: this picture is written as PNG; name it .png", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_parse_and_bad_ones_say_what_was_expected() {
        assert_eq!(parse_point("0, 1.5,-4").unwrap(), glam::Vec3::new(0.0, 1.5, -4.0));
        for bad in ["1,2", "1,2,3,4", "a,b,c", "1,NaN,2", ""] {
            let e = parse_point(bad).unwrap_err();
            assert!(e.contains("X,Y,Z") && e.contains(bad), "{e}");
        }
    }

    #[test]
    fn seconds_are_finite() {
        assert_eq!(parse_seconds(" 2.5").unwrap(), 2.5);
        for bad in ["NaN", "inf", "-inf", "two", ""] {
            let e = parse_seconds(bad).unwrap_err();
            assert!(e.contains("finite") && e.contains(bad), "{e}");
        }
    }
}
