//! The renderer, by the stages of the paper's Figure 1:
//!
//! - `scene_gpu/`: the mesh data on the GPU (vertices, materials, textures, lights), and the
//!   pass that moves the moving meshes' vertices;
//! - `deferred/`: the G-buffer (the deferred geometry step) and the deferred shading;
//! - `representation/`: the two-level scene representation the rasterizer builds — the coarse
//!   voxel grid and the three per-axis A-buffers, paged (the paper) or packed (ours);
//! - `trace/`: the reflection rays, compacted to the pixels that need them, through the
//!   representation, or through the BVH of the peer scenario;
//! - `frame/`: the frame top to bottom (`Renderer::render_once`), what it is asked to do and
//!   what it hands back (statistics, images, pictures of the representation).
//!
//! `shading.rs` with `shading.wgsl` is the shading model every stage that shades shares.

pub mod deferred;
pub mod frame;
pub mod ggx;
pub mod representation;
pub mod scene_gpu;
pub mod shading;
pub mod trace;
#[cfg(test)]
mod wgsl_twins;

pub use deferred::gbuffer::GBufferReadback;
pub use frame::Renderer;
pub use frame::settings::{DEFAULT_ABUFFER, Refresh, RenderSettings, Scenario};
pub use frame::stats::FrameStats;
