//! The exact reference: a CPU ray tracer (through Embree, or obvhs in a build without the
//! `embree` feature: `accel.rs`) with the renderer's camera, pixel sample positions, shading
//! model (`render::shading`, the Rust mirror of `shading.wgsl`),
//! textures (the same mip chains, trilinear, sRGB decoded before filtering), alpha test and
//! two-sided surfaces — the offline ground truth the paper compares against (§4.4).
//!
//! Where the GPU picks a mip level from screen-space derivatives, primary hits here use ray
//! differentials (the rays through the next pixel right and down, met with the hit triangle's
//! plane); reflected hits use the cone of the pixel carried along the path. Alpha-tested
//! surfaces are skipped by re-casting the ray past the rejected hit (bounded), which is what an
//! Embree filter callback would do, without a callback.

pub mod accel;

use crate::color::{encode_srgb8, srgb_to_linear};
use crate::render::ggx::{is_glossy, sample_lobe};
use crate::render::shading::{
    diffuse_albedo, mirror_blend, reflection_weight, shade_surface, surface_reflectance, surface_roughness,
};
use crate::render::trace::{ReflectionRay, origin_offset};
use crate::scene::{Camera, Scene, Texture, View};
use accel::{Accel, with_accel};
use anyhow::{Result, bail};
use glam::{Vec2, Vec3, Vec4};
use rayon::prelude::*;
use std::sync::OnceLock;

/// The largest image side the reference renders (the renderer's is the adapter's texture limit,
/// 16384 on most).
pub const MAX_SIDE: u32 = 16384;
/// The most samples per pixel (a 64×64 grid).
pub const MAX_SPP: u32 = 4096;

#[derive(Clone, Copy, Debug)]
pub struct ReferenceSettings {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel, each a path that draws its own directions from glTF surfaces' lobes
    /// (Monte Carlo); through the pixel's centre, as the rasterizer samples it, or with
    /// `antialias` on a regular grid inside the pixel (the next square number of them).
    pub spp: u32,
    pub antialias: bool,
    /// Reflection bounces (the paper: 1).
    pub bounces: u32,
}

/// How a surface looks at a hit (`shading.rs`): the lights' diffuse colour, what it mirrors
/// (`surface_reflectance`) and its roughness.
struct Look {
    albedo: Vec3,
    reflectance: Vec4,
    roughness: f32,
}

/// Uniform numbers in [0, 1) for the lobes' samples: a generator seeded per pixel sample
/// (independent of the renderer's sequence, so that the reference is not its twin).
struct Random {
    rng: fastrand::Rng,
    /// Whether a number was drawn (else the path was deterministic).
    drawn: bool,
}

impl Random {
    fn new(key: u64) -> Random {
        Random {
            rng: fastrand::Rng::with_seed(key),
            drawn: false,
        }
    }

    fn next(&mut self) -> f32 {
        self.drawn = true;
        self.rng.f32()
    }
}

/// A resolved ray hit.
struct SurfaceHit {
    t: f32,
    triangle: u32,
    p: Vec3,
    /// Shading normal, turned towards the incoming ray (two-sided surfaces).
    n: Vec3,
    /// Geometric normal, same side.
    ng: Vec3,
    uv: Vec2,
    material: usize,
}

/// The scene flattened for lookups by triangle id (the accelerator's triangle ids, same order).
struct Flat<'s> {
    scene: &'s Scene,
    /// Per triangle: its three vertex indices into `positions`/`normals`/`uvs`, its material.
    triangles: Vec<([u32; 3], u32)>,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
}

