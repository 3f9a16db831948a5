//! The G-buffer against a brute-force CPU ray cast of the same camera, at pixel centres.

mod common;
use glam::Vec3;
use srrt::{Camera, Renderer, Scenario};
use std::path::Path;

const SCENE: &str = r#"
background = [0.0, 0.0, 0.0]
[[object]]
name = "wall"
shape = "quad"
material = "wall"
scale = [4.0, 1.0, 4.0]
rotate = [90.0, 0.0, 0.0]
translate = [0.0, 0.0, -2.0]
[[object]]
name = "box"
shape = "cube"
material = "box"
translate = [0.5, 0.2, 0.0]
[material.wall]
diffuse = [0.5, 0.25, 0.125]
[material.box]
diffuse = [0.75, 0.5, 0.25]
reflectivity = 0.5
[[light]]
position = [0.0, 0.0, 5.0]
range = 10.0
[[view]]
name = "front"
eye = [1.4, 1.6, 4.0]
target = [0.0, 0.0, 0.0]
fov = 50.0
"#;

#[test]
fn gbuffer_matches_cpu_ray_cast_at_pixel_centres() {
    let gpu = common::gpu();
    let scene = common::scene_from_toml(SCENE, Path::new("."));
    let view = scene.view(Some("front")).unwrap();
    let (w, h) = (96, 64);
    let camera = Camera::new(view, w, h, scene.bounds());
    let mut renderer = Renderer::new(&gpu, &scene, w, h).unwrap();
    renderer.render(&camera, "front", Scenario::None).unwrap();
    let g = renderer.read_gbuffer().unwrap();

    let (mut checked, mut background, mut faces) = (0, 0, std::collections::BTreeSet::new());
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let dir = camera.ray_direction(x as f32, y as f32);
            let hit = common::raycast(&scene, camera.eye, dir);
            // Within a fifth of a pixel of an edge or silhouette the rasterizer's sub-pixel
            // snapping may decide either way: check only pixels whose neighbourhood is stable.
            let probe = |dx: f32, dy: f32| {
                common::raycast(&scene, camera.eye, camera.ray_direction(x as f32 + dx, y as f32 + dy))
                    .map(|h| h.triangle_id)
            };
            let id_here = hit.as_ref().map(|h| h.triangle_id);
            let stable = [(-0.2, 0.0), (0.2, 0.0), (0.0, -0.2), (0.0, 0.2)]
                .iter()
                .all(|&(dx, dy)| probe(dx, dy) == id_here);
            if !stable {
                continue;
            }
            let [px, py, pz, id] = g.position_id[i];
            match hit {
                None => {
                    assert_eq!(id, -1.0, "pixel ({x},{y}) should be empty");
                    background += 1;
                }
                Some(hit) => {
                    if hit.gap_to_next < 1e-3 {
                        continue; // a depth tie
                    }
                    assert_eq!(id, hit.triangle_id as f32, "triangle id at ({x},{y})");
                    let p = Vec3::new(px, py, pz);
                    // Measured in pixels on the surface. lavapipe snaps vertices to a sub-pixel grid
                    // and interpolates in single precision: we see up to 0.07 px; a half-pixel
                    // convention error would be 0.5.
                    let footprint = hit.t as f32 * 2.0 * (view.fov_y_deg.to_radians() * 0.5).tan() / h as f32;
                    let cos = hit.geometric_normal.normalize().dot(dir.as_dvec3()).abs() as f32;
                    let err_px = (p - hit.position.as_vec3()).length() * cos / footprint;
                    assert!(
                        err_px < 0.15,
                        "position at ({x},{y}): {p} vs {} ({err_px} px)",
                        hit.position
                    );
                    let mut n = hit.normal.normalize().as_vec3();
                    if hit.geometric_normal.dot(dir.as_dvec3()) > 0.0 {
                        n = -n;
                    }
                    let [nx, ny, nz, material] = g.normal_material[i];
                    let gn = Vec3::new(nx, ny, nz);
                    assert!((gn - n).abs().max_element() < 1e-6, "normal at ({x},{y}): {gn} vs {n}");
                    assert_eq!(material, hit.material as f32, "material id at ({x},{y})");
                    let m = &scene.materials[hit.material as usize];
                    let [dr, dg, db, refl] = g.diffuse_reflectivity[i];
                    assert_eq!(Vec3::new(dr, dg, db), m.diffuse, "diffuse at ({x},{y})");
                    assert_eq!(refl, m.reflectivity);
                    assert_eq!(g.ray_origin_power[i], [camera.eye.x, camera.eye.y, camera.eye.z, 1.0]);
                    faces.insert(hit.triangle_id / 2);
                    checked += 1;
                }
            }
        }
    }
    // The view sees the wall and three faces of the box, and some background.
    assert!(checked > 1500, "only {checked} pixels checked");
    assert!(faces.len() >= 4, "saw faces {faces:?}");
    assert!(background > 0);
}

/// An alpha-masked quad (left half masked out) seen from behind: the alpha test cuts exactly
/// the masked half, and the back face gets the normal turned towards the viewer.
#[test]
fn alpha_test_and_two_sided_normals() {
    let dir = tempfile::tempdir().unwrap();
    // Mask texels B B W W: bilinear filtering crosses 0.5 at u = 0.5 (and at the wrap, u = 0).
    let mut mask = image::RgbaImage::new(4, 1);
    for (x, _, p) in mask.enumerate_pixels_mut() {
        *p = image::Rgba(if x < 2 { [0, 0, 0, 255] } else { [255, 255, 255, 255] });
    }
    mask.save(dir.path().join("mask.png")).unwrap();
    std::fs::write(
        dir.path().join("q.mtl"),
        "newmtl leaf\nKd 0.5 0.5 0.5\nmap_d mask.png\n",
    )
    .unwrap();
    // A quad in z = 0 facing +z, u along x.
    std::fs::write(
        dir.path().join("q.obj"),
        "mtllib q.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
         usemtl leaf\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
    )
    .unwrap();
    let toml = "[[object]]\nmesh = \"q.obj\"\n[[view]]\nname = \"back\"\neye = [0.0, 0.0, -3.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 60.0\n";
    let scene = common::scene_from_toml(toml, dir.path());
    let view = scene.view(Some("back")).unwrap();
    let (w, h) = (64, 64);
    let camera = Camera::new(view, w, h, scene.bounds());
    let gpu = common::gpu();
    let mut renderer = Renderer::new(&gpu, &scene, w, h).unwrap();
    renderer.render(&camera, "back", Scenario::None).unwrap();
    let g = renderer.read_gbuffer().unwrap();
    let (mut kept, mut cut) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let Some(hit) = common::raycast(&scene, camera.eye, camera.ray_direction(x as f32, y as f32)) else {
                continue;
            };
            let u = (hit.position.x + 1.0) / 2.0;
            let i = (y * w + x) as usize;
            let id = g.position_id[i][3];
            if (0.05..0.45).contains(&u) {
                assert_eq!(id, -1.0, "u = {u:.2} is masked out at ({x},{y})");
                cut += 1;
            } else if (0.55..0.95).contains(&u) {
                assert!(id >= 0.0, "u = {u:.2} is kept at ({x},{y})");
                assert_eq!(
                    &g.normal_material[i][..3],
                    &[0.0, 0.0, -1.0],
                    "back face normal faces the eye"
                );
                kept += 1;
            }
        }
    }
    assert!(kept > 300 && cut > 300, "kept {kept}, cut {cut}");
}
