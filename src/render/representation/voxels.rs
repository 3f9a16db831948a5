//! The coarse layer: conservative voxelization into an N³ grid of average |normals| (the
//! paper's §3.1.1 and §3.2.1; `voxels.wgsl`), summed exactly in fixed point so that the grid
//! does not depend on the order of the fragments. Rebuilt whole every frame (`--refresh all`,
//! the paper), or — selective refresh — the static meshes' grid built once and, each frame,
//! the moving meshes' sums over the box they stay inside resolved into it. The whole grid's sums
//! (16 bytes a voxel, 4× the states) need not outlive a build of the whole grid: where it is
//! built once (selective refresh) what stays is the states, their occupancy level and, where
//! something moves, one bit a voxel of static fragments.

use super::{entries, grid};
use crate::gpu::{Gpu, StorageOnlyTarget, layout};
use crate::render::scene_gpu::{self, Geometry, SceneGpu};
use crate::scene::{Bounds, SceneBox};
use anyhow::{Result, bail};
use bytemuck::{Pod, Zeroable};
use serde::Serialize;

/// The voxels a build's sums cover (`VoxelRegion` in `voxels.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub(in crate::render) struct VoxelRegion {
    origin: [u32; 3],
    /// Whether voxels holding static fragments keep their state (the moving build).
    keep_static: u32,
    size: [u32; 3],
    /// Whether the whole grid's build marks the voxels holding static fragments (for the
    /// moving builds that follow it).
    mark_static: u32,
}

impl VoxelRegion {
    fn voxels(&self) -> u64 {
        self.size.iter().map(|&s| s as u64).product()
    }

    /// The bricks of the occupancy level the region touches (`region_bricks` in `voxels.wgsl`).
    fn bricks(&self) -> u64 {
        let b = grid::BRICK as u32;
        (0..3)
            .map(|a| ((self.origin[a] + self.size[a] - 1) / b - self.origin[a] / b + 1) as u64)
            .product()
    }
}

/// Selective refresh: the moving meshes' sums over the voxels they can reach.
struct MovingVoxels {
    region: VoxelRegion,
    sums: [wgpu::Buffer; 2],
    group: wgpu::BindGroup,
    /// The static build's counters, restored before each moving build adds to them.
    static_counters: wgpu::Buffer,
}

pub struct Voxels {
    pub resolution: u32,
    /// N³ packed states (see `grid.wgsl`).
    pub states: wgpu::Buffer,
    /// `[voxels whose sums may have wrapped, filled]`.
    pub counters: wgpu::Buffer,
    /// While a build of the whole grid needs them ([`Voxels::prepare`] to
    /// [`Voxels::release_sums`]): per voxel the fixed-point sums of |normal| x and y, and the
    /// sum of z and the fragment count (two words each; `voxels.wgsl`), and the build's group.
    whole_sums: Option<([wgpu::Buffer; 2], wgpu::BindGroup)>,
    /// One bit a voxel: it holds static fragments (the whole grid's resolve writes it, the
    /// moving builds' resolves read it; `voxels.wgsl`). Only where something moves: else the
    /// smallest buffer, and nothing writes it.
    static_mask: wgpu::Buffer,
    /// What every build's group binds besides its sums: the scene's vertices and the grid.
    vertices: wgpu::Buffer,
    grid: wgpu::Buffer,
    pipeline: wgpu::RenderPipeline,
    resolve: wgpu::ComputePipeline,
    /// The occupancy level from the states (after each resolve).
    bricks: wgpu::ComputePipeline,
    /// The whole grid, as a build's region.
    whole: VoxelRegion,
    layout: wgpu::BindGroupLayout,
    moving: Option<MovingVoxels>,
    target: StorageOnlyTarget,
}

