// The glossy reflections' denoiser (denoise.rs), for a glossy pixel's 1–4 lobe samples: a
// temporal pass, then three spatial passes, on the reflection divided by the lobe's
// directional albedo (`lobe_albedo`: what is filtered is the incoming light, not the surface's
// own Fresnel and masking, which the shade pass multiplies back).
// - temporal: the pixel's surface point projected with the previous frame's camera; where the
//   previous frame saw the same point there (its distance from that camera agrees), its
//   accumulated value is blended with this frame's by 1/n (n frames, at most MAX_FRAMES), and
//   clamped to this frame's 3×3 neighbourhood where the camera moved (a reflection moves
//   with the eye: old values would trail). It also writes each pixel's guide for the spatial
//   passes: normal, distance, roughness and the lobe's footprint on the screen.
// - spatial: an edge-aware à-trous filter (3×3 taps, 1, 3 and 9 pixels apart: a reach of 13
//   pixels at 27 taps a pixel, where 5×5 taps 1, 2 and 4 apart reach 14 at 75 and filter no
//   better), each tap weighed by a Gaussian half as wide as the pixel's footprint (the lobe's
//   blur seen from the eye: roughness and hit distance; a sharp or near reflection keeps its
//   detail; narrower as samples accumulate, over rays and frames), by normal, distance and
//   roughness, and by how far its value lies off this pixel's, in units of the noise the
//   pixel's 3×3 neighbourhood shows (as SVGF: a difference the noise cannot explain is an
//   edge of the reflection).
// Both run over the glossy pixels the trace's compaction listed (`glossy_pixel`); other pixels
// are left to the shade pass (it reads the trace's own reflection there), and what their
// textures hold is from an earlier frame: a guide carries the stamp of the frame that wrote it,
// and only this frame's (spatial) or the previous frame's (temporal) are read; a neighbour
// the trace did not trace this frame (UNTRACED, deferred/shade.rs) is skipped. No loop here is
// longer than 9 taps. Several lookups are written without branches: the same code with
// branches around them crashed lavapipe (Mesa 22) compiling the shader.
// Prepended by shading.wgsl (the materials; ggx.wgsl's lobe) and UNTRACED.

struct DenoiseParams {
    // The previous frame's camera.
    previous_view_proj: mat4x4<f32>,
    eye: vec3<f32>,
    pixel_angle: f32,
    previous_eye: vec3<f32>,
    // 1 when the previous frame's history is this renderer's (same scene, size, not reset).
    history_valid: u32,
    size: vec2<u32>,
    // 1 when the camera is where the previous frame's was (no clamp: nothing trails).
    camera_still: u32,
    // Rays per glossy pixel this frame.
    rays: u32,
    // This frame's stamp and the previous frame's (1‥=0xffff; 0: a guide never written).
    stamp: u32,
    previous_stamp: u32,
    _pad0: u32,
    _pad1: u32,
}

