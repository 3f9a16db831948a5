//! Fidelity against the exact reference where the method used to lose it: primary shading far
//! off and at grazing angles (depth precision, mip levels), thin cut-out geometry seen in a
//! mirror (alpha tests), and thin solid columns of tiny facets (conservative rasterization).

mod common;
use common::{gpu_frame, reference};
use image::{GrayImage, Luma, Rgba, RgbaImage};
use srrt::Scenario;
use std::path::Path;

/// A finely checkered wall at a grazing angle, a far wall 30 m off with a plate 2 cm in front
/// of it (Sponza's far wall has its shields and lion as close): the G-buffer's primary shading
/// equals the reference's within 0.05% of the pixels. With standard depth the plate and the
/// far wall fought over 0.18% of the pixels.
#[test]
fn primary_shading_matches_the_reference_far_off_and_at_grazing_angles() {
    let toml = r#"
[[object]]
shape = "quad"
material = "far"
scale = [40.0, 1.0, 6.0]
rotate = [90.0, 0.0, 0.0]
translate = [0.0, 3.0, -30.0]
[[object]]
shape = "quad"
material = "side"
scale = [3.0, 1.0, 60.0]
rotate = [0.0, 0.0, 90.0]
translate = [-3.0, 3.0, -10.0]
[[object]]
shape = "quad"
material = "plate"
scale = [4.0, 1.0, 2.0]
rotate = [90.0, 0.0, 0.0]
translate = [0.0, 3.0, -29.98]
[material.far]
checker = { colors = [[0.9, 0.8, 0.1], [0.1, 0.3, 0.9]], tiles = 64 }
[material.side]
checker = { colors = [[0.9, 0.2, 0.1], [0.9, 0.9, 0.9]], tiles = 128 }
[material.plate]
diffuse = [0.2, 0.8, 0.2]
[[view]]
name = "default"
eye = [0.0, 2.0, 10.0]
target = [-1.0, 2.5, -30.0]
fov = 40.0
"#;
    let scene = common::scene_from_toml(toml, Path::new("."));
    let gpu = common::gpu();
    let size = (640, 360);
    let (deferred, g) = gpu_frame(&gpu, &scene, Scenario::None, size);
    let plate = scene.materials.iter().position(|m| m.name == "plate").unwrap() as f32;
    let plate_pixels = g.normal_material.iter().filter(|p| p[3] == plate).count();
    assert!(plate_pixels > 1000, "the plate is in view: {plate_pixels} pixels");
    let (c, _) = srrt::metrics::compare(&reference(&scene, size.0, size.1), &deferred, None).unwrap();
    eprintln!("grazing and far-off walls, no reflections: deferred vs reference: {c}");
    assert!(c.perceptible_percent <= 0.05, "{c}");
}

/// A cut-out chain (links in a texture's alpha, cutoff ½) hanging over a mirror floor: its
/// reflection matches the reference within 0.1% of the reflective pixels. The A-buffers keep
/// a fragment by the alpha at one point of its texel; before the trace tested alpha again at
/// its hit, the reflected links had gaps and holes filled (0.13%).
#[test]
fn a_cut_out_chain_in_a_mirror_has_no_gaps() {
    let dir = tempfile::tempdir().unwrap();
    chain_texture().save(dir.path().join("chain.png")).unwrap();
    let chains = r#"
[[object]]
shape = "quad"
material = "chain"
scale = [0.3, 1.0, 1.2]
rotate = [90.0, 0.0, 0.0]
translate = [-0.6, 1.2, -1.0]
[[object]]
shape = "quad"
material = "chain"
scale = [0.2, 1.0, 1.2]
rotate = [90.0, 30.0, 0.0]
translate = [0.5, 1.2, -1.5]
[material.chain]
texture = "chain.png"
alpha_cutoff = 0.5
"#;
    let toml = on_a_mirror(chains);
    let scene = common::scene_from_toml(&toml, dir.path());
    let gpu = common::gpu();
    let size = (640, 360);
    let (selective, g) = gpu_frame(&gpu, &scene, Scenario::Selective, size);
    let reference = reference(&scene, size.0, size.1);
    let mask = reflective_mask(&g);
    // The links seen in the mirror: the reference's reflective pixels of the chain's gold.
    let gold = reference
        .enumerate_pixels()
        .filter(|(x, y, p)| mask.get_pixel(*x, *y)[0] > 0 && p[0] > p[2] + 40)
        .count();
    assert!(gold > 300, "the chain is seen in the mirror: {gold} pixels");
    let (c, _) = srrt::metrics::compare(&reference, &selective, Some(&mask)).unwrap();
    eprintln!("cut-out chain in a mirror: selective vs reference, reflective pixels: {c}");
    assert!(c.perceptible_percent <= 0.1, "{c}");
}

