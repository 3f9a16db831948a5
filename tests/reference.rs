//! The reference tracer against exact expectations, against the GPU's deferred image, and the
//! method's quality against it.

mod common;
use common::{gpu_frame, reference};
use glam::{Vec3, Vec4};
use image::RgbImage;
use srrt::color::encode_srgb8;
use srrt::render::shading::shade_surface;
use srrt::{Camera, Scenario};
use std::path::Path;

/// The reflectance and roughness arguments of `shade_surface`, which the paper's plain blend
/// (every material here) does not read.
const PLAIN: Vec4 = Vec4::ZERO;

/// The analytic mirror: every pixel's colour computed on the CPU from the geometry.
#[test]
fn reference_renders_the_analytic_mirror_exactly() {
    let scene = common::scene_from_toml(&common::mirror(), Path::new("."));
    let (w, h) = (120, 90);
    let img = reference(&scene, w, h);
    let camera = Camera::new(scene.view(None).unwrap(), w, h, scene.bounds());
    let red = &scene.materials[scene.material_index("red").unwrap()];
    let mirror = &scene.materials[scene.material_index("mirror").unwrap()];
    let mut checked = 0;
    for y in 0..h {
        for x in 0..w {
            let d = camera.ray_direction(x as f32, y as f32);
            let probe = |dx: f32, dy: f32| {
                common::raycast(&scene, camera.eye, camera.ray_direction(x as f32 + dx, y as f32 + dy))
                    .map(|h| h.triangle_id / 2)
            };
            let here = probe(0.0, 0.0);
            if [(-0.3, 0.0), (0.3, 0.0), (0.0, -0.3), (0.0, 0.3)]
                .iter()
                .any(|&(a, b)| probe(a, b) != here)
            {
                continue; // an edge
            }
            let expected = match common::raycast(&scene, camera.eye, d) {
                None => scene.background,
                Some(hit) if hit.triangle_id >= 2 => {
                    let p = hit.position.as_vec3();
                    shade_surface(&scene, p, Vec3::Z, -d, red.diffuse, red, PLAIN, 0.0)
                }
                Some(hit) => {
                    let p = hit.position.as_vec3();
                    let direct = shade_surface(&scene, p, Vec3::Y, -d, mirror.diffuse, mirror, PLAIN, 0.0);
                    let r = d.reflect(Vec3::Y);
                    let t = (-2.0 - p.z) / r.z;
                    let q = p + r * t;
                    let (inside, outside) = (
                        t > 0.0 && q.x.abs() < 0.98 && (q.y - 1.5).abs() < 0.98,
                        t <= 0.0 || q.x.abs() > 1.02 || (q.y - 1.5).abs() > 1.02,
                    );
                    let reflection = match (inside, outside) {
                        (true, _) => shade_surface(&scene, q, Vec3::Z, -r, red.diffuse, red, PLAIN, 0.0),
                        (_, true) => scene.background,
                        _ => continue,
                    };
                    (1.0 - mirror.reflectivity) * direct + mirror.reflectivity * reflection
                }
            };
            let want = encode_srgb8(expected);
            let got = img.get_pixel(x, y).0;
            assert!(
                (0..3).all(|c| (got[c] as i32 - want[c] as i32).abs() <= 1),
                "({x},{y}): {got:?} vs {want:?}"
            );
            checked += 1;
        }
    }
    assert!(checked > 8000, "{checked}");
}

