//! The growable GPU pool of A-buffer pages (`pool.wgsl`): heads for the three projections, page
//! links, entry storage split into chunks of at most one storage binding each, and counters.
//! The pool grows between frames from the pages the last frame *requested* (overflow included),
//! as the paper grows its pool from the previous frame's excess.

use super::entries::{self, EntryFormat, EntryStore};
use crate::gpu::{Gpu, layout};
use anyhow::{Result, bail};
use bytemuck::{Pod, Zeroable};

pub use super::entries::{Entry, GUARD_WORD};

pub const PAGE_ENTRIES: u64 = 4;
/// The pool stores the paper's entry (Figure 2).
pub const ENTRY_FORMAT: EntryFormat = EntryFormat::Full;
pub const PAGE_BYTES: u64 = PAGE_ENTRIES * ENTRY_FORMAT.bytes();
const COUNTERS: usize = 20;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct PoolParams {
    capacity_pages: u32,
    texels_per_axis: u32,
    _pad: [u32; 2],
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
    pub texels_per_axis: u32,
    guard_pages: u32,
    pub heads: wgpu::Buffer,
    pub next: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    pub entries: EntryStore,
    params: wgpu::Buffer,
    pub layout: wgpu::BindGroupLayout,
    group: Option<wgpu::BindGroup>,
    pub read_layout: wgpu::BindGroupLayout,
    read_group: Option<wgpu::BindGroup>,
    census: wgpu::ComputePipeline,
    /// Selective refresh: the heads and counters after the static build, restored before each
    /// moving build appends (new pages come after the static ones; a static page's free slots
    /// are reused).
    kept: Option<[wgpu::Buffer; 2]>,
}

