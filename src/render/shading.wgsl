// The shading model, shared by the deferred pass and the ray-traced hit shading, and mirrored
// once in Rust (`shading.rs`) for the reference tracer: the minimal deferred model of Wolff
// 2013 that the paper uses (§3.2.3) — point lights with distance attenuation, Lambert diffuse,
// Blinn-Phong specular, an ambient term — and, for glTF's materials (`fresnel`), glTF's
// metallic-roughness model with the GGX lobe (ggx.wgsl, prepended). No shadows, as in the paper.
//
// This module owns bind group 0 ("the scene"): lights, materials and the global terms, all
// uniforms, so that the scene costs no storage binding of WebGPU's 8 per stage. The scene's
// LIGHTS and MATERIALS counts come before this file (`SceneGpu::shading_wgsl`): the arrays'
// sizes and the light loop's bound are constants (a loop bounded by a uniform value makes
// lavapipe recompile the shader at every dispatch, "inline uniforms").

struct PointLight {
    position: vec3<f32>,
    range: f32,
    color: vec3<f32>,
    intensity: f32,
}

struct Material {
    diffuse: vec3<f32>,
    reflectivity: f32,
    specular: vec3<f32>,
    shininess: f32,
    metallic: f32,
    roughness: f32,
    fresnel: u32,
    // The reflectance texture's layer in the hit textures; NO_LAYER without one.
    reflectance_layer: u32,
    alpha_cutoff: f32,
    // 1 when the separate alpha mask is bound; otherwise the diffuse texture's alpha is used.
    has_alpha_texture: u32,
    // The diffuse texture's layer in the hit textures (trace.wgsl); NO_LAYER when untextured.
    texture_layer: u32,
    _pad: u32,
}

const NO_LAYER: u32 = 0xffffffffu;

struct Lighting {
    ambient: vec3<f32>,
    light_count: u32,
    background: vec3<f32>,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> lighting: Lighting;
@group(0) @binding(1) var<uniform> lights: array<PointLight, LIGHTS>;
@group(0) @binding(2) var<uniform> materials: array<Material, MATERIALS>;

// Linear radiance leaving point `p` with unit normal `n` towards the unit direction `to_eye`.
// `diffuse`: the diffuse colour (`diffuse_albedo`); `reflectance`: `surface_reflectance`'s
// (F0 for glTF's model, whose highlights are GGX's of `roughness`).
fn shade_surface(p: vec3<f32>, n: vec3<f32>, to_eye: vec3<f32>, diffuse: vec3<f32>, material: u32, reflectance: vec4<f32>, roughness: f32) -> vec3<f32> {
    let m = materials[material];
    var c = lighting.ambient * diffuse;
    // The bound is the constant LIGHTS (exactly the lights; one unlit light when none), not
    // `lighting.light_count`: lavapipe (Mesa 22) recompiles a shader whose loop bound is a
    // uniform on every dispatch ("inline uniforms") and keeps the code, ~0.4 MB a frame.
    for (var i = 0u; i < LIGHTS; i++) {
        let light = lights[i];
        let d = light.position - p;
        let dist = length(d);
        let s = d / max(dist, 1e-20);
        let n_dot_s = dot(n, s);
        if n_dot_s <= 0.0 {
            continue;
        }
        let x = dist / light.range;
        let radiance = light.color * (light.intensity / (1.0 + x * x));
        if m.fresnel != 0u {
            // glTF: the diffuse keeps what the microfacets' Fresnel does not reflect.
            let h_sum = s + to_eye;
            let v_dot_h = select(1.0, dot(to_eye, normalize(h_sum)), dot(h_sum, h_sum) > 1e-12);
            let kd = vec3<f32>(1.0) - schlick(reflectance.rgb, v_dot_h);
            c += radiance * n_dot_s * (diffuse * kd + ggx_specular(n, s, to_eye, reflectance.rgb, roughness));
            continue;
        }
        var specular = vec3<f32>(0.0);
        let h = s + to_eye;
        let h_len = length(h);
        if h_len > 1e-6 {
            specular = m.specular * pow(max(dot(n, h / h_len), 0.0), m.shininess);
        }
        c += radiance * (diffuse * n_dot_s + specular);
    }
    return c;
}

// What a surface of material `m` with diffuse colour `base` mirrors (shading.rs has the model):
// .rgb its share of the reflection at normal incidence (glTF: F0), .a the most at any angle
// (> 0: it is reflective; glTF: 1, Fresnel's at grazing angles). `factors`: its reflectance
// texture there (metallic, roughness, reflectivity).
fn surface_reflectance(m: Material, base: vec3<f32>, factors: vec3<f32>) -> vec4<f32> {
    let metallic = m.metallic * factors.x;
    let f0 = mix(vec3<f32>(m.reflectivity * factors.z), base, metallic);
    let most = select(max(f0.r, max(f0.g, f0.b)), 1.0, m.fresnel != 0u);
    return vec4<f32>(f0, most);
}

// The roughness of a glTF surface (0 for the paper's plain blend: a mirror).
fn surface_roughness(m: Material, factors: vec3<f32>) -> f32 {
    return select(0.0, m.roughness * factors.y, m.fresnel != 0u);
}

// The colour the lights' diffuse term scales: glTF's c_diff, a metal's none.
fn diffuse_albedo(m: Material, base: vec3<f32>, factors: vec3<f32>) -> vec3<f32> {
    return select(base, base * (1.0 - m.metallic * factors.x), m.fresnel != 0u);
}

// A mirror reflection's share per channel at `cos_theta` from the normal: Schlick's rise from
// F0 for glTF's model, else .rgb (the paper's blend).
fn reflection_weight(reflectance: vec4<f32>, fresnel: u32, cos_theta: f32) -> vec3<f32> {
    if fresnel == 0u {
        return reflectance.rgb;
    }
    return schlick(reflectance.rgb, cos_theta);
}

// The paper's blend (§3.2.3) with a share per channel: (1 − max w)·direct + w·reflection.
// (glTF's model adds its reflection to the direct light instead, weighted by the lobe: the
// direct light is only the diffuse and the highlights.)
fn mirror_blend(direct: vec3<f32>, reflection: vec3<f32>, weight: vec3<f32>) -> vec3<f32> {
    return (1.0 - max(weight.r, max(weight.g, weight.b))) * direct + weight * reflection;
}

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055, 12.92 * x, x <= vec3<f32>(0.0031308));
}
