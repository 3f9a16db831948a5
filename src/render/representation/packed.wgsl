// The packed A-buffers: the same entries as the paged lists (pool.wgsl), stored contiguously
// per texel in texel order and sorted by depth, so that a search reads only the entries in
// its depth window. Built by count, scan, fill, sort, in one array of 3·M² + 1 offsets that
// serves as the counts, the offsets and the fill's cursors in turn:
// 1. the A-buffer pass (abuffer.wgsl) runs with FILL false and counts texel t's fragments in
//    offsets[t + 1];
// 2. an exclusive prefix sum over the 3·M² counts, in place, leaves texel t's start in
//    offsets[t + 1] and the total in the counters (scan_blocks, scan_block_sums, scan_add:
//    blocks of 1024 counts), and counts the texels of two or more entries (the sort queue's
//    length);
// 3. the A-buffer pass runs again with FILL true and writes each fragment at the slot an
//    atomic increment of offsets[t + 1] hands it (no race can lose an entry, and nothing is
//    wasted); the fill leaves offsets[t + 1] at texel t's end, which is texel t + 1's start,
//    so texel t holds entries offsets[t] .. offsets[t + 1];
// 4. queue_sorts queues the texels of two or more entries and sort_texels orders each one's
//    entries by depth (then by triangle, so that the order does not depend on the order in
//    which fragments arrived), one invocation per queued texel (indirect: about a fifth of the
//    texels hold two or more entries);
// 5. index_lists writes what the trace reads instead of the 3·M² + 1 offsets: the lists' index
//    (below), so that the offsets, like the sort queue, need not outlive the build.
// The entry storage (entries.rs) prepends this with the lean entry (entry_lean.wgsl: depth and
// triangle, 8 bytes) and the chunks' accessors.

struct PackedParams {
    // Entries the storage holds.
    capacity: u32,
    // 3·M² (texels of all three projections).
    texels: u32,
    // Scan blocks of 1024 texels.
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
// The index of the lists (step 5; packed_read.wgsl reads it): for each block of 32 texels two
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
// Lists longer than this are sorted by a whole workgroup (sort_long).
const LONG_LIST: u32 = 64u;
const SCAN_BLOCK: u32 = 1024u;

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

var<workgroup> queue_count: atomic<u32>;
var<workgroup> texels_filled: atomic<u32>;
// The scan block's 32 index blocks (8 lanes of 4 texels each): whether each holds entries.
var<workgroup> index_blocks_filled: array<atomic<u32>, 32>;

// Step 2a: each block's local exclusive sums in place of its counts, its total into
// block_sums; the texels of two or more entries counted (one atomic add per workgroup), and
// the index's words (one per texel holding entries, one more per index block holding any). A
// block reads and writes only its own texels' words.
@compute @workgroup_size(256)
fn scan_blocks(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32,
               @builtin(num_workgroups) groups: vec3<u32>) {
    let block = group.x + group.y * groups.x;
    let base = block * SCAN_BLOCK + local * 4u;
    // Outside the box every count is 0 (as cleared) and so is every local sum: nothing to read
    // or write but the block's total.
    let first = block * SCAN_BLOCK;
    if block < packed.blocks && !texels_meet_index_box(first, min(first + SCAN_BLOCK, packed.texels) - 1u) {
        if local == 0u {
            block_sums[block] = 0u;
        }
        return;
    }
    var before = array<u32, 4>(0u, 0u, 0u, 0u);
    var sum = 0u;
    var sorted = 0u;
    var filled = 0u;
    for (var k = 0u; k < 4u; k++) {
        before[k] = sum;
        if block < packed.blocks && base + k < packed.texels {
            let n = atomicLoad(&offsets[base + k + 1u]);
            sum += n;
            sorted += u32(n >= 2u);
            filled += u32(n > 0u);
        }
    }
    atomicAdd(&queue_count, sorted);
    atomicAdd(&texels_filled, filled);
    if filled > 0u {
        atomicOr(&index_blocks_filled[local / (INDEX_BLOCK / 4u)], 1u);
    }
    // (Its barriers make the adds above visible to the lanes that read them below.)
    let lane_base = workgroup_exclusive_scan(local, sum);
    if block < packed.blocks {
        for (var k = 0u; k < 4u; k++) {
            if base + k < packed.texels {
                atomicStore(&offsets[base + k + 1u], lane_base + before[k]);
            }
        }
        if local == 255u {
            block_sums[block] = scan_lanes[255];
            atomicAdd(&packed_counters[QUEUE_NEEDED], atomicLoad(&queue_count));
            atomicAdd(&packed_counters[LIST_WORDS], atomicLoad(&texels_filled));
        }
        if local < SCAN_BLOCK / INDEX_BLOCK && atomicLoad(&index_blocks_filled[local]) != 0u {
            atomicAdd(&packed_counters[LIST_WORDS], 1u);
        }
    }
}

// Step 2b (one workgroup): the blocks' totals into their exclusive sums; the grand total into
// the counters.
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
        atomicStore(&packed_counters[TOTAL], scan_lanes[255] + packed.base);
    }
}

