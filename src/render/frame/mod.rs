//! The whole frame, top to bottom — the paper's Figure 1:
//!
//! ```text
//!            mesh data
//!     ┌──────────┼───────────┐
//!  G-buffers  A-buffers    voxels        (geometry stage: rasterized every frame)
//!     │          └─────┬─────┘
//!  deferred shading  ray tracing         (lighting stage)
//!     └────────┬───────┘
//!         final image
//! ```
//!
//! Scenario `none` runs the left branch only; `full` (Hu et al. 2014: all-axes A-buffers, every
//! covered pixel traced) and `selective` (the paper: dominant-axis A-buffers, only reflective
//! pixels traced) also build the two-level representation and trace reflections through it.
//! The peer, `bvh`, traces the same pixels as `selective` through a BVH built on the CPU.

use crate::gpu::Gpu;
use crate::profiler::Profiler;
use crate::render::deferred::depth_pyramid::{self, DepthPyramid};
use crate::render::deferred::gbuffer::{GBuffer, GBufferPass};
use crate::render::deferred::shade::{Output, Reflections, ShadePass};
use crate::render::ggx::is_glossy;
use crate::render::representation::abuffer::{
    AbufferMode, AbufferStats, Abuffers, FragmentEstimate, Storage, StorageSettings,
};
use crate::render::representation::grid::GridUniform;
use crate::render::representation::pool::PAGE_BYTES;
use crate::render::representation::voxels::Voxels;
use crate::render::scene_gpu::animate::AnimatePass;
use crate::render::scene_gpu::{Geometry, SceneGpu};
use crate::render::trace::bvh::{Bvh, BvhGeometry, BvhStats};
use crate::render::trace::denoise::DenoisePass;
use crate::render::trace::{MAX_GLOSSY_RAYS, TraceFrame, TracePass, TraceSet, Traversal, origin_offset};
use crate::scene::{Bounds, Camera, Scene, SceneBox};
use anyhow::{Result, bail};
use glam::Vec3;
use settings::{Refresh, RenderSettings, Scenario};
use stats::{FrameStats, Pass};

#[cfg(not(target_arch = "wasm32"))]
pub mod aov;
#[cfg(not(target_arch = "wasm32"))]
pub mod debug;
mod readback;
pub mod settings;
pub mod stats;

/// Re-runs of an overflowing frame before giving up (each grows the pool to what was asked).
const MAX_REGROWTHS: u32 = 4;

/// The two-level scene representation (the paper's Figure 1, second row) and the trace through
/// it.
pub struct Representation {
    /// The scene box, N and M, and the mode: one uniform for every pass that reads them.
    grid: wgpu::Buffer,
    pub voxels: Voxels,
    pub abuffers: Abuffers,
    pub trace: TracePass,
    /// The mode the voxels and A-buffers (those of the static meshes, where something moves)
    /// now hold, if a later frame may keep them (`None`: the next frame builds them).
    kept: Option<AbufferMode>,
}

/// The scene box of the voxels and A-buffers: around the static meshes and all that the moving
/// ones can reach, so that it stays put while they move (and the static part can be kept).
fn scene_box_of(static_bounds: Option<Bounds>, moving_bounds: Option<Bounds>) -> SceneBox {
    Bounds::union(static_bounds.into_iter().chain(moving_bounds)).enclosing_cube()
}

/// Scenario `bvh`: the BVH and the trace through it.
pub struct BvhTrace {
    pub bvh: Bvh,
    pub trace: TracePass,
}

fn grid_buffer(gpu: &Gpu) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("grid"),
        size: std::mem::size_of::<GridUniform>() as u64,
        // A uniform of the building passes. (No pass binds it as storage since the trace takes
        // the grid as a value, `TraceFrame`: STORAGE is a leftover.)
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

