//! What one frame did, serialised by `--stats` (the contract in DESIGN.md).

use crate::profiler::{PassTimings, TimingSource};
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Scenario {
    /// Deferred shading only; no voxels or A-buffers are built (the paper's "No refl.").
    None,
    /// Hu et al. 2014: all-axes A-buffers, every covered pixel traced.
    Full,
    /// The paper: dominant-axis A-buffers, only reflective pixels traced.
    Selective,
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Scenario::None => "none",
            Scenario::Full => "full",
            Scenario::Selective => "selective",
        })
    }
}

/// One A-buffer's memory (the paper's Table 1 and Figure 5).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct AxisStats {
    pub entries: u64,
    pub used_bytes: u64,
    pub allocated_bytes: u64,
    pub waste_bytes: u64,
}

#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct AbufferStats {
    /// Projection resolution M (M² texels per axis); 0 when none was built.
    pub resolution: u32,
    pub x: AxisStats,
    pub y: AxisStats,
    pub z: AxisStats,
    /// Fragments that found the pool full this frame.
    pub overflow: u64,
}

#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct VoxelStats {
    /// Grid resolution N (N³ voxels); 0 when none was built.
    pub resolution: u32,
    pub filled: u64,
    pub bytes: u64,
}

#[derive(Clone, Debug, Serialize)]
pub struct FrameStats {
    pub scene: String,
    pub view: String,
    pub adapter: String,
    pub scenario: Scenario,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    pub degenerate_triangles: usize,
    pub timings_ms: PassTimings,
    pub timing_source: TimingSource,
    pub gbuffer_bytes: u64,
    pub abuffer: AbufferStats,
    pub voxels: VoxelStats,
    pub reflective_pixels: u64,
    pub traced_pixels: u64,
}
