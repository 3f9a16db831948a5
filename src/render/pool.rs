//! The growable GPU pool of A-buffer pages (`pool.wgsl`): heads for the three projections, page
//! links, entry storage split into chunks of at most one storage binding each, and counters.
//! The pool grows between frames from the pages the last frame *requested* (overflow included),
//! as the paper grows its pool from the previous frame's excess.

use crate::gpu::{Gpu, layout};
use anyhow::{Result, bail};
use bytemuck::{Pod, Zeroable};

pub const WGSL: &str = concat!(include_str!("pool_params.wgsl"), "\n", include_str!("pool.wgsl"));
/// Read-only access for the passes that search the lists (`pool_read.wgsl`).
pub const READ_WGSL: &str = concat!(include_str!("pool_params.wgsl"), "\n", include_str!("pool_read.wgsl"));
/// Entry storage bindings in `pool.wgsl`.
pub const MAX_CHUNKS: usize = 16;
pub const PAGE_ENTRIES: u64 = 4;
/// Bytes of one entry: two vec4<u32> (the paper's two texels).
pub const ENTRY_BYTES: u64 = 32;
pub const PAGE_BYTES: u64 = PAGE_ENTRIES * ENTRY_BYTES;
const COUNTERS: usize = 20;
/// Fill pattern of guard pages (tests only: nothing may ever write there).
pub const GUARD_WORD: u32 = 0xdead_beef;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct PoolParams {
    capacity_pages: u32,
    chunk_pages: u32,
    texels_per_axis: u32,
    _pad: u32,
}

/// The pool's counters after a frame (see the slots in `pool.wgsl`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PoolCounters {
    /// Pages asked of the allocator, including those past the capacity.
    pub requested_pages: u64,
    /// Fragments dropped because the pool was full.
    pub overflowed: u64,
    /// Appends that hit the loop bound (must be 0).
    pub gave_up: u64,
    pub taken_pages: [u64; 3],
    /// Pages taken but never linked (lost a race): pure waste.
    pub lost_pages: [u64; 3],
    pub nonempty_texels: [u64; 3],
    pub head_fill: [u64; 3],
}

impl PoolCounters {
    /// Entries stored in axis `a`: every page behind a head is full.
    pub fn entries(&self, a: usize) -> u64 {
        let linked = self.taken_pages[a] - self.lost_pages[a];
        PAGE_ENTRIES * linked - (PAGE_ENTRIES * self.nonempty_texels[a] - self.head_fill[a])
    }
}

pub struct Pool {
    pub capacity_pages: u32,
    pub chunk_pages: u32,
    pub texels_per_axis: u32,
    guard_pages: u32,
    pub heads: wgpu::Buffer,
    pub next: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    pub chunks: Vec<wgpu::Buffer>,
    params: wgpu::Buffer,
    dummy: wgpu::Buffer,
    pub layout: wgpu::BindGroupLayout,
    group: Option<wgpu::BindGroup>,
    pub read_layout: wgpu::BindGroupLayout,
    read_group: Option<wgpu::BindGroup>,
    census: wgpu::ComputePipeline,
}

