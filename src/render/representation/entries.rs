//! Storage of A-buffer entries shared by both layouts (the paged pool and the packed arrays):
//! one array of 32-byte entries (`entry.wgsl`) split across up to [`MAX_CHUNKS`] storage
//! bindings ("chunks") so that it can outgrow one binding, and the entry decoded on the CPU.
//! The chunks' WGSL declarations and accessors are generated here, for read-only or read-write
//! use, with the chunk size of this adapter baked in.

use crate::gpu::{Gpu, layout};
use anyhow::{Result, bail};
use std::fmt::Write;

/// The entry's encoding (`entry.wgsl`).
pub const ENTRY_WGSL: &str = include_str!("entry.wgsl");
/// Bytes of one entry: two vec4<u32> (the paper's two texels).
pub const ENTRY_BYTES: u64 = 32;
/// Entry storage bindings.
pub const MAX_CHUNKS: usize = 16;
/// The binding of the first chunk in its group (the group's other bindings come before it).
pub const FIRST_BINDING: u32 = 4;
/// Fill pattern of guard entries (tests only: nothing may ever write there).
pub const GUARD_WORD: u32 = 0xdead_beef;

/// Up to [`MAX_CHUNKS`] buffers of entries, indexed as one array.
pub struct EntryStore {
    /// Entries per chunk (one storage binding of this adapter, a multiple of 4).
    pub chunk_entries: u64,
    /// Entries the store holds (what a frame may write).
    pub capacity: u64,
    pub chunks: Vec<wgpu::Buffer>,
    /// Bound in place of chunks the capacity does not need.
    dummy: wgpu::Buffer,
}

pub fn storage_buffer(gpu: &Gpu, label: &str, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl EntryStore {
    pub fn new(gpu: &Gpu) -> EntryStore {
        let binding = gpu
            .limits
            .max_storage_buffer_binding_size
            .min(gpu.limits.max_buffer_size);
        EntryStore {
            chunk_entries: (binding / ENTRY_BYTES).min(1 << 30) / 4 * 4,
            capacity: 0,
            chunks: Vec::new(),
            dummy: storage_buffer(gpu, "unused entry chunk", 16),
        }
    }

    /// The most entries this adapter's bindings hold (entry indices are `u32`).
    pub fn max_entries(&self) -> u64 {
        (self.chunk_entries * MAX_CHUNKS as u64).min(u32::MAX as u64)
    }

    /// Reallocates room for `capacity` entries (contents are not kept: every frame rebuilds
    /// them), plus `guard` entries past the end filled with [`GUARD_WORD`] (tests only).
    pub fn resize(&mut self, gpu: &Gpu, capacity: u64, guard: u64) -> Result<()> {
        if capacity > self.max_entries() {
            bail!(
                "the A-buffers need {} MiB of entries, more than the {} MiB that {MAX_CHUNKS} bindings of this \
                 adapter hold; lower --abuffer",
                (capacity * ENTRY_BYTES) >> 20,
                (self.max_entries() * ENTRY_BYTES) >> 20,
            );
        }
        let total = (capacity + guard).max(1);
        self.chunks = (0..total.div_ceil(self.chunk_entries))
            .map(|i| {
                let entries = (total - i * self.chunk_entries).min(self.chunk_entries);
                let buffer = storage_buffer(gpu, "A-buffer entries", entries * ENTRY_BYTES);
                if guard > 0 {
                    let words = vec![GUARD_WORD; (entries * ENTRY_BYTES / 4) as usize];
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
        self.capacity * ENTRY_BYTES
    }

    /// The chunks' layout entries, bindings [`FIRST_BINDING`]…
    pub fn layout_entries(stages: wgpu::ShaderStages, read_only: bool) -> Vec<wgpu::BindGroupLayoutEntry> {
        let ty = wgpu::BufferBindingType::Storage { read_only };
        (0..MAX_CHUNKS as u32)
            .map(|i| layout::buffer(FIRST_BINDING + i, stages, ty))
            .collect()
    }

    /// The chunks bound at [`FIRST_BINDING`]… (unused ones as a dummy).
    pub fn bind_entries(&self) -> Vec<wgpu::BindGroupEntry<'_>> {
        (0..MAX_CHUNKS)
            .map(|i| wgpu::BindGroupEntry {
                binding: FIRST_BINDING + i as u32,
                resource: self.chunks.get(i).unwrap_or(&self.dummy).as_entire_binding(),
            })
            .collect()
    }

    /// WGSL for group `group`: the chunk declarations, `load_entry(i)`, `load_depth(i)` and,
    /// unless `read_only`, `store_entry(i, e)`; indices past the chunks read zeros and write
    /// nothing. Needs `entry.wgsl`.
    pub fn wgsl(&self, group: u32, read_only: bool) -> String {
        let access = if read_only { "read" } else { "read_write" };
        let mut s = String::new();
        let _ = writeln!(s, "const CHUNK_ENTRIES: u32 = {}u;", self.chunk_entries);
        for i in 0..MAX_CHUNKS {
            let _ = writeln!(
                s,
                "@group({group}) @binding({}) var<storage, {access}> chunk{i}: array<vec4<u32>>;",
                FIRST_BINDING as usize + i
            );
        }
        let switch = |s: &mut String, signature: &str, case: &dyn Fn(usize) -> String, default: &str| {
            let _ = writeln!(
                s,
                "{signature} {{\n    let k = (i % CHUNK_ENTRIES) * 2u;\n    switch i / CHUNK_ENTRIES {{"
            );
            for c in 0..MAX_CHUNKS {
                let _ = writeln!(s, "        case {c}u: {{ {} }}", case(c));
            }
            let _ = writeln!(s, "        default: {{ {default} }}\n    }}\n}}");
        };
        switch(
            &mut s,
            "fn load_entry(i: u32) -> Entry",
            &|c| format!("return Entry(chunk{c}[k], chunk{c}[k + 1u]);"),
            "return Entry(vec4<u32>(0u), vec4<u32>(0u));",
        );
        switch(
            &mut s,
            "fn load_depth(i: u32) -> f32",
            &|c| format!("return bitcast<f32>(chunk{c}[k].w);"),
            "return 0.0;",
        );
        if !read_only {
            switch(
                &mut s,
                "fn store_entry(i: u32, e: Entry)",
                &|c| format!("chunk{c}[k] = e[0]; chunk{c}[k + 1u] = e[1];"),
                "",
            );
        }
        s
    }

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
}

/// One stored fragment, decoded (as `entry.wgsl` encodes it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    pub diffuse: [f32; 3],
    pub depth: f32,
    pub reflectivity: f32,
    pub normal: [f32; 3],
    pub triangle_id: u32,
    /// The eight words as stored, for exact comparisons.
    pub words: [u32; 8],
}

impl Entry {
    pub fn from_words(w: &[u32]) -> Entry {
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
            words: w[..8].try_into().expect("8 words"),
        }
    }

    /// Entry `i` of the words read back from a store.
    pub fn at(words: &[u32], i: usize) -> Entry {
        Entry::from_words(&words[i * 8..i * 8 + 8])
    }
}

/// A whole buffer bound at `binding`.
pub fn bind(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}
