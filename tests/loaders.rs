//! Scene loaders: OBJ + MTL with textures, glTF, scene TOML, and every kind of bad input.

mod common;
use glam::{Vec2, Vec3};
use srrt::scene;
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn write_png(dir: &Path, name: &str, w: u32, h: u32, rgba: [u8; 4]) {
    let img = image::RgbaImage::from_pixel(w, h, image::Rgba(rgba));
    img.save(dir.join(name)).unwrap();
}

fn obj_fixture(dir: &Path) -> std::path::PathBuf {
    write_png(dir, "tex.png", 4, 4, [255, 0, 0, 255]);
    write_png(dir, "mask.png", 4, 4, [128, 128, 128, 255]);
    write(dir, "model.mtl", common::MTL);
    write(dir, "model.obj", common::OBJ)
}

fn error_of(result: anyhow::Result<scene::Scene>) -> String {
    match result {
        Ok(_) => panic!("expected an error"),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn obj_with_mtl_and_textures() {
    let dir = tempfile::tempdir().unwrap();
    let path = obj_fixture(dir.path());
    let s = scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(s.triangle_count(), 3, "a quad (two triangles) and a triangle");
    let painted = &s.materials[s.material_index("painted").unwrap()];
    let plain = &s.materials[s.material_index("plain").unwrap()];
    let tex = &s.textures[painted.diffuse_texture.expect("diffuse texture loaded")];
    assert_eq!(
        (tex.width(), tex.height(), tex.levels.len()),
        (4, 4, 3),
        "4×4 with mips 2×2 and 1×1"
    );
    assert!(tex.srgb);
    assert_eq!(
        &tex.levels[2].rgba,
        &[255, 0, 0, 255],
        "a uniform texture stays uniform down the chain"
    );
    let mask = &s.textures[painted.alpha_texture.expect("alpha mask loaded")];
    assert!(!mask.srgb);
    assert_eq!(painted.alpha_cutoff, 0.5);
    assert_eq!(painted.specular, Vec3::splat(0.5));
    assert_eq!(painted.shininess, 20.0);
    assert_eq!(plain.diffuse, Vec3::new(0.2, 0.4, 0.6));
    assert_eq!(plain.reflectivity, 0.3);
    assert_eq!(plain.diffuse_texture, None);
    // OBJ's v is bottom-up: vt (0, 0) is the image's bottom-left, uv (0, 1).
    let square = s.meshes.iter().find(|m| m.name == "square").unwrap();
    let corner = square.positions.iter().position(|p| *p == Vec3::ZERO).unwrap();
    assert_eq!(square.uvs[corner], Vec2::new(0.0, 1.0));
    assert!(s.report.missing_textures.is_empty());
    assert_eq!(s.views.len(), 1, "a framing view is made for meshes without one");
    assert_eq!(s.lights.len(), 1, "a default light is made for meshes without one");
}

#[test]
fn gltf_with_transform_material_and_camera() {
    let dir = tempfile::tempdir().unwrap();
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    std::fs::write(dir.path().join("tri.bin"), bytemuck::cast_slice(&positions)).unwrap();
    let gltf = r#"{
      "asset": {"version": "2.0"},
      "scene": 0,
      "scenes": [{"nodes": [0, 1]}],
      "nodes": [
        {"mesh": 0, "translation": [10.0, 0.0, 0.0]},
        {"camera": 0, "translation": [0.0, 0.0, 5.0], "name": "cam"}
      ],
      "cameras": [{"type": "perspective", "name": "cam", "perspective": {"yfov": 0.8, "znear": 0.1}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
      "materials": [{"name": "chrome", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 1.0], "metallicFactor": 0.75, "roughnessFactor": 0.0}}],
      "buffers": [{"uri": "tri.bin", "byteLength": 36}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                     "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}]
    }"#;
    let path = write(dir.path(), "tri.gltf", gltf);
    let s = scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(s.triangle_count(), 1);
    let mesh = &s.meshes[0];
    assert_eq!(mesh.positions[1], Vec3::new(11.0, 0.0, 0.0), "node translation applied");
    assert!(
        mesh.normals.iter().all(|n| n.z.abs() == 1.0),
        "missing normals become the face normal"
    );
    let m = &s.materials[s.material_index("chrome").unwrap()];
    // A smooth surface, three quarters metal: at normal incidence it mirrors its base colour's
    // share of the metal and 4% of the rest (a dielectric), rising to all at grazing angles.
    assert!(m.fresnel && m.metallic == 0.75 && m.roughness == 0.0);
    assert!((m.reflectivity - 0.04).abs() < 1e-6, "{}", m.reflectivity);
    let r = srrt::render::shading::surface_reflectance(m, m.diffuse, Vec3::ONE);
    let expected = Vec3::splat(0.25 * 0.04) + 0.75 * m.diffuse;
    assert!((r.truncate() - expected).abs().max_element() < 1e-6, "{r}");
    assert_eq!(r.w, 1.0, "all of it at grazing angles");
    assert_eq!(m.diffuse, Vec3::new(0.5, 0.25, 1.0));
    let cam = s.view(Some("cam")).unwrap();
    assert_eq!(cam.eye, Vec3::new(0.0, 0.0, 5.0));
    assert!((cam.fov_y_deg - 0.8f32.to_degrees()).abs() < 1e-4);
}

#[test]
fn scene_toml_places_meshes_and_overrides_materials() {
    let dir = tempfile::tempdir().unwrap();
    obj_fixture(dir.path());
    let toml = r#"
        name = "placed"
        background = [0.1, 0.2, 0.3]
        [[object]]
        mesh = "model.obj"
        [[object]]
        mesh = "model.obj"
        translate = [5.0, 0.0, 0.0]
        scale = 2.0
        [[object]]
        shape = "sphere"
        material = "ball"
        subdivisions = 4
        [material.plain]
        reflectivity = 0.9
        [material.ball]
        diffuse = [1.0, 0.0, 0.0]
        [[light]]
        position = [0.0, 3.0, 0.0]
        intensity = 2.0
        range = 4.0
        [[view]]
        name = "side"
        eye = [0.0, 0.0, 10.0]
        target = [0.0, 0.0, 0.0]
        fov = 40.0
    "#;
    let path = write(dir.path(), "scene.toml", toml);
    let s = scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(s.name, "placed");
    assert_eq!(s.triangle_count(), 3 + 3 + 8 * (2 * 4 - 2));
    assert_eq!(s.background, Vec3::new(0.1, 0.2, 0.3));
    let plains: Vec<_> = s.materials.iter().filter(|m| m.name == "plain").collect();
    assert_eq!(plains.len(), 2);
    assert!(
        plains.iter().all(|m| m.reflectivity == 0.9),
        "the override reaches every copy"
    );
    assert!(
        s.meshes.iter().any(|m| m.positions.contains(&Vec3::new(7.0, 0.0, 0.0))),
        "translate + scale"
    );
    assert_eq!(s.lights.len(), 1);
    assert_eq!(s.lights[0].intensity, 2.0);
    assert_eq!(s.view(Some("side")).unwrap().fov_y_deg, 40.0);
}

#[test]
fn unreadable_file_is_named() {
    let e = error_of(scene::load("/nonexistent/dir/model.obj"));
    assert!(
        e.contains("/nonexistent/dir/model.obj") && e.contains("cannot read"),
        "{e}"
    );
    let e = error_of(scene::load("/nonexistent/scene.toml"));
    assert!(e.contains("/nonexistent/scene.toml"), "{e}");
}

#[test]
fn malformed_obj_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "bad.obj", "v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n");
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(e.contains("bad.obj:3:") && e.contains("'x'"), "{e}");
    let p = write(dir.path(), "oob.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n");
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(e.contains("oob.obj:4:") && e.contains("vertex 9"), "{e}");
}

