//! The two-level scene representation of Figure 1, rasterized by the GPU (§3.1.1, §3.2.1): a
//! coarse N³ voxel grid of averaged normals whose dominant axis decides where each fragment is
//! stored, over three per-axis A-buffers at M². `grid` is the box and the axis conventions
//! both levels share; `abuffer` builds the fine level in one of two layouts, `pool` (the
//! paper's paged lists) or `packed` (ours: counted, scanned, filled, sorted per texel), whose
//! entries `entries` stores; each layout's `*_search.wgsl` is how the trace reads it.

pub mod abuffer;
pub mod entries;
pub mod grid;
pub mod packed;
pub mod pool;
pub mod voxels;
