//! The scene on the GPU: one triangle-soup vertex buffer (three vertices per triangle, grouped
//! by material so that each material is one draw), mip-mapped textures, and bind group 0 of
//! `shading.wgsl` (lights, materials, global terms): the "mesh data" of Figure 1 that every
//! stage reads. `animate` moves the moving meshes' vertices before each frame's passes.

pub mod animate;

use crate::gpu::{Gpu, layout};
use crate::render::shading::{self, GpuLight, GpuLighting, GpuMaterial, NO_LAYER};
use crate::scene::{Material, Scene, Texture};
use bytemuck::{Pod, Zeroable};
use std::ops::Range;
use wgpu::util::DeviceExt;

/// WGSL of the vertex layout and a material's textures, for the passes that rasterize surfaces.
pub const MATERIAL_WGSL: &str = include_str!("material.wgsl");
/// WGSL of [`GpuVertex`] as a storage buffer holds it.
pub const VERTEX_WGSL: &str = include_str!("vertex.wgsl");

/// One vertex of the triangle soup. `triangle_id` is the scene-wide id of its triangle (equal
/// on all three vertices); WGSL reads the same layout from a storage buffer for vertex pulling.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Debug, PartialEq)]
pub struct GpuVertex {
    pub position: [f32; 3],
    pub triangle_id: u32,
    pub normal: [f32; 3],
    pub material: u32,
    pub uv: [f32; 2],
    /// Index of the vertex's mesh in the scene (its row of the animation's transforms).
    pub mesh: u32,
    /// Not this vertex's own: the first vertex of the triangle whose id is this vertex's index
    /// (there are three vertices to a triangle, so every id has one). A table by triangle id,
    /// for the trace to find a hit's vertices, kept in this otherwise free word so that it
    /// costs no storage binding of its own (WebGPU has 8 per stage).
    pub first_of_triangle: u32,
}

impl GpuVertex {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 5] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32, 2 => Float32x3, 3 => Uint32, 4 => Float32x2];

    pub fn layout() -> wgpu::VertexBufferLayout<'static> {
        wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<GpuVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &Self::ATTRIBUTES,
        }
    }
}

/// One material's static or moving triangles in the vertex buffer.
pub struct Draw {
    pub material: usize,
    pub vertices: Range<u32>,
    /// Whether they belong to meshes that move (which come after all static ones).
    pub moving: bool,
}

/// The meshes that move or those that do not (selective refresh builds them apart).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Geometry {
    All,
    Static,
    Moving,
}

impl Geometry {
    pub fn holds(self, draw: &Draw) -> bool {
        match self {
            Geometry::All => true,
            Geometry::Static => !draw.moving,
            Geometry::Moving => draw.moving,
        }
    }
}

pub struct SceneGpu {
    pub vertices: wgpu::Buffer,
    pub vertex_count: u32,
    /// Static draws first, then the moving ones (from [`SceneGpu::moving_from`]).
    pub draws: Vec<Draw>,
    /// The first vertex of the moving meshes (`vertex_count`: nothing moves).
    pub moving_from: u32,
    /// The shading module (`shading.wgsl`) with this scene's counts of lights and materials,
    /// for every shader that shades or reads materials.
    pub shading_wgsl: String,
    /// Bind group 0 of `shading.wgsl`.
    pub scene_layout: wgpu::BindGroupLayout,
    pub scene_group: wgpu::BindGroup,
    /// Per material: its diffuse texture, alpha mask, sampler and reflectance texture (white
    /// where absent).
    pub material_layout: wgpu::BindGroupLayout,
    pub material_groups: Vec<wgpu::BindGroup>,
    pub texture_bytes: u64,
    pub hit_textures: HitTextures,
    /// Every material blends its reflection the paper's way ([`Material::plain_blend`]): the
    /// G-buffer then needs no reflectance target (its F0 is the reflectivity in every channel).
    pub plain_blend: bool,
}

/// The largest side of a layer of [`HitTextures`].
pub const HIT_TEXTURE_SIZE: u32 = 1024;

