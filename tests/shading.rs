//! The deferred image against the Rust mirror of the shading model (`shading.rs`), evaluated on
//! the CPU from the read-back G-buffer: WGSL and Rust must agree within 1/255 after sRGB — the
//! paper's model (sphere, teapot) and glTF's with its GGX highlights (glossy).

mod common;
use glam::Vec3;
use srrt::color::encode_srgb8;
use srrt::render::shading::shade_surface;
use srrt::{Camera, Renderer, Scenario};

fn check_scene(name: &str, view: Option<&str>) {
    let gpu = common::gpu();
    let scene = srrt::scene::load(name).unwrap();
    let view = scene.view(view).unwrap();
    let (w, h) = (240, 135);
    let camera = Camera::new(view, w, h, scene.bounds());
    let mut renderer = Renderer::new(&gpu, &scene, w, h).unwrap();
    let stats = renderer.render(&camera, &view.name, Scenario::None).unwrap();
    let g = renderer.read_gbuffer().unwrap();
    let image = renderer.read_output().unwrap();

    let (mut surfaces, mut reflective, mut worst) = (0u64, 0u64, 0i32);
    for (i, px) in image.pixels().enumerate() {
        let [x, y, z, id] = g.position_id[i];
        let expected = if id < 0.0 {
            encode_srgb8(scene.background)
        } else {
            let [nx, ny, nz, material] = g.normal_material[i];
            let [dr, dg, db, refl] = g.diffuse_reflectivity[i];
            let [r0, g0, b0, roughness] = g.reflectance[i];
            let p = Vec3::new(x, y, z);
            let to_eye = (camera.eye - p).normalize();
            let m = &scene.materials[material as usize];
            surfaces += 1;
            reflective += (refl > 0.0) as u64;
            encode_srgb8(shade_surface(
                &scene,
                p,
                Vec3::new(nx, ny, nz),
                to_eye,
                Vec3::new(dr, dg, db),
                m,
                Vec3::new(r0, g0, b0).extend(refl),
                roughness,
            ))
        };
        for (c, &want) in expected.iter().enumerate() {
            let d = (px.0[c] as i32 - want as i32).abs();
            worst = worst.max(d);
            assert!(d <= 1, "{name}: pixel {i} channel {c}: GPU {} vs CPU {want}", px.0[c]);
        }
        assert_eq!(px.0[3], 255);
    }
    assert!(
        surfaces > (w * h) as u64 / 2,
        "{name}: the view should be mostly geometry"
    );
    assert_eq!(stats.reflective_pixels, reflective, "{name}: reflective pixel count");
    assert!(reflective > 0, "{name}: the default view must show reflective pixels");
    eprintln!("{name}: {surfaces} surface pixels, {reflective} reflective, worst difference {worst}/255");
}

#[test]
fn deferred_shading_equals_cpu_model_sphere() {
    check_scene("sphere", None);
}

#[test]
fn deferred_shading_equals_cpu_model_teapot() {
    check_scene("teapot", None);
}

#[test]
fn deferred_shading_equals_cpu_model_glossy() {
    check_scene("glossy", None);
}
