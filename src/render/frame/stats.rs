//! What one frame did, serialised by `--stats` (the contract in docs/ARCHITECTURE.md, "Statistics").

use super::settings::{Refresh, Scenario};
use crate::profiler::{PassTimings, TimingSource};
use crate::render::representation::abuffer::AbufferStats;
use crate::render::representation::voxels::VoxelStats;
use crate::render::trace::TraceStats;
use crate::render::trace::bvh::BvhStats;
use serde::Serialize;

/// What this frame rebuilt.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct RefreshStats {
    pub mode: Refresh,
    /// Triangles that went through construction this frame (0: the representation was kept;
    /// the moving meshes' alone: the static meshes' part was kept).
    pub triangles_rasterized: u64,
    /// Triangles whose voxels and A-buffer entries this frame kept from an earlier one.
    pub kept_triangles: u64,
    /// Bytes of the representation the trace read (voxels, entry storage, offsets), kept or new.
    pub representation_bytes: u64,
}

#[derive(Clone, Debug, Serialize)]
pub struct FrameStats {
    pub scene: String,
    pub view: String,
    /// Seconds into the animation.
    pub time: f32,
    pub adapter: String,
    pub device: DeviceStats,
    pub scenario: Scenario,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    pub degenerate_triangles: usize,
    pub timings_ms: PassTimings,
    pub timing_source: TimingSource,
    /// The passes grouped as the paper's Table 2.
    pub table2_ms: Table2,
    pub gbuffer_bytes: u64,
    /// The screen-space stage's depth pyramid, every level (0 until the stage is first on).
    pub depth_pyramid_bytes: u64,
    pub abuffer: AbufferStats,
    pub voxels: VoxelStats,
    pub reflective_pixels: u64,
    /// Of the reflective pixels: the glossy ones (a rough glTF surface's, traced by rays drawn
    /// from its lobe).
    pub glossy_pixels: u64,
    pub traced_pixels: u64,
    pub trace: TraceStats,
    /// Scenario `bvh`'s tree (zeros otherwise).
    pub bvh: BvhStats,
    /// What the frame rebuilt of the representation (full and selective).
    pub refresh: RefreshStats,
}

/// How the device was opened.
#[derive(Clone, Debug, Serialize)]
pub struct DeviceStats {
    /// "adapter" (all the adapter offers) or "webgpu" (exactly WebGPU's default limits).
    pub limits: &'static str,
}

/// Milliseconds grouped as the paper's Table 2: construction = voxels + A-buffers (paged:
/// `abuffers`; packed: `abuffers` (the count), `abuffer_scan`, `abuffer_fill`, `abuffer_sort`;
/// scenario `bvh`: `bvh_build`, on the CPU, in the frames that build the tree) (the
/// G-buffer is the deferred geometry step), ray tracing = the trace, others = compaction,
/// the glossy reflections' denoiser, shading and (in a moving scene) moving the vertices. The statistics census is left out of every group (it serves only these numbers).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Table2 {
    pub construction: f64,
    pub deferred: f64,
    pub ray_tracing: f64,
    pub others: f64,
    pub total: f64,
}

/// The frame's passes, by the names `timings_ms` gives them, each in its group of Table 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    Animate,
    Gbuffer,
    Voxels,
    Abuffers,
    AbufferScan,
    AbufferFill,
    AbufferSort,
    Census,
    /// On the CPU, in the frames that build scenario `bvh`'s tree.
    BvhBuild,
    Compact,
    /// The screen-space stage's depth pyramid (with `--screen-space on`).
    DepthPyramid,
    Trace,
    /// The glossy reflections' denoiser (`--denoise on`, in a scene with glTF's materials).
    Denoise,
    Shade,
}

/// A column of the paper's Table 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Table2Group {
    Construction,
    Deferred,
    RayTracing,
    Others,
}

impl Pass {
    pub const ALL: [Pass; 14] = [
        Pass::Animate,
        Pass::Gbuffer,
        Pass::Voxels,
        Pass::Abuffers,
        Pass::AbufferScan,
        Pass::AbufferFill,
        Pass::AbufferSort,
        Pass::Census,
        Pass::BvhBuild,
        Pass::Compact,
        Pass::DepthPyramid,
        Pass::Trace,
        Pass::Denoise,
        Pass::Shade,
    ];

    /// Its key in `timings_ms` (a contract: scripts and the bench read these).
    pub fn name(self) -> &'static str {
        match self {
            Pass::Animate => "animate",
            Pass::Gbuffer => "gbuffer",
            Pass::Voxels => "voxels",
            Pass::Abuffers => "abuffers",
            Pass::AbufferScan => "abuffer_scan",
            Pass::AbufferFill => "abuffer_fill",
            Pass::AbufferSort => "abuffer_sort",
            Pass::Census => "census",
            Pass::BvhBuild => "bvh_build",
            Pass::Compact => "compact",
            Pass::DepthPyramid => "depth_pyramid",
            Pass::Trace => "trace",
            Pass::Denoise => "denoise",
            Pass::Shade => "shade",
        }
    }

    /// Its column of Table 2; `None` for the statistics' census (it serves only these numbers).
    pub fn group(self) -> Option<Table2Group> {
        use Table2Group::*;
        match self {
            Pass::Voxels
            | Pass::Abuffers
            | Pass::AbufferScan
            | Pass::AbufferFill
            | Pass::AbufferSort
            | Pass::BvhBuild => Some(Construction),
            Pass::Gbuffer => Some(Deferred),
            // The pyramid serves only the trace.
            Pass::Trace | Pass::DepthPyramid => Some(RayTracing),
            Pass::Animate | Pass::Compact | Pass::Denoise | Pass::Shade => Some(Others),
            Pass::Census => None,
        }
    }

    pub fn from_name(name: &str) -> Option<Pass> {
        Pass::ALL.into_iter().find(|p| p.name() == name)
    }
}

