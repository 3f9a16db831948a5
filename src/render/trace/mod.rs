//! Ray-traced reflections (the paper's §3.1.2, §3.2.2; `trace.wgsl`): compaction of the pixels
//! to trace, indirect dispatch, and the trace — through voxels and A-buffers
//! (`trace_grid.wgsl`, with the layout's search from `representation/`) or, for the peer
//! scenario `bvh`, through a BVH (`trace_bvh.wgsl`, the tree built by `bvh`); with the
//! screen-space stage (`screen_space.wgsl`), the first bounce is asked of the screen first.

pub mod bvh;
pub mod denoise;

use crate::gpu::{Gpu, layout};
use crate::render::deferred::gbuffer::{GBuffer, GBufferReadback, Target};
use crate::render::deferred::shade::UNTRACED_WGSL;
use crate::render::representation::abuffer::ReadAccess;
use crate::render::representation::entries;
use crate::render::representation::grid::{self, GridUniform};
use crate::render::representation::voxels::Voxels;
use crate::render::scene_gpu::{GpuVertex, SceneGpu, VERTEX_WGSL};
use crate::scene::Bounds;
use anyhow::Result;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use serde::Serialize;

/// Closer than this (A-buffer texels) a plane is the one the ray leaves, not one it meets
/// (`MIN_T` in the shaders).
pub const MIN_T: f32 = 0.01;

/// How far (world units) a reflection ray starts off its surface, along its normal, in a scene
/// of these bounds: the reference's ε, 10⁻⁵ of the diagonal, so that both start a reflection at
/// the same point (0.02 texel before: rays a hair from the reference's flipped hit and miss at
/// reflected silhouettes; BENCHMARKS.md, "Fidelity").
pub fn origin_offset(bounds: &Bounds) -> f32 {
    bounds.diagonal() * 1e-5
}

/// The constant above and the shade pass's UNTRACED (the compaction writes it) for the shaders.
fn constants_wgsl() -> String {
    format!("const MIN_T: f32 = {MIN_T:?};\n{UNTRACED_WGSL}")
}

/// One first-bounce reflection ray as `trace.wgsl` casts it (world units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReflectionRay {
    pub pixel: u32,
    pub origin: Vec3,
    /// Unit length.
    pub direction: Vec3,
    /// The triangle it leaves (skipped).
    pub skip: u32,
    /// Nearer than this a hit is the surface the ray leaves.
    pub t_min: f32,
}

/// The reflection rays of `gbuffer`'s reflective pixels (the ones `selective` and `bvh` trace),
/// as the trace makes them: the eye ray reflected about the G-buffer normal, from a hair off the
/// surface; `texel`: the world size of one A-buffer texel (the unit of `MIN_T`), `offset`: the
/// [`origin_offset`] (world).
pub fn reflection_rays(gbuffer: &GBufferReadback, texel: f32, offset: f32) -> Vec<ReflectionRay> {
    (0..gbuffer.position_id.len())
        .filter(|&i| gbuffer.position_id[i][3] >= 0.0 && gbuffer.diffuse_reflectivity[i][3] > 0.0)
        .map(|i| {
            let [px, py, pz, id] = gbuffer.position_id[i];
            let p = Vec3::new(px, py, pz);
            let [nx, ny, nz, _] = gbuffer.normal_material[i];
            let n = Vec3::new(nx, ny, nz);
            let [ex, ey, ez, _] = gbuffer.ray_origin_power[i];
            let eye_ray = (p - Vec3::new(ex, ey, ez)).normalize();
            ReflectionRay {
                pixel: i as u32,
                origin: p + n * offset,
                direction: eye_ray.reflect(n),
                skip: id as u32,
                t_min: MIN_T * texel,
            }
        })
        .collect()
}

/// Words of the trace's counters: pixels listed, glossy pixels listed, then (low, high) pairs
/// (`trace.wgsl`).
const COUNTER_WORDS: u64 = 22;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct TraceParams {
    width: u32,
    height: u32,
    all_covered: u32,
    bounces: u32,
    region_rows: u32,
    region_period: u32,
    pixel_angle: f32,
    /// Rays per submission (see [`TRACE_CHUNK_RAYS`]).
    chunk_rays: u32,
    /// How far rays start off their surface (texels; [`origin_offset`]).
    origin_offset: f32,
    /// 1: the screen-space stage first.
    screen_space: u32,
    /// Rays per glossy pixel, and the frame's index (its lobe samples).
    glossy_rays: u32,
    frame: u32,
    /// Where the glossy pixels' list starts in the pixel list (words), 0 for none.
    glossy_list: u32,
    _pad: [u32; 3],
    grid: GridUniform,
    /// Selective refresh of the packed layout: the box (min, max; A-buffer texels) of the
    /// moving meshes' lists.
    moving_region: [[f32; 4]; 2],
    /// The G-buffer's camera.
    view_proj: [[f32; 4]; 4],
}

