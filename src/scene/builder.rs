//! What every loader ends in: [`SceneBuilder`] collects meshes, materials, textures, lights and
//! views, and [`SceneBuilder::finish`] validates the geometry once for all of them.

use super::{DEFAULT_VOXELS, LoadReport, Material, Mesh, PointLight, Scene, Texture, View};
use anyhow::{Result, bail};
use glam::Vec3;
use std::path::Path;

/// Collects meshes and materials from a loader, then validates everything in [`finish`].
///
/// [`finish`]: SceneBuilder::finish
#[derive(Default)]
pub struct SceneBuilder {
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub lights: Vec<PointLight>,
    pub views: Vec<View>,
    pub background: Option<Vec3>,
    pub ambient: Option<Vec3>,
    pub voxels: Option<u32>,
    pub report: LoadReport,
}

impl SceneBuilder {
    /// Adds a material and returns its index.
    pub fn add_material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
        (self.materials.len() - 1) as u32
    }

    pub fn add_texture(&mut self, t: Texture) -> usize {
        self.textures.push(t);
        self.textures.len() - 1
    }

    /// Appends another builder's contents, renumbering its materials and textures.
    pub fn append(&mut self, other: SceneBuilder) {
        let material_base = self.materials.len() as u32;
        let texture_base = self.textures.len();
        self.textures.extend(other.textures);
        self.materials.extend(other.materials.into_iter().map(|mut m| {
            m.diffuse_texture = m.diffuse_texture.map(|t| t + texture_base);
            m.alpha_texture = m.alpha_texture.map(|t| t + texture_base);
            m
        }));
        self.meshes.extend(other.meshes.into_iter().map(|mut mesh| {
            for m in &mut mesh.triangle_materials {
                *m += material_base;
            }
            mesh
        }));
        self.lights.extend(other.lights);
        self.views.extend(other.views);
        self.report.degenerate_triangles += other.report.degenerate_triangles;
        self.report.missing_textures.extend(other.report.missing_textures);
        self.background = self.background.or(other.background);
        self.ambient = self.ambient.or(other.ambient);
        self.voxels = self.voxels.or(other.voxels);
    }

    /// Validates and finalises the scene. `origin` names the source in error messages.
    pub fn finish(mut self, name: &str, origin: &Path) -> Result<Scene> {
        if self.materials.is_empty() {
            self.materials.push(Material::new("default", Vec3::splat(0.8)));
        }
        let mut degenerate = 0usize;
        for mesh in &mut self.meshes {
            validate_mesh(mesh, self.materials.len(), origin)?;
            degenerate += drop_degenerate_and_orient(mesh);
        }
        self.meshes.retain(|m| !m.triangles.is_empty());
        self.report.degenerate_triangles += degenerate;
        if degenerate > 0 {
            log::warn!(
                "{}: skipped {degenerate} degenerate (zero-area) triangles",
                origin.display()
            );
        }
        let count: usize = self.meshes.iter().map(|m| m.triangles.len()).sum();
        if count == 0 {
            bail!("{}: the scene has no triangles", origin.display());
        }
        // Triangle ids travel through f32 G-buffer channels: exact up to 2^24.
        if count >= 1 << 24 {
            bail!(
                "{}: {count} triangles is more than the 16,777,215 this renderer can number",
                origin.display()
            );
        }
        let mut scene = Scene {
            name: name.to_string(),
            meshes: self.meshes,
            materials: self.materials,
            textures: self.textures,
            lights: self.lights,
            views: self.views,
            background: self.background.unwrap_or(Vec3::new(0.05, 0.06, 0.09)),
            ambient: self.ambient.unwrap_or(Vec3::splat(0.08)),
            voxels: self.voxels.unwrap_or(DEFAULT_VOXELS),
            report: self.report,
        };
        if scene.views.is_empty() {
            scene.views.push(scene.framing_view());
        }
        if scene.lights.is_empty() {
            let b = scene.bounds();
            scene.lights.push(PointLight {
                position: b.center() + Vec3::new(0.3, 1.0, 0.6) * b.diagonal(),
                color: Vec3::ONE,
                intensity: 1.0,
                range: b.diagonal() * 2.0,
            });
        }
        Ok(scene)
    }
}

