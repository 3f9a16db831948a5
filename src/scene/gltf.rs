//! glTF 2.0 (`.gltf`, `.glb`) through the `gltf` crate: the default scene's node hierarchy with
//! its transforms, triangle primitives, materials, perspective cameras, lights
//! (`KHR_lights_punctual`), texture transforms (`KHR_texture_transform`) and a dielectric's
//! reflectance (`KHR_materials_ior`, `KHR_materials_specular`).
//!
//! Material mapping from metallic-roughness PBR to this renderer's model:
//! - diffuse = `baseColorFactor.rgb` × `baseColorTexture` (sRGB), through the base colour
//!   texture's `KHR_texture_transform` (baked into the primitive's UVs) and its `texCoord` set;
//! - glTF's metallic-roughness model itself (`fresnel`; `shading.rs` has the BRDF): F0 =
//!   `reflectivity` for a dielectric, 0.04 for glTF's index of refraction 1.5 (with
//!   `KHR_materials_ior`, ((ior − 1)/(ior + 1))²; with `KHR_materials_specular`, times
//!   `specularFactor` and the mean of `specularColorFactor`, at most 1), the base colour for a
//!   metal, mixed by `metallicFactor`; `roughness` = `roughnessFactor` (GGX α = roughness²). So
//!   every glTF surface reflects, rough ones a blur (glossy rays) and by Fresnel mostly at
//!   grazing angles; a metal has no diffuse term. The metallic-roughness texture (B metallic,
//!   G roughness), the specular texture (A) and the specular colour texture (RGB, sRGB) are
//!   baked into one reflectance texture, per texel (metallic, roughness, reflectance scale), on
//!   the first present one's texels (the others sampled nearest) and read with the base colour
//!   texture's UVs (a warning says when they map differently);
//! - `alphaMode: MASK` alpha-tests at `alphaCutoff`; `BLEND` is alpha-tested at 0.5 (there is
//!   no transparency in this renderer).
//!
//! Lights: a point light (candela) becomes a point light of that intensity and range 1 m, whose
//! falloff I / (1 + d²) is the inverse-square law past a metre; a spot light, the same (its cone
//! is not modelled; a warning says so); a directional light (lux), a point light far away along
//! the opposite of its direction, as bright as the lux figure at the scene. A file with lights
//! gets no default light.

