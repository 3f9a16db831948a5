// The trace through the two-level representation (the paper's §3.1.2): `trace_ray` for
// trace.wgsl. The voxels are walked with a 3D-DDA (Amanatides & Woo 1987); in each filled voxel
// the A-buffer of the voxel's dominant axis is searched texel by texel (a 2D-DDA over the texels
// the ray crosses inside the voxel) for stored fragments whose depth the ray passes, skipping
// the origin's triangle. Each names its triangle, and the ray is met with that triangle exactly
// (beyond the paper, which refines the hit with a binary search in the A-buffer): the hit has
// the reference's position, normal and texture filtering instead of those of a 1/M-wide texel.
// Each layout brings its own texel search (search_texel in representation/pool_search.wgsl or
// packed_search.wgsl), which hands the entries it reads to consider_entry below.

// Longest list walked per texel: a bound, not a tuning. In all-axes mode a surface seen
// edge-on leaves a row of up to M of its fragments in one texel.
const MAX_LIST: u32 = 4096u;

@group(2) @binding(2) var<storage, read> voxel_states: array<u32>;

fn hit_on(id: u32, t: f32, barycentric: vec3<f32>) -> Hit {
    return Hit(true, t, id, barycentric);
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
    // Of the point where the ray meets the plane; where it runs along it, of the triangle's
    // point nearest the ray's point at `t_along` (clamped into the triangle).
    barycentric: vec3<f32>,
}

// Where the ray o + t·d (texels) meets the plane of triangle `id`.
fn on_triangle(id: u32, o: vec3<f32>, d: vec3<f32>, t_along: f32) -> PlaneHit {
    let first = first_vertex(id);
    let to_texels = f32(params.grid.abuffer) / params.grid.box_size;
    let a = (vertices[first].position - params.grid.box_min) * to_texels;
    let e1 = (vertices[first + 1u].position - params.grid.box_min) * to_texels - a;
    let e2 = (vertices[first + 2u].position - params.grid.box_min) * to_texels - a;
    let ng = cross(e1, e2);
    let denom = dot(d, ng);
    var h: PlaneHit;
    h.met = abs(denom) > 1e-4 * length(ng);
    if h.met {
        h.t = dot(a - o, ng) / denom;
        h.barycentric = barycentric(e1, e2, o + d * h.t - a);
    } else {
        let b = max(barycentric(e1, e2, o + d * t_along - a), vec3<f32>(0.0));
        h.barycentric = b / max(b.x + b.y + b.z, 1e-30);
    }
    return h;
}