/// Pixels whose 3×3 neighbourhood is one smooth surface of one material: no silhouette, no
/// step off the centre's tangent plane (rasterizers snap vertices to a sub-pixel grid, so a pixel next to an edge may
/// go to either side).
fn interior_mask(g: &srrt::GBufferReadback) -> image::GrayImage {
    let (w, h) = (g.width as i64, g.height as i64);
    image::GrayImage::from_fn(g.width, g.height, |x, y| {
        let at = |x: i64, y: i64| g.position_id[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
        let c = at(x as i64, y as i64);
        let eye_dist = Vec3::from_slice(&g.ray_origin_power[(y as i64 * w + x as i64) as usize][..3])
            .distance(Vec3::from_slice(&c[..3]));
        let normal = Vec3::from_slice(&g.normal_material[(y as i64 * w + x as i64) as usize][..3]);
        let smooth = (-1..=1).all(|dy| {
            (-1..=1).all(|dx| {
                let n = at(x as i64 + dx, y as i64 + dy);
                let i = ((y as i64 + dy).clamp(0, h - 1) * w + (x as i64 + dx).clamp(0, w - 1)) as usize;
                let same_material = g.normal_material[i][3] == g.normal_material[(y as i64 * w + x as i64) as usize][3];
                (n[3] < 0.0) == (c[3] < 0.0)
                    && (c[3] < 0.0
                        || (same_material
                            && normal.dot(Vec3::from_slice(&n[..3]) - Vec3::from_slice(&c[..3])).abs()
                                < 0.004 * eye_dist))
            })
        });
        image::Luma([if smooth { 255 } else { 0 }])
    })
}

/// With reflectivity forced to 0 the reference and the GPU's deferred image agree away from
/// silhouettes (textures, mip levels, alpha test, two-sided shading, the shading model).
fn check_deferred_agrees(name: &str) {
    let mut scene = match srrt::scene::load(name) {
        Ok(s) => s,
        Err(e) if name == "sponza" => return common::skip(e),
        Err(e) => panic!("{e}"),
    };
    for m in &mut scene.materials {
        m.reflectivity = 0.0;
    }
    let gpu = common::gpu();
    let size = (640, 360);
    let (gpu_img, g) = gpu_frame(&gpu, &scene, Scenario::None, size);
    let ref_img = reference(&scene, size.0, size.1);
    let mask = interior_mask(&g);
    let (c, _) = srrt::metrics::compare(&ref_img, &gpu_img, Some(&mask)).unwrap();
    eprintln!("{name}, reflectivity 0, interior pixels: {c}");
    assert!(
        c.pixels > (size.0 * size.1) as u64 / 3,
        "{name}: most pixels are interior"
    );
    assert!(c.perceptible_percent <= 0.1, "{name}: {c}");
}

#[test]
fn reference_equals_deferred_without_reflections_sphere() {
    check_deferred_agrees("sphere");
}

#[test]
fn reference_equals_deferred_without_reflections_teapot() {
    check_deferred_agrees("teapot");
}

#[test]
fn reference_equals_deferred_without_reflections_sponza() {
    check_deferred_agrees("sponza");
}

/// The method against the ground truth: selective at 480×270 differs perceptibly in at most
/// 0.55% of the pixels (the paper's figure for Sponza), while a trace that saw nothing (every
/// reflection the background) differs in far more — so this test can fail.
fn check_quality(name: &str) {
    let scene = srrt::scene::load(name).unwrap();
    let gpu = common::gpu();
    let size = (480, 270);
    let (selective, g) = gpu_frame(&gpu, &scene, Scenario::Selective, size);
    let ref_img = reference(&scene, size.0, size.1);
    let (c, _) = srrt::metrics::compare(&ref_img, &selective, None).unwrap();
    let blind = RgbImage::from_fn(size.0, size.1, |x, y| {
        let i = (y * size.0 + x) as usize;
        let [px, py, pz, id] = g.position_id[i];
        if id < 0.0 {
            return image::Rgb(encode_srgb8(scene.background));
        }
        let p = Vec3::new(px, py, pz);
        let [nx, ny, nz, m] = g.normal_material[i];
        let [dr, dg, db, r] = g.diffuse_reflectivity[i];
        let eye = Vec3::from_slice(&g.ray_origin_power[i][..3]);
        let material = &scene.materials[m as usize];
        let direct = shade_surface(
            &scene,
            p,
            Vec3::new(nx, ny, nz),
            (eye - p).normalize(),
            Vec3::new(dr, dg, db),
            material,
            PLAIN,
            0.0,
        );
        image::Rgb(encode_srgb8(if r > 0.0 {
            (1.0 - r) * direct + r * scene.background
        } else {
            direct
        }))
    });
    let (b, _) = srrt::metrics::compare(&ref_img, &blind, None).unwrap();
    eprintln!("{name}: selective vs reference: {c}\nbackground-only reflections vs reference: {b}");
    assert!(c.perceptible_percent <= 0.55, "{name}: {c}");
    assert!(
        b.perceptible_percent > 5.0 * 0.55,
        "{name}: a blind trace must fail this test: {b}"
    );
}

#[test]
fn selective_is_close_to_the_reference_sphere() {
    check_quality("sphere");
}

#[test]
fn selective_is_close_to_the_reference_teapot() {
    check_quality("teapot");
}

/// A checkered wall seen in a mirror floor: the reflection samples the wall's texture at the
/// exact hit, with the pixel cone's mip level, from a ray that starts on the floor — so the
/// reflected checker edges fall where the reference puts them. (Colours taken from the A-buffer
/// fragment, or a ray started a texel above the floor, differ perceptibly in ~10–20% of the
/// reflection.)
#[test]
fn textured_reflections_match_the_reference() {
    let checker = r#"
[[object]]
shape = "quad"
material = "checker"
scale = [6.0, 1.0, 3.0]
rotate = [90.0, 0.0, 0.0]
translate = [0.0, 1.5, -3.0]
[material.checker]
diffuse = [1.0, 1.0, 1.0]
checker = { colors = [[0.9, 0.2, 0.1], [0.1, 0.3, 0.9]], tiles = 24 }
"#;
    let toml = [
        common::snippet::MIRROR_FLOOR,
        checker,
        &common::snippet::mirror_material(0.2, 0.9),
        &common::snippet::view("default", [0.0, 1.0, 3.0], [0.0, -0.3, -3.0], 50.0),
    ]
    .concat();
    let scene = common::scene_from_toml(&toml, std::path::Path::new("."));
    let gpu = common::gpu();
    let size = (640, 360);
    let (selective, g) = gpu_frame(&gpu, &scene, Scenario::Selective, size);
    let reflective = g.diffuse_reflectivity.iter().filter(|p| p[3] > 0.0).count();
    assert!(
        reflective > 640 * 360 / 4,
        "the mirror fills the lower part of the view"
    );
    let (c, _) = srrt::metrics::compare(&reference(&scene, size.0, size.1), &selective, None).unwrap();
    eprintln!("checker in a mirror: selective vs reference: {c}");
    assert!(c.perceptible_percent <= 0.1, "{c}");
}

/// The portable tracer (obvhs) answers as Embree does: the same nearest triangle, distance and
/// barycentrics for rays from random points in random directions through the sphere and teapot
/// scenes (a build without the `embree` feature traces the reference through it).
#[cfg(any(feature = "embree", feature = "embree4"))]
#[test]
fn obvhs_finds_the_hits_embree_finds() {
    use srrt::reference::accel::{Hit, with_accel, with_obvhs};
    for name in ["sphere", "teapot"] {
        let scene = srrt::scene::load(name).unwrap();
        let (mut positions, mut triangles) = (Vec::new(), Vec::new());
        for mesh in &scene.meshes {
            let base = positions.len() as u32;
            positions.extend(&mesh.positions);
            triangles.extend(mesh.triangles.iter().map(|t| t.map(|i| i + base)));
        }
        let b = scene.bounds();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let rays: Vec<(Vec3, Vec3)> = (0..20_000)
            .map(|_| {
                let o = b.min + (b.max - b.min) * Vec3::new(next(), next(), next());
                let d = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize_or(Vec3::Y);
                (o, d)
            })
            .collect();
        let trace = |accel: &dyn srrt::reference::accel::Accel| -> Vec<Option<Hit>> {
            rays.iter().map(|&(o, d)| accel.first_hit(o, d, 0.0)).collect()
        };
        let (embree, _) = with_accel(&positions, &triangles, trace).unwrap();
        let (obvhs, _) = with_obvhs(&positions, &triangles, trace);
        let tolerance = b.diagonal() * 1e-5;
        let mut differ = 0;
        for (e, o) in embree.iter().zip(&obvhs) {
            match (e, o) {
                (None, None) => {}
                (Some(e), Some(o)) if e.triangle == o.triangle => {
                    assert!((e.t - o.t).abs() <= tolerance, "{name}: {e:?} vs {o:?}");
                    assert!(
                        (e.u - o.u).abs() < 1e-3 && (e.v - o.v).abs() < 1e-3,
                        "{name}: {e:?} vs {o:?}"
                    );
                }
                // A ray through a shared edge or vertex may meet either triangle, at one distance.
                (Some(e), Some(o)) if (e.t - o.t).abs() <= tolerance => differ += 1,
                _ => panic!("{name}: Embree {e:?}, obvhs {o:?}"),
            }
        }
        let hits = embree.iter().flatten().count();
        eprintln!(
            "{name}: {hits} of {} rays hit; {differ} met a neighbour on a shared edge",
            rays.len()
        );
        assert!(hits > rays.len() / 2, "{name}: most rays hit something");
        assert!(
            differ <= rays.len() / 1000,
            "{name}: {differ} rays met another triangle"
        );
    }
}