#[test]
fn non_finite_vertices_are_an_error() {
    let dir = tempfile::tempdir().unwrap();
    for (name, bad) in [("nan.obj", "nan"), ("inf.obj", "inf")] {
        let p = write(dir.path(), name, &format!("v 0 0 0\nv 1 0 0\nv 1 {bad} 0\nf 1 2 3\n"));
        let e = error_of(scene::load(p.to_str().unwrap()));
        assert!(e.contains(&format!("{name}:3:")) && e.contains("non-finite"), "{e}");
    }
}

#[test]
fn malformed_gltf_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "broken.gltf", "{ \"asset\": ");
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(e.contains("broken.gltf") && e.contains("glTF"), "{e}");
}

/// A primitive naming an accessor the file lacks is refused, naming the file and the index
/// (the `gltf` crate's own validation panicked on it).
#[test]
fn gltf_with_a_missing_accessor_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let gltf = r#"{"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 7}}]}]}"#;
    let p = write(dir.path(), "missing-accessor.gltf", gltf);
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(e.contains("missing-accessor.gltf") && e.contains("accessor 7"), "{e}");
}

#[test]
fn malformed_toml_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "broken.toml", "name = \"x\"\n[[object]\nshape = \"cube\"\n");
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(e.contains("broken.toml") && e.contains("line 2"), "{e}");
    let p = write(
        dir.path(),
        "typo.toml",
        "[[object]]\nshape = \"cube\"\ntranslat = [0.0, 0.0, 0.0]\n",
    );
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(e.contains("typo.toml") && e.contains("translat"), "{e}");
}

