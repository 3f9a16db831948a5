//! Hostile input: the loaders on randomly broken files (fixed seed, a few seconds). Every input
//! gives a scene or an error that names a file — never a panic, never a hang.

mod common;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A small xorshift: the same mutations on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// The hostile scene file: a model, a moving ball, the mirror scenes' light and view.
fn toml() -> String {
    let objects = r#"name = "hostile"
background = [0.1, 0.2, 0.3]
voxels = 32
[[object]]
name = "model"
mesh = "model.obj"
scale = 2.0
rotate = [0.0, 30.0, 0.0]
[[object]]
name = "ball"
shape = "sphere"
material = "shiny"
subdivisions = 8
translate = [0.0, 1.0, 0.0]
[object.motion]
spin = { axis = [0.0, 1.0, 0.0], period = 4.0 }
keyframes = [{ time = 0.0, translate = [0.0, 0.0, 0.0] }, { time = 2.0, translate = [1.0, 0.0, 0.0], rotate = [0.0, 90.0, 0.0], scale = 1.5 }]
[material.shiny]
diffuse = [0.5, 0.5, 0.5]
reflectivity = 0.5
"#;
    [
        objects,
        common::snippet::LIGHT,
        &common::snippet::view_v([0.0, 0.3, -1.0]),
    ]
    .concat()
}

/// A triangle's positions, normals, texture coordinates and indices as a glTF buffer.
fn gltf_buffer() -> Vec<u8> {
    let mut b: Vec<u8> = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        b.extend(v.to_le_bytes());
    }
    for v in [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0] {
        b.extend(v.to_le_bytes());
    }
    for v in [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0] {
        b.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        b.extend(i.to_le_bytes());
    }
    b
}

fn gltf_json(buffer_uri: Option<&str>, length: usize) -> String {
    let uri = buffer_uri.map(|u| format!(r#""uri": "{u}", "#)).unwrap_or_default();
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
 "nodes": [{{"mesh": 0, "translation": [1.0, 0.0, 0.0], "children": [1]}}, {{"camera": 0, "translation": [0.0, 0.0, 5.0]}}],
 "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.8, "znear": 0.1}}}}],
 "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": 0}}]}}],
 "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.5, 0.25, 1.0, 1.0], "metallicFactor": 0.75, "roughnessFactor": 0.2}}}}],
 "buffers": [{{{uri}"byteLength": {length}}}],
 "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 72}}, {{"buffer": 0, "byteOffset": 72, "byteLength": 24}}, {{"buffer": 0, "byteOffset": 96, "byteLength": 8}}],
 "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}},
               {{"bufferView": 0, "byteOffset": 36, "componentType": 5126, "count": 3, "type": "VEC3"}},
               {{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}},
               {{"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}}]}}"#
    )
}

/// The binary container: header, JSON chunk, BIN chunk.
fn glb() -> Vec<u8> {
    let bin = gltf_buffer();
    let mut json = gltf_json(None, bin.len()).into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}

fn png(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(w, h, |x, y| image::Rgba([(x * 60) as u8, (y * 60) as u8, 128, 255]));
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .unwrap();
    bytes
}

/// The files of the seed inputs, by name; `targets` are the files a mutation may break, and
/// `entry` the one a run loads.
fn seed_files() -> Vec<(&'static str, Vec<u8>)> {
    let bin = gltf_buffer();
    let embedded = {
        use base64_like::encode;
        gltf_json(
            Some(&format!("data:application/octet-stream;base64,{}", encode(&bin))),
            bin.len(),
        )
    };
    vec![
        ("model.obj", common::OBJ.into()),
        ("model.mtl", common::MTL.into()),
        ("tex.png", png(4, 4)),
        ("mask.png", png(4, 4)),
        ("scene.toml", toml().into()),
        ("tri.bin", bin.clone()),
        ("tri.gltf", gltf_json(Some("tri.bin"), bin.len()).into_bytes()),
        ("embedded.gltf", embedded.into_bytes()),
        ("tri.glb", glb()),
        ("sphere.toml", include_str!("../src/scene/builtin/sphere.toml").into()),
        (
            "sphere_animated.toml",
            include_str!("../src/scene/builtin/sphere_animated.toml").into(),
        ),
    ]
}