fn storage(label: &str, gpu: &Gpu, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl Pool {
    /// Group 1 of `pool.wgsl` (`read_only` false: with the counters) or `pool_read.wgsl`.
    fn make_layout(device: &wgpu::Device, read_only: bool) -> wgpu::BindGroupLayout {
        let stages = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let entry = |binding, ty| layout::buffer(binding, stages, ty);
        let storage = wgpu::BufferBindingType::Storage { read_only };
        let mut entries = vec![
            entry(0, wgpu::BufferBindingType::Uniform),
            entry(1, storage),
            entry(2, storage),
        ];
        if !read_only {
            entries.push(entry(3, storage));
        }
        entries.extend((0..MAX_CHUNKS as u32).map(|i| entry(4 + i, storage)));
        let label = if read_only { "pool (read)" } else { "pool" };
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        })
    }

    pub fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
        Self::make_layout(device, false)
    }

    /// The layout of `pool_read.wgsl`'s group 1, for pipelines made before any pool exists.
    pub fn read_layout_for(device: &wgpu::Device) -> wgpu::BindGroupLayout {
        Self::make_layout(device, true)
    }

    /// A pool for three projections of `texels_per_axis` heads with room for `capacity_pages`.
    /// `guard_pages` (tests) adds pages past the capacity, filled with [`GUARD_WORD`].
    pub fn new(gpu: &Gpu, texels_per_axis: u32, capacity_pages: u32, guard_pages: u32) -> Result<Pool> {
        let device = &gpu.device;
        let layout = Self::layout(device);
        let module = gpu.shader("pool.wgsl", &[WGSL]);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("pool census"),
            bind_group_layouts: &[None, Some(&layout)],
            immediate_size: 0,
        });
        let census = gpu.compute_pipeline(&pipeline_layout, &module, "census");
        let binding = gpu
            .limits
            .max_storage_buffer_binding_size
            .min(gpu.limits.max_buffer_size);
        let chunk_pages = (binding / PAGE_BYTES).min(1 << 28) as u32;
        let heads_bytes = 3 * texels_per_axis as u64 * 4;
        if heads_bytes > binding {
            bail!(
                "three {texels_per_axis}-texel A-buffers need {} MiB of heads in one binding; the adapter allows {} MiB",
                heads_bytes >> 20,
                binding >> 20
            );
        }
        let mut pool = Pool {
            capacity_pages: 0,
            chunk_pages,
            texels_per_axis,
            guard_pages,
            heads: storage("pool heads", gpu, heads_bytes),
            next: storage("pool links", gpu, 16),
            counters: storage("pool counters", gpu, COUNTERS as u64 * 4),
            chunks: Vec::new(),
            params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pool params"),
                size: std::mem::size_of::<PoolParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            dummy: storage("pool unused chunk", gpu, 16),
            group: None,
            read_layout: Self::make_layout(device, true),
            read_group: None,
            layout,
            census,
        };
        pool.resize(gpu, capacity_pages)?;
        Ok(pool)
    }

    /// The most pages this adapter's bindings can hold.
    pub fn max_pages(&self) -> u64 {
        (self.chunk_pages as u64 * MAX_CHUNKS as u64).min((1 << 29) - 1)
    }

    /// Reallocates the entry storage for `capacity_pages` (its contents are not kept: the pool is
    /// rebuilt every frame).
    pub fn resize(&mut self, gpu: &Gpu, capacity_pages: u32) -> Result<()> {
        let capacity_pages = capacity_pages.max(1);
        if capacity_pages as u64 > self.max_pages() {
            bail!(
                "the A-buffers need {} MiB of pages, more than the {} MiB that {} bindings of this adapter hold; \
                 lower --abuffer",
                (capacity_pages as u64 * PAGE_BYTES) >> 20,
                (self.max_pages() * PAGE_BYTES) >> 20,
                MAX_CHUNKS
            );
        }
        let links_bytes = (capacity_pages as u64 + 1) * 4;
        if links_bytes > gpu.limits.max_storage_buffer_binding_size {
            bail!("{capacity_pages} pages need more page links than one binding holds");
        }
        let total = capacity_pages as u64 + self.guard_pages as u64;
        let chunk = self.chunk_pages as u64;
        self.chunks = (0..total.div_ceil(chunk))
            .map(|i| {
                let pages = (total - i * chunk).min(chunk);
                let buffer = storage("pool entries", gpu, pages * PAGE_BYTES);
                if self.guard_pages > 0 {
                    let words = vec![GUARD_WORD; (pages * PAGE_BYTES / 4) as usize];
                    gpu.queue.write_buffer(&buffer, 0, bytemuck::cast_slice(&words));
                }
                buffer
            })
            .collect();
        self.next = storage("pool links", gpu, links_bytes);
        self.capacity_pages = capacity_pages;
        let params = PoolParams {
            capacity_pages,
            chunk_pages: self.chunk_pages,
            texels_per_axis: self.texels_per_axis,
            _pad: 0,
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: self.params.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: self.heads.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: self.next.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: self.counters.as_entire_binding(),
            },
        ];
        for i in 0..MAX_CHUNKS {
            let buffer = self.chunks.get(i).unwrap_or(&self.dummy);
            entries.push(wgpu::BindGroupEntry {
                binding: 4 + i as u32,
                resource: buffer.as_entire_binding(),
            });
        }
        self.group = Some(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pool"),
            layout: &self.layout,
            entries: &entries,
        }));
        entries.remove(3); // the counters
        self.read_group = Some(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pool (read)"),
            layout: &self.read_layout,
            entries: &entries,
        }));
        Ok(())
    }

    /// Bind group 1 of `pool_read.wgsl`.
    pub fn read_group(&self) -> &wgpu::BindGroup {
        self.read_group.as_ref().expect("set by resize() in new()")
    }

    /// Bind group 1 of `pool.wgsl`.
    pub fn group(&self) -> &wgpu::BindGroup {
        self.group.as_ref().expect("set by resize() in new()")
    }

    /// Bytes of entry storage the pool holds (its capacity, not what a frame used).
    pub fn capacity_bytes(&self) -> u64 {
        self.capacity_pages as u64 * PAGE_BYTES
    }

    /// Empties every list for a new frame (links and entries need no clearing).
    pub fn record_clear(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.clear_buffer(&self.heads, 0, None);
        encoder.clear_buffer(&self.counters, 0, None);
    }

    pub fn record_census(&self, encoder: &mut wgpu::CommandEncoder) {
        let groups = (3 * self.texels_per_axis as u64).div_ceil(256) as u32;
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&self.census);
        pass.set_bind_group(1, self.group(), &[]);
        pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
    }

    pub fn read_counters(&self, gpu: &Gpu) -> Result<PoolCounters> {
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&gpu.read_buffer(&self.counters, 0, COUNTERS as u64 * 4)?);
        let axes = |base: usize| [0, 1, 2].map(|a| words[base + a] as u64);
        Ok(PoolCounters {
            requested_pages: words[0] as u64,
            overflowed: words[1] as u64,
            gave_up: words[2] as u64,
            taken_pages: axes(4),
            lost_pages: axes(8),
            nonempty_texels: axes(12),
            head_fill: axes(16),
        })
    }

    /// Everything, for tests and debug images.
    pub fn read_back(&self, gpu: &Gpu) -> Result<PoolReadback> {
        let words = |b: &wgpu::Buffer| -> Result<Vec<u32>> {
            Ok(bytemuck::pod_collect_to_vec(&gpu.read_buffer(b, 0, b.size())?))
        };
        let mut entries = Vec::new();
        for c in &self.chunks {
            entries.extend(words(c)?);
        }
        Ok(PoolReadback {
            texels_per_axis: self.texels_per_axis,
            capacity_pages: self.capacity_pages,
            heads: words(&self.heads)?,
            next: words(&self.next)?,
            entries,
        })
    }
}

