//! The packed A-buffers (`packed.wgsl`): the paged lists' entries stored contiguously per
//! texel and sorted by depth — count, scan, fill, sort, index. The entry storage is sized exactly
//! from the count: nothing is lost to races and nothing is wasted, and a search reads only
//! the entries in its depth window (binary search, `packed_search.wgsl`).
//! With selective refresh a second set of lists holds the moving meshes' entries, stored
//! after the kept static ones and rebuilt each frame; a search reads both.

use super::entries::{self, Entry, EntryFormat, EntryStore};
use crate::gpu::{Gpu, layout};
use crate::render::scene_gpu::Geometry;
use anyhow::{Result, bail};
use bytemuck::{Pod, Zeroable};

/// Counter words: `[overflowed, texels of two or more entries (the scan's count), short and
/// long lists queued for the sort, entries before axis 0, 1, 2, total, the index's words after
/// its masks (the scan's count), those taken]` (`packed.wgsl`).
const COUNTERS: u64 = 10;
const QUEUE_NEEDED: usize = 1;
const TOTAL: usize = 7;
const LIST_WORDS: usize = 8;
/// Texels per block of the lists' index and of the scan (`INDEX_BLOCK` in `packed.wgsl`): one
/// invocation's share of the passes over the texels.
const INDEX_BLOCK: u64 = 32;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(in crate::render) struct PackedParams {
    capacity: u32,
    texels: u32,
    blocks: u32,
    /// Where the set's entries start (the moving set's: after the static ones).
    base: u32,
    /// The box (A-buffer texels x, y, z; inclusive) whose texels the index holds: the whole
    /// A-buffers, or the moving meshes' box now ([`PackedLists::set_moving_region`]).
    index_min: [u32; 3],
    /// M.
    side: u32,
    index_max: [u32; 3],
    _pad: u32,
}

/// The packed layout's counters after a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PackedCounters {
    /// Entries per axis.
    pub entries: [u64; 3],
    /// Fragments that found the storage full (0: the frame sizes it from the count first).
    pub overflowed: u64,
}

/// One set of per-texel lists over the entry store: counts, offsets and what the scan and the
/// sort need, and the index the trace reads. The scene's (or the static meshes') set, and with
/// selective refresh the moving meshes' set.
struct ListSet {
    /// 3·M² + 1 words: texel t's count in word t + 1, then its start, then (after the fill) its
    /// end: texel t holds entries `offsets[t] .. offsets[t + 1]`. The build's: a kept set lets
    /// it go ([`PackedLists::release_build_buffers`]).
    offsets: wgpu::Buffer,
    /// The lists' index (`list_index` in `packed.wgsl`), made from the offsets after the sort:
    /// what the trace reads.
    index: wgpu::Buffer,
    block_sums: wgpu::Buffer,
    /// The texels of two or more entries, for the sort (as long as the scan counts them).
    sort_queue: wgpu::Buffer,
    counters: wgpu::Buffer,
    params: wgpu::Buffer,
    /// `PackedParams::index_min`, `index_max`.
    index_box: [[u32; 3]; 2],
    group: Option<wgpu::BindGroup>,
}

impl ListSet {
    fn new(gpu: &Gpu, side: u32, label: &str) -> ListSet {
        let texels = 3 * side as u64 * side as u64;
        let buffer = |what: &str, bytes| entries::storage_buffer(gpu, &format!("{label} {what}"), bytes);
        ListSet {
            offsets: buffer("offsets", (texels + 1) * 4),
            // Sized to what the scan counts (`reserve_counted`).
            index: buffer("index", 0),
            // Per block: its total, its texels to sort, its index words.
            block_sums: buffer("scan blocks", texels.div_ceil(INDEX_BLOCK) * 3 * 4),
            // Grown to what the scan counts (`reserve_counted`).
            sort_queue: buffer("sort queue", 0),
            counters: buffer("counters", COUNTERS * 4),
            params: gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(&format!("{label} params")),
                size: std::mem::size_of::<PackedParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            index_box: [[0; 3], [side - 1; 3]],
            group: None,
        }
    }