/// (the file a mutant breaks, the file loaded)
const CASES: [(&str, &str); 12] = [
    ("model.obj", "model.obj"),
    ("model.mtl", "model.obj"),
    ("tex.png", "model.obj"),
    ("scene.toml", "scene.toml"),
    ("model.obj", "scene.toml"),
    ("tri.gltf", "tri.gltf"),
    ("tri.bin", "tri.gltf"),
    ("embedded.gltf", "embedded.gltf"),
    ("tri.glb", "tri.glb"),
    ("sphere.toml", "sphere.toml"),
    ("sphere_animated.toml", "sphere_animated.toml"),
    ("mask.png", "scene.toml"),
];

/// Base64 for the embedded buffer (no crate needed for 40 lines of test data).
mod base64_like {
    pub fn encode(bytes: &[u8]) -> String {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for chunk in bytes.chunks(3) {
            let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
            let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
            for k in 0..4 {
                if k <= chunk.len() {
                    out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }
}

/// One random way of breaking `bytes`.
fn mutate(bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = bytes.to_vec();
    const WORDS: [&str; 12] = [
        "1e39",
        "-1e39",
        "NaN",
        "nan",
        "inf",
        "-0",
        "4294967296",
        "99999999",
        "-7",
        "0",
        "1e-45",
        "\"x\"",
    ];
    match rng.below(7) {
        // Truncated.
        0 => b.truncate(rng.below(b.len())),
        // Bytes flipped.
        1 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(b.len());
                if let Some(x) = b.get_mut(i) {
                    *x ^= 1 << rng.below(8);
                }
            }
        }
        // A number replaced by a huge, tiny, negative or non-number one.
        2..=4 => {
            let digits: Vec<usize> = (0..b.len()).filter(|&i| b[i].is_ascii_digit()).collect();
            if let Some(&start) = digits.get(rng.below(digits.len())) {
                let mut end = start;
                while end < b.len() && (b[end].is_ascii_digit() || b[end] == b'.') {
                    end += 1;
                }
                let word = WORDS[rng.below(WORDS.len())];
                b.splice(start..end, word.bytes());
            }
        }
        // A line deleted or repeated.
        5 => {
            let lines: Vec<usize> = std::iter::once(0)
                .chain((0..b.len()).filter(|&i| b[i] == b'\n').map(|i| i + 1))
                .collect();
            let k = rng.below(lines.len());
            let (start, end) = (lines[k], *lines.get(k + 1).unwrap_or(&b.len()));
            if rng.below(2) == 0 {
                b.drain(start.min(end)..end);
            } else {
                let line = b[start.min(end)..end].to_vec();
                b.splice(start..start, line);
            }
        }
        // Garbage in the middle.
        _ => {
            let at = rng.below(b.len());
            let junk: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.next() as u8).collect();
            b.splice(at..at, junk);
        }
    }
    b
}

enum Outcome {
    Scene,
    Error(String),
}

/// Loads `path` on another thread: its outcome, or what went wrong (a panic, a hang).
fn load_bounded(path: PathBuf, limit: Duration) -> Result<Outcome, String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let result = std::panic::catch_unwind(|| srrt::scene::load(path.to_str().unwrap()));
        let _ = tx.send(match result {
            Ok(Ok(_)) => Ok(Outcome::Scene),
            Ok(Err(e)) => Ok(Outcome::Error(format!("{e:#}"))),
            Err(p) => Err(format!(
                "panicked: {}",
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default()
            )),
        });
    });
    rx.recv_timeout(limit)
        .unwrap_or_else(|_| Err(format!("no answer in {limit:?}")))
}

fn write_all(dir: &Path, files: &[(&str, Vec<u8>)]) {
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
}