#[test]
fn unknown_material_override_is_named() {
    let dir = tempfile::tempdir().unwrap();
    obj_fixture(dir.path());
    let p = write(
        dir.path(),
        "s.toml",
        "[[object]]\nmesh = \"model.obj\"\n[material.marble]\nreflectivity = 1.0\n",
    );
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(
        e.contains("s.toml") && e.contains("marble") && e.contains("painted"),
        "{e}"
    );
    let p = write(
        dir.path(),
        "t.toml",
        "[[object]]\nshape = \"cube\"\nmaterial = \"gold\"\n",
    );
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(e.contains("t.toml") && e.contains("gold"), "{e}");
}

/// A scene file's `metallic` / `roughness` give a material glTF's model (glTF's defaults for the
/// key not given, a dielectric's 4%); with `reflectivity` too they are refused, by file and name.
#[test]
fn scene_toml_metallic_roughness_is_gltfs_model() {
    let dir = tempfile::tempdir().unwrap();
    let toml = "[[object]]\nshape = \"sphere\"\nmaterial = \"steel\"\n[[object]]\nshape = \"cube\"\nmaterial = \"paint\"\n\
                [material.steel]\nroughness = 0.3\n[material.paint]\nmetallic = 0.0\nroughness = 0.6\ndiffuse = [0.2, 0.4, 0.6]\n";
    let p = write(dir.path(), "g.toml", toml);
    let s = scene::load(p.to_str().unwrap()).unwrap();
    let m = |name: &str| s.materials[s.material_index(name).unwrap()].clone();
    let (steel, paint) = (m("steel"), m("paint"));
    assert!(steel.fresnel && paint.fresnel && !steel.plain_blend());
    assert_eq!(
        (steel.metallic, steel.roughness),
        (1.0, 0.3),
        "glTF's metallic 1 where not given"
    );
    assert_eq!((paint.metallic, paint.roughness, paint.reflectivity), (0.0, 0.6, 0.04));
    assert_eq!(paint.diffuse, Vec3::new(0.2, 0.4, 0.6));
    let both =
        "[[object]]\nshape = \"cube\"\nmaterial = \"odd\"\n[material.odd]\nreflectivity = 0.5\nroughness = 0.2\n";
    let e = error_of(scene::load(write(dir.path(), "both.toml", both).to_str().unwrap()));
    assert!(
        e.contains("both.toml") && e.contains("odd") && e.contains("not both"),
        "{e}"
    );
}

#[test]
fn missing_texture_warns_and_falls_back() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.mtl", "newmtl lost\nKd 0.3 0.6 0.9\nmap_Kd nowhere.png\n");
    let p = write(
        dir.path(),
        "m.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl lost\nf 1 2 3\n",
    );
    let s = scene::load(p.to_str().unwrap()).unwrap();
    let m = &s.materials[s.material_index("lost").unwrap()];
    assert_eq!(m.diffuse_texture, None);
    assert_eq!(m.diffuse, Vec3::new(0.3, 0.6, 0.9), "the MTL colour is the fallback");
    assert_eq!(s.report.missing_textures.len(), 1);
    assert!(s.report.missing_textures[0].ends_with("nowhere.png"));
}

#[test]
fn degenerate_triangles_are_skipped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "d.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n",
    );
    let s = scene::load(p.to_str().unwrap()).unwrap();
    assert_eq!(s.triangle_count(), 1);
    assert_eq!(
        s.report.degenerate_triangles, 2,
        "a collinear and a repeated-vertex triangle"
    );
}

