// Ray-traced reflections through the two-level representation (the paper's §3.1.2, §3.2.2).
//
// `compact` lists the pixels to trace — every covered pixel (full, Hu et al.) or only the
// reflective ones (selective) — with one atomic append per workgroup; `prepare_dispatch` turns
// the count into indirect dispatch arguments, so that `trace` costs what the list holds, not
// the screen. `trace` reflects the eye ray about the G-buffer normal, walks the voxels with a
// 3D-DDA (Amanatides & Woo 1987), and in each filled voxel searches the A-buffer of the
// voxel's dominant axis texel by texel (a 2D-DDA over the texels the ray crosses inside the
// voxel) for stored fragments whose depth the ray passes, skipping the origin's triangle. Each
// names its triangle, and the ray is met with that triangle exactly (beyond the paper, which
// refines the hit with a binary search in the A-buffer): the hit has the reference's
// position, normal and texture filtering instead of those of a 1/M-wide texel. Every loop has
// a fixed bound. Each layout brings its own texel search (search_texel in trace_paged.wgsl or
// trace_packed.wgsl), which hands the entries it reads to consider_entry below.
// Prepended by shading.wgsl (group 0), grid.wgsl, vertex.wgsl and the layout's read access
// (group 1); the layout's search follows.

struct TraceParams {
    width: u32,
    height: u32,
    // 0: reflective pixels only (selective); 1: every covered pixel (full).
    all_covered: u32,
    bounces: u32,
    // Only rows y with y % region_period < region_rows are listed (the coverage experiment).
    region_rows: u32,
    region_period: u32,
    // The angle of one pixel: a ray cone's width per distance travelled (texture filtering).
    pixel_angle: f32,
    _pad: u32,
}

@group(2) @binding(0) var<uniform> params: TraceParams;
@group(2) @binding(1) var<uniform> grid: Grid;
@group(2) @binding(2) var<storage, read> voxel_states: array<u32>;
@group(2) @binding(3) var g_position_id: texture_2d<f32>;
@group(2) @binding(4) var g_normal_material: texture_2d<f32>;
@group(2) @binding(5) var g_diffuse_reflectivity: texture_2d<f32>;
@group(2) @binding(6) var g_ray_origin_power: texture_2d<f32>;
@group(2) @binding(7) var<storage, read_write> pixel_list: array<u32>;
// [0]: pixels listed; then 64-bit (low, high) frame totals of the trace's work: entries loaded
// (TRACE_LOADED), entries in a ray's depth window, exact triangle tests, texels visited.
@group(2) @binding(8) var<storage, read_write> trace_counters: array<atomic<u32>>;
// Its own group: the trace reads it as its indirect arguments, which excludes storage use.
@group(3) @binding(0) var<storage, read_write> dispatch_args: array<u32>;
// Per pixel: the reflected colour (linear) and 1 in .w where traced.
@group(2) @binding(10) var<storage, read_write> reflections: array<vec4<f32>>;
// The scene's vertices (this frame's positions; each names its triangle's material) and, by
// triangle id, its first vertex.
@group(2) @binding(12) var<storage, read> vertices: array<Vertex>;
@group(2) @binding(13) var<storage, read> first_vertex: array<u32>;
// Every diffuse texture as one layer (Material.texture_layer), for sampling at hits.
@group(2) @binding(14) var hit_textures: texture_2d_array<f32>;
@group(2) @binding(15) var hit_sampler: sampler;

const GROUP: u32 = 64u;
// Longest list walked per texel: a bound, not a tuning. In all-axes mode a surface seen
// edge-on leaves a row of up to M of its fragments in one texel.
const MAX_LIST: u32 = 4096u;
const MAX_BOUNCES: u32 = 8u;

// Counter slots (see trace.rs), each a (low, high) pair.
const TRACE_LOADED: u32 = 2u;
const TRACE_IN_WINDOW: u32 = 4u;
const TRACE_EXACT_TESTS: u32 = 6u;
const TRACE_TEXELS: u32 = 8u;

// This invocation's work, added to the frame's totals once, at its end.
var<private> work_loaded: u32;
var<private> work_in_window: u32;
var<private> work_exact_tests: u32;
var<private> work_texels: u32;

