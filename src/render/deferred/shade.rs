//! Deferred shading of every pixel from the G-buffer into the sRGB output image (paper §3.2.3),
//! and the same colours linear, in half floats, for OpenEXR (`--out FILE.exr`).

use super::gbuffer::{GBuffer, Target};
use crate::gpu::{Gpu, layout};
use crate::render::scene_gpu::SceneGpu;
use crate::scene::Camera;
use bytemuck::{Pod, Zeroable};
use std::cell::RefCell;

pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// The linear frame, before sRGB encoding.
pub const LINEAR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct ShadeParams {
    eye: [f32; 3],
    traced: u32,
    size: [u32; 2],
    denoised: u32,
    _pad2: u32,
}

pub struct ShadePass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    /// `[reflective pixels, glossy pixels]`, cleared each frame.
    counters: wgpu::Buffer,
    /// Bound in frames that trace nothing (1×1), or denoise nothing.
    no_reflections: wgpu::TextureView,
    /// Group 1 and the reflections it binds, traced and denoised (`None`: `no_reflections`).
    group: RefCell<Option<(Reflections, wgpu::BindGroup)>>,
}

/// The reflections a frame's shade pass blends in: the trace's, and the denoiser's for the
/// glossy pixels (`None`: not traced, not denoised). The trace's alpha is UNTRACED
/// ([`UNTRACED_WGSL`]) where it traced nothing this frame.
#[derive(Clone, Default, PartialEq)]
pub struct Reflections {
    pub traced: Option<wgpu::TextureView>,
    pub denoised: Option<wgpu::TextureView>,
}

/// The trace's reflections' alpha (the first hit's distance) at a pixel that this frame did not
/// trace (the compaction writes it): what the texture held there is an earlier frame's, which
/// neither this pass nor the denoiser's neighbourhoods read.
pub const UNTRACED_WGSL: &str = "const UNTRACED: f32 = 3.0e38;\n";

/// The output images, written by the shade pass: sRGB-encoded 8-bit, and linear.
pub struct Output {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub linear: wgpu::Texture,
    pub linear_view: wgpu::TextureView,
}

impl Output {
    pub fn new(gpu: &Gpu, width: u32, height: u32) -> Output {
        let target = |label, format, usage, view_formats| {
            let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC | usage;
            gpu.texture_2d(label, (width, height), format, usage, view_formats)
        };
        let linear = target("linear output", LINEAR_FORMAT, wgpu::TextureUsages::empty(), &[]);
        let linear_view = linear.create_view(&Default::default());
        // The viewer samples it as sRGB (it holds sRGB-encoded values).
        let texture = target(
            "output",
            OUTPUT_FORMAT,
            wgpu::TextureUsages::TEXTURE_BINDING,
            &[wgpu::TextureFormat::Rgba8UnormSrgb],
        );
        let view = texture.create_view(&Default::default());
        Output {
            texture,
            view,
            linear,
            linear_view,
        }
    }
}

impl ShadePass {
    pub fn new(gpu: &Gpu, scene: &SceneGpu) -> ShadePass {
        let device = &gpu.device;
        let module = gpu.shader(
            "shade.wgsl",
            &[&scene.shading_wgsl, UNTRACED_WGSL, include_str!("shade.wgsl")],
        );
        let c = wgpu::ShaderStages::COMPUTE;
        let texture = |binding| layout::texture(binding, c, false);
        let buffer = |binding, ty| layout::buffer(binding, c, ty);
        let storage_texture = |binding, format| layout::storage_texture(binding, c, format);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shade"),
            entries: &[
                texture(0),
                texture(1),
                texture(2),
                storage_texture(3, OUTPUT_FORMAT),
                layout::sized::<ShadeParams>(buffer(4, wgpu::BufferBindingType::Uniform)),
                buffer(5, wgpu::BufferBindingType::Storage { read_only: false }),
                texture(6),
                storage_texture(7, LINEAR_FORMAT),
                texture(8),
                texture(9),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shade"),
            bind_group_layouts: &[Some(&scene.scene_layout), Some(&layout)],
            immediate_size: 0,
        });
        let reflectance = !scene.plain_blend as u8 as f64;
        let pipeline = gpu.compute_pipeline_with(&pipeline_layout, &module, "main", &[("REFLECTANCE", reflectance)]);
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shade params"),
            size: std::mem::size_of::<ShadeParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let counters = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shade counters"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let no_reflections = gpu
            .texture_2d(
                "no reflections",
                (1, 1),
                wgpu::TextureFormat::Rgba32Float,
                wgpu::TextureUsages::TEXTURE_BINDING,
                &[],
            )
            .create_view(&Default::default());
        ShadePass {
            pipeline,
            layout,
            group: RefCell::new(None),
            params,
            counters,
            no_reflections,
        }
    }

    /// `traced`: whether the frame's reflections were traced (and are blended in); `denoised`:
    /// whether the glossy pixels' are the denoiser's.
    pub fn prepare(&self, gpu: &Gpu, camera: &Camera, traced: bool, denoised: bool) {
        let p = ShadeParams {
            eye: camera.eye.into(),
            traced: traced as u32,
            size: [camera.width, camera.height],
            denoised: denoised as u32,
            _pad2: 0,
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
    }

    pub fn record(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        scene: &SceneGpu,
        gbuffer: &GBuffer,
        output: &Output,
        reflections: Reflections,
    ) {
        // Built when the reflections change (its other inputs are fixed), not per frame.
        let mut cached = self.group.borrow_mut();
        if cached.as_ref().is_none_or(|(key, _)| *key != reflections) {
            let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shade"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(gbuffer.view(Target::PositionId)),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(gbuffer.view(Target::NormalMaterial)),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(gbuffer.view(Target::DiffuseReflectivity)),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(&output.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: self.params.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: self.counters.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 6,
                        resource: wgpu::BindingResource::TextureView(
                            reflections.traced.as_ref().unwrap_or(&self.no_reflections),
                        ),
                    },
                    wgpu::BindGroupEntry {
                        binding: 7,
                        resource: wgpu::BindingResource::TextureView(&output.linear_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 8,
                        resource: wgpu::BindingResource::TextureView(gbuffer.view(Target::Reflectance)),
                    },
                    wgpu::BindGroupEntry {
                        binding: 9,
                        resource: wgpu::BindingResource::TextureView(
                            reflections.denoised.as_ref().unwrap_or(&self.no_reflections),
                        ),
                    },
                ],
            });
            *cached = Some((reflections, group));
        }
        let group = &cached.as_ref().expect("just built").1;
        encoder.clear_buffer(&self.counters, 0, None);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("shade"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &scene.scene_group, &[]);
        pass.set_bind_group(1, group, &[]);
        pass.dispatch_workgroups(gbuffer.width.div_ceil(8), gbuffer.height.div_ceil(8), 1);
    }

    /// The reflective pixels the last frame shaded (covered, reflectivity > 0), and of them the
    /// glossy ones.
    pub async fn read_pixel_counts(&self, gpu: &Gpu) -> anyhow::Result<(u64, u64)> {
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&gpu.read_buffer_async(&self.counters, 0, 8).await?);
        Ok((words[0] as u64, words[1] as u64))
    }
}
