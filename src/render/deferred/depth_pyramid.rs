//! The depth pyramid (`depth_pyramid.wgsl`): the G-buffer's camera depths and, level by level
//! up to 1×1, the nearest and farthest of each 2×2, built every frame after the G-buffer for
//! the trace's screen-space stage (`trace/screen_space.wgsl`), which skips at a coarse level
//! only where the whole footprint lies behind the ray.

use crate::gpu::{Gpu, layout};
use crate::render::deferred::gbuffer::{GBuffer, Target};
use crate::render::representation::entries;
use crate::scene::Camera;
use bytemuck::{Pod, Zeroable};

/// Nearest and farthest camera depth per texel.
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct PyramidParams {
    view_proj: [[f32; 4]; 4],
}

pub struct DepthPyramid {
    first_level: wgpu::ComputePipeline,
    next_level: wgpu::ComputePipeline,
    params: wgpu::Buffer,
    /// Per level: its group (the level below, or the G-buffer's positions, and this level) and
    /// its size.
    levels: Vec<(wgpu::BindGroup, (u32, u32))>,
    pub texture: wgpu::Texture,
    /// Every level, for the trace's `textureLoad`s.
    pub view: wgpu::TextureView,
}

/// One level of the pyramid as read back.
pub struct PyramidLevel {
    pub size: (u32, u32),
    /// Nearest and farthest camera depth per texel (`f32::MAX`-like 3e38 where no surface).
    pub depths: Vec<[f32; 2]>,
}

/// Levels of a pyramid over `width`×`height` (WebGPU's full mip chain: each level half the one
/// below, rounded down, down to 1×1).
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

impl DepthPyramid {
    pub fn new(gpu: &Gpu, gbuffer: &GBuffer) -> DepthPyramid {
        let device = &gpu.device;
        let (width, height) = (gbuffer.width, gbuffer.height);
        let levels = level_count(width, height);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("depth pyramid"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let c = wgpu::ShaderStages::COMPUTE;
        let group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depth pyramid"),
            entries: &[
                layout::sized::<PyramidParams>(layout::storage(0, c, true)),
                layout::texture(1, c, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: c,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: FORMAT,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("depth pyramid"),
            bind_group_layouts: &[Some(&group_layout)],
            immediate_size: 0,
        });
        let module = gpu.shader("depth_pyramid.wgsl", &[include_str!("depth_pyramid.wgsl")]);
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("depth pyramid params"),
            size: std::mem::size_of::<PyramidParams>() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let level_view = |level: u32| {
            texture.create_view(&wgpu::TextureViewDescriptor {
                base_mip_level: level,
                mip_level_count: Some(1),
                ..Default::default()
            })
        };
        let views: Vec<wgpu::TextureView> = (0..levels).map(level_view).collect();
        let levels = (0..levels as usize)
            .map(|k| {
                let below = if k == 0 {
                    gbuffer.view(Target::PositionId)
                } else {
                    &views[k - 1]
                };
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("depth pyramid level"),
                    layout: &group_layout,
                    entries: &[
                        entries::bind(0, &params),
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(below),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::TextureView(&views[k]),
                        },
                    ],
                });
                let size = ((width >> k).max(1), (height >> k).max(1));
                (group, size)
            })
            .collect();
        DepthPyramid {
            first_level: gpu.compute_pipeline(&pipeline_layout, &module, "first_level"),
            next_level: gpu.compute_pipeline(&pipeline_layout, &module, "next_level"),
            params,
            levels,
            view: texture.create_view(&Default::default()),
            texture,
        }
    }

    /// Every level, bottom first: its size and (nearest, farthest) per texel, row-major.
    pub fn read(&self, gpu: &Gpu) -> anyhow::Result<Vec<PyramidLevel>> {
        (0..self.levels.len() as u32)
            .map(|k| {
                let bytes = gpu.read_texture_level(&self.texture, k)?;
                Ok(PyramidLevel {
                    size: self.levels[k as usize].1,
                    depths: bytemuck::pod_collect_to_vec(&bytes),
                })
            })
            .collect()
    }

    /// The camera whose depths the next `record` takes.
    pub fn prepare(&self, gpu: &Gpu, camera: &Camera) {
        let p = PyramidParams {
            view_proj: camera.view_proj().to_cols_array_2d(),
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
    }

    /// Level 0 from the G-buffer, then each level from the one below.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        for (k, (group, (w, h))) in self.levels.iter().enumerate() {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("depth pyramid"),
                timestamp_writes: None,
            });
            pass.set_pipeline(if k == 0 { &self.first_level } else { &self.next_level });
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(w.div_ceil(8), h.div_ceil(8), 1);
        }
    }
}
