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
//! Scenario `none` runs the left branch only. The voxel, A-buffer and trace passes come with
//! their own issues; until then `full` and `selective` are refused.

use super::gbuffer::{GBuffer, GBufferPass};
use super::scene_gpu::SceneGpu;
use super::shade::{Output, ShadePass};
use super::stats::{AbufferStats, FrameStats, Scenario, VoxelStats};
use crate::gpu::Gpu;
use crate::profiler::Profiler;
use crate::scene::{Camera, Scene};
use anyhow::{Result, bail};

pub struct Renderer<'g> {
    gpu: &'g Gpu,
    scene_name: String,
    triangles: usize,
    degenerate_triangles: usize,
    scene: SceneGpu,
    gbuffer: GBuffer,
    output: Output,
    gbuffer_pass: GBufferPass,
    shade_pass: ShadePass,
    profiler: Profiler,
}

/// The G-buffer read back to the CPU, one `[f32; 4]` per pixel and target, row-major.
pub struct GBufferReadback {
    pub width: u32,
    pub height: u32,
    pub position_id: Vec<[f32; 4]>,
    pub normal_material: Vec<[f32; 4]>,
    pub diffuse_reflectivity: Vec<[f32; 4]>,
    pub ray_origin_power: Vec<[f32; 4]>,
}

impl<'g> Renderer<'g> {
    pub fn new(gpu: &'g Gpu, scene: &Scene, width: u32, height: u32) -> Result<Renderer<'g>> {
        let max = gpu.limits.max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            bail!("image size {width}×{height} is outside what this adapter renders (1 to {max} per side)");
        }
        let scene_gpu = SceneGpu::new(gpu, scene)?;
        Ok(Renderer {
            gpu,
            scene_name: scene.name.clone(),
            triangles: scene.triangle_count(),
            degenerate_triangles: scene.report.degenerate_triangles,
            gbuffer: GBuffer::new(gpu, width, height),
            output: Output::new(gpu, width, height),
            gbuffer_pass: GBufferPass::new(gpu, &scene_gpu),
            shade_pass: ShadePass::new(gpu, &scene_gpu),
            profiler: Profiler::new(gpu, 16),
            scene: scene_gpu,
        })
    }

    pub fn width(&self) -> u32 {
        self.gbuffer.width
    }
    pub fn height(&self) -> u32 {
        self.gbuffer.height
    }

    /// Renders one frame seen by `camera` (whose size must be the renderer's).
    pub fn render(&mut self, camera: &Camera, view_name: &str, scenario: Scenario) -> Result<FrameStats> {
        if (camera.width, camera.height) != (self.width(), self.height()) {
            bail!(
                "camera is {}×{} but the renderer is {}×{}",
                camera.width,
                camera.height,
                self.width(),
                self.height()
            );
        }
        if scenario != Scenario::None {
            bail!(
                "scenario '{scenario}' is not implemented yet (it needs the voxel, A-buffer and trace passes); use --scenario none"
            );
        }
        let gpu = self.gpu;
        self.gbuffer_pass.prepare(gpu, camera);
        self.shade_pass.prepare(gpu, camera);
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });

        // 1. Deferred geometry step: G-buffers (Figure 3).
        self.profiler.scope(gpu, &mut encoder, "gbuffer", |enc| {
            self.gbuffer_pass.record(enc, &self.scene, &self.gbuffer)
        });
        // 2. Deferred shading of every pixel (§3.2.3).
        self.profiler.scope(gpu, &mut encoder, "shade", |enc| {
            self.shade_pass
                .record(gpu, enc, &self.scene, &self.gbuffer, &self.output)
        });

        self.profiler.resolve(&mut encoder);
        gpu.queue.submit([encoder.finish()]);
        let timings = self.profiler.finish(gpu)?;
        let counters = gpu.read_buffer(&self.shade_pass.counters, 0, 4)?;
        let reflective_pixels = u32::from_le_bytes(counters[0..4].try_into().expect("4 bytes")) as u64;

        Ok(FrameStats {
            scene: self.scene_name.clone(),
            view: view_name.to_string(),
            adapter: gpu.info.name.clone(),
            scenario,
            width: self.width(),
            height: self.height(),
            triangles: self.triangles,
            degenerate_triangles: self.degenerate_triangles,
            timing_source: timings.source,
            timings_ms: timings,
            gbuffer_bytes: self.gbuffer.bytes(),
            abuffer: AbufferStats::default(),
            voxels: VoxelStats::default(),
            reflective_pixels,
            traced_pixels: 0,
        })
    }

    /// The last frame's image, sRGB RGBA8.
    pub fn read_output(&self) -> Result<image::RgbaImage> {
        let data = self.gpu.read_texture(&self.output.texture)?;
        image::RgbaImage::from_raw(self.width(), self.height(), data)
            .ok_or_else(|| anyhow::anyhow!("output readback has the wrong size"))
    }

    /// The last frame's G-buffer.
    pub fn read_gbuffer(&self) -> Result<GBufferReadback> {
        let read_f32 = |i: usize| -> Result<Vec<[f32; 4]>> {
            let bytes = self.gpu.read_texture(&self.gbuffer.targets[i])?;
            Ok(bytemuck::pod_collect_to_vec(&bytes))
        };
        let read_f16 = |i: usize| -> Result<Vec<[f32; 4]>> {
            let bytes = self.gpu.read_texture(&self.gbuffer.targets[i])?;
            let halves: Vec<half::f16> = bytemuck::pod_collect_to_vec(&bytes);
            Ok(halves
                .chunks_exact(4)
                .map(|c| [c[0].to_f32(), c[1].to_f32(), c[2].to_f32(), c[3].to_f32()])
                .collect())
        };
        Ok(GBufferReadback {
            width: self.width(),
            height: self.height(),
            position_id: read_f32(0)?,
            normal_material: read_f32(1)?,
            diffuse_reflectivity: read_f16(2)?,
            ray_origin_power: read_f32(3)?,
        })
    }
}
