// Read access to the A-buffer pool (the layout of pool.wgsl, read-only), for the trace; the
// entry storage (entries.rs) prepends this with the chunks' load_entry().

@group(1) @binding(1) var<storage, read> heads: array<u32>;
@group(1) @binding(2) var<storage, read> next_page: array<u32>;

fn load_page_entry(page: u32, slot: u32) -> Entry {
    return load_entry((page - 1u) * PAGE_ENTRIES + slot);
}

// The paged lists hold the moving meshes' entries with the rest (trace_grid.wgsl).
const MOVING_LISTS: bool = false;
