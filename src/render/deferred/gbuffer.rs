//! The deferred geometry step (paper §3.2.2, Figure 3): rasterizes the scene from the eye into
//! four render targets, five where a material is not a plain blend. Every pixel with a surface
//! gets its triangle id (≥ 0); pixels without one keep the clear value −1. Once, where the
//! adapter takes all the targets in one pass; where it does not (WebGPU's 32 bytes per sample
//! hold two of the full-float targets), in as many passes as it takes, each drawing the scene
//! again into the next targets at the depth the first pass left.

use crate::gpu::{Gpu, layout};
use crate::render::scene_gpu::MATERIAL_WGSL;
use crate::render::scene_gpu::{GpuVertex, SceneGpu};
use crate::scene::Camera;
use bytemuck::{Pod, Zeroable};

/// The G-buffer's render targets, in the order of `GBufferOut` in `gbuffer.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// .xyz world position, .w triangle id (−1: no surface).
    PositionId,
    /// .xyz shading normal, .w material id.
    NormalMaterial,
    /// .rgb diffuse colour (linear), .a reflectivity: the most the surface mirrors at any angle
    /// (> 0: the pixel is reflective).
    DiffuseReflectivity,
    /// .xyz the eye ray's origin, .w its power.
    RayOriginPower,
    /// .rgb the mirror's share of the pixel at normal incidence, per channel (`shading.rs`).
    Reflectance,
}

impl Target {
    pub const ALL: [Target; 5] = [
        Target::PositionId,
        Target::NormalMaterial,
        Target::DiffuseReflectivity,
        Target::RayOriginPower,
        Target::Reflectance,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Target::PositionId => "position + triangle id",
            Target::NormalMaterial => "normal + material id",
            Target::DiffuseReflectivity => "diffuse + reflectivity",
            Target::RayOriginPower => "ray origin + ray power",
            Target::Reflectance => "reflectance",
        }
    }

    /// Position, normal and ray origin are full floats: the trace starts rays from them, and
    /// 16-bit normals would turn reflected rays by ~10⁻³ rad, about one A-buffer texel across
    /// Sponza. Diffuse colour and reflectances are fine in half floats.
    pub fn format(self) -> wgpu::TextureFormat {
        match self {
            Target::DiffuseReflectivity | Target::Reflectance => wgpu::TextureFormat::Rgba16Float,
            _ => wgpu::TextureFormat::Rgba32Float,
        }
    }
}

/// `--snap-vertices`: the sub-pixel grid (per pixel) the G-buffer's vertices are snapped to,
/// Vulkan's coarsest (`subPixelPrecisionBits` = 4), so that drivers rasterize alike.
pub const SNAP_GRID: f32 = 16.0;

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

pub struct GBuffer {
    pub width: u32,
    pub height: u32,
    /// In the order of [`Target::ALL`]; see [`GBuffer::view`]. Read back natively only.
    #[cfg_attr(target_arch = "wasm32", allow(dead_code))]
    targets: Vec<wgpu::Texture>,
    views: Vec<wgpu::TextureView>,
    pub depth: wgpu::TextureView,
    /// Whether [`Target::Reflectance`] is attached; without it (a scene of plain blends only,
    /// [`SceneGpu::plain_blend`]) it is a 1×1 texture the shade pass binds and ignores.
    reflectance: bool,
}

impl GBuffer {
    /// The targets at `width`×`height`; [`Target::Reflectance`] only with `reflectance`.
    pub fn new(gpu: &Gpu, width: u32, height: u32, reflectance: bool) -> GBuffer {
        let make = |label: &str, format, usage, (width, height)| {
            let size = wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            };
            gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let targets: Vec<wgpu::Texture> = Target::ALL
            .iter()
            .map(|&t| {
                let attached = t != Target::Reflectance || reflectance;
                make(
                    t.label(),
                    t.format(),
                    usage,
                    if attached { (width, height) } else { (1, 1) },
                )
            })
            .collect();
        let views = targets.iter().map(|t| t.create_view(&Default::default())).collect();
        // Also read: the depth pyramid's level 0 is built from it (`depth_pyramid.rs`).
        let depth = make(
            "depth",
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            (width, height),
        )
        .create_view(&Default::default());
        GBuffer {
            width,
            height,
            targets,
            views,
            depth,
            reflectance,
        }
    }

    /// Whether `target` is a colour attachment of the G-buffer pass.
    pub fn attached(&self, target: Target) -> bool {
        target != Target::Reflectance || self.reflectance
    }