impl<'s> Flat<'s> {
    fn new(scene: &'s Scene) -> Flat<'s> {
        let mut f = Flat {
            scene,
            triangles: Vec::new(),
            positions: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
        };
        for mesh in &scene.meshes {
            let base = f.positions.len() as u32;
            f.positions.extend(&mesh.positions);
            f.normals.extend(&mesh.normals);
            f.uvs.extend(&mesh.uvs);
            for (t, &m) in mesh.triangles.iter().zip(&mesh.triangle_materials) {
                f.triangles.push((t.map(|i| i + base), m));
            }
        }
        f
    }

    /// Each triangle's vertex indices, by triangle id.
    fn indices(&self) -> Vec<[u32; 3]> {
        self.triangles.iter().map(|(t, _)| *t).collect()
    }

    fn corners(&self, triangle: u32) -> [Vec3; 3] {
        self.triangles[triangle as usize].0.map(|i| self.positions[i as usize])
    }

    /// Texture coordinates at the point of the triangle's plane with barycentrics from `p`.
    fn uv_at(&self, triangle: u32, p: Vec3) -> Vec2 {
        let [w0, w1, w2] = barycentric(self.corners(triangle), p);
        let [a, b, c] = self.triangles[triangle as usize].0.map(|i| self.uvs[i as usize]);
        a * w0 + b * w1 + c * w2
    }

    /// Texels per world unit of the triangle's diffuse texture (for cone footprints).
    fn texel_density(&self, triangle: u32, texture: &Texture) -> f32 {
        let [a, b, c] = self.corners(triangle);
        let [ua, ub, uc] = self.triangles[triangle as usize].0.map(|i| self.uvs[i as usize]);
        let world = (b - a).cross(c - a).length();
        let uv = (ub - ua).perp_dot(uc - ua).abs() * texture.width() as f32 * texture.height() as f32;
        if world > 0.0 { (uv / world).sqrt() } else { 0.0 }
    }
}

/// Barycentric coordinates of `p` (projected onto the triangle's plane).
fn barycentric([a, b, c]: [Vec3; 3], p: Vec3) -> [f32; 3] {
    let (e1, e2, q) = (b - a, c - a, p - a);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (q1, q2) = (q.dot(e1), q.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if det.abs() < 1e-30 {
        return [1.0, 0.0, 0.0];
    }
    let u = (d22 * q1 - d12 * q2) / det;
    let v = (d11 * q2 - d12 * q1) / det;
    [1.0 - u - v, u, v]
}

fn srgb_lut() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|v| srgb_to_linear(v as f32 / 255.0)))
}

/// Trilinear sample (repeat addressing, texel centres at +½), linear RGB and alpha.
pub fn sample_texture(t: &Texture, uv: Vec2, lod: f32) -> Vec4 {
    let last = (t.levels.len() - 1) as f32;
    let lod = lod.clamp(0.0, last);
    let l0 = lod.floor();
    let f = lod - l0;
    let a = bilinear(t, l0 as usize, uv);
    if f <= 0.0 {
        a
    } else {
        a.lerp(bilinear(t, (l0 as usize + 1).min(last as usize), uv), f)
    }
}

fn bilinear(t: &Texture, level: usize, uv: Vec2) -> Vec4 {
    let m = &t.levels[level];
    let (w, h) = (m.width as i64, m.height as i64);
    let x = uv.x * w as f32 - 0.5;
    let y = uv.y * h as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let lut = srgb_lut();
    let texel = |xi: i64, yi: i64| {
        let i = ((yi.rem_euclid(h) * w + xi.rem_euclid(w)) * 4) as usize;
        let p = &m.rgba[i..i + 4];
        let c = |v: u8| if t.srgb { lut[v as usize] } else { v as f32 / 255.0 };
        Vec4::new(c(p[0]), c(p[1]), c(p[2]), p[3] as f32 / 255.0)
    };
    let (x0, y0) = (x0 as i64, y0 as i64);
    let top = texel(x0, y0).lerp(texel(x0 + 1, y0), fx);
    let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), fx);
    top.lerp(bottom, fy)
}

/// The nearest hit of o + t·d past `t_min`, re-cast past triangle `skip`.
fn closest_hit(accel: &dyn Accel, o: Vec3, d: Vec3, t_min: f32, skip: u32) -> Option<accel::Hit> {
    let mut t_start = t_min;
    for _ in 0..ALPHA_RECASTS {
        let hit = accel.first_hit(o, d, t_start)?;
        if hit.triangle != skip {
            return Some(hit);
        }
        t_start = hit.t * (1.0 + 1e-6) + 1e-7;
    }
    None
}