    fn group(&self) -> &wgpu::BindGroup {
        self.group.as_ref().expect("set by resize() in new()")
    }

    fn bytes(&self) -> u64 {
        self.offsets.size() + self.sort_queue.size() + self.index.size()
    }

    /// The index's words for `list_words` after the masks.
    fn index_bytes(texels: u64, list_words: u64) -> u64 {
        (2 * texels.div_ceil(INDEX_BLOCK) + list_words) * 4
    }
}

pub struct PackedLists {
    pub texels_per_axis: u32,
    /// The longest list one workgroup sorts (`LONG_KEYS`).
    long_keys: u32,
    /// The scene's lists, or the static meshes' (kept).
    lists: ListSet,
    /// Selective refresh: the moving meshes' lists, rebuilt each frame.
    moving: Option<Box<ListSet>>,
    /// The sort's indirect arguments.
    sort_args: wgpu::Buffer,
    sort_args_group: wgpu::BindGroup,
    pub entries: EntryStore,
    pub layout: wgpu::BindGroupLayout,
    pub read_layout: wgpu::BindGroupLayout,
    read_group: Option<wgpu::BindGroup>,
    scan_blocks: wgpu::ComputePipeline,
    scan_block_sums: wgpu::ComputePipeline,
    scan_add: wgpu::ComputePipeline,
    prepare_sort: wgpu::ComputePipeline,
    sort: wgpu::ComputePipeline,
    sort_long: wgpu::ComputePipeline,
    sort_long_serial: wgpu::ComputePipeline,
    index_lists: wgpu::ComputePipeline,
    long_sort: LongSort,
}

/// How lists of more than 64 entries are sorted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LongSort {
    /// One workgroup per list, a bitonic network in workgroup memory (for GPUs).
    Workgroup,
    /// One invocation per list of up to 256 entries, a workgroup per longer one (for CPUs,
    /// where barriers cost more than the sort).
    Invocation,
}

impl LongSort {
    /// What suits the adapter: one invocation per list on a CPU, a workgroup elsewhere.
    pub fn for_adapter(gpu: &Gpu) -> LongSort {
        match gpu.info.device_type {
            wgpu::DeviceType::Cpu => LongSort::Invocation,
            _ => LongSort::Workgroup,
        }
    }
}

/// Workgroups for `n` invocations of 256 (x up to 65535, then y).
fn groups_for(n: u64) -> (u32, u32) {
    let groups = n.div_ceil(256);
    (groups.min(65535) as u32, groups.div_ceil(65535) as u32)
}

