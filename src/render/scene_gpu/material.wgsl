// What the two passes that rasterize surfaces (the G-buffer and the A-buffers) share: the scene
// vertex layout, a material's textures (group 2) and its alpha-tested diffuse colour.
// Prepended by shading.wgsl (the materials).

@group(2) @binding(0) var diffuse_texture: texture_2d<f32>;
@group(2) @binding(1) var alpha_texture: texture_2d<f32>;
@group(2) @binding(2) var material_sampler: sampler;
// (metallic, smoothness, reflectivity) factors per texel; 1×1 white without one.
@group(2) @binding(3) var reflectance_texture: texture_2d<f32>;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) triangle_id: u32,
    @location(2) normal: vec3<f32>,
    @location(3) material: u32,
    @location(4) uv: vec2<f32>,
}

// The diffuse colour at `uv`; discards the fragment where the alpha test fails. Call it first,
// in uniform control flow (implicit derivatives).
fn material_diffuse(material: Material, uv: vec2<f32>) -> vec3<f32> {
    let texel = textureSample(diffuse_texture, material_sampler, uv);
    let mask = textureSample(alpha_texture, material_sampler, uv);
    return alpha_tested(material, texel, mask);
}

// The same with the alpha test at mip level 0 (the A-buffers': see abuffer.wgsl). Only a
// cut-out material binds a real texture as its mask (scene_gpu.rs), so only it reads level 0
// of a large texture (every material sampling level 0 made the A-buffer passes 1.1× slower).
fn material_diffuse_sharp_alpha(material: Material, uv: vec2<f32>) -> vec3<f32> {
    let texel = textureSample(diffuse_texture, material_sampler, uv);
    let mask = textureSampleLevel(alpha_texture, material_sampler, uv, 0.0);
    return alpha_tested(material, texel, mask);
}

// The diffuse colour; discards the fragment where the mask's alpha fails the test. The mask is
// the material's alpha mask (its red channel), else its diffuse texture where it is cut out
// (alpha), else white.
fn alpha_tested(material: Material, texel: vec4<f32>, mask: vec4<f32>) -> vec3<f32> {
    let alpha = select(mask.a, mask.r, material.has_alpha_texture != 0u);
    if alpha < material.alpha_cutoff {
        discard;
    }
    return material.diffuse * texel.rgb;
}

// The reflectance texture at `uv` (call it in uniform control flow, before any discard).
fn material_reflectance_factors(uv: vec2<f32>) -> vec3<f32> {
    return textureSample(reflectance_texture, material_sampler, uv).rgb;
}

// An interpolated vertex normal, renormalised (interpolation shortens it).
fn unit_normal(n: vec3<f32>) -> vec3<f32> {
    let len = length(n);
    return select(vec3<f32>(0.0, 1.0, 0.0), n / len, len > 1e-20);
}