fn add_work(slot: u32, amount: u32) {
    if amount == 0u {
        return;
    }
    let before = atomicAdd(&trace_counters[slot], amount);
    if before + amount < before {
        atomicAdd(&trace_counters[slot + 1u], 1u);
    }
}

var<workgroup> group_count: atomic<u32>;
var<workgroup> group_base: u32;

@compute @workgroup_size(8, 8)
fn compact(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    var wanted = false;
    if id.x < params.width && id.y < params.height {
        let pid = textureLoad(g_position_id, id.xy, 0);
        let r = textureLoad(g_diffuse_reflectivity, id.xy, 0).a;
        let in_region = id.y % params.region_period < params.region_rows;
        wanted = pid.w >= 0.0 && (params.all_covered != 0u || r > 0.0) && in_region;
    }
    var slot = 0u;
    if wanted {
        slot = atomicAdd(&group_count, 1u);
    }
    workgroupBarrier();
    if local == 0u {
        group_base = atomicAdd(&trace_counters[0], atomicLoad(&group_count));
    }
    workgroupBarrier();
    if wanted {
        pixel_list[group_base + slot] = id.y * params.width + id.x;
    }
}

@compute @workgroup_size(1)
fn prepare_dispatch() {
    let groups = (atomicLoad(&trace_counters[0]) + GROUP - 1u) / GROUP;
    dispatch_args[0] = min(groups, 65535u);
    dispatch_args[1] = (groups + 65534u) / 65535u;
    dispatch_args[2] = 1u;
}

struct Hit {
    found: bool,
    // Along the ray, in A-buffer texels.
    t: f32,
    diffuse: vec3<f32>,
    reflectivity: f32,
    normal: vec3<f32>,
    triangle_id: u32,
    // t is where the ray meets the entry's triangle's plane (else: where it passes the
    // entry's depth), at these barycentric coordinates of the triangle.
    exact: bool,
    barycentric: vec3<f32>,
}

fn decode(e: Entry, t: f32) -> Hit {
    var h: Hit;
    h.found = true;
    h.t = t;
    h.diffuse = entry_diffuse(e);
    h.reflectivity = entry_reflectivity(e);
    h.normal = entry_normal(e);
    h.triangle_id = entry_triangle(e);
    return h;
}

fn miss() -> Hit {
    var h: Hit;
    h.found = false;
    return h;
}

// Barycentric coordinates of the point a + q in the triangle (a, a + e1, a + e2), projected
// onto its plane (as the reference's `barycentric`).
fn barycentric(e1: vec3<f32>, e2: vec3<f32>, q: vec3<f32>) -> vec3<f32> {
    let d11 = dot(e1, e1);
    let d12 = dot(e1, e2);
    let d22 = dot(e2, e2);
    let det = max(d11 * d22 - d12 * d12, 1e-30);
    let u = (d22 * dot(q, e1) - d12 * dot(q, e2)) / det;
    let v = (d11 * dot(q, e2) - d12 * dot(q, e1)) / det;
    return vec3<f32>(1.0 - u - v, u, v);
}

struct PlaneHit {
    // False where the ray runs along the plane.
    met: bool,
    t: f32,
    barycentric: vec3<f32>,
}

// Where the ray o + t·d (texels) meets the plane of triangle `id`.
fn on_triangle(id: u32, o: vec3<f32>, d: vec3<f32>) -> PlaneHit {
    let first = first_vertex[id];
    let to_texels = f32(grid.abuffer) / grid.box_size;
    let a = (vertices[first].position - grid.box_min) * to_texels;
    let e1 = (vertices[first + 1u].position - grid.box_min) * to_texels - a;
    let e2 = (vertices[first + 2u].position - grid.box_min) * to_texels - a;
    let ng = cross(e1, e2);
    let denom = dot(d, ng);
    var h: PlaneHit;
    h.met = abs(denom) > 1e-4 * length(ng);
    if h.met {
        h.t = dot(a - o, ng) / denom;
        h.barycentric = barycentric(e1, e2, o + d * h.t - a);
    }
    return h;
}

// The path's length up to the ray's origin (world units): the pixel's cone has spread over it.
var<private> path_length: f32;

