//! The paper's tables and figures as rows, each written as CSV and JSON; the paper's own
//! figures beside ours where it published them.

use super::paper::Paper;
use super::table::write_rows;
use super::{BenchResults, CoveragePoint, PeerRun, Peers, REFRESH_MOVING_LABEL};
use crate::metrics::Comparison;
use crate::render::FrameStats;
use crate::render::representation::abuffer::AbufferLayout;
use crate::render::representation::abuffer::{AbufferStats, AxisStats};
use crate::render::representation::pool;
use crate::render::trace::TraceStats;
use anyhow::Result;
use serde::Serialize;
use std::path::Path;

fn mb(bytes: u64) -> f64 {
    bytes as f64 / 1e6
}

/// How much smaller `ours` is than `theirs`, in percent.
fn saving(ours: u64, theirs: u64) -> f64 {
    100.0 * (1.0 - ours as f64 / theirs.max(1) as f64)
}

/// Table 1: A-buffer memory, all-axes (Hu et al., scenario `full`) vs dominant (ours), in the
/// paper's paged layout, and in the packed layout beside it.
#[derive(Clone, Debug, Serialize)]
pub struct MemoryRow {
    pub scene: String,
    pub voxels: u32,
    pub all_axes_mb: f64,
    pub dominant_mb: f64,
    pub saving_percent: f64,
    /// Entries × 32 bytes: the memory without paging ("a perfect third", §4.2).
    pub all_axes_used_mb: f64,
    pub dominant_used_mb: f64,
    pub used_saving_percent: f64,
    /// Of `all_axes_mb`: pages taken by appends that lost a race and never linked.
    pub all_axes_lost_mb: f64,
    pub all_axes_entries: u64,
    pub dominant_entries: u64,
    /// The packed layout (entries × 8 bytes plus the lists' index): all-axes,
    /// dominant, saving.
    pub packed_all_axes_mb: f64,
    pub packed_dominant_mb: f64,
    pub packed_saving_percent: f64,
    pub paper_hu_mb: Option<f64>,
    pub paper_ours_mb: Option<f64>,
    pub paper_gain_percent: Option<f64>,
}

/// The two layouts side by side: memory, milliseconds, and the trace's work per ray.
#[derive(Clone, Debug, Serialize)]
pub struct LayoutRow {
    pub scene: String,
    pub scenario: String,
    pub layout: String,
    pub construction_ms: f64,
    pub ray_tracing_ms: f64,
    pub total_ms: f64,
    pub entries: u64,
    pub allocated_mb: f64,
    pub traced_pixels: u64,
    pub loaded_per_ray: f64,
    pub in_window_per_ray: f64,
    pub exact_tests_per_ray: f64,
    pub texels_per_ray: f64,
    /// Paged ray-tracing ms over this row's (1 for paged).
    pub ray_tracing_speedup: f64,
    /// This row's construction ms over paged's.
    pub construction_ratio: f64,
}

/// The peers table: the method beside the GPU BVH and Embree, per frame, and each over
/// `selective` in the main layout (the first run of a scene).
#[derive(Clone, Debug, Serialize)]
pub struct PeerRow {
    pub scene: String,
    /// `static` (the median frame of the default view) or `flythrough` (the mean per frame).
    pub motion: &'static str,
    pub frames: u32,
    pub peer: String,
    pub device: String,
    pub construction_ms: f64,
    pub trace_ms: f64,
    pub total_ms: Option<f64>,
    pub rays: u64,
    pub mrays_per_s: f64,
    pub memory_mb: Option<f64>,
    pub build_ms: Option<f64>,
    pub construction_over_selective: f64,
    pub trace_over_selective: f64,
    pub total_over_selective: Option<f64>,
    pub memory_over_selective: Option<f64>,
    /// The trace's work per ray (none for Embree): 3D-DDA steps, texels searched and those of
    /// them that held nothing, entries loaded, exact triangle tests, BVH nodes.
    pub voxels_per_ray: Option<f64>,
    pub texels_per_ray: Option<f64>,
    pub empty_texels_per_ray: Option<f64>,
    pub entries_per_ray: Option<f64>,
    pub exact_tests_per_ray: Option<f64>,
    pub nodes_per_ray: Option<f64>,
    /// The share of the rays the screen-space stage answered (runs with it on).
    pub screen_space_share: Option<f64>,
}

/// Figure 5: per-axis used and wasted (paging) memory.
#[derive(Clone, Debug, Serialize)]
pub struct AxisRow {
    pub scene: String,
    pub mode: &'static str,
    pub axis: &'static str,
    pub entries: u64,
    pub used_mb: f64,
    pub waste_mb: f64,
    pub allocated_mb: f64,
}

