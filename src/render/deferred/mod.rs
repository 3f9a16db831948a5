//! The left branch of Figure 1: the G-buffer, rasterized once from the eye (the deferred
//! geometry step, §3.2.2), and the deferred shading of every pixel from it, blending in the
//! traced reflections (§3.2.3).

pub mod depth_pyramid;
pub mod gbuffer;
pub mod shade;