/// Rays per submission of the trace, by default. The trace is split into submissions of at most
/// this many rays so that no submission runs for seconds on a GPU with a watchdog (Windows'
/// TDR: 2 s): every ray's work is bounded (the DDA's texels, the entries per texel, the
/// bounces), so a chunk's is too. 2^18 rays: 8 chunks at 1080p for `full`, a handful of
/// milliseconds each on a GPU, one on a CPU for most `selective` frames.
pub const TRACE_CHUNK_RAYS: u32 = 1 << 18;

/// At most this many rays per chunk: one chunk is a 1D dispatch of 64-ray workgroups.
pub const MAX_CHUNK_RAYS: u32 = 65535 * 64;

/// The format of the reflections the trace writes (exact floats: the shade pass blends them).
const REFLECTIONS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// Rays per workgroup of the trace.
const GROUP_RAYS: u32 = 64;

/// What a frame's trace needs to know.
#[derive(Clone, Copy, Debug)]
pub struct TraceFrame {
    pub set: TraceSet,
    pub bounces: u32,
    /// The camera's ([`crate::Camera::pixel_angle`]), for texture filtering.
    pub pixel_angle: f32,
    /// How far rays start off their surface (texels).
    pub origin_offset: f32,
    /// The scene box and the texel units the rays are measured in.
    pub grid: GridUniform,
    /// Selective refresh of the packed layout: the box (min, max; A-buffer texels) that holds
    /// the moving meshes' fragments now (`Abuffers::moving_region`); unused otherwise.
    pub moving_region: [Vec3; 2],
    /// Whether the first bounce is marched on the screen first (then the depth pyramid is this
    /// frame's).
    pub screen_space: bool,
    /// The G-buffer's camera.
    pub view_proj: Mat4,
    /// Rays per glossy pixel (1‥[`MAX_GLOSSY_RAYS`]).
    pub glossy_rays: u32,
    /// The frame's index in its sequence: which of each pixel's low-discrepancy numbers its
    /// lobe samples take.
    pub frame: u32,
    /// Whether the compaction lists the glossy pixels (for the denoiser; a pass made with
    /// `list_glossy` only).
    pub list_glossy: bool,
}

/// The most rays per glossy pixel (`trace.wgsl`).
pub const MAX_GLOSSY_RAYS: u32 = 16;

/// Which pixels the compaction lists for the trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TraceSet {
    /// Reflectivity > 0: the paper's selective ray tracing.
    Reflective,
    /// Every covered pixel: full ray tracing (Hu et al. 2014).
    Covered,
    /// Every covered pixel of the screen region made of `rows` rows in every `period`
    /// (rows y with y mod period < rows), whatever its reflectivity: the paper's
    /// screen-coverage experiment (§4.3.2). Interleaved rows sample the whole view at every
    /// step, so the time measures coverage and not which band of the picture is traced.
    CoveredRows { rows: u32, period: u32 },
}

/// What the rays run through: its WGSL (`trace_ray`) and its group 1.
pub enum Traversal<'a> {
    /// The two-level representation: the voxels, then the A-buffer entries that `entries`
    /// reads.
    Representation {
        voxels: &'a Voxels,
        entries: ReadAccess<'a>,
    },
    /// Scenario `bvh`: the BVH whose group has this layout.
    Bvh(&'a wgpu::BindGroupLayout),
}

