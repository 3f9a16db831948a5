// One vertex of the scene's triangle soup as a storage buffer holds it (`GpuVertex` in
// scene_gpu.rs): the passes that pull vertices (voxels) or move them (animate) read this.

struct Vertex {
    position: vec3<f32>,
    triangle_id: u32,
    normal: vec3<f32>,
    material: u32,
    uv: vec2<f32>,
    // Index of the vertex's mesh: its row of the animation's transforms.
    mesh: u32,
    // Not this vertex's own: the first vertex of the triangle whose id is this vertex's index
    // (`GpuVertex::first_of_triangle`), the table by which the trace finds a hit's vertices.
    first_of_triangle: u32,
}
