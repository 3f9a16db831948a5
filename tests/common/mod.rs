//! Helpers shared by the integration tests (each test binary includes this module).
#![allow(dead_code)]

use glam::{DVec3, Vec3};
use srrt::render::representation::abuffer::AbufferLayout;
use srrt::render::representation::packed::{AbufferReadback, LongSort};
use srrt::scene::Scene;
use srrt::{AdapterChoice, Gpu};
use std::path::Path;

/// The device every test renders on: whatever `srrt` picks (lavapipe on CI).
pub fn gpu() -> Gpu {
    // SAFETY-free env tweak: Mesa complains without it; harmless.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
    }
    Gpu::new(&AdapterChoice::from_env_or(None, None).expect("SRRT_LIMITS"))
        .expect("a Vulkan device (install mesa-vulkan-drivers)")
}

/// Where skipped tests are listed, one line each, for the test command's summary
/// (`scripts/test.sh` empties it first and counts it after).
pub const SKIPPED_LIST: &str = concat!(env!("CARGO_TARGET_TMPDIR"), "/skipped-tests.txt");

/// Marks the running test as skipped (what it needs is not on this machine): says so on stderr
/// and lists it for the summary. Call as `return common::skip(…)`.
pub fn skip(reason: impl std::fmt::Display) {
    use std::io::Write;
    let test = std::thread::current().name().unwrap_or("?").to_string();
    let binary = std::env::current_exe()
        .ok()
        .and_then(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .map(|s| s.rsplit_once('-').map(|(name, _)| name.to_string()).unwrap_or(s))
        .unwrap_or_default();
    eprintln!("SKIPPED: {binary}::{test}: {reason}");
    let line = format!("{binary}::{test}: {reason}\n");
    if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(SKIPPED_LIST) {
        let _ = f.write_all(line.as_bytes());
    }
}

/// Crytek Sponza's folder, or `None` after marking the test skipped (a clone without the
/// shared assets).
pub fn sponza_dir() -> Option<std::path::PathBuf> {
    match srrt::scene::builtin::sponza_dir(None) {
        Ok(dir) => Some(dir),
        Err(e) => {
            skip(e);
            None
        }
    }
}

/// A scene from TOML text; relative paths resolve against `dir`.
pub fn scene_from_toml(text: &str, dir: &Path) -> Scene {
    srrt::scene::description::load_str(text, dir, Path::new("test.toml"), "test").expect("valid test scene")
}

/// The closest hit of a ray, found by brute force in f64.
pub struct Hit {
    pub t: f64,
    pub triangle_id: u32,
    /// Barycentric coordinates of the hit (w0, w1, w2).
    pub bary: [f64; 3],
    pub position: DVec3,
    /// Interpolated vertex normal, unnormalised.
    pub normal: DVec3,
    pub geometric_normal: DVec3,
    pub material: u32,
    /// Distance in t to the next-closest hit (∞ if none).
    pub gap_to_next: f64,
}

pub fn raycast(scene: &Scene, origin: Vec3, dir: Vec3) -> Option<Hit> {
    let (o, d) = (origin.as_dvec3(), dir.as_dvec3());
    let mut best: Option<Hit> = None;
    let mut second = f64::INFINITY;
    for tri in scene.triangles() {
        let idx = tri.mesh.triangles[tri.local];
        let [a, b, c] = idx.map(|i| tri.mesh.positions[i as usize].as_dvec3());
        let (e1, e2) = (b - a, c - a);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-14 {
            continue;
        }
        let s = o - a;
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let v = d.dot(q) / det;
        let t = e2.dot(q) / det;
        if u < 0.0 || v < 0.0 || u + v > 1.0 || t <= 1e-9 {
            continue;
        }
        let closer = best.as_ref().is_none_or(|h| t < h.t);
        if !closer {
            second = second.min(t);
            continue;
        }
        if let Some(h) = &best {
            second = second.min(h.t);
        }
        let bary = [1.0 - u - v, u, v];
        let [na, nb, nc] = idx.map(|i| tri.mesh.normals[i as usize].as_dvec3());
        best = Some(Hit {
            t,
            triangle_id: tri.id,
            bary,
            position: o + d * t,
            normal: na * bary[0] + nb * bary[1] + nc * bary[2],
            geometric_normal: e1.cross(e2),
            material: tri.mesh.triangle_materials[tri.local],
            gap_to_next: 0.0,
        });
    }
    best.map(|mut h| {
        h.gap_to_next = second - h.t;
        h
    })
}

/// Renders one frame of `scene` in `scenario` with the given representation sizes and returns
/// the statistics, the voxel states and the pool's contents.
pub fn build_representation(
    gpu: &Gpu,
    scene: &Scene,
    scenario: srrt::Scenario,
    voxels: u32,
    abuffer: u32,
) -> (
    srrt::FrameStats,
    Vec<u32>,
    srrt::render::representation::pool::PoolReadback,
) {
    let mut r = representation_renderer(gpu, scene, voxels, abuffer, AbufferLayout::Paged);
    let stats = render_default_view(&mut r, scene, scenario);
    let rep = r.last_representation().unwrap();
    (
        stats,
        rep.voxels.read_states(gpu).unwrap(),
        rep.abuffers.pool().unwrap().read_back(gpu).unwrap(),
    )
}

/// A 16×16 renderer of `scene` with the given representation sizes and layout.
pub fn representation_renderer<'g>(
    gpu: &'g Gpu,
    scene: &Scene,
    voxels: u32,
    abuffer: u32,
    layout: AbufferLayout,
) -> srrt::Renderer<'g> {
    representation_renderer_with(gpu, scene, voxels, abuffer, layout, None)
}