/// Table 2: milliseconds per stage (medians), as the paper groups them.
#[derive(Clone, Debug, Serialize)]
pub struct StageRow {
    pub scene: String,
    pub scenario: String,
    pub reflective_percent: f64,
    pub traced_pixels: u64,
    pub construction_ms: f64,
    pub deferred_ms: f64,
    pub ray_tracing_ms: f64,
    pub others_ms: f64,
    pub total_ms: f64,
    pub paper_total_ms: Option<f64>,
}

/// Table 2's refresh columns: `selective`'s construction per frame when every frame rebuilds
/// everything (`--refresh all`, the paper's measure) and when frames rebuild only what moves
/// (`--refresh moving`: nothing in a static view after its first frame).
#[derive(Clone, Debug, Serialize)]
pub struct RefreshRow {
    pub scene: String,
    pub motion: &'static str,
    pub frames: u32,
    pub construction_all_ms: f64,
    pub construction_moving_ms: f64,
    /// moving / all.
    pub construction_ratio: f64,
    pub total_all_ms: f64,
    pub total_moving_ms: f64,
}

/// Table 3: speed-ups.
#[derive(Clone, Debug, Serialize)]
pub struct SpeedupRow {
    pub scene: String,
    pub reflective_percent: f64,
    pub selective_over_full: f64,
    pub selective_over_full_ray_tracing: f64,
    pub none_over_selective: f64,
    pub paper_selective_over_full: Option<f64>,
    pub paper_none_over_selective: Option<f64>,
}

/// Figures 6–7: the least-squares line of ray-tracing time against coverage.
#[derive(Clone, Debug, Serialize)]
pub struct FitRow {
    pub scene: String,
    pub slope_ms_per_percent: f64,
    pub intercept_ms: f64,
    pub r2: f64,
    /// Measured ray-tracing time of the whole screen.
    pub full_screen_ms: f64,
    pub intercept_percent_of_full_screen: f64,
}

/// Figure 8: selective against the reference.
#[derive(Clone, Debug, Serialize)]
pub struct QualityRow {
    pub scene: String,
    pub pixels: &'static str,
    pub compared: u64,
    pub perceptible: u64,
    pub perceptible_percent: f64,
    pub flip_mean: f64,
    pub psnr_db: Option<f64>,
    pub paper_perceptible_percent: Option<f64>,
}

pub struct Tables {
    pub table1: Vec<MemoryRow>,
    pub figure5: Vec<AxisRow>,
    pub layouts: Vec<LayoutRow>,
    pub peers: Vec<PeerRow>,
    pub table2: Vec<StageRow>,
    pub refresh: Vec<RefreshRow>,
    pub table3: Vec<SpeedupRow>,
    pub coverage: Vec<CoveragePoint>,
    pub coverage_fit: Vec<FitRow>,
    pub figure8: Vec<QualityRow>,
}

