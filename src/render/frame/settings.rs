//! What a frame is asked to do: the scenario (which of the paper's configurations, or the
//! peer), what it rebuilds, and the sizes and layout of the representation.

use crate::render::representation::abuffer::AbufferLayout;
use crate::render::representation::packed::LongSort;
use crate::render::trace::TRACE_CHUNK_RAYS;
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
    /// The peer: the reflective pixels traced through a BVH (built on the CPU, traversed on
    /// the GPU) instead of voxels and A-buffers.
    Bvh,
}

impl Scenario {
    /// Whether the frame traces reflections.
    pub fn traces(self) -> bool {
        self != Scenario::None
    }

    /// Whether the frame builds (or keeps) the voxels and A-buffers.
    pub fn builds_representation(self) -> bool {
        matches!(self, Scenario::Full | Scenario::Selective)
    }
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Scenario::None => "none",
            Scenario::Full => "full",
            Scenario::Selective => "selective",
            Scenario::Bvh => "bvh",
        })
    }
}

/// What a frame rebuilds of the representation (voxels and A-buffers).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Refresh {
    /// Everything, every frame: the paper's measurement.
    All,
    /// Only what moves: the static meshes' voxels and entries are built on the first frame and
    /// kept while the scenario's mode stays (the camera moving is not the scene moving); each
    /// frame rebuilds the moving meshes' alone.
    #[default]
    Moving,
}

impl std::fmt::Display for Refresh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Refresh::All => "all",
            Refresh::Moving => "moving",
        })
    }
}

/// How the representation is built; the defaults are the paper's.
#[derive(Clone, Copy, Debug)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Voxel resolution N; `None`: the scene's own (64, or 256 for Sponza).
    pub voxels: Option<u32>,
    /// A-buffer resolution M.
    pub abuffer: u32,
    /// How the A-buffers store their entries (packed: ours; paged: the paper's).
    pub layout: AbufferLayout,
    /// Pages the paged pool starts with; `None`: M²/2 (it grows as frames need).
    pub initial_pool_pages: Option<u32>,
    /// Tests only: pages past the pool's capacity that nothing may write.
    pub guard_pages: u32,
    /// How the packed layout sorts long lists; `None`: what suits the adapter.
    pub long_sort: Option<LongSort>,
    /// Reflection bounces per traced pixel (the paper: 1).
    pub bounces: u32,
    /// What each frame rebuilds (the paper: all).
    pub refresh: Refresh,
    /// Rays per submission of the trace ([`TRACE_CHUNK_RAYS`]: a GPU's watchdog).
    pub trace_chunk: u32,
    /// Snap the G-buffer's vertices to 1/16 pixel, as the coarsest rasterizer would, so that
    /// images from different drivers agree at silhouettes (`gbuffer.wgsl`).
    pub snap_vertices: bool,
    /// March each first-bounce ray on the screen first, over a depth pyramid, and trace in
    /// world space only what the screen cannot tell (`trace/screen_space.wgsl`).
    pub screen_space: bool,
    /// Rays per glossy pixel (a rough glTF surface's), drawn from its GGX lobe.
    pub glossy_rays: u32,
    /// Filter the glossy reflections' noise (`deferred/denoise.rs`).
    pub denoise: bool,
}

impl RenderSettings {
    pub fn new(width: u32, height: u32) -> Self {
        RenderSettings {
            width,
            height,
            voxels: None,
            abuffer: DEFAULT_ABUFFER,
            layout: AbufferLayout::Packed,
            initial_pool_pages: None,
            guard_pages: 0,
            long_sort: None,
            bounces: 1,
            refresh: Refresh::Moving,
            trace_chunk: TRACE_CHUNK_RAYS,
            snap_vertices: false,
            screen_space: false,
            glossy_rays: 1,
            denoise: true,
        }
    }
}

/// The paper's A-buffer resolution M.
pub const DEFAULT_ABUFFER: u32 = 1024;