#[test]
fn broken_scene_files_give_errors_naming_a_file_never_panics_or_hangs() {
    let seeds = seed_files();
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &seeds);
    // The seeds themselves load.
    for (_, entry) in CASES {
        match load_bounded(dir.path().join(entry), Duration::from_secs(20)) {
            Ok(Outcome::Scene) => {}
            Ok(Outcome::Error(e)) | Err(e) => panic!("seed {entry} must load: {e}"),
        }
    }
    // SRRT_MUTANTS_SEED and SRRT_MUTANTS_ROUNDS run other or more mutants by hand (README).
    let env = |name: &str, default: u64| std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default);
    let mut rng = Rng(env("SRRT_MUTANTS_SEED", 0x5eed_1234_abcd_ef01) | 1);
    let (mut scenes, mut errors, mut failures) = (0, 0, Vec::new());
    let start = Instant::now();
    let rounds = env("SRRT_MUTANTS_ROUNDS", 200);
    for round in 0..rounds {
        for (target, entry) in CASES {
            let seed = &seeds.iter().find(|(n, _)| *n == target).unwrap().1;
            let broken = mutate(seed, &mut rng);
            std::fs::write(dir.path().join(target), &broken).unwrap();
            match load_bounded(dir.path().join(entry), Duration::from_secs(10)) {
                Ok(Outcome::Scene) => scenes += 1,
                Ok(Outcome::Error(e)) => {
                    errors += 1;
                    // It names a file: one of the scene's, or the path it looked for.
                    let folder = dir.path().to_str().unwrap();
                    if !(e.contains(folder) || seeds.iter().any(|(name, _)| e.contains(name))) {
                        failures.push(format!("round {round}, {target} → {entry}: error names no file: {e}"));
                    }
                }
                Err(e) => {
                    let kept = dir.path().join(format!("failure_{}_{target}", failures.len()));
                    std::fs::write(&kept, &broken).unwrap();
                    failures.push(format!("round {round}, {target} → {entry}: {e}"));
                }
            }
            std::fs::write(dir.path().join(target), seed).unwrap();
        }
    }
    eprintln!(
        "{} mutants in {:.1} s: {scenes} loaded, {errors} refused, {} failures",
        rounds * CASES.len() as u64,
        start.elapsed().as_secs_f64(),
        failures.len()
    );
    if !failures.is_empty() {
        let kept = dir.keep();
        panic!(
            "{} failures (inputs kept in {}):\n{}",
            failures.len(),
            kept.display(),
            failures.join("\n")
        );
    }
}

/// The A-buffers' fragments estimated before rasterizing are an upper bound of what a frame
/// stores, and not a loose one (sphere, teapot; dominant and all-axes).
#[test]
fn the_fragment_estimate_bounds_the_entries() {
    use srrt::render::representation::abuffer::FragmentEstimate;
    let gpu = srrt::Gpu::new(&srrt::AdapterChoice::from_env_or(None, None).unwrap()).unwrap();
    for name in ["sphere", "teapot"] {
        let scene = srrt::scene::load(name).unwrap();
        let estimate = FragmentEstimate::of(&scene);
        let size = scene.bounds().enclosing_cube().size;
        for (scenario, per_fragment) in [(srrt::Scenario::Selective, 1.0), (srrt::Scenario::Full, 3.0)] {
            let settings = srrt::RenderSettings {
                abuffer: 256,
                ..srrt::RenderSettings::new(64, 36)
            };
            let mut r = srrt::Renderer::with_settings(&gpu, &scene, settings).unwrap();
            let view = scene.view(None).unwrap();
            let camera = srrt::Camera::new(view, 64, 36, scene.bounds());
            let stats = r.render(&camera, &view.name, scenario).unwrap();
            let a = &stats.abuffer;
            let entries = (a.x.entries + a.y.entries + a.z.entries) as f64;
            let bound = per_fragment * estimate.fragments(256, size);
            eprintln!("{name} {scenario}: {entries} entries, estimated at most {bound:.0}");
            assert!(
                entries <= bound && bound <= 4.0 * entries,
                "{name} {scenario}: {entries} vs {bound}"
            );
        }
    }
}

/// 200,000 copies of one large triangle (every texel of an A-buffer would get 200,000
/// fragments) are refused before any rasterizing, in seconds, saying what to lower.
#[test]
fn a_scene_the_abuffers_cannot_hold_is_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let mut obj = String::from("v -1 0 -1\nv 1 0 -1\nv 0 0 1\n");
    obj.push_str(&"f 1 2 3\n".repeat(200_000));
    let path = dir.path().join("copies.obj");
    std::fs::write(&path, obj).unwrap();
    let start = Instant::now();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_srrt"))
        .args([
            "render",
            "--scene",
            path.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "36",
        ])
        .arg("--out")
        .arg(dir.path().join("x.png"))
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("entries") && err.contains("lower --abuffer"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(60), "took {:?}", start.elapsed());
}