impl Voxels {
    /// `grid`: the grid uniform the representation shares.
    pub fn new(gpu: &Gpu, scene: &SceneGpu, grid: &wgpu::Buffer, resolution: u32) -> Result<Voxels> {
        let device = &gpu.device;
        // The N³ states, then the occupancy level's bricks (BRICK³ voxels each, `grid.wgsl`).
        let bricks = (resolution as u64).div_ceil(grid::BRICK).pow(3);
        let bytes = ((resolution as u64).pow(3) + bricks) * 4;
        // Two words per voxel in each buffer of sums.
        let sum_bytes = (resolution as u64).pow(3) * 8;
        if resolution == 0 || bytes.max(sum_bytes) > gpu.limits.max_storage_buffer_binding_size {
            bail!(
                "a {resolution}³ voxel grid needs {} MiB in one storage binding; this adapter allows {} MiB",
                bytes.max(sum_bytes) >> 20,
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
        let static_mask = entries::storage_buffer(gpu, "static voxels", 0);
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
                entry(7, storage(false)),
                entry(8, storage(false)),
                layout::sized::<VoxelRegion>(entry(9, storage(true))),
            ],
        });
        let whole = VoxelRegion {
            origin: [0; 3],
            keep_static: 0,
            size: [resolution; 3],
            mark_static: 0,
        };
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
        let bricks = gpu.compute_pipeline(&pipeline_layout, &module, "bricks");
        Ok(Voxels {
            resolution,
            states,
            counters,
            whole_sums: None,
            static_mask,
            vertices: scene.vertices.clone(),
            grid: grid.clone(),
            pipeline,
            resolve,
            bricks,
            whole,
            layout,
            moving: None,
            target: StorageOnlyTarget::new(gpu, resolution),
        })
    }

    /// Sums over `region` (two buffers of two words a voxel) and the group of its build.
    fn make_sums(&self, gpu: &Gpu, label: &str, region: VoxelRegion) -> ([wgpu::Buffer; 2], wgpu::BindGroup) {
        let bytes = region.voxels() * 8;
        let sums =
            [" sums x y", " sums z, counts"].map(|what| entries::storage_buffer(gpu, &format!("{label}{what}"), bytes));
        let group = self.make_group(gpu, &sums, region);
        (sums, group)
    }

    /// Group 0 for `sums` over `region` (the states, counters, static voxels, vertices and grid
    /// are shared by all).
    fn make_group(&self, gpu: &Gpu, sums: &[wgpu::Buffer; 2], region: VoxelRegion) -> wgpu::BindGroup {
        use wgpu::util::DeviceExt;
        let region = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("voxel region"),
            contents: bytemuck::bytes_of(&region),
            usage: wgpu::BufferUsages::STORAGE,
        });
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("voxels"),
            layout: &self.layout,
            entries: &[
                entries::bind(0, &self.vertices),
                entries::bind(1, &self.grid),
                entries::bind(2, &self.states),
                entries::bind(3, &self.counters),
                entries::bind(4, &sums[0]),
                entries::bind(7, &sums[1]),
                entries::bind(8, &self.static_mask),
                entries::bind(9, &region),
            ],
        })
    }

    /// Selective refresh: the moving meshes stay inside `bounds` of `scene_box`; sizes their
    /// sums to the voxels there (plus one around: the conservative rasterization's reach).
    /// `None`: every build is of the whole grid.
    pub fn set_moving_bounds(&mut self, gpu: &Gpu, moving: Option<(SceneBox, Bounds)>) {
        // The static voxels' bits exist while something moves; the whole grid's group binds
        // them (and says whether to write them), so it is made anew when they come or go.
        if moving.is_some() != (self.whole.mark_static != 0) {
            let bytes = if moving.is_some() {
                (self.resolution as u64).pow(3).div_ceil(32) * 4
            } else {
                0
            };
            self.static_mask = entries::storage_buffer(gpu, "static voxels", bytes);
            self.whole.mark_static = moving.is_some() as u32;
            self.whole_sums = None;
            self.moving = None;
        }
        let Some((scene_box, bounds)) = moving else {
            return;
        };
        let n = self.resolution;
        let cell = |p: f32, lo: f32| ((p - lo) / scene_box.size * n as f32).floor();
        let first = |a: usize| (cell(bounds.min[a], scene_box.min[a]) - 1.0).clamp(0.0, (n - 1) as f32) as u32;
        let last = |a: usize| (cell(bounds.max[a], scene_box.min[a]) + 1.0).clamp(0.0, (n - 1) as f32) as u32;
        let origin = [0, 1, 2].map(first);
        let region = VoxelRegion {
            origin,
            keep_static: 1,
            size: [0, 1, 2].map(|a| last(a).max(origin[a]) - origin[a] + 1),
            mark_static: 0,
        };
        if self.moving.as_ref().is_some_and(|m| m.region == region) {
            return;
        }
        let (sums, group) = self.make_sums(gpu, "moving voxel", region);
        self.moving = Some(MovingVoxels {
            region,
            sums,
            group,
            static_counters: entries::storage_buffer(gpu, "static voxel counters", 16),
        });
    }

    /// Makes the whole grid's sums if `builds` build it (before [`Voxels::record`]).
    pub fn prepare(&mut self, gpu: &Gpu, builds: &[Geometry]) {
        if self.whole_sums.is_none() && builds.iter().any(|&g| g != Geometry::Moving) {
            self.whole_sums = Some(self.make_sums(gpu, "voxel", self.whole));
        }
    }

    /// Lets the whole grid's sums go once its builds are recorded (the GPU keeps them until the
    /// commands that use them have run): the grid keeps only its states.
    pub fn release_sums(&mut self) {
        self.whole_sums = None;
    }

    /// Builds `geometry`'s voxels. `All` (every frame under `--refresh all`) and `Static`:
    /// clears the sums, voxelizes the triangles and resolves the whole grid (`Static` then
    /// keeps the counters for the moving builds), marking the voxels that hold fragments as
    /// static; needs [`Voxels::prepare`]. `Moving`: restores the static build's counters and
    /// resolves the moving meshes' sums into the voxels they can reach.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, scene: &SceneGpu, geometry: Geometry) {
        let (group, sums, region) = match (geometry, &self.moving) {
            (Geometry::Moving, Some(m)) => {
                encoder.copy_buffer_to_buffer(&m.static_counters, 0, &self.counters, 0, 16);
                (&m.group, &m.sums, m.region)
            }
            (Geometry::Moving, None) => return,
            _ => {
                encoder.clear_buffer(&self.counters, 0, None);
                encoder.clear_buffer(&self.static_mask, 0, None);
                let (sums, group) = self
                    .whole_sums
                    .as_ref()
                    .expect("Voxels::prepare makes the whole grid's sums");
                (group, sums, self.whole)
            }
        };
        for s in sums {
            encoder.clear_buffer(s, 0, None);
        }
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("voxelize"),
                color_attachments: &[Some(self.target.attachment())],
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(scene.vertices_of(geometry), 0..1);
        }
        let groups = region.voxels().div_ceil(256) as u32;
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.resolve);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
            // Only the bricks of the voxels just resolved (the moving build's region).
            let groups = region.bricks().div_ceil(64) as u32;
            pass.set_pipeline(&self.bricks);
            pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
        }
        if let (Geometry::Static, Some(m)) = (geometry, &self.moving) {
            encoder.copy_buffer_to_buffer(&self.counters, 0, &m.static_counters, 0, 16);
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// The N³ packed states, for tests and debug images.
    pub fn read_states(&self, gpu: &Gpu) -> Result<Vec<u32>> {
        Ok(bytemuck::pod_collect_to_vec(&gpu.read_buffer(
            &self.states,
            0,
            (self.resolution as u64).pow(3) * 4,
        )?))
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// The occupancy level's bricks (after the states; `grid.wgsl`), for tests.
    pub fn read_bricks(&self, gpu: &Gpu) -> Result<Vec<u32>> {
        let at = (self.resolution as u64).pow(3) * 4;
        Ok(bytemuck::pod_collect_to_vec(&gpu.read_buffer(
            &self.states,
            at,
            self.states.size() - at,
        )?))
    }

    /// What the grid holds between frames: the states the trace reads (with their occupancy
    /// level), the static voxels, the moving meshes' sums and the whole grid's sums if kept
    /// (`--refresh all`).
    pub fn bytes(&self) -> u64 {
        let sums = |s: &[wgpu::Buffer; 2]| s.iter().map(|b| b.size()).sum::<u64>();
        self.states.size()
            + self.static_mask.size()
            + self.whole_sums.as_ref().map_or(0, |(s, _)| sums(s))
            + self.moving.as_ref().map_or(0, |m| sums(&m.sums))
    }

    /// The last build's figures: voxels filled, fixed-point sums that may have wrapped.
    pub async fn read_stats(&self, gpu: &Gpu) -> Result<VoxelStats> {
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&gpu.read_buffer_async(&self.counters, 0, 8).await?);
        Ok(VoxelStats {
            resolution: self.resolution,
            filled: words[1] as u64,
            bytes: self.bytes(),
            saturated: words[0] as u64,
        })
    }
}

#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct VoxelStats {
    /// Grid resolution N (N³ voxels); 0 when none was built.
    pub resolution: u32,
    pub filled: u64,
    pub bytes: u64,
    /// Voxels with so many fragments that their fixed-point sums may have wrapped (must be 0).
    pub saturated: u64,
}