pub struct Renderer<'g> {
    gpu: &'g Gpu,
    settings: RenderSettings,
    scene_name: String,
    voxel_resolution: u32,
    scene_box: SceneBox,
    /// How far (world) reflection rays start off their surface ([`origin_offset`]).
    origin_offset: f32,
    /// The bounds of the meshes that do not move, and those the moving ones stay inside
    /// ([`Scene::swept_moving_bounds`], grown if a motion ever leaves them).
    static_bounds: Option<Bounds>,
    moving_bounds: Option<Bounds>,
    triangles: usize,
    degenerate_triangles: usize,
    /// What the A-buffers will hold at most, to refuse a scene they cannot before building.
    fragments: FragmentEstimate,
    scene: SceneGpu,
    gbuffer: GBuffer,
    output: Output,
    gbuffer_pass: GBufferPass,
    /// The G-buffer's depths for the trace's screen-space stage: made when the stage is first
    /// on, and kept; until then the trace binds `no_depth_pyramid`.
    depth_pyramid: Option<DepthPyramid>,
    no_depth_pyramid: wgpu::TextureView,
    shade_pass: ShadePass,
    /// The glossy reflections' denoiser: in a scene that may have glossy surfaces, with
    /// `denoise`.
    denoise: Option<DenoisePass>,
    /// Whether a surface may be glossy: a glTF material whose roughness factor (the most its
    /// texture can give) is rough beyond a mirror. Elsewhere the denoiser's full-screen passes
    /// would filter nothing (215 ms a 1080p frame on lavapipe).
    may_be_glossy: bool,
    representation: Option<Representation>,
    /// What scenario `bvh` builds its tree from, until it first runs; then its tree and trace.
    bvh_geometry: Option<BvhGeometry>,
    bvh: Option<BvhTrace>,
    profiler: Profiler,
    /// The screen-coverage experiment's region: `rows` in every `period` (see
    /// [`TraceSet::CoveredRows`]).
    coverage_region: Option<(u32, u32)>,
    /// Moves the moving meshes (`None`: nothing in the scene moves).
    animate: Option<AnimatePass>,
    /// Seconds into the animation.
    time: f32,
    /// The scenario of the last frame rendered.
    last_scenario: Option<Scenario>,
    /// Frames rendered: each draws its own lobe samples.
    frame_index: u32,
}