/// The CPU ray tracer ([`accel::ENGINE`]) on a renderer's rays (the peers table): how long the
/// intersections alone took.
#[derive(Clone, Debug, Default, serde::Serialize, PartialEq)]
pub struct RayTraceStats {
    pub rays: u64,
    pub hits: u64,
    /// Building the BVH (Embree's commit, or obvhs's build), ms.
    pub build_ms: f64,
    /// Tracing the rays (closest hit, no shading), ms.
    pub trace_ms: f64,
    pub mrays_per_s: f64,
    pub threads: usize,
}

/// A ray's nearest hit: the triangle id and the distance.
pub type RayHit = (u32, f32);

/// Traces `rays` through `scene` (posed at the time the rays were made) on every core:
/// closest hits only, no alpha test and no shading, timed apart from building. Returns each
/// ray's hit (triangle id, distance) and the timings.
pub fn trace_rays(scene: &Scene, rays: &[ReflectionRay]) -> Result<(Vec<Option<RayHit>>, RayTraceStats)> {
    let flat = Flat::new(scene);
    let ((hits, trace_ms), build_ms) = with_accel(&flat.positions, &flat.indices(), |accel| {
        let start = std::time::Instant::now();
        let hits: Vec<Option<(u32, f32)>> = rays
            .par_iter()
            .with_min_len(256)
            .map(|r| closest_hit(accel, r.origin, r.direction, r.t_min, r.skip).map(|h| (h.triangle, h.t)))
            .collect();
        (hits, start.elapsed().as_secs_f64() * 1e3)
    })?;
    let stats = RayTraceStats {
        rays: rays.len() as u64,
        hits: hits.iter().flatten().count() as u64,
        build_ms,
        trace_ms,
        mrays_per_s: rays.len() as f64 / (trace_ms * 1e3).max(1e-9),
        threads: rayon::current_num_threads(),
    };
    Ok((hits, stats))
}

/// Renders `view` of `scene` (8-bit sRGB); `progress` shows a bar on the terminal.
pub fn render(scene: &Scene, view: &View, s: &ReferenceSettings, progress: bool) -> Result<image::RgbImage> {
    let linear = render_linear(scene, view, s, progress)?;
    let bytes: Vec<u8> = linear.into_iter().flat_map(encode_srgb8).collect();
    Ok(image::RgbImage::from_raw(s.width, s.height, bytes).expect("pixels of the image's size"))
}

/// Renders `view` of `scene` in linear RGB, row by row (for OpenEXR).
pub fn render_linear(scene: &Scene, view: &View, s: &ReferenceSettings, progress: bool) -> Result<Vec<Vec3>> {
    if s.width == 0 || s.height == 0 || s.spp == 0 {
        bail!("the image size and the samples per pixel must be positive");
    }
    // Bounded work: the GPU's largest image, and a sample grid of at most 64×64 per pixel.
    if s.width > MAX_SIDE || s.height > MAX_SIDE || s.spp > MAX_SPP {
        bail!(
            "{}×{} at {} spp is beyond the reference's bounds ({MAX_SIDE} pixels a side, {MAX_SPP} spp)",
            s.width,
            s.height,
            s.spp
        );
    }
    let flat = Flat::new(scene);
    let (image, _) = with_accel(&flat.positions, &flat.indices(), |accel| {
        trace_image(&flat, accel, view, s, progress)
    })?;
    Ok(image)
}

