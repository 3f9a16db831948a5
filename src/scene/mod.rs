//! Scenes: triangle meshes with per-triangle materials, textures, point lights, named views.
//!
//! Every loader (OBJ, glTF, scene TOML, built-ins) ends in [`SceneBuilder::finish`], which
//! validates the geometry once for all of them: non-finite vertices are an error, degenerate
//! triangles are dropped and counted, and each triangle is wound so that its geometric normal
//! agrees with its vertex normals (front-facing then means "the side the normals point to", which
//! the G-buffer and the reference tracer both rely on for two-sided shading).

pub mod animation;
mod builder;
pub mod builtin;
mod camera;
pub mod control;
pub mod description;
pub mod files;
pub mod gltf;
pub mod obj;
pub mod shapes;
pub mod teapot;
pub mod texture;

use anyhow::{Result, bail};
use glam::{Mat4, Vec2, Vec3};
use std::path::Path;

pub use animation::{CameraPath, Motion};
pub use builder::SceneBuilder;
pub use camera::Camera;
pub use texture::{MipLevel, Texture};

/// A surface description. Colours are linear RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Diffuse colour, multiplied with the diffuse texture where there is one.
    pub diffuse: Vec3,
    pub diffuse_texture: Option<usize>,
    /// Separate alpha mask (its red channel); without it the diffuse texture's alpha is used.
    pub alpha_texture: Option<usize>,
    /// Fragments with alpha below this are discarded; 0 disables the alpha test.
    pub alpha_cutoff: f32,
    /// Fraction of the reflected colour in the final pixel, in [0, 1]; > 0 marks a pixel for
    /// ray tracing (the paper's §3.2.3). With `fresnel`, the non-metal part's reflectance at
    /// normal incidence (F0), which rises towards grazing angles.
    pub reflectivity: f32,
    /// How much of the surface is metal, in [0, 1]: a metal's reflection is tinted by its diffuse
    /// colour (its F0), a non-metal's is `reflectivity` in every channel.
    pub metallic: f32,
    /// glTF's perceptual roughness, in [0, 1] (the GGX lobe's α is its square); with `fresnel`
    /// only.
    pub roughness: f32,
    /// glTF's metallic-roughness model (`shading.rs`): no diffuse for a metal, GGX specular for
    /// the lights and the (glossy) reflection, whose share rises by Fresnel (Schlick) from F0 at
    /// normal incidence to 1 at grazing angles; false: the paper's plain blend with its
    /// Blinn-Phong highlights, the same share at every angle.
    pub fresnel: bool,
    /// Per-texel factors of (metallic, roughness, reflectivity) in its (r, g, b), linear values
    /// stored sRGB-encoded like a colour texture (so every sampler filters them alike).
    pub reflectance_texture: Option<usize>,
    pub specular: Vec3,
    pub shininess: f32,
}

impl Material {
    /// Whether its reflection is the paper's plain blend: one share, `reflectivity`, in every
    /// channel at every angle (no metal's tint, no Fresnel, no reflectance texture or scale).
    pub fn plain_blend(&self) -> bool {
        !self.fresnel && self.metallic == 0.0 && self.reflectance_texture.is_none()
    }

    pub fn new(name: impl Into<String>, diffuse: Vec3) -> Self {
        Material {
            name: name.into(),
            diffuse,
            diffuse_texture: None,
            alpha_texture: None,
            alpha_cutoff: 0.0,
            reflectivity: 0.0,
            metallic: 0.0,
            roughness: 0.0,
            fresnel: false,
            reflectance_texture: None,
            specular: Vec3::splat(0.2),
            shininess: 32.0,
        }
    }
}

/// A point light with the distance attenuation `intensity / (1 + (d / range)²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub color: Vec3,
    pub intensity: f32,
    /// Distance at which the light has fallen to half its intensity (scene units).
    pub range: f32,
}

/// A named camera placement.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pub name: String,
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f32,
    /// How the camera moves; `eye` and `target` are its pose at t = 0.
    pub path: Option<CameraPath>,
}

impl View {
    /// This camera (its pose now, without a path) as a scene file's `[[view]]` block, to paste
    /// into a `.toml` scene.
    pub fn toml_block(&self) -> String {
        let v = |p: Vec3| format!("[{}, {}, {}]", p.x, p.y, p.z);
        format!(
            "[[view]]\nname = {:?}\neye = {}\ntarget = {}\nup = {}\nfov = {}\n",
            self.name,
            v(self.eye),
            v(self.target),
            v(self.up),
            self.fov_y_deg
        )
    }

