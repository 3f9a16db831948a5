//! srrt — real-time reflections by selective rasterized ray tracing (Frid Kastrati & Goswami,
//! STAG 2016). See docs/ARCHITECTURE.md and README.md.

pub mod color;
#[cfg(not(target_arch = "wasm32"))]
pub mod experiments;
pub mod gpu;
#[cfg(not(target_arch = "wasm32"))]
pub mod metrics;
#[cfg(not(target_arch = "wasm32"))]
pub mod output;
pub mod profiler;
#[cfg(not(target_arch = "wasm32"))]
pub mod reference;
pub mod render;
pub mod scene;
#[cfg(not(target_arch = "wasm32"))]
pub mod viewer;

pub use gpu::{AdapterChoice, Gpu};
pub use render::{FrameStats, GBufferReadback, RenderSettings, Renderer, Scenario};
pub use scene::{Camera, Scene, View};
