// Read access to the packed A-buffers (the layout of packed.wgsl, read-only), for the trace;
// the entry storage (entries.rs) prepends this with the chunks' load_entry() and load_depth(),
// packed.rs with MOVING_LISTS (whether the moving meshes have lists of their own).

@group(1) @binding(2) var<storage, read> offsets: array<u32>;
// Selective refresh: the moving meshes' lists (after the static entries), which the trace
// walks apart, in the box they are in now (`TraceParams.moving_region`, trace_grid.wgsl).
@group(1) @binding(3) var<storage, read> moving_offsets: array<u32>;
