//! srrt — real-time reflections by selective rasterized ray tracing (Frid Kastrati & Goswami,
//! STAG 2016). See docs/ARCHITECTURE.md and README.md.

pub mod color;
pub mod experiments;
pub mod gpu;
pub mod metrics;
pub mod output;
pub mod profiler;
pub mod reference;
pub mod render;
pub mod scene;
pub mod viewer;

pub use gpu::{AdapterChoice, Gpu};
pub use render::{FrameStats, GBufferReadback, RenderSettings, Renderer, Scenario};
pub use scene::{Camera, Scene, View};
