// Paged per-pixel linked lists in one global pool (Crassin 2010; the paper's §3.2.1), shared
// by the three A-buffer projections. Pages hold 4 entries; page 0 is the null page. Each pixel's
// head word packs (page << 3 | fill). Appends are lock-free (DESIGN.md): claim a slot with a
// compare-exchange on the head, or take a new page with one atomic add on the pool's counter and
// link it in with a compare-exchange. Every failed exchange means another fragment made progress;
// the loop bound only guards against bugs, and give-ups are counted (they must stay 0).
//
// An entry is two vec4<u32> (32 bytes, the paper's Figure 2): (diffuse.rgb, depth) and
// (reflectivity with sign(normal.x) in its sign bit (Equation 1), normal.y, normal.z, triangle
// id), floats stored as their bits. The pool is split across 16 storage bindings
// ("chunks") so that it can outgrow one binding.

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
@group(1) @binding(4) var<storage, read_write> chunk0: array<vec4<u32>>;
@group(1) @binding(5) var<storage, read_write> chunk1: array<vec4<u32>>;
@group(1) @binding(6) var<storage, read_write> chunk2: array<vec4<u32>>;
@group(1) @binding(7) var<storage, read_write> chunk3: array<vec4<u32>>;
@group(1) @binding(8) var<storage, read_write> chunk4: array<vec4<u32>>;
@group(1) @binding(9) var<storage, read_write> chunk5: array<vec4<u32>>;
@group(1) @binding(10) var<storage, read_write> chunk6: array<vec4<u32>>;
@group(1) @binding(11) var<storage, read_write> chunk7: array<vec4<u32>>;
@group(1) @binding(12) var<storage, read_write> chunk8: array<vec4<u32>>;
@group(1) @binding(13) var<storage, read_write> chunk9: array<vec4<u32>>;
@group(1) @binding(14) var<storage, read_write> chunk10: array<vec4<u32>>;
@group(1) @binding(15) var<storage, read_write> chunk11: array<vec4<u32>>;
@group(1) @binding(16) var<storage, read_write> chunk12: array<vec4<u32>>;
@group(1) @binding(17) var<storage, read_write> chunk13: array<vec4<u32>>;
@group(1) @binding(18) var<storage, read_write> chunk14: array<vec4<u32>>;
@group(1) @binding(19) var<storage, read_write> chunk15: array<vec4<u32>>;

fn store_entry(page: u32, fill: u32, a: vec4<u32>, b: vec4<u32>) {
    let chunk = (page - 1u) / pool.chunk_pages;
    let i = (((page - 1u) % pool.chunk_pages) * PAGE_ENTRIES + fill) * 2u;
    switch chunk {
        case 0u: { chunk0[i] = a; chunk0[i + 1u] = b; }
        case 1u: { chunk1[i] = a; chunk1[i + 1u] = b; }
        case 2u: { chunk2[i] = a; chunk2[i + 1u] = b; }
        case 3u: { chunk3[i] = a; chunk3[i + 1u] = b; }
        case 4u: { chunk4[i] = a; chunk4[i + 1u] = b; }
        case 5u: { chunk5[i] = a; chunk5[i + 1u] = b; }
        case 6u: { chunk6[i] = a; chunk6[i + 1u] = b; }
        case 7u: { chunk7[i] = a; chunk7[i + 1u] = b; }
        case 8u: { chunk8[i] = a; chunk8[i + 1u] = b; }
        case 9u: { chunk9[i] = a; chunk9[i + 1u] = b; }
        case 10u: { chunk10[i] = a; chunk10[i + 1u] = b; }
        case 11u: { chunk11[i] = a; chunk11[i + 1u] = b; }
        case 12u: { chunk12[i] = a; chunk12[i + 1u] = b; }
        case 13u: { chunk13[i] = a; chunk13[i + 1u] = b; }
        case 14u: { chunk14[i] = a; chunk14[i + 1u] = b; }
        case 15u: { chunk15[i] = a; chunk15[i + 1u] = b; }
        default: {}
    }
}

// Appends entry (a, b) to the list of head `texel` (axis * M² + row * M + column).
fn append(texel: u32, axis: u32, a: vec4<u32>, b: vec4<u32>) {
    var fresh = 0u; // a page taken from the pool and not yet linked
    var done = false;
    for (var i = 0u; i < APPEND_BOUND; i++) {
        let head = atomicLoad(&heads[texel]);
        let page = head >> 3u;
        let fill = head & 7u;
        if page != 0u && fill < PAGE_ENTRIES {
            let r = atomicCompareExchangeWeak(&heads[texel], head, head + 1u);
            if r.exchanged {
                store_entry(page, fill, a, b);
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
            store_entry(fresh, 0u, a, b);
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