pub struct TracePass {
    compact: wgpu::ComputePipeline,
    prepare: wgpu::ComputePipeline,
    trace: wgpu::ComputePipeline,
    /// Group 2: this pass's resources, the G-buffer, the voxels and the scene's vertices.
    group: wgpu::BindGroup,
    /// [`TraceParams`], written every frame.
    params: wgpu::Buffer,
    /// `[pixels listed, glossy pixels listed, then (low, high) pairs of the work counted]`.
    counters: wgpu::Buffer,
    /// Per chunk: its indirect dispatch arguments (4 words, the fourth unused); then the
    /// denoiser's over the glossy pixels.
    dispatch_args: wgpu::Buffer,
    /// The pixel list: the pixels to trace, then (scenes that may be glossy) the glossy ones.
    pixel_list: wgpu::Buffer,
    /// Where the glossy pixels' list starts and its size (words; none: 0).
    glossy_list: (u32, u64),
    /// Compaction's group 3: the dispatch arguments and the whole pixel list.
    args_group: wgpu::BindGroup,
    /// The trace's group 3: the pixel list, seen from each chunk's first ray (a dynamic offset).
    chunk_group: wgpu::BindGroup,
    chunks: u32,
    chunk_rays: u32,
    /// Per pixel (rgba32float): reflected colour (linear) in .rgb where traced; read by the
    /// shade pass.
    pub reflections: wgpu::Texture,
    pub reflections_view: wgpu::TextureView,
    width: u32,
    height: u32,
}

/// The glossy pixels the compaction listed, for the denoiser: their list (its first word the
/// count, then the pixels, `y · width + x`) and the indirect dispatch over it (64 pixels a
/// workgroup, in rows of at most 65535 workgroups).
pub struct GlossyPixels<'a> {
    pub list: wgpu::BufferBinding<'a>,
    pub dispatch: (&'a wgpu::Buffer, u64),
}

fn buffer(gpu: &Gpu, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage,
        mapped_at_creation: false,
    })
}

