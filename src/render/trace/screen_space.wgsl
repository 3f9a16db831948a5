// The screen-space stage (issue 32): a first-bounce reflection ray is marched across the screen
// over the depth pyramid (deferred/depth_pyramid.wgsl) before any world-space traversal. Where
// the camera saw the way empty, the screen answers exactly: the march skips a pyramid cell only
// when the ray passes in front of every depth sample under it (and of the nearer edges beside
// them, where space behind an edge is hidden), and at the first pixel whose surface the ray
// reaches it meets that pixel's triangle (the G-buffer's id) with the traversal's own exact
// test (`meet_triangle`). That hit is taken only when every sample passed before it lay behind
// the ray, so no nearer surface can hide there (up to the pixels' sampling: trace.wgsl's
// traversal checks the last stretch before it, and the hit's alpha test). Everything else —
// the ray leaves the view or the scene box, passes behind a surface, misses the pixel's
// triangle, runs past the bound — goes on in world space from the last point known free
// (`t_free`). Depths are the depth buffer's (reversed: greater is nearer), which is linear
// along the ray's image as its screen position is, so the ray's depth over a cell lies between
// its depths where it enters and leaves.
// Appended to trace.wgsl.

// The pyramid's levels (mip k is level k): nearest, farthest. Level 0's farthest is the depth
// buffer's; its nearest is a nearer neighbour's where one stands out (depth_pyramid.wgsl).
@group(2) @binding(16) var depth_pyramid: texture_2d<f32>;

// Pyramid lookups one ray may make: a bound, not a tuning (a ray that has not ended by then
// goes on in world space from where it got to).
const SCREEN_STEPS: u32 = 64u;

// No triangle (an empty slot of the candidates tested).
const NO_TRIANGLE: u32 = 0xffffffffu;

// This invocation's pyramid lookups (trace.wgsl adds them to the frame's total).
var<private> work_screen_steps: u32;

struct ScreenMarch {
    // The hit the screen found, if it did (its surface's alpha test is the traversal's); the
    // world-space trace starts at `t_free` (texels along the ray).
    hit: Hit,
    t_free: f32,
}

// The ray's segment as the screen sees it: its image (pixels, y down: from s0 by delta), its
// depth at its ends, 1/w (the camera distance's inverse) at its ends, its length (texels).
struct ScreenSegment {
    s0: vec2<f32>,
    delta: vec2<f32>,
    z0: f32,
    z1: f32,
    q0: f32,
    q1: f32,
    length: f32,
}

// The pixel (continuous, y down) of clip-space point `h`, as the rasterizer places it.
fn to_screen(h: vec4<f32>) -> vec2<f32> {
    let ndc = h.xy / h.w;
    return vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * vec2<f32>(f32(params.width), f32(params.height));
}

// Along the ray (texels) at fraction u of the segment's image: perspective-correct (1/w is
// linear on the screen).
fn t_at(seg: ScreenSegment, u: f32) -> f32 {
    return seg.length * u * seg.q1 / mix(seg.q0, seg.q1, u);
}

// Where (fraction of the segment's image) the ray leaves the square cell `cell` of `size`
// pixels; at most 1.
fn cell_exit(seg: ScreenSegment, cell: vec2<i32>, size: f32) -> f32 {
    let lo = vec2<f32>(cell) * size;
    let bound = select(lo, lo + size, seg.delta > vec2<f32>(0.0));
    let u = (bound - seg.s0) / select(seg.delta, vec2<f32>(1.0), seg.delta == vec2<f32>(0.0));
    let ux = select(u.x, 1.0, seg.delta.x == 0.0);
    let uy = select(u.y, 1.0, seg.delta.y == 0.0);
    return min(min(ux, uy), 1.0);
}

// The depth at `pixel` (0: no surface, or off the screen).
fn depth_at(pixel: vec2<i32>) -> f32 {
    let inside = all(pixel >= vec2<i32>(0)) && all(pixel < vec2<i32>(i32(params.width), i32(params.height)));
    return select(0.0, textureLoad(depth_pyramid, pixel, 0).y, inside);
}

