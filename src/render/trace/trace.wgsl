// Ray-traced reflections (the paper's §3.1.2, §3.2.2).
//
// `compact` lists the pixels to trace — every covered pixel (full, Hu et al.) or only the
// reflective ones (selective, bvh) — with one atomic append per workgroup; `prepare_dispatch`
// turns the count into indirect dispatch arguments, so that `trace` costs what the list holds,
// not the screen. `trace` reflects the eye ray about the G-buffer normal and follows it with
// `trace_ray`, which the traversal that follows this file defines: through the voxels and
// A-buffers (trace_grid.wgsl, with the layout's texel search) or through a BVH
// (trace_bvh.wgsl); the hit is shaded here, the same way for both. With the screen-space stage
// on, the first bounce asks the screen first (screen_space.wgsl) and the traversal only where
// the screen cannot tell, from where the screen left the ray. Every loop has a fixed bound.
// Prepended by shading.wgsl (group 0), grid.wgsl, vertex.wgsl and the traversal's group 1;
// followed by screen_space.wgsl and the traversal.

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
    // Rays per chunk: the trace is dispatched (and submitted) chunk by chunk.
    chunk_rays: u32,
    // Rays start this far (texels) off their surface: the reference's ε (trace/mod.rs).
    origin_offset: f32,
    // 1: the first bounce is marched on the screen first (screen_space.wgsl).
    screen_space: u32,
    // Rays per glossy pixel (`--glossy-rays`), and the frame's index in its sequence: which of
    // the pixel's low-discrepancy numbers its lobe samples take.
    glossy_rays: u32,
    frame: u32,
    // Where in pixel_list the glossy pixels' list starts (its count, then the pixels; the
    // denoiser's), 0 where none is listed (no glossy surface, or no denoiser).
    glossy_list: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    // The scene box and the texel units the rays are measured in (the voxels' grid, copied:
    // one binding for all the trace's parameters).
    grid: Grid,
    // Selective refresh of the packed layout: the box (min, max; A-buffer texels) that holds
    // the moving meshes now, which the trace walks apart (trace_grid.wgsl).
    moving_region: array<vec4<f32>, 2>,
    // The G-buffer's camera (the screen-space stage projects the rays with it).
    view_proj: mat4x4<f32>,
}

// Storage, not uniform: see trace/mod.rs (lavapipe's inline uniforms).
@group(2) @binding(0) var<storage, read> params: TraceParams;
@group(2) @binding(3) var g_position_id: texture_2d<f32>;
@group(2) @binding(4) var g_normal_material: texture_2d<f32>;
@group(2) @binding(5) var g_diffuse_reflectivity: texture_2d<f32>;
@group(2) @binding(6) var g_ray_origin_power: texture_2d<f32>;
// F0 and glTF's roughness (a glossy surface's lobe).
@group(2) @binding(7) var g_reflectance: texture_2d<f32>;
// [0]: pixels listed; then 64-bit (low, high) frame totals of the trace's work: entries loaded
// (TRACE_LOADED), entries in a ray's depth window, exact triangle tests, texels visited, BVH
// nodes visited, voxels visited (3D-DDA steps), texels searched that held no entry, rays the
// screen resolved, depth-pyramid lookups, glossy rays.
@group(2) @binding(8) var<storage, read_write> trace_counters: array<atomic<u32>>;
// Group 3 of compact and prepare_dispatch. Per chunk of the list, 4 words: its indirect
// dispatch arguments (its own group: the trace reads it as its indirect arguments, which
// excludes storage use); and the list of pixels to trace, NO_PIXEL past its end.
@group(3) @binding(0) var<storage, read_write> dispatch_args: array<u32>;
@group(3) @binding(1) var<storage, read_write> pixel_list: array<u32>;
// Group 3 of the trace: its chunk of the list (pixel_list at a dynamic offset per chunk).
@group(3) @binding(2) var<storage, read> chunk_pixels: array<u32>;
// Per pixel: the reflected colour (linear); written where traced. A storage texture: storage
// buffers are the scarcer binding (WebGPU: 8 per stage, 4 storage textures).
@group(2) @binding(10) var reflections: texture_storage_2d<rgba32float, write>;
// The scene's vertices (this frame's positions; each names its triangle's material).
@group(2) @binding(12) var<storage, read> vertices: array<Vertex>;
// Every diffuse texture as one layer (Material.texture_layer), for sampling at hits.
@group(2) @binding(14) var hit_textures: texture_2d_array<f32>;
@group(2) @binding(15) var hit_sampler: sampler;