fn validate_mesh(mesh: &Mesh, material_count: usize, origin: &Path) -> Result<()> {
    let n = mesh.positions.len();
    if mesh.normals.len() != n || mesh.uvs.len() != n {
        bail!(
            "{}: mesh '{}' has {} positions but {} normals and {} uvs",
            origin.display(),
            mesh.name,
            n,
            mesh.normals.len(),
            mesh.uvs.len()
        );
    }
    if mesh.triangle_materials.len() != mesh.triangles.len() {
        bail!(
            "{}: mesh '{}' lacks per-triangle materials",
            origin.display(),
            mesh.name
        );
    }
    let bad_vertex =
        (0..n).find(|&i| !(mesh.positions[i].is_finite() && mesh.normals[i].is_finite() && mesh.uvs[i].is_finite()));
    if let Some(i) = bad_vertex {
        bail!(
            "{}: mesh '{}' vertex {} is not finite (position {:?}, normal {:?}, uv {:?}): NaN or inf in the input",
            origin.display(),
            mesh.name,
            i,
            mesh.positions[i],
            mesh.normals[i],
            mesh.uvs[i]
        );
    }
    if let Some((t, tri)) = mesh
        .triangles
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i as usize >= n))
    {
        bail!(
            "{}: mesh '{}' triangle {} indexes vertex {:?}, but there are only {} vertices",
            origin.display(),
            mesh.name,
            t,
            tri,
            n
        );
    }
    if let Some(&m) = mesh.triangle_materials.iter().find(|&&m| m as usize >= material_count) {
        bail!(
            "{}: mesh '{}' uses material {} of {}",
            origin.display(),
            mesh.name,
            m,
            material_count
        );
    }
    Ok(())
}

/// Drops zero-area triangles, winds the rest to agree with their vertex normals, and gives
/// vertices without a usable normal the face normal. Returns the number dropped.
fn drop_degenerate_and_orient(mesh: &mut Mesh) -> usize {
    let before = mesh.triangles.len();
    let mut keep_tris = Vec::with_capacity(before);
    let mut keep_mats = Vec::with_capacity(before);
    for (t, &m) in mesh.triangles.iter().zip(&mesh.triangle_materials) {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        // In f64 the edge vectors and their products are exact, so this is an exact zero test.
        let face = (b.as_dvec3() - a.as_dvec3()).cross(c.as_dvec3() - a.as_dvec3());
        if face == glam::DVec3::ZERO {
            continue;
        }
        let face = face.as_vec3();
        let normal_sum: Vec3 = t.iter().map(|&i| mesh.normals[i as usize]).sum();
        let tri = if face.dot(normal_sum) < 0.0 {
            [t[0], t[2], t[1]]
        } else {
            *t
        };
        keep_tris.push(tri);
        keep_mats.push(m);
    }
    // Vertices whose normal is zero get the (area-weighted) normal of their faces.
    let mut fallback = vec![Vec3::ZERO; mesh.positions.len()];
    let mut needs = false;
    for t in &keep_tris {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            if mesh.normals[i as usize].length_squared() < 1e-12 {
                fallback[i as usize] += face;
                needs = true;
            }
        }
    }
    if needs {
        for (n, f) in mesh.normals.iter_mut().zip(&fallback) {
            if n.length_squared() < 1e-12 {
                *n = f.normalize_or(Vec3::Y);
            }
        }
    }
    for n in &mut mesh.normals {
        *n = n.normalize_or(Vec3::Y);
    }
    mesh.triangles = keep_tris;
    mesh.triangle_materials = keep_mats;
    before - mesh.triangles.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::shapes;

    #[test]
    fn winding_follows_the_normals() {
        let mut mesh = shapes::quad("q", 0);
        for n in &mut mesh.normals {
            *n = Vec3::NEG_Y;
        }
        assert_eq!(drop_degenerate_and_orient(&mut mesh), 0);
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            assert!((b - a).cross(c - a).dot(Vec3::NEG_Y) > 0.0);
        }
    }
}
