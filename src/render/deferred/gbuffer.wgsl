// The deferred geometry step (the paper's §3.2.2, Figure 3): per pixel the closest surface's
// position + triangle id, normal (+ material id in the unused channel), diffuse + reflectivity,
// ray origin + ray power (the eye and 1 for the first bounce; the recursion's state later), and
// the reflectance at normal incidence (a metal's tint; the rise by Fresnel is the shade pass's)
// + glTF's roughness. The diffuse is the lights' (`diffuse_albedo`: a glTF metal's is black).
// Prepended by shading.wgsl (group 0: materials) and material.wgsl (group 2).

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // The G-buffer's width and height in pixels, and the sub-pixel grid its vertices are
    // snapped to (`--snap-vertices`: 16; 0: none).
    viewport: vec4<f32>,
}

@group(1) @binding(0) var<uniform> camera: Camera;

struct VertexOut {
    // Invariant: a later G-buffer pass draws where this depth is (gbuffer.rs).
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) triangle_id: u32,
    @location(4) @interpolate(flat) material: u32,
}

// `--snap-vertices`: the vertex moved to the nearest point of a 1/`grid`-pixel grid (16: the
// coarsest sub-pixel precision Vulkan allows, SwiftShader's; lavapipe's is 1/256), so that
// every rasterizer gets the same fixed-point vertices and gives a silhouette's pixels to the
// same triangles (0.085% → 0.009% of the teapot's pixels differed between the two at 320×180).
// The 1/1024-pixel nudge keeps it on the grid whether a rasterizer rounds or truncates. A
// vertex behind the eye is left to the clipper.
fn snap_to_subpixels(clip: vec4<f32>, size: vec2<f32>, grid: f32) -> vec4<f32> {
    if grid == 0.0 || clip.w <= 0.0 {
        return clip;
    }
    let flip = vec2<f32>(0.5, -0.5);
    let pixels = (clip.xy / clip.w * flip + 0.5) * size;
    let snapped = round(pixels * grid) / grid + 1.0 / 1024.0;
    return vec4<f32>((snapped / size - 0.5) / flip * clip.w, clip.zw);
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = snap_to_subpixels(camera.view_proj * vec4<f32>(v.position, 1.0), camera.viewport.xy, camera.viewport.z);
    out.world = v.position;
    out.normal = v.normal;
    out.uv = v.uv;
    out.triangle_id = v.triangle_id;
    out.material = v.material;
    return out;
}

// False when every material is a plain blend (`SceneGpu::plain_blend`): the reflectance target
// is not attached and the reflectance texture not sampled.
override REFLECTANCE: bool = true;

struct GBufferOut {
    @location(0) position_id: vec4<f32>,
    @location(1) normal_material: vec4<f32>,
    @location(2) diffuse_reflectivity: vec4<f32>,
    @location(3) ray_origin_power: vec4<f32>,
    @location(4) reflectance: vec4<f32>,
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> GBufferOut {
    let m = materials[in.material];
    var factors = vec3<f32>(1.0);
    if REFLECTANCE {
        factors = material_reflectance_factors(in.uv);
    }
    let diffuse = material_diffuse(m, in.uv);
    // A plain blend's reflectance is its reflectivity (`Material::plain_blend`); reading no more
    // of the material saves lavapipe's gathers (BENCHMARKS.md: 1.24× on Sponza's G-buffer).
    var reflectance = vec4<f32>(m.reflectivity);
    var roughness = 0.0;
    var albedo = diffuse;
    if REFLECTANCE {
        reflectance = surface_reflectance(m, diffuse, factors);
        roughness = surface_roughness(m, factors);
        albedo = diffuse_albedo(m, diffuse, factors);
    }
    // Two-sided: the back of a surface shades with the normal turned towards the viewer.
    var n = unit_normal(in.normal);
    if !front {
        n = -n;
    }
    var out: GBufferOut;
    out.position_id = vec4<f32>(in.world, f32(in.triangle_id));
    out.normal_material = vec4<f32>(n, f32(in.material));
    out.diffuse_reflectivity = vec4<f32>(albedo, reflectance.a);
    out.ray_origin_power = vec4<f32>(camera.eye.xyz, 1.0);
    out.reflectance = vec4<f32>(reflectance.rgb, roughness);
    return out;
}