fn trace_image(flat: &Flat, accel: &dyn Accel, view: &View, s: &ReferenceSettings, progress: bool) -> Vec<Vec3> {
    let scene = flat.scene;
    let camera = Camera::new(view, s.width, s.height, scene.bounds());
    let epsilon = origin_offset(&scene.bounds());
    let pixel_angle = camera.pixel_angle();
    let tracer = Tracer {
        flat,
        accel,
        epsilon,
        pixel_angle,
    };
    let k = (s.spp as f32).sqrt().ceil() as u32;
    let samples = if s.antialias { k * k } else { s.spp };
    let bar = if progress {
        indicatif::ProgressBar::new(s.height as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("reference {bar:40} {pos}/{len} rows, {elapsed} (eta {eta})")
            .expect("valid template"),
    );
    let rows: Vec<Vec<Vec3>> = (0..s.height)
        .into_par_iter()
        .map(|y| {
            let mut row = Vec::with_capacity(s.width as usize);
            for x in 0..s.width {
                let mut sum = Vec3::ZERO;
                for sample in 0..samples {
                    // Offsets from the pixel centre: a regular k×k grid, or the centre itself.
                    let (dx, dy) = if s.antialias {
                        let (i, j) = (sample % k, sample / k);
                        ((i as f32 + 0.5) / k as f32 - 0.5, (j as f32 + 0.5) / k as f32 - 0.5)
                    } else {
                        (0.0, 0.0)
                    };
                    let key = (y as u64 * s.width as u64 + x as u64) * samples as u64 + sample as u64;
                    let mut random = Random::new(key);
                    sum += tracer.pixel(&camera, x as f32 + dx, y as f32 + dy, s.bounces, &mut random);
                    if !s.antialias && !random.drawn {
                        // A path that drew no lobe direction is the same every time.
                        sum *= samples as f32 / (sample + 1) as f32;
                        break;
                    }
                }
                row.push(sum / samples as f32);
            }
            bar.inc(1);
            row
        })
        .collect();
    bar.finish_and_clear();
    rows.concat()
}

struct Tracer<'a> {
    flat: &'a Flat<'a>,
    accel: &'a dyn Accel,
    epsilon: f32,
    pixel_angle: f32,
}

/// How a texture is filtered at a hit: a mip level from the footprint.
enum Footprint {
    /// Primary rays: the rays through the next pixel right and down (ray differentials).
    Differentials { dx: (Vec3, Vec3), dy: (Vec3, Vec3) },
    /// Secondary rays: the pixel's cone, this wide (world units) at the hit.
    Cone(f32),
}

const ALPHA_RECASTS: u32 = 64;