/// One stored fragment, decoded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    pub diffuse: [f32; 3],
    pub depth: f32,
    pub reflectivity: f32,
    pub normal: [f32; 3],
    pub triangle_id: u32,
}

/// The pool's contents on the CPU.
pub struct PoolReadback {
    pub texels_per_axis: u32,
    pub capacity_pages: u32,
    pub heads: Vec<u32>,
    pub next: Vec<u32>,
    /// 8 words per entry, pages in order from page 1.
    pub entries: Vec<u32>,
}

impl PoolReadback {
    pub fn entry(&self, page: u32, slot: u32) -> Entry {
        let i = (((page - 1) as usize) * PAGE_ENTRIES as usize + slot as usize) * 8;
        let w = &self.entries[i..i + 8];
        let f = |k: usize| f32::from_bits(w[k]);
        let (ny, nz) = (f(5), f(6));
        let nx = (1.0 - ny * ny - nz * nz).max(0.0).sqrt();
        // Equation 1: the sign bit of the reflectivity carries sign(normal.x).
        let negative = w[4] >> 31 == 1;
        Entry {
            diffuse: [f(0), f(1), f(2)],
            depth: f(3),
            reflectivity: f32::from_bits(w[4] & 0x7fff_ffff),
            normal: [if negative { -nx } else { nx }, ny, nz],
            triangle_id: w[7],
        }
    }

    /// Walks the list of head `texel`: its entries and the pages it visits.
    pub fn list(&self, texel: usize) -> (Vec<Entry>, Vec<u32>) {
        let (mut entries, mut pages) = (Vec::new(), Vec::new());
        let head = self.heads[texel];
        let (mut page, mut fill) = (head >> 3, head & 7);
        while page != 0 && pages.len() <= self.capacity_pages as usize {
            pages.push(page);
            for slot in 0..fill {
                entries.push(self.entry(page, slot));
            }
            page = self.next[page as usize];
            fill = PAGE_ENTRIES as u32;
        }
        (entries, pages)
    }
}