impl Pool {
    /// Group 1 of [`Pool::wgsl`] (`read_only` false: with the counters) or of
    /// [`Pool::read_wgsl`].
    fn make_layout(device: &wgpu::Device, entries_store: &EntryStore, read_only: bool) -> wgpu::BindGroupLayout {
        let stages = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let entry = |binding, ty| layout::buffer(binding, stages, ty);
        let storage = wgpu::BufferBindingType::Storage { read_only };
        let mut entries = vec![
            layout::sized::<PoolParams>(entry(0, wgpu::BufferBindingType::Uniform)),
            entry(1, storage),
            entry(2, storage),
        ];
        if !read_only {
            entries.push(entry(3, storage));
        }
        entries.extend(entries_store.layout_entries(stages, read_only));
        let label = if read_only { "pool (read)" } else { "pool" };
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        })
    }

    /// The appends (`pool.wgsl`, group 1) over `entries`.
    fn appends_wgsl(entries: &EntryStore) -> String {
        [
            ENTRY_FORMAT.wgsl(),
            include_str!("pool_params.wgsl"),
            &entries.wgsl(1, false),
            include_str!("pool.wgsl"),
        ]
        .join("\n")
    }

    /// The appends (`pool.wgsl`, group 1) with this pool's entry storage.
    pub fn wgsl(&self) -> String {
        Self::appends_wgsl(&self.entries)
    }

    /// Read access for the searches (`pool_read.wgsl`, group 1).
    pub fn read_wgsl(&self) -> String {
        [
            ENTRY_FORMAT.wgsl(),
            include_str!("pool_params.wgsl"),
            &self.entries.wgsl(1, true),
            include_str!("pool_read.wgsl"),
        ]
        .join("\n")
    }

    /// A pool for three projections of `texels_per_axis` heads with room for `capacity_pages`.
    /// `guard_pages` (tests) adds pages past the capacity, filled with [`GUARD_WORD`].
    pub fn new(gpu: &Gpu, texels_per_axis: u32, capacity_pages: u32, guard_pages: u32) -> Result<Pool> {
        let device = &gpu.device;
        let binding = gpu
            .limits
            .max_storage_buffer_binding_size
            .min(gpu.limits.max_buffer_size);
        let heads_bytes = 3 * texels_per_axis as u64 * 4;
        if heads_bytes > binding {
            bail!(
                "three {texels_per_axis}-texel A-buffers need {} MiB of heads in one binding; the adapter allows {} MiB",
                heads_bytes >> 20,
                binding >> 20
            );
        }
        let entries = EntryStore::new(gpu, ENTRY_FORMAT, None)?;
        let layout = Self::make_layout(device, &entries, false);
        let read_layout = Self::make_layout(device, &entries, true);
        let module = gpu.shader("pool.wgsl", &[&Self::appends_wgsl(&entries)]);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("pool census"),
            bind_group_layouts: &[None, Some(&layout)],
            immediate_size: 0,
        });
        let census = gpu.compute_pipeline(&pipeline_layout, &module, "census");
        let mut pool = Pool {
            capacity_pages: 0,
            texels_per_axis,
            guard_pages,
            heads: entries::storage_buffer(gpu, "pool heads", heads_bytes),
            next: entries::storage_buffer(gpu, "pool links", 16),
            counters: entries::storage_buffer(gpu, "pool counters", COUNTERS as u64 * 4),
            entries,
            params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pool params"),
                size: std::mem::size_of::<PoolParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            group: None,
            read_layout,
            read_group: None,
            layout,
            census,
            kept: None,
        };
        pool.resize(gpu, capacity_pages)?;
        Ok(pool)
    }

    /// The most pages this adapter's bindings can hold (a head packs the page in 29 bits).
    pub fn max_pages(&self) -> u64 {
        (self.entries.max_entries() / PAGE_ENTRIES).min((1 << 29) - 1)
    }

    /// Reallocates the entry storage for `capacity_pages` (its contents are not kept: the pool is
    /// rebuilt every frame).
    pub fn resize(&mut self, gpu: &Gpu, capacity_pages: u32) -> Result<()> {
        let capacity_pages = capacity_pages.max(1);
        if capacity_pages as u64 > self.max_pages() {
            bail!(
                "the A-buffers need {} MiB of pages, more than the {} MiB that this adapter's bindings hold; \
                 lower --abuffer",
                (capacity_pages as u64 * PAGE_BYTES) >> 20,
                (self.max_pages() * PAGE_BYTES) >> 20,
            );
        }
        let links_bytes = (capacity_pages as u64 + 1) * 4;
        if links_bytes > gpu.limits.max_storage_buffer_binding_size {
            bail!("{capacity_pages} pages need more page links than one binding holds");
        }
        self.entries.resize(
            gpu,
            capacity_pages as u64 * PAGE_ENTRIES,
            self.guard_pages as u64 * PAGE_ENTRIES,
        )?;
        self.next = entries::storage_buffer(gpu, "pool links", links_bytes);
        self.capacity_pages = capacity_pages;
        let params = PoolParams {
            capacity_pages,
            texels_per_axis: self.texels_per_axis,
            _pad: [0; 2],
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let mut bound = vec![
            entries::bind(0, &self.params),
            entries::bind(1, &self.heads),
            entries::bind(2, &self.next),
            entries::bind(3, &self.counters),
        ];
        bound.extend(self.entries.bind_entries());
        self.group = Some(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pool"),
            layout: &self.layout,
            entries: &bound,
        }));
        bound.remove(3); // the counters
        self.read_group = Some(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pool (read)"),
            layout: &self.read_layout,
            entries: &bound,
        }));
        Ok(())
    }

    /// Bind group 1 of [`Pool::read_wgsl`].
    pub fn read_group(&self) -> &wgpu::BindGroup {
        self.read_group.as_ref().expect("set by resize() in new()")
    }

    /// Bind group 1 of [`Pool::wgsl`].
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

    /// Selective refresh: room to keep the static build's lists.
    pub fn keep_static(&mut self, gpu: &Gpu) {
        self.kept = Some([
            entries::storage_buffer(gpu, "static pool heads", self.heads.size()),
            entries::storage_buffer(gpu, "static pool counters", self.counters.size()),
        ]);
    }

    /// After the static build: keeps its heads and counters (before the census adds to them).
    pub fn record_keep(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some([heads, counters]) = &self.kept {
            encoder.copy_buffer_to_buffer(&self.heads, 0, heads, 0, heads.size());
            encoder.copy_buffer_to_buffer(&self.counters, 0, counters, 0, counters.size());
        }
    }

    /// Before a moving build: the lists as the static build left them.
    pub fn record_restore(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some([heads, counters]) = &self.kept {
            encoder.copy_buffer_to_buffer(heads, 0, &self.heads, 0, heads.size());
            encoder.copy_buffer_to_buffer(counters, 0, &self.counters, 0, counters.size());
        }
    }

    /// Bytes kept for selective refresh.
    pub fn kept_bytes(&self) -> u64 {
        self.kept.as_ref().map_or(0, |k| k.iter().map(|b| b.size()).sum())
    }

    pub fn record_census(&self, encoder: &mut wgpu::CommandEncoder) {
        let groups = (3 * self.texels_per_axis as u64).div_ceil(256) as u32;
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&self.census);
        pass.set_bind_group(1, self.group(), &[]);
        pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
    }

    pub async fn read_counters(&self, gpu: &Gpu) -> Result<PoolCounters> {
        let words: Vec<u32> =
            bytemuck::pod_collect_to_vec(&gpu.read_buffer_async(&self.counters, 0, COUNTERS as u64 * 4).await?);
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

    #[cfg(not(target_arch = "wasm32"))]
    /// Everything, for tests and debug images.
    pub fn read_back(&self, gpu: &Gpu) -> Result<PoolReadback> {
        let words = |b: &wgpu::Buffer| -> Result<Vec<u32>> {
            Ok(bytemuck::pod_collect_to_vec(&gpu.read_buffer(b, 0, b.size())?))
        };
        Ok(PoolReadback {
            texels_per_axis: self.texels_per_axis,
            capacity_pages: self.capacity_pages,
            heads: words(&self.heads)?,
            next: words(&self.next)?,
            entries: self.entries.read_words(gpu)?,
        })
    }
}

/// The pool's contents on the CPU.
pub struct PoolReadback {
    pub texels_per_axis: u32,
    pub capacity_pages: u32,
    pub heads: Vec<u32>,
    pub next: Vec<u32>,
    /// The entries' words ([`ENTRY_FORMAT`]), pages in order from page 1.
    pub entries: Vec<u32>,
}

impl PoolReadback {
    /// The lists walked into the packed form (in list order).
    pub fn to_packed(&self) -> super::packed::AbufferReadback {
        let mut offsets = vec![0u32];
        let mut entries = Vec::new();
        for texel in 0..3 * self.texels_per_axis as usize {
            entries.extend(self.list(texel).0);
            offsets.push(entries.len() as u32);
        }
        super::packed::AbufferReadback {
            texels_per_axis: self.texels_per_axis,
            offsets,
            entries,
        }
    }

    pub fn entry(&self, page: u32, slot: u32) -> Entry {
        let i = (page as usize - 1) * PAGE_ENTRIES as usize + slot as usize;
        let n = ENTRY_FORMAT.words();
        Entry::from_words(ENTRY_FORMAT, &self.entries[i * n..(i + 1) * n])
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