impl PackedLists {
    fn make_layout(device: &wgpu::Device, entries_store: &EntryStore, read_only: bool) -> wgpu::BindGroupLayout {
        let stages = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let storage = wgpu::BufferBindingType::Storage { read_only };
        let mut entries = vec![
            layout::sized::<PackedParams>(layout::buffer(0, stages, wgpu::BufferBindingType::Uniform)),
            layout::buffer(2, stages, storage),
        ];
        if read_only {
            // The moving meshes' offsets (selective refresh; else unused).
            entries.push(layout::buffer(3, stages, storage));
        } else {
            entries.push(layout::buffer(3, stages, storage));
            // The scan's block sums, the sort queue and the index: compute only, so that the
            // A-buffer pass's fragment stage does not count them against its storage bindings.
            for binding in [20, 21, 22] {
                entries.push(layout::buffer(binding, wgpu::ShaderStages::COMPUTE, storage));
            }
        }
        entries.extend(entries_store.layout_entries(stages, read_only));
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(if read_only { "packed (read)" } else { "packed" }),
            entries: &entries,
        })
    }

    fn build_wgsl(entries: &EntryStore, long_keys: u32) -> String {
        [
            entries.format.wgsl(),
            &entries.wgsl(1, false),
            &format!("const LONG_KEYS: u32 = {long_keys}u;"),
            include_str!("packed.wgsl"),
        ]
        .join("\n")
    }

    /// The count and fill stores and the scan and sort kernels (group 1), for the A-buffer pass.
    pub fn wgsl(&self) -> String {
        Self::build_wgsl(&self.entries, self.long_keys)
    }

    /// Read access for the searches (`packed_read.wgsl`, group 1).
    pub fn read_wgsl(&self) -> String {
        [
            self.entries.format.wgsl(),
            &self.entries.wgsl(1, true),
            &format!("const MOVING_LISTS: bool = {};", self.moving.is_some()),
            &format!("const INDEX_BLOCKS: u32 = {}u;", self.texels().div_ceil(INDEX_BLOCK)),
            include_str!("packed_read.wgsl"),
        ]
        .join("\n")
    }

    /// `long_sort`: how lists of more than 64 entries are sorted; `moving`: a second set of
    /// lists for the moving meshes (selective refresh).
    /// `expected_entries`: the most entries a frame stores, if known (the chunks it needs are
    /// all the store declares).
    pub fn new(
        gpu: &Gpu,
        texels_per_axis: u32,
        long_sort: LongSort,
        moving: bool,
        expected_entries: Option<u64>,
    ) -> Result<PackedLists> {
        let device = &gpu.device;
        let texels = 3 * texels_per_axis as u64;
        let side = texels_per_axis.isqrt();
        let binding = gpu.limits.max_storage_buffer_binding_size;
        // The offsets, and the index at most (every texel holding entries).
        let most = ListSet::index_bytes(texels, texels + texels.div_ceil(INDEX_BLOCK)).max((texels + 1) * 4);
        if most > binding || texels + 1 > u32::MAX as u64 {
            bail!(
                "three {texels_per_axis}-texel A-buffers need up to {} MiB of offsets in one binding; the adapter allows {} MiB",
                most >> 20,
                binding >> 20
            );
        }
        let entries = EntryStore::new(gpu, EntryFormat::Lean, expected_entries)?;
        let layout = Self::make_layout(device, &entries, false);
        let read_layout = Self::make_layout(device, &entries, true);
        // The longest list one workgroup sorts: as many 8-byte keys as its memory holds (less a
        // little for the list's bounds), a power of two from 256 to 4096.
        let shared = gpu.limits.max_compute_workgroup_storage_size.saturating_sub(64) / 8;
        let long_keys = 1 << shared.clamp(256, 4096).ilog2();
        let module = gpu.shader("packed.wgsl", &[&Self::build_wgsl(&entries, long_keys)]);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("packed"),
            bind_group_layouts: &[None, Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| gpu.compute_pipeline(&pipeline_layout, &module, entry);
        let args_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("packed sort dispatch"),
            entries: &[layout::storage(0, wgpu::ShaderStages::COMPUTE, false)],
        });
        let sort_args = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("packed sort dispatch"),
            size: 48,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT,
            mapped_at_creation: false,
        });
        let sort_args_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("packed sort dispatch"),
            layout: &args_layout,
            entries: &[entries::bind(0, &sort_args)],
        });
        let prepare_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("packed sort dispatch"),
            bind_group_layouts: &[None, Some(&layout), Some(&args_layout)],
            immediate_size: 0,
        });
        let mut lists = PackedLists {
            texels_per_axis,
            long_keys,
            lists: ListSet::new(gpu, side, "packed"),
            moving: moving.then(|| Box::new(ListSet::new(gpu, side, "packed moving"))),
            sort_args,
            sort_args_group,
            entries,
            read_layout,
            layout,
            read_group: None,
            scan_blocks: pipeline("scan_blocks"),
            scan_block_sums: pipeline("scan_block_sums"),
            scan_add: pipeline("scan_add"),
            prepare_sort: gpu.compute_pipeline(&prepare_layout, &module, "prepare_sort"),
            sort: pipeline("sort_texels"),
            // On CPUs one invocation sorts what it can (up to 256 entries), a workgroup the rest.
            sort_long: gpu.compute_pipeline_with(
                &pipeline_layout,
                &module,
                "sort_long",
                &[(
                    "WORKGROUP_FROM",
                    match long_sort {
                        LongSort::Workgroup => 65.0,
                        LongSort::Invocation => 257.0,
                    },
                )],
            ),
            sort_long_serial: pipeline("sort_long_serial"),
            index_lists: pipeline("index_lists"),
            long_sort,
        };
        lists.resize(gpu, 0)?;
        Ok(lists)
    }

    /// M (the A-buffers are M × M).
    fn side(&self) -> u32 {
        self.texels_per_axis.isqrt()
    }

    fn texels(&self) -> u64 {
        3 * self.texels_per_axis as u64
    }

    /// Room for exactly `capacity` entries (the contents are not kept); binds the storage anew.
    fn resize(&mut self, gpu: &Gpu, capacity: u64) -> Result<()> {
        self.entries.resize(gpu, capacity, 0)?;
        self.bind(gpu);
        Ok(())
    }

    /// Binds the storage (after it changed) to every group.
    fn bind(&mut self, gpu: &Gpu) {
        let capacity = self.entries.capacity;
        let texels = self.texels();
        let moving_index = &self.moving.as_deref().unwrap_or(&self.lists).index;
        let mut read = vec![
            entries::bind(0, &self.lists.params),
            entries::bind(2, &self.lists.index),
            entries::bind(3, moving_index),
        ];
        read.extend(self.entries.bind_entries());
        self.read_group = Some(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("packed (read)"),
            layout: &self.read_layout,
            entries: &read,
        }));
        let side = self.side();
        for set in std::iter::once(&mut self.lists).chain(self.moving.as_deref_mut()) {
            let params = PackedParams {
                capacity: capacity as u32,
                texels: texels as u32,
                blocks: texels.div_ceil(INDEX_BLOCK) as u32,
                // The moving set's is written by its scan (after the static entries).
                base: 0,
                index_min: set.index_box[0],
                side,
                index_max: set.index_box[1],
                _pad: 0,
            };
            gpu.queue.write_buffer(&set.params, 0, bytemuck::bytes_of(&params));
            let mut bound = vec![
                entries::bind(0, &set.params),
                entries::bind(2, &set.offsets),
                entries::bind(3, &set.counters),
                entries::bind(20, &set.block_sums),
                entries::bind(21, &set.sort_queue),
                entries::bind(22, &set.index),
            ];
            bound.extend(self.entries.bind_entries());
            set.group = Some(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("packed"),
                layout: &self.layout,
                entries: &bound,
            }));
        }
    }

    /// The lists that hold `geometry`'s entries.
    fn set(&self, geometry: Geometry) -> &ListSet {
        match geometry {
            Geometry::Moving => self.moving.as_deref().expect("moving lists (selective refresh)"),
            Geometry::All | Geometry::Static => &self.lists,
        }
    }

    /// Bind group 1 of [`PackedLists::wgsl`] for the lists of `geometry`.
    pub fn group(&self, geometry: Geometry) -> &wgpu::BindGroup {
        self.set(geometry).group()
    }

    /// Bind group 1 of [`PackedLists::read_wgsl`].
    pub fn read_group(&self) -> &wgpu::BindGroup {
        self.read_group.as_ref().expect("set by resize() in new()")
    }

    /// Zero counts of `geometry`'s lists before the counting rasterization.
    pub fn record_clear(&self, encoder: &mut wgpu::CommandEncoder, geometry: Geometry) {
        let set = self.set(geometry);
        encoder.clear_buffer(&set.offsets, 0, None);
        encoder.clear_buffer(&set.counters, 0, None);
    }

    fn dispatch(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        set: &ListSet,
        pipeline: &wgpu::ComputePipeline,
        groups: (u32, u32),
    ) {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(pipeline);
        pass.set_bind_group(1, set.group(), &[]);
        pass.dispatch_workgroups(groups.0, groups.1, 1);
    }

    /// The exclusive prefix sum of `geometry`'s counts, in place, into its texels' starts (the
    /// total into its counters). The moving lists start where the static entries end.
    pub fn record_scan(&self, encoder: &mut wgpu::CommandEncoder, geometry: Geometry) {
        let set = self.set(geometry);
        if geometry == Geometry::Moving {
            let base_at = std::mem::offset_of!(PackedParams, base) as u64;
            let total_at = TOTAL as u64 * 4;
            encoder.copy_buffer_to_buffer(&self.lists.counters, total_at, &set.params, base_at, 4);
        }
        let blocks = groups_for(self.texels().div_ceil(INDEX_BLOCK));
        self.dispatch(encoder, set, &self.scan_blocks, blocks);
        self.dispatch(encoder, set, &self.scan_block_sums, (1, 1));
        self.dispatch(encoder, set, &self.scan_add, blocks);
    }

    /// After the fill: copies the per-axis starts into `geometry`'s counters, indexes the lists
    /// for the trace, queues the texels of two or more entries and sorts each by depth.
    pub fn record_sort(&self, encoder: &mut wgpu::CommandEncoder, geometry: Geometry) {
        let set = self.set(geometry);
        for axis in 0..=3u64 {
            let at = axis * self.texels_per_axis as u64 * 4;
            encoder.copy_buffer_to_buffer(&set.offsets, at, &set.counters, (4 + axis) * 4, 4);
        }
        self.dispatch(
            encoder,
            set,
            &self.index_lists,
            groups_for(self.texels().div_ceil(INDEX_BLOCK)),
        );
        let group = set.group();
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.prepare_sort);
            pass.set_bind_group(1, group, &[]);
            pass.set_bind_group(2, &self.sort_args_group, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_bind_group(1, group, &[]);
        pass.set_pipeline(&self.sort);
        pass.dispatch_workgroups_indirect(&self.sort_args, 0);
        match self.long_sort {
            LongSort::Workgroup => {
                pass.set_pipeline(&self.sort_long);
                pass.dispatch_workgroups_indirect(&self.sort_args, 16);
            }
            LongSort::Invocation => {
                pass.set_pipeline(&self.sort_long_serial);
                pass.dispatch_workgroups_indirect(&self.sort_args, 32);
                pass.set_pipeline(&self.sort_long);
                pass.dispatch_workgroups_indirect(&self.sort_args, 16);
            }
        }
    }

    /// What `set`'s scan counted: where its entries end, its texels of two or more and the
    /// words of its index after the masks.
    async fn read_scan(gpu: &Gpu, set: &ListSet) -> Result<(u64, u64, u64)> {
        let w: Vec<u32> = bytemuck::pod_collect_to_vec(&gpu.read_buffer_async(&set.counters, 0, COUNTERS * 4).await?);
        Ok((w[TOTAL] as u64, w[QUEUE_NEEDED] as u64, w[LIST_WORDS] as u64))
    }

    /// After the scans of `built` have run: grows the storage to what the counts need if it
    /// holds fewer, so that the fills that follow lose nothing. When only the moving lists were
    /// built (the static entries were filled in an earlier frame) it grows keeping the entries;
    /// otherwise it is sized afresh (shrunk when it holds more than twice the count). The moving
    /// meshes' entries get room for twice as many as now, so that their frame-to-frame changes
    /// seldom grow it. Each built set's sort queue grows to the texels it has to sort, and its
    /// index is sized to what it will hold (the moving set's with room for twice that, as its
    /// entries). Returns the count.
    pub async fn reserve_counted(&mut self, gpu: &Gpu, built: &[Geometry]) -> Result<u64> {
        let mut queues_grew = false;
        let texels = self.texels();
        for &geometry in built {
            let (_, sorted, list_words) = Self::read_scan(gpu, self.set(geometry)).await?;
            let set = match geometry {
                Geometry::Moving => self.moving.as_deref_mut().expect("moving lists (selective refresh)"),
                Geometry::All | Geometry::Static => &mut self.lists,
            };
            if sorted * 4 > set.sort_queue.size() {
                set.sort_queue = entries::storage_buffer(gpu, "packed sort queue", sorted * 4);
                queues_grew = true;
            }
            let index = ListSet::index_bytes(texels, list_words);
            let room = match geometry {
                Geometry::Moving => ListSet::index_bytes(texels, 2 * list_words),
                _ => index,
            };
            if index > set.index.size() || room < set.index.size() / 2 {
                set.index = entries::storage_buffer(gpu, "packed index", room);
                queues_grew = true;
            }
        }
        let scene = Self::read_scan(gpu, &self.lists).await?.0;
        // The moving lists' total includes the static entries.
        let total = match self.moving.as_deref().filter(|_| built.contains(&Geometry::Moving)) {
            Some(moving) => Self::read_scan(gpu, moving).await?.0,
            None => scene,
        };
        let wanted = total + (total - scene);
        let capacity = self.entries.capacity;
        if built == [Geometry::Moving] {
            if total > capacity {
                log::info!("packed A-buffers: room for {capacity} → {wanted} entries (keeping the static ones)");
                self.entries.grow_keeping(gpu, wanted)?;
                queues_grew = true;
            }
        } else if total > capacity || wanted < capacity / 2 {
            log::info!("packed A-buffers: room for {capacity} → {wanted} entries");
            self.entries.resize(gpu, wanted, 0)?;
            queues_grew = true;
        }
        if queues_grew {
            self.bind(gpu);
        }
        Ok(total)
    }

    /// Selective refresh: the moving meshes' lists hold entries only in `region` (A-buffer
    /// texels, [`super::abuffer::Abuffers::moving_region`]), the box the trace walks them in,
    /// so they are scanned, queued for the sort and indexed over its texels alone (elsewhere
    /// the index's masks are cleared; `in_index_box` in `packed.wgsl`).
    pub fn set_moving_region(&mut self, gpu: &Gpu, region: [glam::Vec3; 2]) {
        let side = self.side();
        let Some(moving) = self.moving.as_deref_mut() else {
            return;
        };
        // One texel around: the trace's walk may search the texel its boundary lies on.
        let clamp = |c: f32| (c.max(0.0) as u32).min(side - 1);
        let index_box = [
            region[0].to_array().map(|c| clamp(c.floor() - 1.0)),
            region[1].to_array().map(|c| clamp(c.floor() + 1.0)),
        ];
        if moving.index_box != index_box {
            moving.index_box = index_box;
            let at = std::mem::offset_of!(PackedParams, index_min) as u64;
            let words = [&index_box[0][..], &[side], &index_box[1][..], &[0]].concat();
            gpu.queue.write_buffer(&moving.params, at, bytemuck::cast_slice(&words));
        }
    }

    /// Makes the scene's (or the static meshes') offsets anew if `builds` build them and they
    /// were let go (before the A-buffer pass records).
    pub fn prepare(&mut self, gpu: &Gpu, builds: &[Geometry]) {
        let bytes = (self.texels() + 1) * 4;
        if self.lists.offsets.size() < bytes && builds.iter().any(|&g| g != Geometry::Moving) {
            self.lists.offsets = entries::storage_buffer(gpu, "packed offsets", bytes);
            self.bind(gpu);
        }
    }

    /// Lets the scene's (or the static meshes') offsets and sort queue go once the lists are
    /// sorted and indexed (the GPU keeps them until those commands have run), where the lists
    /// are kept rather than rebuilt each frame: the trace reads the index. At M = 1024 the
    /// offsets are 12.6 MB, the sphere's queue 2 MB. The moving meshes' set, built every
    /// frame, keeps both.
    pub fn release_build_buffers(&mut self, gpu: &Gpu) {
        if self.lists.offsets.size() > entries::SMALLEST_BUFFER {
            self.lists.offsets = entries::storage_buffer(gpu, "packed offsets", 0);
            self.lists.sort_queue = entries::storage_buffer(gpu, "packed sort queue", 0);
            self.bind(gpu);
        }
    }

    pub async fn read_counters(&self, gpu: &Gpu) -> Result<PackedCounters> {
        let mut sum = PackedCounters::default();
        for set in std::iter::once(&self.lists).chain(self.moving.as_deref()) {
            let w: Vec<u32> =
                bytemuck::pod_collect_to_vec(&gpu.read_buffer_async(&set.counters, 0, COUNTERS * 4).await?);
            for a in 0..3 {
                sum.entries[a] += (w[5 + a] - w[4 + a]) as u64;
            }
            sum.overflowed += w[0] as u64;
        }
        Ok(sum)
    }

    /// Bytes of the lists' indexes and of the offsets and sort queues still held (the layout's
    /// memory beside the entries).
    pub fn offsets_bytes(&self) -> u64 {
        self.lists.bytes() + self.moving.as_deref().map_or(0, ListSet::bytes)
    }

    /// Bytes of entry storage held.
    pub fn capacity_bytes(&self) -> u64 {
        self.entries.capacity_bytes()
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// Offsets and entries, for tests and debug images: each texel's entries (with moving
    /// lists, the static ones, then the moving ones), as the trace finds them through the
    /// lists' index.
    pub fn read_back(&self, gpu: &Gpu) -> Result<AbufferReadback> {
        let texels = self.texels();
        let ranges = |set: &ListSet| -> Result<Vec<std::ops::Range<usize>>> {
            let index: Vec<u32> = bytemuck::pod_collect_to_vec(&gpu.read_buffer(&set.index, 0, set.index.size())?);
            Ok(index_ranges(&index, texels))
        };
        let sets: Vec<_> = std::iter::once(&self.lists)
            .chain(self.moving.as_deref())
            .map(ranges)
            .collect::<Result<_>>()?;
        let stored = self.entries.read_entries(gpu)?;
        let mut lists = AbufferReadback {
            texels_per_axis: self.texels_per_axis,
            offsets: vec![0],
            entries: Vec::new(),
        };
        for t in 0..texels as usize {
            for set in &sets {
                let Some(list) = stored.get(set[t].clone()) else {
                    bail!(
                        "packed A-buffers: texel {t}'s index names entries {:?} of {}",
                        set[t],
                        stored.len()
                    );
                };
                lists.entries.extend_from_slice(list);
            }
            lists.offsets.push(lists.entries.len() as u32);
        }
        Ok(lists)
    }
}