// The diffuse texture layer of triangle (a, b, c) sampled at barycentrics `w` of a hit `t`
// (world) along the ray, with the mip level of the pixel's cone there, as the reference filters.
fn texture_at(a: Vertex, b: Vertex, c: Vertex, layer: u32, w: vec3<f32>, t: f32) -> vec4<f32> {
    let uv = a.uv * w.x + b.uv * w.y + c.uv * w.z;
    // Texels per world unit of this triangle in the layer, times the cone's width.
    let size = f32(textureDimensions(hit_textures).x);
    let duv1 = b.uv - a.uv;
    let duv2 = c.uv - a.uv;
    let uv_area = abs(duv1.x * duv2.y - duv1.y * duv2.x) * size * size;
    let world = length(cross(b.position - a.position, c.position - a.position));
    let rho = (path_length + t) * params.pixel_angle * sqrt(uv_area / max(world, 1e-30));
    let lod = select(0.0, log2(rho), rho > 0.0);
    return textureSampleLevel(hit_textures, hit_sampler, uv, layer, lod);
}

// Closer than this (texels) a plane is the one the ray leaves, not one it meets; rays start
// this far (texels) off their surface.
const MIN_T: f32 = 0.01;
const ORIGIN_OFFSET: f32 = 0.02;
// How far outside its triangle (in barycentric terms) a hit still counts: rounding on shared
// edges.
const INSIDE: f32 = 1e-4;

// What a texel search looks for: the ray o + t·d (texels), the voxel's span [t0, t1] and depth
// layer, the triangle to skip; set by search_voxel for the texels it visits.
struct SearchContext {
    o: vec3<f32>,
    d: vec3<f32>,
    t0: f32,
    t1: f32,
    layer: f32,
    to_voxels: f32,
    skip: u32,
}
var<private> search: SearchContext;

// A texel search in progress: the nearest entry met inside its triangle, the nearest whose
// plane runs along the ray, the last triangle tested.
struct TexelSearch {
    inside: Hit,
    along: Hit,
    last_id: u32,
}

fn texel_search() -> TexelSearch {
    return TexelSearch(miss(), miss(), 0xffffffffu);
}

// The nearest entry whose triangle the ray meets inside the voxel's span, else the nearest one
// whose plane runs along the ray (not exact), else a miss.
fn texel_result(s: TexelSearch) -> Hit {
    if s.inside.found {
        return s.inside;
    }
    return s.along;
}

// One entry of the texel the ray crosses over [t_here, t_exit]. `w`: the ray's depths over the
// texel widened by the half-texel a fragment's depth stands for; only entries there, in this
// voxel (depth layer), other than triangle `skip`, count. An entry names its triangle, so the
// ray is met with that triangle exactly. The A-buffers are rasterized conservatively, so a
// triangle the ray meets in this texel of the triangle's own projection is stored here (in
// another projection, its fragments are samples a texel apart).
fn consider_entry(s: ptr<function, TexelSearch>, e: Entry, w: vec2<f32>, t_here: f32, t_exit: f32) {
    let depth = entry_depth(e);
    if depth < w.x || depth > w.y {
        return;
    }
    work_in_window += 1u;
    let id = entry_triangle(e);
    if id == search.skip || floor(depth * search.to_voxels) != search.layer {
        return;
    }
    // A row of one triangle's fragments (a surface seen edge-on) is met once.
    if id == (*s).last_id {
        return;
    }
    (*s).last_id = id;
    work_exact_tests += 1u;
    let plane = on_triangle(id, search.o, search.d);
    if !plane.met {
        if !(*s).along.found || t_here < (*s).along.t {
            (*s).along = decode(e, t_here);
        }
        return;
    }
    // A plane met at the origin is the surface the ray leaves; only a plane met about here
    // counts: one met further on is found there, one outside the voxel in another.
    let here = plane.t >= max(t_here, search.t0) - 1.0 && plane.t <= min(t_exit, search.t1) + 1.0;
    if plane.t <= MIN_T || !here || ((*s).inside.found && plane.t >= (*s).inside.t) {
        return;
    }
    let b = plane.barycentric;
    if min(b.x, min(b.y, b.z)) < -INSIDE {
        return;
    }
    (*s).inside = decode(e, plane.t);
    (*s).inside.exact = true;
    (*s).inside.barycentric = b;
}