// Whether the surface at `pixel` runs on evenly into its four neighbours: in each direction
// the depth's second difference is small beside its first (a plane has none: depth is linear
// on the screen over a plane), so the pixel is no silhouette with hidden space behind it.
fn even_at(pixel: vec2<i32>) -> bool {
    let z = depth_at(pixel);
    var even = true;
    for (var axis = 0; axis < 2; axis++) {
        let step = select(vec2<i32>(0, 1), vec2<i32>(1, 0), axis == 0);
        let before = depth_at(pixel - step);
        let after = depth_at(pixel + step);
        let bend = abs(before + after - 2.0 * z);
        even = even && before > 0.0 && after > 0.0 && bend <= 0.25 * (abs(before - z) + abs(after - z)) + 1e-5 * z;
    }
    return even;
}

// The nearest and farthest depth under `cell` of `level` (a cell past a level's last texel is
// under that texel: depth_pyramid.wgsl). Not textureDimensions at a varying level: lavapipe
// answered some other level's size.
fn cell_depths(cell: vec2<i32>, level: u32, screen: vec2<i32>) -> vec2<f32> {
    let last = max(screen >> vec2<u32>(level), vec2<i32>(1)) - 1;
    return textureLoad(depth_pyramid, min(cell, last), i32(level)).xy;
}