    /// The view at `t` seconds along its path (itself when it has none).
    pub fn at(&self, t: f32) -> View {
        let mut v = self.clone();
        if let Some(path) = &self.path {
            (v.eye, v.target) = path.at(t);
        }
        v
    }
}

/// An indexed triangle mesh; `triangle_materials[i]` indexes [`Scene::materials`].
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub triangles: Vec<[u32; 3]>,
    pub triangle_materials: Vec<u32>,
    /// How the mesh moves (its positions are its pose at t = 0); `None`: static.
    pub motion: Option<Motion>,
}

impl Mesh {
    /// The bounds of the vertices its triangles use.
    pub fn bounds(&self) -> Bounds {
        Bounds::union(self.triangles.iter().flatten().map(|&i| {
            let p = self.positions[i as usize];
            Bounds { min: p, max: p }
        }))
    }

    /// Applies an affine transform to positions and (inverse-transpose) normals.
    pub fn transform(&mut self, m: Mat4) {
        let normal_m = m.inverse().transpose();
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        for n in &mut self.normals {
            *n = normal_m.transform_vector3(*n).normalize_or_zero();
        }
        // A mirroring transform flips the winding; finish() re-winds from the normals anyway.
    }
}

/// What a load found that the user should know about.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadReport {
    /// Zero-area triangles that were skipped.
    pub degenerate_triangles: usize,
    /// Textures that could not be read (a fallback colour is used instead).
    pub missing_textures: Vec<String>,
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub lights: Vec<PointLight>,
    pub views: Vec<View>,
    pub background: Vec3,
    pub ambient: Vec3,
    /// Voxel grid resolution N the scene is meant to be traced with (the paper: 64 for the
    /// sphere and the teapot, 256 for Sponza).
    pub voxels: u32,
    pub report: LoadReport,
}

pub const DEFAULT_VOXELS: u32 = 64;

/// Axis-aligned bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    /// The smallest bounds holding all of `parts` (an empty box at the origin for none).
    pub fn union(parts: impl IntoIterator<Item = Bounds>) -> Bounds {
        let (min, max) = parts.into_iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(min, max), b| (min.min(b.min), max.max(b.max)),
        );
        if min.x > max.x {
            return Bounds {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
            };
        }
        Bounds { min, max }
    }

    /// The bounds of these bounds' eight corners moved by `m`.
    pub fn transformed(&self, m: Mat4) -> Bounds {
        let corners = (0..8).map(|i| {
            let pick = |bit: u32, lo: f32, hi: f32| if i & bit != 0 { hi } else { lo };
            let p = Vec3::new(
                pick(1, self.min.x, self.max.x),
                pick(2, self.min.y, self.max.y),
                pick(4, self.min.z, self.max.z),
            );
            let q = m.transform_point3(p);
            Bounds { min: q, max: q }
        });
        Bounds::union(corners)
    }

    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Whether `other` lies inside these bounds.
    pub fn contains(&self, other: &Bounds) -> bool {
        self.min.cmple(other.min).all() && other.max.cmple(self.max).all()
    }
    pub fn diagonal(&self) -> f32 {
        (self.max - self.min).length()
    }

    /// The cube around these bounds, 1% larger on each side (so that no surface lies on its
    /// faces), shared by the voxel grid and the three A-buffer projections.
    pub fn enclosing_cube(&self) -> SceneBox {
        let extent = (self.max - self.min).max_element().max(1e-6);
        let size = extent * 1.02;
        SceneBox {
            min: self.center() - Vec3::splat(size * 0.5),
            size,
        }
    }
}

/// An axis-aligned cube: the domain of the voxels and the A-buffers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneBox {
    pub min: Vec3,
    pub size: f32,
}

/// One triangle of the scene, resolved: what the shaders and the reference tracer see.
#[derive(Clone, Copy, Debug)]
pub struct TriangleRef<'a> {
    pub mesh: &'a Mesh,
    /// Index of `mesh` in [`Scene::meshes`].
    pub mesh_index: usize,
    pub local: usize,
    /// Scene-wide triangle id: meshes in order, triangles in order.
    pub id: u32,
}

