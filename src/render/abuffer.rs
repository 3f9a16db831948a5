//! The fine layer: three per-axis paged linked-list A-buffers (the paper's §3.1.1, §3.2.1;
//! `abuffer.wgsl`), in dominant-axis or all-axes mode, rebuilt every frame into the [`Pool`].

use super::grid::{self, GridUniform};
use super::pool::{self, Pool};
use super::scene_gpu::MATERIAL_WGSL;
use super::scene_gpu::{GpuVertex, SceneGpu};
use super::shading;
use super::voxels::Voxels;
use crate::gpu::{Gpu, StorageOnlyTarget, layout};
use anyhow::Result;
use wgpu::util::DeviceExt;

/// Which projections store a fragment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AbufferMode {
    /// The paper: only the projection of the fragment's voxel's dominant axis.
    Dominant,
    /// Hu et al. 2014: all three.
    AllAxes,
}

pub struct Abuffers {
    pub resolution: u32,
    pub pool: Pool,
    pipeline: wgpu::RenderPipeline,
    /// Per axis: the grid uniform and the voxel states (group 3).
    grids: Vec<(wgpu::Buffer, wgpu::BindGroup)>,
    target: StorageOnlyTarget,
}

impl Abuffers {
    pub fn new(
        gpu: &Gpu,
        scene: &SceneGpu,
        voxels: &Voxels,
        resolution: u32,
        capacity_pages: u32,
        guard_pages: u32,
    ) -> Result<Abuffers> {
        let device = &gpu.device;
        let texels = resolution as u64 * resolution as u64;
        if resolution == 0 || texels > u32::MAX as u64 / 3 || resolution > gpu.limits.max_texture_dimension_2d {
            anyhow::bail!(
                "A-buffer resolution {resolution} is outside what this adapter supports (1 to {})",
                gpu.limits.max_texture_dimension_2d
            );
        }
        let pool = Pool::new(gpu, texels as u32, capacity_pages, guard_pages)?;
        let grid_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("abuffer grid"),
            entries: &[
                layout::uniform(0, wgpu::ShaderStages::VERTEX_FRAGMENT),
                layout::storage(1, wgpu::ShaderStages::FRAGMENT, true),
            ],
        });
        let grids = (0..3)
            .map(|_| {
                let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("abuffer grid"),
                    contents: bytemuck::bytes_of(&<GridUniform as bytemuck::Zeroable>::zeroed()),
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                });
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("abuffer grid"),
                    layout: &grid_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: voxels.states.as_entire_binding(),
                        },
                    ],
                });
                (buffer, group)
            })
            .collect();
        let module = gpu.shader(
            "abuffer.wgsl",
            &[
                shading::WGSL,
                MATERIAL_WGSL,
                grid::WGSL,
                pool::WGSL,
                include_str!("abuffer.wgsl"),
            ],
        );
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("abuffer"),
            bind_group_layouts: &[
                Some(&scene.scene_layout),
                Some(&pool.layout),
                Some(&scene.material_layout),
                Some(&grid_layout),
            ],
            immediate_size: 0,
        });
        let pipeline = StorageOnlyTarget::pipeline(gpu, "abuffer", &layout, &module, &[Some(GpuVertex::layout())]);
        Ok(Abuffers {
            resolution,
            pool,
            pipeline,
            grids,
            target: StorageOnlyTarget::new(gpu, resolution),
        })
    }

    pub fn prepare(&self, gpu: &Gpu, grid: GridUniform, mode: AbufferMode) {
        for (axis, (buffer, _)) in self.grids.iter().enumerate() {
            let g = GridUniform {
                axis: axis as u32,
                all_axes: (mode == AbufferMode::AllAxes) as u32,
                ..grid
            };
            gpu.queue.write_buffer(buffer, 0, bytemuck::bytes_of(&g));
        }
    }

    /// Empties the lists and rasterizes the scene down each axis (after the voxels are built).
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, scene: &SceneGpu) {
        self.pool.record_clear(encoder);
        for (_, grid_group) in &self.grids {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("abuffer"),
                color_attachments: &[Some(self.target.attachment())],
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &scene.scene_group, &[]);
            pass.set_bind_group(1, self.pool.group(), &[]);
            pass.set_bind_group(3, grid_group, &[]);
            pass.set_vertex_buffer(0, scene.vertices.slice(..));
            for draw in &scene.draws {
                pass.set_bind_group(2, &scene.material_groups[draw.material], &[]);
                pass.draw(draw.vertices.clone(), 0..1);
            }
        }
    }
}