impl<'g> Renderer<'g> {
    pub fn new(gpu: &'g Gpu, scene: &Scene, width: u32, height: u32) -> Result<Renderer<'g>> {
        Self::with_settings(gpu, scene, RenderSettings::new(width, height))
    }

    pub fn with_settings(gpu: &'g Gpu, scene: &Scene, settings: RenderSettings) -> Result<Renderer<'g>> {
        let (width, height) = (settings.width, settings.height);
        let max = gpu.limits.max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            bail!("image size {width}×{height} is outside what this adapter renders (1 to {max} per side)");
        }
        let scene_gpu = SceneGpu::new(gpu, scene)?;
        let animate = AnimatePass::new(gpu, scene, &scene_gpu);
        let (static_bounds, moving_bounds) = (scene.static_bounds(), scene.swept_moving_bounds());
        let gbuffer = GBuffer::new(gpu, width, height, !scene_gpu.plain_blend);
        let may_be_glossy = scene.materials.iter().any(|m| m.fresnel && is_glossy(m.roughness));
        let denoise = (may_be_glossy && settings.denoise).then(|| DenoisePass::new(gpu, &scene_gpu, &gbuffer));
        let renderer = Renderer {
            gpu,
            settings,
            scene_name: scene.name.clone(),
            voxel_resolution: settings.voxels.unwrap_or(scene.voxels),
            scene_box: scene_box_of(static_bounds, moving_bounds),
            origin_offset: origin_offset(&scene.bounds()),
            static_bounds,
            moving_bounds,
            triangles: scene.triangle_count(),
            degenerate_triangles: scene.report.degenerate_triangles,
            fragments: FragmentEstimate::of(scene),
            depth_pyramid: settings.screen_space.then(|| DepthPyramid::new(gpu, &gbuffer)),
            no_depth_pyramid: depth_pyramid::stand_in(gpu),
            gbuffer,
            output: Output::new(gpu, width, height),
            gbuffer_pass: GBufferPass::new(gpu, &scene_gpu),
            shade_pass: ShadePass::new(gpu, &scene_gpu),
            denoise,
            may_be_glossy,
            representation: None,
            bvh_geometry: Some(BvhGeometry::new(scene)),
            bvh: None,
            profiler: Profiler::new(gpu, 16),
            coverage_region: None,
            animate,
            time: 0.0,
            last_scenario: None,
            frame_index: 0,
            scene: scene_gpu,
        };
        gpu.wait()?;
        if let Some(e) = gpu.take_error() {
            bail!("the GPU refused the renderer's resources: {e}");
        }
        Ok(renderer)
    }

    /// The representation, built on first use (scenario `none` never allocates it).
    pub fn representation(&mut self) -> Result<&Representation> {
        if self.representation.is_none() {
            let m = self.settings.abuffer;
            let grid = grid_buffer(self.gpu);
            let voxels = Voxels::new(self.gpu, &self.scene, &grid, self.voxel_resolution)?;
            let pages = self
                .settings
                .initial_pool_pages
                .unwrap_or(((m as u64 * m as u64) / 2) as u32);
            let abuffers = Abuffers::new(
                self.gpu,
                &self.scene,
                &voxels,
                &grid,
                m,
                StorageSettings {
                    layout: self.settings.layout,
                    initial_pages: pages,
                    guard_pages: self.settings.guard_pages,
                    long_sort: self.settings.long_sort,
                    moving: self.refreshes_moving_only(),
                    // Every fragment in all three axes (`full`): the most any mode stores.
                    expected_entries: Some((3.0 * self.fragments.fragments(m, self.scene_box.size)).ceil() as u64),
                },
            )?;
            let trace = self.trace_pass(Traversal::Representation {
                voxels: &voxels,
                entries: abuffers.read_access(),
            });
            self.representation = Some(Representation {
                grid,
                voxels,
                abuffers,
                trace,
                kept: None,
            });
        }
        Ok(self.representation.as_ref().expect("just built"))
    }

    /// Whether frames rebuild only the moving meshes' part (`--refresh moving` in a scene in
    /// which something moves).
    fn refreshes_moving_only(&self) -> bool {
        self.settings.refresh == Refresh::Moving && self.animate.is_some()
    }

    /// What later frames rebuild. Where something moves the representation is made anew for
    /// the new mode (`--refresh moving` keeps a static part that `all` has no room for).
    pub fn set_refresh(&mut self, refresh: Refresh) {
        if refresh != self.settings.refresh && self.animate.is_some() {
            self.representation = None;
        }
        self.settings.refresh = refresh;
    }

    /// A trace through `traversal`, of this renderer's G-buffer, with its depth pyramid or the
    /// stand-in.
    fn trace_pass(&self, traversal: Traversal) -> TracePass {
        let pyramid = self.depth_pyramid.as_ref().map_or(&self.no_depth_pyramid, |p| &p.view);
        let screen = (&self.gbuffer, pyramid);
        TracePass::new(
            self.gpu,
            &self.scene,
            screen,
            traversal,
            self.settings.trace_chunk,
            self.may_be_glossy,
        )
    }

    /// Whether later frames march the first bounce on the screen first. Switched on the first
    /// time, it makes the depth pyramid, and the traces made so far anew to bind it.
    pub fn set_screen_space(&mut self, on: bool) {
        self.settings.screen_space = on;
        if on && self.depth_pyramid.is_none() {
            self.depth_pyramid = Some(DepthPyramid::new(self.gpu, &self.gbuffer));
            if let Some(mut r) = self.representation.take() {
                r.trace = self.trace_pass(Traversal::Representation {
                    voxels: &r.voxels,
                    entries: r.abuffers.read_access(),
                });
                self.representation = Some(r);
            }
            if let Some(mut b) = self.bvh.take() {
                b.trace = self.trace_pass(Traversal::Bvh(&b.bvh.layout));
                self.bvh = Some(b);
            }
        }
    }

    /// Rays per glossy pixel, and whether the denoiser filters them, for later frames (turned
    /// on, it starts without history).
    pub fn set_glossy(&mut self, rays: u32, denoise: bool) {
        self.settings.glossy_rays = rays;
        self.settings.denoise = denoise;
        if !(denoise && self.may_be_glossy) {
            self.denoise = None;
        } else if self.denoise.is_none() {
            self.denoise = Some(DenoisePass::new(self.gpu, &self.scene, &self.gbuffer));
        }
    }

    /// Scenario `bvh`'s tree and trace, made on first use (its tree is built by the frame).
    fn bvh_trace(&mut self) -> &mut BvhTrace {
        if self.bvh.is_none() {
            let geometry = self.bvh_geometry.take().expect("the geometry until the BVH is made");
            let bvh = Bvh::new(self.gpu, geometry);
            let trace = self.trace_pass(Traversal::Bvh(&bvh.layout));
            self.bvh = Some(BvhTrace { bvh, trace });
        }
        self.bvh.as_mut().expect("just made")
    }

    /// Tests: the denoiser's next frame takes the last of its frames' stamps (the one after
    /// comes round to the first again).
    #[doc(hidden)]
    pub fn skip_to_last_denoise_stamp(&mut self) {
        if let Some(denoise) = self.denoise.as_mut() {
            denoise.skip_to_last_stamp();
        }
    }

    /// Moves the scene's moving meshes to `t` seconds for the frames that follow (the scene box
    /// holds them at every time). The camera is the caller's: see [`crate::View::at`].
    pub fn set_time(&mut self, t: f32) {
        self.time = t;
    }

    /// For the screen-coverage experiment (§4.3.2): trace every covered pixel in `rows` rows of
    /// every `period` (interleaved over the screen), whatever its reflectivity, in scenarios
    /// `full` and `selective` alike; `None` restores the scenario's own set.
    pub fn set_coverage_region(&mut self, rows_of_period: Option<(u32, u32)>) {
        self.coverage_region = rows_of_period;
    }

    pub fn width(&self) -> u32 {
        self.gbuffer.width
    }
    pub fn height(&self) -> u32 {
        self.gbuffer.height
    }

    /// Renders one frame seen by `camera` (whose size must be the renderer's). A frame whose
    /// A-buffers overflowed the pool is re-run with a pool grown to what it asked for, so the
    /// returned frame never misses fragments.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn render(&mut self, camera: &Camera, view_name: &str, scenario: Scenario) -> Result<FrameStats> {
        pollster::block_on(self.render_async(camera, view_name, scenario))
    }

