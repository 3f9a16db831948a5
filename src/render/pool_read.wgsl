// Read access to the A-buffer pool (the layout of pool.wgsl, read-only), for the trace.


@group(1) @binding(1) var<storage, read> heads: array<u32>;
@group(1) @binding(2) var<storage, read> next_page: array<u32>;
@group(1) @binding(4) var<storage, read> chunk0: array<vec4<u32>>;
@group(1) @binding(5) var<storage, read> chunk1: array<vec4<u32>>;
@group(1) @binding(6) var<storage, read> chunk2: array<vec4<u32>>;
@group(1) @binding(7) var<storage, read> chunk3: array<vec4<u32>>;
@group(1) @binding(8) var<storage, read> chunk4: array<vec4<u32>>;
@group(1) @binding(9) var<storage, read> chunk5: array<vec4<u32>>;
@group(1) @binding(10) var<storage, read> chunk6: array<vec4<u32>>;
@group(1) @binding(11) var<storage, read> chunk7: array<vec4<u32>>;
@group(1) @binding(12) var<storage, read> chunk8: array<vec4<u32>>;
@group(1) @binding(13) var<storage, read> chunk9: array<vec4<u32>>;
@group(1) @binding(14) var<storage, read> chunk10: array<vec4<u32>>;
@group(1) @binding(15) var<storage, read> chunk11: array<vec4<u32>>;
@group(1) @binding(16) var<storage, read> chunk12: array<vec4<u32>>;
@group(1) @binding(17) var<storage, read> chunk13: array<vec4<u32>>;
@group(1) @binding(18) var<storage, read> chunk14: array<vec4<u32>>;
@group(1) @binding(19) var<storage, read> chunk15: array<vec4<u32>>;

fn load_entry(page: u32, slot: u32) -> array<vec4<u32>, 2> {
    let chunk = (page - 1u) / pool.chunk_pages;
    let i = (((page - 1u) % pool.chunk_pages) * PAGE_ENTRIES + slot) * 2u;
    switch chunk {
        case 0u: { return array<vec4<u32>, 2>(chunk0[i], chunk0[i + 1u]); }
        case 1u: { return array<vec4<u32>, 2>(chunk1[i], chunk1[i + 1u]); }
        case 2u: { return array<vec4<u32>, 2>(chunk2[i], chunk2[i + 1u]); }
        case 3u: { return array<vec4<u32>, 2>(chunk3[i], chunk3[i + 1u]); }
        case 4u: { return array<vec4<u32>, 2>(chunk4[i], chunk4[i + 1u]); }
        case 5u: { return array<vec4<u32>, 2>(chunk5[i], chunk5[i + 1u]); }
        case 6u: { return array<vec4<u32>, 2>(chunk6[i], chunk6[i + 1u]); }
        case 7u: { return array<vec4<u32>, 2>(chunk7[i], chunk7[i + 1u]); }
        case 8u: { return array<vec4<u32>, 2>(chunk8[i], chunk8[i + 1u]); }
        case 9u: { return array<vec4<u32>, 2>(chunk9[i], chunk9[i + 1u]); }
        case 10u: { return array<vec4<u32>, 2>(chunk10[i], chunk10[i + 1u]); }
        case 11u: { return array<vec4<u32>, 2>(chunk11[i], chunk11[i + 1u]); }
        case 12u: { return array<vec4<u32>, 2>(chunk12[i], chunk12[i + 1u]); }
        case 13u: { return array<vec4<u32>, 2>(chunk13[i], chunk13[i + 1u]); }
        case 14u: { return array<vec4<u32>, 2>(chunk14[i], chunk14[i + 1u]); }
        case 15u: { return array<vec4<u32>, 2>(chunk15[i], chunk15[i + 1u]); }
        default: { return array<vec4<u32>, 2>(vec4<u32>(0u), vec4<u32>(0u)); }
    }
}
