//! The peer the method is measured against (scenario `bvh`; `trace_bvh.wgsl`): what a renderer
//! on a GPU without ray-tracing cores would use instead of a rasterized representation — a
//! bounding-volume hierarchy over the scene's triangles, traversed in a compute shader.
//!
//! Built on the CPU by `obvhs` (PLOC with reinsertion and leaf collapsing, all cores), then
//! flattened into a GPU layout: a binary tree whose inner nodes hold both children's boxes (64
//! bytes, one fetch tests two boxes; leaves are the children's references to runs of triangle
//! ids), traversed nearest child first with a short stack. A static scene's BVH is built on the
//! first frame and kept; in a moving scene it is rebuilt every frame from the moved triangles
//! with the fastest preset (a refit keeps the tree of the rest pose, whose boxes grow as far as
//! the objects travel: a rolling ball across Sponza would make every ray cross its subtree).

use crate::gpu::{Gpu, layout};
use crate::scene::{Motion, Scene};
use anyhow::{Result, bail};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::leaf_collapser::collapse;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::ploc::PlocBuilder;
use obvhs::triangle::Triangle;
use rayon::prelude::*;
use serde::Serialize;
use web_time::Instant;

/// Deepest tree the traversal's stack holds (`BVH_STACK` in `trace_bvh.wgsl`).
pub const MAX_DEPTH: u32 = 64;

/// One inner node: its two children's boxes and references. A child with `count` 0 is the
/// inner node `first`; otherwise a leaf of `count` triangle ids from `triangles[first]`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuBvhNode {
    pub a_min: [f32; 3],
    pub a_first: u32,
    pub a_max: [f32; 3],
    pub a_count: u32,
    pub b_min: [f32; 3],
    pub b_first: u32,
    pub b_max: [f32; 3],
    pub b_count: u32,
}

/// A child slot that no ray enters (an empty box): the second child of a root that is a leaf.
const EMPTY_MIN: [f32; 3] = [f32::MAX; 3];
const EMPTY_MAX: [f32; 3] = [f32::MIN; 3];

/// A BVH in the GPU layout.
#[derive(Clone, Debug, PartialEq)]
pub struct FlatBvh {
    pub nodes: Vec<GpuBvhNode>,
    /// Triangle ids, leaf by leaf.
    pub triangles: Vec<u32>,
    /// Levels of inner nodes on the longest path from the root.
    pub depth: u32,
}

impl FlatBvh {
    /// `bvh`'s inner nodes in breadth-first order, boxes widened by `pad` on every side (the
    /// GPU moves the vertices itself, in a different rounding).
    pub fn new(bvh: &Bvh2, pad: f32) -> FlatBvh {
        let Some(root) = bvh.nodes.first() else {
            return FlatBvh {
                nodes: vec![GpuBvhNode {
                    a_min: EMPTY_MIN,
                    a_max: EMPTY_MAX,
                    b_min: EMPTY_MIN,
                    b_max: EMPTY_MAX,
                    ..Zeroable::zeroed()
                }],
                triangles: Vec::new(),
                depth: 1,
            };
        };
        let bounds = |n: &obvhs::bvh2::node::Bvh2Node| {
            let b = n.aabb();
            ((b.min - pad).to_array(), (b.max + pad).to_array())
        };
        if root.is_leaf() {
            let (min, max) = bounds(root);
            return FlatBvh {
                nodes: vec![GpuBvhNode {
                    a_min: min,
                    a_first: root.first_index,
                    a_max: max,
                    a_count: root.prim_count,
                    b_min: EMPTY_MIN,
                    b_max: EMPTY_MAX,
                    ..Zeroable::zeroed()
                }],
                triangles: bvh.primitive_indices.clone(),
                depth: 1,
            };
        }
        // (obvhs node index, depth) of each inner node, in output order.
        let mut order = vec![(0usize, 1u32)];
        let mut nodes = Vec::with_capacity(bvh.nodes.len() / 2);
        let mut depth = 1;
        let mut k = 0;
        while k < order.len() {
            let (index, level) = order[k];
            depth = depth.max(level);
            let first = bvh.nodes[index].first_index as usize;
            let mut child = |c: usize| {
                let n = &bvh.nodes[c];
                let (min, max) = bounds(n);
                if n.is_leaf() {
                    (min, max, n.first_index, n.prim_count)
                } else {
                    order.push((c, level + 1));
                    (min, max, order.len() as u32 - 1, 0)
                }
            };
            let (a_min, a_max, a_first, a_count) = child(first);
            let (b_min, b_max, b_first, b_count) = child(first + 1);
            nodes.push(GpuBvhNode {
                a_min,
                a_first,
                a_max,
                a_count,
                b_min,
                b_first,
                b_max,
                b_count,
            });
            k += 1;
        }
        FlatBvh {
            nodes,
            triangles: bvh.primitive_indices.clone(),
            depth,
        }
    }

