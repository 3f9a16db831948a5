// The texel search of the packed layout (packed_read.wgsl): the texel's entries are sorted by
// depth, so a binary search finds the first one at or past the ray's depth window and the
// search reads on only while entries stay inside it (the paper's "linear + binary search",
// §3.1.2). The probes of the binary search count as entries loaded. `moving`: the moving
// meshes' lists (selective refresh; trace_grid.wgsl's second walk) instead of the scene's.

fn search_texel(axis: u32, texel: vec2<u32>, w: vec2<f32>, t_here: f32, t_exit: f32, moving: bool) -> Hit {
    let m = params.grid.abuffer;
    let t = axis * m * m + texel.y * m + texel.x;
    let entries = texel_entries(t, moving);
    var lo = entries.x;
    let end = entries.y;
    if lo == end {
        work_empty_texels += 1u;
    }
    var hi = end;
    // The first entry with depth >= w.x (32 halvings cover any u32 range).
    for (var k = 0u; k < 32u && lo < hi; k++) {
        let mid = lo + (hi - lo) / 2u;
        work_loaded += 1u;
        if load_depth(mid) < w.x {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    var s = texel_search();
    for (var i = lo; i < end && i - lo < MAX_LIST; i++) {
        let e = load_entry(i);
        work_loaded += 1u;
        if entry_depth(e) > w.y {
            break;
        }
        consider_entry(&s, e, w, t_here, t_exit);
    }
    return texel_result(s);
}
