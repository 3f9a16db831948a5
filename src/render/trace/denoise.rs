//! The glossy reflections' denoiser (`denoise.wgsl`): a temporal pass (the previous frame's
//! accumulation, reprojected with its camera and clamped where the camera moved) and three
//! edge-aware à-trous passes (3×3 taps), on the glossy pixels' reflections divided by
//! their lobe's albedo. The shade pass reads its output at glossy pixels and multiplies the
//! albedo back (`--denoise on`, the default). Every pass runs over the glossy pixels the
//! trace's compaction listed (an indirect dispatch), not over the screen; two frames'
//! accumulations take turns as this frame's and the history, and each guide carries the frame
//! that wrote it, so that what a pixel held before it was glossy is never read.

use crate::gpu::{Gpu, layout};
use crate::render::deferred::gbuffer::{GBuffer, Target};
use crate::render::deferred::shade::UNTRACED_WGSL;
use crate::render::scene_gpu::SceneGpu;
use crate::render::trace::GlossyPixels;
use crate::scene::Camera;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use std::cell::RefCell;

/// The filtered reflections (demodulated radiance; frames).
const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The accumulation (demodulated radiance; frames): in 32 bits, where a frame's share (1/32)
/// of a difference is not lost to rounding (in half floats it is, and a static camera's
/// frames converge to a biased image).
const ACCUMULATION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// Each pixel's guide (normal, distance, footprint, roughness, noise and the frame's stamp;
/// `denoise.wgsl`).
const GUIDE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
/// The spatial passes' tap spacings (pixels).
const STEPS: [i32; 3] = [1, 3, 9];
/// Frames are stamped 1‥=MAX_STAMP (16 bits of a guide; 0 is a texture never written).
const MAX_STAMP: u32 = 0xffff;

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
    stamp: u32,
    previous_stamp: u32,
    _pad: [u32; 2],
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
    spatial_layout: wgpu::BindGroupLayout,
    list_layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    /// The spatial passes' spacings ([`STEPS`]), one uniform each.
    iterations: [wgpu::Buffer; 3],
    /// Two frames' accumulations and guides: `frames[current]` this frame's, the other the
    /// history.
    frames: [Frame; 2],
    current: usize,
    /// This frame's stamp (1‥=[`MAX_STAMP`]), which its guides carry.
    stamp: u32,
    /// Per frame of `frames` (this frame's): the spatial passes.
    spatial_groups: [Vec<wgpu::BindGroup>; 2],
    /// The glossy pixels' reflections, filtered and demodulated; read by the shade pass.
    pub denoised: wgpu::TextureView,
    /// Between the spatial passes.
    between: wgpu::TextureView,
    /// The temporal pass's groups (per frame of `frames`) and the reflections they read (the
    /// trace's, by scenario).
    temporal_groups: RefCell<Option<(wgpu::TextureView, [wgpu::BindGroup; 2])>>,
    /// The glossy pixels' list (by scenario's trace) and its group.
    list_group: RefCell<Option<(wgpu::Buffer, wgpu::BindGroup)>>,
    /// The camera of the frame the history holds (`None`: no history).
    previous: Option<(Mat4, Vec3)>,
    width: u32,
    height: u32,
}

/// A frame's accumulation and guides.
struct Frame {
    colour_view: wgpu::TextureView,
    guide_view: wgpu::TextureView,
}