impl Tables {
    pub fn new(results: &BenchResults, paper: &Paper) -> Tables {
        let mut t = Tables {
            table1: Vec::new(),
            figure5: Vec::new(),
            layouts: Vec::new(),
            peers: Vec::new(),
            table2: Vec::new(),
            refresh: Vec::new(),
            table3: Vec::new(),
            coverage: Vec::new(),
            coverage_fit: Vec::new(),
            figure8: Vec::new(),
        };
        for s in &results.scenes {
            let name = &s.scene;
            let (paged, packed) = (s.layout(AbufferLayout::Paged), s.layout(AbufferLayout::Packed));
            let (hu, ours) = (&paged.full.abuffer, &paged.selective.abuffer);
            let packed_bytes = |a: &AbufferStats| a.pool_bytes + a.offsets_bytes;
            let (packed_hu, packed_ours) = (
                packed_bytes(&packed.full.abuffer),
                packed_bytes(&packed.selective.abuffer),
            );
            let p1 = paper.table1.get(name);
            t.table1.push(MemoryRow {
                scene: name.clone(),
                voxels: paged.selective.voxels.resolution,
                all_axes_mb: mb(hu.allocated_bytes()),
                dominant_mb: mb(ours.allocated_bytes()),
                saving_percent: saving(ours.allocated_bytes(), hu.allocated_bytes()),
                all_axes_used_mb: mb(hu.used_bytes()),
                dominant_used_mb: mb(ours.used_bytes()),
                used_saving_percent: saving(ours.used_bytes(), hu.used_bytes()),
                all_axes_lost_mb: mb(hu.lost_pages * pool::PAGE_BYTES),
                all_axes_entries: hu.entries(),
                dominant_entries: ours.entries(),
                packed_all_axes_mb: mb(packed_hu),
                packed_dominant_mb: mb(packed_ours),
                packed_saving_percent: saving(packed_ours, packed_hu),
                paper_hu_mb: p1.map(|p| p.hu_mb),
                paper_ours_mb: p1.map(|p| p.ours_mb),
                paper_gain_percent: p1.map(|p| p.gain_percent),
            });
            for (mode, a) in [("all-axes", hu), ("dominant", ours)] {
                let axes: [(&str, &AxisStats); 3] = [("x", &a.x), ("y", &a.y), ("z", &a.z)];
                for (axis, st) in axes {
                    t.figure5.push(AxisRow {
                        scene: name.clone(),
                        mode,
                        axis,
                        entries: st.entries,
                        used_mb: mb(st.used_bytes),
                        waste_mb: mb(st.waste_bytes),
                        allocated_mb: mb(st.allocated_bytes),
                    });
                }
            }
            for (p, k) in [(&paged.full, &packed.full), (&paged.selective, &packed.selective)] {
                t.layouts.push(layout_row(p, p));
                t.layouts.push(layout_row(k, p));
            }
            let reflective = s.coverage_percent();
            for frame in [&s.none, &s.full, &s.selective] {
                t.table2.push(stage_row(frame, reflective, paper));
            }
            let (all, kept) = (&s.selective.table2_ms, &s.selective_kept.table2_ms);
            t.refresh.push(RefreshRow {
                scene: name.clone(),
                motion: "static",
                frames: results.settings.repeat,
                construction_all_ms: all.construction,
                construction_moving_ms: kept.construction,
                construction_ratio: kept.construction / all.construction.max(1e-9),
                total_all_ms: all.total,
                total_moving_ms: kept.total,
            });
            let total = |f: &FrameStats| f.table2_ms.total;
            let p3 = paper.table3.get(name);
            t.table3.push(SpeedupRow {
                scene: name.clone(),
                reflective_percent: reflective,
                selective_over_full: total(&s.full) / total(&s.selective),
                selective_over_full_ray_tracing: s.full.table2_ms.ray_tracing / s.selective.table2_ms.ray_tracing,
                none_over_selective: total(&s.selective) / total(&s.none),
                paper_selective_over_full: p3.map(|p| p.selective_over_full),
                paper_none_over_selective: p3.map(|p| p.none_over_selective),
            });
            t.peers.extend(peer_rows(&s.peers));
            t.coverage.extend(s.coverage.iter().cloned());
            let full_screen_ms = s.coverage.last().map_or(0.0, |p| p.trace_ms);
            t.coverage_fit.push(FitRow {
                scene: name.clone(),
                slope_ms_per_percent: s.coverage_fit.slope,
                intercept_ms: s.coverage_fit.intercept,
                r2: s.coverage_fit.r2,
                full_screen_ms,
                intercept_percent_of_full_screen: 100.0 * s.coverage_fit.intercept / full_screen_ms.max(1e-9),
            });
            let paper_percent = (name == "sponza").then_some(paper.figure8.sponza_perceptible_percent);
            for (pixels, c) in [("all", &s.quality_all), ("reflective", &s.quality_reflective)] {
                t.figure8.push(quality_row(name, pixels, c, paper_percent));
            }
        }
        if let Some(flythrough) = &results.flythrough {
            t.peers.extend(peer_rows(flythrough));
            // The first run is selective with --refresh all; the one so named, with moving.
            let moving = flythrough.runs.iter().find(|r| r.peer.ends_with(REFRESH_MOVING_LABEL));
            if let (Some(all), Some(moving)) = (flythrough.runs.first(), moving) {
                t.refresh.push(RefreshRow {
                    scene: flythrough.scene.clone(),
                    motion: "flythrough",
                    frames: flythrough.frames,
                    construction_all_ms: all.construction_ms,
                    construction_moving_ms: moving.construction_ms,
                    construction_ratio: moving.construction_ms / all.construction_ms.max(1e-9),
                    total_all_ms: all.total_ms.unwrap_or(0.0),
                    total_moving_ms: moving.total_ms.unwrap_or(0.0),
                });
            }
        }
        t
    }

    /// Writes `NAME.csv` and `NAME.json` for every table.
    pub fn write(&self, out: &Path) -> Result<()> {
        write_rows(out, "table1", &self.table1)?;
        write_rows(out, "figure5", &self.figure5)?;
        write_rows(out, "layouts", &self.layouts)?;
        write_rows(out, "peers", &self.peers)?;
        write_rows(out, "table2", &self.table2)?;
        write_rows(out, "refresh", &self.refresh)?;
        write_rows(out, "table3", &self.table3)?;
        write_rows(out, "coverage", &self.coverage)?;
        write_rows(out, "coverage_fit", &self.coverage_fit)?;
        write_rows(out, "figure8", &self.figure8)
    }
}

