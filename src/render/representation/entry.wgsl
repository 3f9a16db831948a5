// The paper's A-buffer entry (Figure 2), which the paged layout stores: two vec4<u32> (32
// bytes). Word 0: (diffuse.rgb, depth along the projection's axis); word 1: (reflectivity with
// sign(normal.x) in its sign bit (Equation 1), normal.y, normal.z, triangle id). Floats are
// stored as their bits; nothing is quantised. The trace reads the depth and the triangle (it
// meets the triangle exactly and takes the surface from there); entries.rs decodes the rest
// for the tests. The packed layout's lean entry (entry_lean.wgsl) has the same functions.

alias Entry = array<vec4<u32>, 2>;

// Word 1, which a fragment shares among the projections that store it.
fn entry_surface(reflectivity: f32, n: vec3<f32>, triangle_id: u32) -> vec4<u32> {
    let sign_x = select(0u, 0x80000000u, n.x < 0.0);
    return vec4<u32>(bitcast<u32>(reflectivity) | sign_x, bitcast<u32>(n.y), bitcast<u32>(n.z), triangle_id);
}

fn make_entry(diffuse: vec3<f32>, depth: f32, surface: vec4<u32>) -> Entry {
    return Entry(vec4<u32>(bitcast<vec3<u32>>(diffuse), bitcast<u32>(depth)), surface);
}

fn entry_depth(e: Entry) -> f32 {
    return bitcast<f32>(e[0].w);
}

fn entry_triangle(e: Entry) -> u32 {
    return e[1].w;
}