    /// The nearest hit of o + t·d (t > `t_min`) other than triangle `skip`, walked as the GPU
    /// walks it, with `hit(id, t_best)` testing one triangle: (triangle id, t). For tests.
    pub fn closest(&self, o: Vec3, d: Vec3, skip: u32, mut hit: impl FnMut(u32) -> Option<f32>) -> Option<(u32, f32)> {
        let inv = d.recip();
        let enters = |min: [f32; 3], max: [f32; 3], best: f32| {
            let t0 = (Vec3::from(min) - o) * inv;
            let t1 = (Vec3::from(max) - o) * inv;
            let near = t0.min(t1).max_element().max(0.0);
            let far = t0.max(t1).min_element().min(best);
            near <= far
        };
        let mut best: Option<(u32, f32)> = None;
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i as usize];
            for (min, max, first, count) in [
                (n.a_min, n.a_max, n.a_first, n.a_count),
                (n.b_min, n.b_max, n.b_first, n.b_count),
            ] {
                if !enters(min, max, best.map_or(f32::INFINITY, |b| b.1)) {
                    continue;
                }
                if count == 0 {
                    stack.push(first);
                    continue;
                }
                for &id in &self.triangles[first as usize..(first + count) as usize] {
                    if id == skip {
                        continue;
                    }
                    if let Some(t) = hit(id)
                        && best.is_none_or(|b| t < b.1)
                    {
                        best = Some((id, t));
                    }
                }
            }
        }
        best
    }
}

/// The scene's triangles at rest and how they move: what the BVH is built from.
pub struct BvhGeometry {
    /// By triangle id: its corners at t = 0 and its mesh.
    rest: Vec<([Vec3; 3], u32)>,
    /// By mesh: how it moves.
    motions: Vec<Option<Motion>>,
    /// Box padding, world units.
    pad: f32,
}

impl BvhGeometry {
    pub fn new(scene: &Scene) -> BvhGeometry {
        let rest = scene
            .triangles()
            .map(|t| {
                let corners = t.mesh.triangles[t.local].map(|i| t.mesh.positions[i as usize]);
                (corners, t.mesh_index as u32)
            })
            .collect();
        BvhGeometry {
            rest,
            motions: scene.meshes.iter().map(|m| m.motion.clone()).collect(),
            pad: scene.bounds().diagonal() * 1e-6,
        }
    }

    pub fn moves(&self) -> bool {
        self.motions.iter().any(Option::is_some)
    }

    /// The triangles at `t` seconds, by triangle id.
    pub fn triangles_at(&self, t: f32) -> Vec<Triangle> {
        let matrices: Vec<Option<Mat4>> = self.motions.iter().map(|m| m.as_ref().map(|m| m.matrix(t))).collect();
        self.rest
            .par_iter()
            .map(|(corners, mesh)| {
                let p = match matrices[*mesh as usize] {
                    Some(m) => corners.map(|c| m.transform_point3(c)),
                    None => *corners,
                };
                Triangle {
                    v0: Vec3A::from(p[0]),
                    v1: Vec3A::from(p[1]),
                    v2: Vec3A::from(p[2]),
                }
            })
            .collect()
    }

    /// The BVH at `t` seconds: the better preset for a tree built once, the fastest for one
    /// rebuilt every frame.
    pub fn build(&self, t: f32) -> FlatBvh {
        let triangles = self.triangles_at(t);
        let params = if self.moves() {
            BvhBuildParams::fastest_build()
        } else {
            BvhBuildParams::medium_build()
        };
        let bvh = if triangles.is_empty() {
            Bvh2::default()
        } else {
            build_bvh2(&triangles, params)
        };
        FlatBvh::new(&bvh, self.pad)
    }
}

/// obvhs's `build_bvh2_from_tris` without spatial splits (neither preset above splits) and
/// without its timer, which reads `std::time::Instant`: the browser has none.
fn build_bvh2(triangles: &[Triangle], params: BvhBuildParams) -> Bvh2 {
    debug_assert!(!params.pre_split);
    let mut bvh = PlocBuilder::with_capacity(triangles.len()).build(
        params.ploc_search_distance,
        triangles,
        (0..triangles.len() as u32).collect::<Vec<_>>(),
        params.sort_precision,
        params.search_depth_threshold,
    );
    let mut reinsertion = ReinsertionOptimizer::default();
    reinsertion.run(&mut bvh, params.reinsertion_batch_ratio, None);
    collapse(
        &mut bvh,
        params.max_prims_per_leaf.clamp(1, 255),
        params.collapse_traversal_cost,
    );
    reinsertion.run(
        &mut bvh,
        params.reinsertion_batch_ratio * params.post_collapse_reinsertion_batch_ratio_multiplier,
        None,
    );
    bvh
}

