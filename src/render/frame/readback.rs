//! What the renderer hands out after a frame, read back from the GPU: the frame's statistics
//! (the counters of the passes that ran), the image (sRGB and linear), the G-buffer, the traced
//! reflections and rays, the representation and its pictures. Apart from `mod.rs`, which is the
//! pipeline.

#[cfg(not(target_arch = "wasm32"))]
use super::debug::DebugPicture;
use super::settings::Scenario;
use super::stats::{DeviceStats, FrameStats, RefreshStats, Table2};
use super::{Renderer, Representation};
use crate::gpu::Gpu;
use crate::profiler::PassTimings;
#[cfg(not(target_arch = "wasm32"))]
use crate::render::deferred::gbuffer::GBufferReadback;
use crate::render::representation::abuffer::AbufferStats;
use crate::render::representation::voxels::VoxelStats;
use crate::render::trace::TraceStats;
use crate::render::trace::bvh::BvhStats;
#[cfg(not(target_arch = "wasm32"))]
use crate::render::trace::{ReflectionRay, reflection_rays};
use anyhow::Result;

impl<'g> Renderer<'g> {
    /// What the frame did: the timings with Table 2's groups, and the counters of the passes
    /// that ran, read back; with whether the representation was rebuilt and
    /// the BVH's figures, which the frame knows.
    pub(super) async fn read_frame_stats(
        &self,
        view_name: &str,
        scenario: Scenario,
        timings: PassTimings,
        (rasterized, bvh_stats): (u64, BvhStats),
    ) -> Result<FrameStats> {
        let gpu = self.gpu;
        let representation = self
            .representation
            .as_ref()
            .filter(|_| scenario.builds_representation());
        let tracer = match scenario {
            Scenario::Bvh => self.bvh.as_ref().map(|b| &b.trace),
            _ => representation.map(|rep| &rep.trace),
        };
        let (reflective_pixels, glossy_pixels) = self.shade_pass.read_pixel_counts(gpu).await?;
        let (abuffer, voxels) = match &representation {
            Some(rep) => (rep.abuffers.read_stats(gpu).await?, rep.voxels.read_stats(gpu).await?),
            None => (
                AbufferStats {
                    layout: self.settings.layout,
                    ..Default::default()
                },
                VoxelStats::default(),
            ),
        };
        let refresh = RefreshStats {
            mode: self.settings.refresh,
            triangles_rasterized: rasterized,
            kept_triangles: match representation {
                Some(_) => self.triangles as u64 - rasterized,
                None => 0,
            },
            representation_bytes: abuffer.pool_bytes
                + abuffer.offsets_bytes
                + voxels.bytes
                + representation.map_or(0, |r| r.abuffers.kept_lists_bytes()),
        };
        let (traced_pixels, trace) = match tracer {
            Some(t) => {
                let (pixels, work) = t.read_counters(gpu).await?;
                let submissions = t.submissions() as u64;
                (pixels, TraceStats { submissions, ..work })
            }
            None => (0, TraceStats::default()),
        };
        Ok(FrameStats {
            scene: self.scene_name.clone(),
            view: view_name.to_string(),
            time: self.time,
            adapter: gpu.info.name.clone(),
            device: DeviceStats {
                limits: gpu.limits_choice.name(),
            },
            scenario,
            width: self.width(),
            height: self.height(),
            triangles: self.triangles,
            degenerate_triangles: self.degenerate_triangles,
            timing_source: timings.source,
            table2_ms: Table2::from(&timings),
            timings_ms: timings,
            gbuffer_bytes: self.gbuffer.bytes(),
            depth_pyramid_bytes: self.depth_pyramid.as_ref().map_or(0, |p| p.bytes()),
            abuffer,
            voxels,
            reflective_pixels,
            glossy_pixels,
            traced_pixels,
            trace,
            bvh: bvh_stats,
            refresh,
        })
    }

