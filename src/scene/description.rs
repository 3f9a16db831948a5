//! Scene files (`.toml`): meshes and shapes placed with transforms, material overrides by name,
//! lights, views and background. The built-in scenes are written in this format too
//! (`src/scene/builtin/*.toml`); `docs/scene-format.md` documents every key.

use super::animation::{Bob, CameraKey, CameraPath, Keyframe, Motion, Orbit, Spin};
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
    /// `[[motion]]`: moves the objects named `object` (say, of a file this one extends).
    #[serde(default)]
    pub motion: Vec<NamedMotionDesc>,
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
    /// `[object.motion]`: how the object moves over time.
    pub motion: Option<MotionDesc>,
}

/// How an object moves: any of spin, orbit, bob and keyframes, composed as
/// `orbit · bob · keyframes · spin` (see `animation.rs`).
#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct MotionDesc {
    /// About the object's own centre: `{ axis = [0, 1, 0], period = 8.0 }` (seconds per turn).
    pub spin: Option<SpinDesc>,
    /// About a line: `{ center = [0, 1, 0], axis = [0, 1, 0], period = 6.0 }`.
    pub orbit: Option<OrbitDesc>,
    /// Back and forth: `{ offset = [0, 0.3, 0], period = 2.0 }` (offset · sin 2πt/period).
    pub bob: Option<BobDesc>,
    /// `[{ time = 0.0, translate = [0, 0, 0] }, { time = 4.0, translate = [2, 0, 0], rotate = [0, 90, 0], scale = 1.5 }]`
    #[serde(default)]
    pub keyframes: Vec<KeyframeDesc>,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct NamedMotionDesc {
    pub object: String,
    #[serde(flatten)]
    pub motion: MotionDesc,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct SpinDesc {
    pub axis: [f32; 3],
    pub period: f32,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct OrbitDesc {
    pub center: [f32; 3],
    pub axis: Option<[f32; 3]>,
    pub period: f32,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct BobDesc {
    pub offset: [f32; 3],
    pub period: f32,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct KeyframeDesc {
    pub time: f32,
    pub translate: Option<[f32; 3]>,
    pub rotate: Option<[f32; 3]>,
    pub scale: Option<f32>,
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
    /// glTF's metallic-roughness model (either key turns it on; `diffuse` is the base colour).
    pub metallic: Option<f32>,
    pub roughness: Option<f32>,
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
    /// Where the camera is (optional with a `path`: then its first point).
    pub eye: Option<[f32; 3]>,
    pub target: Option<[f32; 3]>,
    pub up: Option<[f32; 3]>,
    pub fov: Option<f32>,
    /// A camera path: `[{ time = 0.0, eye = [..], target = [..] }, ...]` (linear between points).
    pub path: Option<Vec<CameraKeyDesc>>,
    /// Or round a point: `{ center = [0, 1, 0], radius = 5.0, height = 1.5, period = 12.0 }`.
    pub orbit: Option<CameraOrbitDesc>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct CameraKeyDesc {
    pub time: f32,
    pub eye: [f32; 3],
    pub target: [f32; 3],
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct CameraOrbitDesc {
    pub center: [f32; 3],
    pub radius: f32,
    pub height: f32,
    pub period: f32,
}

pub fn load_file(path: &Path) -> Result<Scene> {
    let text =
        super::files::read_to_string(path).with_context(|| format!("cannot read scene file {}", path.display()))?;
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
        self.motion.extend(other.motion);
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

    for named in &desc.motion {
        if !desc
            .object
            .iter()
            .any(|o| o.name.as_deref() == Some(named.object.as_str()))
        {
            bail!(
                "{}: [[motion]] moves object '{}', but no [[object]] has that name",
                origin.display(),
                named.object
            );
        }
    }
    for (i, obj) in desc.object.iter().enumerate() {
        let transform = object_transform(obj);
        let what = obj.name.clone().unwrap_or_else(|| format!("object {}", i + 1));
        let first_mesh = builder.meshes.len();
        match (&obj.mesh, &obj.shape) {
            (Some(mesh), None) => {
                let path = resolve(dir, mesh);
                let ext = path
                    .extension()
                    .and_then(|e| e.to_str())
                    .map(|e| e.to_ascii_lowercase());
                let in_scene = || format!("{}: {what}", origin.display());
                let mut part = match ext.as_deref() {
                    Some("obj") => super::obj::load(&path).with_context(in_scene)?,
                    Some("gltf") | Some("glb") => super::gltf::load(&path).with_context(in_scene)?,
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
                        apply_material(&mut m, &mdesc, dir, &mut builder, &mut cache)
                            .with_context(|| format!("{}: [material.{material_name}]", origin.display()))?;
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
        let named = desc
            .motion
            .iter()
            .filter(|m| obj.name.is_some() && m.object.as_str() == obj.name.as_deref().unwrap_or_default());
        let descs: Vec<&MotionDesc> = obj.motion.iter().chain(named.map(|m| &m.motion)).collect();
        if descs.len() > 1 {
            bail!(
                "{}: {what} is given {} motions; give it one",
                origin.display(),
                descs.len()
            );
        }
        if let Some(d) = descs.first() {
            let meshes = &mut builder.meshes[first_mesh..];
            let pivot = super::Bounds::union(meshes.iter().map(super::Mesh::bounds)).center();
            let motion = motion(d, pivot).with_context(|| format!("{}: {what}", origin.display()))?;
            for m in meshes {
                m.motion = Some(motion.clone());
            }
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
            apply_material(&mut m, mdesc, dir, &mut builder, &mut cache)
                .with_context(|| format!("{}: [material.{name}]", origin.display()))?;
            builder.materials[i] = m;
        }
    }

    builder.lights.extend(desc.light.iter().map(|l| PointLight {
        position: l.position.into(),
        color: l.color.map(Vec3::from).unwrap_or(Vec3::ONE),
        intensity: l.intensity.unwrap_or(1.0),
        range: l.range,
    }));
    for v in &desc.view {
        builder
            .views
            .push(view(v).with_context(|| format!("{}: view '{}'", origin.display(), v.name))?);
    }
    builder.background = desc.background.map(Vec3::from);
    builder.ambient = desc.ambient.map(Vec3::from);
    builder.voxels = desc.voxels;
    let name = desc.name.as_deref().unwrap_or(default_name);
    builder.finish(name, origin)
}

fn positive_period(period: f32) -> Result<f32> {
    if !(period.is_finite() && period > 0.0) {
        bail!("a period must be a positive number of seconds, not {period}");
    }
    Ok(period)
}

fn motion(d: &MotionDesc, pivot: Vec3) -> Result<Motion> {
    let mut keyframes: Vec<Keyframe> = d
        .keyframes
        .iter()
        .map(|k| Keyframe {
            time: k.time,
            translate: k.translate.map_or(Vec3::ZERO, Vec3::from),
            rotate: k.rotate.map_or(Vec3::ZERO, Vec3::from),
            scale: k.scale.unwrap_or(1.0),
        })
        .collect();
    keyframes.sort_by(|a, b| a.time.total_cmp(&b.time));
    Ok(Motion {
        pivot,
        spin: d
            .spin
            .map(|s| {
                Ok::<_, anyhow::Error>(Spin {
                    axis: s.axis.into(),
                    period: positive_period(s.period)?,
                })
            })
            .transpose()?,
        orbit: d
            .orbit
            .map(|o| {
                Ok::<_, anyhow::Error>(Orbit {
                    center: o.center.into(),
                    axis: o.axis.map_or(Vec3::Y, Vec3::from),
                    period: positive_period(o.period)?,
                })
            })
            .transpose()?,
        bob: d
            .bob
            .map(|b| {
                Ok::<_, anyhow::Error>(Bob {
                    offset: b.offset.into(),
                    period: positive_period(b.period)?,
                })
            })
            .transpose()?,
        keyframes,
    })
}

fn view(v: &ViewDesc) -> Result<View> {
    let path = match (&v.path, &v.orbit) {
        (Some(_), Some(_)) => bail!("give a `path` or an `orbit`, not both"),
        (Some(keys), None) => {
            if keys.is_empty() {
                bail!("its `path` has no points");
            }
            let mut keys: Vec<CameraKey> = keys
                .iter()
                .map(|k| CameraKey {
                    time: k.time,
                    eye: k.eye.into(),
                    target: k.target.into(),
                })
                .collect();
            keys.sort_by(|a, b| a.time.total_cmp(&b.time));
            Some(CameraPath::Keyframes(keys))
        }
        (None, Some(o)) => Some(CameraPath::Orbit {
            center: o.center.into(),
            radius: o.radius,
            height: o.height,
            period: positive_period(o.period)?,
        }),
        (None, None) => None,
    };
    let (eye, target) = match (v.eye, v.target, &path) {
        (Some(eye), Some(target), _) => (eye.into(), target.into()),
        (None, None, Some(path)) => path.at(0.0),
        _ => bail!("give both `eye` and `target` (or a `path` or `orbit` without them)"),
    };
    let finite = |p: Vec3| p.is_finite();
    if !(finite(eye) && finite(target)) || (target - eye).length() <= 0.0 {
        bail!("the camera's eye {eye} and target {target} must be two different, finite points");
    }
    let fov = v.fov.unwrap_or(50.0);
    if !(fov > 0.0 && fov < 180.0) {
        bail!("fov = {fov} must be between 0 and 180 degrees");
    }
    Ok(View {
        name: v.name.clone(),
        eye,
        target,
        up: v.up.map(Vec3::from).unwrap_or(Vec3::Y),
        fov_y_deg: fov,
        path,
    })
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

/// The most subdivisions a shape takes: a sphere of 2048 rings has 16.8M triangles, a teapot of
/// 512 quads per patch side 16.8M; beyond that a typo, not a scene.
const MAX_SUBDIVISIONS: u32 = 2048;

fn make_shape(shape: &str, name: &str, material: u32, subdivisions: Option<u32>) -> Result<super::Mesh> {
    let limit = if shape == "teapot" {
        MAX_SUBDIVISIONS / 4
    } else {
        MAX_SUBDIVISIONS
    };
    if let Some(n) = subdivisions.filter(|&n| n == 0 || n > limit) {
        bail!("subdivisions = {n} is out of range for a {shape} (1 to {limit})");
    }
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
) -> Result<()> {
    if let Some(c) = d.diffuse {
        m.diffuse = c.into();
    }
    if d.metallic.is_some() || d.roughness.is_some() {
        if d.reflectivity.is_some() {
            bail!("give `reflectivity` (the paper's blend) or `metallic`/`roughness` (glTF's model), not both");
        }
        // Keys not given keep a glTF material's values, else take glTF's defaults (1, 1).
        let gltf = m.fresnel;
        m.metallic = d
            .metallic
            .unwrap_or(if gltf { m.metallic } else { 1.0 })
            .clamp(0.0, 1.0);
        m.roughness = d
            .roughness
            .unwrap_or(if gltf { m.roughness } else { 1.0 })
            .clamp(0.0, 1.0);
        if !gltf {
            m.reflectivity = crate::scene::gltf::DIELECTRIC_F0;
        }
        m.fresnel = true;
    }
    if let Some(r) = d.reflectivity {
        // The paper's plain blend, whatever the loaded material's model (a glTF metal's tint,
        // Fresnel, its reflectance texture).
        m.reflectivity = r.clamp(0.0, 1.0);
        m.metallic = 0.0;
        m.roughness = 0.0;
        m.fresnel = false;
        m.reflectance_texture = None;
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
    Ok(())
}
