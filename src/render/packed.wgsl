// The packed A-buffers: the same entries as the paged lists (pool.wgsl), stored contiguously
// per texel in texel order and sorted by depth, so that a search reads only the entries in
// its depth window. Built by count, scan, fill, sort:
// 1. the A-buffer pass (abuffer.wgsl) runs with FILL false and counts fragments per texel;
// 2. an exclusive prefix sum over the 3·M² counts gives each texel its offset and the total
//    (scan_blocks, scan_block_sums, scan_add: blocks of 1024 counts);
// 3. the A-buffer pass runs again with FILL true and writes each fragment at its texel's offset
//    plus a slot taken by an atomic decrement of the count (no race can lose an entry, and
//    nothing is wasted);
// 4. sort_texels orders each texel's entries by depth (then by their other words, so that the
//    order does not depend on the order in which fragments arrived).
// The entry storage (entries.rs) prepends this with entry.wgsl and the chunks' accessors.

struct PackedParams {
    // Entries the storage holds.
    capacity: u32,
    // 3·M² (texels of all three projections).
    texels: u32,
    // Scan blocks of 1024 texels.
    blocks: u32,
    _pad: u32,
}

@group(1) @binding(0) var<uniform> packed: PackedParams;
@group(1) @binding(1) var<storage, read_write> counts: array<atomic<u32>>;
// 3·M² + 1: texel t holds entries offsets[t] .. offsets[t + 1].
@group(1) @binding(2) var<storage, read_write> offsets: array<u32>;
// Counter slots: see packed.rs.
@group(1) @binding(3) var<storage, read_write> packed_counters: array<atomic<u32>>;
@group(1) @binding(20) var<storage, read_write> block_sums: array<u32>;

const OVERFLOWED: u32 = 0u;
const MISCOUNTED: u32 = 1u;
const SCAN_BLOCK: u32 = 1024u;

override FILL: bool = false;

// The A-buffer pass's store: count (FILL false) or fill (FILL true).
fn store_fragment(texel: u32, axis: u32, e: Entry) {
    if !FILL {
        atomicAdd(&counts[texel], 1u);
        return;
    }
    let begin = offsets[texel];
    let slot = atomicSub(&counts[texel], 1u) - 1u;
    // A fragment the count did not see (it cannot happen: the same rasterization) is dropped
    // and counted rather than written over a neighbour's entries.
    if slot >= offsets[texel + 1u] - begin {
        atomicAdd(&packed_counters[MISCOUNTED], 1u);
        return;
    }
    if begin + slot >= packed.capacity {
        atomicAdd(&packed_counters[OVERFLOWED], 1u);
        return;
    }
    store_entry(begin + slot, e);
}

var<workgroup> scan_lanes: array<u32, 256>;

// The exclusive prefix sum of `value` over the workgroup's 256 lanes (Hillis & Steele), and
// the total in scan_lanes[255].
fn workgroup_exclusive_scan(local: u32, value: u32) -> u32 {
    scan_lanes[local] = value;
    workgroupBarrier();
    for (var step = 1u; step < 256u; step <<= 1u) {
        var before = 0u;
        if local >= step {
            before = scan_lanes[local - step];
        }
        workgroupBarrier();
        scan_lanes[local] += before;
        workgroupBarrier();
    }
    return scan_lanes[local] - value;
}

// Step 2a: each block's local exclusive sums into offsets, its total into block_sums.
@compute @workgroup_size(256)
fn scan_blocks(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32,
               @builtin(num_workgroups) groups: vec3<u32>) {
    let block = group.x + group.y * groups.x;
    let base = block * SCAN_BLOCK + local * 4u;
    var before = array<u32, 4>(0u, 0u, 0u, 0u);
    var sum = 0u;
    for (var k = 0u; k < 4u; k++) {
        before[k] = sum;
        if base + k < packed.texels {
            sum += atomicLoad(&counts[base + k]);
        }
    }
    let lane_base = workgroup_exclusive_scan(local, sum);
    if block < packed.blocks {
        for (var k = 0u; k < 4u; k++) {
            if base + k < packed.texels {
                offsets[base + k] = lane_base + before[k];
            }
        }
        if local == 255u {
            block_sums[block] = scan_lanes[255];
        }
    }
}

