//! The coarse layer: conservative voxelization into an N³ grid of average |normals| (the
//! paper's §3.1.1 and §3.2.1; `voxels.wgsl`), summed exactly in fixed point so that the grid
//! does not depend on the order of the fragments. Cleared and rebuilt every frame.

use super::scene_gpu::{self, SceneGpu};
use super::stats::VoxelStats;
use super::{entries, grid};
use crate::gpu::{Gpu, StorageOnlyTarget, layout};
use anyhow::{Result, bail};

pub struct Voxels {
    pub resolution: u32,
    /// N³ packed states (see `grid.wgsl`).
    pub states: wgpu::Buffer,
    /// `[voxels whose sums may have wrapped, filled]`.
    pub counters: wgpu::Buffer,
    /// Per voxel: fixed-point sums of |normal| x, y, z and the fragment count (N³ words each).
    sums: [wgpu::Buffer; 4],
    pipeline: wgpu::RenderPipeline,
    resolve: wgpu::ComputePipeline,
    group: wgpu::BindGroup,
    target: StorageOnlyTarget,
    triangle_vertices: u32,
}

impl Voxels {
    /// `grid`: the grid uniform the representation shares.
    pub fn new(gpu: &Gpu, scene: &SceneGpu, grid: &wgpu::Buffer, resolution: u32) -> Result<Voxels> {
        let device = &gpu.device;
        let bytes = (resolution as u64).pow(3) * 4;
        if resolution == 0 || bytes > gpu.limits.max_storage_buffer_binding_size {
            bail!(
                "a {resolution}³ voxel grid needs {} MiB in one storage binding; this adapter allows {} MiB",
                bytes >> 20,
                gpu.limits.max_storage_buffer_binding_size >> 20
            );
        }
        let states = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("voxel states"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let counters = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("voxel counters"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let sums = ["voxel sums x", "voxel sums y", "voxel sums z", "voxel fragments"].map(|label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        let entry = |binding, ty| {
            // Writable storage is not allowed in vertex shaders without an extra feature.
            let visibility = match ty {
                wgpu::BufferBindingType::Storage { read_only: false } => {
                    wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE
                }
                _ => wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
            };
            layout::buffer(binding, visibility, ty)
        };
        let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("voxels"),
            entries: &[
                entry(0, storage(true)),
                layout::sized::<grid::GridUniform>(entry(1, wgpu::BufferBindingType::Uniform)),
                entry(2, storage(false)),
                entry(3, storage(false)),
                entry(4, storage(false)),
                entry(5, storage(false)),
                entry(6, storage(false)),
                entry(7, storage(false)),
            ],
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("voxels"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: scene.vertices.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: grid.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: states.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: counters.as_entire_binding(),
                },
                entries::bind(4, &sums[0]),
                entries::bind(5, &sums[1]),
                entries::bind(6, &sums[2]),
                entries::bind(7, &sums[3]),
            ],
        });
        let module = gpu.shader(
            "voxels.wgsl",
            &[grid::WGSL, scene_gpu::VERTEX_WGSL, include_str!("voxels.wgsl")],
        );
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("voxels"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = StorageOnlyTarget::pipeline(gpu, "voxelize", &pipeline_layout, &module, &[]);
        let resolve = gpu.compute_pipeline(&pipeline_layout, &module, "resolve");
        Ok(Voxels {
            resolution,
            states,
            counters,
            sums,
            pipeline,
            resolve,
            group,
            target: StorageOnlyTarget::new(gpu, resolution),
            triangle_vertices: scene.vertex_count,
        })
    }

    /// Clears the sums, voxelizes every triangle and resolves the sums into the states.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        for sums in &self.sums {
            encoder.clear_buffer(sums, 0, None);
        }
        encoder.clear_buffer(&self.counters, 0, None);
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("voxelize"),
                color_attachments: &[Some(self.target.attachment())],
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.group, &[]);
            pass.draw(0..self.triangle_vertices, 0..1);
        }
        self.dispatch_per_voxel(encoder, &self.resolve);
    }

    fn dispatch_per_voxel(&self, encoder: &mut wgpu::CommandEncoder, pipeline: &wgpu::ComputePipeline) {
        let groups = (self.resolution as u64).pow(3).div_ceil(256) as u32;
        let (x, y) = (groups.min(65535), groups.div_ceil(65535));
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        pass.dispatch_workgroups(x, y, 1);
    }

    /// The packed states, for tests and debug images.
    pub fn read_states(&self, gpu: &Gpu) -> Result<Vec<u32>> {
        Ok(bytemuck::pod_collect_to_vec(&gpu.read_buffer(
            &self.states,
            0,
            self.states.size(),
        )?))
    }

    /// The states the trace reads and the sums that build them.
    pub fn bytes(&self) -> u64 {
        self.states.size() + self.sums.iter().map(|b| b.size()).sum::<u64>()
    }

    /// The last build's figures: voxels filled, fixed-point sums that may have wrapped.
    pub fn read_stats(&self, gpu: &Gpu) -> Result<VoxelStats> {
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&gpu.read_buffer(&self.counters, 0, 8)?);
        Ok(VoxelStats {
            resolution: self.resolution,
            filled: words[1] as u64,
            bytes: self.bytes(),
            saturated: words[0] as u64,
        })
    }
}
