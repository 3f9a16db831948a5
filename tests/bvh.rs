//! The peer scenario `bvh` (a BVH built on the CPU by obvhs, traversed on the GPU) and Embree on
//! the same rays: the tree holds every triangle once inside its boxes, its hits are Embree's on
//! the renderer's own reflection rays (which start on a surface), and its images are the
//! reference's — also after the scene has moved.

mod common;
use glam::{DVec3, Vec3};
use image::RgbImage;
use srrt::reference::{ReferenceSettings, render};
use srrt::render::trace::bvh::{BvhGeometry, FlatBvh};
use srrt::scene::Scene;
use srrt::{Camera, RenderSettings, Renderer, Scenario};

const SIZE: (u32, u32) = (480, 270);

fn reference(scene: &Scene, t: f32) -> RgbImage {
    let s = ReferenceSettings {
        width: SIZE.0,
        height: SIZE.1,
        spp: 1,
        antialias: false,
        bounces: 1,
    };
    let posed = scene.at(t);
    render(&posed, posed.view(None).unwrap(), &s, false).unwrap()
}

fn renderer<'g>(gpu: &'g srrt::Gpu, scene: &Scene) -> Renderer<'g> {
    Renderer::with_settings(gpu, scene, RenderSettings::new(SIZE.0, SIZE.1)).unwrap()
}

/// Renders `scenario` at `t` seconds; returns the image and the frame's statistics.
fn frame(r: &mut Renderer, scene: &Scene, scenario: Scenario, t: f32) -> (RgbImage, srrt::FrameStats) {
    let view = scene.view(None).unwrap();
    r.set_time(t);
    let camera = Camera::new(&view.at(t), SIZE.0, SIZE.1, scene.bounds_at(t));
    let stats = r.render(&camera, &view.name, scenario).unwrap();
    (
        image::DynamicImage::ImageRgba8(r.read_output().unwrap()).to_rgb8(),
        stats,
    )
}

/// Every triangle in exactly one leaf, and every box holds its subtree's triangles.
#[test]
fn the_flattened_tree_holds_every_triangle_once_inside_its_boxes() {
    let scene = srrt::scene::load("teapot").unwrap();
    let flat = BvhGeometry::new(&scene).build(0.0);
    let mut seen = vec![0u32; scene.triangle_count()];
    for &id in &flat.triangles {
        seen[id as usize] += 1;
    }
    assert!(seen.iter().all(|&n| n == 1), "each triangle once");
    let corners: Vec<[Vec3; 3]> = scene
        .triangles()
        .map(|t| t.mesh.triangles[t.local].map(|i| t.mesh.positions[i as usize]))
        .collect();
    // Walk every child slot: its box must hold its triangles (leaf) or its node's boxes.
    let inside =
        |min: [f32; 3], max: [f32; 3], p: Vec3| p.cmpge(Vec3::from(min)).all() && p.cmple(Vec3::from(max)).all();
    let mut reached = vec![false; flat.nodes.len()];
    reached[0] = true;
    for (i, n) in flat.nodes.iter().enumerate() {
        assert!(reached[i], "node {i} is some node's child");
        for (min, max, first, count) in [
            (n.a_min, n.a_max, n.a_first, n.a_count),
            (n.b_min, n.b_max, n.b_first, n.b_count),
        ] {
            if count > 0 {
                for &id in &flat.triangles[first as usize..(first + count) as usize] {
                    assert!(corners[id as usize].iter().all(|&p| inside(min, max, p)));
                }
            } else {
                let c = &flat.nodes[first as usize];
                assert!(first as usize > i, "children after parents (breadth first)");
                reached[first as usize] = true;
                for (child_min, child_max) in [(c.a_min, c.a_max), (c.b_min, c.b_max)] {
                    assert!(inside(min, max, Vec3::from(child_min)) && inside(min, max, Vec3::from(child_max)));
                }
            }
        }
    }
    assert!(
        flat.depth <= srrt::render::trace::bvh::MAX_DEPTH,
        "depth {}",
        flat.depth
    );
}

/// The ray o + t·d met with triangle `id` exactly (f64), if it is.
fn exact_hit(corners: &[[Vec3; 3]], id: u32, o: Vec3, d: Vec3, t_min: f32) -> Option<f32> {
    let [a, b, c] = corners[id as usize].map(|p| p.as_dvec3());
    let (o, d): (DVec3, DVec3) = (o.as_dvec3(), d.as_dvec3());
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-20 {
        return None;
    }
    let s = o - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > t_min as f64).then_some(t as f32)
}

