//! glTF 2.0 (`.gltf`, `.glb`) through the `gltf` crate: the default scene's node hierarchy with
//! its transforms, triangle primitives, materials and perspective cameras.
//!
//! Material mapping from metallic-roughness PBR to this renderer's model:
//! - diffuse = `baseColorFactor.rgb` × `baseColorTexture` (sRGB);
//! - **reflectivity = `metallicFactor`** (a metal is a mirror, a dielectric is not);
//! - specular = 0.25·(1 − roughness), shininess = 2/roughness⁴ − 2 (the Blinn-Phong exponent
//!   with the same highlight width), clamped to [1, 512];
//! - `alphaMode: MASK` alpha-tests at `alphaCutoff`; `BLEND` is alpha-tested at 0.5 (there is
//!   no transparency in this renderer).

use super::texture::Texture;
use super::{Material, Mesh, SceneBuilder, View};
use anyhow::{Result, anyhow};
use glam::{Mat4, Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// What the `gltf` crate's own validation indexes without a bounds check (it panics on a
/// primitive whose POSITION names a missing accessor): every accessor a primitive names must
/// exist before the document is validated.
fn check_accessor_indices(root: &::gltf::json::Root) -> Result<()> {
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let targets = primitive.targets.iter().flatten();
            let named = primitive
                .attributes
                .values()
                .chain(&primitive.indices)
                .chain(targets.flat_map(|t| [&t.positions, &t.normals, &t.tangents].into_iter().flatten()));
            for index in named {
                if index.value() >= accessors {
                    anyhow::bail!(
                        "meshes[{m}].primitives[{p}] names accessor {}, but the file has {accessors} accessors",
                        index.value()
                    );
                }
            }
        }
    }
    Ok(())
}

pub fn load(path: &Path) -> Result<SceneBuilder> {
    let bytes = std::fs::read(path).map_err(|e| anyhow!("{}: cannot read: {e}", path.display()))?;
    let unchecked = ::gltf::Gltf::from_slice_without_validation(&bytes)
        .map_err(|e| anyhow!("{}: cannot load glTF: {e}", path.display()))?;
    check_accessor_indices(unchecked.document.as_json())
        .map_err(|e| anyhow!("{}: invalid glTF: {e}", path.display()))?;
    let (doc, buffers, images) =
        ::gltf::import(path).map_err(|e| anyhow!("{}: cannot load glTF: {e}", path.display()))?;
    let mut builder = SceneBuilder::default();
    let mut image_textures: HashMap<usize, Option<usize>> = HashMap::new();
    for m in doc.materials() {
        let pbr = m.pbr_metallic_roughness();
        let base = pbr.base_color_factor();
        let mut mat = Material::new(m.name().unwrap_or("material"), Vec3::new(base[0], base[1], base[2]));
        mat.reflectivity = pbr.metallic_factor().clamp(0.0, 1.0);
        let roughness = pbr.roughness_factor().clamp(0.05, 1.0);
        mat.specular = Vec3::splat(0.25 * (1.0 - roughness));
        mat.shininess = (2.0 / roughness.powi(4) - 2.0).clamp(1.0, 512.0);
        mat.alpha_cutoff = match m.alpha_mode() {
            ::gltf::material::AlphaMode::Opaque => 0.0,
            ::gltf::material::AlphaMode::Mask => m.alpha_cutoff().unwrap_or(0.5),
            ::gltf::material::AlphaMode::Blend => 0.5,
        };
        if let Some(info) = pbr.base_color_texture() {
            let index = info.texture().source().index();
            mat.diffuse_texture = *image_textures.entry(index).or_insert_with(|| {
                let texture = convert_image(&images[index], &format!("{} image {index}", path.display()));
                if texture.is_none() {
                    builder
                        .report
                        .missing_textures
                        .push(format!("{} image {index}", path.display()));
                }
                texture.map(|t| builder.add_texture(t))
            });
        }
        builder.add_material(mat);
    }
    let default_material = builder.add_material(Material::new("default", Vec3::splat(0.8)));

    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| anyhow!("{}: the glTF file has no scene", path.display()))?;
    let mut stack: Vec<(::gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            for (p, primitive) in mesh.primitives().enumerate() {
                if primitive.mode() != ::gltf::mesh::Mode::Triangles {
                    log::warn!(
                        "{}: skipping a non-triangle primitive of mesh '{}'",
                        path.display(),
                        mesh.name().unwrap_or("?")
                    );
                    continue;
                }
                let reader = primitive.reader(|b| Some(&buffers[b.index()]));
                let positions: Vec<Vec3> = reader
                    .read_positions()
                    .ok_or_else(|| {
                        anyhow!(
                            "{}: mesh '{}' has a primitive without positions",
                            path.display(),
                            mesh.name().unwrap_or("?")
                        )
                    })?
                    .map(Vec3::from)
                    .collect();
                let n = positions.len();
                let normals: Vec<Vec3> = reader
                    .read_normals()
                    .map(|r| r.map(Vec3::from).collect())
                    .unwrap_or_else(|| vec![Vec3::ZERO; n]);
                let uvs: Vec<Vec2> = reader
                    .read_tex_coords(0)
                    .map(|r| r.into_f32().map(Vec2::from).collect())
                    .unwrap_or_else(|| vec![Vec2::ZERO; n]);
                let indices: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..n as u32).collect(),
                };
                let triangles: Vec<[u32; 3]> = indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
                let material = primitive
                    .material()
                    .index()
                    .map(|i| i as u32)
                    .unwrap_or(default_material);
                let mut out = Mesh {
                    name: format!("{}#{p}", mesh.name().unwrap_or("mesh")),
                    positions,
                    normals,
                    uvs,
                    triangle_materials: vec![material; triangles.len()],
                    triangles,
                    motion: None,
                };
                out.transform(world);
                builder.meshes.push(out);
            }
        }
        if let Some(camera) = node.camera()
            && let ::gltf::camera::Projection::Perspective(p) = camera.projection()
        {
            let eye = world.transform_point3(Vec3::ZERO);
            builder.views.push(View {
                name: camera
                    .name()
                    .map(str::to_string)
                    .unwrap_or_else(|| format!("camera{}", builder.views.len())),
                eye,
                target: eye + world.transform_vector3(Vec3::NEG_Z),
                up: world.transform_vector3(Vec3::Y),
                fov_y_deg: p.yfov().to_degrees(),
                path: None,
            });
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    Ok(builder)
}

fn convert_image(data: &::gltf::image::Data, name: &str) -> Option<Texture> {
    use ::gltf::image::Format;
    let px = &data.pixels;
    let rgba: Vec<u8> = match data.format {
        Format::R8G8B8A8 => px.clone(),
        Format::R8G8B8 => px.chunks_exact(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect(),
        Format::R8G8 => px.chunks_exact(2).flat_map(|c| [c[0], c[0], c[0], c[1]]).collect(),
        Format::R8 => px.iter().flat_map(|&c| [c, c, c, 255]).collect(),
        other => {
            log::warn!("{name}: unsupported image format {other:?}; using the material's plain colour");
            return None;
        }
    };
    Some(Texture::from_rgba(name, data.width, data.height, rgba, true))
}