impl TracePass {
    /// The trace of the G-buffer's pixels through `traversal`, with `pyramid` (every level of
    /// the G-buffer's depth pyramid, or a stand-in while the screen-space stage is off);
    /// `chunk_rays`: rays per submission (clamped to 64‥[`MAX_CHUNK_RAYS`], rounded up to whole
    /// dynamic-offset steps of the pixel list);
    /// `list_glossy`: the compaction also lists the glossy pixels ([`TracePass::glossy_pixels`]).
    pub fn new(
        gpu: &Gpu,
        scene: &SceneGpu,
        screen: (&GBuffer, &wgpu::TextureView),
        traversal: Traversal,
        chunk_rays: u32,
        list_glossy: bool,
    ) -> TracePass {
        let (gbuffer, pyramid) = screen;
        let device = &gpu.device;
        let (width, height) = (gbuffer.width, gbuffer.height);
        let pixels = width as u64 * height as u64;
        // A chunk starts at a dynamic offset of the list: a multiple of the adapter's alignment
        // (≤ 256 bytes, WebGPU) and of the 64-ray workgroup.
        let step = (device.limits().min_storage_buffer_offset_alignment / 4).max(GROUP_RAYS);
        let chunk_rays = chunk_rays
            .clamp(64, MAX_CHUNK_RAYS)
            .next_multiple_of(step)
            .min(MAX_CHUNK_RAYS / step * step);
        let chunks = pixels.div_ceil(chunk_rays as u64).max(1) as u32;
        let constants = constants_wgsl();
        let common = [scene.shading_wgsl.as_str(), grid::WGSL, VERTEX_WGSL, &constants];
        let trace = include_str!("trace.wgsl");
        let screen_space = include_str!("screen_space.wgsl");
        let (module, traversal_layout, voxels) = match &traversal {
            Traversal::Representation { voxels, entries } => {
                let parts = [
                    &entries.wgsl,
                    trace,
                    screen_space,
                    include_str!("trace_grid.wgsl"),
                    entries.search_wgsl,
                ];
                let module = gpu.shader("trace.wgsl", &[&common[..], &parts[..]].concat());
                (module, entries.layout, Some(*voxels))
            }
            Traversal::Bvh(layout) => {
                let module = gpu.shader(
                    "trace.wgsl",
                    &[&common[..], &[trace, screen_space, include_str!("trace_bvh.wgsl")]].concat(),
                );
                (module, *layout, None)
            }
        };
        let c = wgpu::ShaderStages::COMPUTE;
        let buf = |binding, ty| layout::buffer(binding, c, ty);
        let tex = |binding| layout::texture(binding, c, false);
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let rw = wgpu::BufferBindingType::Storage { read_only: false };
        // Binding 2, the voxel states, only for the representation.
        let voxel_states = voxels.map(|_| buf(2, read));
        // The parameters and the grid are read as storage, not uniforms: lavapipe (Mesa 22)
        // recompiles a shader whose loop bounds come from a uniform buffer on every dispatch
        // ("inline uniforms"), leaking its JIT code each frame (issue 16).
        let layout_entries = [
            layout::sized::<TraceParams>(buf(0, read)),
            tex(3),
            tex(4),
            tex(5),
            tex(6),
            tex(7),
            buf(8, rw),
            layout::storage_texture(10, c, REFLECTIONS_FORMAT),
            layout::sized::<GpuVertex>(buf(12, read)),
            wgpu::BindGroupLayoutEntry {
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2Array,
                    multisampled: false,
                },
                ..layout::texture(14, c, true)
            },
            wgpu::BindGroupLayoutEntry {
                binding: 15,
                visibility: c,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
            tex(16),
        ];
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("trace"),
            entries: &[&layout_entries[..], voxel_states.as_slice()].concat(),
        });
        let args_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("trace dispatch"),
            entries: &[buf(0, rw), buf(1, rw)],
        });
        let chunk_bytes = wgpu::BufferSize::new(chunk_rays as u64 * 4);
        let chunk_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("trace chunk"),
            entries: &[wgpu::BindGroupLayoutEntry {
                ty: wgpu::BindingType::Buffer {
                    ty: read,
                    has_dynamic_offset: true,
                    min_binding_size: chunk_bytes,
                },
                ..buf(2, read)
            }],
        });
        let trace_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("trace"),
            bind_group_layouts: &[
                Some(&scene.scene_layout),
                Some(traversal_layout),
                Some(&layout),
                Some(&chunk_layout),
            ],
            immediate_size: 0,
        });
        let compact_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("compact"),
            bind_group_layouts: &[Some(&scene.scene_layout), None, Some(&layout), Some(&args_layout)],
            immediate_size: 0,
        });
        let pipeline =
            |entry: &str, pipeline_layout: &wgpu::PipelineLayout| gpu.compute_pipeline(pipeline_layout, &module, entry);
        let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let dispatch_args = buffer(
            gpu,
            "trace dispatch",
            (chunks as u64 + 1) * 16,
            storage | wgpu::BufferUsages::INDIRECT,
        );
        // The list, a chunk's whole view past the last ray (its words past the end are
        // NO_PIXEL) and one workgroup more, for prepare_dispatch's NO_PIXEL words; then, at the
        // next offset a binding may start at, the glossy pixels' count and list.
        let list_words = (chunks as u64 * chunk_rays as u64).max(pixels + GROUP_RAYS as u64);
        let glossy_list = match list_glossy {
            true => (list_words.next_multiple_of(step as u64) as u32, 1 + pixels),
            false => (0, 0),
        };
        let list_end = list_words.max(glossy_list.0 as u64 + glossy_list.1);
        let pixel_list = buffer(gpu, "pixels to trace", list_end * 4, storage);
        let chunk_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("trace chunk"),
            layout: &chunk_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &pixel_list,
                    offset: 0,
                    size: chunk_bytes,
                }),
            }],
        });
        let args_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("trace dispatch"),
            layout: &args_layout,
            entries: &[entries::bind(0, &dispatch_args), entries::bind(1, &pixel_list)],
        });
        let params = buffer(
            gpu,
            "trace params",
            std::mem::size_of::<TraceParams>() as u64,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let counters = buffer(gpu, "trace counters", COUNTER_WORDS * 4, storage);
        let reflections = gpu.texture_2d(
            "reflections",
            (width, height),
            REFLECTIONS_FORMAT,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
            &[],
        );
        let reflections_view = reflections.create_view(&Default::default());
        let view = |binding, target| wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::TextureView(gbuffer.view(target)),
        };
        let group_entries = [
            entries::bind(0, &params),
            view(3, Target::PositionId),
            view(4, Target::NormalMaterial),
            view(5, Target::DiffuseReflectivity),
            view(6, Target::RayOriginPower),
            view(7, Target::Reflectance),
            entries::bind(8, &counters),
            wgpu::BindGroupEntry {
                binding: 10,
                resource: wgpu::BindingResource::TextureView(&reflections_view),
            },
            entries::bind(12, &scene.vertices),
            wgpu::BindGroupEntry {
                binding: 14,
                resource: wgpu::BindingResource::TextureView(&scene.hit_textures.view),
            },
            wgpu::BindGroupEntry {
                binding: 15,
                resource: wgpu::BindingResource::Sampler(&scene.hit_textures.sampler),
            },
            wgpu::BindGroupEntry {
                binding: 16,
                resource: wgpu::BindingResource::TextureView(pyramid),
            },
        ];
        let states = voxels.map(|v| entries::bind(2, &v.states));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("trace"),
            layout: &layout,
            entries: &[&group_entries[..], states.as_slice()].concat(),
        });
        TracePass {
            compact: pipeline("compact", &compact_layout),
            prepare: pipeline("prepare_dispatch", &compact_layout),
            trace: pipeline("trace", &trace_layout),
            group,
            args_group,
            chunk_group,
            chunks,
            chunk_rays,
            params,
            counters,
            dispatch_args,
            pixel_list,
            glossy_list,
            reflections,
            reflections_view,
            width,
            height,
        }
    }

    /// The glossy pixels this frame's compaction lists (`None`: made without `list_glossy`).
    pub fn glossy_pixels(&self) -> Option<GlossyPixels<'_>> {
        let (start, words) = self.glossy_list;
        (words > 0).then(|| GlossyPixels {
            list: wgpu::BufferBinding {
                buffer: &self.pixel_list,
                offset: start as u64 * 4,
                size: wgpu::BufferSize::new(words * 4),
            },
            dispatch: (&self.dispatch_args, self.chunks as u64 * 16),
        })
    }

    /// This frame's parameters.
    pub fn prepare(&self, gpu: &Gpu, frame: &TraceFrame) {
        let TraceFrame {
            set,
            bounces,
            pixel_angle,
            origin_offset,
            grid,
            moving_region,
            screen_space,
            view_proj,
            glossy_rays,
            frame,
            list_glossy,
        } = *frame;
        let (all_covered, region_rows, region_period) = match set {
            TraceSet::Reflective => (false, 1, 1),
            TraceSet::Covered => (true, 1, 1),
            TraceSet::CoveredRows { rows, period } => (true, rows, period.max(1)),
        };
        let p = TraceParams {
            width: self.width,
            height: self.height,
            all_covered: all_covered as u32,
            bounces,
            region_rows,
            region_period,
            pixel_angle,
            chunk_rays: self.chunk_rays,
            origin_offset,
            screen_space: screen_space as u32,
            glossy_rays,
            frame,
            glossy_list: if list_glossy { self.glossy_list.0 } else { 0 },
            _pad: [0; 3],
            grid,
            moving_region: moving_region.map(|p| p.extend(0.0).into()),
            view_proj: view_proj.to_cols_array_2d(),
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
    }

    /// A compute pass with groups 0 and 2 bound (the scene, this pass's resources).
    fn begin<'e>(&self, encoder: &'e mut wgpu::CommandEncoder, scene: &SceneGpu) -> wgpu::ComputePass<'e> {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_bind_group(0, &scene.scene_group, &[]);
        pass.set_bind_group(2, &self.group, &[]);
        pass
    }

    /// Lists the pixels to trace (compaction + indirect arguments): part of "others" in Table 2.
    pub fn record_compaction(&self, encoder: &mut wgpu::CommandEncoder, scene: &SceneGpu) {
        encoder.clear_buffer(&self.counters, 0, None);
        let mut pass = self.begin(encoder, scene);
        pass.set_bind_group(3, &self.args_group, &[]);
        pass.set_pipeline(&self.compact);
        pass.dispatch_workgroups(self.width.div_ceil(8), self.height.div_ceil(8), 1);
        pass.set_pipeline(&self.prepare);
        pass.dispatch_workgroups(1, 1, 1);
    }

    /// Traces the listed pixels, one invocation each, through what `traversal` binds (the
    /// A-buffers' read group, or the BVH's): chunk after chunk of the list, each chunk an
    /// indirect dispatch of as many rays as it holds (none past the list's end) and its own
    /// submission (the encoder is submitted and replaced between chunks).
    pub fn record_trace(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        scene: &SceneGpu,
        traversal: &wgpu::BindGroup,
    ) {
        for chunk in 0..self.chunks {
            if chunk > 0 {
                let done = std::mem::replace(encoder, gpu.device.create_command_encoder(&Default::default()));
                gpu.queue.submit([done.finish()]);
            }
            let mut pass = self.begin(encoder, scene);
            pass.set_bind_group(1, traversal, &[]);
            pass.set_bind_group(3, &self.chunk_group, &[chunk * self.chunk_rays * 4]);
            pass.set_pipeline(&self.trace);
            pass.dispatch_workgroups_indirect(&self.dispatch_args, chunk as u64 * 16);
        }
    }

    /// The submissions a trace is split into (chunks past the list's end dispatch nothing).
    pub fn submissions(&self) -> u32 {
        self.chunks
    }

    /// The pixels traced and the work the last frame's trace counted.
    pub async fn read_counters(&self, gpu: &Gpu) -> Result<(u64, TraceStats)> {
        let w: Vec<u32> =
            bytemuck::pod_collect_to_vec(&gpu.read_buffer_async(&self.counters, 0, COUNTER_WORDS * 4).await?);
        let pair = |slot: usize| w[slot] as u64 | (w[slot + 1] as u64) << 32;
        Ok((
            w[0] as u64,
            TraceStats {
                entries_loaded: pair(2),
                entries_in_window: pair(4),
                exact_tests: pair(6),
                texels_visited: pair(8),
                nodes_visited: pair(10),
                voxels_visited: pair(12),
                empty_texels: pair(14),
                screen_space_hits: pair(16),
                screen_space_steps: pair(18),
                glossy_rays: pair(20),
                submissions: 0,
            },
        ))
    }
}