/// [`representation_renderer`] with the packed layout's long lists sorted as `long_sort` says.
pub fn representation_renderer_with<'g>(
    gpu: &'g Gpu,
    scene: &Scene,
    voxels: u32,
    abuffer: u32,
    layout: AbufferLayout,
    long_sort: Option<LongSort>,
) -> srrt::Renderer<'g> {
    let settings = srrt::RenderSettings {
        voxels: Some(voxels),
        abuffer,
        layout,
        long_sort,
        ..srrt::RenderSettings::new(16, 16)
    };
    srrt::Renderer::with_settings(gpu, scene, settings).unwrap()
}

/// One frame of the scene's default view.
pub fn render_default_view(r: &mut srrt::Renderer, scene: &Scene, scenario: srrt::Scenario) -> srrt::FrameStats {
    let view = scene.view(None).unwrap();
    let camera = srrt::Camera::new(view, r.width(), r.height(), scene.bounds());
    r.render(&camera, &view.name, scenario).unwrap()
}

/// As [`build_representation`], in `layout`, with the A-buffers read back in the packed form.
pub fn build_layout(
    gpu: &Gpu,
    scene: &Scene,
    scenario: srrt::Scenario,
    sizes: (u32, u32),
    layout: AbufferLayout,
) -> (srrt::FrameStats, Vec<u32>, AbufferReadback) {
    build_layout_with(gpu, scene, scenario, sizes, layout, None)
}

/// [`build_layout`] with the packed layout's long lists sorted as `long_sort` says.
pub fn build_layout_with(
    gpu: &Gpu,
    scene: &Scene,
    scenario: srrt::Scenario,
    (voxels, abuffer): (u32, u32),
    layout: AbufferLayout,
    long_sort: Option<LongSort>,
) -> (srrt::FrameStats, Vec<u32>, AbufferReadback) {
    let mut r = representation_renderer_with(gpu, scene, voxels, abuffer, layout, long_sort);
    let stats = render_default_view(&mut r, scene, scenario);
    let rep = r.last_representation().unwrap();
    (
        stats,
        rep.voxels.read_states(gpu).unwrap(),
        rep.abuffers.read_back(gpu).unwrap(),
    )
}

