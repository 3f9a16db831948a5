//! The renderer: one pass per file, each with its shader beside it; `frame.rs` orders them.

pub mod frame;
pub mod gbuffer;
pub mod scene_gpu;
pub mod shade;
pub mod shading;
pub mod stats;

pub use frame::{GBufferReadback, Renderer};
pub use stats::{FrameStats, Scenario};