    /// The representation of the last frame, if its scenario built one.
    pub fn last_representation(&self) -> Option<&Representation> {
        self.representation
            .as_ref()
            .filter(|_| self.last_scenario.is_some_and(Scenario::builds_representation))
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// A picture of the last frame's representation, or of its rays (`None`: its scenario
    /// built none, or traced none).
    pub fn debug_picture(&self, which: DebugPicture) -> Result<Option<image::RgbImage>> {
        if which == DebugPicture::ScreenSpace {
            let Some(reflections) = self.read_reflections()? else {
                return Ok(None);
            };
            // The pixels the trace lists (trace.wgsl's `compact`).
            let all_covered = self.last_scenario == Some(Scenario::Full);
            let g = self.read_gbuffer()?;
            let traced: Vec<bool> = (0..g.position_id.len())
                .map(|i| g.position_id[i][3] >= 0.0 && (all_covered || g.diffuse_reflectivity[i][3] > 0.0))
                .collect();
            let frame = self.read_output()?;
            return Ok(Some(super::debug::screen_space_picture(
                self.gbuffer.width,
                &traced,
                &reflections,
                &frame,
            )));
        }
        self.last_representation()
            .map(|rep| which.draw(self.gpu, rep))
            .transpose()
    }

    pub fn gpu(&self) -> &'g Gpu {
        self.gpu
    }

    /// The box of the voxels and A-buffers (it holds the moving meshes at every time).
    pub fn scene_box(&self) -> crate::scene::SceneBox {
        self.scene_box
    }

    /// The texture the frame is shaded into (RGBA8 holding sRGB values; it may be viewed as
    /// `Rgba8UnormSrgb`).
    pub fn output_texture(&self) -> &wgpu::Texture {
        &self.output.texture
    }

    /// The last frame's image, sRGB RGBA8.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_output(&self) -> Result<image::RgbaImage> {
        pollster::block_on(self.read_output_async())
    }

    /// [`Renderer::read_output`] as a future (the browser's).
    pub async fn read_output_async(&self) -> Result<image::RgbaImage> {
        let data = self.gpu.read_texture_level_async(&self.output.texture, 0).await?;
        image::RgbaImage::from_raw(self.width(), self.height(), data)
            .ok_or_else(|| anyhow::anyhow!("output readback has the wrong size"))
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// The last frame linear, before sRGB encoding (RGBA, half precision), row by row.
    pub fn read_linear_output(&self) -> Result<Vec<[f32; 4]>> {
        self.gpu.read_rgba_f32(&self.output.linear)
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// The last frame's traced reflection per pixel (linear RGB; meaningful on the pixels it
    /// traced), or `None` when it traced nothing.
    pub fn read_reflections(&self) -> Result<Option<Vec<[f32; 4]>>> {
        let trace = match self.last_scenario {
            Some(Scenario::Bvh) => self.bvh.as_ref().map(|b| &b.trace),
            Some(Scenario::Full | Scenario::Selective) => self.representation.as_ref().map(|r| &r.trace),
            _ => None,
        };
        let Some(trace) = trace else { return Ok(None) };
        Ok(Some(self.gpu.read_rgba_f32(&trace.reflections)?))
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// The first-bounce reflection rays that the last frame's `selective` or `bvh` traced (or
    /// would have traced, from its G-buffer).
    pub fn reflection_rays(&self) -> Result<Vec<ReflectionRay>> {
        let texel = self.scene_box.size / self.settings.abuffer as f32;
        Ok(reflection_rays(&self.read_gbuffer()?, texel, self.origin_offset))
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// The last frame's depth pyramid (the last frame that marched the screen built it).
    pub fn read_depth_pyramid(&self) -> Result<Vec<crate::render::deferred::depth_pyramid::PyramidLevel>> {
        match &self.depth_pyramid {
            Some(pyramid) => pyramid.read(self.gpu),
            None => anyhow::bail!("no depth pyramid: the screen-space stage has not been on"),
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// The last frame's G-buffer.
    pub fn read_gbuffer(&self) -> Result<GBufferReadback> {
        self.gbuffer.read(self.gpu)
    }
}