    /// [`Renderer::render`] as a future: the frame's readbacks (the packed count, the counters,
    /// the timestamps) are awaited, which the browser needs (it cannot block).
    pub async fn render_async(&mut self, camera: &Camera, view_name: &str, scenario: Scenario) -> Result<FrameStats> {
        if (camera.width, camera.height) != (self.width(), self.height()) {
            bail!(
                "camera is {}×{} but the renderer is {}×{}",
                camera.width,
                camera.height,
                self.width(),
                self.height()
            );
        }
        let mode = match scenario {
            Scenario::None | Scenario::Bvh => None,
            Scenario::Full => Some(AbufferMode::AllAxes),
            Scenario::Selective => Some(AbufferMode::Dominant),
        };
        self.last_scenario = Some(scenario);
        let mut regrowths = 0;
        loop {
            let stats = self.render_once(camera, view_name, scenario, mode).await?;
            // Only the paged pool overflows (packed storage is sized from the count first).
            let Some(Representation {
                abuffers:
                    Abuffers {
                        storage: Storage::Paged { pool, .. },
                        ..
                    },
                ..
            }) = &mut self.representation
            else {
                return Ok(stats);
            };
            if mode.is_none() || stats.abuffer.overflow == 0 {
                return Ok(FrameStats {
                    abuffer: AbufferStats {
                        regrowths,
                        ..stats.abuffer
                    },
                    ..stats
                });
            }
            if regrowths == MAX_REGROWTHS {
                bail!(
                    "the A-buffer pool still overflowed after {MAX_REGROWTHS} regrowths ({} pages)",
                    pool.capacity_pages
                );
            }
            // Ask for what the frame requested, with headroom for a GPU's racing allocations.
            let wanted = (stats.abuffer.requested_pages as f64 * 1.15).ceil() as u64 + 1024;
            // A pool that overflowed asks for more than the lists need (a fragment that finds
            // it full asks again): refused only when a pool as large as the bindings allow
            // overflowed (Sponza's all-axes lists asked for 3,983 MiB from a pool of 64 MiB,
            // and fit in 2,048).
            if stats.abuffer.requested_pages > pool.max_pages() && pool.capacity_pages as u64 >= pool.max_pages() {
                let mib = |pages: u64| (pages * PAGE_BYTES) >> 20;
                bail!(
                    "the paged A-buffers need {} MiB of pages, more than the {} MiB that this adapter's bindings hold \
                     ({} of {} MiB); lower --abuffer, or use --layout packed (8-byte entries)",
                    mib(stats.abuffer.requested_pages),
                    mib(pool.max_pages()),
                    pool.entries.bindings,
                    (pool.entries.chunk_entries * pool.entries.format.bytes()) >> 20,
                );
            }
            let wanted = wanted.min(pool.max_pages()) as u32;
            log::info!(
                "A-buffer pool: {} → {wanted} pages; re-running the frame",
                pool.capacity_pages
            );
            pool.resize(self.gpu, wanted)?;
            if let Some(rep) = &mut self.representation {
                rep.kept = None;
            }
            regrowths += 1;
        }
    }

