//! Helpers shared by the integration tests (each test binary includes this module).
#![allow(dead_code)]

use glam::{DVec3, Vec3};
use srrt::scene::Scene;
use srrt::{AdapterChoice, Gpu};
use std::path::Path;

/// The device every test renders on: whatever `srrt` picks (lavapipe on CI).
pub fn gpu() -> Gpu {
    // SAFETY-free env tweak: Mesa complains without it; harmless.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
    }
    Gpu::new(&AdapterChoice::from_env_or(None)).expect("a Vulkan device (install mesa-vulkan-drivers)")
}

/// A scene from TOML text; relative paths resolve against `dir`.
pub fn scene_from_toml(text: &str, dir: &Path) -> Scene {
    srrt::scene::description::load_str(text, dir, Path::new("test.toml"), "test").expect("valid test scene")
}

/// The closest hit of a ray, found by brute force in f64.
pub struct Hit {
    pub t: f64,
    pub triangle_id: u32,
    /// Barycentric coordinates of the hit (w0, w1, w2).
    pub bary: [f64; 3],
    pub position: DVec3,
    /// Interpolated vertex normal, unnormalised.
    pub normal: DVec3,
    pub geometric_normal: DVec3,
    pub material: u32,
    /// Distance in t to the next-closest hit (∞ if none).
    pub gap_to_next: f64,
}

pub fn raycast(scene: &Scene, origin: Vec3, dir: Vec3) -> Option<Hit> {
    let (o, d) = (origin.as_dvec3(), dir.as_dvec3());
    let mut best: Option<Hit> = None;
    let mut second = f64::INFINITY;
    for tri in scene.triangles() {
        let idx = tri.mesh.triangles[tri.local];
        let [a, b, c] = idx.map(|i| tri.mesh.positions[i as usize].as_dvec3());
        let (e1, e2) = (b - a, c - a);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-14 {
            continue;
        }
        let s = o - a;
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let v = d.dot(q) / det;
        let t = e2.dot(q) / det;
        if u < 0.0 || v < 0.0 || u + v > 1.0 || t <= 1e-9 {
            continue;
        }
        let closer = best.as_ref().is_none_or(|h| t < h.t);
        if !closer {
            second = second.min(t);
            continue;
        }
        if let Some(h) = &best {
            second = second.min(h.t);
        }
        let bary = [1.0 - u - v, u, v];
        let [na, nb, nc] = idx.map(|i| tri.mesh.normals[i as usize].as_dvec3());
        best = Some(Hit {
            t,
            triangle_id: tri.id,
            bary,
            position: o + d * t,
            normal: na * bary[0] + nb * bary[1] + nc * bary[2],
            geometric_normal: e1.cross(e2),
            material: tri.mesh.triangle_materials[tri.local],
            gap_to_next: 0.0,
        });
    }
    best.map(|mut h| {
        h.gap_to_next = second - h.t;
        h
    })
}