// Step 2b (one workgroup): the blocks' totals into their exclusive sums; the grand total into
// offsets[3·M²].
@compute @workgroup_size(256)
fn scan_block_sums(@builtin(local_invocation_index) local: u32) {
    let per_lane = (packed.blocks + 255u) / 256u;
    let first = local * per_lane;
    var sum = 0u;
    for (var k = 0u; k < per_lane; k++) {
        let b = first + k;
        if b < packed.blocks {
            let total = block_sums[b];
            block_sums[b] = sum;
            sum += total;
        }
    }
    let lane_base = workgroup_exclusive_scan(local, sum);
    for (var k = 0u; k < per_lane; k++) {
        let b = first + k;
        if b < packed.blocks {
            block_sums[b] += lane_base;
        }
    }
    if local == 255u {
        offsets[packed.texels] = scan_lanes[255];
    }
}

// Step 2c: block offsets added to the local ones.
@compute @workgroup_size(256)
fn scan_add(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let t = id.x + id.y * groups.x * 256u;
    if t < packed.texels {
        offsets[t] += block_sums[t / SCAN_BLOCK];
    }
}

// Whether entry a goes before entry b: by depth, then by the other words (a total order, so
// that the sorted list is unique).
fn entry_before(a: Entry, b: Entry) -> bool {
    let da = entry_depth(a);
    let db = entry_depth(b);
    if da != db {
        return da < db;
    }
    if a[1].w != b[1].w {
        return a[1].w < b[1].w;
    }
    let same_diffuse = all(a[0].xyz == b[0].xyz);
    let ka = select(a[0].xyz, a[1].xyz, same_diffuse);
    let kb = select(b[0].xyz, b[1].xyz, same_diffuse);
    if ka.x != kb.x {
        return ka.x < kb.x;
    }
    if ka.y != kb.y {
        return ka.y < kb.y;
    }
    return ka.z < kb.z;
}

// Step 4: each texel's entries sorted in place, one invocation per texel. Lists are short
// (a few to a few tens of entries) with a long tail (a surface seen edge-on): a list of up to
// PRIVATE_SORT entries is sorted by insertion in private memory (each entry read and written
// once); a longer one by Shell sort in place with Knuth's gaps (1, 4, 13, 40, …), which stays
// sub-quadratic on the tail. Every loop is bounded by the list's length.
const PRIVATE_SORT: u32 = 16u;

@compute @workgroup_size(256)
fn sort_texels(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let t = id.x + id.y * groups.x * 256u;
    if t >= packed.texels {
        return;
    }
    let begin = offsets[t];
    let n = min(offsets[t + 1u], packed.capacity) - min(begin, packed.capacity);
    if n < 2u {
        return;
    }
    if n <= PRIVATE_SORT {
        var list: array<Entry, PRIVATE_SORT>;
        for (var i = 0u; i < n; i++) {
            let e = load_entry(begin + i);
            var j = i;
            for (; j > 0u && entry_before(e, list[j - 1u]); j--) {
                list[j] = list[j - 1u];
            }
            list[j] = e;
        }
        for (var i = 0u; i < n; i++) {
            store_entry(begin + i, list[i]);
        }
        return;
    }
    var gap = 1u;
    for (var k = 0u; k < 20u && gap < n / 3u; k++) {
        gap = 3u * gap + 1u;
    }
    for (var k = 0u; k < 21u && gap > 0u; k++) {
        for (var i = gap; i < n; i++) {
            let e = load_entry(begin + i);
            var j = i;
            for (var steps = 0u; steps < n && j >= gap; steps++) {
                let prev = load_entry(begin + j - gap);
                if !entry_before(e, prev) {
                    break;
                }
                store_entry(begin + j, prev);
                j -= gap;
            }
            if j != i {
                store_entry(begin + j, e);
            }
        }
        gap /= 3u;
    }
}