// One spatial pass: its taps' spacing (pixels).
struct Iteration {
    step: i32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(1) @binding(0) var<uniform> params: DenoiseParams;
@group(1) @binding(1) var g_position_id: texture_2d<f32>;
@group(1) @binding(2) var g_normal_material: texture_2d<f32>;
@group(1) @binding(3) var g_reflectance: texture_2d<f32>;
// The trace's reflections: .rgb weighted by the lobe, .a the first hit's distance (negative
// where the screen resolved it).
@group(1) @binding(4) var raw: texture_2d<f32>;
// temporal: the previous frame's accumulation (demodulated .rgb, frames .a) and guides; writes
// this frame's.
@group(1) @binding(5) var history: texture_2d<f32>;
@group(1) @binding(6) var history_guide: texture_2d<u32>;
@group(1) @binding(7) var accumulated_out: texture_storage_2d<rgba32float, write>;
@group(1) @binding(8) var guide_out: texture_storage_2d<rgba32uint, write>;
// spatial: the guides, and one pass's input and output.
@group(1) @binding(9) var guide: texture_2d<u32>;
@group(1) @binding(10) var spatial_in: texture_2d<f32>;
@group(1) @binding(11) var spatial_out: texture_storage_2d<rgba16float, write>;
@group(1) @binding(12) var<uniform> iteration: Iteration;
// The glossy pixels (trace.wgsl's compaction): their count, then each y · width + x.
@group(2) @binding(0) var<storage, read> glossy_list: array<u32>;

// The most frames blended (then an exponential average of the last ~MAX_FRAMES).
const MAX_FRAMES: f32 = 32.0;
// Pixels per workgroup: one each.
const GROUP: u32 = 64u;

// What the spatial passes compare a tap by.
struct Guide {
    normal: vec3<f32>,
    // From the eye.
    distance: f32,
    roughness: f32,
    // The lobe's blur on the screen (pixels, a Gaussian's σ).
    footprint: f32,
    // The noise of the pixel's accumulated value: its luminance's standard deviation.
    noise: f32,
    // The frame that wrote it.
    stamp: u32,
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

// Octahedral encoding of a unit vector (Cigolle et al. 2014), for 2×16 bits.
fn octahedral(n: vec3<f32>) -> vec2<f32> {
    let p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    let flipped = (1.0 - abs(p.yx)) * select(vec2<f32>(-1.0), vec2<f32>(1.0), p >= vec2<f32>(0.0));
    return select(p, flipped, n.z < 0.0);
}

fn from_octahedral(e: vec2<f32>) -> vec3<f32> {
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}

fn pack_guide(g: Guide) -> vec4<u32> {
    return vec4<u32>(
        pack2x16snorm(octahedral(g.normal)),
        bitcast<u32>(g.distance),
        pack2x16float(vec2<f32>(g.roughness, g.footprint)),
        (pack2x16float(vec2<f32>(g.noise, 0.0)) & 0xffffu) | (g.stamp << 16u),
    );
}

fn unpack_guide(w: vec4<u32>) -> Guide {
    var g: Guide;
    g.normal = from_octahedral(unpack2x16snorm(w.x));
    g.distance = bitcast<f32>(w.y);
    let roughness_footprint = unpack2x16float(w.z);
    g.roughness = roughness_footprint.x;
    g.footprint = roughness_footprint.y;
    g.noise = unpack2x16float(w.w).x;
    g.stamp = w.w >> 16u;
    return g;
}

// The glossy pixel of this invocation (of a dispatch in rows of workgroups), and whether there
// is one (the last row's invocations past the list's count have none).
fn glossy_pixel(group: vec3<u32>, groups: vec3<u32>, local: u32) -> vec3<u32> {
    let index = (group.y * groups.x + group.x) * GROUP + local;
    if index >= glossy_list[0] {
        return vec3<u32>(0u);
    }
    let pixel = glossy_list[1u + index];
    return vec3<u32>(pixel % params.size.x, pixel / params.size.x, 1u);
}

@compute @workgroup_size(64)
fn temporal(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let id = glossy_pixel(group, groups, local);
    if id.z == 0u {
        return;
    }
    let pid = textureLoad(g_position_id, id.xy, 0);
    let nm = textureLoad(g_normal_material, id.xy, 0);
    let f0_roughness = textureLoad(g_reflectance, id.xy, 0);
    let reflection = textureLoad(raw, id.xy, 0);
    var g: Guide;
    g.normal = nm.xyz;
    g.roughness = f0_roughness.a;
    g.stamp = params.stamp;
    let eye_distance = length(pid.xyz - params.eye);
    g.distance = eye_distance;
    let to_eye = (params.eye - pid.xyz) / max(eye_distance, 1e-20);
    let albedo = lobe_albedo(f0_roughness.rgb, g.roughness, dot(g.normal, to_eye));
    // (Within half floats' range: the accumulation is stored in them.)
    let now = min(reflection.rgb / albedo, vec3<f32>(6e4));

    // The same point: its distance from the previous camera as that frame measured it, within
    // two pixels' footprint (a surface seen anew, or moved, starts over).
    let clip = params.previous_view_proj * vec4<f32>(pid.xyz, 1.0);
    let uv = clip.xy / max(clip.w, 1e-20) * vec2<f32>(0.5, -0.5) + 0.5;
    let q = vec2<i32>(clamp(floor(uv * vec2<f32>(params.size)), vec2<f32>(-1.0), vec2<f32>(params.size)));
    let at = clamp(q, vec2<i32>(0), vec2<i32>(params.size) - 1);
    let expected = length(pid.xyz - params.previous_eye);
    let seen = unpack_guide(textureLoad(history_guide, at, 0));
    let near = abs(seen.distance - expected) < 2.0 * expected * params.pixel_angle + 1e-4 * expected;
    let same = seen.stamp == params.previous_stamp && near;
    let valid = params.history_valid != 0u && clip.w > 0.0 && all(q == at) && same;
    var previous = select(vec4<f32>(0.0), textureLoad(history, at, 0), valid);
    // Where the camera moved its reflection may lie elsewhere: the history kept within what
    // this frame's 3×3 neighbours see (by this pixel's albedo), and only a few frames of it.
    var low = now;
    var high = now;
    var hits = 0.0;
    var moments = vec2<f32>(0.0);
    var traced = 0.0;
    for (var k = 0; k < 9; k++) {
        let n = clamp(vec2<i32>(id.xy) + vec2<i32>(k % 3 - 1, k / 3 - 1), vec2<i32>(0), vec2<i32>(params.size) - 1);
        let v = textureLoad(raw, n, 0);
        // (A neighbour this frame did not trace holds an earlier frame's reflection.)
        let used = v.a != UNTRACED;
        let demodulated = select(now, v.rgb / albedo, used);
        low = min(low, demodulated);
        high = max(high, demodulated);
        let l = luminance(demodulated);
        hits += select(0.0, abs(v.a), used);
        moments += select(vec2<f32>(0.0), vec2<f32>(l, l * l), used);
        traced += select(0.0, 1.0, used);
    }
    // (The pixel itself is traced: traced ≥ 1.)
    moments /= traced;
    let clamped = vec4<f32>(clamp(previous.rgb, low, high), min(previous.a, 4.0));
    previous = select(previous, clamped, params.camera_still == 0u);
    let frames = min(previous.a + 1.0, MAX_FRAMES);

    // The lobe's blur seen from the eye (pixels): its angular width α at the surface, over the
    // hit's distance (the 3×3 pixels' mean: one sample's is noise, and where it fell short the
    // pixel would keep its noise), as a share of the whole path; narrower as frames accumulate.
    let hit = hits / traced;
    let blur = ggx_alpha(g.roughness) * hit / (eye_distance + hit) / params.pixel_angle;
    let samples = frames * f32(params.rays);
    g.footprint = blur / sqrt(samples);
    // One frame's noise over the neighbourhood, less as frames accumulate.
    g.noise = sqrt(max(moments.y - moments.x * moments.x, 0.0) / frames);
    textureStore(guide_out, id.xy, pack_guide(g));
    textureStore(accumulated_out, id.xy, vec4<f32>(mix(previous.rgb, now, 1.0 / frames), frames));
}

// The weights of the à-trous taps −1‥1 (a tent; B3 spline's 3-tap counterpart).
fn tent(i: i32) -> f32 {
    return select(0.5, 0.25, abs(i) == 1);
}

@compute @workgroup_size(64)
fn spatial(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let id = glossy_pixel(group, groups, local);
    if id.z == 0u {
        return;
    }
    let centre = unpack_guide(textureLoad(guide, id.xy, 0));
    let value = textureLoad(spatial_in, id.xy, 0);
    // How far a tap may lie off this pixel's distance: a few pixels' footprint on the surface
    // per pixel apart (a tilted surface's distance changes across the screen).
    let per_distance = 1.0 / (8.0 * centre.distance * params.pixel_angle);
    let sigma = 0.5 * centre.footprint;
    let per_apart = 1.0 / (2.0 * sigma * sigma + 1e-6);
    let per_luminance = 1.0 / (4.0 * centre.noise + 1e-4);
    let centre_luminance = luminance(value.rgb);
    var sum = value.rgb * 0.25;
    var weights = 0.25;
    for (var k = 0; k < 9; k++) {
        let t = vec2<i32>(k % 3 - 1, k / 3 - 1);
        let offset = t * iteration.step;
        let q = vec2<i32>(id.xy) + offset;
        let inside = all(q >= vec2<i32>(0)) && all(q < vec2<i32>(params.size)) && k != 4;
        let at = clamp(q, vec2<i32>(0), vec2<i32>(params.size) - 1);
        let o = unpack_guide(textureLoad(guide, at, 0));
        let tap = textureLoad(spatial_in, at, 0).rgb;
        let apart2 = f32(dot(offset, offset));
        // The weights' product as one exponential: the Gaussian's, the distance's, the
        // roughness's and the value's (its difference in units of the noise).
        let exponent = apart2 * per_apart
            + abs(o.distance - centre.distance) * per_distance / (sqrt(apart2) + 1.0)
            + abs(o.roughness - centre.roughness) * 20.0
            + abs(luminance(tap) - centre_luminance) * per_luminance;
        // The normals' cosine to the 32nd power.
        var normal = max(dot(centre.normal, o.normal), 0.0);
        normal *= normal;
        normal *= normal;
        normal *= normal;
        normal *= normal;
        normal *= normal;
        // (Not glossy this frame, a tap's value is a stale one, not to be multiplied even by 0.)
        let used = inside && o.stamp == params.stamp;
        let w = select(0.0, tent(t.x) * tent(t.y) * normal * exp(-exponent), used);
        sum += select(vec3<f32>(0.0), w * tap, used);
        weights += w;
    }
    textureStore(spatial_out, id.xy, vec4<f32>(sum / weights, value.a));
}
