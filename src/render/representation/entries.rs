//! Storage of A-buffer entries shared by both layouts (the paged pool and the packed arrays):
//! one array of entries split across up to [`MAX_CHUNKS`] storage bindings ("chunks") so that
//! it can outgrow one binding, and the entry decoded on the CPU. Two encodings: the paper's
//! 32-byte entry (Figure 2, `entry.wgsl`: diffuse, depth, reflectivity, normal, triangle),
//! which the paged layout keeps so that Table 1 reproduces the paper, and the 8-byte lean
//! entry (`entry_lean.wgsl`: depth, triangle) of the packed layout, which holds just what the
//! trace reads: it meets every entry's triangle exactly and takes the surface from there.
//! The chunks' WGSL declarations and accessors are generated here, for read-only or read-write
//! use, with the chunk size of this adapter baked in.

use crate::gpu::{Gpu, layout};
use anyhow::{Result, bail};
use std::fmt::Write;

/// How an entry is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EntryFormat {
    /// The paper's Figure 2: two vec4<u32> (32 bytes).
    Full,
    /// Depth and triangle id: one vec2<u32> (8 bytes).
    Lean,
}

impl EntryFormat {
    /// Bytes of one entry.
    pub const fn bytes(self) -> u64 {
        match self {
            EntryFormat::Full => 32,
            EntryFormat::Lean => 8,
        }
    }

    /// 32-bit words of one entry.
    pub const fn words(self) -> usize {
        self.bytes() as usize / 4
    }

    /// The encoding's WGSL: `Entry`, `entry_surface`, `make_entry`, `entry_depth`,
    /// `entry_triangle`.
    pub fn wgsl(self) -> &'static str {
        match self {
            EntryFormat::Full => include_str!("entry.wgsl"),
            EntryFormat::Lean => include_str!("entry_lean.wgsl"),
        }
    }

    /// The WGSL type of one chunk element (an entry is one or two of them).
    fn element(self) -> &'static str {
        match self {
            EntryFormat::Full => "vec4<u32>",
            EntryFormat::Lean => "vec2<u32>",
        }
    }
}

/// The most entry storage bindings (chunks) a group declares.
pub const MAX_CHUNKS: usize = 16;
/// The most storage bindings a stage that reads entries binds besides the chunks: the trace's
/// (its parameters, the voxel states, its counters, the vertices, its chunk of the pixel list,
/// and the layout's two per-texel arrays). The store declares as many chunks as the adapter's
/// storage bindings per stage leave beside these: one within WebGPU's 8 (128 MiB of entries),
/// three on SwiftShader's 10, [`MAX_CHUNKS`] on lavapipe's 32 — or fewer, where the most entries a
/// frame stores is known and needs fewer.
pub const STORAGE_BESIDE_CHUNKS: u32 = 7;
/// The binding of the first chunk in its group (the group's other bindings come before it).
pub const FIRST_BINDING: u32 = 4;
/// Fill pattern of guard entries (tests only: nothing may ever write there).
pub const GUARD_WORD: u32 = 0xdead_beef;

/// Up to [`MAX_CHUNKS`] buffers of entries, indexed as one array.
pub struct EntryStore {
    pub format: EntryFormat,
    /// The chunk bindings the groups declare: what the most entries a frame stores need, at most
    /// what this adapter's storage bindings leave.
    pub bindings: usize,
    /// Entries per chunk (one storage binding of this adapter, a multiple of 4).
    pub chunk_entries: u64,
    /// Entries the store holds (what a frame may write).
    pub capacity: u64,
    pub chunks: Vec<wgpu::Buffer>,
    /// Bound in place of chunks the capacity does not need: one buffer each, since WebGPU
    /// refuses a writable buffer bound twice in one group (Dawn checks; wgpu-core does not).
    dummies: Vec<wgpu::Buffer>,
}

/// The size of a storage buffer that holds nothing (yet).
pub const SMALLEST_BUFFER: u64 = 16;