    /// Bytes of all targets and the depth buffer.
    pub fn bytes(&self) -> u64 {
        let px = self.width as u64 * self.height as u64;
        let per_px: u64 = Target::ALL
            .iter()
            .filter(|&&t| self.attached(t))
            .map(|t| t.format())
            .chain([DEPTH_FORMAT])
            .map(|f| f.block_copy_size(None).unwrap_or(4) as u64)
            .sum();
        px * per_px
    }

    pub fn view(&self, target: Target) -> &wgpu::TextureView {
        &self.views[target as usize]
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// The targets read back to the CPU.
    pub fn read(&self, gpu: &Gpu) -> anyhow::Result<GBufferReadback> {
        let read = |t: Target| gpu.read_rgba_f32(&self.targets[t as usize]);
        let diffuse_reflectivity = read(Target::DiffuseReflectivity)?;
        let reflectance = if self.reflectance {
            read(Target::Reflectance)?
        } else {
            // A plain blend's F0: its reflectivity in every channel (the clear value where
            // there is no surface: `GBufferPass::record`).
            let f0 = |a: f32| if a < 0.0 { [0.0, 0.0, 0.0, -1.0] } else { [a, a, a, 0.0] };
            diffuse_reflectivity.iter().map(|&[.., a]| f0(a)).collect()
        };
        Ok(GBufferReadback {
            width: self.width,
            height: self.height,
            position_id: read(Target::PositionId)?,
            normal_material: read(Target::NormalMaterial)?,
            diffuse_reflectivity,
            ray_origin_power: read(Target::RayOriginPower)?,
            reflectance,
        })
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct CameraUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    /// The G-buffer's width and height, and the sub-pixel grid of its vertices (0: as given;
    /// `snap_to_subpixels` in `gbuffer.wgsl`).
    viewport: [f32; 4],
}

pub struct GBufferPass {
    /// One per pass, with the targets it writes (the first one also the depth).
    passes: Vec<(wgpu::RenderPipeline, Vec<Target>)>,
    camera: wgpu::Buffer,
    camera_group: wgpu::BindGroup,
}

impl GBufferPass {
    pub fn new(gpu: &Gpu, scene: &SceneGpu) -> GBufferPass {
        let device = &gpu.device;
        let module = gpu.shader(
            "gbuffer.wgsl",
            &[&scene.shading_wgsl, MATERIAL_WGSL, include_str!("gbuffer.wgsl")],
        );
        let camera_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[layout::sized::<CameraUniform>(layout::uniform(
                0,
                wgpu::ShaderStages::VERTEX_FRAGMENT,
            ))],
        });
        let camera = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let camera_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &camera_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: camera.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("gbuffer"),
            bind_group_layouts: &[
                Some(&scene.scene_layout),
                Some(&camera_layout),
                Some(&scene.material_layout),
            ],
            immediate_size: 0,
        });
        // A scene of plain blends writes no reflectance, samples no reflectance texture and reads
        // no more of the material than its reflectivity (on lavapipe the three made Sponza's
        // G-buffer 1.24× slower: BENCHMARKS.md).
        let reflectance = !scene.plain_blend;
        let attached: Vec<Target> = Target::ALL
            .into_iter()
            .filter(|&t| t != Target::Reflectance || reflectance)
            .collect();
        let passes = pass_targets(&attached, gpu.limits.max_color_attachment_bytes_per_sample)
            .into_iter()
            .enumerate()
            .map(|(i, written)| {
                let pipeline = Self::pipeline(device, &layout, &module, reflectance, &written, i == 0);
                (pipeline, written)
            })
            .collect();
        GBufferPass {
            passes,
            camera,
            camera_group,
        }
    }

    /// The pipeline of a pass that writes `written`; the first pass keeps the nearest surface
    /// and writes the depth, the later ones draw where the depth is that surface's (the same
    /// vertex shader gives the same depth: `@invariant`).
    fn pipeline(
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        reflectance: bool,
        written: &[Target],
        first: bool,
    ) -> wgpu::RenderPipeline {
        let targets: Vec<Option<wgpu::ColorTargetState>> = Target::ALL
            .iter()
            .map(|t| {
                written.contains(t).then(|| wgpu::ColorTargetState {
                    format: t.format(),
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })
            })
            .collect();
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("gbuffer"),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(GpuVertex::layout())],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: None, // two-sided surfaces; see fs_main
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(first),
                // Reversed depth (Camera::new).
                depth_compare: Some(if first {
                    wgpu::CompareFunction::Greater
                } else {
                    wgpu::CompareFunction::Equal
                }),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[("REFLECTANCE", reflectance as u8 as f64)],
                    ..Default::default()
                },
                targets: &targets,
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Passes the G-buffer is drawn in (1 where the adapter takes every target at once).
    pub fn passes(&self) -> usize {
        self.passes.len()
    }

    /// Uploads the camera for the next `record` into `gbuffer`; `snap_vertices`: to
    /// [`SNAP_GRID`].
    pub fn prepare(&self, gpu: &Gpu, camera: &Camera, gbuffer: &GBuffer, snap_vertices: bool) {
        let u = CameraUniform {
            view_proj: camera.view_proj().to_cols_array_2d(),
            eye: camera.eye.extend(1.0).into(),
            viewport: [
                gbuffer.width as f32,
                gbuffer.height as f32,
                if snap_vertices { SNAP_GRID } else { 0.0 },
                0.0,
            ],
        };
        gpu.queue.write_buffer(&self.camera, 0, bytemuck::bytes_of(&u));
    }

    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, scene: &SceneGpu, gbuffer: &GBuffer) {
        let clear = |view| wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: 0.0,
                    g: 0.0,
                    b: 0.0,
                    a: -1.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        };
        for (i, (pipeline, written)) in self.passes.iter().enumerate() {
            let attachments: Vec<_> = Target::ALL
                .iter()
                .map(|t| written.contains(t).then(|| clear(gbuffer.view(*t))))
                .collect();
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("gbuffer"),
                color_attachments: &attachments,
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &gbuffer.depth,
                    depth_ops: Some(wgpu::Operations {
                        // The far plane (reversed depth), then what the first pass left.
                        load: if i == 0 {
                            wgpu::LoadOp::Clear(0.0)
                        } else {
                            wgpu::LoadOp::Load
                        },
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &scene.scene_group, &[]);
            pass.set_bind_group(1, &self.camera_group, &[]);
            pass.set_vertex_buffer(0, scene.vertices.slice(..));
            for draw in &scene.draws {
                pass.set_bind_group(2, &scene.material_groups[draw.material], &[]);
                pass.draw(draw.vertices.clone(), 0..1);
            }
        }
    }
}