const GROUP: u32 = 64u;
// No bound on how far a ray goes (past the scene box).
const NO_LIMIT: f32 = 3.4e38;
const MAX_BOUNCES: u32 = 8u;
// The list's words past its end, up to the next whole workgroup.
const NO_PIXEL: u32 = 0xffffffffu;

// The vertices of the triangle whose id is `id` start here (the table in the vertices' spare
// word, scene_gpu/mod.rs).
fn first_vertex(id: u32) -> u32 {
    return vertices[id].first_of_triangle;
}

// Counter slots (see trace/mod.rs), each a (low, high) pair.
const TRACE_LOADED: u32 = 2u;
const TRACE_IN_WINDOW: u32 = 4u;
const TRACE_EXACT_TESTS: u32 = 6u;
const TRACE_TEXELS: u32 = 8u;
const TRACE_NODES: u32 = 10u;
const TRACE_VOXELS: u32 = 12u;
const TRACE_EMPTY_TEXELS: u32 = 14u;
const TRACE_SCREEN_HITS: u32 = 16u;
const TRACE_SCREEN_STEPS: u32 = 18u;
const TRACE_GLOSSY_RAYS: u32 = 20u;
// The most rays per glossy pixel.
const MAX_GLOSSY_RAYS: u32 = 16u;

// This invocation's work, added to the frame's totals once, at its end.
var<private> work_loaded: u32;
var<private> work_in_window: u32;
var<private> work_exact_tests: u32;
var<private> work_texels: u32;
var<private> work_nodes: u32;
var<private> work_voxels: u32;
var<private> work_empty_texels: u32;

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
var<workgroup> group_glossy_base: u32;

@compute @workgroup_size(8, 8)
fn compact(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    var wanted = false;
    var glossy = false;
    if id.x < params.width && id.y < params.height {
        let pid = textureLoad(g_position_id, id.xy, 0);
        let r = textureLoad(g_diffuse_reflectivity, id.xy, 0).a;
        let in_region = id.y % params.region_period < params.region_rows;
        wanted = pid.w >= 0.0 && (params.all_covered != 0u || r > 0.0) && in_region;
        if !wanted {
            textureStore(reflections, id.xy, vec4<f32>(0.0, 0.0, 0.0, UNTRACED));
        }
        if wanted && params.glossy_list != 0u {
            // Traced from its GGX lobe: the denoiser's pixel (a glTF surface rough beyond a
            // mirror, as trace() decides; the G-buffer's roughness is 0 but on a glTF one).
            glossy = is_glossy(textureLoad(g_reflectance, id.xy, 0).a);
        }
    }
    // One workgroup atomic for both lists: the pixels to trace in the low 16 bits, the glossy
    // ones in the high (64 each at most).
    var slots = 0u;
    if wanted {
        slots = atomicAdd(&group_count, select(1u, 0x10001u, glossy));
    }
    let slot = slots & 0xffffu;
    let glossy_slot = slots >> 16u;
    workgroupBarrier();
    if local == 0u {
        let counts = atomicLoad(&group_count);
        group_base = atomicAdd(&trace_counters[0], counts & 0xffffu);
        if counts > 0xffffu {
            group_glossy_base = atomicAdd(&trace_counters[1], counts >> 16u);
        }
    }
    workgroupBarrier();
    let pixel = id.y * params.width + id.x;
    if wanted {
        pixel_list[group_base + slot] = pixel;
    }
    if glossy {
        pixel_list[params.glossy_list + 1u + group_glossy_base + glossy_slot] = pixel;
    }
}

