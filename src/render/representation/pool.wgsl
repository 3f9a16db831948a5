// Paged per-pixel linked lists in one global pool (Crassin 2010; the paper's §3.2.1), shared
// by the three A-buffer projections. Pages hold 4 entries; page 0 is the null page. Each pixel's
// head word packs (page << 3 | fill). Appends are lock-free (docs/ARCHITECTURE.md): claim a slot with a
// compare-exchange on the head, or take a new page with one atomic add on the pool's counter and
// link it in with a compare-exchange. Every failed exchange means another fragment made progress;
// the loop bound only guards against bugs, and give-ups are counted (they must stay 0).
//
// Page p (from 1) holds entries 4·(p − 1)… of the entry storage (entries.rs), which prepends
// this with the entry's encoding (entry.wgsl) and the chunks' store_entry().

const APPEND_BOUND: u32 = 64u;

// Counter slots (see pool.rs).
const REQUESTED_PAGES: u32 = 0u;
const OVERFLOWED: u32 = 1u;
const GAVE_UP: u32 = 2u;
const TAKEN_PAGES: u32 = 4u; // + axis
const LOST_PAGES: u32 = 8u; // + axis
const NONEMPTY_TEXELS: u32 = 12u; // + axis
const HEAD_FILL: u32 = 16u; // + axis

@group(1) @binding(1) var<storage, read_write> heads: array<atomic<u32>>;
@group(1) @binding(2) var<storage, read_write> next_page: array<u32>;
@group(1) @binding(3) var<storage, read_write> pool_counters: array<atomic<u32>>;
fn page_slot(page: u32, fill: u32) -> u32 {
    return (page - 1u) * PAGE_ENTRIES + fill;
}

// Appends entry `e` to the list of head `texel` (axis * M² + row * M + column).
fn append(texel: u32, axis: u32, e: Entry) {
    var fresh = 0u; // a page taken from the pool and not yet linked
    var done = false;
    for (var i = 0u; i < APPEND_BOUND; i++) {
        let head = atomicLoad(&heads[texel]);
        let page = head >> 3u;
        let fill = head & 7u;
        if page != 0u && fill < PAGE_ENTRIES {
            let r = atomicCompareExchangeWeak(&heads[texel], head, head + 1u);
            if r.exchanged {
                store_entry(page_slot(page, fill), e);
                done = true;
                break;
            }
            continue;
        }
        if fresh == 0u {
            let requested = atomicAdd(&pool_counters[REQUESTED_PAGES], 1u) + 1u;
            if requested > pool.capacity_pages {
                atomicAdd(&pool_counters[OVERFLOWED], 1u);
                return;
            }
            fresh = requested;
            atomicAdd(&pool_counters[TAKEN_PAGES + axis], 1u);
        }
        next_page[fresh] = page;
        let r = atomicCompareExchangeWeak(&heads[texel], head, (fresh << 3u) | 1u);
        if r.exchanged {
            store_entry(page_slot(fresh, 0u), e);
            fresh = 0u;
            done = true;
            break;
        }
    }
    if fresh != 0u {
        atomicAdd(&pool_counters[LOST_PAGES + axis], 1u);
    }
    if !done {
        atomicAdd(&pool_counters[GAVE_UP], 1u);
    }
}

var<workgroup> census_nonempty: array<atomic<u32>, 3>;
var<workgroup> census_fill: array<atomic<u32>, 3>;

// Census of the heads: per axis, texels with a list and the fill of their head pages. Every
// page behind a head is full (a page is linked only when the head's page is), so entries =
// 4·(taken − lost) − Σ (4 − head fill).
@compute @workgroup_size(256)
fn census(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) local: u32,
          @builtin(num_workgroups) groups: vec3<u32>) {
    let texel = id.x + id.y * groups.x * 256u;
    if texel < 3u * pool.texels_per_axis {
        let head = atomicLoad(&heads[texel]);
        if head != 0u {
            let axis = texel / pool.texels_per_axis;
            atomicAdd(&census_nonempty[axis], 1u);
            atomicAdd(&census_fill[axis], head & 7u);
        }
    }
    workgroupBarrier();
    if local < 3u {
        let n = atomicLoad(&census_nonempty[local]);
        if n > 0u {
            atomicAdd(&pool_counters[NONEMPTY_TEXELS + local], n);
            atomicAdd(&pool_counters[HEAD_FILL + local], atomicLoad(&census_fill[local]));
        }
    }
}

// The A-buffer pass's store (abuffer.wgsl): the paged layout appends.
fn store_fragment(texel: u32, axis: u32, e: Entry) {
    append(texel, axis, e);
}