/// Each texel's entries from the lists' index (`list_index` in `packed.wgsl`; the twin of
/// `texel_entries` in `packed_read.wgsl`).
#[cfg(not(target_arch = "wasm32"))]
fn index_ranges(index: &[u32], texels: u64) -> Vec<std::ops::Range<usize>> {
    let blocks = texels.div_ceil(INDEX_BLOCK) as usize;
    (0..texels as usize)
        .map(|t| {
            let (mask, at) = (index[2 * (t / 32)], index[2 * (t / 32) + 1]);
            let bit = 1u32 << (t % 32);
            if mask & bit == 0 {
                return 0..0;
            }
            // (A word past the index, which only a broken build could name, reads as empty.)
            let word = 2 * blocks + (at + (mask & (bit - 1)).count_ones()) as usize;
            let at = |w: usize| index.get(w).map_or(0, |&e| e as usize);
            at(word)..at(word + 1)
        })
        .collect()
}

/// A-buffers on the CPU in the packed form (the paged lists walked into it): texel t
/// (axis · M² + row · M + column) holds entries `offsets[t] .. offsets[t + 1]`.
pub struct AbufferReadback {
    pub texels_per_axis: u32,
    /// 3·M² + 1.
    pub offsets: Vec<u32>,
    pub entries: Vec<Entry>,
}

impl AbufferReadback {
    /// The entries of texel `texel`, in stored order.
    pub fn list(&self, texel: usize) -> &[Entry] {
        &self.entries[self.offsets[texel] as usize..self.offsets[texel + 1] as usize]
    }

    pub fn len(&self, texel: usize) -> u32 {
        self.offsets[texel + 1] - self.offsets[texel]
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}