pub fn storage_buffer(gpu: &Gpu, label: &str, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(SMALLEST_BUFFER),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl EntryStore {
    /// The store of `format` entries; `expected_entries`: the most a frame stores, if known
    /// (then only the chunks these need are declared).
    pub fn new(gpu: &Gpu, format: EntryFormat, expected_entries: Option<u64>) -> Result<EntryStore> {
        let binding = gpu
            .limits
            .max_storage_buffer_binding_size
            .min(gpu.limits.max_buffer_size);
        let per_stage = gpu.limits.max_storage_buffers_per_shader_stage;
        if per_stage <= STORAGE_BESIDE_CHUNKS {
            bail!(
                "the trace binds {} storage buffers besides the A-buffer entries; this adapter allows {per_stage} per shader stage",
                STORAGE_BESIDE_CHUNKS
            );
        }
        let chunk_entries = (binding / format.bytes()).min(1 << 30) / 4 * 4;
        let budget = ((per_stage - STORAGE_BESIDE_CHUNKS) as usize).min(MAX_CHUNKS);
        let needed = expected_entries.map_or(budget, |e| e.div_ceil(chunk_entries).max(1) as usize);
        let bindings = budget.min(needed);
        Ok(EntryStore {
            format,
            bindings,
            chunk_entries,
            capacity: 0,
            chunks: Vec::new(),
            dummies: (0..bindings)
                .map(|_| storage_buffer(gpu, "unused entry chunk", 16))
                .collect(),
        })
    }

    /// The most entries this adapter's bindings hold (entry indices are `u32`).
    pub fn max_entries(&self) -> u64 {
        (self.chunk_entries * self.bindings as u64).min(u32::MAX as u64)
    }

    /// Reallocates room for `capacity` entries (contents are not kept: every frame rebuilds
    /// them), plus `guard` entries past the end filled with [`GUARD_WORD`] (tests only).
    pub fn resize(&mut self, gpu: &Gpu, capacity: u64, guard: u64) -> Result<()> {
        let bytes = self.format.bytes();
        if capacity > self.max_entries() {
            bail!(
                "the A-buffers need {} MiB of entries, more than the {} MiB that {} bindings of this adapter \
                 hold (storage bindings per stage: {} for entries beside the trace's {STORAGE_BESIDE_CHUNKS} others); \
                 lower --abuffer",
                (capacity * bytes) >> 20,
                (self.max_entries() * bytes) >> 20,
                self.bindings,
                self.bindings,
            );
        }
        let total = (capacity + guard).max(1);
        self.chunks = (0..total.div_ceil(self.chunk_entries))
            .map(|i| {
                let entries = (total - i * self.chunk_entries).min(self.chunk_entries);
                let buffer = storage_buffer(gpu, "A-buffer entries", entries * bytes);
                if guard > 0 {
                    let words = vec![GUARD_WORD; (entries * bytes / 4) as usize];
                    gpu.queue.write_buffer(&buffer, 0, bytemuck::cast_slice(&words));
                }
                buffer
            })
            .collect();
        self.capacity = capacity;
        Ok(())
    }

    /// Reallocates room for `capacity` (≥ the present) entries keeping the present ones (with
    /// selective refresh the static entries stay from frame to frame).
    pub fn grow_keeping(&mut self, gpu: &Gpu, capacity: u64) -> Result<()> {
        let old = std::mem::take(&mut self.chunks);
        self.resize(gpu, capacity.max(self.capacity), 0)?;
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        // Chunk i holds the same entries in both (every chunk but the last is full).
        for (from, to) in old.iter().zip(&self.chunks) {
            encoder.copy_buffer_to_buffer(from, 0, to, 0, from.size().min(to.size()));
        }
        gpu.queue.submit([encoder.finish()]);
        Ok(())
    }

    /// Bytes of entry storage held (the capacity, not what a frame used).
    pub fn capacity_bytes(&self) -> u64 {
        self.capacity * self.format.bytes()
    }

    /// The chunks' layout entries, bindings [`FIRST_BINDING`]…
    pub fn layout_entries(&self, stages: wgpu::ShaderStages, read_only: bool) -> Vec<wgpu::BindGroupLayoutEntry> {
        let ty = wgpu::BufferBindingType::Storage { read_only };
        (0..self.bindings as u32)
            .map(|i| layout::buffer(FIRST_BINDING + i, stages, ty))
            .collect()
    }

    /// The chunks bound at [`FIRST_BINDING`]… (unused ones as dummies).
    pub fn bind_entries(&self) -> Vec<wgpu::BindGroupEntry<'_>> {
        (0..self.bindings)
            .map(|i| wgpu::BindGroupEntry {
                binding: FIRST_BINDING + i as u32,
                resource: self.chunks.get(i).unwrap_or(&self.dummies[i]).as_entire_binding(),
            })
            .collect()
    }

    /// WGSL for group `group`: the chunk declarations, `load_entry(i)`, `load_depth(i)` and,
    /// unless `read_only`, `store_entry(i, e)`; indices past the chunks read zeros and write
    /// nothing. Needs the format's encoding ([`EntryFormat::wgsl`]).
    pub fn wgsl(&self, group: u32, read_only: bool) -> String {
        let access = if read_only { "read" } else { "read_write" };
        let element = self.format.element();
        let mut s = String::new();
        let _ = writeln!(s, "const CHUNK_ENTRIES: u32 = {}u;", self.chunk_entries);
        for i in 0..self.bindings {
            let _ = writeln!(
                s,
                "@group({group}) @binding({}) var<storage, {access}> chunk{i}: array<{element}>;",
                FIRST_BINDING as usize + i
            );
        }
        // Element k of chunk `#` begins entry i: (where k is, load, the zero entry, depth, store).
        let [first, load, zero, depth, store] = match self.format {
            EntryFormat::Full => [
                "(i % CHUNK_ENTRIES) * 2u",
                "return Entry(chunk#[k], chunk#[k + 1u]);",
                "return Entry(vec4<u32>(0u), vec4<u32>(0u));",
                "return bitcast<f32>(chunk#[k].w);",
                "chunk#[k] = e[0]; chunk#[k + 1u] = e[1];",
            ],
            EntryFormat::Lean => [
                "i % CHUNK_ENTRIES",
                "return chunk#[k];",
                "return Entry(0u);",
                "return bitcast<f32>(chunk#[k].x);",
                "chunk#[k] = e;",
            ],
        };
        let switch = |s: &mut String, signature: &str, case: &str, default: &str| {
            let _ = writeln!(
                s,
                "{signature} {{\n    let k = {first};\n    switch i / CHUNK_ENTRIES {{"
            );
            for c in 0..self.bindings {
                let _ = writeln!(s, "        case {c}u: {{ {} }}", case.replace('#', &c.to_string()));
            }
            let _ = writeln!(s, "        default: {{ {default} }}\n    }}\n}}");
        };
        switch(&mut s, "fn load_entry(i: u32) -> Entry", load, zero);
        switch(&mut s, "fn load_depth(i: u32) -> f32", depth, "return 0.0;");
        if !read_only {
            switch(&mut s, "fn store_entry(i: u32, e: Entry)", store, "");
        }
        s
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// Every word of the chunks, for tests and debug images.
    pub fn read_words(&self, gpu: &Gpu) -> Result<Vec<u32>> {
        let mut words = Vec::new();
        for c in &self.chunks {
            words.extend(bytemuck::pod_collect_to_vec::<u8, u32>(&gpu.read_buffer(
                c,
                0,
                c.size(),
            )?));
        }
        Ok(words)
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// Every entry of the chunks, decoded (guard entries included).
    pub fn read_entries(&self, gpu: &Gpu) -> Result<Vec<Entry>> {
        let words = self.read_words(gpu)?;
        Ok(words
            .chunks_exact(self.format.words())
            .map(|w| Entry::from_words(self.format, w))
            .collect())
    }
}

/// One stored fragment, decoded (as the format's WGSL encodes it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    /// Along the projection's axis, in A-buffer texels.
    pub depth: f32,
    pub triangle_id: u32,
    /// What the paper's entry holds beside them ([`EntryFormat::Full`]; the lean entry has none).
    pub surface: Option<EntrySurface>,
}

/// The fragment's surface as the paper's entry stores it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EntrySurface {
    pub diffuse: [f32; 3],
    pub reflectivity: f32,
    pub normal: [f32; 3],
}

impl Entry {
    /// Decodes one entry's `format.words()` words.
    pub fn from_words(format: EntryFormat, w: &[u32]) -> Entry {
        let f = |k: usize| f32::from_bits(w[k]);
        match format {
            EntryFormat::Lean => Entry {
                depth: f(0),
                triangle_id: w[1],
                surface: None,
            },
            EntryFormat::Full => {
                let (ny, nz) = (f(5), f(6));
                let nx = (1.0 - ny * ny - nz * nz).max(0.0).sqrt();
                // Equation 1: the sign bit of the reflectivity carries sign(normal.x).
                let negative = w[4] >> 31 == 1;
                Entry {
                    depth: f(3),
                    triangle_id: w[7],
                    surface: Some(EntrySurface {
                        diffuse: [f(0), f(1), f(2)],
                        reflectivity: f32::from_bits(w[4] & 0x7fff_ffff),
                        normal: [if negative { -nx } else { nx }, ny, nz],
                    }),
                }
            }
        }
    }

    /// What both encodings hold, bit for bit: (depth bits, triangle id).
    pub fn key(&self) -> (u32, u32) {
        (self.depth.to_bits(), self.triangle_id)
    }
}

/// A whole buffer bound at `binding`.
pub fn bind(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}
