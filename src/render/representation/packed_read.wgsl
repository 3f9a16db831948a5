// Read access to the packed A-buffers (the layout of packed.wgsl, read-only), for the trace;
// the entry storage (entries.rs) prepends this with the chunks' load_entry() and load_depth(),
// packed.rs with MOVING_LISTS (whether the moving meshes have lists of their own) and
// INDEX_BLOCKS (⌈3·M² / 32⌉).

// The lists' index (`list_index` in packed.wgsl).
@group(1) @binding(2) var<storage, read> lists: array<u32>;
// Selective refresh: the moving meshes' lists (after the static entries), which the trace
// walks apart, in the box they are in now (`TraceParams.moving_region`, trace_grid.wgsl).
@group(1) @binding(3) var<storage, read> moving_lists: array<u32>;

fn list_word(i: u32, moving: bool) -> u32 {
    if moving {
        return moving_lists[i];
    }
    return lists[i];
}

// Texel t's entries: first, end (equal where it holds none).
fn texel_entries(t: u32, moving: bool) -> vec2<u32> {
    let block = t / 32u;
    let mask = list_word(2u * block, moving);
    let bit = 1u << (t % 32u);
    if (mask & bit) == 0u {
        return vec2<u32>(0u);
    }
    let at = 2u * INDEX_BLOCKS + list_word(2u * block + 1u, moving) + countOneBits(mask & (bit - 1u));
    return vec2<u32>(list_word(at, moving), list_word(at + 1u, moving));
}