// The first bounce's ray o + t·d (texels) leaving triangle `skip` at `pixel_xy`, on the screen.
fn screen_march(pixel_xy: vec2<u32>, o: vec3<f32>, d: vec3<f32>, skip: u32, to_texels: f32) -> ScreenMarch {
    var result: ScreenMarch;
    result.hit = miss();
    result.t_free = 0.0;
    let origin = o / to_texels + params.grid.box_min;
    // The segment: inside the scene box (nothing lies past it)…
    let inv = 1.0 / select(d, vec3<f32>(1e-30), abs(d) < vec3<f32>(1e-30));
    let ta = (params.grid.box_min - origin) * inv;
    let tb = (params.grid.box_min + params.grid.box_size - origin) * inv;
    let box_exit = max(ta, tb);
    var t_end = min(box_exit.x, min(box_exit.y, box_exit.z));
    // …and inside the view: clip space is linear along the ray, and the view is where
    // w ± x, w ± y, w − z (the near plane, at z = w in reversed depth) and z (the far) are ≥ 0.
    let h0 = params.view_proj * vec4<f32>(origin, 1.0);
    let hd = params.view_proj * vec4<f32>(d, 0.0);
    let start = array<f32, 6>(h0.w - h0.x, h0.w + h0.x, h0.w - h0.y, h0.w + h0.y, h0.w - h0.z, h0.z);
    let rate = array<f32, 6>(hd.w - hd.x, hd.w + hd.x, hd.w - hd.y, hd.w + hd.y, hd.w - hd.z, hd.z);
    for (var k = 0u; k < 6u; k++) {
        if start[k] < 0.0 {
            return result;
        }
        if rate[k] < 0.0 {
            t_end = min(t_end, -start[k] / rate[k]);
        }
    }
    if !(t_end > 0.0) {
        return result;
    }
    let h1 = h0 + hd * t_end;
    var seg: ScreenSegment;
    seg.s0 = to_screen(h0);
    seg.delta = to_screen(h1) - seg.s0;
    seg.z0 = h0.z / h0.w;
    seg.z1 = h1.z / h1.w;
    seg.q0 = 1.0 / h0.w;
    seg.q1 = 1.0 / h1.w;
    seg.length = t_end * to_texels;
    // The fraction of the segment over which its image moves a pixel (along its longer axis);
    // a thousandth of it tells which cell a point on a cell's edge enters.
    let pixel_u = 1.0 / max(max(abs(seg.delta.x), abs(seg.delta.y)), 1e-3);
    let nudge = 1e-3 * pixel_u;
    let screen = vec2<i32>(i32(params.width), i32(params.height));
    let top = textureNumLevels(depth_pyramid) - 1u;
    // The origin's own pixel holds its own surface, which the ray leaves towards the camera's
    // side: where the surface runs on evenly, the ray is in space the pixel saw while it stays
    // in it. At a silhouette, space behind the sample's depth is hidden: there the ray may not
    // go deeper before it leaves the pixel.
    let home = vec2<i32>(pixel_xy);
    var u = cell_exit(seg, home, 1.0);
    if mix(seg.z0, seg.z1, u) < depth_at(home) && !even_at(home) {
        return result;
    }
    var level = 0u;
    var climb = true;
    // The pixel whose surface the ray reaches (x < 0: none), and where the ray leaves it.
    var reached = vec2<i32>(-1);
    var reached_exit = 1.0;
    for (var lookup = 0u; lookup < SCREEN_STEPS; lookup++) {
        if u >= 1.0 {
            break;
        }
        let pixel = vec2<i32>(floor(seg.s0 + seg.delta * (u + nudge)));
        if any(pixel < vec2<i32>(0)) || any(pixel >= screen) {
            break;
        }
        let cell = pixel >> vec2<u32>(level);
        let u_exit = cell_exit(seg, cell, f32(1u << level));
        let surfaces = cell_depths(cell, level, screen);
        work_screen_steps += 1u;
        let z_enter = mix(seg.z0, seg.z1, u);
        let z_leave = mix(seg.z0, seg.z1, u_exit);
        if min(z_enter, z_leave) > surfaces.x {
            // In front of every surface sample under the cell (and of the nearer edges beside
            // its pixels): empty, as the camera saw it.
            u = u_exit;
            // Up a level, but only every other step after a cell that was not free (a ray
            // along a surface would go up and down at every step).
            level = select(level, min(level + 1u, top), climb);
            climb = true;
            continue;
        }
        if level > 0u {
            // Behind every sample under the cell, the ray went behind a surface at the cell's
            // edge, where only that pixel can tell: down to it at once; else one level finer.
            level = select(level - 1u, 0u, max(z_enter, z_leave) < surfaces.y);
            climb = false;
            continue;
        }
        // The ray reaches this pixel's surface, or passed behind it since the last sample.
        reached = pixel;
        reached_exit = u_exit;
        break;
    }
    if reached.x >= 0 {
        // The hit is the nearest of the triangles this pixel and its four neighbours show, met
        // exactly, if the ray meets it by the end of this pixel (a surface of many triangles:
        // the ray may meet the neighbour's where it reaches this pixel's sample). Outside the
        // loop, so that the loop's lanes do not carry these loads and tests under their masks.
        let pixel = reached;
        let t_by = t_at(seg, reached_exit) * (1.0 + 1e-4) + MIN_T;
        var best = miss();
        var tested = array<u32, 5>(NO_TRIANGLE, NO_TRIANGLE, NO_TRIANGLE, NO_TRIANGLE, NO_TRIANGLE);
        for (var k = 0u; k < 5u; k++) {
            let around = pixel + array<vec2<i32>, 5>(vec2<i32>(0), vec2<i32>(1, 0), vec2<i32>(-1, 0), vec2<i32>(0, 1), vec2<i32>(0, -1))[k];
            if any(around < vec2<i32>(0)) || any(around >= screen) {
                continue;
            }
            let id_f = textureLoad(g_position_id, around, 0).w;
            let id = u32(max(id_f, 0.0));
            var seen = id_f < 0.0 || id == skip;
            for (var j = 0u; j < k; j++) {
                seen = seen || tested[j] == id;
            }
            if seen {
                continue;
            }
            tested[k] = id;
            let h = meet_triangle(id, o, d);
            if h.found && h.t <= t_by && (!best.found || h.t < best.t) {
                best = h;
            }
        }
        result.hit = best;
    }
    // Between samples a surface may come a pixel before the ray met it: back by a pixel and a
    // half of the ray's image.
    result.t_free = t_at(seg, clamp(u - 1.5 * pixel_u, 0.0, 1.0));
    return result;
}