/// The crate's tree, walked as the GPU walks it, finds Embree's hits for the renderer's own
/// reflection rays — rays that start a hair off a surface, the case a BVH crate can get wrong.
/// Where the two disagree on the triangle, they agree on the distance (a shared edge).
fn check_hits_agree_with_embree(name: &str) {
    let scene = srrt::scene::load(name).unwrap();
    let gpu = common::gpu();
    let mut r = renderer(&gpu, &scene);
    frame(&mut r, &scene, Scenario::None, 0.0);
    let rays = r.reflection_rays().unwrap();
    assert!(rays.len() > 1000, "{name}: {} rays", rays.len());
    let (embree, stats) = srrt::reference::trace_rays(&scene, &rays).unwrap();
    assert_eq!(stats.rays, rays.len() as u64);
    let flat: FlatBvh = BvhGeometry::new(&scene).build(0.0);
    let corners: Vec<[Vec3; 3]> = scene
        .triangles()
        .map(|t| t.mesh.triangles[t.local].map(|i| t.mesh.positions[i as usize]))
        .collect();
    let (mut hits, mut same) = (0, 0);
    for (ray, expected) in rays.iter().zip(&embree) {
        let ours = flat.closest(ray.origin, ray.direction, ray.skip, |id| {
            exact_hit(&corners, id, ray.origin, ray.direction, ray.t_min)
        });
        match (ours, expected) {
            (None, None) => {}
            (Some((a, ta)), Some((b, tb))) => {
                hits += 1;
                if a == *b {
                    same += 1;
                } else {
                    assert!(
                        (ta - tb).abs() <= 1e-4 * tb.max(1.0),
                        "{name}: {ray:?}: ours {a} at {ta}, Embree {b} at {tb}"
                    );
                }
            }
            _ => panic!("{name}: {ray:?}: ours {ours:?}, Embree {expected:?}"),
        }
    }
    eprintln!("{name}: {} rays, {hits} hits, {same} on the same triangle", rays.len());
    assert!(hits > 100, "{name}: rays that hit something");
    assert!(same as f64 >= 0.99 * hits as f64, "{name}: {same} of {hits}");
}

#[test]
fn bvh_hits_are_embree_s_on_the_reflection_rays_sphere() {
    check_hits_agree_with_embree("sphere");
}

#[test]
fn bvh_hits_are_embree_s_on_the_reflection_rays_teapot() {
    check_hits_agree_with_embree("teapot");
}

/// The GPU trace through the BVH is an exact tracer: against the reference only texture
/// filtering could differ (≤ 0.05% perceptible pixels). Selective hits the same surfaces on
/// the reflective pixels (≤ 0.1% of them perceptibly different: its texels' edges).
fn check_bvh_image(name: &str) {
    let scene = srrt::scene::load(name).unwrap();
    let gpu = common::gpu();
    let mut r = renderer(&gpu, &scene);
    let (bvh, stats) = frame(&mut r, &scene, Scenario::Bvh, 0.0);
    assert!(stats.bvh.rebuilt && stats.bvh.nodes > 0 && stats.bvh.bytes >= stats.bvh.nodes * 64);
    assert_eq!(
        stats.traced_pixels, stats.reflective_pixels,
        "bvh traces the reflective pixels"
    );
    assert!(stats.trace.nodes_visited > stats.traced_pixels);
    let mask = r.read_gbuffer().unwrap().reflective_mask();
    let (c, _) = srrt::metrics::compare(&reference(&scene, 0.0), &bvh, None).unwrap();
    eprintln!("{name}: bvh vs reference: {c}");
    assert!(c.perceptible_percent <= 0.05, "{name}: {c}");
    let (selective, _) = frame(&mut r, &scene, Scenario::Selective, 0.0);
    let (s, _) = srrt::metrics::compare(&bvh, &selective, Some(&mask)).unwrap();
    eprintln!("{name}: selective vs bvh on the reflective pixels: {s}");
    assert!(s.perceptible_percent <= 0.1, "{name}: {s}");
    // The tree is kept for a static scene: the next frame builds nothing.
    let (again, stats) = frame(&mut r, &scene, Scenario::Bvh, 0.0);
    assert!(!stats.bvh.rebuilt && stats.timings_ms.get("bvh_build").is_none());
    assert_eq!(again, bvh);
}

#[test]
fn bvh_matches_the_reference_sphere() {
    check_bvh_image("sphere");
}

#[test]
fn bvh_matches_the_reference_teapot() {
    check_bvh_image("teapot");
}

/// After the moon has moved, the BVH follows it: the frame at t matches the reference posed at
/// t, where the frame of t = 0 does not (its reflection of the moon is elsewhere).
#[test]
fn the_bvh_follows_the_moving_objects() {
    let scene = srrt::scene::load("sphere-animated").unwrap();
    let gpu = common::gpu();
    let mut r = renderer(&gpu, &scene);
    let (at_0, first) = frame(&mut r, &scene, Scenario::Bvh, 0.0);
    let t = 2.0;
    let (at_t, moved) = frame(&mut r, &scene, Scenario::Bvh, t);
    assert!(first.bvh.rebuilt && moved.bvh.rebuilt, "rebuilt when the scene moves");
    assert!(moved.timings_ms.get("bvh_build").is_some());
    let expected = reference(&scene, t);
    let (c, _) = srrt::metrics::compare(&expected, &at_t, None).unwrap();
    let (stale, _) = srrt::metrics::compare(&expected, &at_0, None).unwrap();
    eprintln!("bvh at t = {t}: {c}; the frame of t = 0 against it: {stale}");
    assert!(c.perceptible_percent <= 0.05, "{c}");
    assert!(
        stale.perceptible_percent > 10.0 * c.perceptible_percent.max(0.01),
        "{stale}"
    );
}