/// The trace's work over the frame (`trace.wgsl`'s counters), to read each layout's cost per
/// ray.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct TraceStats {
    /// Entries read (for packed, the binary search's probes included).
    pub entries_loaded: u64,
    /// Entries whose depth lay in the ray's window over their texel.
    pub entries_in_window: u64,
    /// Rays met with an entry's triangle.
    pub exact_tests: u64,
    /// Texels the 2D-DDA visited.
    pub texels_visited: u64,
    /// BVH nodes (each two boxes) visited (scenario `bvh`; its triangle tests are
    /// `exact_tests`).
    pub nodes_visited: u64,
    /// Voxels the 3D-DDA visited, filled or empty (each walk's steps: the scene's lists and,
    /// under selective refresh, the moving meshes').
    pub voxels_visited: u64,
    /// Of `texels_visited`: texels whose list (in the searched layout, or the moving meshes'
    /// lists) held no entry.
    pub empty_texels: u64,
    /// First-bounce rays the screen-space stage resolved (the rest went on in world space).
    pub screen_space_hits: u64,
    /// Depth-pyramid lookups of the screen-space stage.
    pub screen_space_steps: u64,
    /// Rays drawn from glossy surfaces' lobes at the pixels (`--glossy-rays` per glossy pixel).
    pub glossy_rays: u64,
    /// Submissions the trace was split into (chunks of at most `RenderSettings::trace_chunk`
    /// rays; a GPU's watchdog).
    pub submissions: u64,
}