// Step 2c: the block offsets added to the local ones: offsets[t + 1] is texel t's start.
// Only where something reads them: the box's texels and the one before each (whose word is
// its start), and the axes' first texels (the per-axis counts; record_sort).
@compute @workgroup_size(256)
fn scan_add(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>,
            @builtin(num_workgroups) groups: vec3<u32>) {
    let t = id.x + id.y * groups.x * 256u;
    let first = (group.x + group.y * groups.x) * 256u;
    let last = min(first + 256u, packed.texels - 1u);
    let per_axis = packed.side * packed.side;
    let needed = texels_meet_index_box(first, last) || (first + 256u) / per_axis != first / per_axis;
    if t < packed.texels && needed {
        atomicAdd(&offsets[t + 1u], block_sums[t / SCAN_BLOCK] + packed.base);
    }
    if t == 0u {
        atomicStore(&offsets[0], packed.base);
    }
}

var<workgroup> queue_base: u32;

// Step 4a (after the fill): texels of two or more entries queued for the sort (one atomic add
// per workgroup); long lists are few: one atomic add each.
@compute @workgroup_size(256)
fn queue_sorts(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) local: u32,
               @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let t = id.x + id.y * groups.x * 256u;
    // Outside the box no list holds anything (and the scan left its offsets unread).
    let first = (group.x + group.y * groups.x) * 256u;
    if first < packed.texels && !texels_meet_index_box(first, min(first + 256u, packed.texels) - 1u) {
        return;
    }
    var queued = false;
    var slot = 0u;
    // Per texel too: the scan leaves the words of texels outside the box unwritten, so a
    // texel there has no length to read even where its neighbours in the row are inside.
    if t < packed.texels && in_index_box(t) {
        let n = list_length(t);
        queued = n >= 2u && n <= LONG_LIST;
        if n > LONG_LIST {
            sort_queue[arrayLength(&sort_queue) - 1u - atomicAdd(&packed_counters[QUEUED_LONG], 1u)] = t;
        }
        if queued {
            slot = atomicAdd(&queue_count, 1u);
        }
    }
    workgroupBarrier();
    if local == 0u {
        queue_base = atomicAdd(&packed_counters[QUEUED], atomicLoad(&queue_count));
    }
    workgroupBarrier();
    if queued {
        sort_queue[queue_base + slot] = t;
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

// Step 4: each queued short list (2 to LONG_LIST entries) sorted in place, one invocation per
// texel: up to PRIVATE_SORT entries by insertion in private memory (each entry read and
// written once), longer ones by Shell sort. Every loop is bounded by the list's length.
const PRIVATE_SORT: u32 = 16u;

@compute @workgroup_size(256)
fn sort_texels(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = id.x + id.y * groups.x * 256u;
    if k >= atomicLoad(&packed_counters[QUEUED]) {
        return;
    }
    let t = sort_queue[k];
    let begin = atomicLoad(&offsets[t]);
    let n = list_length(t);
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
    shell_sort(begin, n);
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

// Step 4 for a long list (at least WORKGROUP_FROM entries): one workgroup sorts the keys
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

// Step 4 for a long list on a CPU (lavapipe), where a workgroup's barriers cost more than the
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

// Step 5 (after the sort): the lists' index (list_index, above) from the offsets, one
// invocation per index block, over the texels of the box the index covers (elsewhere the
// masks are cleared). A block takes its words with one atomic add, so blocks lie in the
// order they ran; each block's texels lie in texel order.
@compute @workgroup_size(256)
fn index_lists(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let block = id.x + id.y * groups.x * 256u;
    let blocks = (packed.texels + INDEX_BLOCK - 1u) / INDEX_BLOCK;
    if block >= blocks {
        return;
    }
    let first = block * INDEX_BLOCK;
    var mask = 0u;
    let meets = texels_meet_index_box(first, min(first + INDEX_BLOCK, packed.texels) - 1u);
    for (var k = 0u; k < INDEX_BLOCK && meets; k++) {
        if first + k < packed.texels && in_index_box(first + k) && list_length(first + k) > 0u {
            mask |= 1u << k;
        }
    }
    var at = 0u;
    if mask != 0u {
        at = atomicAdd(&packed_counters[LIST_WORDS_TAKEN], countOneBits(mask) + 1u);
    }
    list_index[2u * block] = mask;
    list_index[2u * block + 1u] = at;
    var word = 2u * blocks + at;
    var end = 0u;
    for (var k = 0u; k < INDEX_BLOCK; k++) {
        if (mask & (1u << k)) != 0u {
            list_index[word] = min(atomicLoad(&offsets[first + k]), packed.capacity);
            end = min(atomicLoad(&offsets[first + k + 1u]), packed.capacity);
            word++;
        }
    }
    if mask != 0u {
        list_index[word] = end;
    }
}