/// The scene's diffuse and reflectance textures as the layers of one square array, for the
/// trace: it samples the textures of whatever triangle a ray hits, and a compute pass cannot bind one texture per
/// material (binding arrays are an optional feature that lavapipe lacks). Each layer is its
/// texture's mip chain at S×S, S the largest side halved to at most [`HIT_TEXTURE_SIZE`]: the
/// texture's own levels from the one of that size on, else its level 0 resampled. A material
/// with an alpha mask gets a layer of its own, the mask's red channel in its alpha, so that a
/// tracer that meets triangles (scenario `bvh`) alpha-tests as the rasterizer does.
pub struct HitTextures {
    pub view: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
    pub bytes: u64,
}

impl HitTextures {
    /// Uploads the layers; returns them and each material's (diffuse, reflectance) layers (or
    /// [`NO_LAYER`]).
    fn new(gpu: &Gpu, scene: &Scene, sampler: wgpu::Sampler) -> (HitTextures, Vec<(u32, u32)>) {
        let max_layers = gpu.limits.max_texture_array_layers as usize;
        // (texture, alpha mask) of each layer.
        let mut layers: Vec<(usize, Option<usize>)> = Vec::new();
        let mut layer_of = |texture: Option<usize>, mask: Option<usize>| match texture {
            Some(t) if scene.textures[t].srgb => {
                let key = (t, mask);
                match layers.iter().position(|&l| l == key) {
                    Some(layer) => layer as u32,
                    None if layers.len() < max_layers => {
                        layers.push(key);
                        layers.len() as u32 - 1
                    }
                    None => NO_LAYER,
                }
            }
            _ => NO_LAYER,
        };
        let material_layers = scene
            .materials
            .iter()
            .map(|m| {
                let diffuse = layer_of(m.diffuse_texture, m.alpha_texture);
                (diffuse, layer_of(m.reflectance_texture, None))
            })
            .collect();
        let largest = layers
            .iter()
            .map(|&(t, _)| scene.textures[t].width().max(scene.textures[t].height()))
            .max()
            .unwrap_or(1);
        // Halved as mip levels halve, so that the largest textures keep their own levels.
        let mut size = largest;
        while size > HIT_TEXTURE_SIZE {
            size /= 2;
        }
        let chains: Vec<Vec<crate::scene::MipLevel>> = if layers.is_empty() {
            vec![Texture::from_rgba("white", 1, 1, vec![255; 4], true).levels]
        } else {
            layers
                .iter()
                .map(|&(t, mask)| {
                    let mut chain = scene.textures[t].square_levels(size);
                    if let Some(mask) = mask {
                        for (level, mask_level) in chain.iter_mut().zip(scene.textures[mask].square_levels(size)) {
                            for (texel, m) in level.rgba.chunks_exact_mut(4).zip(mask_level.rgba.chunks_exact(4)) {
                                texel[3] = m[0];
                            }
                        }
                    }
                    chain
                })
                .collect()
        };
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("hit textures"),
            size: wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: chains.len() as u32,
            },
            mip_level_count: chains[0].len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (layer, chain) in chains.iter().enumerate() {
            for (level, mip) in chain.iter().enumerate() {
                write_level(gpu, &texture, level as u32, layer as u32, mip);
            }
        }
        let bytes = chains.iter().flatten().map(|l| l.rgba.len() as u64).sum();
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        (HitTextures { view, sampler, bytes }, material_layers)
    }
}

/// The bytes of `items` as one uniform array, or why one uniform binding of this adapter cannot
/// hold them.
fn uniform_array_bytes<T>(gpu: &Gpu, scene: &Scene, what: &str, items: &[T]) -> anyhow::Result<u64> {
    let limit = gpu.limits.max_uniform_buffer_binding_size;
    let bytes = std::mem::size_of_val(items) as u64;
    if bytes > limit {
        anyhow::bail!(
            "scene '{}' has {} {what}; a uniform binding of this adapter ({} KiB) holds at most {}",
            scene.name,
            items.len(),
            limit >> 10,
            limit / std::mem::size_of::<T>() as u64
        );
    }
    Ok(bytes)
}