/// Akenine-Möller's triangle/box overlap test (separating axes), in f64.
pub fn triangle_overlaps_box(tri: [DVec3; 3], centre: DVec3, half: DVec3) -> bool {
    let v = tri.map(|p| p - centre);
    let e = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    let separated = |axis: DVec3| {
        if axis.length_squared() < 1e-30 {
            return false;
        }
        let p = v.map(|q| q.dot(axis));
        let r = half.x * axis.x.abs() + half.y * axis.y.abs() + half.z * axis.z.abs();
        p.iter().cloned().fold(f64::INFINITY, f64::min) > r || p.iter().cloned().fold(f64::NEG_INFINITY, f64::max) < -r
    };
    let units = [DVec3::X, DVec3::Y, DVec3::Z];
    if units.iter().any(|&a| separated(a)) || separated(e[0].cross(e[1])) {
        return false;
    }
    !units.iter().any(|&a| e.iter().any(|&ed| separated(a.cross(ed))))
}

/// Scene-file pieces that the tests' scenes share (TOML; concatenate them with the rest).
pub mod snippet {
    /// The mirror floor: a quad at y = 0, 8 × 8, of material "mirror" ([`mirror_material`]).
    pub const MIRROR_FLOOR: &str = "[[object]]\nshape = \"quad\"\nmaterial = \"mirror\"\nscale = [8.0, 1.0, 8.0]\n";

    /// Material "mirror": grey `diffuse`, mirroring `reflectivity` by the paper's plain blend.
    pub fn mirror_material(diffuse: f32, reflectivity: f32) -> String {
        format!(
            "[material.mirror]\ndiffuse = [{diffuse:?}, {diffuse:?}, {diffuse:?}]\nreflectivity = {reflectivity:?}\n"
        )
    }

    /// The point light above and before the mirror scenes: at (1, 4, 3), reaching 6.
    pub const LIGHT: &str = "[[light]]\nposition = [1.0, 4.0, 3.0]\nrange = 6.0\n";

    /// A view: its name, eye, target and vertical field of view (degrees).
    pub fn view(name: &str, eye: [f32; 3], target: [f32; 3], fov: f32) -> String {
        format!("[[view]]\nname = \"{name}\"\neye = {eye:?}\ntarget = {target:?}\nfov = {fov:?}\n")
    }

    /// View "v" of the mirror scenes: from 1.2 over the floor and 4 before it, at 60°.
    pub fn view_v(target: [f32; 3]) -> String {
        view("v", [0.0, 1.2, 4.0], target, 60.0)
    }
}

/// The analytic mirror: a reflective floor quad (y = 0, 8×8, reflectivity 0.6) and a red quad
/// standing in the plane z = −2 over x ∈ [−1, 1], y ∈ [0.5, 2.5], facing +z.
pub fn mirror() -> String {
    let red = r#"
[[object]]
name = "red quad"
shape = "quad"
material = "red"
scale = [2.0, 1.0, 2.0]
rotate = [90.0, 0.0, 0.0]
translate = [0.0, 1.5, -2.0]
[material.red]
diffuse = [0.9, 0.1, 0.05]
specular = [0.3, 0.3, 0.3]
shininess = 20.0
"#;
    let mirror = snippet::mirror_material(0.4, 0.6) + "specular = [0.2, 0.2, 0.2]\n";
    [
        "background = [0.1, 0.2, 0.6]\n",
        snippet::MIRROR_FLOOR,
        red,
        &mirror,
        snippet::LIGHT,
        &snippet::view_v([0.0, 0.3, -1.0]),
    ]
    .concat()
}

/// A small OBJ (a textured square, a plain triangle) and its MTL, for the loader tests.
pub const MTL: &str = "newmtl painted\nKd 1 1 1\nKs 0.5 0.5 0.5\nNs 20\nmap_Kd tex.png\nmap_d mask.png\n\
                   newmtl plain\nKd 0.2 0.4 0.6\nrefl 0.3\n";
pub const OBJ: &str = "mtllib model.mtl\n\
    v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n\
    vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
    vn 0 0 1\n\
    o square\nusemtl painted\nf 1/1/1 2/2/1 3/3/1 4/4/1\n\
    o tri\nusemtl plain\nf 1/1/1 2/2/1 5/3/1\n";

/// Runs the `srrt` binary as a user would, headless.
pub fn srrt(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_srrt"))
        .args(args)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .expect("srrt runs")
}

