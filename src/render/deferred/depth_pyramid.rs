//! The depth pyramid (`depth_pyramid.wgsl`): over the G-buffer's depth buffer (its level 0, with
//! the nearer neighbours' edges), level by level up to 1×1 the nearest and farthest depth of
//! each 2×2, built every frame after the G-buffer for the trace's screen-space stage
//! (`trace/screen_space.wgsl`), which skips a coarse cell only where the ray passes in front of
//! every depth under it.

use crate::gpu::{Gpu, layout};
use crate::render::deferred::gbuffer::GBuffer;

/// Nearest and farthest depth per texel.
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;

pub struct DepthPyramid {
    from_depth: wgpu::ComputePipeline,
    from_below: wgpu::ComputePipeline,
    /// Per level: its group (the depth buffer, or the level below, and this level) and its
    /// size.
    levels: Vec<(wgpu::BindGroup, (u32, u32))>,
    /// Mip `k` is level `k`.
    pub texture: wgpu::Texture,
    /// Every level, for the trace's `textureLoad`s.
    pub view: wgpu::TextureView,
}

/// One level of the pyramid as read back.
pub struct PyramidLevel {
    pub size: (u32, u32),
    /// Nearest (greatest: reversed depth) and farthest depth per texel, row-major (level 0:
    /// the nearer edge's depth or the pixel's, and the pixel's).
    pub depths: Vec<[f32; 2]>,
}

/// Levels of a pyramid over `width`×`height`, level 0 included (WebGPU's full mip chain: each
/// level half the one below, rounded down, down to 1×1).
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// The size of level `k` over `width`×`height`.
pub fn level_size((width, height): (u32, u32), k: u32) -> (u32, u32) {
    ((width >> k).max(1), (height >> k).max(1))
}

/// What the trace binds in the pyramid's place while the screen-space stage is off (it reads
/// nothing there): one texel, so that the pyramid's 22 MB at 1080p are taken only once the stage
/// first runs.
pub fn stand_in(gpu: &Gpu) -> wgpu::TextureView {
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("depth pyramid's stand-in"),
        size: wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    texture.create_view(&Default::default())
}

impl DepthPyramid {
    pub fn new(gpu: &Gpu, gbuffer: &GBuffer) -> DepthPyramid {
        let device = &gpu.device;
        let screen = (gbuffer.width, gbuffer.height);
        let levels = level_count(screen.0, screen.1);
        let (width, height) = screen;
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
        let level_entry = wgpu::BindGroupLayoutEntry {
            binding: 2,
            visibility: c,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format: FORMAT,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        };
        let first_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depth pyramid from depth"),
            entries: &[layout::depth_texture(0, c), level_entry],
        });
        let next_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depth pyramid from below"),
            entries: &[layout::texture(1, c, false), level_entry],
        });
        let pipeline_layout = |group: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("depth pyramid"),
                bind_group_layouts: &[Some(group)],
                immediate_size: 0,
            })
        };
        let module = gpu.shader("depth_pyramid.wgsl", &[include_str!("depth_pyramid.wgsl")]);
        let views: Vec<wgpu::TextureView> = (0..levels)
            .map(|mip| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    base_mip_level: mip,
                    mip_level_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let levels = (0..levels as usize)
            .map(|mip| {
                let (group_layout, source) = if mip == 0 {
                    (&first_layout, (0, &gbuffer.depth))
                } else {
                    (&next_layout, (1, &views[mip - 1]))
                };
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("depth pyramid level"),
                    layout: group_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: source.0,
                            resource: wgpu::BindingResource::TextureView(source.1),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::TextureView(&views[mip]),
                        },
                    ],
                });
                (group, level_size(screen, mip as u32))
            })
            .collect();
        DepthPyramid {
            from_depth: gpu.compute_pipeline(&pipeline_layout(&first_layout), &module, "from_depth"),
            from_below: gpu.compute_pipeline(&pipeline_layout(&next_layout), &module, "from_below"),
            levels,
            view: texture.create_view(&Default::default()),
            texture,
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// Every level, bottom first: its size and (nearest, farthest) per texel.
    pub fn read(&self, gpu: &Gpu) -> anyhow::Result<Vec<PyramidLevel>> {
        (0..self.levels.len() as u32)
            .map(|mip| {
                let bytes = gpu.read_texture_level(&self.texture, mip)?;
                Ok(PyramidLevel {
                    size: self.levels[mip as usize].1,
                    depths: bytemuck::pod_collect_to_vec(&bytes),
                })
            })
            .collect()
    }

    /// Bytes of every level.
    pub fn bytes(&self) -> u64 {
        let texel = FORMAT.block_copy_size(None).unwrap_or(8) as u64;
        self.levels
            .iter()
            .map(|(_, (w, h))| *w as u64 * *h as u64 * texel)
            .sum()
    }

    /// Level 0 from the depth buffer, then each level from the one below.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("depth pyramid"),
            timestamp_writes: None,
        });
        for (mip, (group, (w, h))) in self.levels.iter().enumerate() {
            pass.set_pipeline(if mip == 0 { &self.from_depth } else { &self.from_below });
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(w.div_ceil(8), h.div_ceil(8), 1);
        }
    }
}
