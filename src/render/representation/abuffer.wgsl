// The fine layer (the paper's §3.1.1, §3.2.1): three orthographic projections of the scene box,
// down x, y and z, at M² texels, each a per-texel linked list of fragments.
// One draw: as in the voxel pass (and the paper's geometry shader), each triangle is projected
// along its own dominant axis — pulled by vertex_index / 3 — and rasterized at M², so that its
// fragments sample the surface like an M³ voxelization (the paper's "voxel-like end result"),
// here conservatively: every texel the triangle overlaps (see fs_main).
// Each fragment is then a point that every A-buffer can hold: in dominant-axis mode (the paper)
// it is stored only in the projection its coarse voxel names, in all-axes mode (Hu et al. 2014)
// in all three — so dominant mode keeps exactly a third of the entries (§4.2, Table 1).
// Textures are sampled and alpha-tested here, as in the G-buffer.
// Each layout stores through its own store_fragment(texel, axis, entry): pool.wgsl appends to
// the paged lists, packed.wgsl counts or fills. Prepended by shading.wgsl (group 0),
// material.wgsl (group 2), grid.wgsl, vertex.wgsl and the layout's store (group 1).

@group(3) @binding(0) var<uniform> grid: Grid;
@group(3) @binding(1) var<storage, read> voxel_states: array<u32>;
@group(3) @binding(2) var<storage, read> vertices: array<Vertex>;

struct Fragment {
    @builtin(position) clip: vec4<f32>,
    // The triangle's first vertex and the axis it is rasterized along.
    @location(0) @interpolate(flat) first_vertex: u32,
    @location(1) @interpolate(flat) axis: u32,
}

// The triangle (p0, p1, p2) in A-buffer texels down `axis`.
fn triangle_uvw(p0: vec3<f32>, p1: vec3<f32>, p2: vec3<f32>, axis: u32) -> array<vec3<f32>, 3> {
    let scale = f32(grid.abuffer) / grid.box_size;
    return array<vec3<f32>, 3>(
        to_uvw((p0 - grid.box_min) * scale, axis),
        to_uvw((p1 - grid.box_min) * scale, axis),
        to_uvw((p2 - grid.box_min) * scale, axis),
    );
}

@vertex
fn vs_main(@builtin(vertex_index) vid: u32) -> Fragment {
    let first = vid - vid % 3u;
    let p0 = vertices[first].position;
    let p1 = vertices[first + 1u].position;
    let p2 = vertices[first + 2u].position;
    let axis = largest_axis(cross(p1 - p0, p2 - p0));
    let q = conservative_corner(triangle_uvw(p0, p1, p2, axis), vid % 3u);
    let m = f32(grid.abuffer);
    var out: Fragment;
    out.clip = vec4<f32>(q.x / m * 2.0 - 1.0, 1.0 - q.y / m * 2.0, 0.5, 1.0);
    out.first_vertex = first;
    out.axis = axis;
    return out;
}

fn cross_2d(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.y - a.y * b.x;
}

// Barycentric coordinates of `p` in the triangle's projection (outside it, extrapolated).
fn planar_barycentric(g: array<vec3<f32>, 3>, p: vec2<f32>) -> vec3<f32> {
    let a = g[0].xy;
    let b = g[1].xy;
    let c = g[2].xy;
    let w = vec3<f32>(cross_2d(c - b, p - b), cross_2d(a - c, p - c), cross_2d(b - a, p - a));
    return w / cross_2d(b - a, c - a);
}

// Barycentric coordinates of the triangle's point nearest `p` in its projection: `p` itself
// inside, else the nearest point of its nearest edge.
fn nearest_on_triangle(g: array<vec3<f32>, 3>, p: vec2<f32>) -> vec3<f32> {
    let inside = planar_barycentric(g, p);
    if all(inside >= vec3<f32>(0.0)) {
        return inside;
    }
    var h = g;
    var best = vec3<f32>(1.0, 0.0, 0.0);
    var best_distance = 3.4e38;
    for (var k = 0u; k < 3u; k++) {
        let a = h[k].xy;
        let e = h[(k + 1u) % 3u].xy - a;
        let s = clamp(dot(p - a, e) / max(dot(e, e), 1e-30), 0.0, 1.0);
        let d = distance(a + s * e, p);
        if d < best_distance {
            best_distance = d;
            best = vec3<f32>(0.0);
            best[k] = 1.0 - s;
            best[(k + 1u) % 3u] = s;
        }
    }
    return best;
}