fn stage_row(f: &FrameStats, reflective_percent: f64, paper: &Paper) -> StageRow {
    let scenario = f.scenario.to_string();
    let paper_total_ms = paper
        .table2
        .get(&f.scene)
        .and_then(|rows| rows.get(&scenario))
        .map(|p| p.total);
    let t = &f.table2_ms;
    StageRow {
        scene: f.scene.clone(),
        scenario,
        reflective_percent,
        traced_pixels: f.traced_pixels,
        construction_ms: t.construction,
        deferred_ms: t.deferred,
        ray_tracing_ms: t.ray_tracing,
        others_ms: t.others,
        total_ms: t.total,
        paper_total_ms,
    }
}

/// `f` beside `paged`, the same scenario in the paged layout.
fn layout_row(f: &FrameStats, paged: &FrameStats) -> LayoutRow {
    let rays = f.traced_pixels.max(1) as f64;
    let per_ray = |v: u64| v as f64 / rays;
    let a = &f.abuffer;
    LayoutRow {
        scene: f.scene.clone(),
        scenario: f.scenario.to_string(),
        layout: a.layout.to_string(),
        construction_ms: f.table2_ms.construction,
        ray_tracing_ms: f.table2_ms.ray_tracing,
        total_ms: f.table2_ms.total,
        entries: a.entries(),
        allocated_mb: mb(a.allocated_bytes() + a.offsets_bytes),
        traced_pixels: f.traced_pixels,
        loaded_per_ray: per_ray(f.trace.entries_loaded),
        in_window_per_ray: per_ray(f.trace.entries_in_window),
        exact_tests_per_ray: per_ray(f.trace.exact_tests),
        texels_per_ray: per_ray(f.trace.texels_visited),
        ray_tracing_speedup: paged.table2_ms.ray_tracing / f.table2_ms.ray_tracing.max(1e-9),
        construction_ratio: f.table2_ms.construction / paged.table2_ms.construction.max(1e-9),
    }
}

/// One of a run's work counters per ray, where it counts its work.
fn per_ray(r: &PeerRun, counter: fn(&TraceStats) -> u64) -> Option<f64> {
    r.work.as_ref().map(|w| counter(w) as f64 / r.work_rays.max(1) as f64)
}

fn peer_rows(p: &Peers) -> Vec<PeerRow> {
    let Some(selective) = p.runs.first() else {
        return Vec::new();
    };
    let over = |a: f64, b: f64| a / b.max(1e-9);
    p.runs
        .iter()
        .map(|r| PeerRow {
            scene: p.scene.clone(),
            motion: if p.moving { "flythrough" } else { "static" },
            frames: p.frames,
            peer: r.peer.clone(),
            device: r.device.clone(),
            construction_ms: r.construction_ms,
            trace_ms: r.trace_ms,
            total_ms: r.total_ms,
            rays: r.rays,
            mrays_per_s: r.rays as f64 / (r.trace_ms * 1e3).max(1e-9),
            memory_mb: r.memory_bytes.map(mb),
            build_ms: r.build_ms,
            construction_over_selective: over(r.construction_ms, selective.construction_ms),
            trace_over_selective: over(r.trace_ms, selective.trace_ms),
            total_over_selective: r.total_ms.zip(selective.total_ms).map(|(a, b)| over(a, b)),
            memory_over_selective: r
                .memory_bytes
                .zip(selective.memory_bytes)
                .map(|(a, b)| over(a as f64, b as f64)),
            voxels_per_ray: per_ray(r, |w| w.voxels_visited),
            texels_per_ray: per_ray(r, |w| w.texels_visited),
            empty_texels_per_ray: per_ray(r, |w| w.empty_texels),
            entries_per_ray: per_ray(r, |w| w.entries_loaded),
            exact_tests_per_ray: per_ray(r, |w| w.exact_tests),
            nodes_per_ray: per_ray(r, |w| w.nodes_visited),
            screen_space_share: per_ray(r, |w| w.screen_space_hits)
                .filter(|_| r.work.as_ref().is_some_and(|w| w.screen_space_steps > 0)),
        })
        .collect()
}

fn quality_row(scene: &str, pixels: &'static str, c: &Comparison, paper: Option<f64>) -> QualityRow {
    QualityRow {
        scene: scene.to_string(),
        pixels,
        compared: c.pixels,
        perceptible: c.perceptible,
        perceptible_percent: c.perceptible_percent,
        flip_mean: c.flip_mean,
        psnr_db: c.psnr_db,
        paper_perceptible_percent: paper,
    }
}
