//! The glossy reflections' denoiser (`denoise.wgsl`): a temporal pass (the previous frame's
//! accumulation, reprojected with its camera and clamped where the camera moved) and three
//! edge-aware à-trous passes over the screen, on the glossy pixels' reflections divided by
//! their lobe's albedo. The shade pass reads its output at glossy pixels and multiplies the
//! albedo back (`--denoise on`, the default).

use crate::gpu::{Gpu, layout};
use crate::render::deferred::gbuffer::{GBuffer, Target};
use crate::render::scene_gpu::SceneGpu;
use crate::scene::Camera;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use std::cell::RefCell;

/// The accumulation and the filtered reflections (demodulated radiance; frames).
const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Each pixel's guide (normal, distance, footprint, roughness; `denoise.wgsl`).
const GUIDE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
/// The spatial passes' tap spacings (pixels).
const STEPS: [i32; 3] = [1, 2, 4];

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct DenoiseParams {
    previous_view_proj: [[f32; 4]; 4],
    eye: [f32; 3],
    pixel_angle: f32,
    previous_eye: [f32; 3],
    history_valid: u32,
    size: [u32; 2],
    camera_still: u32,
    rays: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct Iteration {
    step: i32,
    _pad: [u32; 3],
}

pub struct DenoisePass {
    temporal: wgpu::ComputePipeline,
    spatial: wgpu::ComputePipeline,
    temporal_layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    accumulated: Frame,
    history: Frame,
    /// The spatial passes: each reads the one before (the first the accumulation) and writes
    /// the next texture, the last [`DenoisePass::denoised`].
    spatial_groups: Vec<wgpu::BindGroup>,
    /// The glossy pixels' reflections, filtered and demodulated; read by the shade pass.
    pub denoised: wgpu::TextureView,
    /// The temporal pass's group and the reflections it reads (the trace's, by scenario).
    temporal_group: RefCell<Option<(wgpu::TextureView, wgpu::BindGroup)>>,
    /// The camera of the frame the history holds (`None`: no history).
    previous: Option<(Mat4, Vec3)>,
    width: u32,
    height: u32,
}

/// A frame's accumulation and guides.
struct Frame {
    colour: wgpu::Texture,
    colour_view: wgpu::TextureView,
    guide: wgpu::Texture,
    guide_view: wgpu::TextureView,
}

impl Frame {
    fn new(gpu: &Gpu, size: (u32, u32), usage: wgpu::TextureUsages) -> Frame {
        let usage = usage | wgpu::TextureUsages::TEXTURE_BINDING;
        let colour = gpu.texture_2d("denoise accumulation", size, COLOUR_FORMAT, usage, &[]);
        let guide = gpu.texture_2d("denoise guides", size, GUIDE_FORMAT, usage, &[]);
        Frame {
            colour_view: colour.create_view(&Default::default()),
            guide_view: guide.create_view(&Default::default()),
            colour,
            guide,
        }
    }
}

fn view(binding: u32, view: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(view),
    }
}

