// The texel search of the paged layout (pool_read.wgsl): the texel's whole list, page by page,
// every entry filtered by depth (the paper's §3.1.2).

// (`moving` is never true: the paged lists hold the moving meshes' entries with the rest.)
fn search_texel(axis: u32, texel: vec2<u32>, w: vec2<f32>, t_here: f32, t_exit: f32, moving: bool) -> Hit {
    let m = params.grid.abuffer;
    let head = heads[axis * m * m + texel.y * m + texel.x];
    var page = head >> 3u;
    var fill = head & 7u;
    if page == 0u {
        work_empty_texels += 1u;
    }
    var s = texel_search();
    var walked = 0u;
    for (var p = 0u; p < MAX_LIST && page != 0u; p++) {
        for (var slot = 0u; slot < fill; slot++) {
            consider_entry(&s, load_page_entry(page, slot), w, t_here, t_exit);
        }
        work_loaded += fill;
        walked += fill;
        if walked >= MAX_LIST {
            break;
        }
        page = next_page[page];
        fill = PAGE_ENTRIES;
    }
    return texel_result(s);
}
