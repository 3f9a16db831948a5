//! Moving objects (`animate.wgsl`): the scene's vertices at rest are kept in their own buffer,
//! uploaded once; each frame only the meshes' matrices are written, and a compute pass moves
//! every vertex into the vertex buffer that the G-buffer, voxel and A-buffer passes read.
//! A scene in which nothing moves has no animation pass at all.

use crate::gpu::{Gpu, layout};
use crate::render::scene_gpu::{self, SceneGpu};
use crate::scene::{Bounds, Motion, Scene};
use bytemuck::{Pod, Zeroable};
use glam::Mat4;
use wgpu::util::DeviceExt;

const GROUP: u32 = 64;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct MeshTransform {
    position: [[f32; 4]; 4],
    normal: [[f32; 4]; 4],
}

pub struct AnimatePass {
    pipeline: wgpu::ComputePipeline,
    group: wgpu::BindGroup,
    transforms: wgpu::Buffer,
    vertex_count: u32,
    /// Per mesh: its bounds at rest and how it moves.
    meshes: Vec<(Bounds, Option<Motion>)>,
    /// Vertices at rest; only read.
    _rest: wgpu::Buffer,
}

impl AnimatePass {
    /// The pass for `scene`, or `None` when none of its meshes moves.
    pub fn new(gpu: &Gpu, scene: &Scene, scene_gpu: &SceneGpu) -> Option<AnimatePass> {
        if scene.meshes.iter().all(|m| m.motion.is_none()) {
            return None;
        }
        let device = &gpu.device;
        let bytes = scene_gpu.vertices.size();
        let rest = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vertices at rest"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&scene_gpu.vertices, 0, &rest, 0, bytes);
        gpu.queue.submit([encoder.finish()]);
        let transforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh transforms"),
            contents: bytemuck::cast_slice(&vec![MeshTransform::zeroed(); scene.meshes.len()]),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        });
        let c = wgpu::ShaderStages::COMPUTE;
        let group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("animate"),
            entries: &[
                layout::storage(0, c, true),
                layout::storage(1, c, true),
                layout::storage(2, c, false),
            ],
        });
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("animate"),
            layout: &group_layout,
            entries: &[entry(0, &rest), entry(1, &transforms), entry(2, &scene_gpu.vertices)],
        });
        let module = gpu.shader("animate.wgsl", &[scene_gpu::VERTEX_WGSL, include_str!("animate.wgsl")]);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("animate"),
            bind_group_layouts: &[Some(&group_layout)],
            immediate_size: 0,
        });
        let pipeline = gpu.compute_pipeline(&pipeline_layout, &module, "animate");
        Some(AnimatePass {
            pipeline,
            group,
            transforms,
            vertex_count: scene_gpu.vertex_count,
            meshes: scene.meshes.iter().map(|m| (m.bounds(), m.motion.clone())).collect(),
            _rest: rest,
        })
    }

    /// Writes the meshes' matrices at `t` seconds; returns bounds that hold the moving meshes
    /// there.
    pub fn prepare(&self, gpu: &Gpu, t: f32) -> Bounds {
        let matrices: Vec<Mat4> = self
            .meshes
            .iter()
            .map(|(_, m)| m.as_ref().map_or(Mat4::IDENTITY, |m| m.matrix(t)))
            .collect();
        let rows: Vec<MeshTransform> = matrices
            .iter()
            .map(|m| MeshTransform {
                position: m.to_cols_array_2d(),
                normal: m.inverse().transpose().to_cols_array_2d(),
            })
            .collect();
        gpu.queue.write_buffer(&self.transforms, 0, bytemuck::cast_slice(&rows));
        Bounds::union(
            self.meshes
                .iter()
                .zip(&matrices)
                .filter(|((_, motion), _)| motion.is_some())
                .map(|((b, _), m)| b.transformed(*m)),
        )
    }

    pub fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        let groups = self.vertex_count.div_ceil(GROUP);
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
    }
}
