//! The fine layer: three per-axis A-buffers (the paper's §3.1.1, §3.2.1; `abuffer.wgsl`), in
//! dominant-axis or all-axes mode, rebuilt every frame, in one of two layouts: packed (ours,
//! [`PackedLists`]: counted, scanned, filled and sorted by depth per texel) or paged (the
//! paper's linked lists in the [`Pool`]). One draw (two for packed: count, then fill): each
//! triangle rasterized once, conservatively, along its own dominant axis (the edge shifting of
//! the voxel pass, at M²), each fragment stored in one projection (dominant) or in all three
//! (all-axes).

#[cfg(not(target_arch = "wasm32"))]
use super::packed::AbufferReadback;
use super::packed::{LongSort, PackedLists};
use super::pool::{self, Pool};
use super::voxels::Voxels;
use super::{entries, grid};
use crate::gpu::{Gpu, StorageOnlyTarget, layout};
use crate::render::scene_gpu::{Geometry, MATERIAL_WGSL, SceneGpu, VERTEX_WGSL};
use crate::scene::{Bounds, SceneBox};
use anyhow::Result;
use glam::Vec3;
use serde::Serialize;

/// Which projections store a fragment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AbufferMode {
    /// The paper: only the projection of the fragment's voxel's dominant axis.
    Dominant,
    /// Hu et al. 2014: all three (three entries per fragment).
    AllAxes,
}

/// What a scene's A-buffer fragments will number, known before any is rasterized: each
/// triangle, projected along its dominant axis (as the A-buffer pass rasterizes it), covers
/// conservatively at most its projected area plus its perimeter plus one texel (the Minkowski
/// sum with a texel square), so at resolution M over a box of side L (s = M / L texels per
/// unit) a scene makes at most Σ area·s² + Σ perimeter·s + triangles fragments. Computed once
/// from the geometry at rest (a moving mesh keeps its shape; a keyframe that scales it up is
/// not counted).
#[derive(Clone, Copy, Debug, Default)]
pub struct FragmentEstimate {
    /// Σ projected area (world units²) and Σ projected perimeter (world units).
    area: f64,
    perimeter: f64,
    triangles: u64,
}

impl FragmentEstimate {
    pub fn of(scene: &crate::scene::Scene) -> FragmentEstimate {
        let mut e = FragmentEstimate::default();
        for t in scene.triangles() {
            let [a, b, c] = t.mesh.triangles[t.local].map(|i| t.mesh.positions[i as usize].as_dvec3());
            let n = (b - a).cross(c - a);
            let axis = grid::largest_axis(n.as_vec3());
            let flat = |p: glam::DVec3| grid::to_uvw(p, axis).truncate();
            let (a, b, c) = (flat(a), flat(b), flat(c));
            e.area += 0.5 * n.abs().max_element();
            e.perimeter += a.distance(b) + b.distance(c) + c.distance(a);
            e.triangles += 1;
        }
        e
    }

    /// The most fragments at `resolution` over a box of side `box_size`.
    pub fn fragments(&self, resolution: u32, box_size: f32) -> f64 {
        let s = resolution as f64 / box_size as f64;
        self.area * s * s + self.perimeter * s + self.triangles as f64
    }
}

/// How the entries are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum AbufferLayout {
    /// Ours: per texel, contiguous and sorted by depth (count, scan, fill, sort); exact memory,
    /// and a search reads only its depth window.
    #[default]
    Packed,
    /// The paper's (Crassin 2010): per-texel linked lists of 4-entry pages in a growable pool.
    Paged,
}

impl std::fmt::Display for AbufferLayout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            AbufferLayout::Packed => "packed",
            AbufferLayout::Paged => "paged",
        })
    }
}

/// The entries' storage, by layout, with the rasterizations that write it.
pub enum Storage {
    Paged {
        pool: Pool,
        append: wgpu::RenderPipeline,
    },
    Packed {
        lists: PackedLists,
        count: wgpu::RenderPipeline,
        fill: wgpu::RenderPipeline,
    },
}