impl Scene {
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.triangles.len()).sum()
    }

    pub fn triangles(&self) -> impl Iterator<Item = TriangleRef<'_>> {
        let mut id = 0u32;
        self.meshes.iter().enumerate().flat_map(move |(mesh_index, mesh)| {
            let base = id;
            id += mesh.triangles.len() as u32;
            (0..mesh.triangles.len()).map(move |local| TriangleRef {
                mesh,
                mesh_index,
                local,
                id: base + local as u32,
            })
        })
    }

    /// The bounds of the geometry at t = 0.
    pub fn bounds(&self) -> Bounds {
        Bounds::union(self.meshes.iter().map(Mesh::bounds))
    }

    /// Bounds that hold the geometry at `t` seconds: moving meshes contribute their t = 0
    /// bounds' corners moved (a box that may be larger than the mesh, never smaller).
    pub fn bounds_at(&self, t: f32) -> Bounds {
        Bounds::union(self.meshes.iter().map(|m| {
            let b = m.bounds();
            match &m.motion {
                Some(motion) => b.transformed(motion.matrix(t)),
                None => b,
            }
        }))
    }

    /// Bounds that every moving mesh stays inside at all times ([`Motion::swept`]); `None`
    /// when no mesh moves.
    pub fn swept_moving_bounds(&self) -> Option<Bounds> {
        let swept: Vec<Bounds> = self
            .meshes
            .iter()
            .filter_map(|m| m.motion.as_ref().map(|motion| motion.swept(m.bounds())))
            .collect();
        (!swept.is_empty()).then(|| Bounds::union(swept))
    }

    /// Bounds of the meshes that never move; `None` when all of them move.
    pub fn static_bounds(&self) -> Option<Bounds> {
        let fixed: Vec<Bounds> = self
            .meshes
            .iter()
            .filter(|m| m.motion.is_none())
            .map(Mesh::bounds)
            .collect();
        (!fixed.is_empty()).then(|| Bounds::union(fixed))
    }

    /// Whether anything in the scene moves (a mesh or a view's camera).
    pub fn is_animated(&self) -> bool {
        self.meshes.iter().any(|m| m.motion.is_some()) || self.views.iter().any(|v| v.path.is_some())
    }

    /// The scene frozen at `t` seconds: moving meshes transformed, views placed on their paths.
    /// Triangle ids and order are those of `self`.
    pub fn at(&self, t: f32) -> Scene {
        let mut scene = self.clone();
        for mesh in &mut scene.meshes {
            if let Some(motion) = mesh.motion.take() {
                mesh.transform(motion.matrix(t));
            }
        }
        for view in &mut scene.views {
            *view = view.at(t);
            view.path = None;
        }
        scene
    }

    /// The view named `name`, or the first view when `name` is `None`.
    pub fn view(&self, name: Option<&str>) -> Result<&View> {
        match name {
            None => match self.views.first() {
                Some(v) => Ok(v),
                None => bail!("scene '{}' has no views", self.name),
            },
            Some(n) => self.views.iter().find(|v| v.name == n).ok_or_else(|| {
                let known: Vec<&str> = self.views.iter().map(|v| v.name.as_str()).collect();
                anyhow::anyhow!(
                    "scene '{}' has no view '{}'; its views are: {}",
                    self.name,
                    n,
                    known.join(", ")
                )
            }),
        }
    }

    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }

    /// A view that frames the whole scene from the front, for meshes that come without one.
    pub fn framing_view(&self) -> View {
        let b = self.bounds();
        let c = b.center();
        let r = (b.diagonal() * 0.5).max(1e-3);
        let fov = 45.0f32;
        let dist = r / (fov.to_radians() * 0.5).sin();
        View {
            name: "default".into(),
            eye: c + Vec3::new(0.35, 0.45, 1.0).normalize() * dist,
            target: c,
            up: Vec3::Y,
            fov_y_deg: fov,
            path: None,
        }
    }
}

/// Loads a scene by built-in name (`sphere`, `teapot`, `sponza`) or from a file (`.toml`,
/// `.obj`, `.gltf`, `.glb`).
pub fn load(spec: &str) -> Result<Scene> {
    if let Some(scene) = builtin::load(spec)? {
        return Ok(scene);
    }
    let path = Path::new(spec);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or(spec).to_string();
    match ext.as_deref() {
        Some("toml") => description::load_file(path),
        Some("obj") => obj::load(path)?.finish(&name, path),
        Some("gltf") | Some("glb") => gltf::load(path)?.finish(&name, path),
        _ => bail!(
            "unknown scene '{spec}': expected a built-in name ({}) or a .toml, .obj, .gltf or .glb file",
            builtin::NAMES.join(", ")
        ),
    }
}