// Each chunk's share of the list: chunk_rays rays, the last ones fewer, those past the end none;
// the last workgroup's invocations past the end read NO_PIXEL. The last 4 words: the denoiser's
// dispatch over the glossy pixels, 64 a workgroup, in rows of at most 65535 workgroups (WebGPU's
// limit per dimension); its invocations past the list's count (which heads it) do nothing.
@compute @workgroup_size(1)
fn prepare_dispatch() {
    let listed = atomicLoad(&trace_counters[0]);
    for (var k = 0u; k < GROUP; k++) {
        if listed + k < arrayLength(&pixel_list) {
            pixel_list[listed + k] = NO_PIXEL;
        }
    }
    let glossy_args = arrayLength(&dispatch_args) - 4u;
    let glossy_groups = (atomicLoad(&trace_counters[1]) + GROUP - 1u) / GROUP;
    let row = clamp(glossy_groups, 1u, 65535u);
    dispatch_args[glossy_args] = select(0u, row, glossy_groups > 0u);
    dispatch_args[glossy_args + 1u] = (glossy_groups + row - 1u) / row;
    dispatch_args[glossy_args + 2u] = 1u;
    if params.glossy_list != 0u {
        pixel_list[params.glossy_list] = atomicLoad(&trace_counters[1]);
    }
    for (var chunk = 0u; chunk < glossy_args / 4u; chunk++) {
        let first = chunk * params.chunk_rays;
        let rays = min(listed - min(listed, first), params.chunk_rays);
        dispatch_args[4u * chunk] = (rays + GROUP - 1u) / GROUP;
        dispatch_args[4u * chunk + 1u] = 1u;
        dispatch_args[4u * chunk + 2u] = 1u;
    }
}

struct Hit {
    found: bool,
    // Along the ray, in A-buffer texels.
    t: f32,
    triangle_id: u32,
    // Where on the triangle the surface is taken: where the ray meets the triangle's plane (or,
    // for a ray running along the plane, the triangle's point nearest the ray where it passed
    // the entry's depth).
    barycentric: vec3<f32>,
}

fn miss() -> Hit {
    var h: Hit;
    h.found = false;
    return h;
}

// The path's length up to the ray's origin (world units): the pixel's cone has spread over it.
var<private> path_length: f32;

// A texture layer of triangle (a, b, c) sampled at barycentrics `w` of a hit `t`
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
// MIN_T is prepended by trace/mod.rs (the CPU's rays use the same).
// How far outside its triangle (in barycentric terms) a hit still counts: rounding on shared
// edges.
const INSIDE: f32 = 1e-4;

// A hit as shaded: position (world), shading normal, diffuse colour, distance (world), material,
// and what it mirrors (`surface_reflectance`).
struct Surface {
    position: vec3<f32>,
    normal: vec3<f32>,
    diffuse: vec3<f32>,
    t: f32,
    material: u32,
    reflectance: vec4<f32>,
    roughness: f32,
    // False where the material's alpha test fails at the hit (a cut-out surface's hole).
    opaque: bool,
}