/// Flattens the scene into the soup, grouped by material, the static meshes' triangles before
/// the moving ones'; returns the vertices and the draws.
pub fn build_vertices(scene: &Scene) -> (Vec<GpuVertex>, Vec<Draw>) {
    // [static, moving] per material.
    let mut groups: Vec<[Vec<GpuVertex>; 2]> = vec![[Vec::new(), Vec::new()]; scene.materials.len()];
    for t in scene.triangles() {
        let mesh = t.mesh;
        let material = mesh.triangle_materials[t.local];
        let group = &mut groups[material as usize][mesh.motion.is_some() as usize];
        for &i in &mesh.triangles[t.local] {
            let i = i as usize;
            group.push(GpuVertex {
                position: mesh.positions[i].into(),
                triangle_id: t.id,
                normal: mesh.normals[i].into(),
                material,
                uv: mesh.uvs[i].into(),
                mesh: t.mesh_index as u32,
                first_of_triangle: 0,
            });
        }
    }
    let mut vertices = Vec::with_capacity(scene.triangle_count() * 3);
    let mut draws = Vec::new();
    for moving in [false, true] {
        for (material, group) in groups.iter_mut().enumerate() {
            let verts = std::mem::take(&mut group[moving as usize]);
            if verts.is_empty() {
                continue;
            }
            let start = vertices.len() as u32;
            vertices.extend(verts);
            draws.push(Draw {
                material,
                vertices: start..vertices.len() as u32,
                moving,
            });
        }
    }
    let firsts: Vec<(usize, u32)> = vertices
        .iter()
        .enumerate()
        .step_by(3)
        .map(|(i, v)| (v.triangle_id as usize, i as u32))
        .collect();
    for (id, first) in firsts {
        vertices[id].first_of_triangle = first;
    }
    (vertices, draws)
}

fn write_level(gpu: &Gpu, texture: &wgpu::Texture, level: u32, layer: u32, mip: &crate::scene::MipLevel) {
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: level,
            origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
            aspect: wgpu::TextureAspect::All,
        },
        &mip.rgba,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(mip.width * 4),
            rows_per_image: Some(mip.height),
        },
        wgpu::Extent3d {
            width: mip.width,
            height: mip.height,
            depth_or_array_layers: 1,
        },
    );
}

fn upload_texture(gpu: &Gpu, t: &Texture) -> wgpu::Texture {
    let format = if t.srgb {
        wgpu::TextureFormat::Rgba8UnormSrgb
    } else {
        wgpu::TextureFormat::Rgba8Unorm
    };
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(&t.name),
        size: wgpu::Extent3d {
            width: t.width(),
            height: t.height(),
            depth_or_array_layers: 1,
        },
        mip_level_count: t.levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, mip) in t.levels.iter().enumerate() {
        write_level(gpu, &texture, level as u32, 0, mip);
    }
    texture
}

impl SceneGpu {
    /// The vertices of `geometry` (static meshes first, so each is one range).
    pub fn vertices_of(&self, geometry: Geometry) -> Range<u32> {
        match geometry {
            Geometry::All => 0..self.vertex_count,
            Geometry::Static => 0..self.moving_from,
            Geometry::Moving => self.moving_from..self.vertex_count,
        }
    }

    /// Triangles of `geometry`.
    pub fn triangles_of(&self, geometry: Geometry) -> u64 {
        self.vertices_of(geometry).len() as u64 / 3
    }