impl From<&PassTimings> for Table2 {
    fn from(t: &PassTimings) -> Table2 {
        let ms = |group: Table2Group| -> f64 {
            let in_group = |name: &String| Pass::from_name(name).and_then(Pass::group) == Some(group);
            // From +0: f64's `sum` of nothing is −0, which the tables printed as "-0.00".
            t.passes
                .iter()
                .filter(|(n, _)| in_group(n))
                .fold(0.0, |sum, (_, ms)| sum + ms)
        };
        let construction = ms(Table2Group::Construction);
        let deferred = ms(Table2Group::Deferred);
        let ray_tracing = ms(Table2Group::RayTracing);
        let others = ms(Table2Group::Others);
        Table2 {
            construction,
            deferred,
            ray_tracing,
            others,
            total: construction + deferred + ray_tracing + others,
        }
    }
}

/// The last frame's statistics with each pass's (and each Table 2 group's) median time over
/// `frames` (of one static view: everything but the timings is the same in each).
pub fn median_frame(mut frames: Vec<FrameStats>) -> FrameStats {
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n % 2 == 1 {
            v[n / 2]
        } else {
            (v[n / 2 - 1] + v[n / 2]) / 2.0
        }
    };
    let mut last = frames.pop().expect("at least one frame");
    if frames.is_empty() {
        return last;
    }
    frames.push(last.clone());
    for (name, ms) in &mut last.timings_ms.passes {
        *ms = median(frames.iter().filter_map(|f| f.timings_ms.get(name)).collect());
    }
    last.timings_ms.total = median(frames.iter().map(|f| f.timings_ms.total).collect());
    let group = |g: fn(&Table2) -> f64| median(frames.iter().map(|f| g(&f.table2_ms)).collect());
    last.table2_ms = Table2 {
        construction: group(|t| t.construction),
        deferred: group(|t| t.deferred),
        ray_tracing: group(|t| t.ray_tracing),
        others: group(|t| t.others),
        total: group(|t| t.total),
    };
    last
}

impl FrameStats {
    /// What the frame was and did, for people: the scene and coverage, the representation or
    /// the tree, the trace's work per ray, the passes' milliseconds (one line each).
    pub fn report(&self) -> String {
        let coverage = 100.0 * self.reflective_pixels as f64 / (self.width as f64 * self.height as f64);
        let mut lines = vec![format!(
            "{} {}×{} scenario {}, reflective pixels {:.1}%",
            self.scene, self.width, self.height, self.scenario, coverage
        )];
        if self.abuffer.resolution > 0 {
            lines.push(format!(
                "{}; voxels {}³: {} filled",
                self.abuffer.summary(),
                self.voxels.resolution,
                self.voxels.filled
            ));
        }
        if self.bvh.nodes > 0 {
            lines.push(self.bvh.summary());
        }
        if self.traced_pixels > 0 {
            lines.push(self.trace.summary(self.traced_pixels));
        }
        let passes: Vec<String> = self
            .timings_ms
            .passes
            .iter()
            .map(|(n, ms)| format!("{n} {ms:.2}"))
            .collect();
        lines.push(format!(
            "ms ({:?}): {} | total {:.2}",
            self.timing_source,
            passes.join(" | "),
            self.timings_ms.total
        ));
        lines.join("\n")
    }
}

/// Per pass (and "total"), every frame's milliseconds over a sequence, for its summary.
#[derive(Default)]
pub struct SequenceTimings {
    passes: Vec<(String, Vec<f64>)>,
}

impl SequenceTimings {
    pub fn add(&mut self, timings: &PassTimings) {
        let passes = timings.passes.iter().cloned();
        for (name, ms) in passes.chain([("total".to_string(), timings.total)]) {
            match self.passes.iter_mut().find(|(n, _)| *n == name) {
                Some((_, v)) => v.push(ms),
                None => self.passes.push((name, vec![ms])),
            }
        }
    }

    /// Each pass's mean and 95th percentile (nearest rank) over the frames:
    /// `name mean / p95 | …`.
    pub fn summary(&self) -> String {
        let parts: Vec<String> = self
            .passes
            .iter()
            .map(|(name, v)| {
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                let mut sorted = v.clone();
                sorted.sort_by(f64::total_cmp);
                let p95 = sorted[((v.len() as f64 * 0.95).ceil() as usize).clamp(1, v.len()) - 1];
                format!("{name} {mean:.2} / {p95:.2}")
            })
            .collect();
        parts.join(" | ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_group_is_positive_zero() {
        let timings = PassTimings {
            passes: vec![("gbuffer".into(), 2.0)],
            total: 2.0,
            source: TimingSource::WallClock,
        };
        let table = Table2::from(&timings);
        assert_eq!(table.deferred, 2.0);
        // "-0.00" in the tables otherwise.
        assert!(table.construction.is_sign_positive(), "{}", table.construction);
        assert_eq!(format!("{:.2}", table.ray_tracing), "0.00");
    }
}
