// The depth pyramid of the screen-space stage (trace/screen_space.wgsl), over the G-buffer's
// depth buffer: reversed depth (1 at the near plane, 0 at the far and where no surface is), so
// that the nearest of a cell is its greatest depth. Level 0 holds per pixel its depth, and as
// its nearest the depth of a nearer neighbour that stands out of it (`nearer_edge`), so that
// the march reads one texel a step and no coarse cell is taken as free behind such an edge.
// Each level above holds per texel the nearest (greatest) and farthest (least) depth of the
// texels under it, up to a 1×1 top. A level is floor(size / 2) of the one below (WebGPU's mip
// sizes), so where that size is odd the last column (row) also takes the third texel below
// it: every pixel is under one texel of every level (the last, for the march's cells past the
// edge).

// Level 0: the depth buffer; above: the level below (nearest, farthest).
@group(0) @binding(0) var depth: texture_depth_2d;
@group(0) @binding(1) var below: texture_2d<f32>;
@group(0) @binding(2) var level: texture_storage_2d<rg32float, write>;

// The depth at `pixel` (0: no surface, or off the screen).
fn depth_at(pixel: vec2<i32>) -> f32 {
    let inside = all(pixel >= vec2<i32>(0)) && all(pixel < vec2<i32>(textureDimensions(depth)));
    return select(0.0, textureLoad(depth, pixel, 0), inside);
}

// The depth of the nearest neighbour (of four) of `pixel` that stands out of the surface at it:
// nearer by a step, not by the slope the opposite neighbour shows; 0 if none. A ray that
// passes such a pixel deeper than that might pass behind the nearer surface's edge, which can
// reach over the pixel between the samples (a pillar's side seen edge-on).
fn nearer_edge(pixel: vec2<i32>, z: f32) -> f32 {
    var edge = 0.0;
    for (var axis = 0; axis < 2; axis++) {
        let step = select(vec2<i32>(0, 1), vec2<i32>(1, 0), axis == 0);
        let before = depth_at(pixel - step);
        let after = depth_at(pixel + step);
        let slope_tolerance = 1e-5 * z;
        if before - z > 2.0 * abs(after - z) + slope_tolerance {
            edge = max(edge, before);
        }
        if after - z > 2.0 * abs(before - z) + slope_tolerance {
            edge = max(edge, after);
        }
    }
    return edge;
}

// Texel `k` (of at most 3×3) below texel `id` of `level`, over a level of `size`: 2×2, or 3 wide
// (high) on the last column (row) over an odd size; .z: 1 if it is one.
fn child(id: vec2<u32>, size: vec2<u32>, k: u32) -> vec3<u32> {
    let odd_edge = (id == textureDimensions(level) - 1u) & ((size & vec2<u32>(1u)) == vec2<u32>(1u));
    let span = select(vec2<u32>(2u), vec2<u32>(3u), odd_edge);
    let step = vec2<u32>(k % 3u, k / 3u);
    let at = id * 2u + step;
    return vec3<u32>(at, u32(all(step < span) && all(at < size)));
}

@compute @workgroup_size(8, 8)
fn from_depth(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id.xy >= textureDimensions(level)) {
        return;
    }
    let z = textureLoad(depth, id.xy, 0);
    textureStore(level, id.xy, vec4<f32>(max(z, nearer_edge(vec2<i32>(id.xy), z)), z, 0.0, 0.0));
}

@compute @workgroup_size(8, 8)
fn from_below(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id.xy >= textureDimensions(level)) {
        return;
    }
    var nearest = 0.0;
    var farthest = 1.0;
    for (var k = 0u; k < 9u; k++) {
        let c = child(id.xy, textureDimensions(below), k);
        if c.z == 1u {
            let d = textureLoad(below, c.xy, 0).xy;
            nearest = max(nearest, d.x);
            farthest = min(farthest, d.y);
        }
    }
    textureStore(level, id.xy, vec4<f32>(nearest, farthest, 0.0, 0.0));
}
