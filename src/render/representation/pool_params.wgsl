// The pool's shape, shared by pool.wgsl (appends) and pool_read.wgsl (searches).

struct PoolParams {
    capacity_pages: u32,
    texels_per_axis: u32,
    _pad: vec2<u32>,
}

const PAGE_ENTRIES: u32 = 4u;

@group(1) @binding(0) var<uniform> pool: PoolParams;