// The hit on its triangle: where the ray met the triangle's plane, the interpolated normal
// and uv there, and the diffuse and reflectance textures sampled at that uv with the mip level
// of the pixel's cone, as the reference samples them. `o`, `d`: the ray (texels).
fn surface_at(h: Hit, o: vec3<f32>, d: vec3<f32>, to_texels: f32) -> Surface {
    var s: Surface;
    s.position = (o + d * h.t) / to_texels + params.grid.box_min;
    s.t = h.t / to_texels;
    s.opaque = true;
    let first = first_vertex(h.triangle_id);
    let a = vertices[first];
    let b = vertices[first + 1u];
    let c = vertices[first + 2u];
    s.material = a.material;
    let material = materials[s.material];
    let w = h.barycentric;
    let n = a.normal * w.x + b.normal * w.y + c.normal * w.z;
    if length(n) > 1e-20 {
        s.normal = normalize(n);
    } else {
        s.normal = normalize(cross(b.position - a.position, c.position - a.position));
    }
    var base = material.diffuse;
    if material.texture_layer != NO_LAYER {
        // The layer's alpha is the material's mask (scene_gpu.rs).
        let texel = texture_at(a, b, c, material.texture_layer, w, s.t);
        base = material.diffuse * texel.rgb;
        s.opaque = material.alpha_cutoff <= 0.0 || texel.a >= material.alpha_cutoff;
    }
    var factors = vec3<f32>(1.0);
    if material.reflectance_layer != NO_LAYER {
        factors = texture_at(a, b, c, material.reflectance_layer, w, s.t).rgb;
    }
    s.reflectance = surface_reflectance(material, base, factors);
    s.roughness = surface_roughness(material, factors);
    s.diffuse = diffuse_albedo(material, base, factors);
    return s;
}

struct SurfaceHit {
    hit: Hit,
    surface: Surface,
}

// The most holes of cut-out surfaces a ray goes on through before its hit (the reference
// re-casts up to 64 times; a ray through 8 holes counts as a miss here).
const ALPHA_RECASTS: u32 = 8u;

// The first hit along o + t·d (texels), t past `t_start`, that passes its alpha test, and its
// surface; `candidate`, if found, is a hit already known (the screen's): the traversal then
// looks only before it, and it is the hit where nothing nearer is. An A-buffer fragment of a
// cut-out surface (leaves, chains) was kept or dropped by the alpha at one point of its texel;
// the hit's own alpha decides here, filtered as the reference filters it, and a ray that met a
// hole goes on from there. The test reuses the hit's texture sample, so opaque hits cost
// nothing more (testing every candidate in the texel search instead made the trace 1.35×
// slower on lavapipe for the same result). One traversal and one surface for both kinds of
// hit: llvmpipe runs a branch's texture lookups even where no lane takes it.
fn first_opaque_hit(o: vec3<f32>, d: vec3<f32>, skip: u32, to_texels: f32, t_start: f32, candidate: Hit) -> SurfaceHit {
    var start = t_start;
    var past = skip;
    var known = candidate;
    for (var i = 0u; i < ALPHA_RECASTS; i++) {
        let t_max = select(NO_LIMIT, known.t - MIN_T, known.found);
        var h = trace_ray(o + d * start, d, past, t_max - start);
        h.t += start;
        // (The grid's walk may return a hit in its last voxel past the limit.)
        if !h.found || h.t >= t_max {
            h = known;
            known.found = false;
        }
        if !h.found {
            break;
        }
        let s = surface_at(h, o, d, to_texels);
        if s.opaque {
            return SurfaceHit(h, s);
        }
        start = h.t;
        past = h.triangle_id;
    }
    var none: SurfaceHit;
    none.hit = miss();
    return none;
}

// A reflection of direction `d` at a surface of normal `n` (facing the ray), material
// `material` with reflectance `f0_most` and roughness `roughness`: the mirror direction, or
// (glTF's rough surfaces) one drawn from the GGX lobe's visible normals with `u`; .weight its
// share of what it brings back (a mirror's `reflection_weight`, a lobe sample's estimator
// weight).
fn reflect_at(d: vec3<f32>, n: vec3<f32>, material: u32, f0_most: vec4<f32>, roughness: f32, u: vec2<f32>) -> LobeSample {
    let fresnel = materials[material].fresnel;
    if fresnel != 0u && is_glossy(roughness) {
        return sample_lobe(n, -d, f0_most.rgb, roughness, u);
    }
    var mirror: LobeSample;
    mirror.direction = reflect(d, n);
    mirror.weight = reflection_weight(f0_most, fresnel, dot(n, -d));
    return mirror;
}

