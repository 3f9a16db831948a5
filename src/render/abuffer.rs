//! The fine layer: three per-axis paged linked-list A-buffers (the paper's §3.1.1, §3.2.1;
//! `abuffer.wgsl`), in dominant-axis or all-axes mode, rebuilt every frame into the [`Pool`].
//! One draw: each triangle rasterized once, conservatively, along its own dominant axis (the
//! edge shifting of the voxel pass, at M²), each fragment stored in one projection (dominant)
//! or in all three (all-axes).

use super::grid::{self, GridUniform};
use super::pool::{self, Pool};
use super::scene_gpu::{MATERIAL_WGSL, SceneGpu, VERTEX_WGSL};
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
    /// Hu et al. 2014: all three (three entries per fragment).
    AllAxes,
}

pub struct Abuffers {
    pub resolution: u32,
    pub pool: Pool,
    pipeline: wgpu::RenderPipeline,
    /// The grid uniform (with the mode), the voxel states and the vertices (group 3).
    grid: wgpu::Buffer,
    grid_group: wgpu::BindGroup,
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
                layout::storage(2, wgpu::ShaderStages::VERTEX_FRAGMENT, true),
            ],
        });
        let grid = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("abuffer grid"),
            contents: bytemuck::bytes_of(&<GridUniform as bytemuck::Zeroable>::zeroed()),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let grid_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("abuffer grid"),
            layout: &grid_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: grid.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: voxels.states.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: scene.vertices.as_entire_binding(),
                },
            ],
        });
        let module = gpu.shader(
            "abuffer.wgsl",
            &[
                shading::WGSL,
                MATERIAL_WGSL,
                grid::WGSL,
                VERTEX_WGSL,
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
        let pipeline = StorageOnlyTarget::pipeline(gpu, "abuffer", &layout, &module, &[]);
        Ok(Abuffers {
            resolution,
            pool,
            pipeline,
            grid,
            grid_group,
            target: StorageOnlyTarget::new(gpu, resolution),
        })
    }

    /// `grid` carries the mode (`all_axes`).
    pub fn prepare(&self, gpu: &Gpu, grid: GridUniform) {
        gpu.queue.write_buffer(&self.grid, 0, bytemuck::bytes_of(&grid));
    }

    /// Empties the lists and rasterizes every triangle once, along its dominant axis, storing
    /// each fragment by the mode (after the voxels are built).
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, scene: &SceneGpu) {
        self.pool.record_clear(encoder);
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("abuffer"),
            color_attachments: &[Some(self.target.attachment())],
            ..Default::default()
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &scene.scene_group, &[]);
        pass.set_bind_group(1, self.pool.group(), &[]);
        pass.set_bind_group(3, &self.grid_group, &[]);
        for draw in &scene.draws {
            pass.set_bind_group(2, &scene.material_groups[draw.material], &[]);
            pass.draw(draw.vertices.clone(), 0..1);
        }
    }
}