    pub fn new(gpu: &Gpu, scene: &Scene) -> anyhow::Result<SceneGpu> {
        let device = &gpu.device;
        let (vertices, draws) = build_vertices(scene);
        let vertex_bytes = std::mem::size_of_val(vertices.as_slice()) as u64;
        if vertex_bytes > gpu.limits.max_buffer_size {
            anyhow::bail!(
                "scene '{}' needs a {} MiB vertex buffer; this adapter allows {} MiB",
                scene.name,
                vertex_bytes >> 20,
                gpu.limits.max_buffer_size >> 20
            );
        }
        let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene vertices"),
            contents: bytemuck::cast_slice(&vertices),
            // STORAGE: pulled by the voxel pass and, in a moving scene, written by the animation.
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        });

        let lighting = GpuLighting {
            ambient: scene.ambient.into(),
            light_count: scene.lights.len() as u32,
            background: scene.background.into(),
            _pad: 0,
        };
        // WGSL arrays may not be empty: one light of no intensity when there are none (the
        // shading loop runs over all LIGHTS; this one adds exactly 0).
        let mut lights: Vec<GpuLight> = scene.lights.iter().map(GpuLight::from).collect();
        if lights.is_empty() {
            lights.push(GpuLight {
                range: 1.0,
                ..GpuLight::zeroed()
            });
        }
        let light_bytes = uniform_array_bytes(gpu, scene, "lights", &lights)?;
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("material sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let (hit_textures, layers) = HitTextures::new(gpu, scene, sampler.clone());
        let materials: Vec<GpuMaterial> = scene
            .materials
            .iter()
            .zip(layers)
            .map(|(m, (texture_layer, reflectance_layer))| GpuMaterial {
                texture_layer,
                reflectance_layer,
                ..GpuMaterial::from(m)
            })
            .collect();
        let mut materials = materials;
        if materials.is_empty() {
            materials.push(GpuMaterial {
                texture_layer: NO_LAYER,
                reflectance_layer: NO_LAYER,
                ..GpuMaterial::zeroed()
            });
        }
        let material_bytes = uniform_array_bytes(gpu, scene, "materials", &materials)?;
        // Group 0 is all uniforms (shading.wgsl), each bound at its exact size.
        let all = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let uniform = |binding, bytes: u64| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: all,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(bytes),
            },
            count: None,
        };
        let scene_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene (shading.wgsl group 0)"),
            entries: &[
                uniform(0, std::mem::size_of::<GpuLighting>() as u64),
                uniform(1, light_bytes),
                uniform(2, material_bytes),
            ],
        });
        let shading_wgsl = format!(
            "const LIGHTS: u32 = {}u;\nconst MATERIALS: u32 = {}u;\n{}\n{}",
            lights.len(),
            materials.len(),
            crate::render::ggx::WGSL,
            shading::WGSL
        );
        let buffer = |label: &str, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let lighting_buf = buffer("lighting", bytemuck::bytes_of(&lighting), wgpu::BufferUsages::UNIFORM);
        let lights_buf = buffer("lights", bytemuck::cast_slice(&lights), wgpu::BufferUsages::UNIFORM);
        let materials_buf = buffer(
            "materials",
            bytemuck::cast_slice(&materials),
            wgpu::BufferUsages::UNIFORM,
        );
        let scene_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene"),
            layout: &scene_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: lighting_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lights_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: materials_buf.as_entire_binding(),
                },
            ],
        });

        let sampled = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material textures"),
            entries: &[
                layout::texture(0, sampled, true),
                layout::texture(1, sampled, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: sampled,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                layout::texture(3, sampled, true),
            ],
        });
        let white = upload_texture(gpu, &Texture::from_rgba("white", 1, 1, vec![255; 4], false));
        let textures: Vec<wgpu::Texture> = scene.textures.iter().map(|t| upload_texture(gpu, t)).collect();
        let texture_bytes: u64 = scene
            .textures
            .iter()
            .flat_map(|t| &t.levels)
            .map(|l| l.rgba.len() as u64)
            .sum();
        let white_view = white.create_view(&Default::default());
        let views: Vec<wgpu::TextureView> = textures.iter().map(|t| t.create_view(&Default::default())).collect();
        let view_of = |slot: Option<usize>| slot.map(|i| &views[i]).unwrap_or(&white_view);
        let material_groups = scene
            .materials
            .iter()
            .map(|m| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&m.name),
                    layout: &material_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(view_of(m.diffuse_texture)),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            // The mask: its own, else a cut-out's diffuse texture (its alpha),
                            // else white (material.wgsl, alpha_tested).
                            resource: wgpu::BindingResource::TextureView(view_of(
                                m.alpha_texture.or(m.diffuse_texture.filter(|_| m.alpha_cutoff > 0.0)),
                            )),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::Sampler(&sampler),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: wgpu::BindingResource::TextureView(view_of(m.reflectance_texture)),
                        },
                    ],
                })
            })
            .collect();

        Ok(SceneGpu {
            vertices: vertex_buffer,
            vertex_count: vertices.len() as u32,
            moving_from: draws
                .iter()
                .find(|d| d.moving)
                .map_or(vertices.len() as u32, |d| d.vertices.start),
            draws,
            shading_wgsl,
            scene_layout,
            scene_group,
            material_layout,
            material_groups,
            texture_bytes: texture_bytes + hit_textures.bytes,
            hit_textures,
            plain_blend: scene.materials.iter().all(Material::plain_blend),
        })
    }
}