/// `attached` split, in order, into the targets of successive passes, each within
/// `bytes_per_sample` (WebGPU's rule: each target's byte cost after aligning the sum to its
/// component size).
fn pass_targets(attached: &[Target], bytes_per_sample: u32) -> Vec<Vec<Target>> {
    let mut passes: Vec<Vec<Target>> = Vec::new();
    let mut used = 0u32;
    for &t in attached {
        let format = t.format();
        let cost = format.target_pixel_byte_cost().unwrap_or(16);
        let align = format.target_component_alignment().unwrap_or(4);
        let end = used.next_multiple_of(align) + cost;
        match passes.last_mut() {
            Some(pass) if end <= bytes_per_sample => {
                pass.push(t);
                used = end;
            }
            _ => {
                passes.push(vec![t]);
                used = cost;
            }
        }
    }
    passes
}

/// The G-buffer read back to the CPU, one `[f32; 4]` per pixel and target, row-major.
pub struct GBufferReadback {
    pub width: u32,
    pub height: u32,
    pub position_id: Vec<[f32; 4]>,
    pub normal_material: Vec<[f32; 4]>,
    pub diffuse_reflectivity: Vec<[f32; 4]>,
    pub ray_origin_power: Vec<[f32; 4]>,
    pub reflectance: Vec<[f32; 4]>,
}

impl GBufferReadback {
    /// The reflective pixels (covered, reflectivity > 0: the ones `selective` traces) white on
    /// black, for `compare --mask`.
    pub fn reflective_mask(&self) -> image::GrayImage {
        image::GrayImage::from_fn(self.width, self.height, |x, y| {
            let i = (y * self.width + x) as usize;
            let reflective = self.position_id[i][3] >= 0.0 && self.diffuse_reflectivity[i][3] > 0.0;
            image::Luma([if reflective { 255 } else { 0 }])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_targets_fit_webgpus_bytes_per_sample_in_two_passes() {
        let all = Target::ALL.to_vec();
        assert_eq!(pass_targets(&all, 128), vec![all.clone()]);
        assert_eq!(
            pass_targets(&all, 32),
            vec![
                vec![Target::PositionId, Target::NormalMaterial],
                vec![Target::DiffuseReflectivity, Target::RayOriginPower, Target::Reflectance],
            ]
        );
        // 16 + 16 + 8 + 16 = 56 bytes without the reflectance.
        assert_eq!(pass_targets(&all[..4], 56), vec![all[..4].to_vec()]);
        assert_eq!(pass_targets(&all[..4], 55).len(), 2);
    }
}
