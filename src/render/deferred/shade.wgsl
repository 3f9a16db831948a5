// Deferred shading (the paper's §3.2.3): every pixel is lit with the shared model; pixels
// without a surface get the background. A reflective pixel (reflectivity > 0) of a traced
// frame blends in its traced reflection: out = (1 − r)·direct + r·reflection, the paper's alpha
// blend that gives diffuse reflections, with r per channel; a glTF surface adds its reflection,
// which the trace weighed by its lobe (Fresnel, masking). Output is sRGB-encoded 8-bit,
// and linear in half floats (for OpenEXR). Also counts the reflective pixels, the ones the
// selective scenario ray-traces, and the glossy ones (a rough glTF surface's: its reflection is
// traced by rays drawn from its lobe, and denoised).
// Prepended by shading.wgsl (group 0).

struct ShadeParams {
    eye: vec3<f32>,
    // 1 when this frame traced reflections.
    traced: u32,
    size: vec2<u32>,
    // 1 when the glossy pixels' reflections are the denoiser's (`denoised`).
    denoised: u32,
    _pad2: u32,
}

@group(1) @binding(0) var g_position_id: texture_2d<f32>;
@group(1) @binding(1) var g_normal_material: texture_2d<f32>;
@group(1) @binding(2) var g_diffuse_reflectivity: texture_2d<f32>;
@group(1) @binding(3) var output: texture_storage_2d<rgba8unorm, write>;
@group(1) @binding(4) var<uniform> params: ShadeParams;
@group(1) @binding(5) var<storage, read_write> counters: array<atomic<u32>>;
@group(1) @binding(6) var reflections: texture_2d<f32>;
@group(1) @binding(7) var output_linear: texture_storage_2d<rgba16float, write>;
@group(1) @binding(8) var g_reflectance: texture_2d<f32>;
@group(1) @binding(9) var denoised: texture_2d<f32>;

// False when the G-buffer has no reflectance target (`SceneGpu::plain_blend`): the share is then
// the reflectivity in every channel at every angle.
override REFLECTANCE: bool = true;

var<workgroup> reflective_in_group: atomic<u32>;
var<workgroup> glossy_in_group: atomic<u32>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let inside = all(id.xy < params.size);
    var reflective = false;
    var glossy = false;
    if inside {
        let pid = textureLoad(g_position_id, id.xy, 0);
        var color = lighting.background;
        if pid.w >= 0.0 {
            let nm = textureLoad(g_normal_material, id.xy, 0);
            let dr = textureLoad(g_diffuse_reflectivity, id.xy, 0);
            let to_eye = normalize(params.eye - pid.xyz);
            let material = u32(nm.w);
            let fresnel = materials[material].fresnel;
            var reflectance = vec4<f32>(dr.a);
            var roughness = 0.0;
            if REFLECTANCE {
                let f0_roughness = textureLoad(g_reflectance, id.xy, 0);
                reflectance = vec4<f32>(f0_roughness.rgb, dr.a);
                roughness = f0_roughness.a;
            }
            color = shade_surface(pid.xyz, nm.xyz, to_eye, dr.rgb, material, reflectance, roughness);
            reflective = dr.a > 0.0;
            glossy = fresnel != 0u && is_glossy(roughness);
            if reflective && params.traced != 0u {
                let traced = textureLoad(reflections, id.xy, 0);
                var reflection = traced.rgb;
                // (Not where this frame traced nothing, the coverage experiment's rows between:
                // the denoiser's output there is an earlier frame's.)
                if glossy && params.denoised != 0u && traced.a != UNTRACED {
                    // The denoiser filters the light the lobe gathers: its albedo back.
                    let albedo = lobe_albedo(reflectance.rgb, roughness, dot(nm.xyz, to_eye));
                    reflection = textureLoad(denoised, id.xy, 0).rgb * albedo;
                }
                if fresnel != 0u {
                    // glTF's model: the trace weighed its lobe's samples already.
                    color += reflection;
                } else {
                    var w = vec3<f32>(dr.a);
                    if REFLECTANCE {
                        w = reflection_weight(reflectance, fresnel, dot(nm.xyz, to_eye));
                    }
                    color = mirror_blend(color, reflection, w);
                }
            }
        }
        textureStore(output, id.xy, vec4<f32>(linear_to_srgb(color), 1.0));
        textureStore(output_linear, id.xy, vec4<f32>(color, 1.0));
    }
    // One global atomic per workgroup rather than per pixel.
    if reflective {
        atomicAdd(&reflective_in_group, 1u);
    }
    if glossy {
        atomicAdd(&glossy_in_group, 1u);
    }
    workgroupBarrier();
    if local == 0u {
        let n = atomicLoad(&reflective_in_group);
        if n > 0u {
            atomicAdd(&counters[0], n);
        }
        let g = atomicLoad(&glossy_in_group);
        if g > 0u {
            atomicAdd(&counters[1], g);
        }
    }
}