// Searches voxel `cell`'s dominant A-buffer along the ray o + t·d (A-buffer texel units) for
// t in [t0, t1]: a 2D-DDA over the texels the ray crosses in that projection.
fn search_voxel(cell: vec3<u32>, axis: u32, o: vec3<f32>, d: vec3<f32>, t0: f32, t1: f32) -> Hit {
    let s = f32(grid.abuffer / grid.voxels);
    let ou = to_uvw(o, axis);
    let du = to_uvw(d, axis);
    let cu = to_uvw(vec3<f32>(cell), axis);
    // Only this voxel's fragments: the A-buffer pass assigns a fragment to the voxel
    // floor(depth · N/M), and so does this test, so that full and selective find the same.
    search.to_voxels = f32(grid.voxels) / f32(grid.abuffer);
    search.layer = cu.z;
    search.t0 = t0;
    search.t1 = t1;
    let lo = cu.xy * s;
    let hi = lo + vec2<f32>(s - 1.0);
    let start = ou.xy + du.xy * t0;
    var texel = clamp(floor(start), lo, hi);
    let step = select(vec2<f32>(-1.0), vec2<f32>(1.0), du.xy >= vec2<f32>(0.0));
    let inv = 1.0 / select(du.xy, vec2<f32>(1e-30), abs(du.xy) < vec2<f32>(1e-30));
    var t_next = (texel + max(step, vec2<f32>(0.0)) - ou.xy) * inv;
    let t_delta = abs(inv);
    var t = t0;
    let bound = 2u * u32(s) + 4u;
    for (var i = 0u; i < bound; i++) {
        let t_exit = min(min(t_next.x, t_next.y), t1);
        let wa = ou.z + du.z * t;
        let wb = ou.z + du.z * t_exit;
        work_texels += 1u;
        let h = search_texel(axis, vec2<u32>(texel), vec2<f32>(min(wa, wb) - 0.5, max(wa, wb) + 0.5), t, t_exit);
        if h.found {
            return h;
        }
        if t_exit >= t1 {
            break;
        }
        t = t_exit;
        if t_next.x < t_next.y {
            texel.x += step.x;
            t_next.x += t_delta.x;
        } else {
            texel.y += step.y;
            t_next.y += t_delta.y;
        }
        if any(texel < lo) || any(texel > hi) {
            break;
        }
    }
    return miss();
}

// The first stored surface along o + t·d (texel units, d unit length), t > 0.
fn trace_ray(o: vec3<f32>, d: vec3<f32>, skip: u32) -> Hit {
    search.o = o;
    search.d = d;
    search.skip = skip;
    let m = f32(grid.abuffer);
    let s = f32(grid.abuffer / grid.voxels);
    let n = grid.voxels;
    // Clip to the box [0, M]³.
    let inv = 1.0 / select(d, vec3<f32>(1e-30), abs(d) < vec3<f32>(1e-30));
    let ta = (vec3<f32>(0.0) - o) * inv;
    let tb = (vec3<f32>(m) - o) * inv;
    let t_enter = max(max(max(min(ta.x, tb.x), min(ta.y, tb.y)), min(ta.z, tb.z)), 0.0);
    let t_leave = min(min(max(ta.x, tb.x), max(ta.y, tb.y)), max(ta.z, tb.z));
    if t_enter >= t_leave {
        return miss();
    }
    // 3D-DDA over voxels of s texels.
    let p = o + d * t_enter;
    var cell = vec3<i32>(clamp(floor(p / s), vec3<f32>(0.0), vec3<f32>(f32(n - 1u))));
    let step = vec3<i32>(select(vec3<f32>(-1.0), vec3<f32>(1.0), d >= vec3<f32>(0.0)));
    var t_next = (vec3<f32>(cell + max(step, vec3<i32>(0))) * s - o) * inv;
    let t_delta = abs(inv) * s;
    var t = t_enter;
    for (var i = 0u; i < 3u * n + 3u; i++) {
        let t_exit = min(min(min(t_next.x, t_next.y), t_next.z), t_leave);
        let state = voxel_states[voxel_index(vec3<u32>(cell), n)];
        if (state >> 24u) > 0u {
            let h = search_voxel(vec3<u32>(cell), dominant_axis(state), o, d, t, t_exit);
            if h.found {
                return h;
            }
        }
        if t_exit >= t_leave {
            break;
        }
        t = t_exit;
        if t_next.x <= t_next.y && t_next.x <= t_next.z {
            cell.x += step.x;
            t_next.x += t_delta.x;
        } else if t_next.y <= t_next.z {
            cell.y += step.y;
            t_next.y += t_delta.y;
        } else {
            cell.z += step.z;
            t_next.z += t_delta.z;
        }
        if any(cell < vec3<i32>(0)) || any(cell >= vec3<i32>(i32(n))) {
            break;
        }
    }
    return miss();
}

