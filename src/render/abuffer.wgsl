// The fine layer (the paper's §3.1.1, §3.2.1): three orthographic projections of the scene box,
// down x, y and z, at M² texels, each a per-texel linked list of every fragment. In dominant-axis
// mode (the paper) a fragment is stored only in the projection its voxel names; in all-axes mode
// (Hu et al. 2014) in all three. Textures are sampled and alpha-tested here, as in the G-buffer.
// Prepended by shading.wgsl (group 0), material.wgsl (group 2), grid.wgsl and pool.wgsl
// (group 1).

@group(3) @binding(0) var<uniform> grid: Grid;
@group(3) @binding(1) var<storage, read> voxel_states: array<u32>;

struct Fragment {
    @builtin(position) clip: vec4<f32>,
    // Depth along the projection axis, in texels.
    @location(0) depth: f32,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) triangle_id: u32,
    @location(4) @interpolate(flat) material: u32,
}

@vertex
fn vs_main(v: VertexIn) -> Fragment {
    let m = f32(grid.abuffer);
    let g = to_uvw((v.position - grid.box_min) * (m / grid.box_size), grid.axis);
    var out: Fragment;
    out.clip = vec4<f32>(g.x / m * 2.0 - 1.0, 1.0 - g.y / m * 2.0, 0.5, 1.0);
    out.depth = g.z;
    out.normal = v.normal;
    out.uv = v.uv;
    out.triangle_id = v.triangle_id;
    out.material = v.material;
    return out;
}

@fragment
fn fs_main(in: Fragment) -> @location(0) vec4<f32> {
    let material = materials[in.material];
    let diffuse = material_diffuse(material, in.uv);
    let c = in.clip.xy; // the texel centre, in texels
    // The voxel of this fragment's sample point.
    let last = f32(grid.voxels - 1u);
    let cell_uvw = clamp(floor(vec3<f32>(c, in.depth) * (f32(grid.voxels) / f32(grid.abuffer))), vec3<f32>(0.0), vec3<f32>(last));
    let cell = from_uvw(vec3<u32>(cell_uvw), grid.axis);
    if grid.all_axes == 0u && dominant_axis(voxel_states[voxel_index(cell, grid.voxels)]) != grid.axis {
        return vec4<f32>(0.0);
    }
    let n = unit_normal(in.normal);
    let sign_x = select(0u, 0x80000000u, n.x < 0.0);
    let a = vec4<u32>(bitcast<vec3<u32>>(diffuse), bitcast<u32>(in.depth));
    let b = vec4<u32>(bitcast<u32>(material.reflectivity) | sign_x, bitcast<u32>(n.y), bitcast<u32>(n.z), in.triangle_id);
    let m = grid.abuffer;
    append(grid.axis * m * m + u32(c.y) * m + u32(c.x), grid.axis, a, b);
    return vec4<f32>(0.0);
}