use super::texture::Texture;
use super::{Bounds, Material, Mesh, PointLight, SceneBuilder, View};
use anyhow::{Result, anyhow};
use glam::{Mat4, Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// A dielectric's index of refraction when the file gives none (glTF's default).
const DEFAULT_IOR: f32 = 1.5;
/// A dielectric's reflectance at normal incidence at that index: ((1.5 − 1)/(1.5 + 1))².
pub const DIELECTRIC_F0: f32 = 0.04;

/// A dielectric's reflectance at normal incidence: from its index of refraction
/// (`KHR_materials_ior`, default 1.5: 0.04), scaled by `KHR_materials_specular`.
fn dielectric_f0(m: &::gltf::Material) -> f32 {
    let ior = m.ior().unwrap_or(DEFAULT_IOR);
    let f0 = ((ior - 1.0) / (ior + 1.0)).powi(2);
    match m.specular() {
        Some(s) => {
            let color = s.specular_color_factor();
            (f0 * (color[0] + color[1] + color[2]) / 3.0).min(1.0) * s.specular_factor()
        }
        None => f0,
    }
}

/// The base colour texture's UV set and `KHR_texture_transform` (u, v) → M · (u, v, 1).
#[derive(Clone, Copy, PartialEq)]
struct UvMapping {
    set: u32,
    matrix: glam::Mat3,
}

impl UvMapping {
    fn of(info: &::gltf::texture::Info) -> UvMapping {
        let Some(t) = info.texture_transform() else {
            return UvMapping {
                set: info.tex_coord(),
                matrix: glam::Mat3::IDENTITY,
            };
        };
        // KHR_texture_transform: translation · rotation · scale, the rotation's columns
        // (cos, sin) and (−sin, cos).
        let (sin, cos) = t.rotation().sin_cos();
        let rotation = glam::Mat3::from_cols(
            glam::Vec3::new(cos, sin, 0.0),
            glam::Vec3::new(-sin, cos, 0.0),
            glam::Vec3::Z,
        );
        let matrix = glam::Mat3::from_translation(Vec2::from(t.offset()))
            * rotation
            * glam::Mat3::from_scale(Vec2::from(t.scale()));
        UvMapping {
            set: t.tex_coord().unwrap_or(info.tex_coord()),
            matrix,
        }
    }
}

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

/// What the `gltf` crate's readers assume without checking (they index and debug-assert): the
/// primitive's accessors have the types their semantics require, matching counts, and byte
/// ranges inside their buffer views and buffers; sparse accessors are not read here.
fn check_primitive(primitive: &::gltf::Primitive, buffers: &[::gltf::buffer::Data]) -> Result<(), String> {
    use ::gltf::Semantic;
    use ::gltf::accessor::{DataType, Dimensions};
    let check = |what: &str, a: &::gltf::Accessor, dims: Dimensions, types: &[DataType]| -> Result<(), String> {
        let i = a.index();
        if a.dimensions() != dims || !types.contains(&a.data_type()) {
            return Err(format!(
                "{what} (accessor {i}) is {:?} of {:?}; expected {dims:?} of {types:?}",
                a.dimensions(),
                a.data_type()
            ));
        }
        if a.count() == 0 {
            return Err(format!(
                "{what} (accessor {i}) has no elements (glTF requires count ≥ 1)"
            ));
        }
        if a.sparse().is_some() {
            return Err(format!(
                "{what} (accessor {i}) is sparse, which this loader does not read"
            ));
        }
        let Some(view) = a.view() else { return Ok(()) };
        let element = a.size();
        let stride = view.stride().unwrap_or(element);
        if stride < element {
            return Err(format!(
                "{what} (accessor {i}): stride {stride} is shorter than an element ({element} bytes)"
            ));
        }
        let end = (a.count() as u64).saturating_sub(1) * stride as u64 + element as u64 + a.offset() as u64;
        if end > view.length() as u64 {
            return Err(format!(
                "{what} (accessor {i}) needs {end} bytes of buffer view {}, which has {}",
                view.index(),
                view.length()
            ));
        }
        let data = buffers.get(view.buffer().index()).map_or(0, |b| b.len());
        if view.offset() as u64 + view.length() as u64 > data as u64 {
            return Err(format!(
                "buffer view {} ends at byte {}, past the {data} bytes of buffer {}",
                view.index(),
                view.offset() + view.length(),
                view.buffer().index()
            ));
        }
        Ok(())
    };
    let position = primitive
        .get(&Semantic::Positions)
        .ok_or("a primitive without POSITION")?;
    check("POSITION", &position, Dimensions::Vec3, &[DataType::F32])?;
    let same_count = |what: &str, a: &::gltf::Accessor| {
        if a.count() == position.count() {
            Ok(())
        } else {
            Err(format!(
                "{what} has {} elements, POSITION {}",
                a.count(),
                position.count()
            ))
        }
    };
    if let Some(a) = primitive.get(&Semantic::Normals) {
        check("NORMAL", &a, Dimensions::Vec3, &[DataType::F32])?;
        same_count("NORMAL", &a)?;
    }
    if let Some(a) = primitive.get(&Semantic::TexCoords(0)) {
        check(
            "TEXCOORD_0",
            &a,
            Dimensions::Vec2,
            &[DataType::F32, DataType::U8, DataType::U16],
        )?;
        same_count("TEXCOORD_0", &a)?;
    }
    if let Some(a) = primitive.indices() {
        check(
            "indices",
            &a,
            Dimensions::Scalar,
            &[DataType::U8, DataType::U16, DataType::U32],
        )?;
    }
    Ok(())
}

pub fn load(path: &Path) -> Result<SceneBuilder> {
    let bytes = super::files::read(path).map_err(|e| anyhow!("{}: cannot read: {e}", path.display()))?;
    load_bytes(&bytes, path, Some(path.parent().unwrap_or(Path::new("."))))
}

/// A glTF or GLB file's `bytes`, named `path` in messages; its external buffers and images are
/// read from the folder `base`, and without one (the browser's dropped files) only embedded
/// data (GLB chunks, `data:` URIs) is read.
pub fn load_bytes(bytes: &[u8], path: &Path, base: Option<&Path>) -> Result<SceneBuilder> {
    // The gltf crate subtracts the 12-byte header from the GLB's declared length unchecked.
    if bytes.starts_with(b"glTF") {
        let declared = bytes
            .get(8..12)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")));
        if declared.is_none_or(|n| n < 12) {
            anyhow::bail!(
                "{}: truncated GLB header (declared length {declared:?})",
                path.display()
            );
        }
    }
    let unchecked = ::gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| anyhow!("{}: cannot load glTF: {e}", path.display()))?;
    check_accessor_indices(unchecked.document.as_json())
        .map_err(|e| anyhow!("{}: invalid glTF: {e}", path.display()))?;
    let cannot = |e: ::gltf::Error| anyhow!("{}: cannot load glTF: {e}", path.display());
    let ::gltf::Gltf { document: doc, blob } = ::gltf::Gltf::from_slice(bytes).map_err(cannot)?;
    let buffers = ::gltf::import_buffers(&doc, base, blob).map_err(cannot)?;
    let images = ::gltf::import_images(&doc, base, &buffers).map_err(cannot)?;
    let mut builder = SceneBuilder::default();
    let mut image_textures: HashMap<usize, Option<usize>> = HashMap::new();
    // Per material: how its primitives' UVs map onto its base colour texture.
    let mut uv_mappings: Vec<Option<UvMapping>> = Vec::new();
    for m in doc.materials() {
        let pbr = m.pbr_metallic_roughness();
        let base = pbr.base_color_factor();
        let mut mat = Material::new(m.name().unwrap_or("material"), Vec3::new(base[0], base[1], base[2]));
        mat.fresnel = true;
        mat.reflectivity = dielectric_f0(&m);
        mat.metallic = pbr.metallic_factor().clamp(0.0, 1.0);
        mat.roughness = pbr.roughness_factor().clamp(0.0, 1.0);
        mat.alpha_cutoff = match m.alpha_mode() {
            ::gltf::material::AlphaMode::Opaque => 0.0,
            ::gltf::material::AlphaMode::Mask => m.alpha_cutoff().unwrap_or(0.5),
            ::gltf::material::AlphaMode::Blend => 0.5,
        };
        let metal_rough = pbr.metallic_roughness_texture();
        let specular = m.specular();
        let specular_texture = specular.as_ref().and_then(|s| s.specular_texture());
        let specular_color = specular.as_ref().and_then(|s| s.specular_color_texture());
        let reflectance_infos: Vec<&::gltf::texture::Info> = [&metal_rough, &specular_texture, &specular_color]
            .into_iter()
            .flatten()
            .collect();
        let uv_mapping = pbr
            .base_color_texture()
            .or_else(|| reflectance_infos.first().map(|&i| i.clone()))
            .map(|info| UvMapping::of(&info));
        if reflectance_infos.iter().any(|i| Some(UvMapping::of(i)) != uv_mapping) {
            log::warn!(
                "{}: material '{}': its metallic-roughness or specular textures map UVs unlike its \
                 base colour texture; they are read with the base colour's",
                path.display(),
                m.name().unwrap_or("?")
            );
        }
        uv_mappings.push(uv_mapping);
        if !reflectance_infos.is_empty() {
            let data =
                |info: &Option<::gltf::texture::Info>| info.as_ref().map(|i| &images[i.texture().source().index()]);
            let name = format!("{} material {} reflectance", path.display(), m.index().unwrap_or(0));
            match bake_reflectance(
                &name,
                data(&metal_rough),
                data(&specular_texture),
                data(&specular_color),
            ) {
                Some(texture) => {
                    mat.reflectance_texture = Some(builder.add_texture(texture));
                }
                None => builder.report.missing_textures.push(name),
            }
        }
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
    // The nodes form trees (glTF 2.0 §3.5.3): a node met twice is a cycle or a shared child,
    // which would be walked forever or twice.
    let mut visited = vec![false; doc.nodes().len()];
    // Directional lights (direction, colour, lux), placed once the scene's bounds are known.
    let mut directional: Vec<(Vec3, Vec3, f32)> = Vec::new();
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut visited[node.index()], true) {
            anyhow::bail!(
                "{}: node {} is reached twice (the node hierarchy must be a forest)",
                path.display(),
                node.index()
            );
        }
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
                let name = mesh.name().unwrap_or("?");
                check_primitive(&primitive, &buffers).map_err(|e| {
                    anyhow!(
                        "{}: mesh {} ('{name}') primitive {p}: {e}",
                        path.display(),
                        mesh.index()
                    )
                })?;
                let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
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
                let mapping = primitive.material().index().and_then(|i| uv_mappings[i]);
                let set = mapping.map_or(0, |m| m.set);
                let uvs: Vec<Vec2> = reader
                    .read_tex_coords(set)
                    .map(|r| r.into_f32().map(Vec2::from).collect())
                    .unwrap_or_else(|| vec![Vec2::ZERO; n]);
                let uvs: Vec<Vec2> = match mapping {
                    Some(m) => uvs.into_iter().map(|uv| m.matrix.transform_point2(uv)).collect(),
                    None => uvs,
                };
                let indices: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..n as u32).collect(),
                };
                if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
                    anyhow::bail!(
                        "{}: mesh {} ('{name}') primitive {p} names vertex {bad}, but it has {n}",
                        path.display(),
                        mesh.index()
                    );
                }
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
        if let Some(light) = node.light() {
            use ::gltf::khr_lights_punctual::Kind;
            let color = Vec3::from(light.color());
            let position = world.transform_point3(Vec3::ZERO);
            match light.kind() {
                Kind::Directional => {
                    let towards = world.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Y);
                    directional.push((towards, color, light.intensity()));
                }
                kind => {
                    if matches!(kind, Kind::Spot { .. }) {
                        log::warn!(
                            "{}: spot light {} is lit as a point light (its cone is not modelled)",
                            path.display(),
                            light.index()
                        );
                    }
                    builder.lights.push(PointLight {
                        position,
                        color,
                        intensity: light.intensity(),
                        range: 1.0,
                    });
                }
            }
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    if !directional.is_empty() {
        let bounds = Bounds::union(builder.meshes.iter().map(Mesh::bounds));
        let far = 1000.0 * bounds.diagonal().max(1.0);
        for (towards, color, lux) in directional {
            // At the scene (distance = range) the falloff halves the intensity.
            builder.lights.push(PointLight {
                position: bounds.center() - towards * far,
                color,
                intensity: 2.0 * lux,
                range: far,
            });
        }
    }
    Ok(builder)
}