impl DenoisePass {
    pub fn new(gpu: &Gpu, scene: &SceneGpu, gbuffer: &GBuffer) -> DenoisePass {
        let device = &gpu.device;
        let size = (gbuffer.width, gbuffer.height);
        let module = gpu.shader("denoise.wgsl", &[&scene.shading_wgsl, include_str!("denoise.wgsl")]);
        let c = wgpu::ShaderStages::COMPUTE;
        let texture = |binding| layout::texture(binding, c, false);
        let uint_texture = |binding| wgpu::BindGroupLayoutEntry {
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Uint,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            ..texture(binding)
        };
        let params_entry = layout::sized::<DenoiseParams>(layout::uniform(0, c));
        let group_layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        // Apart: the accumulation is the temporal pass's storage and the spatial passes' input.
        let temporal_layout = group_layout(
            "denoise temporal",
            &[
                params_entry,
                texture(1),
                texture(2),
                texture(3),
                texture(4),
                texture(5),
                uint_texture(6),
                layout::storage_texture(7, c, COLOUR_FORMAT),
                layout::storage_texture(8, c, GUIDE_FORMAT),
            ],
        );
        let spatial_layout = group_layout(
            "denoise spatial",
            &[
                params_entry,
                uint_texture(9),
                texture(10),
                layout::storage_texture(11, c, COLOUR_FORMAT),
                layout::sized::<Iteration>(layout::uniform(12, c)),
            ],
        );
        let pipeline = |entry, group: &wgpu::BindGroupLayout| {
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &[Some(&scene.scene_layout), Some(group)],
                immediate_size: 0,
            });
            gpu.compute_pipeline(&pipeline_layout, &module, entry)
        };
        let uniform = |label, bytes: &[u8]| {
            use wgpu::util::DeviceExt;
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
        };
        let params = uniform("denoise params", bytemuck::bytes_of(&DenoiseParams::zeroed()));
        let accumulated = Frame::new(
            gpu,
            size,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let history = Frame::new(gpu, size, wgpu::TextureUsages::COPY_DST);
        let target = |label| {
            let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
            gpu.texture_2d(label, size, COLOUR_FORMAT, usage, &[])
                .create_view(&Default::default())
        };
        // accumulation → denoised → between → denoised.
        let (denoised, between) = (target("denoised reflections"), target("denoise between passes"));
        let passes = [
            (&accumulated.colour_view, &denoised),
            (&denoised, &between),
            (&between, &denoised),
        ];
        let spatial_groups = passes
            .iter()
            .zip(STEPS)
            .map(|(&(from, to), step)| {
                let iteration = uniform("denoise pass", bytemuck::bytes_of(&Iteration { step, _pad: [0; 3] }));
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("denoise spatial"),
                    layout: &spatial_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: params.as_entire_binding(),
                        },
                        view(9, &accumulated.guide_view),
                        view(10, from),
                        view(11, to),
                        wgpu::BindGroupEntry {
                            binding: 12,
                            resource: iteration.as_entire_binding(),
                        },
                    ],
                })
            })
            .collect();
        DenoisePass {
            temporal: pipeline("temporal", &temporal_layout),
            spatial: pipeline("spatial", &spatial_layout),
            temporal_layout,
            params,
            accumulated,
            history,
            spatial_groups,
            denoised,
            temporal_group: RefCell::new(None),
            previous: None,
            width: size.0,
            height: size.1,
        }
    }

    /// This frame's parameters: its camera, and the previous frame's (whose history it reads);
    /// `rays` per glossy pixel.
    pub fn prepare(&mut self, gpu: &Gpu, camera: &Camera, rays: u32) {
        let (view_proj, eye) = (camera.view_proj(), camera.eye);
        let (previous_view_proj, previous_eye) = self.previous.unwrap_or((view_proj, eye));
        let p = DenoiseParams {
            previous_view_proj: previous_view_proj.to_cols_array_2d(),
            eye: eye.into(),
            pixel_angle: camera.pixel_angle(),
            previous_eye: previous_eye.into(),
            history_valid: self.previous.is_some() as u32,
            size: [self.width, self.height],
            camera_still: (previous_view_proj == view_proj && previous_eye == eye) as u32,
            rays,
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
        self.previous = Some((view_proj, eye));
    }

    /// Filters `reflections` (the trace's) into [`DenoisePass::denoised`], and keeps this
    /// frame's accumulation and guides as the next frame's history.
    pub fn record(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        scene: &SceneGpu,
        gbuffer: &GBuffer,
        reflections: &wgpu::TextureView,
    ) {
        let mut cached = self.temporal_group.borrow_mut();
        if cached.as_ref().is_none_or(|(key, _)| key != reflections) {
            let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("denoise temporal"),
                layout: &self.temporal_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: self.params.as_entire_binding(),
                    },
                    view(1, gbuffer.view(Target::PositionId)),
                    view(2, gbuffer.view(Target::NormalMaterial)),
                    view(3, gbuffer.view(Target::Reflectance)),
                    view(4, reflections),
                    view(5, &self.history.colour_view),
                    view(6, &self.history.guide_view),
                    view(7, &self.accumulated.colour_view),
                    view(8, &self.accumulated.guide_view),
                ],
            });
            *cached = Some((reflections.clone(), group));
        }
        let temporal = &cached.as_ref().expect("just built").1;
        let groups = (self.width.div_ceil(8), self.height.div_ceil(8));
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("denoise"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &scene.scene_group, &[]);
            pass.set_pipeline(&self.temporal);
            pass.set_bind_group(1, temporal, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
            pass.set_pipeline(&self.spatial);
            for group in &self.spatial_groups {
                pass.set_bind_group(1, group, &[]);
                pass.dispatch_workgroups(groups.0, groups.1, 1);
            }
        }
        let size = wgpu::Extent3d {
            width: self.width,
            height: self.height,
            depth_or_array_layers: 1,
        };
        for (from, to) in [
            (&self.accumulated.colour, &self.history.colour),
            (&self.accumulated.guide, &self.history.guide),
        ] {
            encoder.copy_texture_to_texture(from.as_image_copy(), to.as_image_copy(), size);
        }
    }
}
