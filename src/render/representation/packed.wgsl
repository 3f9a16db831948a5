// The packed A-buffers: the same entries as the paged lists (pool.wgsl), stored contiguously
// per texel in texel order and sorted by depth, so that a search reads only the entries in
// its depth window. Built by count, scan, fill, sort, in one array of 3·M² + 1 offsets that
// serves as the counts, the offsets and the fill's cursors in turn:
// 1. the A-buffer pass (abuffer.wgsl) runs with FILL false and counts texel t's fragments in
//    offsets[t + 1];
// 2. an exclusive prefix sum over the 3·M² counts, in place, leaves texel t's start in
//    offsets[t + 1] and the total in the counters (scan_blocks, scan_block_sums, scan_add:
//    blocks of 32 counts, one invocation each), and counts the texels of two or more entries
//    (the sort queue's length) and the index's words;
// 3. the A-buffer pass runs again with FILL true and writes each fragment at the slot an
//    atomic increment of offsets[t + 1] hands it (no race can lose an entry, and nothing is
//    wasted); the fill leaves offsets[t + 1] at texel t's end, which is texel t + 1's start,
//    so texel t holds entries offsets[t] .. offsets[t + 1];
// 4. index_lists writes what the trace reads instead of the 3·M² + 1 offsets, the lists' index
//    (below), so that the offsets, like the sort queue, need not outlive the build; and queues
//    the texels of two or more entries for the sort (the index holds where lists begin and
//    end, which the sort does not change);
// 5. sort_texels orders each queued texel's entries by depth (then by triangle, so that the
//    order does not depend on the order in which fragments arrived), one invocation per
//    queued texel (indirect: about a fifth of the texels hold two or more entries).
// Every pass over the texels takes a block of 32 per invocation, in order: on llvmpipe an
// invocation costs about what a texel's loads do (an empty dispatch of 3·M² invocations took
// 38 ms at M = 1024), and a workgroup's barriers more (the scan of 3·1024² counts in blocks of
// 1024 by workgroups of 256 lanes took 175 ms, in blocks of 32 one invocation each 33 ms).
// The entry storage (entries.rs) prepends this with the lean entry (entry_lean.wgsl: depth and
// triangle, 8 bytes) and the chunks' accessors.

struct PackedParams {
    // Entries the storage holds.
    capacity: u32,
    // 3·M² (texels of all three projections).
    texels: u32,
    // Blocks of INDEX_BLOCK texels (the scan's and the index's).
    blocks: u32,
    // Where this set's entries start: 0, or (the moving meshes' lists, selective refresh)
    // after the static entries.
    base: u32,
    // The box (A-buffer texels x, y, z; inclusive) whose texels index_lists indexes: the
    // whole A-buffers, or the moving meshes' box now (the only one the trace walks them in).
    index_min: vec3<u32>,
    // M.
    side: u32,
    index_max: vec3<u32>,
}

@group(1) @binding(0) var<uniform> packed: PackedParams;
// 3·M² + 1: counts, then starts, then (after the fill) the offsets; see above.
@group(1) @binding(2) var<storage, read_write> offsets: array<atomic<u32>>;
// Counter slots: see packed.rs.
@group(1) @binding(3) var<storage, read_write> packed_counters: array<atomic<u32>>;
@group(1) @binding(20) var<storage, read_write> block_sums: array<u32>;
// The texels to sort: short lists from the front, long ones from the back (sized from the
// scan's QUEUE_NEEDED).
@group(1) @binding(21) var<storage, read_write> sort_queue: array<u32>;
// The index of the lists (step 4; packed_read.wgsl reads it): for each block of 32 texels two
// words, a mask of the texels that hold entries and where the block's words begin in the
// rest, and there, for each texel of the mask in turn, its first entry, then after the last
// one that texel's end (so texel k of the mask holds entries words[k] .. words[k + 1]).
// 2·⌈3·M² / 32⌉ + (texels holding entries + blocks holding entries) words: about two thirds
// of the offsets' where a third of the texels are empty (sized from the scan's LIST_WORDS).
@group(1) @binding(22) var<storage, read_write> list_index: array<u32>;
// The sort's indirect arguments; its own group, as the sort reads them as such.
@group(2) @binding(0) var<storage, read_write> sort_args: array<u32>;

