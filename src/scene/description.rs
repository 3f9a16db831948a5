//! Scene files (`.toml`): meshes and shapes placed with transforms, material overrides by name,
//! lights, views and background. The built-in scenes are written in this format too
//! (`src/scene/builtin/*.toml`); `docs/scene-format.md` documents every key.

use super::texture::{Texture, TextureCache};
use super::{Material, PointLight, Scene, SceneBuilder, View, shapes, teapot};
use anyhow::{Context, Result, bail};
use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Description {
    pub name: Option<String>,
    pub background: Option<[f32; 3]>,
    pub ambient: Option<[f32; 3]>,
    /// Voxel grid resolution N to trace this scene with (default 64).
    pub voxels: Option<u32>,
    #[serde(default)]
    pub object: Vec<ObjectDesc>,
    /// `[material.NAME]`: overrides the loaded material NAME, or defines it for shapes.
    #[serde(default)]
    pub material: BTreeMap<String, MaterialDesc>,
    #[serde(default)]
    pub light: Vec<LightDesc>,
    #[serde(default)]
    pub view: Vec<ViewDesc>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    pub name: Option<String>,
    /// A mesh file (`.obj`, `.gltf`, `.glb`), relative to the scene file.
    pub mesh: Option<String>,
    /// A procedural shape: `quad`, `cube`, `sphere` or `teapot`.
    pub shape: Option<String>,
    /// Material of a shape (a `[material.NAME]` of this file).
    pub material: Option<String>,
    /// Quads per patch (teapot) or rings (sphere, twice as many segments).
    pub subdivisions: Option<u32>,
    pub translate: Option<[f32; 3]>,
    /// Degrees about X, then Y, then Z.
    pub rotate: Option<[f32; 3]>,
    pub scale: Option<Scale>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    pub diffuse: Option<[f32; 3]>,
    pub reflectivity: Option<f32>,
    pub specular: Option<[f32; 3]>,
    pub shininess: Option<f32>,
    /// A diffuse texture file, relative to the scene file.
    pub texture: Option<String>,
    pub checker: Option<CheckerDesc>,
    pub alpha_cutoff: Option<f32>,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CheckerDesc {
    pub colors: [[f32; 3]; 2],
    pub tiles: u32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDesc {
    pub position: [f32; 3],
    pub color: Option<[f32; 3]>,
    pub intensity: Option<f32>,
    pub range: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewDesc {
    pub name: String,
    pub eye: [f32; 3],
    pub target: [f32; 3],
    pub up: Option<[f32; 3]>,
    pub fov: Option<f32>,
}

pub fn load_file(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read scene file {}", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let default_name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
    load_str(&text, dir, path, default_name)
}

/// Parses a scene description; relative paths resolve against `dir`, errors name `origin`.
pub fn load_str(text: &str, dir: &Path, origin: &Path, default_name: &str) -> Result<Scene> {
    build(parse(text, origin)?, dir, origin, default_name)
}

pub fn parse(text: &str, origin: &Path) -> Result<Description> {
    toml::from_str(text).map_err(|e| anyhow::anyhow!("{}: {e}", origin.display()))
}

impl Description {
    /// Adds `other`'s objects, materials, lights and views; its scalars win where it sets them.
    pub fn merge(mut self, other: Description) -> Description {
        self.name = other.name.or(self.name);
        self.background = other.background.or(self.background);
        self.ambient = other.ambient.or(self.ambient);
        self.voxels = other.voxels.or(self.voxels);
        self.object.extend(other.object);
        self.material.extend(other.material);
        self.light.extend(other.light);
        self.view.extend(other.view);
        self
    }

    pub fn build(self, dir: &Path, origin: &Path, default_name: &str) -> Result<Scene> {
        build(self, dir, origin, default_name)
    }
}

fn build(desc: Description, dir: &Path, origin: &Path, default_name: &str) -> Result<Scene> {
    let mut builder = SceneBuilder::default();
    let mut cache = TextureCache::default();
    let mut shape_materials: BTreeMap<String, u32> = BTreeMap::new();

    for (i, obj) in desc.object.iter().enumerate() {
        let transform = object_transform(obj);
        let what = obj.name.clone().unwrap_or_else(|| format!("object {}", i + 1));
        match (&obj.mesh, &obj.shape) {
            (Some(mesh), None) => {
                let path = resolve(dir, mesh);
                let ext = path
                    .extension()
                    .and_then(|e| e.to_str())
                    .map(|e| e.to_ascii_lowercase());
                let mut part = match ext.as_deref() {
                    Some("obj") => super::obj::load(&path)?,
                    Some("gltf") | Some("glb") => super::gltf::load(&path)?,
                    _ => bail!(
                        "{}: {what}: mesh '{mesh}' is not an .obj, .gltf or .glb file",
                        origin.display()
                    ),
                };
                for m in &mut part.meshes {
                    m.transform(transform);
                }
                builder.append(part);
            }
            (None, Some(shape)) => {
                let material_name = obj.material.clone().unwrap_or_else(|| "default".into());
                let material = match shape_materials.get(&material_name) {
                    Some(&m) => m,
                    None => {
                        let mdesc = match desc.material.get(&material_name) {
                            Some(d) => d.clone(),
                            None if material_name == "default" => MaterialDesc::default(),
                            None => bail!(
                                "{}: {what}: material '{material_name}' is not defined; add a [material.{material_name}] table",
                                origin.display()
                            ),
                        };
                        let mut m = Material::new(&material_name, Vec3::splat(0.8));
                        apply_material(&mut m, &mdesc, dir, &mut builder, &mut cache);
                        let index = builder.add_material(m);
                        shape_materials.insert(material_name, index);
                        index
                    }
                };
                let mut mesh = make_shape(shape, &what, material, obj.subdivisions)
                    .with_context(|| format!("{}: {what}", origin.display()))?;
                mesh.transform(transform);
                builder.meshes.push(mesh);
            }
            _ => bail!(
                "{}: {what}: give exactly one of `mesh = \"file\"` or `shape = \"name\"`",
                origin.display()
            ),
        }
    }

    // Overrides of loaded materials, by name; every [material.X] must be used by something.
    for (name, mdesc) in &desc.material {
        if shape_materials.contains_key(name) {
            continue;
        }
        let targets: Vec<usize> = (0..builder.materials.len())
            .filter(|&i| &builder.materials[i].name == name)
            .collect();
        if targets.is_empty() {
            let mut known: Vec<&str> = builder.materials.iter().map(|m| m.name.as_str()).collect();
            known.dedup();
            bail!(
                "{}: [material.{name}] overrides no material: no mesh has a material named '{name}' (known: {})",
                origin.display(),
                known.join(", ")
            );
        }
        for i in targets {
            let mut m = builder.materials[i].clone();
            apply_material(&mut m, mdesc, dir, &mut builder, &mut cache);
            builder.materials[i] = m;
        }
    }

    builder.lights.extend(desc.light.iter().map(|l| PointLight {
        position: l.position.into(),
        color: l.color.map(Vec3::from).unwrap_or(Vec3::ONE),
        intensity: l.intensity.unwrap_or(1.0),
        range: l.range,
    }));
    builder.views.extend(desc.view.iter().map(|v| View {
        name: v.name.clone(),
        eye: v.eye.into(),
        target: v.target.into(),
        up: v.up.map(Vec3::from).unwrap_or(Vec3::Y),
        fov_y_deg: v.fov.unwrap_or(50.0),
    }));
    builder.background = desc.background.map(Vec3::from);
    builder.ambient = desc.ambient.map(Vec3::from);
    builder.voxels = desc.voxels;
    let name = desc.name.as_deref().unwrap_or(default_name);
    builder.finish(name, origin)
}

fn resolve(dir: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() { p.to_path_buf() } else { dir.join(p) }
}

fn object_transform(obj: &ObjectDesc) -> Mat4 {
    let t = obj.translate.map(Vec3::from).unwrap_or(Vec3::ZERO);
    let r = obj
        .rotate
        .map(|r| Vec3::from(r) * (std::f32::consts::PI / 180.0))
        .unwrap_or(Vec3::ZERO);
    let s = match obj.scale {
        None => Vec3::ONE,
        Some(Scale::Uniform(s)) => Vec3::splat(s),
        Some(Scale::PerAxis(s)) => s.into(),
    };
    // Rotations apply X first, then Y, then Z.
    let q = Quat::from_euler(EulerRot::ZYX, r.z, r.y, r.x);
    Mat4::from_scale_rotation_translation(s, q, t)
}

fn make_shape(shape: &str, name: &str, material: u32, subdivisions: Option<u32>) -> Result<super::Mesh> {
    Ok(match shape {
        "quad" => shapes::quad(name, material),
        "cube" => shapes::cube(name, material),
        "sphere" => {
            let rings = subdivisions.unwrap_or(32);
            shapes::sphere(name, material, rings * 2, rings)
        }
        "teapot" => teapot::teapot(name, material, subdivisions.unwrap_or(16)),
        other => bail!("unknown shape '{other}': expected quad, cube, sphere or teapot"),
    })
}

fn apply_material(
    m: &mut Material,
    d: &MaterialDesc,
    dir: &Path,
    builder: &mut SceneBuilder,
    cache: &mut TextureCache,
) {
    if let Some(c) = d.diffuse {
        m.diffuse = c.into();
    }
    if let Some(r) = d.reflectivity {
        m.reflectivity = r.clamp(0.0, 1.0);
    }
    if let Some(s) = d.specular {
        m.specular = s.into();
    }
    if let Some(s) = d.shininess {
        m.shininess = s.max(1.0);
    }
    if let Some(a) = d.alpha_cutoff {
        m.alpha_cutoff = a.clamp(0.0, 1.0);
    }
    if let Some(t) = &d.texture {
        m.diffuse_texture = cache.get(builder, &resolve(dir, t), true);
    }
    if let Some(c) = &d.checker {
        let name = format!("{} checker", m.name);
        m.diffuse_texture = Some(builder.add_texture(Texture::checker(&name, c.colors[0], c.colors[1], c.tiles)));
        if d.diffuse.is_none() {
            m.diffuse = Vec3::ONE;
        }
    }
}