// The `index`th of a pixel's two-dimensional low-discrepancy numbers for bounce `bounce`: the
// R2 sequence (Roberts 2018: the plastic number's fractions, in 32-bit fixed point so that
// frames never lose precision) shifted by a hash of the pixel and the bounce (Cranley–
// Patterson), so that neighbours decorrelate and a pixel's frames stratify its lobe.
fn lobe_numbers(pixel: u32, index: u32, bounce: u32) -> vec2<f32> {
    let shift = hash2(pixel * MAX_BOUNCES + bounce);
    let x = vec2<u32>(index * 3242174889u, index * 2447445414u) + shift;
    return vec2<f32>(x >> vec2<u32>(8u)) * (1.0 / 16777216.0);
}

// Two well-mixed words of `key` (PCG's output permutation, twice).
fn hash2(key: u32) -> vec2<u32> {
    let a = pcg_hash(key);
    return vec2<u32>(a, pcg_hash(a ^ 0x9e3779b9u));
}

fn pcg_hash(key: u32) -> u32 {
    let state = key * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// What one path from the pixel's surface brings back: its first direction `d` already drawn
// (with its `weight`; from a lobe of roughness `lobe_roughness`, 0 for a mirror), then the
// bounces, each hit shaded and, while it mirrors, reflected on. Path regularization (as
// Cycles' "filter glossy"): a hit reached through a glossy lobe shades its highlights at least
// as rough as that lobe — a sharp highlight seen through a blur is a blur, and unregularized
// its rare hits are fireflies that no sample count averages away.
fn trace_path(xy: vec2<u32>, pixel: u32, sample_index: u32, surface: vec3<f32>, n0: vec3<f32>, first: LobeSample, lobe_roughness: f32, skip0: u32, to_texels: f32, eye_path: f32) -> vec3<f32> {
    var d = first.direction;
    var path_roughness = lobe_roughness;
    var weight = first.weight;
    // A hair off the surface: the planes it leaves are told apart by MIN_T, not by distance.
    var o = (surface - params.grid.box_min) * to_texels + n0 * params.origin_offset;
    var skip = skip0;
    var colour = vec3<f32>(0.0);
    path_length = eye_path;
    for (var bounce = 0u; bounce < min(params.bounces, MAX_BOUNCES); bounce++) {
        if all(weight == vec3<f32>(0.0)) {
            // Below the surface: the lobe's sample brings nothing back.
            break;
        }
        // The first bounce asks the screen first; the world-space traversal then starts from
        // where the screen last knew the way free, and where the screen found a hit it looks
        // only over the last stretch before it, which the pixels' sampling cannot vouch for (a
        // cut-out's leaf, a decal, a thin edge between the samples).
        var screen = miss();
        var t_start = 0.0;
        if bounce == 0u && params.screen_space != 0u {
            let march = screen_march(xy, o, d, skip, to_texels);
            screen = march.hit;
            // A texel back from the last point known free: the traversal's start is not
            // rounded past a surface there.
            t_start = max(march.t_free - 1.0, 0.0);
        }
        let found = first_opaque_hit(o, d, skip, to_texels, t_start, screen);
        screen_hits += u32(screen.found && found.hit.found && found.hit.t == screen.t && found.hit.triangle_id == screen.triangle_id);
        let h = found.hit;
        if !h.found {
            colour += weight * lighting.background;
            if bounce == 0u {
                first_hit_distance += params.grid.box_size;
            }
            break;
        }
        let s = found.surface;
        if bounce == 0u {
            first_hit_distance += s.t;
        }
        path_length += s.t;
        let p_texels = (s.position - params.grid.box_min) * to_texels;
        let hn = select(s.normal, -s.normal, dot(s.normal, d) > 0.0);
        let c = shade_surface(s.position, hn, -d, s.diffuse, s.material, s.reflectance, max(s.roughness, path_roughness));
        if bounce + 1u == min(params.bounces, MAX_BOUNCES) || s.reflectance.a <= 0.0 {
            colour += weight * c;
            break;
        }
        // Recursion: what this hit reflects, by its share seen along the ray (the ray power):
        // blended as the shade pass blends the first (the paper's), or added (glTF's).
        let next = reflect_at(d, hn, s.material, s.reflectance, s.roughness, lobe_numbers(pixel, sample_index, bounce + 1u));
        if materials[s.material].fresnel != 0u && is_glossy(s.roughness) {
            path_roughness = max(path_roughness, s.roughness);
        }
        if materials[s.material].fresnel != 0u {
            colour += weight * c;
        } else {
            colour += weight * (1.0 - max(next.weight.r, max(next.weight.g, next.weight.b))) * c;
        }
        weight *= next.weight;
        d = next.direction;
        o = p_texels + hn * params.origin_offset;
        skip = h.triangle_id;
    }
    return colour;
}

// The first bounces' rays that the screen resolved, and their hits' distances (world; the scene
// box's size for a miss), summed over the pixel's rays.
var<private> screen_hits: u32;
var<private> first_hit_distance: f32;

@compute @workgroup_size(64)
fn trace(@builtin(global_invocation_id) id: vec3<u32>) {
    // A chunk's dispatch covers at most its chunk_rays (a whole number of workgroups).
    let pixel = chunk_pixels[id.x];
    if pixel == NO_PIXEL {
        return;
    }
    let xy = vec2<u32>(pixel % params.width, pixel / params.width);
    let pid = textureLoad(g_position_id, xy, 0);
    let nm = textureLoad(g_normal_material, xy, 0);
    let ray = textureLoad(g_ray_origin_power, xy, 0);
    let material = u32(nm.w);
    let fresnel = materials[material].fresnel != 0u;
    var f0_most = vec4<f32>(0.0);
    var roughness = 0.0;
    if fresnel {
        let f0_roughness = textureLoad(g_reflectance, xy, 0);
        f0_most = vec4<f32>(f0_roughness.rgb, 1.0);
        roughness = f0_roughness.a;
    }
    let to_texels = f32(params.grid.abuffer) / params.grid.box_size;
    let d = normalize(pid.xyz - ray.xyz);
    // A glossy pixel traces `glossy_rays` rays from its lobe (each their own path), averaged;
    // any other one ray: the eye ray reflected about the normal.
    let glossy = fresnel && is_glossy(roughness);
    let rays = select(1u, clamp(params.glossy_rays, 1u, MAX_GLOSSY_RAYS), glossy);
    let lobe_roughness = select(0.0, roughness, glossy);
    var colour = vec3<f32>(0.0);
    for (var k = 0u; k < MAX_GLOSSY_RAYS; k++) {
        if k == rays {
            break;
        }
        let index = params.frame * rays + k;
        var first: LobeSample;
        if fresnel {
            first = reflect_at(d, nm.xyz, material, f0_most, roughness, lobe_numbers(pixel, index, 0u));
        } else {
            // The paper's blend: the shade pass weighs the reflection.
            first.direction = reflect(d, nm.xyz);
            first.weight = vec3<f32>(1.0);
        }
        colour += trace_path(xy, pixel, index, pid.xyz, nm.xyz, first, lobe_roughness, u32(pid.w), to_texels, length(pid.xyz - ray.xyz));
    }
    colour /= f32(rays);
    // Alpha: the first hits' mean distance (the denoiser's blur), negative where the screen
    // resolved the first bounce (the screen-space debug picture).
    let distance = first_hit_distance / f32(rays);
    textureStore(reflections, xy, vec4<f32>(colour, select(distance, -distance, screen_hits > 0u)));
    add_work(TRACE_LOADED, work_loaded);
    add_work(TRACE_IN_WINDOW, work_in_window);
    add_work(TRACE_EXACT_TESTS, work_exact_tests);
    add_work(TRACE_TEXELS, work_texels);
    add_work(TRACE_NODES, work_nodes);
    add_work(TRACE_VOXELS, work_voxels);
    add_work(TRACE_EMPTY_TEXELS, work_empty_texels);
    add_work(TRACE_SCREEN_HITS, screen_hits);
    add_work(TRACE_SCREEN_STEPS, work_screen_steps);
    add_work(TRACE_GLOSSY_RAYS, select(0u, rays, glossy));
}
