//! The shading model in Rust: the mirror of `shading.wgsl`, used by the reference tracer and by
//! tests. The GPU-side layouts of lights and materials live here too, next to the model.

use crate::scene::{Material, PointLight, Scene};
use bytemuck::{Pod, Zeroable};
use glam::{Vec3, Vec4};

/// WGSL source of the shared shading module; shaders that shade prepend it.
pub const WGSL: &str = include_str!("shading.wgsl");

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuLight {
    pub position: [f32; 3],
    pub range: f32,
    pub color: [f32; 3],
    pub intensity: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuMaterial {
    pub diffuse: [f32; 3],
    pub reflectivity: f32,
    pub specular: [f32; 3],
    pub shininess: f32,
    pub metallic: f32,
    pub smoothness: f32,
    pub fresnel: u32,
    /// The reflectance texture's layer in [`super::scene_gpu::HitTextures`], or [`NO_LAYER`].
    pub reflectance_layer: u32,
    pub alpha_cutoff: f32,
    pub has_alpha_texture: u32,
    /// The diffuse texture's layer in [`super::scene_gpu::HitTextures`], or [`NO_LAYER`].
    pub texture_layer: u32,
    pub _pad: u32,
}

/// `texture_layer` (`reflectance_layer`) of a material without a diffuse (reflectance) texture.
pub const NO_LAYER: u32 = u32::MAX;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuLighting {
    pub ambient: [f32; 3],
    pub light_count: u32,
    pub background: [f32; 3],
    pub _pad: u32,
}

impl From<&PointLight> for GpuLight {
    fn from(l: &PointLight) -> Self {
        GpuLight {
            position: l.position.into(),
            range: l.range,
            color: l.color.into(),
            intensity: l.intensity,
        }
    }
}

impl From<&Material> for GpuMaterial {
    fn from(m: &Material) -> Self {
        GpuMaterial {
            diffuse: m.diffuse.into(),
            reflectivity: m.reflectivity,
            specular: m.specular.into(),
            shininess: m.shininess,
            metallic: m.metallic,
            smoothness: m.smoothness,
            fresnel: m.fresnel as u32,
            reflectance_layer: NO_LAYER,
            alpha_cutoff: m.alpha_cutoff,
            has_alpha_texture: m.alpha_texture.is_some() as u32,
            texture_layer: NO_LAYER,
            _pad: 0,
        }
    }
}

/// What a surface of material `m` with diffuse colour `base` mirrors: in .rgb its share of the
/// reflection at normal incidence per channel, in .a the most it mirrors at any angle (> 0 marks
/// a reflective surface). `factors`: its reflectance texture there (1 without one). The same
/// arithmetic as `surface_reflectance` in `shading.wgsl`.
pub fn surface_reflectance(m: &Material, base: Vec3, factors: Vec3) -> Vec4 {
    let metallic = m.metallic * factors.x;
    let smoothness = m.smoothness * factors.y;
    let f0 = Vec3::splat(m.reflectivity * factors.z).lerp(base, metallic) * smoothness;
    let most = if m.fresnel { smoothness } else { f0.max_element() };
    f0.extend(most)
}

/// The reflection's share per channel seen at `cos_theta` from the normal: Schlick's rise from
/// .rgb to .a for a Fresnel surface, else .rgb at every angle (the paper's blend).
pub fn reflection_weight(reflectance: Vec4, fresnel: bool, cos_theta: f32) -> Vec3 {
    let f0 = reflectance.truncate();
    if !fresnel {
        return f0;
    }
    let x = 1.0 - cos_theta.clamp(0.0, 1.0);
    f0 + (Vec3::splat(reflectance.w) - f0) * (x * x * x * x * x)
}

/// The paper's blend (§3.2.3) with a share per channel: the direct light keeps what the mirror
/// does not take, `(1 − max w)·direct + w·reflection`.
pub fn mirror_blend(direct: Vec3, reflection: Vec3, weight: Vec3) -> Vec3 {
    (1.0 - weight.max_element()) * direct + weight * reflection
}

/// Linear radiance leaving `p` (unit normal `n`) towards the unit direction `to_eye`; the same
/// arithmetic as `shade_surface` in `shading.wgsl`.
pub fn shade_surface(scene: &Scene, p: Vec3, n: Vec3, to_eye: Vec3, diffuse: Vec3, material: &Material) -> Vec3 {
    let mut c = scene.ambient * diffuse;
    for light in &scene.lights {
        let d = light.position - p;
        let dist = d.length();
        let s = d / dist.max(1e-20);
        let n_dot_s = n.dot(s);
        if n_dot_s <= 0.0 {
            continue;
        }
        let x = dist / light.range;
        let radiance = light.color * (light.intensity / (1.0 + x * x));
        let h = s + to_eye;
        let h_len = h.length();
        let specular = if h_len > 1e-6 {
            material.specular * n.dot(h / h_len).max(0.0).powf(material.shininess)
        } else {
            Vec3::ZERO
        };
        c += radiance * (diffuse * n_dot_s + specular);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's plain blend does not change with the angle; Fresnel runs from F0 at normal
    /// incidence to the smoothness at grazing angles; a metal's F0 is its diffuse colour.
    #[test]
    fn reflectance_is_the_plain_blend_or_fresnel_from_f0() {
        let base = Vec3::new(1.0, 0.5, 0.25);
        let mut plain = Material::new("plain", base);
        plain.reflectivity = 0.3;
        let r = surface_reflectance(&plain, base, Vec3::ONE);
        assert_eq!(r, Vec4::new(0.3, 0.3, 0.3, 0.3));
        for cos in [0.0, 0.5, 1.0] {
            assert_eq!(reflection_weight(r, false, cos), Vec3::splat(0.3));
        }
        let mut metal = Material::new("gold", base);
        (metal.metallic, metal.smoothness, metal.fresnel, metal.reflectivity) = (1.0, 0.5, true, 0.04);
        let r = surface_reflectance(&metal, base, Vec3::ONE);
        assert_eq!(r, (base * 0.5).extend(0.5));
        assert_eq!(reflection_weight(r, true, 1.0), base * 0.5);
        assert_eq!(reflection_weight(r, true, 0.0), Vec3::splat(0.5));
        // The texture's factors multiply: a texel that is not metal is a 4% dielectric.
        let r = surface_reflectance(&metal, base, Vec3::new(0.0, 1.0, 1.0));
        assert!((r - Vec4::new(0.02, 0.02, 0.02, 0.5)).abs().max_element() < 1e-7, "{r}");
        // The blend: the direct light keeps what the strongest channel leaves.
        let w = Vec3::new(0.5, 0.25, 0.0);
        assert_eq!(mirror_blend(Vec3::ONE, Vec3::splat(2.0), w), Vec3::new(1.5, 1.0, 0.5));
    }
}