/// The exact reference of the scene's default view at w×h, one sample per pixel, one bounce.
pub fn reference(scene: &Scene, w: u32, h: u32) -> image::RgbImage {
    let s = srrt::reference::ReferenceSettings {
        width: w,
        height: h,
        spp: 1,
        antialias: false,
        bounces: 1,
    };
    srrt::reference::render(scene, scene.view(None).unwrap(), &s, false).unwrap()
}

/// One frame of the scene's default view at the given size (A-buffers 1024²): the image and
/// the G-buffer.
pub fn gpu_frame(
    gpu: &Gpu,
    scene: &Scene,
    scenario: srrt::Scenario,
    (w, h): (u32, u32),
) -> (image::RgbImage, srrt::GBufferReadback) {
    let view = scene.view(None).unwrap();
    let camera = srrt::Camera::new(view, w, h, scene.bounds());
    let mut r = srrt::Renderer::with_settings(
        gpu,
        scene,
        srrt::RenderSettings {
            abuffer: 1024,
            ..srrt::RenderSettings::new(w, h)
        },
    )
    .unwrap();
    r.render(&camera, &view.name, scenario).unwrap();
    let rgb = image::DynamicImage::ImageRgba8(r.read_output().unwrap()).to_rgb8();
    (rgb, r.read_gbuffer().unwrap())
}

/// glTF JSON's buffer, views and accessors (POSITION 0, NORMAL 1, TEXCOORD_0 2, indices 3) and
/// the cube's UVs.
pub fn write_cube(dir: &Path) -> (String, Vec<glam::Vec2>) {
    let (mut positions, mut normals, mut uvs, mut indices) = (Vec::new(), Vec::new(), Vec::new(), Vec::<u16>::new());
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::from_array(std::array::from_fn(|k| if k == axis { sign } else { 0.0 }));
            let (u, v) = (n.any_orthonormal_vector(), n.cross(n.any_orthonormal_vector()));
            let base = positions.len() as u16;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                positions.push(0.5 * (n + u * a + v * b));
                normals.push(n);
                uvs.push(glam::Vec2::new(0.5 * (a + 1.0), 0.25 * (b + 1.0)));
            }
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    let mut bytes: Vec<u8> = Vec::new();
    for p in &positions {
        bytes.extend(bytemuck::bytes_of(&p.to_array()));
    }
    for n in &normals {
        bytes.extend(bytemuck::bytes_of(&n.to_array()));
    }
    for t in &uvs {
        bytes.extend(bytemuck::bytes_of(&t.to_array()));
    }
    bytes.extend(bytemuck::cast_slice(&indices));
    std::fs::write(dir.join("box.bin"), &bytes).unwrap();
    let json = format!(
        r#""buffers": [{{"uri": "box.bin", "byteLength": {len}}}],
      "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 288}}, {{"buffer": 0, "byteOffset": 288, "byteLength": 288}},
                      {{"buffer": 0, "byteOffset": 576, "byteLength": 192}}, {{"buffer": 0, "byteOffset": 768, "byteLength": 72}}],
      "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 24, "type": "VEC3", "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]}},
                    {{"bufferView": 1, "componentType": 5126, "count": 24, "type": "VEC3"}},
                    {{"bufferView": 2, "componentType": 5126, "count": 24, "type": "VEC2"}},
                    {{"bufferView": 3, "componentType": 5123, "count": 36, "type": "SCALAR"}}]"#,
        len = bytes.len()
    );
    (json, uvs)
}

/// A glTF file of the cube with material 0 of `materials`, the nodes after the cube's (node 0)
/// and `extra` top-level members.
pub fn write_cube_gltf(dir: &Path, materials: &str, nodes: &[&str], extra: &str) -> std::path::PathBuf {
    let (buffers, _) = write_cube(dir);
    let nodes_after: String = nodes.iter().map(|n| format!(", {n}")).collect();
    let roots: Vec<String> = (0..=nodes.len()).map(|i| i.to_string()).collect();
    let text = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [{roots}]}}],
      "nodes": [{{"mesh": 0}}{nodes_after}],
      "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": 0}}]}}],
      "materials": [{materials}],
      {buffers}{extra}}}"#,
        roots = roots.join(", ")
    );
    let path = dir.join("box.gltf");
    std::fs::write(&path, text).unwrap();
    path
}