/// Three thin ellipsoids of tiny facets (1 mm wide, an A-buffer texel 7.8 mm) on a mirror: their
/// reflections have no gaps against the reference, and every facet has A-buffer entries. Before
/// conservative rasterization computed its corners relative to the corner and let acute ones
/// reach 64 texels, 13% of the facets had none and 0.11% of the reflective pixels differed.
#[test]
fn thin_solid_columns_in_a_mirror_have_no_gaps() {
    let dir = tempfile::tempdir().unwrap();
    let column = |radius: f32, x: f32, z: f32| {
        format!(
            "[[object]]\nshape = \"sphere\"\nmaterial = \"column\"\nsubdivisions = 128\n\
             scale = [{radius}, 1.2, {radius}]\ntranslate = [{x}, 1.2, {z}]\n"
        )
    };
    let columns = [
        column(0.04, -0.8, -1.0),
        column(0.025, 0.0, -1.5),
        column(0.06, 0.7, -0.8),
    ];
    let toml = on_a_mirror(&format!(
        "{}\n[material.column]\ndiffuse = [0.9, 0.6, 0.2]\n",
        columns.concat()
    ));
    let scene = common::scene_from_toml(&toml, dir.path());
    let gpu = common::gpu();
    let size = (640, 360);
    let settings = srrt::RenderSettings {
        abuffer: 1024,
        ..srrt::RenderSettings::new(size.0, size.1)
    };
    let mut r = srrt::Renderer::with_settings(&gpu, &scene, settings).unwrap();
    let view = scene.view(None).unwrap();
    let camera = srrt::Camera::new(view, size.0, size.1, scene.bounds());
    r.render(&camera, &view.name, Scenario::Selective).unwrap();
    // Every facet is stored: conservative rasterization gives each triangle at least the texel
    // its projection lies in, whatever its shape.
    let lists = r.last_representation().unwrap().abuffers.read_back(&gpu).unwrap();
    let mut stored = vec![false; scene.triangle_count()];
    for texel in 0..lists.offsets.len() - 1 {
        for e in lists.list(texel) {
            stored[e.triangle_id as usize] = true;
        }
    }
    let unstored = stored.iter().filter(|&&s| !s).count();
    assert_eq!(
        unstored,
        0,
        "{unstored} of {} triangles have no A-buffer entry",
        stored.len()
    );
    let selective = image::DynamicImage::ImageRgba8(r.read_output().unwrap()).to_rgb8();
    let g = r.read_gbuffer().unwrap();
    let mask = reflective_mask(&g);
    let reference = reference(&scene, size.0, size.1);
    let (c, _) = srrt::metrics::compare(&reference, &selective, Some(&mask)).unwrap();
    eprintln!("thin columns in a mirror: selective vs reference, reflective pixels: {c}");
    assert!(c.perceptible_percent <= 0.1, "{c}");
}

/// A scene file: `objects` (and their materials) standing on a 0.9 mirror, a blue wall far
/// behind, seen from above the mirror at a slant.
fn on_a_mirror(objects: &str) -> String {
    let wall = r#"
[[object]]
shape = "cube"
material = "wall"
scale = [8.0, 3.0, 0.1]
translate = [0.0, 3.0, -8.0]
[material.wall]
diffuse = [0.3, 0.4, 0.8]
"#;
    [
        common::snippet::MIRROR_FLOOR,
        wall,
        &common::snippet::mirror_material(0.2, 0.9),
        &common::snippet::view("default", [0.0, 1.2, 3.5], [0.0, -0.2, -2.0], 50.0),
        objects,
    ]
    .concat()
}

/// White where the G-buffer's pixel is reflective (the ones `selective` traces).
fn reflective_mask(g: &srrt::GBufferReadback) -> GrayImage {
    GrayImage::from_fn(g.width, g.height, |x, y| {
        let reflective = g.diffuse_reflectivity[(y * g.width + x) as usize][3] > 0.0;
        Luma([if reflective { 255 } else { 0 }])
    })
}

/// 128² links: rings (flattened every other one) opaque in alpha, the rest transparent.
fn chain_texture() -> RgbaImage {
    RgbaImage::from_fn(128, 128, |x, y| {
        let (dx, dy) = (x as f32 - 64.0, (y % 32) as f32 - 16.0);
        let squash = if (y / 32) % 2 == 1 { 2.0 } else { 1.0 };
        let r = ((dx * squash).powi(2) + dy * dy).sqrt();
        Rgba([200, 170, 60, if (14.0..=22.0).contains(&r) { 255 } else { 0 }])
    })
}
