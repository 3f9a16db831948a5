//! The shading model in Rust: the mirror of `shading.wgsl`, used by the reference tracer and by
//! tests. The GPU-side layouts of lights and materials live here too, next to the model.

use crate::scene::{Material, PointLight, Scene};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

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
    pub alpha_cutoff: f32,
    pub has_alpha_texture: u32,
    /// The diffuse texture's layer in [`super::scene_gpu::HitTextures`], or [`NO_LAYER`].
    pub texture_layer: u32,
    pub _pad: u32,
}

/// `texture_layer` of a material without a diffuse texture.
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
            alpha_cutoff: m.alpha_cutoff,
            has_alpha_texture: m.alpha_texture.is_some() as u32,
            texture_layer: NO_LAYER,
            _pad: 0,
        }
    }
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