// A hit as shaded: position (world), shading normal, diffuse colour, distance (world), material.
struct Surface {
    position: vec3<f32>,
    normal: vec3<f32>,
    diffuse: vec3<f32>,
    t: f32,
    material: u32,
}

// The hit on its triangle: where the ray met the triangle's plane, the interpolated normal
// and uv there, and the diffuse texture sampled at that uv with the mip level of the pixel's
// cone, as the reference samples it. A hit that is not exact keeps its entry's values (the
// fragment's sample). `o`, `d`: the ray (texels).
fn surface_at(h: Hit, o: vec3<f32>, d: vec3<f32>, to_texels: f32) -> Surface {
    var s: Surface;
    s.position = (o + d * h.t) / to_texels + grid.box_min;
    s.t = h.t / to_texels;
    s.normal = h.normal;
    s.diffuse = h.diffuse;
    let first = first_vertex[h.triangle_id];
    let a = vertices[first];
    s.material = a.material;
    if !h.exact {
        return s;
    }
    let b = vertices[first + 1u];
    let c = vertices[first + 2u];
    let w = h.barycentric;
    let n = a.normal * w.x + b.normal * w.y + c.normal * w.z;
    if length(n) > 1e-20 {
        s.normal = normalize(n);
    }
    let material = materials[s.material];
    if material.texture_layer != NO_LAYER {
        s.diffuse = material.diffuse * texture_at(a, b, c, material.texture_layer, w, s.t).rgb;
    }
    return s;
}

@compute @workgroup_size(64)
fn trace(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = id.x + id.y * groups.x * GROUP;
    if k >= atomicLoad(&trace_counters[0]) {
        return;
    }
    let pixel = pixel_list[k];
    let xy = vec2<u32>(pixel % params.width, pixel / params.width);
    let pid = textureLoad(g_position_id, xy, 0);
    let normal = textureLoad(g_normal_material, xy, 0).xyz;
    let ray = textureLoad(g_ray_origin_power, xy, 0);
    let to_texels = f32(grid.abuffer) / grid.box_size;
    // The eye ray (from the G-buffer's ray origin) reflected about the normal.
    var d = reflect(normalize(pid.xyz - ray.xyz), normal);
    var n = normal;
    // A hair off the surface: the planes it leaves are told apart by MIN_T, not by distance.
    var o = (pid.xyz - grid.box_min) * to_texels + n * ORIGIN_OFFSET;
    var skip = u32(pid.w);
    var colour = vec3<f32>(0.0);
    var weight = 1.0;
    path_length = length(pid.xyz - ray.xyz);
    for (var bounce = 0u; bounce < min(params.bounces, MAX_BOUNCES); bounce++) {
        let h = trace_ray(o, d, skip);
        if !h.found {
            colour += weight * lighting.background;
            break;
        }
        let s = surface_at(h, o, d, to_texels);
        path_length += s.t;
        let p_texels = (s.position - grid.box_min) * to_texels;
        let hn = select(s.normal, -s.normal, dot(s.normal, d) > 0.0);
        let c = shade_surface(s.position, hn, -d, s.diffuse, s.material);
        if bounce + 1u == min(params.bounces, MAX_BOUNCES) || h.reflectivity <= 0.0 {
            colour += weight * c;
            break;
        }
        // Recursion: what this hit reflects, blended by its reflectivity (the ray power).
        colour += weight * (1.0 - h.reflectivity) * c;
        weight *= h.reflectivity;
        d = reflect(d, hn);
        o = p_texels + hn * ORIGIN_OFFSET;
        skip = h.triangle_id;
    }
    reflections[pixel] = vec4<f32>(colour, 1.0);
    add_work(TRACE_LOADED, work_loaded);
    add_work(TRACE_IN_WINDOW, work_in_window);
    add_work(TRACE_EXACT_TESTS, work_exact_tests);
    add_work(TRACE_TEXELS, work_texels);
}