fn convert_image(data: &::gltf::image::Data, name: &str) -> Option<Texture> {
    let rgba = rgba8(data, name)?;
    Some(Texture::from_rgba(name, data.width, data.height, rgba, true))
}

/// An image's texels as RGBA8 (grey and grey-alpha spread to RGB).
fn rgba8(data: &::gltf::image::Data, name: &str) -> Option<Vec<u8>> {
    use ::gltf::image::Format;
    let px = &data.pixels;
    Some(match data.format {
        Format::R8G8B8A8 => px.clone(),
        Format::R8G8B8 => px.chunks_exact(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect(),
        Format::R8G8 => px.chunks_exact(2).flat_map(|c| [c[0], c[0], c[0], c[1]]).collect(),
        Format::R8 => px.iter().flat_map(|&c| [c, c, c, 255]).collect(),
        other => {
            log::warn!("{name}: unsupported image format {other:?}; using the material's plain colour");
            return None;
        }
    })
}

/// A material's reflectance texture (`Material::reflectance_texture`) from its metallic-roughness
/// texture (B metallic, G roughness), specular texture (A) and specular colour texture (RGB,
/// sRGB; its mean): per texel (metallic, roughness, reflectance scale),
/// sRGB-encoded, on the texels of the first of them present (the others sampled nearest). None
/// when one of them cannot be read.
fn bake_reflectance(
    name: &str,
    metal_rough: Option<&::gltf::image::Data>,
    specular: Option<&::gltf::image::Data>,
    specular_color: Option<&::gltf::image::Data>,
) -> Option<Texture> {
    let mut images: Vec<Option<(u32, u32, Vec<u8>)>> = Vec::new();
    for data in [metal_rough, specular, specular_color] {
        images.push(match data {
            Some(d) => Some((d.width, d.height, rgba8(d, name)?)),
            None => None,
        });
    }
    let (width, height) = images.iter().flatten().map(|&(w, h, _)| (w, h)).next()?;
    // Image `k`'s texel (RGBA, 0‥1) nearest the centre of output texel (x, y); None if absent.
    let texel = |k: usize, x: u32, y: u32| {
        images[k].as_ref().map(|(w, h, px)| {
            let sx = ((x as u64 * *w as u64) / width as u64) as usize;
            let sy = ((y as u64 * *h as u64) / height as u64) as usize;
            let i = (sy * *w as usize + sx) * 4;
            glam::Vec4::from_array(std::array::from_fn(|c| px[i + c] as f32 / 255.0))
        })
    };
    let mut rgba = Vec::with_capacity((width * height * 4) as usize);
    for y in 0..height {
        for x in 0..width {
            let (metallic, roughness) = texel(0, x, y).map_or((1.0, 1.0), |t| (t.z, t.y));
            let scale = texel(1, x, y).map_or(1.0, |t| t.w)
                * texel(2, x, y).map_or(1.0, |t| {
                    let linear = Vec3::new(t.x, t.y, t.z).to_array().map(crate::color::srgb_to_linear);
                    (linear[0] + linear[1] + linear[2]) / 3.0
                });
            let factors = Vec3::new(metallic, roughness, scale);
            rgba.extend(crate::color::encode_srgb8(factors));
            rgba.push(255);
        }
    }
    Some(Texture::from_rgba(name, width, height, rgba, true))
}