// The ray o + t·d (texels) met with triangle `id` exactly, t > MIN_T (the screen-space stage's
// test of a pixel's triangle: the same plane and barycentrics as an entry's).
fn meet_triangle(id: u32, o: vec3<f32>, d: vec3<f32>) -> Hit {
    work_exact_tests += 1u;
    let plane = on_triangle(id, o, d, 0.0);
    let b = plane.barycentric;
    if !plane.met || plane.t <= MIN_T || min(b.x, min(b.y, b.z)) < -INSIDE {
        return miss();
    }
    return hit_on(id, plane.t, b);
}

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
    let plane = on_triangle(id, search.o, search.d, t_here);
    if !plane.met {
        if !(*s).along.found || t_here < (*s).along.t {
            (*s).along = hit_on(id, t_here, plane.barycentric);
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
    (*s).inside = hit_on(id, plane.t, b);
}

// Searches voxel `cell`'s dominant A-buffer along the ray o + t·d (A-buffer texel units) for
// t in [t0, t1]: a 2D-DDA over the texels the ray crosses in that projection.
// `moving`: the moving meshes' lists (selective refresh, packed) instead of the scene's.
fn search_voxel(cell: vec3<u32>, axis: u32, o: vec3<f32>, d: vec3<f32>, t0: f32, t1: f32, moving: bool) -> Hit {
    let s = f32(params.grid.abuffer / params.grid.voxels);
    let ou = to_uvw(o, axis);
    let du = to_uvw(d, axis);
    let cu = to_uvw(vec3<f32>(cell), axis);
    // Only this voxel's fragments: the A-buffer pass assigns a fragment to the voxel
    // floor(depth · N/M), and so does this test, so that full and selective find the same.
    search.to_voxels = f32(params.grid.voxels) / f32(params.grid.abuffer);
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
        let h = search_texel(axis, vec2<u32>(texel), vec2<f32>(min(wa, wb) - 0.5, max(wa, wb) + 0.5), t, t_exit, moving);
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

// The first stored surface along o + t·d (texel units, d unit length), t > 0. With selective
// refresh of the packed layout the moving meshes' lists are walked apart, after the scene's,
// and only inside the box that holds the moving meshes now and before the scene's hit: the
// nearer hit wins. (Searching both lists at every texel made llvmpipe's whole trace 1.2–1.5×
// slower, though the moving lists are almost always empty; the second walk is code after the
// first, which leaves the first one's loop as it was.) Voxels past `t_max` are not walked (a
// hit in the last one may lie past it).
fn trace_ray(o: vec3<f32>, d: vec3<f32>, skip: u32, t_max: f32) -> Hit {
    search.o = o;
    search.d = d;
    search.skip = skip;
    let h = walk(o, d, vec3<f32>(0.0), vec3<f32>(f32(params.grid.abuffer)), t_max, false);
    if MOVING_LISTS {
        let b = params.moving_region;
        let moved = walk(o, d, b[0].xyz, b[1].xyz, select(t_max, h.t, h.found), true);
        if moved.found && (!h.found || moved.t < h.t) {
            return moved;
        }
    }
    return h;
}

// A 3D-DDA over voxels in progress: the voxel, the ray's t at its next boundary per axis, and
// the t where the ray entered it.
struct Dda {
    cell: vec3<i32>,
    t_next: vec3<f32>,
    t: f32,
}

// The DDA into the next voxel; false when that leaves the n³ grid.
fn dda_advance(v: ptr<function, Dda>, step: vec3<i32>, t_delta: vec3<f32>, n: u32) -> bool {
    let t_next = (*v).t_next;
    if t_next.x <= t_next.y && t_next.x <= t_next.z {
        (*v).t = t_next.x;
        (*v).cell.x += step.x;
        (*v).t_next.x += t_delta.x;
    } else if t_next.y <= t_next.z {
        (*v).t = t_next.y;
        (*v).cell.y += step.y;
        (*v).t_next.y += t_delta.y;
    } else {
        (*v).t = t_next.z;
        (*v).cell.z += step.z;
        (*v).t_next.z += t_delta.z;
    }
    return all((*v).cell >= vec3<i32>(0)) && all((*v).cell < vec3<i32>(i32(n)));
}

// The DDA out of the empty brick that holds v's voxel in one step (issue 31, item 2): into the
// first voxel past the brick (clamped to the grid) that voxel-by-voxel stepping would reach —
// each axis' boundaries summed by the same additions of t_delta, taken in dda_advance's order
// (by t, ties to the lower axis) — so the walk goes on through the same voxels. False where
// the ray's span ends first or it leaves the grid.
fn leave_brick(v: ptr<function, Dda>, step: vec3<i32>, t_delta: vec3<f32>, n: u32, t_leave: f32) -> bool {
    let first = ((*v).cell / vec3<i32>(i32(BRICK))) * i32(BRICK);
    let last = min(first + vec3<i32>(i32(BRICK) - 1), vec3<i32>(i32(n) - 1));
    // The boundaries each axis crosses inside the brick, and the t where it would leave it.
    let inside = select((*v).cell - first, last - (*v).cell, step > vec3<i32>(0));
    var t_out = (*v).t_next;
    for (var k = 0; k < i32(BRICK) - 1; k++) {
        t_out += select(vec3<f32>(0.0), t_delta, vec3<i32>(k) < inside);
    }
    var exit_axis = 2u;
    if t_out.x <= t_out.y && t_out.x <= t_out.z {
        exit_axis = 0u;
    } else if t_out.y <= t_out.z {
        exit_axis = 1u;
    }
    let t = t_out[exit_axis];
    // The brick's last voxel on the way ends at t: the span ends in the brick.
    if t >= t_leave {
        return false;
    }
    // The other axes' boundaries before that (at t itself: those of a lower axis).
    let is_exit = vec3<u32>(0u, 1u, 2u) == vec3<u32>(exit_axis);
    let lower = vec3<u32>(0u, 1u, 2u) < vec3<u32>(exit_axis);
    for (var k = 0; k < i32(BRICK) - 1; k++) {
        let t_next = (*v).t_next;
        let crossed = !is_exit & (vec3<i32>(k) < inside) & ((t_next < vec3<f32>(t)) | ((t_next == vec3<f32>(t)) & lower));
        (*v).cell += select(vec3<i32>(0), step, crossed);
        (*v).t_next += select(vec3<f32>(0.0), t_delta, crossed);
    }
    (*v).cell[exit_axis] += (inside[exit_axis] + 1) * step[exit_axis];
    (*v).t_next[exit_axis] = t + t_delta[exit_axis];
    (*v).t = t;
    return all((*v).cell >= vec3<i32>(0)) && all((*v).cell < vec3<i32>(i32(n)));
}

// The 3D-DDA over the voxels of the box [lo, hi] (texels) up to t_max, searching each filled
// voxel's dominant A-buffer (the scene's lists, or the moving meshes'). A brick of the
// occupancy level with nothing to search (grid.wgsl) is crossed in one step (leave_brick)
// without reading any of its voxels: the walk goes on from the voxel that stepping through it
// would reach, so the hits are the same.
fn walk(o: vec3<f32>, d: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>, t_max: f32, moving: bool) -> Hit {
    let s = f32(params.grid.abuffer / params.grid.voxels);
    let n = params.grid.voxels;
    let inv = 1.0 / select(d, vec3<f32>(1e-30), abs(d) < vec3<f32>(1e-30));
    let ta = (lo - o) * inv;
    let tb = (hi - o) * inv;
    let t_enter = max(max(max(min(ta.x, tb.x), min(ta.y, tb.y)), min(ta.z, tb.z)), 0.0);
    let t_leave = min(min(min(max(ta.x, tb.x), max(ta.y, tb.y)), max(ta.z, tb.z)), t_max);
    if t_enter >= t_leave {
        return miss();
    }
    // 3D-DDA over voxels of s texels.
    let p = o + d * t_enter;
    let cell = vec3<i32>(clamp(floor(p / s), vec3<f32>(0.0), vec3<f32>(f32(n - 1u))));
    let step = vec3<i32>(select(vec3<f32>(-1.0), vec3<f32>(1.0), d >= vec3<f32>(0.0)));
    let t_delta = abs(inv) * s;
    var v = Dda(cell, (vec3<f32>(cell + max(step, vec3<i32>(0))) * s - o) * inv, t_enter);
    let wanted = select(BRICK_FILLED, BRICK_MOVING, moving);
    for (var i = 0u; i < 3u * n + 3u; i++) {
        work_voxels += 1u;
        if (voxel_states[brick_word_index(vec3<u32>(v.cell), n)] & wanted) == 0u {
            if !leave_brick(&v, step, t_delta, n, t_leave) {
                return miss();
            }
            continue;
        }
        let t_exit = min(min(min(v.t_next.x, v.t_next.y), v.t_next.z), t_leave);
        let state = voxel_states[voxel_index(vec3<u32>(v.cell), n)];
        // The scene's filled voxels, or those that hold moving fragments now.
        if select((state >> 24u) > 0u, (state & MOVING_FRAGMENTS) != 0u, moving) {
            let h = search_voxel(vec3<u32>(v.cell), dominant_axis(state), o, d, v.t, t_exit, moving);
            if h.found {
                return h;
            }
        }
        if t_exit >= t_leave || !dda_advance(&v, step, t_delta, n) {
            break;
        }
    }
    return miss();
}
