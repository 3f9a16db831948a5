//! The lock-free paged append under real contention (a compute shader: lavapipe never contends
//! inside a fragment shader), and overflow of a full pool.

mod common;
use srrt::render::representation::pool::{self, GUARD_WORD, Pool};
use wgpu::util::DeviceExt;

const KERNEL: &str = r#"
struct Job { appends: u32, texels: u32 }
@group(0) @binding(0) var<uniform> job: Job;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x + id.y * 65535u * 64u;
    if i >= job.appends {
        return;
    }
    append(i % job.texels, 0u, Entry(vec4<u32>(i, 0u, 0u, 0u), vec4<u32>(0u, 0u, 0u, i)));
}
"#;

struct Appender {
    pipeline: wgpu::ComputePipeline,
    job_layout: wgpu::BindGroupLayout,
}

impl Appender {
    fn new(gpu: &srrt::Gpu, pool: &Pool) -> Appender {
        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("contention"),
            source: wgpu::ShaderSource::Wgsl(format!("{}\n{KERNEL}", pool.wgsl()).into()),
        });
        let job_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[srrt::gpu::layout::uniform(0, wgpu::ShaderStages::COMPUTE)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &[Some(&job_layout), Some(&pool.layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("contention"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Appender { pipeline, job_layout }
    }

    /// Clears the pool, appends ids 0..appends onto `texels` texels of axis x, counts.
    fn run(&self, gpu: &srrt::Gpu, pool: &Pool, appends: u32, texels: u32) {
        let job = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&[appends, texels, 0, 0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &self.job_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: job.as_entire_binding(),
            }],
        });
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        pool.record_clear(&mut enc);
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.set_bind_group(1, pool.group(), &[]);
            let groups = appends.div_ceil(64);
            pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
        }
        pool.record_census(&mut enc);
        gpu.queue.submit([enc.finish()]);
    }
}

/// The ids found by walking every list of axis x, sorted.
fn stored_ids(gpu: &srrt::Gpu, pool: &Pool) -> Vec<u32> {
    let back = pool.read_back(gpu).unwrap();
    let mut ids: Vec<u32> = (0..back.texels_per_axis as usize)
        .flat_map(|t| back.list(t).0)
        .map(|e| e.triangle_id)
        .collect();
    ids.sort_unstable();
    ids
}

#[test]
fn every_append_lands_exactly_once_under_contention() {
    let gpu = common::gpu();
    let appends = 1 << 18;
    // Each append takes at most one page, so this pool cannot overflow whatever the races.
    let pool = Pool::new(&gpu, 4096, appends, 0).unwrap();
    let appender = Appender::new(&gpu, &pool);
    let all: Vec<u32> = (0..appends).collect();
    for texels in [1, 8, 64, 4096] {
        for round in 0..3 {
            appender.run(&gpu, &pool, appends, texels);
            let c = pollster::block_on(pool.read_counters(&gpu)).unwrap();
            assert_eq!((c.gave_up, c.overflowed), (0, 0), "{texels} texels, round {round}");
            assert_eq!(
                stored_ids(&gpu, &pool),
                all,
                "{texels} texels, round {round}: each id exactly once"
            );
            assert_eq!(c.entries(0), appends as u64, "census formula");
            assert_eq!(c.requested_pages, c.taken_pages[0]);
            eprintln!(
                "{texels} texels: {} pages taken, {} lost to races",
                c.taken_pages[0], c.lost_pages[0]
            );
        }
    }
}

#[test]
fn a_full_pool_drops_and_counts_but_never_writes_past_its_end() {
    let gpu = common::gpu();
    let (appends, capacity, guard) = (20_000u32, 1000u32, 64u32);
    let mut pool = Pool::new(&gpu, 256, capacity, guard).unwrap();
    let appender = Appender::new(&gpu, &pool);
    appender.run(&gpu, &pool, appends, 256);
    let c = pollster::block_on(pool.read_counters(&gpu)).unwrap();
    assert!(c.overflowed > 0);
    assert_eq!(c.gave_up, 0);
    let ids = stored_ids(&gpu, &pool);
    assert_eq!(
        ids.len() as u64 + c.overflowed,
        appends as u64,
        "every append is stored or counted"
    );
    assert!(ids.windows(2).all(|w| w[0] < w[1]), "no id twice");
    assert!(c.requested_pages > capacity as u64);
    let back = pool.read_back(&gpu).unwrap();
    let past_end = &back.entries[(capacity as u64 * pool::PAGE_BYTES / 4) as usize..];
    assert_eq!(past_end.len() as u64, guard as u64 * pool::PAGE_BYTES / 4);
    assert!(
        past_end.iter().all(|&w| w == GUARD_WORD),
        "the guard pages past the capacity are untouched"
    );
    // Grown to what was asked, the same work fits.
    pool.resize(&gpu, c.requested_pages as u32).unwrap();
    appender.run(&gpu, &pool, appends, 256);
    let c = pollster::block_on(pool.read_counters(&gpu)).unwrap();
    assert_eq!(c.overflowed, 0);
    assert_eq!(stored_ids(&gpu, &pool), (0..appends).collect::<Vec<_>>());
}

