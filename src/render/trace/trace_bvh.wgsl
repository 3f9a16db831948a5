// The peer's trace (scenario `bvh`, bvh.rs): `trace_ray` for trace.wgsl through a binary BVH
// built on the CPU. Each inner node holds its two children's boxes; both are tested, a leaf
// child's triangles at once, and the traversal goes on into the nearer inner child, keeping the
// farther on a short stack (the tree is at most BVH_STACK levels deep: bvh.rs refuses deeper
// ones). A triangle is met exactly (Möller & Trumbore 1997) and alpha-tested at the hit as the
// reference tests it; the origin's triangle is skipped, as in the representation's trace.

struct BvhNode {
    a_min: vec3<f32>,
    // count 0: the inner node `first`; else a leaf of `count` triangle ids from
    // bvh_triangles[first].
    a_first: u32,
    a_max: vec3<f32>,
    a_count: u32,
    b_min: vec3<f32>,
    b_first: u32,
    b_max: vec3<f32>,
    b_count: u32,
}

@group(1) @binding(0) var<storage, read> bvh_nodes: array<BvhNode>;
@group(1) @binding(1) var<storage, read> bvh_triangles: array<u32>;

const BVH_STACK: u32 = 64u;
// Nodes one ray may visit: a bound, not a tuning (rays visit tens to hundreds).
const BVH_MAX_VISITS: u32 = 16384u;
// Triangles of one leaf (obvhs makes at most 255).
const BVH_MAX_LEAF: u32 = 255u;
const NO_HIT: f32 = 3.0e38;

var<private> bvh_stack: array<u32, BVH_STACK>;

// Where o + t·d enters the box, if before `t_max` (else NO_HIT); `inv` = 1/d.
fn enter_box(lo: vec3<f32>, hi: vec3<f32>, o: vec3<f32>, inv: vec3<f32>, t_max: f32) -> f32 {
    let t0 = (lo - o) * inv;
    let t1 = (hi - o) * inv;
    let near = max(max(max(min(t0.x, t1.x), min(t0.y, t1.y)), min(t0.z, t1.z)), 0.0);
    let far = min(min(min(max(t0.x, t1.x), max(t0.y, t1.y)), max(t0.z, t1.z)), t_max);
    return select(NO_HIT, near, near <= far);
}

// The nearest hit so far (world units along the ray).
struct BvhBest {
    t: f32,
    id: u32,
    barycentric: vec3<f32>,
}

// Where o + t·d (world) meets triangle `id` (Möller & Trumbore 1997): (t, barycentric) if
// inside it (within INSIDE), else t = NO_HIT.
fn moller_trumbore(id: u32, o: vec3<f32>, d: vec3<f32>) -> BvhBest {
    var none = BvhBest(NO_HIT, id, vec3<f32>(0.0));
    work_exact_tests += 1u;
    let v = first_vertex(id);
    let a = vertices[v].position;
    let e1 = vertices[v + 1u].position - a;
    let e2 = vertices[v + 2u].position - a;
    let p = cross(d, e2);
    let det = dot(e1, p);
    if abs(det) < 1e-30 {
        return none;
    }
    let s = o - a;
    let u = dot(s, p) / det;
    let q = cross(s, e1);
    let w = dot(d, q) / det;
    if u < -INSIDE || w < -INSIDE || u + w > 1.0 + INSIDE {
        return none;
    }
    return BvhBest(dot(e2, q) / det, id, vec3<f32>(1.0 - u - w, u, w));
}

// Meets o + t·d (world) with the leaf's triangles; `t_min`: world distance below which a hit is
// the surface the ray leaves.
fn test_leaf(best: ptr<function, BvhBest>, first: u32, count: u32, o: vec3<f32>, d: vec3<f32>, t_min: f32, skip: u32) {
    for (var i = 0u; i < min(count, BVH_MAX_LEAF); i++) {
        let id = bvh_triangles[first + i];
        if id == skip {
            continue;
        }
        let hit = moller_trumbore(id, o, d);
        if hit.t <= t_min || hit.t >= (*best).t {
            continue;
        }
        let v = first_vertex(id);
        let a = vertices[v];
        let material = materials[a.material];
        if material.alpha_cutoff > 0.0 && material.texture_layer != NO_LAYER {
            // The hit layer's alpha is the material's mask (scene_gpu.rs), filtered with the
            // pixel's cone at this distance.
            if texture_at(a, vertices[v + 1u], vertices[v + 2u], material.texture_layer, hit.barycentric, hit.t).a
                < material.alpha_cutoff {
                continue;
            }
        }
        *best = hit;
    }
}

// The ray o + t·d (texels) met with triangle `id` exactly, t > MIN_T (the screen-space stage's
// test of a pixel's triangle; its alpha is the caller's).
fn meet_triangle(id: u32, o_texels: vec3<f32>, d: vec3<f32>) -> Hit {
    let to_texels = f32(params.grid.abuffer) / params.grid.box_size;
    let hit = moller_trumbore(id, o_texels / to_texels + params.grid.box_min, d);
    if hit.t >= NO_HIT || hit.t * to_texels <= MIN_T {
        return miss();
    }
    return Hit(true, hit.t * to_texels, id, hit.barycentric);
}

// The first surface along o + t·d (texel units, as trace.wgsl gives it; d unit length),
// 0 < t < t_max.
fn trace_ray(o_texels: vec3<f32>, d: vec3<f32>, skip: u32, t_max: f32) -> Hit {
    let to_texels = f32(params.grid.abuffer) / params.grid.box_size;
    let o = o_texels / to_texels + params.grid.box_min;
    let inv = 1.0 / select(d, vec3<f32>(1e-30), abs(d) < vec3<f32>(1e-30));
    let t_min = MIN_T / to_texels;
    var best = BvhBest(min(t_max / to_texels, NO_HIT), 0u, vec3<f32>(0.0));
    var node = 0u;
    var depth = 0u;
    for (var visit = 0u; visit < BVH_MAX_VISITS; visit++) {
        work_nodes += 1u;
        let n = bvh_nodes[node];
        var ta = enter_box(n.a_min, n.a_max, o, inv, best.t);
        if ta < NO_HIT && n.a_count > 0u {
            test_leaf(&best, n.a_first, n.a_count, o, d, t_min, skip);
            ta = NO_HIT;
        }
        var tb = enter_box(n.b_min, n.b_max, o, inv, best.t);
        if tb < NO_HIT && n.b_count > 0u {
            test_leaf(&best, n.b_first, n.b_count, o, d, t_min, skip);
            tb = NO_HIT;
        }
        if ta < NO_HIT && tb < NO_HIT {
            // Both inner children: the nearer now, the farther later.
            let a_first = ta <= tb;
            node = select(n.b_first, n.a_first, a_first);
            if depth < BVH_STACK {
                bvh_stack[depth] = select(n.a_first, n.b_first, a_first);
                depth += 1u;
            }
        } else if ta < NO_HIT {
            node = n.a_first;
        } else if tb < NO_HIT {
            node = n.b_first;
        } else if depth == 0u {
            break;
        } else {
            depth -= 1u;
            node = bvh_stack[depth];
        }
    }
    if best.t >= min(t_max / to_texels, NO_HIT) {
        return miss();
    }
    var h: Hit;
    h.found = true;
    h.t = best.t * to_texels;
    h.triangle_id = best.id;
    h.barycentric = best.barycentric;
    return h;
}