@fragment
fn fs_main(in: Fragment) -> @location(0) vec4<f32> {
    let first = in.first_vertex;
    let v0 = vertices[first];
    let v1 = vertices[first + 1u];
    let v2 = vertices[first + 2u];
    let g = triangle_uvw(v0.position, v1.position, v2.position, in.axis);
    let c = in.clip.xy;
    // The surface point this fragment samples: the triangle's point nearest the texel centre
    // (the centre itself where the triangle covers it).
    let on = nearest_on_triangle(g, c);
    let material = materials[v0.material];
    // Alpha at level 0: the test keeps the fragment where the surface is opaque at this point, as
    // a ray's narrow cone sees it (the A-buffer texel's own footprint, a level several steps
    // coarser, averaged leaves away into holes). The trace tests alpha again at its hit.
    let diffuse = material_diffuse_sharp_alpha(material, on.x * v0.uv + on.y * v1.uv + on.z * v2.uv);
    let lo = min(min(g[0], g[1]), g[2]);
    let hi = max(max(g[0], g[1]), g[2]);
    if !overlaps_bounds(c, lo.xy, hi.xy) {
        return vec4<f32>(0.0);
    }
    // Conservative rasterization stores a triangle in every texel it overlaps, so that thin
    // and small geometry (foliage, chains, far-off edges) has entries to be found — beyond the
    // paper, which samples texel centres. The point is kept inside its texel, a hair off its
    // sides (so that it lands in this texel, and in its voxel, which the triangle touches), on
    // the triangle's plane within the triangle's depths.
    let texel_min = floor(c);
    let inset = 1.0 / 64.0;
    let nearest = on.x * g[0].xy + on.y * g[1].xy + on.z * g[2].xy;
    let s = clamp(nearest, texel_min + inset, texel_min + (1.0 - inset));
    // Off the triangle only where the clamp moved it: the plane's depth is extrapolated there.
    var at_s = on;
    if any(s != nearest) {
        at_s = planar_barycentric(g, s);
    }
    let depth = clamp(dot(at_s, vec3<f32>(g[0].z, g[1].z, g[2].z)), lo.z, hi.z);
    let p = from_uvw_f32(vec3<f32>(s, depth), in.axis);
    let last = f32(grid.voxels - 1u);
    let cell = vec3<u32>(clamp(floor(p * (f32(grid.voxels) / f32(grid.abuffer))), vec3<f32>(0.0), vec3<f32>(last)));
    var first_axis = dominant_axis(voxel_states[voxel_index(cell, grid.voxels)]);
    var last_axis = first_axis;
    if grid.all_axes != 0u {
        first_axis = 0u;
        last_axis = 2u;
    }
    let n = unit_normal(on.x * v0.normal + on.y * v1.normal + on.z * v2.normal);
    // The entry's reflectivity (Figure 2): the most the material mirrors (its reflectance
    // texture is sampled at the trace's hits, not here).
    let mirrors = surface_reflectance(material, diffuse, vec3<f32>(1.0)).a;
    let surface = entry_surface(mirrors, n, v0.triangle_id);
    let m = grid.abuffer;
    for (var axis = first_axis; axis <= last_axis; axis++) {
        // Down `axis` the point falls in texel floor(q.xy) at depth q.z: the texel names two
        // coordinates, the entry the third (the paper's Figure 2).
        let q = to_uvw(p, axis);
        let texel = min(vec2<u32>(max(q.xy, vec2<f32>(0.0))), vec2<u32>(m - 1u));
        store_fragment(axis * m * m + texel.y * m + texel.x, axis, make_entry(diffuse, q.z, surface));
    }
    return vec4<f32>(0.0);
}