#[test]
fn unknown_scene_kinds_are_refused() {
    let e = error_of(scene::load("model.fbx"));
    assert!(e.contains("model.fbx") && e.contains("sphere"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "u.toml", "[[object]]\nshape = \"torus\"\n");
    let e = error_of(scene::load(p.to_str().unwrap()));
    assert!(e.contains("torus"), "{e}");
}

#[test]
fn scene_toml_motions_and_camera_paths() {
    let dir = tempfile::tempdir().unwrap();
    obj_fixture(dir.path());
    let text = r#"
[[object]]
name = "model"
mesh = "model.obj"
translate = [2.0, 0.0, 0.0]

[[object]]
name = "ball"
shape = "sphere"
translate = [0.0, 1.0, 0.0]
[object.motion]
keyframes = [{ time = 0.0 }, { time = 2.0, translate = [4.0, 0.0, 0.0] }]

[[motion]]
object = "model"
orbit = { center = [0.0, 0.0, 0.0], period = 4.0 }

[[view]]
name = "path"
path = [{ time = 0.0, eye = [0.0, 1.0, 5.0], target = [0.0, 0.0, 0.0] },
        { time = 10.0, eye = [10.0, 1.0, 5.0], target = [0.0, 0.0, 0.0] }]
"#;
    let s = scene::load(write(dir.path(), "moving.toml", text).to_str().unwrap()).unwrap();
    assert!(s.is_animated());
    // Both meshes of the OBJ share the orbit, pivoting about the object's centre.
    let model: Vec<_> = s.meshes.iter().filter(|m| m.name != "ball").collect();
    assert_eq!(model.len(), 2);
    assert!(
        model
            .iter()
            .all(|m| m.motion.as_ref().is_some_and(|mo| mo.orbit.is_some()))
    );
    let ball = s.meshes.iter().find(|m| m.name == "ball").unwrap();
    assert!((ball.motion.as_ref().unwrap().pivot - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-3);
    // Frozen at 1 s: the ball halfway along its keys, the model a quarter round the origin.
    let at = s.at(1.0);
    let centre = |name: &str, scene: &scene::Scene| {
        let b = scene::Bounds::union(
            scene
                .meshes
                .iter()
                .filter(|m| (m.name == "ball") == (name == "ball"))
                .map(|m| m.bounds()),
        );
        b.center()
    };
    assert!((centre("ball", &at) - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-3);
    let model_centre = centre("model", &s);
    let moved = centre("model", &at);
    assert!(
        (moved.length() - model_centre.length()).abs() < 1e-3,
        "an orbit keeps the distance"
    );
    assert!((moved - model_centre).length() > 1.0, "and moves it");
    assert!(
        s.bounds_at(1.0).max.x >= at.bounds().max.x - 1e-4,
        "bounds_at holds the moved scene"
    );
    let view = at.view(Some("path")).unwrap();
    assert!((view.eye - Vec3::new(1.0, 1.0, 5.0)).length() < 1e-4 && view.path.is_none());
}

#[test]
fn bad_motions_are_named() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text, wanted) in [
        (
            "nobody.toml",
            "[[object]]\nshape = \"cube\"\n[[motion]]\nobject = \"ghost\"\nspin = { axis = [0, 1, 0], period = 1.0 }\n",
            "ghost",
        ),
        (
            "still.toml",
            "[[object]]\nname = \"c\"\nshape = \"cube\"\n[object.motion]\nspin = { axis = [0, 1, 0], period = 0.0 }\n",
            "period",
        ),
        (
            "twice.toml",
            "[[object]]\nname = \"c\"\nshape = \"cube\"\n[object.motion]\nbob = { offset = [0, 1, 0], period = 1.0 }\n\
             [[motion]]\nobject = \"c\"\nspin = { axis = [0, 1, 0], period = 1.0 }\n",
            "motions",
        ),
        (
            "eyeless.toml",
            "[[object]]\nshape = \"cube\"\n[[view]]\nname = \"v\"\ntarget = [0, 0, 0]\n",
            "eye",
        ),
    ] {
        let e = error_of(scene::load(write(dir.path(), name, text).to_str().unwrap()));
        assert!(e.contains(name) && e.contains(wanted), "{name}: {e}");
    }
}

/// A unit cube (24 vertices: four per face, with normals and UVs) in `box.bin`; returns the
/// glTF's metallic-roughness factors as the model's F0 and roughness: every surface reflects by
/// Fresnel up to all of it at grazing angles, a metal its base colour, a dielectric 4% (or by
/// its index of refraction and specular factors); the roughness is the file's.
#[test]
fn gltf_metallic_roughness_maps_to_f0_and_roughness() {
    let dir = tempfile::tempdir().unwrap();
    let materials = r#"{"name": "box", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.0, 0.0, 1.0]}},
        {"name": "mirror", "pbrMetallicRoughness": {"metallicFactor": 1.0, "roughnessFactor": 0.0}},
        {"name": "glass", "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0}},
        {"name": "brushed", "pbrMetallicRoughness": {"metallicFactor": 1.0, "roughnessFactor": 0.225}},
        {"name": "plastic", "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.5}},
        {"name": "diamond", "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0},
         "extensions": {"KHR_materials_ior": {"ior": 2.4}}},
        {"name": "coated", "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0},
         "extensions": {"KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.0, 2.0, 3.0]}}}"#;
    let extra = r#", "extensionsUsed": ["KHR_materials_ior", "KHR_materials_specular"]"#;
    let s = scene::load(
        common::write_cube_gltf(dir.path(), materials, &[], extra)
            .to_str()
            .unwrap(),
    )
    .unwrap();
    let m = |name: &str| &s.materials[s.material_index(name).unwrap()];
    // What each mirrors at normal incidence (.rgb) and at most (.a).
    let r = |name: &str| srrt::render::shading::surface_reflectance(m(name), m(name).diffuse, Vec3::ONE);
    let dielectric = glam::Vec4::new(0.04, 0.04, 0.04, 1.0);
    let near = |a: glam::Vec4, b: glam::Vec4| (a - b).abs().max_element() < 1e-6;
    assert!(s.materials.iter().filter(|x| x.name != "default").all(|x| x.fresnel));
    assert_eq!(
        r("box"),
        glam::Vec4::new(0.8, 0.0, 0.0, 1.0),
        "the defaults: a rough metal"
    );
    assert_eq!((m("box").metallic, m("box").roughness), (1.0, 1.0));
    assert_eq!(r("mirror"), glam::Vec4::ONE, "a smooth metal of a white base colour");
    assert!(near(r("glass"), dielectric), "a smooth dielectric: 4%");
    assert!(near(r("brushed"), glam::Vec4::ONE) && m("brushed").roughness == 0.225);
    assert!(near(r("plastic"), dielectric) && m("plastic").roughness == 0.5);
    // KHR_materials_ior: ((2.4 − 1)/(2.4 + 1))²; KHR_materials_specular: 0.04 × mean colour 2 × 0.5.
    assert!(
        (m("diamond").reflectivity - (1.4f32 / 3.4).powi(2)).abs() < 1e-6,
        "{}",
        m("diamond").reflectivity
    );
    assert!(
        (m("coated").reflectivity - 0.04).abs() < 1e-6,
        "{}",
        m("coated").reflectivity
    );
}

/// Khronos' `Box` (a red base colour, metallic and roughness at their defaults: a rough metal)
/// renders as a red box — its glossy reflection tinted red — and under the file's own light.
#[test]
fn the_red_box_is_red() {
    let dir = tempfile::tempdir().unwrap();
    let materials = r#"{"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.0, 0.0, 1.0]}}"#;
    let nodes = [
        r#"{"camera": 0, "translation": [0.3, 0.2, 3.0]}"#,
        r#"{"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [1.0, 2.0, 3.0]}"#,
    ];
    let extra = r#", "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
      "extensionsUsed": ["KHR_lights_punctual"],
      "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 20.0}]}}"#;
    let s = scene::load(
        common::write_cube_gltf(dir.path(), materials, &nodes, extra)
            .to_str()
            .unwrap(),
    )
    .unwrap();
    assert_eq!(s.lights.len(), 1, "the file's light, no default one");
    let gpu = common::gpu();
    let mut r = srrt::Renderer::new(&gpu, &s, 96, 64).unwrap();
    let view = s.view(None).unwrap();
    let camera = srrt::Camera::new(view, 96, 64, s.bounds());
    let stats = r.render(&camera, &view.name, srrt::Scenario::Selective).unwrap();
    assert!(
        stats.reflective_pixels > 0 && stats.glossy_pixels == stats.reflective_pixels,
        "every pixel of the box is glossy: {} of {}",
        stats.glossy_pixels,
        stats.reflective_pixels
    );
    let image = r.read_output().unwrap();
    let centre = image.get_pixel(48, 32).0;
    assert!(
        centre[0] > 60 && centre[0] as u32 > 4 * centre[1] as u32 && centre[0] as u32 > 4 * centre[2] as u32,
        "the box's centre is red: {centre:?}"
    );
}

/// `KHR_texture_transform` on the base colour texture (required by the file): offset,
/// rotation and scale baked into the UVs, as the extension's matrix T · R · S.
#[test]
fn gltf_texture_transform_is_baked_into_the_uvs() {
    let dir = tempfile::tempdir().unwrap();
    write_png(dir.path(), "tex.png", 4, 4, [255, 255, 255, 255]);
    let materials = r#"{"name": "atlas", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
        "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.25], "rotation": 1.5707964, "scale": [2.0, 3.0]}}}}}"#;
    let extra = r#", "textures": [{"source": 0}], "images": [{"uri": "tex.png"}],
      "extensionsUsed": ["KHR_texture_transform"], "extensionsRequired": ["KHR_texture_transform"]"#;
    let path = common::write_cube_gltf(dir.path(), materials, &[], extra);
    let (_, raw) = common::write_cube(dir.path());
    let s = scene::load(path.to_str().unwrap()).unwrap();
    let mesh = &s.meshes[0];
    assert_eq!(mesh.uvs.len(), raw.len());
    for (got, uv) in mesh.uvs.iter().zip(&raw) {
        // Scaled (2u, 3v), turned a quarter counter-clockwise (−3v, 2u), moved by the offset.
        let expected = Vec2::new(0.5 - 3.0 * uv.y, 0.25 + 2.0 * uv.x);
        assert!((*got - expected).length() < 1e-5, "{uv} → {got}, expected {expected}");
    }
}

/// `KHR_lights_punctual`: a point light where its node is, with its colour and intensity (the
/// inverse-square falloff past a metre); a directional one far away against its direction.
#[test]
fn gltf_lights_become_the_scene_lights() {
    let dir = tempfile::tempdir().unwrap();
    let materials = r#"{"name": "grey"}"#;
    let nodes = [
        r#"{"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [1.0, 2.0, 3.0]}"#,
        r#"{"extensions": {"KHR_lights_punctual": {"light": 1}}}"#,
    ];
    let extra = r#", "extensionsUsed": ["KHR_lights_punctual"],
      "extensions": {"KHR_lights_punctual": {"lights": [
        {"type": "point", "color": [1.0, 0.5, 0.25], "intensity": 5.0},
        {"type": "directional", "intensity": 3.0}]}}"#;
    let s = scene::load(
        common::write_cube_gltf(dir.path(), materials, &nodes, extra)
            .to_str()
            .unwrap(),
    )
    .unwrap();
    assert_eq!(s.lights.len(), 2);
    let point = &s.lights[0];
    assert_eq!(point.position, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(
        (point.color, point.intensity, point.range),
        (Vec3::new(1.0, 0.5, 0.25), 5.0, 1.0)
    );
    // Shining down −z (the node's default): placed far along +z, lux × 2 halved at the scene.
    let sun = &s.lights[1];
    assert!(
        sun.position.z > 100.0 && sun.position.x.abs() < 1e-3 && sun.position.y.abs() < 1e-3,
        "{sun:?}"
    );
    assert_eq!(sun.intensity, 6.0);
    let at_scene = sun.intensity / (1.0 + (sun.position.length() / sun.range).powi(2));
    assert!((at_scene - 3.0).abs() < 0.01, "{at_scene}");
}

/// A file that requires an extension this renderer does not read is refused, naming it.
#[test]
fn an_unsupported_required_gltf_extension_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let extra =
        r#", "extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"]"#;
    let path = common::write_cube_gltf(dir.path(), r#"{"name": "grey"}"#, &[], extra);
    let e = error_of(scene::load(path.to_str().unwrap()));
    assert!(
        e.contains("box.gltf") && e.contains("KHR_draco_mesh_compression"),
        "{e}"
    );
}
