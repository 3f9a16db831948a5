//! The renderer: one pass per file, each with its shader beside it; `frame.rs` orders them.

pub mod abuffer;
pub mod animate;
pub mod aov;
pub mod bvh;
pub mod debug;
pub mod entries;
pub mod frame;
pub mod gbuffer;
pub mod grid;
pub mod packed;
pub mod pool;
pub mod scene_gpu;
pub mod shade;
pub mod shading;
pub mod stats;
pub mod trace;
pub mod voxels;
#[cfg(test)]
mod wgsl_twins;

pub use frame::{DEFAULT_ABUFFER, RenderSettings, Renderer};
pub use gbuffer::GBufferReadback;
pub use stats::{FrameStats, Scenario};
