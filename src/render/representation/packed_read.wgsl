// Read access to the packed A-buffers (the layout of packed.wgsl, read-only), for the trace;
// the entry storage (entries.rs) prepends this with the chunks' load_entry() and load_depth(),
// packed.rs with MOVING_LISTS (whether the moving meshes have lists of their own) and
// INDEX_BLOCKS (⌈3·M² / 32⌉).

// The lists' index (`list_index` in packed.wgsl).
@group(1) @binding(2) var<storage, read> lists: array<u32>;
// Selective refresh: the moving meshes' lists (after the static entries), which the trace
// walks apart, in the box they are in now (`TraceParams.moving_region`, trace_grid.wgsl).
@group(1) @binding(3) var<storage, read> moving_lists: array<u32>;

// The last index block of the scene's lists read (its mask and where its words begin): the
// 2D-DDA's next texel is often in the same 32.
var<private> cached_block: u32 = 0xffffffffu;
var<private> cached_index: vec2<u32>;

// Texel t's entries: first, end (equal where it holds none).
fn texel_entries(t: u32, moving: bool) -> vec2<u32> {
    let block = t / 32u;
    var index: vec2<u32>;
    if moving {
        index = vec2<u32>(moving_lists[2u * block], moving_lists[2u * block + 1u]);
    } else {
        if cached_block != block {
            cached_block = block;
            cached_index = vec2<u32>(lists[2u * block], lists[2u * block + 1u]);
        }
        index = cached_index;
    }
    let bit = 1u << (t % 32u);
    if (index.x & bit) == 0u {
        return vec2<u32>(0u);
    }
    let at = 2u * INDEX_BLOCKS + index.y + countOneBits(index.x & (bit - 1u));
    if moving {
        return vec2<u32>(moving_lists[at], moving_lists[at + 1u]);
    }
    return vec2<u32>(lists[at], lists[at + 1u]);
}