    /// Measures a static view like the paper (§4.3.1): `warmup` frames rendered and discarded
    /// (they compile shaders and grow the pools), then `repeat` (≥ 1) measured frames; returns
    /// the last one's statistics with each pass's median time. `on_frame` runs after each frame.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn measure(
        &mut self,
        camera: &Camera,
        view_name: &str,
        scenario: Scenario,
        (warmup, repeat): (u32, u32),
        mut on_frame: impl FnMut(),
    ) -> Result<FrameStats> {
        let mut frames = Vec::new();
        for i in 0..warmup + repeat.max(1) {
            let frame = self.render(camera, view_name, scenario)?;
            if i >= warmup {
                frames.push(frame);
            }
            on_frame();
        }
        Ok(stats::median_frame(frames))
    }

    async fn render_once(
        &mut self,
        camera: &Camera,
        view_name: &str,
        scenario: Scenario,
        mode: Option<AbufferMode>,
    ) -> Result<FrameStats> {
        let gpu = self.gpu;
        self.frame_index = self.frame_index.wrapping_add(1);
        if std::env::var_os("SRRT_TEST_GPU_ERROR").is_some() {
            // Tests only: a frame in which the device reports an error.
            gpu.provoke_validation_error();
        }
        // Where the moving meshes are at this frame's time.
        let moved = self.animate.as_ref().map(|animate| animate.prepare(gpu, self.time));
        if let (Some(now), Some(swept)) = (moved, self.moving_bounds)
            && !swept.contains(&now)
        {
            // Outside the bounds computed for the motion (its sampling missed a corner): a
            // box that holds it, with room to spare, and everything built anew in it.
            let grown = Bounds::union([swept, now]);
            let room = (grown.max - grown.min) * 0.05;
            let grown = Bounds {
                min: grown.min - room,
                max: grown.max + room,
            };
            log::info!(
                "a moving mesh left its swept bounds at t = {}: rebuilding in a larger box",
                self.time
            );
            self.moving_bounds = Some(grown);
            self.scene_box = scene_box_of(self.static_bounds, self.moving_bounds);
            if let Some(rep) = &mut self.representation {
                rep.kept = None;
            }
        }

        if let Some(mode) = mode {
            let (fragments, box_size) = (self.fragments, self.scene_box.size);
            let rep = self.representation()?;
            // Refuse, before any rasterizing, what the storage could not hold: the work would
            // run for minutes on a CPU (or past a GPU's watchdog) and still fail.
            let per_fragment = if mode == AbufferMode::AllAxes { 3.0 } else { 1.0 };
            let m = rep.abuffers.resolution;
            let estimate = per_fragment * fragments.fragments(m, box_size);
            let limit = rep.abuffers.max_entries();
            if estimate > limit as f64 {
                let bytes = rep.abuffers.entry_format().bytes() as f64;
                bail!(
                    "the A-buffers would take up to {estimate:.3e} entries ({:.0} MiB; the triangles' areas at M = \
                     {m}), more than the {:.0} MiB ({limit} entries) this adapter's storage holds: lower --abuffer \
                     (entries grow with M²) or simplify the scene",
                    estimate * bytes / (1 << 20) as f64,
                    limit as f64 * bytes / (1 << 20) as f64,
                );
            }
        }
        let set = match (self.coverage_region, scenario) {
            (Some((rows, period)), _) => TraceSet::CoveredRows { rows, period },
            (None, Scenario::Full) => TraceSet::Covered,
            (None, _) => TraceSet::Reflective,
        };
        // The rays' units: the scene box and M (the BVH's rays are measured as the
        // representation's are).
        let mut trace_grid = GridUniform::new(self.scene_box, self.voxel_resolution, self.settings.abuffer, false);
        let bvh_stats = if scenario == Scenario::Bvh {
            let time = self.time;
            let bvh = self.bvh_trace();
            // The tree of the scene at this frame's time (built on the CPU; kept while nothing
            // moves).
            bvh.bvh.update(gpu, time)?
        } else {
            BvhStats::default()
        };
        self.gbuffer_pass
            .prepare(gpu, camera, &self.gbuffer, self.settings.snap_vertices);
        let moving_only = self.refreshes_moving_only();
        let mut representation = mode.and(self.representation.as_mut());
        let bvh = self.bvh.as_ref().filter(|_| scenario == Scenario::Bvh);
        let denoised = scenario.traces() && self.denoise.is_some();
        self.shade_pass.prepare(gpu, camera, scenario.traces(), denoised);
        if let (Some(rep), Some(mode)) = (&representation, mode) {
            let grid = GridUniform::new(
                self.scene_box,
                rep.voxels.resolution,
                rep.abuffers.resolution,
                mode == AbufferMode::AllAxes,
            );
            gpu.queue.write_buffer(&rep.grid, 0, bytemuck::bytes_of(&grid));
            trace_grid = grid;
        }
        let new_encoder = || {
            gpu.device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") })
        };
        let mut encoder = new_encoder();

        // 0. Moving objects: the vertices at rest moved to this frame's time, on the GPU.
        if let Some(animate) = &self.animate {
            self.profiler
                .scope(gpu, &mut encoder, Pass::Animate.name(), |enc| animate.record(enc));
        }
        // 1. Deferred geometry step: G-buffers (Figure 3).
        self.profiler.scope(gpu, &mut encoder, Pass::Gbuffer.name(), |enc| {
            self.gbuffer_pass.record(enc, &self.scene, &self.gbuffer)
        });
        // What this frame builds. `--refresh all` (the paper): everything. `--refresh moving`:
        // a representation is kept while the mode stays (it holds no view-dependent state, so
        // the camera may move); where something moves, the static meshes' part is kept and the
        // moving meshes' part built anew each frame.
        let builds: &[Geometry] = match (&representation, mode) {
            (Some(_), _) if self.settings.refresh == Refresh::All => &[Geometry::All],
            (Some(rep), Some(mode)) => match (rep.kept == Some(mode), moving_only) {
                (false, false) => &[Geometry::All],
                (false, true) => &[Geometry::Static, Geometry::Moving],
                (true, false) => &[],
                (true, true) => &[Geometry::Moving],
            },
            _ => &[],
        };
        let keeps_static = builds == [Geometry::Moving];
        if let Some(rep) = representation.as_mut().filter(|_| builds.contains(&Geometry::Static)) {
            let moving = self.moving_bounds.map(|b| (self.scene_box, b));
            rep.voxels.set_moving_bounds(gpu, moving);
        }
        let mut moving_region = [Vec3::ZERO; 2];
        if let (Some(rep), Some(now), true) = (&representation, moved, moving_only) {
            moving_region = rep.abuffers.moving_region(self.scene_box, now);
        }
        if let Some(rep) = representation.as_mut().filter(|_| !builds.is_empty()) {
            // 2. Coarse layer: conservative voxels with averaged |normals| (§3.2.1), summed in
            //    buffers that only this build holds.
            rep.voxels.prepare(gpu, builds);
            self.profiler.scope(gpu, &mut encoder, Pass::Voxels.name(), |enc| {
                for &geometry in builds {
                    rep.voxels.record(enc, &self.scene, geometry);
                }
            });
            // Kept only where every frame rebuilds the whole grid (`--refresh all`): letting
            // 256 MiB go and making it anew each frame cost Sponza's voxel pass 1.4 → 2.2 s.
            if self.settings.refresh != Refresh::All {
                rep.voxels.release_sums();
            }
            // 3. Fine layer: every triangle rasterized once, conservatively, along its dominant
            //    axis; each fragment stored in its voxel's dominant A-buffer only (selective) or
            //    in all three (full, Hu et al.). Paged: appended to the lists. Packed: counted
            //    per texel…
            if let Some(lists) = rep.abuffers.packed_mut() {
                lists.prepare(gpu, builds);
                lists.set_moving_region(gpu, moving_region);
            }
            self.profiler.scope(gpu, &mut encoder, Pass::Abuffers.name(), |enc| {
                for &geometry in builds {
                    rep.abuffers.record_build(enc, &self.scene, geometry);
                }
            });
            if let Storage::Packed { lists, .. } = &mut rep.abuffers.storage {
                // …the counts scanned into offsets, the storage sized to exactly the count
                //   (the one wait for the GPU inside a frame), every fragment written at its
                //   texel's offset, and each texel sorted by depth.
                self.profiler.scope(gpu, &mut encoder, Pass::AbufferScan.name(), |enc| {
                    for &geometry in builds {
                        lists.record_scan(enc, geometry);
                    }
                });
                gpu.queue
                    .submit([std::mem::replace(&mut encoder, new_encoder()).finish()]);
                lists.reserve_counted(gpu, builds).await?;
                self.profiler.scope(gpu, &mut encoder, Pass::AbufferFill.name(), |enc| {
                    for &geometry in builds {
                        rep.abuffers.record_fill(enc, &self.scene, geometry);
                    }
                });
                let lists = rep.abuffers.packed_mut().expect("packed storage");
                self.profiler.scope(gpu, &mut encoder, Pass::AbufferSort.name(), |enc| {
                    for &geometry in builds {
                        lists.record_sort(enc, geometry);
                    }
                });
                // As the voxels' sums: the offsets and the sort queue are kept only where every
                // frame builds the whole scene's lists; the trace reads their index.
                if self.settings.refresh != Refresh::All {
                    lists.release_build_buffers(gpu);
                }
            }
            // Bookkeeping for the statistics (not part of the method): the paged lists' entries
            // (the voxels count theirs as they resolve; packed storage knows its count).
            if let Some(pool) = rep.abuffers.pool() {
                self.profiler
                    .scope(gpu, &mut encoder, Pass::Census.name(), |enc| pool.record_census(enc));
            }
        }
        // The trace and what it runs through: the representation, or the BVH.
        let tracer = match (&representation, bvh) {
            (Some(rep), _) => Some((&rep.trace, rep.abuffers.read_group())),
            (None, Some(b)) => Some((&b.trace, &b.bvh.group)),
            (None, None) => None,
        };
        if let Some((trace, traversal)) = tracer {
            let screen_space = self.settings.screen_space;
            let offset = self.origin_offset * self.settings.abuffer as f32 / self.scene_box.size;
            trace.prepare(
                gpu,
                &TraceFrame {
                    set,
                    bounces: self.settings.bounces,
                    pixel_angle: camera.pixel_angle(),
                    origin_offset: offset,
                    grid: trace_grid,
                    moving_region,
                    screen_space,
                    view_proj: camera.view_proj(),
                    glossy_rays: self.settings.glossy_rays.clamp(1, MAX_GLOSSY_RAYS),
                    frame: self.frame_index,
                    list_glossy: self.denoise.is_some(),
                },
            );
            // The depths the screen-space stage marches over.
            if screen_space {
                self.profiler
                    .scope(gpu, &mut encoder, Pass::DepthPyramid.name(), |enc| {
                        let pyramid = self.depth_pyramid.as_ref();
                        pyramid.expect("made when the stage was switched on").record(enc)
                    });
            }
            // 4. The pixels to trace: all covered ones (full) or the reflective ones (selective,
            //    bvh), compacted into a list that sizes the trace's indirect dispatch.
            self.profiler.scope(gpu, &mut encoder, Pass::Compact.name(), |enc| {
                trace.record_compaction(enc, &self.scene)
            });
            // 5. Ray tracing: with the screen-space stage, the first bounce on the screen first;
            //    then voxels and the dominant A-buffer (§3.1.2), or the BVH. In chunks of rays,
            //    each its own submission (a GPU's watchdog).
            self.profiler.scope(gpu, &mut encoder, Pass::Trace.name(), |enc| {
                trace.record_trace(gpu, enc, &self.scene, traversal)
            });
        }
        // 6. The glossy pixels' reflections filtered: over the frames, then over the screen.
        let traced = tracer.map(|(trace, _)| &trace.reflections_view);
        let glossy = tracer.and_then(|(trace, _)| trace.glossy_pixels());
        let denoise = self.denoise.as_mut().filter(|_| traced.is_some());
        if let (Some(denoise), Some(traced), Some(glossy)) = (denoise, traced, glossy) {
            denoise.prepare(gpu, camera, self.settings.glossy_rays.clamp(1, MAX_GLOSSY_RAYS));
            self.profiler.scope(gpu, &mut encoder, Pass::Denoise.name(), |enc| {
                denoise.record(gpu, enc, &self.scene, (&self.gbuffer, traced), glossy)
            });
        }
        // 7. Deferred shading of every pixel, blending in the traced reflections (§3.2.3).
        let reflections = Reflections {
            traced: traced.cloned(),
            denoised: self.denoise.as_ref().filter(|_| denoised).map(|d| d.denoised.clone()),
        };
        self.profiler.scope(gpu, &mut encoder, Pass::Shade.name(), |enc| {
            self.shade_pass
                .record(gpu, enc, &self.scene, &self.gbuffer, &self.output, reflections)
        });

        self.profiler.resolve(&mut encoder);
        gpu.queue.submit([encoder.finish()]);
        let mut timings = self.profiler.finish(gpu).await?;
        if bvh_stats.rebuilt {
            // CPU time, before the GPU's passes.
            timings
                .passes
                .insert(0, (Pass::BvhBuild.name().into(), bvh_stats.build_ms));
            timings.total += bvh_stats.build_ms;
        }
        if let Some(rep) = representation.as_mut().filter(|_| !keeps_static && !builds.is_empty()) {
            rep.kept = mode;
        }
        let rasterized = builds.iter().map(|&g| self.scene.triangles_of(g)).sum();
        self.read_frame_stats(view_name, scenario, timings, (rasterized, bvh_stats))
            .await
    }
}
