// Read access to the packed A-buffers (the layout of packed.wgsl, read-only), for the trace;
// the entry storage (entries.rs) prepends this with the chunks' load_entry() and load_depth(),
// packed.rs with MOVING_LISTS (whether the moving meshes have lists of their own).

@group(1) @binding(2) var<storage, read> offsets: array<u32>;
// Selective refresh: the moving meshes' lists (after the static entries), and the box they
// are in now (min, max; A-buffer texels), which the trace walks apart (trace_grid.wgsl).
@group(1) @binding(1) var<storage, read> moving_region: array<vec4<f32>, 2>;
@group(1) @binding(3) var<storage, read> moving_offsets: array<u32>;
