// The packed layout's lean A-buffer entry: (depth along the projection's axis as its bits,
// triangle id), 8 bytes — what the trace reads. The trace meets each entry's triangle exactly
// and takes the hit's normal, colour and reflectance from the triangle there, so the paper's
// diffuse, normal and reflectivity (entry.wgsl, the paged layout's 32 bytes) are not stored.
// The functions are entry.wgsl's, so that the A-buffer pass writes either.

alias Entry = vec2<u32>;

// What a fragment shares among the projections that store it: here only its triangle.
fn entry_surface(reflectivity: f32, n: vec3<f32>, triangle_id: u32) -> u32 {
    return triangle_id;
}

fn make_entry(diffuse: vec3<f32>, depth: f32, surface: u32) -> Entry {
    return Entry(bitcast<u32>(depth), surface);
}

fn entry_depth(e: Entry) -> f32 {
    return bitcast<f32>(e.x);
}

fn entry_triangle(e: Entry) -> u32 {
    return e.y;
}