/// The BVH on the GPU (group 1 of the trace in scenario `bvh`), rebuilt when the scene moves.
pub struct Bvh {
    geometry: BvhGeometry,
    pub layout: wgpu::BindGroupLayout,
    nodes: wgpu::Buffer,
    triangles: wgpu::Buffer,
    pub group: wgpu::BindGroup,
    /// When the uploaded tree was built (`None`: not yet).
    built_at: Option<f32>,
    stats: BvhStats,
}

fn storage(gpu: &Gpu, label: &str, bytes: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16).next_multiple_of(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl Bvh {
    pub fn new(gpu: &Gpu, geometry: BvhGeometry) -> Bvh {
        let c = wgpu::ShaderStages::COMPUTE;
        let layout = gpu.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bvh"),
            entries: &[layout::storage(0, c, true), layout::storage(1, c, true)],
        });
        let nodes = storage(gpu, "bvh nodes", 0);
        let triangles = storage(gpu, "bvh triangles", 0);
        let group = Self::bind(gpu, &layout, &nodes, &triangles);
        Bvh {
            geometry,
            layout,
            nodes,
            triangles,
            group,
            built_at: None,
            stats: BvhStats::default(),
        }
    }

    fn bind(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        nodes: &wgpu::Buffer,
        triangles: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("bvh"),
            layout,
            entries: &[
                crate::render::representation::entries::bind(0, nodes),
                crate::render::representation::entries::bind(1, triangles),
            ],
        })
    }

    /// Makes the uploaded tree hold the scene at `t` seconds: built on first use, then only
    /// rebuilt where something moves. Returns the statistics, `rebuilt` saying whether this
    /// call built it.
    pub fn update(&mut self, gpu: &Gpu, t: f32) -> Result<BvhStats> {
        let current = self.built_at.is_some_and(|at| at == t || !self.geometry.moves());
        if current {
            return Ok(BvhStats {
                rebuilt: false,
                ..self.stats.clone()
            });
        }
        let start = Instant::now();
        let flat = self.geometry.build(t);
        if flat.depth > MAX_DEPTH {
            bail!(
                "the BVH is {} levels deep; the GPU traversal's stack holds {MAX_DEPTH}",
                flat.depth
            );
        }
        let node_bytes = std::mem::size_of_val(flat.nodes.as_slice()) as u64;
        let triangle_bytes = std::mem::size_of_val(flat.triangles.as_slice()) as u64;
        if node_bytes > self.nodes.size() || triangle_bytes > self.triangles.size() {
            self.nodes = storage(gpu, "bvh nodes", node_bytes);
            self.triangles = storage(gpu, "bvh triangles", triangle_bytes);
            self.group = Self::bind(gpu, &self.layout, &self.nodes, &self.triangles);
        }
        gpu.queue
            .write_buffer(&self.nodes, 0, bytemuck::cast_slice(&flat.nodes));
        if !flat.triangles.is_empty() {
            gpu.queue
                .write_buffer(&self.triangles, 0, bytemuck::cast_slice(&flat.triangles));
        }
        self.built_at = Some(t);
        self.stats = BvhStats {
            build_ms: start.elapsed().as_secs_f64() * 1e3,
            rebuilt: true,
            nodes: flat.nodes.len() as u64,
            bytes: node_bytes + triangle_bytes,
            depth: flat.depth,
        };
        Ok(self.stats.clone())
    }
}

/// The BVH that scenario `bvh` traced.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct BvhStats {
    /// CPU milliseconds to build the tree this frame traced and write it to the GPU (whenever
    /// it was built: a static scene's tree is built once).
    pub build_ms: f64,
    /// Whether this frame built it (then `timings_ms.bvh_build` holds the same time).
    pub rebuilt: bool,
    /// Inner nodes (64 bytes each, two child boxes).
    pub nodes: u64,
    /// Bytes on the GPU: nodes and the leaves' triangle ids.
    pub bytes: u64,
    /// Levels of inner nodes on the longest path.
    pub depth: u32,
}

impl BvhStats {
    /// One line for people: the tree, its memory and what it took to build.
    pub fn summary(&self) -> String {
        format!(
            "BVH: {} nodes, depth {}, {:.2} MB, built in {:.1} ms{}",
            self.nodes,
            self.depth,
            self.bytes as f64 / 1e6,
            self.build_ms,
            if self.rebuilt { " this frame" } else { " (kept)" }
        )
    }
}