impl Frame {
    fn new(gpu: &Gpu, size: (u32, u32)) -> Frame {
        let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
        let colour = gpu.texture_2d("denoise accumulation", size, ACCUMULATION_FORMAT, usage, &[]);
        let guide = gpu.texture_2d("denoise guides", size, GUIDE_FORMAT, usage, &[]);
        Frame {
            colour_view: colour.create_view(&Default::default()),
            guide_view: guide.create_view(&Default::default()),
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
        let module = gpu.shader(
            "denoise.wgsl",
            &[&scene.shading_wgsl, UNTRACED_WGSL, include_str!("denoise.wgsl")],
        );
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
                layout::storage_texture(7, c, ACCUMULATION_FORMAT),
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
        let list_layout = group_layout(
            "denoise pixels",
            &[layout::buffer(
                0,
                c,
                wgpu::BufferBindingType::Storage { read_only: true },
            )],
        );
        let pipeline = |entry, group: &wgpu::BindGroupLayout| {
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &[Some(&scene.scene_layout), Some(group), Some(&list_layout)],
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
        let target = |label| {
            let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
            gpu.texture_2d(label, size, COLOUR_FORMAT, usage, &[])
                .create_view(&Default::default())
        };
        // accumulation → denoised → between → denoised.
        let (denoised, between) = (target("denoised reflections"), target("denoise between passes"));
        let iterations =
            STEPS.map(|step| uniform("denoise pass", bytemuck::bytes_of(&Iteration { step, _pad: [0; 3] })));
        let mut pass = DenoisePass {
            temporal: pipeline("temporal", &temporal_layout),
            spatial: pipeline("spatial", &spatial_layout),
            temporal_layout,
            spatial_layout,
            list_layout,
            params,
            iterations,
            frames: [Frame::new(gpu, size), Frame::new(gpu, size)],
            current: 0,
            stamp: 0,
            spatial_groups: [Vec::new(), Vec::new()],
            denoised,
            between,
            temporal_groups: RefCell::new(None),
            list_group: RefCell::new(None),
            previous: None,
            width: size.0,
            height: size.1,
        };
        pass.spatial_groups = [pass.spatial_groups(gpu, 0), pass.spatial_groups(gpu, 1)];
        pass
    }

    /// The spatial passes of `frames[frame]`: each reads the one before (the first the
    /// accumulation) and writes the next texture, the last [`DenoisePass::denoised`].
    fn spatial_groups(&self, gpu: &Gpu, frame: usize) -> Vec<wgpu::BindGroup> {
        let frame = &self.frames[frame];
        let passes = [
            (&frame.colour_view, &self.denoised),
            (&self.denoised, &self.between),
            (&self.between, &self.denoised),
        ];
        passes
            .iter()
            .zip(&self.iterations)
            .map(|(&(from, to), iteration)| {
                gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("denoise spatial"),
                    layout: &self.spatial_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: self.params.as_entire_binding(),
                        },
                        view(9, &frame.guide_view),
                        view(10, from),
                        view(11, to),
                        wgpu::BindGroupEntry {
                            binding: 12,
                            resource: iteration.as_entire_binding(),
                        },
                    ],
                })
            })
            .collect()
    }

    /// Tests: the next frame takes the last stamp before they come round again.
    pub fn skip_to_last_stamp(&mut self) {
        self.stamp = MAX_STAMP - 1;
    }

    /// Fresh accumulations and guides (zero: no stamp) in place of the old, whose stamps the
    /// next frames would repeat; the history starts over.
    fn renew_frames(&mut self, gpu: &Gpu) {
        let size = (self.width, self.height);
        self.frames = [Frame::new(gpu, size), Frame::new(gpu, size)];
        self.spatial_groups = [self.spatial_groups(gpu, 0), self.spatial_groups(gpu, 1)];
        *self.temporal_groups.get_mut() = None;
        self.previous = None;
    }

    /// This frame's parameters: its camera, and the previous frame's (whose history it reads);
    /// `rays` per glossy pixel.
    pub fn prepare(&mut self, gpu: &Gpu, camera: &Camera, rays: u32) {
        let (view_proj, eye) = (camera.view_proj(), camera.eye);
        let (previous_view_proj, previous_eye) = self.previous.unwrap_or((view_proj, eye));
        if self.stamp == MAX_STAMP {
            // Once in 65535 frames (18 minutes at 60 Hz): no guide may carry a stamp that
            // comes round again.
            self.renew_frames(gpu);
        }
        let previous_stamp = self.stamp;
        self.stamp = self.stamp % MAX_STAMP + 1;
        self.current = 1 - self.current;
        let p = DenoiseParams {
            previous_view_proj: previous_view_proj.to_cols_array_2d(),
            eye: eye.into(),
            pixel_angle: camera.pixel_angle(),
            previous_eye: previous_eye.into(),
            history_valid: self.previous.is_some() as u32,
            size: [self.width, self.height],
            camera_still: (previous_view_proj == view_proj && previous_eye == eye) as u32,
            rays,
            stamp: self.stamp,
            previous_stamp,
            _pad: [0; 2],
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
        self.previous = Some((view_proj, eye));
    }

    /// Filters `screen`'s reflections (the trace's, over its G-buffer) at the `glossy` pixels
    /// into [`DenoisePass::denoised`]; this frame's accumulation and guides are the next
    /// frame's history.
    pub fn record(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        scene: &SceneGpu,
        screen: (&GBuffer, &wgpu::TextureView),
        glossy: GlossyPixels,
    ) {
        let (gbuffer, reflections) = screen;
        let mut temporal_groups = self.temporal_groups.borrow_mut();
        if temporal_groups.as_ref().is_none_or(|(key, _)| key != reflections) {
            let group = |this: &Frame, history: &Frame| {
                gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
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
                        view(5, &history.colour_view),
                        view(6, &history.guide_view),
                        view(7, &this.colour_view),
                        view(8, &this.guide_view),
                    ],
                })
            };
            let [a, b] = &self.frames;
            *temporal_groups = Some((reflections.clone(), [group(a, b), group(b, a)]));
        }
        let mut list_group = self.list_group.borrow_mut();
        if list_group.as_ref().is_none_or(|(key, _)| key != glossy.list.buffer) {
            let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("denoise pixels"),
                layout: &self.list_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(glossy.list.clone()),
                }],
            });
            *list_group = Some((glossy.list.buffer.clone(), group));
        }
        let temporal = &temporal_groups.as_ref().expect("just built").1[self.current];
        let (args, offset) = glossy.dispatch;
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("denoise"),
            timestamp_writes: None,
        });
        pass.set_bind_group(0, &scene.scene_group, &[]);
        pass.set_bind_group(2, &list_group.as_ref().expect("just built").1, &[]);
        pass.set_pipeline(&self.temporal);
        pass.set_bind_group(1, temporal, &[]);
        pass.dispatch_workgroups_indirect(args, offset);
        pass.set_pipeline(&self.spatial);
        for group in &self.spatial_groups[self.current] {
            pass.set_bind_group(1, group, &[]);
            pass.dispatch_workgroups_indirect(args, offset);
        }
    }
}