impl Tracer<'_> {
    /// Linear colour of the sample at (x, y) (pixel units, centres at +½); `random` draws the
    /// glossy lobes' directions.
    fn pixel(&self, camera: &Camera, x: f32, y: f32, bounces: u32, random: &mut Random) -> Vec3 {
        let d = camera.ray_direction(x, y);
        let diff = Footprint::Differentials {
            dx: (camera.eye, camera.ray_direction(x + 1.0, y)),
            dy: (camera.eye, camera.ray_direction(x, y + 1.0)),
        };
        let scene = self.flat.scene;
        let Some(hit) = self.intersect(camera.eye, d, &diff, 0.0, u32::MAX) else {
            return scene.background;
        };
        let m = &scene.materials[hit.material];
        let look = self.look(&hit, &diff);
        let direct = shade_surface(
            scene,
            hit.p,
            hit.n,
            -d,
            look.albedo,
            m,
            look.reflectance,
            look.roughness,
        );
        if look.reflectance.w <= 0.0 || bounces == 0 {
            return direct;
        }
        let (out, weight) = self.reflect_at(d, &hit, &look, random);
        if weight == Vec3::ZERO {
            return direct;
        }
        let lobe_roughness = if m.fresnel && is_glossy(look.roughness) {
            look.roughness
        } else {
            0.0
        };
        let reflected = self.reflection(hit.p, out, &hit, (hit.t, lobe_roughness), bounces, random);
        if m.fresnel {
            direct + weight * reflected
        } else {
            mirror_blend(direct, reflected, weight)
        }
    }

    /// The direction a ray `d` goes on in after `hit`, and its share of what it brings back: the
    /// mirror direction by `reflection_weight`, or at a glossy glTF surface one drawn from the
    /// GGX lobe's visible normals with its estimator weight (`ggx::sample_lobe`). Lobes no
    /// wider than the narrowest (`ggx::is_glossy`) are mirrors here too: that is the model.
    fn reflect_at(&self, d: Vec3, hit: &SurfaceHit, look: &Look, random: &mut Random) -> (Vec3, Vec3) {
        let m = &self.flat.scene.materials[hit.material];
        if m.fresnel && is_glossy(look.roughness) {
            let u = Vec2::new(random.next(), random.next());
            return sample_lobe(hit.n, -d, look.reflectance.truncate(), look.roughness, u);
        }
        (
            d.reflect(hit.n),
            reflection_weight(look.reflectance, m.fresnel, hit.n.dot(-d)),
        )
    }

    /// What the ray leaving `from` at `origin` along `d` brings back, following up to `bounces`
    /// reflections: `travelled` so far, drawn from a lobe of `path_roughness` (0: a mirror's).
    /// As the renderer (`trace.wgsl`'s `trace_path`), a hit reached through a glossy lobe shades
    /// its highlights at least that rough (path regularization).
    fn reflection(
        &self,
        mut origin: Vec3,
        mut d: Vec3,
        from: &SurfaceHit,
        (mut travelled, mut path_roughness): (f32, f32),
        bounces: u32,
        random: &mut Random,
    ) -> Vec3 {
        let scene = self.flat.scene;
        let (mut ng, mut skip) = (from.ng, from.triangle);
        // The share of the pixel's reflection that reaches this bounce (the caller weighs the first).
        let (mut colour, mut weight) = (Vec3::ZERO, Vec3::ONE);
        for bounce in 0..bounces {
            let o = origin + ng * self.epsilon * if ng.dot(d) >= 0.0 { 1.0 } else { -1.0 };
            // The cone is evaluated at the candidate hit, so alpha tests filter as shading does.
            let Some(hit) = self.intersect_cone(o, d, travelled, skip) else {
                colour += weight * scene.background;
                break;
            };
            travelled += hit.t;
            let m = &scene.materials[hit.material];
            let look = self.look(&hit, &Footprint::Cone(travelled * self.pixel_angle));
            let highlights = look.roughness.max(path_roughness);
            let c = shade_surface(scene, hit.p, hit.n, -d, look.albedo, m, look.reflectance, highlights);
            if bounce + 1 == bounces || look.reflectance.w <= 0.0 {
                colour += weight * c;
                break;
            }
            let (out, w) = self.reflect_at(d, &hit, &look, random);
            if m.fresnel && is_glossy(look.roughness) {
                path_roughness = path_roughness.max(look.roughness);
            }
            // The paper's blend leaves the direct light what the mirror does not take; glTF's
            // model adds the reflection.
            let direct_share = if m.fresnel { 1.0 } else { 1.0 - w.max_element() };
            colour += weight * direct_share * c;
            weight *= w;
            if weight == Vec3::ZERO {
                break;
            }
            (origin, d, ng, skip) = (hit.p, out, hit.ng, hit.triangle);
        }
        colour
    }

    fn intersect_cone(&self, o: Vec3, d: Vec3, travelled: f32, skip: u32) -> Option<SurfaceHit> {
        // The cone's width depends on the hit distance: take it from a first, unfiltered hit.
        let probe = self.cast(o, d, 0.0, skip)?;
        self.intersect(
            o,
            d,
            &Footprint::Cone((travelled + probe.t) * self.pixel_angle),
            0.0,
            skip,
        )
    }

    /// The first hit past `tnear` that passes its alpha test and is not `skip`.
    fn intersect(&self, o: Vec3, d: Vec3, footprint: &Footprint, tnear: f32, skip: u32) -> Option<SurfaceHit> {
        let mut t0 = tnear;
        for _ in 0..ALPHA_RECASTS {
            let hit = self.cast(o, d, t0, skip)?;
            let m = &self.flat.scene.materials[hit.material];
            if m.alpha_cutoff <= 0.0 || self.alpha(&hit, footprint) >= m.alpha_cutoff {
                return Some(hit);
            }
            t0 = hit.t * (1.0 + 1e-6) + 1e-7;
        }
        None
    }

    /// The closest hit past `t0`, re-cast past triangle `skip`.
    fn cast(&self, o: Vec3, d: Vec3, t0: f32, skip: u32) -> Option<SurfaceHit> {
        let h = closest_hit(self.accel, o, d, t0, skip)?;
        Some(self.resolve(h.triangle, h.u, h.v, o + d * h.t, h.t, d))
    }

    fn resolve(&self, triangle: u32, u: f32, v: f32, p: Vec3, t: f32, d: Vec3) -> SurfaceHit {
        let f = self.flat;
        let (idx, material) = f.triangles[triangle as usize];
        let w = [1.0 - u - v, u, v];
        let [na, nb, nc] = idx.map(|i| f.normals[i as usize]);
        let [ua, ub, uc] = idx.map(|i| f.uvs[i as usize]);
        let [a, b, c] = f.corners(triangle);
        let mut ng = (b - a).cross(c - a).normalize_or(Vec3::Y);
        let mut n = (na * w[0] + nb * w[1] + nc * w[2]).normalize_or(ng);
        // Two-sided, as the G-buffer: the back of a surface turns its normals to the viewer.
        if ng.dot(d) > 0.0 {
            ng = -ng;
            n = -n;
        }
        SurfaceHit {
            t,
            triangle,
            p,
            n,
            ng,
            uv: ua * w[0] + ub * w[1] + uc * w[2],
            material: material as usize,
        }
    }

    /// The mip level of `texture` at `hit` for `footprint`: log2 of the larger derivative
    /// length in texels, as the GPU computes it.
    fn lod(&self, hit: &SurfaceHit, texture: &Texture, footprint: &Footprint) -> f32 {
        let rho = match footprint {
            Footprint::Differentials { dx, dy } => {
                let plane_uv = |(o, d): &(Vec3, Vec3)| {
                    let denom = d.dot(hit.ng);
                    if denom.abs() < 1e-12 {
                        return None;
                    }
                    let t = (hit.p - *o).dot(hit.ng) / denom;
                    Some(self.flat.uv_at(hit.triangle, *o + *d * t))
                };
                let size = Vec2::new(texture.width() as f32, texture.height() as f32);
                match (plane_uv(dx), plane_uv(dy)) {
                    (Some(ux), Some(uy)) => ((ux - hit.uv) * size).length().max(((uy - hit.uv) * size).length()),
                    _ => f32::INFINITY,
                }
            }
            Footprint::Cone(width) => width * self.flat.texel_density(hit.triangle, texture),
        };
        if rho > 0.0 { rho.log2() } else { 0.0 }
    }

    /// How the surface at `hit` looks: its diffuse and reflectance textures filtered for
    /// `footprint`, through the shading model's functions.
    fn look(&self, hit: &SurfaceHit, footprint: &Footprint) -> Look {
        let scene = self.flat.scene;
        let m = &scene.materials[hit.material];
        let sample = |t: usize| {
            let texture = &scene.textures[t];
            sample_texture(texture, hit.uv, self.lod(hit, texture, footprint)).truncate()
        };
        let base = m.diffuse_texture.map_or(m.diffuse, |t| m.diffuse * sample(t));
        let factors = m.reflectance_texture.map_or(Vec3::ONE, sample);
        Look {
            albedo: diffuse_albedo(m, base, factors),
            reflectance: surface_reflectance(m, base, factors),
            roughness: surface_roughness(m, factors),
        }
    }

    fn alpha(&self, hit: &SurfaceHit, footprint: &Footprint) -> f32 {
        let scene = self.flat.scene;
        let m = &scene.materials[hit.material];
        let (texture, channel) = match (m.alpha_texture, m.diffuse_texture) {
            (Some(t), _) => (t, 0),
            (None, Some(t)) => (t, 3),
            (None, None) => return 1.0,
        };
        let texture = &scene.textures[texture];
        sample_texture(texture, hit.uv, self.lod(hit, texture, footprint))[channel]
    }
}