impl std::ops::Add for TraceStats {
    type Output = TraceStats;
    fn add(self, o: TraceStats) -> TraceStats {
        TraceStats {
            entries_loaded: self.entries_loaded + o.entries_loaded,
            entries_in_window: self.entries_in_window + o.entries_in_window,
            exact_tests: self.exact_tests + o.exact_tests,
            texels_visited: self.texels_visited + o.texels_visited,
            nodes_visited: self.nodes_visited + o.nodes_visited,
            voxels_visited: self.voxels_visited + o.voxels_visited,
            empty_texels: self.empty_texels + o.empty_texels,
            screen_space_hits: self.screen_space_hits + o.screen_space_hits,
            screen_space_steps: self.screen_space_steps + o.screen_space_steps,
            glossy_rays: self.glossy_rays + o.glossy_rays,
            submissions: self.submissions + o.submissions,
        }
    }
}

impl std::iter::Sum for TraceStats {
    fn sum<I: Iterator<Item = TraceStats>>(iter: I) -> TraceStats {
        iter.fold(TraceStats::default(), std::ops::Add::add)
    }
}

impl TraceStats {
    /// One line for people: the work per traced ray.
    pub fn summary(&self, rays: u64) -> String {
        let per = |v: u64| v as f64 / rays.max(1) as f64;
        let screen = if self.screen_space_steps > 0 {
            format!(
                "screen space: {:.1}% of the rays resolved, {:.1} pyramid lookups per ray; ",
                100.0 * per(self.screen_space_hits),
                per(self.screen_space_steps)
            )
        } else {
            String::new()
        };
        if self.nodes_visited > 0 {
            return format!(
                "{screen}trace per ray: {:.1} BVH nodes visited, {:.1} triangle tests",
                per(self.nodes_visited),
                per(self.exact_tests)
            );
        }
        format!(
            "{screen}trace per ray: {:.1} voxels, {:.1} texels ({:.1} empty), {:.1} entries loaded, {:.1} in the depth window, {:.1} exact tests",
            per(self.voxels_visited),
            per(self.texels_visited),
            per(self.empty_texels),
            per(self.entries_loaded),
            per(self.entries_in_window),
            per(self.exact_tests)
        )
    }
}
