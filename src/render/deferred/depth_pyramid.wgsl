// The depth pyramid of the screen-space stage (trace/screen_space.wgsl): per pixel of level 0
// the camera depth (clip w, the view-space distance along the camera's axis) of the G-buffer's
// surface, and per texel of each level above the nearest and farthest of the 2×2 texels below
// it, up to a 1×1 top. A level is floor(size / 2) of the one below (WebGPU's mip sizes), so
// where that size is odd the last column (row) also takes the third texel below it: every
// pixel is under one texel of every level (the last, for the march's cells past the edge).
// Pixels that show no surface hold FAR: the camera saw empty space there all the way.

struct PyramidParams {
    view_proj: mat4x4<f32>,
}

@group(0) @binding(0) var<storage, read> params: PyramidParams;
// Level 0: the G-buffer's position + triangle id; above: the level below (nearest, farthest).
@group(0) @binding(1) var below: texture_2d<f32>;
@group(0) @binding(2) var level: texture_storage_2d<rg32float, write>;

const FAR: f32 = 3.0e38;

@compute @workgroup_size(8, 8)
fn first_level(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id.xy >= textureDimensions(level)) {
        return;
    }
    let p = textureLoad(below, id.xy, 0);
    var w = FAR;
    if p.w >= 0.0 {
        w = (params.view_proj * vec4<f32>(p.xyz, 1.0)).w;
    }
    textureStore(level, id.xy, vec4<f32>(w, w, 0.0, 0.0));
}

@compute @workgroup_size(8, 8)
fn next_level(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id.xy >= textureDimensions(level)) {
        return;
    }
    let size = textureDimensions(below);
    let odd_edge = (id.xy == textureDimensions(level) - 1u) & ((size & vec2<u32>(1u)) == vec2<u32>(1u));
    let span = select(vec2<u32>(2u), vec2<u32>(3u), odd_edge);
    var nearest = FAR;
    var farthest = 0.0;
    for (var k = 0u; k < 9u; k++) {
        let step = vec2<u32>(k % 3u, k / 3u);
        let at = id.xy * 2u + step;
        if all(step < span) && all(at < size) {
            let d = textureLoad(below, at, 0).xy;
            nearest = min(nearest, d.x);
            farthest = max(farthest, d.y);
        }
    }
    textureStore(level, id.xy, vec4<f32>(nearest, farthest, 0.0, 0.0));
}
