//! The built-in scenes: triangle counts, views and lights, and Sponza when it is present.

mod common;
use srrt::scene::{self, teapot};
use std::path::Path;

#[test]
fn teapot_at_16_per_patch_has_16256_triangles() {
    let mesh = teapot::teapot("t", 0, 16);
    assert_eq!(mesh.triangles.len(), 32 * 2 * 16 * 16 - 8 * 16);
    assert_eq!(mesh.triangles.len(), 16_256);
    // Y up, standing on y = 0, as tall as the patches' z extent (3.15).
    let (lo, hi) = mesh
        .positions
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p.y), hi.max(p.y)));
    assert!(lo.abs() < 1e-5 && (hi - 3.15).abs() < 1e-5, "y range {lo}..{hi}");
    assert!(
        mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4),
        "unit normals, also at the poles"
    );
    let s = scene::load("teapot").unwrap();
    assert_eq!(
        s.meshes.iter().find(|m| m.name == "teapot").unwrap().triangles.len(),
        16_256
    );
    assert_eq!(
        s.report.degenerate_triangles, 0,
        "the tessellator leaves out the pole triangles itself"
    );
}

#[test]
fn embedded_teapot_patches_equal_the_shared_file() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/utah-teapot/teapot_newell.bpt");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return common::skip(format!("{} is not here", path.display()));
    };
    let mut words = text.split_whitespace().map(|w| w.parse::<f32>().unwrap());
    let count = words.next().unwrap() as usize;
    assert_eq!(count, teapot::TEAPOT_PATCHES.len());
    for patch in &teapot::TEAPOT_PATCHES {
        assert_eq!((words.next(), words.next()), (Some(3.0), Some(3.0)), "bicubic");
        for point in patch {
            for &c in point {
                assert_eq!(words.next(), Some(c));
            }
        }
    }
}

#[test]
fn sphere_and_teapot_have_lights_views_and_mirrors() {
    for name in ["sphere", "teapot"] {
        let s = scene::load(name).unwrap();
        assert_eq!(s.name, name);
        assert!(s.lights.len() >= 2, "{name}: lights");
        assert!(
            s.view(Some("default")).is_ok() && s.view(Some("wide")).is_ok(),
            "{name}: views"
        );
        assert!(
            s.materials.iter().any(|m| m.reflectivity > 0.0),
            "{name}: something reflective"
        );
        assert!(
            s.textures.iter().any(|t| t.name.contains("checker")),
            "{name}: the checkered floor"
        );
    }
    let sphere = scene::load("sphere").unwrap();
    assert!(
        sphere.triangle_count() > 100_000,
        "the paper's sphere is ~100k triangles"
    );
}

#[test]
fn sponza_loads_with_its_degenerate_triangles_counted() {
    let Some(dir) = common::sponza_dir() else { return };
    let s = scene::load("sponza").unwrap();
    // The file has 262,267 triangles; 422 of them have exactly zero area (an exact f64 test).
    assert_eq!(s.triangle_count() + s.report.degenerate_triangles, 262_267);
    assert_eq!(s.report.degenerate_triangles, 422);
    assert_eq!(s.materials.len(), 25);
    assert!(s.report.missing_textures.is_empty(), "{:?}", s.report.missing_textures);
    let floor = &s.materials[s.material_index("floor").unwrap()];
    assert!(floor.reflectivity > 0.0, "the paper makes the floor reflective");
    let masked: Vec<&str> = s
        .materials
        .iter()
        .filter(|m| m.alpha_cutoff > 0.0)
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(masked.len(), 3, "leaf, plant and chain are alpha-tested: {masked:?}");
    let explicit = scene::load(&format!("sponza:{}", dir.display())).unwrap();
    assert_eq!(explicit.triangle_count(), s.triangle_count());
}