/// How the entries are stored and the storage's initial size.
#[derive(Clone, Copy, Debug)]
pub struct StorageSettings {
    pub layout: AbufferLayout,
    /// Paged: the pages the pool starts with (it grows as frames need).
    pub initial_pages: u32,
    /// Paged, tests only: pages past the pool's capacity that nothing may write.
    pub guard_pages: u32,
    /// Packed: how long lists are sorted; `None`: what suits the adapter.
    pub long_sort: Option<LongSort>,
    /// Selective refresh of a scene in which something moves: the static meshes' entries are
    /// kept and the moving meshes' rebuilt each frame (paged: the static lists' heads kept and
    /// restored; packed: a second set of lists).
    pub moving: bool,
    /// Packed: the most entries a frame stores (`None`: unknown). The entry store then
    /// declares the chunk bindings these need and no more: on lavapipe the trace's entry loads
    /// switch over the chunks, and 1 chunk instead of 16 made it 1.5–2× faster (BENCHMARKS.md).
    pub expected_entries: Option<u64>,
}

/// What the trace needs to read the entries: its WGSL (group 1), that group's layout, and the
/// layout's texel search (`pool_search.wgsl` or `packed_search.wgsl`).
pub struct ReadAccess<'a> {
    pub wgsl: String,
    pub layout: &'a wgpu::BindGroupLayout,
    pub search_wgsl: &'static str,
}

pub struct Abuffers {
    pub resolution: u32,
    pub storage: Storage,
    /// The grid uniform (with the mode), the voxel states and the vertices (group 3).
    grid_group: wgpu::BindGroup,
    target: StorageOnlyTarget,
}

