//! The shading model in Rust: the mirror of `shading.wgsl`, used by the reference tracer and by
//! tests. The GPU-side layouts of lights and materials live here too, next to the model.
//!
//! Two models, chosen per material by `Material::fresnel`:
//! - the paper's (§3.2.3, Wolff 2013): Lambert diffuse and Blinn-Phong highlights lit by point
//!   lights, and the reflection blended in by one share, `(1 − max w)·direct + w·reflection`;
//! - glTF's metallic-roughness model (the specification's Appendix B): the diffuse colour
//!   c_diff = base·(1 − metallic), less what Fresnel reflects, and GGX highlights of F0 =
//!   mix(dielectric F0, base, metallic) and α = roughness² (`ggx.rs`); the reflection is the
//!   same lobe's, added: a mirror's weighted by Schlick's Fresnel, a rough surface's traced by
//!   rays drawn from its visible normals. The renderer's lights carry no 1/π (a white Lambert
//!   surface facing a light of radiance L shows L), so the specular BRDF is scaled by π alike.

use super::ggx::{ggx_specular, schlick};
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
    pub roughness: f32,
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
            roughness: m.roughness,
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
/// reflection at normal incidence per channel (glTF: F0), in .a the most it mirrors at any angle
/// (> 0 marks a reflective surface; glTF: 1, Fresnel's at grazing angles). `factors`: its
/// reflectance texture there (1 without one). The same arithmetic as `surface_reflectance` in
/// `shading.wgsl`.
pub fn surface_reflectance(m: &Material, base: Vec3, factors: Vec3) -> Vec4 {
    let metallic = m.metallic * factors.x;
    let f0 = Vec3::splat(m.reflectivity * factors.z).lerp(base, metallic);
    let most = if m.fresnel { 1.0 } else { f0.max_element() };
    f0.extend(most)
}

/// The roughness of a glTF surface; 0 (a mirror) for the paper's plain blend.
pub fn surface_roughness(m: &Material, factors: Vec3) -> f32 {
    if m.fresnel { m.roughness * factors.y } else { 0.0 }
}

/// The colour the lights' diffuse term scales: glTF's c_diff (a metal has none), else `base`.
pub fn diffuse_albedo(m: &Material, base: Vec3, factors: Vec3) -> Vec3 {
    if m.fresnel {
        base * (1.0 - m.metallic * factors.x)
    } else {
        base
    }
}

/// A mirror reflection's share per channel seen at `cos_theta` from the normal: Schlick's rise
/// from F0 for glTF's model, else .rgb at every angle (the paper's blend).
pub fn reflection_weight(reflectance: Vec4, fresnel: bool, cos_theta: f32) -> Vec3 {
    if fresnel {
        schlick(reflectance.truncate(), cos_theta)
    } else {
        reflectance.truncate()
    }
}

/// The paper's blend (§3.2.3) with a share per channel: the direct light keeps what the mirror
/// does not take, `(1 − max w)·direct + w·reflection`. (glTF's model adds its weighted
/// reflection instead.)
pub fn mirror_blend(direct: Vec3, reflection: Vec3, weight: Vec3) -> Vec3 {
    (1.0 - weight.max_element()) * direct + weight * reflection
}

/// Linear radiance leaving `p` (unit normal `n`) towards the unit direction `to_eye`; the same
/// arithmetic as `shade_surface` in `shading.wgsl`. `diffuse`: [`diffuse_albedo`];
/// `reflectance`: [`surface_reflectance`].
#[allow(clippy::too_many_arguments)]
pub fn shade_surface(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    to_eye: Vec3,
    diffuse: Vec3,
    material: &Material,
    reflectance: Vec4,
    roughness: f32,
) -> Vec3 {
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
        if material.fresnel {
            let h_sum = s + to_eye;
            let v_dot_h = if h_sum.dot(h_sum) > 1e-12 {
                to_eye.dot(h_sum.normalize())
            } else {
                1.0
            };
            let f0 = reflectance.truncate();
            let kd = Vec3::ONE - schlick(f0, v_dot_h);
            c += radiance * n_dot_s * (diffuse * kd + ggx_specular(n, s, to_eye, f0, roughness));
            continue;
        }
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
    /// incidence to 1 at grazing angles; a metal's F0 is its diffuse colour, its diffuse none.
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
        (metal.metallic, metal.roughness, metal.fresnel, metal.reflectivity) = (1.0, 0.5, true, 0.04);
        let r = surface_reflectance(&metal, base, Vec3::ONE);
        assert_eq!(r, base.extend(1.0));
        assert_eq!(reflection_weight(r, true, 1.0), base);
        assert_eq!(reflection_weight(r, true, 0.0), Vec3::ONE);
        assert_eq!(diffuse_albedo(&metal, base, Vec3::ONE), Vec3::ZERO);
        assert_eq!(surface_roughness(&metal, Vec3::new(1.0, 0.5, 1.0)), 0.25);
        // The texture's factors multiply: a texel that is not metal is a 4% dielectric with
        // the whole base colour as its diffuse.
        let r = surface_reflectance(&metal, base, Vec3::new(0.0, 1.0, 1.0));
        assert!((r - Vec4::new(0.04, 0.04, 0.04, 1.0)).abs().max_element() < 1e-7, "{r}");
        assert_eq!(diffuse_albedo(&metal, base, Vec3::new(0.0, 1.0, 1.0)), base);
        // The blend: the direct light keeps what the strongest channel leaves.
        let w = Vec3::new(0.5, 0.25, 0.0);
        assert_eq!(mirror_blend(Vec3::ONE, Vec3::splat(2.0), w), Vec3::new(1.5, 1.0, 0.5));
    }
}