/// The packed layout's count and fill from a compute shader, where lavapipe's invocations do
/// race on one texel: every entry lands exactly once in its texel's range, and the sort
/// orders each range by depth (lists of 64, 256 and 2048 entries: the short, the long sorted
/// by one invocation on CPUs, the long sorted by a workgroup).
const PACKED_KERNEL: &str = r#"
struct Job { appends: u32, texels: u32 }
@group(0) @binding(0) var<uniform> job: Job;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x + id.y * 65535u * 64u;
    if i >= job.appends {
        return;
    }
    // Depths in no order (a multiplicative hash), a few of them equal.
    let depth = f32((i * 2654435761u) >> 20u);
    store_fragment(i % job.texels, 0u, make_entry(vec3<f32>(0.0), depth, entry_surface(0.0, vec3<f32>(0.0), i)));
}
"#;

#[test]
fn packed_fill_places_every_entry_once_under_contention() {
    use srrt::render::representation::packed::{LongSort, PackedLists};
    use srrt::render::scene_gpu::Geometry;
    let gpu = common::gpu();
    let appends = 1u32 << 18;
    // With moving lists (selective refresh): a second job appended after the first one's
    // entries, the storage grown keeping them.
    for (long_sort, moving) in [
        (LongSort::Invocation, false),
        (LongSort::Workgroup, false),
        (LongSort::Invocation, true),
    ] {
        let mut lists = PackedLists::new(&gpu, 4096, long_sort, moving, None).unwrap();
        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("packed contention"),
            source: wgpu::ShaderSource::Wgsl(format!("{}\n{PACKED_KERNEL}", lists.wgsl()).into()),
        });
        let job_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[srrt::gpu::layout::uniform(0, wgpu::ShaderStages::COMPUTE)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &[Some(&job_layout), Some(&lists.layout)],
            immediate_size: 0,
        });
        let pipeline = |fill: f64| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("packed contention"),
                layout: Some(&layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[("FILL", fill)],
                    ..Default::default()
                },
                cache: None,
            })
        };
        let (count, fill) = (pipeline(0.0), pipeline(1.0));
        for texels in [4096u32, 1024, 128] {
            let job = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: None,
                contents: bytemuck::cast_slice(&[appends, texels, 0, 0]),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let job_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &job_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: job.as_entire_binding(),
                }],
            });
            let run = |enc: &mut wgpu::CommandEncoder,
                       pipeline: &wgpu::ComputePipeline,
                       lists: &PackedLists,
                       geometry: Geometry| {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &job_group, &[]);
                pass.set_bind_group(1, lists.group(geometry), &[]);
                let groups = appends.div_ceil(64);
                pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
            };
            let jobs: &[Geometry] = if moving {
                &[Geometry::Static, Geometry::Moving]
            } else {
                &[Geometry::All]
            };
            for (k, &geometry) in jobs.iter().enumerate() {
                let mut enc = device.create_command_encoder(&Default::default());
                lists.record_clear(&mut enc, geometry);
                run(&mut enc, &count, &lists, geometry);
                lists.record_scan(&mut enc, geometry);
                gpu.queue.submit([enc.finish()]);
                let total = (k as u64 + 1) * appends as u64;
                assert_eq!(
                    pollster::block_on(lists.reserve_counted(&gpu, &[geometry])).unwrap(),
                    total
                );
                let mut enc = device.create_command_encoder(&Default::default());
                run(&mut enc, &fill, &lists, geometry);
                lists.record_sort(&mut enc, geometry);
                gpu.queue.submit([enc.finish()]);
            }
            let c = pollster::block_on(lists.read_counters(&gpu)).unwrap();
            assert_eq!(c.overflowed, 0, "{texels} texels");
            assert_eq!(c.entries, [jobs.len() as u64 * appends as u64, 0, 0]);
            let back = lists.read_back(&gpu).unwrap();
            for t in 0..texels as usize {
                let list = back.list(t);
                // Each job's entries apart (the static ones first), each sorted.
                let per_job = list.len() / jobs.len();
                for (j, part) in list.chunks(per_job.max(1)).enumerate() {
                    assert!(
                        part.windows(2).all(|w| w[0].depth <= w[1].depth),
                        "{long_sort:?}, {texels} texels: texel {t} sorted (job {j})"
                    );
                    let mut ids: Vec<u32> = part.iter().map(|e| e.triangle_id).collect();
                    ids.sort_unstable();
                    let expected: Vec<u32> = (t as u32..appends).step_by(texels as usize).collect();
                    assert_eq!(
                        ids, expected,
                        "{long_sort:?}, {texels} texels: texel {t} holds job {j}'s ids once"
                    );
                }
            }
        }
    }
}