impl Abuffers {
    pub fn new(
        gpu: &Gpu,
        scene: &SceneGpu,
        voxels: &Voxels,
        grid: &wgpu::Buffer,
        resolution: u32,
        storage: StorageSettings,
    ) -> Result<Abuffers> {
        let device = &gpu.device;
        let texels = resolution as u64 * resolution as u64;
        if resolution == 0 || texels > u32::MAX as u64 / 3 || resolution > gpu.limits.max_texture_dimension_2d {
            anyhow::bail!(
                "A-buffer resolution {resolution} is outside what this adapter supports (1 to {})",
                gpu.limits.max_texture_dimension_2d
            );
        }
        let grid_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("abuffer grid"),
            entries: &[
                layout::sized::<grid::GridUniform>(layout::uniform(0, wgpu::ShaderStages::VERTEX_FRAGMENT)),
                layout::storage(1, wgpu::ShaderStages::FRAGMENT, true),
                layout::storage(2, wgpu::ShaderStages::VERTEX_FRAGMENT, true),
            ],
        });
        let grid_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("abuffer grid"),
            layout: &grid_layout,
            entries: &[
                entries::bind(0, grid),
                entries::bind(1, &voxels.states),
                entries::bind(2, &scene.vertices),
            ],
        });
        // The one rasterization, storing through the layout's `store_fragment` (group 1).
        let raster = |store_wgsl: &str, store_layout: &wgpu::BindGroupLayout, label: &str, fill: Option<bool>| {
            let module = gpu.shader(
                "abuffer.wgsl",
                &[
                    &scene.shading_wgsl,
                    MATERIAL_WGSL,
                    grid::WGSL,
                    VERTEX_WGSL,
                    store_wgsl,
                    include_str!("abuffer.wgsl"),
                ],
            );
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[
                    Some(&scene.scene_layout),
                    Some(store_layout),
                    Some(&scene.material_layout),
                    Some(&grid_layout),
                ],
                immediate_size: 0,
            });
            let constants: Vec<(&str, f64)> = fill.map(|f| ("FILL", f as u8 as f64)).into_iter().collect();
            StorageOnlyTarget::pipeline_with(gpu, label, &pipeline_layout, &module, &constants)
        };
        let texels = texels as u32;
        let storage = match storage.layout {
            AbufferLayout::Paged => {
                let mut pool = Pool::new(gpu, texels, storage.initial_pages, storage.guard_pages)?;
                if storage.moving {
                    pool.keep_static(gpu);
                }
                let append = raster(&pool.wgsl(), &pool.layout, "abuffer (paged)", None);
                Storage::Paged { pool, append }
            }
            AbufferLayout::Packed => {
                let long_sort = storage.long_sort.unwrap_or_else(|| LongSort::for_adapter(gpu));
                let lists = PackedLists::new(gpu, texels, long_sort, storage.moving, storage.expected_entries)?;
                let wgsl = lists.wgsl();
                let count = raster(&wgsl, &lists.layout, "abuffer count", Some(false));
                let fill = raster(&wgsl, &lists.layout, "abuffer fill", Some(true));
                Storage::Packed { lists, count, fill }
            }
        };
        Ok(Abuffers {
            resolution,
            storage,
            grid_group,
            target: StorageOnlyTarget::new(gpu, resolution),
        })
    }

    /// The most entries this storage can hold on this adapter (its bindings' limit).
    pub fn max_entries(&self) -> u64 {
        match &self.storage {
            Storage::Paged { pool, .. } => pool.max_pages() * super::pool::PAGE_ENTRIES,
            Storage::Packed { lists, .. } => lists.entries.max_entries(),
        }
    }

    pub fn layout(&self) -> AbufferLayout {
        match self.storage {
            Storage::Paged { .. } => AbufferLayout::Paged,
            Storage::Packed { .. } => AbufferLayout::Packed,
        }
    }

    /// How the trace reads this storage.
    pub fn read_access(&self) -> ReadAccess<'_> {
        match &self.storage {
            Storage::Paged { pool, .. } => ReadAccess {
                wgsl: pool.read_wgsl(),
                layout: &pool.read_layout,
                search_wgsl: include_str!("pool_search.wgsl"),
            },
            Storage::Packed { lists, .. } => ReadAccess {
                wgsl: lists.read_wgsl(),
                layout: &lists.read_layout,
                search_wgsl: include_str!("packed_search.wgsl"),
            },
        }
    }

    /// The trace's group 1 (changes when the storage grows).
    pub fn read_group(&self) -> &wgpu::BindGroup {
        match &self.storage {
            Storage::Paged { pool, .. } => pool.read_group(),
            Storage::Packed { lists, .. } => lists.read_group(),
        }
    }

    /// Rasterizes each triangle of `geometry` once, along its dominant axis, through
    /// `pipeline` (after the voxels are built).
    fn rasterize(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &SceneGpu,
        geometry: Geometry,
        pipeline: &wgpu::RenderPipeline,
        store: &wgpu::BindGroup,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("abuffer"),
            color_attachments: &[Some(self.target.attachment())],
            ..Default::default()
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &scene.scene_group, &[]);
        pass.set_bind_group(1, store, &[]);
        pass.set_bind_group(3, &self.grid_group, &[]);
        for draw in scene.draws.iter().filter(|d| geometry.holds(d)) {
            pass.set_bind_group(2, &scene.material_groups[draw.material], &[]);
            pass.draw(draw.vertices.clone(), 0..1);
        }
    }

    /// Paged: empties the lists (`All`, `Static`) or restores the static ones (`Moving`) and
    /// appends `geometry`'s fragments by the mode; `Static` then keeps the lists. Packed:
    /// counts `geometry`'s fragments per texel ([`PackedLists::record_scan`] follows).
    pub fn record_build(&self, encoder: &mut wgpu::CommandEncoder, scene: &SceneGpu, geometry: Geometry) {
        match &self.storage {
            Storage::Paged { pool, append } => {
                match geometry {
                    Geometry::Moving => pool.record_restore(encoder),
                    Geometry::All | Geometry::Static => pool.record_clear(encoder),
                }
                self.rasterize(encoder, scene, geometry, append, pool.group());
                if geometry == Geometry::Static {
                    pool.record_keep(encoder);
                }
            }
            Storage::Packed { lists, count, .. } => {
                lists.record_clear(encoder, geometry);
                self.rasterize(encoder, scene, geometry, count, lists.group(geometry));
            }
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// Every texel's entries (paged: in list order; packed: sorted), for tests and debug
    /// images.
    pub fn read_back(&self, gpu: &Gpu) -> Result<AbufferReadback> {
        match &self.storage {
            Storage::Paged { pool, .. } => Ok(pool.read_back(gpu)?.to_packed()),
            Storage::Packed { lists, .. } => lists.read_back(gpu),
        }
    }

    /// The packed lists, if this is that layout.
    pub fn packed(&self) -> Option<&PackedLists> {
        match &self.storage {
            Storage::Packed { lists, .. } => Some(lists),
            Storage::Paged { .. } => None,
        }
    }

    pub fn packed_mut(&mut self) -> Option<&mut PackedLists> {
        match &mut self.storage {
            Storage::Packed { lists, .. } => Some(lists),
            Storage::Paged { .. } => None,
        }
    }

    /// Selective refresh: where the moving meshes' lists are when the meshes are inside
    /// `bounds` of `scene_box`: the box (min, max; A-buffer texels) in which the packed
    /// layout's trace walks them (the paged lists hold them with the static entries).
    pub fn moving_region(&self, scene_box: SceneBox, bounds: Bounds) -> [Vec3; 2] {
        // In texels, and one around (a fragment is kept within a texel its triangle touches).
        let texels = |p: Vec3| (p - scene_box.min) / scene_box.size * self.resolution as f32;
        [texels(bounds.min) - 1.0, texels(bounds.max) + 1.0]
    }

    /// Bytes beside the entries and offsets that selective refresh keeps (the paged lists'
    /// static heads and counters).
    pub fn kept_lists_bytes(&self) -> u64 {
        self.pool().map_or(0, Pool::kept_bytes)
    }

    /// How this layout encodes an entry.
    pub fn entry_format(&self) -> entries::EntryFormat {
        match &self.storage {
            Storage::Paged { .. } => pool::ENTRY_FORMAT,
            Storage::Packed { lists, .. } => lists.entries.format,
        }
    }

    /// The paged pool, if this is that layout.
    pub fn pool(&self) -> Option<&Pool> {
        match &self.storage {
            Storage::Paged { pool, .. } => Some(pool),
            Storage::Packed { .. } => None,
        }
    }

    /// Packed only: writes each fragment of `geometry` at its texel's offset (once the storage
    /// is sized).
    pub fn record_fill(&self, encoder: &mut wgpu::CommandEncoder, scene: &SceneGpu, geometry: Geometry) {
        if let Storage::Packed { lists, fill, .. } = &self.storage {
            self.rasterize(encoder, scene, geometry, fill, lists.group(geometry));
        }
    }

    /// The last build's figures, per axis and for the storage.
    pub async fn read_stats(&self, gpu: &Gpu) -> Result<AbufferStats> {
        let entry_bytes = self.entry_format().bytes();
        let stats = AbufferStats {
            layout: self.layout(),
            resolution: self.resolution,
            entry_bytes,
            ..Default::default()
        };
        let axis = |entries: u64, allocated_bytes: u64| {
            let used_bytes = entries * entry_bytes;
            AxisStats {
                entries,
                used_bytes,
                allocated_bytes,
                waste_bytes: allocated_bytes - used_bytes,
            }
        };
        Ok(match &self.storage {
            Storage::Paged { pool, .. } => {
                let c = pool.read_counters(gpu).await?;
                let paged = |a: usize| axis(c.entries(a), c.taken_pages[a] * pool::PAGE_BYTES);
                AbufferStats {
                    x: paged(0),
                    y: paged(1),
                    z: paged(2),
                    overflow: c.overflowed,
                    requested_pages: c.requested_pages,
                    lost_pages: c.lost_pages.iter().sum(),
                    gave_up: c.gave_up,
                    pool_bytes: pool.capacity_bytes(),
                    ..stats
                }
            }
            Storage::Packed { lists, .. } => {
                let c = lists.read_counters(gpu).await?;
                let packed = |a: usize| axis(c.entries[a], c.entries[a] * entry_bytes);
                AbufferStats {
                    x: packed(0),
                    y: packed(1),
                    z: packed(2),
                    overflow: c.overflowed,
                    pool_bytes: lists.capacity_bytes(),
                    offsets_bytes: lists.offsets_bytes(),
                    ..stats
                }
            }
        })
    }
}

/// One A-buffer's memory (the paper's Table 1 and Figure 5).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct AxisStats {
    pub entries: u64,
    pub used_bytes: u64,
    pub allocated_bytes: u64,
    pub waste_bytes: u64,
}
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct AbufferStats {
    /// How the entries are stored.
    pub layout: AbufferLayout,
    /// Projection resolution M (M² texels per axis); 0 when none was built.
    pub resolution: u32,
    /// Bytes of one entry: 8 packed (depth, triangle), 32 paged (the paper's Figure 2).
    pub entry_bytes: u64,
    pub x: AxisStats,
    pub y: AxisStats,
    pub z: AxisStats,
    /// Fragments that found the pool full in the returned frame (0: a frame that overflowed
    /// is re-run with a grown pool; packed storage is sized from the count first).
    pub overflow: u64,
    /// Pages the frame asked of the pool, including any past its capacity (paged).
    pub requested_pages: u64,
    /// Pages taken but never linked, lost to a racing append (part of the waste).
    pub lost_pages: u64,
    /// Appends that hit their loop bound (paged; must be 0). Packed: 0 (its fill takes its
    /// slots from the count's own words and cannot give up).
    pub gave_up: u64,
    /// Bytes of entry storage held (its capacity; packed: exactly the entries).
    pub pool_bytes: u64,
    /// Bytes of the packed layout beside its entries between frames: the lists' index (about a
    /// word per texel holding entries) and, where they are kept (`--refresh all`, and the
    /// moving meshes' lists), the build's per-texel offsets (3·M² + 1 words) and sort queue (a
    /// word per texel of two or more entries); 0 for paged.
    pub offsets_bytes: u64,
    /// Times this frame was re-run because the pool overflowed.
    pub regrowths: u32,
}

impl AbufferStats {
    pub fn entries(&self) -> u64 {
        self.x.entries + self.y.entries + self.z.entries
    }
    pub fn allocated_bytes(&self) -> u64 {
        self.x.allocated_bytes + self.y.allocated_bytes + self.z.allocated_bytes
    }
    pub fn used_bytes(&self) -> u64 {
        self.x.used_bytes + self.y.used_bytes + self.z.used_bytes
    }

    /// One line for people: entries, MB allocated (per axis) and how much of it is waste.
    pub fn summary(&self) -> String {
        let mb = |b: u64| b as f64 / 1e6;
        format!(
            "A-buffers {}² ({}): {} entries, {:.2} MB allocated (x {:.2} / y {:.2} / z {:.2}), {:.2} MB of it waste",
            self.resolution,
            self.layout,
            self.entries(),
            mb(self.allocated_bytes()),
            mb(self.x.allocated_bytes),
            mb(self.y.allocated_bytes),
            mb(self.z.allocated_bytes),
            mb(self.x.waste_bytes + self.y.waste_bytes + self.z.waste_bytes)
        )
    }
}