const OVERFLOWED: u32 = 0u;
// Texels of two or more entries (the scan's count; the queue's length).
const QUEUE_NEEDED: u32 = 1u;
// Texels queued for the sort: short lists from the queue's front, long ones from its back.
const QUEUED: u32 = 2u;
const QUEUED_LONG: u32 = 3u;
// Where the entries end (the scan's total, after the set's base).
const TOTAL: u32 = 7u;
// The index's words after the masks (the scan's count), and those handed out (index_lists).
const LIST_WORDS: u32 = 8u;
const LIST_WORDS_TAKEN: u32 = 9u;
// Texels per block of the index.
const INDEX_BLOCK: u32 = 32u;
// Lists longer than this are sorted by a whole workgroup (sort_long) or one invocation
// (sort_long_serial).
const LONG_LIST: u32 = 64u;
// Texels per block of the scan: one index block, so that the scan counts each block's index
// words.
const SCAN_BLOCK: u32 = INDEX_BLOCK;

override FILL: bool = false;

// The A-buffer pass's store: count (FILL false) or fill (FILL true).
fn store_fragment(texel: u32, axis: u32, e: Entry) {
    let slot = atomicAdd(&offsets[texel + 1u], 1u);
    if !FILL {
        return;
    }
    // Outside the box the scan skipped (the moving meshes' lists: where they are now) a slot
    // would be no slot of this set's: counted as lost rather than written.
    if slot >= packed.capacity || !in_index_box(texel) {
        atomicAdd(&packed_counters[OVERFLOWED], 1u);
        return;
    }
    store_entry(slot, e);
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

// Step 2a: each block's counts into their exclusive sums in place, one invocation per block
// of 32 texels, in order; its total, its texels of two or more entries and its index words
// (one per texel holding entries, one more if any does) into block_sums (packed.blocks words
// each, in that order). A block reads and writes only its own texels' words; outside the box
// every count is 0 (as cleared): nothing to read or write but its totals.
@compute @workgroup_size(256)
fn scan_blocks(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let block = id.x + id.y * groups.x * 256u;
    if block >= packed.blocks {
        return;
    }
    let first = block * SCAN_BLOCK;
    let texels = min(SCAN_BLOCK, packed.texels - first);
    var sum = 0u;
    var sorted = 0u;
    var filled = 0u;
    if texels_meet_index_box(first, first + texels - 1u) {
        for (var k = 0u; k < texels; k++) {
            let n = atomicLoad(&offsets[first + k + 1u]);
            atomicStore(&offsets[first + k + 1u], sum);
            sum += n;
            sorted += u32(n >= 2u);
            filled += u32(n > 0u);
        }
    }
    block_sums[block] = sum;
    block_sums[packed.blocks + block] = sorted;
    block_sums[2u * packed.blocks + block] = filled + u32(filled > 0u);
}

// A lane's share of the blocks in scan_block_sums, at most: 3·8192² / 32 / 256 (A-buffers as
// large as WebGPU's largest render target).
const BLOCKS_PER_LANE: u32 = 24576u;

// Step 2b (one workgroup): the blocks' totals into their exclusive sums; the grand total, the
// texels to sort and the index's words into the counters.
@compute @workgroup_size(256)
fn scan_block_sums(@builtin(local_invocation_index) local: u32) {
    let per_lane = (packed.blocks + 255u) / 256u;
    let first = local * per_lane;
    let last = min(first + per_lane, packed.blocks);
    var sum = 0u;
    var sorted = 0u;
    var words = 0u;
    for (var b = first; b < last && b - first < BLOCKS_PER_LANE; b++) {
        let total = block_sums[b];
        block_sums[b] = sum;
        sum += total;
        sorted += block_sums[packed.blocks + b];
        words += block_sums[2u * packed.blocks + b];
    }
    let lane_base = workgroup_exclusive_scan(local, sum);
    let total = scan_lanes[255];
    workgroupBarrier();
    let sorted_before = workgroup_exclusive_scan(local, sorted);
    let sorted_total = scan_lanes[255];
    workgroupBarrier();
    let words_before = workgroup_exclusive_scan(local, words);
    for (var b = first; b < last && b - first < BLOCKS_PER_LANE; b++) {
        block_sums[b] += lane_base;
    }
    if local == 255u {
        atomicStore(&packed_counters[TOTAL], total + packed.base);
        atomicStore(&packed_counters[QUEUE_NEEDED], sorted_total);
        atomicStore(&packed_counters[LIST_WORDS], words_before + words);
    }
}

// Step 2c: each block's start added to its texels' local ones: offsets[t + 1] is texel t's
// start. Only where something reads them: the box's texels and the one before each (whose
// word is its start), and the axes' first texels (the per-axis counts; record_sort).
@compute @workgroup_size(256)
fn scan_add(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let block = id.x + id.y * groups.x * 256u;
    if block == 0u {
        atomicStore(&offsets[0], packed.base);
    }
    if block >= packed.blocks {
        return;
    }
    let first = block * SCAN_BLOCK;
    let texels = min(SCAN_BLOCK, packed.texels - first);
    let last = first + texels - 1u;
    // The box's texels and the one before each (hence one texel past the block), and the
    // texel before each axis's first.
    let per_axis = packed.side * packed.side;
    let around = texels_meet_index_box(first, min(last + 1u, packed.texels - 1u));
    let needed = around || (last + 1u) / per_axis != first / per_axis;
    let start = block_sums[block] + packed.base;
    for (var k = 0u; k < texels && needed; k++) {
        atomicAdd(&offsets[first + k + 1u], start);
    }
}

// The sorts' dispatches: one invocation per short list; one workgroup per long one
// (sort_long), or one invocation (sort_long_serial).
@compute @workgroup_size(1)
fn prepare_sort() {
    let groups = (atomicLoad(&packed_counters[QUEUED]) + 255u) / 256u;
    sort_args[0] = min(groups, 65535u);
    sort_args[1] = (groups + 65534u) / 65535u;
    sort_args[2] = 1u;
    let long_lists = atomicLoad(&packed_counters[QUEUED_LONG]);
    sort_args[4] = min(long_lists, 65535u);
    sort_args[5] = (long_lists + 65534u) / 65535u;
    sort_args[6] = 1u;
    let serial_groups = (long_lists + 63u) / 64u;
    sort_args[8] = min(serial_groups, 65535u);
    sort_args[9] = (serial_groups + 65534u) / 65535u;
    sort_args[10] = 1u;
}

// Whether entry a goes before entry b: by depth, then by triangle (a total order, so that the
// sorted list is unique: one triangle leaves one fragment per texel and depth).
fn entry_before(a: Entry, b: Entry) -> bool {
    let da = entry_depth(a);
    let db = entry_depth(b);
    if da != db {
        return da < db;
    }
    return entry_triangle(a) < entry_triangle(b);
}

// The entries of texel t that the storage holds (all of them unless it overflowed).
fn list_length(t: u32) -> u32 {
    return min(atomicLoad(&offsets[t + 1u]), packed.capacity) - min(atomicLoad(&offsets[t]), packed.capacity);
}

// Step 5: each queued short list (2 to LONG_LIST entries) sorted in place, one invocation per
// texel, by insertion in private memory: each entry read and written once (a Shell sort in
// the entries, which lists of 17 to 64 took before, cost Sponza's sort about 200 ms more on
// llvmpipe). Every loop is bounded by the list's length.
@compute @workgroup_size(256)
fn sort_texels(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = id.x + id.y * groups.x * 256u;
    if k >= atomicLoad(&packed_counters[QUEUED]) {
        return;
    }
    let t = sort_queue[k];
    let begin = atomicLoad(&offsets[t]);
    let n = list_length(t);
    if n < 2u || n > LONG_LIST {
        return;
    }
    var list: array<Entry, LONG_LIST>;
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
}

// Shell sort of the list at `begin` in place, with Knuth's gaps (1, 4, 13, 40, …).
fn shell_sort(begin: u32, n: u32) {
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

// Step 5 for a long list (at least WORKGROUP_FROM entries): one workgroup sorts the keys
// (depth, position) in workgroup memory with a bitonic network, then moves each entry once;
// each invocation's loops stay short. Lists of more than LONG_KEYS entries (a texel holding a
// long edge-on row in every projection at a large M) fall back to one invocation's Shell sort,
// which on llvmpipe can stop short of sorted (see sort_long_serial).
override WORKGROUP_FROM: u32 = 65u;
var<workgroup> long_keys: array<vec2<u32>, LONG_KEYS>;
var<workgroup> long_list: vec2<u32>;

const PADDING: u32 = 0xffffffffu;
const MOVED: u32 = 0x80000000u;

// Whether key a (depth bits, position) goes before key b of the list at `begin`; padding last.
fn long_before(begin: u32, a: vec2<u32>, b: vec2<u32>) -> bool {
    if a.y == PADDING || b.y == PADDING {
        return b.y == PADDING && a.y != PADDING;
    }
    let da = bitcast<f32>(a.x);
    let db = bitcast<f32>(b.x);
    if da != db {
        return da < db;
    }
    return entry_before(load_entry(begin + a.y), load_entry(begin + b.y));
}

// Moves per invocation when the entries are placed: LONG_KEYS / 256.
const LONG_MOVES: u32 = LONG_KEYS / 256u;

@compute @workgroup_size(256)
fn sort_long(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32,
             @builtin(num_workgroups) groups: vec3<u32>) {
    let k = group.x + group.y * groups.x;
    if local == 0u {
        var list = vec2<u32>(0u, 0u);
        if k < atomicLoad(&packed_counters[QUEUED_LONG]) {
            let t = sort_queue[arrayLength(&sort_queue) - 1u - k];
            list = vec2<u32>(atomicLoad(&offsets[t]), list_length(t));
        }
        long_list = list;
    }
    let list = workgroupUniformLoad(&long_list);
    let begin = list.x;
    let n = list.y;
    if n < max(WORKGROUP_FROM, 2u) {
        return;
    }
    if n > LONG_KEYS {
        if local == 0u {
            shell_sort(begin, n);
        }
        return;
    }
    var size = 2u;
    for (var k = 0u; k < 16u && size < n; k++) {
        size <<= 1u;
    }
    for (var i = local; i < size; i += 256u) {
        var key = vec2<u32>(0x7f800000u, PADDING);
        if i < n {
            key = vec2<u32>(bitcast<u32>(load_depth(begin + i)), i);
        }
        long_keys[i] = key;
    }
    workgroupBarrier();
    // Bitonic merges of runs of `run`, compare-exchanges `stride` apart.
    for (var run = 2u; run <= size; run <<= 1u) {
        for (var stride = run >> 1u; stride > 0u; stride >>= 1u) {
            for (var j = local; j < size / 2u; j += 256u) {
                let i = 2u * stride * (j / stride) + j % stride;
                let a = long_keys[i];
                let b = long_keys[i + stride];
                let ascending = (i & run) == 0u;
                if long_before(begin, b, a) == ascending {
                    long_keys[i] = b;
                    long_keys[i + stride] = a;
                }
            }
            workgroupBarrier();
        }
    }
    // Position p takes the entry at long_keys[p].y: every entry read, then every one written.
    var moved: array<Entry, LONG_MOVES>;
    for (var c = 0u; c < LONG_MOVES; c++) {
        let p = local + 256u * c;
        if p < n {
            moved[c] = load_entry(begin + long_keys[p].y);
        }
    }
    storageBarrier();
    workgroupBarrier();
    for (var c = 0u; c < LONG_MOVES; c++) {
        let p = local + 256u * c;
        if p < n {
            store_entry(begin + p, moved[c]);
        }
    }
}

// Step 5 for a long list on a CPU (lavapipe), where a workgroup's barriers cost more than the
// sort: one invocation per long list of up to SERIAL_KEYS entries sorts the keys in its own
// memory (Shell sort), then moves each entry once along the permutation's cycles. Longer lists
// are left to sort_long: llvmpipe ends an invocation's loops after 65,535 iterations in all
// (LP_MAX_TGSI_LOOP_ITERATIONS), which one invocation's sort of a longer list can exceed, and a
// larger private array takes it minutes to compile.
const SERIAL_KEYS: u32 = 256u;

@compute @workgroup_size(64)
fn sort_long_serial(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = id.x + id.y * groups.x * 64u;
    if k >= atomicLoad(&packed_counters[QUEUED_LONG]) {
        return;
    }
    let t = sort_queue[arrayLength(&sort_queue) - 1u - k];
    let begin = atomicLoad(&offsets[t]);
    let n = list_length(t);
    if n > SERIAL_KEYS {
        return;
    }
    var keys: array<vec2<u32>, SERIAL_KEYS>;
    // A long list is mostly a surface seen edge-on, rasterized in order: its depths run one
    // way. Reversed where most steps go down, it is nearly sorted, which Shell sort passes over
    // at a few compares per entry.
    var descents = 0u;
    for (var i = 0u; i < n; i++) {
        keys[i] = vec2<u32>(bitcast<u32>(load_depth(begin + i)), i);
        if i > 0u && bitcast<f32>(keys[i].x) < bitcast<f32>(keys[i - 1u].x) {
            descents += 1u;
        }
    }
    if 2u * descents > n {
        for (var i = 0u; i < n / 2u; i++) {
            let swap = keys[i];
            keys[i] = keys[n - 1u - i];
            keys[n - 1u - i] = swap;
        }
    }
    var gap = 1u;
    for (var g = 0u; g < 20u && gap < n / 3u; g++) {
        gap = 3u * gap + 1u;
    }
    for (var g = 0u; g < 21u && gap > 0u; g++) {
        for (var i = gap; i < n; i++) {
            let key = keys[i];
            var j = i;
            for (var steps = 0u; steps < n && j >= gap && long_before(begin, key, keys[j - gap]); steps++) {
                keys[j] = keys[j - gap];
                j -= gap;
            }
            keys[j] = key;
        }
        gap /= 3u;
    }
    // Position p takes the entry at keys[p].y: follow each cycle once (MOVED marks the done).
    for (var start = 0u; start < n; start++) {
        if (keys[start].y & MOVED) != 0u || keys[start].y == start {
            continue;
        }
        let held = load_entry(begin + start);
        var p = start;
        for (var steps = 0u; steps < n; steps++) {
            let source = keys[p].y;
            keys[p].y = source | MOVED;
            if source == start {
                store_entry(begin + p, held);
                break;
            }
            store_entry(begin + p, load_entry(begin + source));
            p = source;
        }
    }
}

// The box the index covers (PackedParams) in the projection down `axis` (grid.wgsl's
// to_uvw): its (u, v) from, to, inclusive.
fn index_box_uv(axis: u32) -> vec4<u32> {
    switch axis {
        case 0u: { return vec4<u32>(packed.index_min.yz, packed.index_max.yz); }
        case 1u: { return vec4<u32>(packed.index_min.zx, packed.index_max.zx); }
        default: { return vec4<u32>(packed.index_min.xy, packed.index_max.xy); }
    }
}

// Texel t's axis and (u, v).
fn texel_uv(t: u32) -> vec3<u32> {
    let per_axis = packed.side * packed.side;
    return vec3<u32>(t / per_axis, t % packed.side, (t % per_axis) / packed.side);
}

fn in_index_box(t: u32) -> bool {
    let at = texel_uv(t);
    let b = index_box_uv(at.x);
    return all(at.yz >= b.xy) && all(at.yz <= b.zw);
}

// Whether texels `first` … `last` may include texels of the box, without a test per texel
// (the moving meshes' box is a small part of the A-buffers): in one row, whether the row and
// the columns meet the box's; over several rows of one axis, whether the rows do; over two
// axes, yes.
fn texels_meet_index_box(first: u32, last: u32) -> bool {
    let a = texel_uv(first);
    let z = texel_uv(last);
    if a.x != z.x {
        return true;
    }
    let b = index_box_uv(a.x);
    if a.z != z.z {
        return z.z >= b.y && a.z <= b.w;
    }
    return a.z >= b.y && a.z <= b.w && z.y >= b.x && a.y <= b.z;
}

// Step 4 (after the fill): the lists' index (list_index, above) from the offsets, one
// invocation per index block, over the texels of the box the index covers (elsewhere the
// masks are cleared); and the texels of two or more entries queued for the sort, short lists
// from the queue's front (one atomic add per block), long ones from its back (one each: they
// are few). A block takes its words with one atomic add, so blocks lie in the order they ran;
// each block's texels lie in texel order.
@compute @workgroup_size(256)
fn index_lists(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let block = id.x + id.y * groups.x * 256u;
    if block >= packed.blocks {
        return;
    }
    let first = block * INDEX_BLOCK;
    let texels = min(INDEX_BLOCK, packed.texels - first);
    var mask = 0u;
    var short_lists = 0u;
    let meets = texels_meet_index_box(first, first + texels - 1u);
    for (var k = 0u; k < texels && meets; k++) {
        if in_index_box(first + k) {
            let n = list_length(first + k);
            if n > 0u {
                mask |= 1u << k;
            }
            short_lists += u32(n >= 2u && n <= LONG_LIST);
            if n > LONG_LIST {
                let slot = atomicAdd(&packed_counters[QUEUED_LONG], 1u);
                sort_queue[arrayLength(&sort_queue) - 1u - slot] = first + k;
            }
        }
    }
    var at = 0u;
    var queued = 0u;
    if mask != 0u {
        at = atomicAdd(&packed_counters[LIST_WORDS_TAKEN], countOneBits(mask) + 1u);
    }
    if short_lists != 0u {
        queued = atomicAdd(&packed_counters[QUEUED], short_lists);
    }
    list_index[2u * block] = mask;
    list_index[2u * block + 1u] = at;
    var word = 2u * packed.blocks + at;
    var begin = 0u;
    for (var k = 0u; k < INDEX_BLOCK; k++) {
        if (mask & (1u << k)) != 0u {
            begin = min(atomicLoad(&offsets[first + k]), packed.capacity);
            list_index[word] = begin;
            word++;
            let end = min(atomicLoad(&offsets[first + k + 1u]), packed.capacity);
            let n = end - begin;
            if n >= 2u && n <= LONG_LIST {
                sort_queue[queued] = first + k;
                queued++;
            }
            begin = end;
        }
    }
    if mask != 0u {
        list_index[word] = begin;
    }
}
