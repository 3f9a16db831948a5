//! A corpus of broken and pathological scene files (OBJ, MTL, glTF, GLB, scene TOML, textures),
//! each loaded as a user would: it is refused with an error that names the file and says what
//! is wrong, or it loads and renders — never a panic, and each within a time bound. The outcome
//! table is in BENCHMARKS.md ("Hostile input").

mod common;
use srrt::{Camera, Renderer, Scenario};
use std::time::{Duration, Instant};

const MTL: &str = "newmtl painted\nKd 1 1 1\nKs 0.5 0.5 0.5\nNs 20\nmap_Kd tex.png\n";
const OBJ: &str = "mtllib model.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
                   usemtl painted\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";

/// What a case must give.
enum Expect {
    /// Refused; the error names the file and contains these words.
    Refused(&'static [&'static str]),
    /// Loads (perhaps with a warning and a fallback) and renders.
    Renders,
}
use Expect::*;

/// A minimal glTF around one triangle, with `edit` applied to its JSON text.
fn gltf(edit: impl Fn(String) -> String) -> Vec<u8> {
    let json = r#"{"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
 "nodes": [{"mesh": 0}],
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
 "buffers": [{"uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=", "byteLength": 44}],
 "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
 "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
               {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]}"#;
    edit(json.to_string()).into_bytes()
}

fn glb(json: &[u8], declared: Option<u32>) -> Vec<u8> {
    let mut j = json.to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let total = declared.unwrap_or(12 + 8 + j.len() as u32);
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend(total.to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    out
}

fn png(w: u32, h: u32) -> Vec<u8> {
    let mut bytes = Vec::new();
    image::RgbaImage::from_pixel(w, h, image::Rgba([200, 100, 50, 255]))
        .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .unwrap();
    bytes
}

/// A PNG whose header claims `w × h` pixels (the checksum fixed), with no pixels.
fn png_claiming(w: u32, h: u32) -> Vec<u8> {
    let mut p = png(1, 1);
    p[16..20].copy_from_slice(&w.to_be_bytes());
    p[20..24].copy_from_slice(&h.to_be_bytes());
    let crc = crc32(&p[12..29]);
    p[29..33].copy_from_slice(&crc.to_be_bytes());
    p.truncate(33);
    p
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

/// (name of the broken file, its bytes, the file loaded, what must happen)
fn corpus() -> Vec<(&'static str, Vec<u8>, &'static str, Expect)> {
    let obj = |s: &str| s.as_bytes().to_vec();
    let scene = |s: &str| s.as_bytes().to_vec();
    let model = "model.obj";
    vec![
        // OBJ
        ("empty.obj", vec![], "empty.obj", Refused(&["no triangles"])),
        (
            "comments.obj",
            obj("# nothing here\n# at all\n"),
            "comments.obj",
            Refused(&["no triangles"]),
        ),
        (
            "index0.obj",
            obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"),
            "index0.obj",
            Refused(&[":4:", "vertex 0"]),
        ),
        (
            "beyond.obj",
            obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
            "beyond.obj",
            Refused(&[":4:", "vertex 9"]),
        ),
        (
            "relative.obj",
            obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -7\n"),
            "relative.obj",
            Refused(&[":4:", "-7"]),
        ),
        (
            "normal.obj",
            obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//-7\n"),
            "normal.obj",
            Refused(&[":5:", "normal"]),
        ),
        (
            "twonumbers.obj",
            obj("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
            "twonumbers.obj",
            Refused(&[":1:", "3 numbers"]),
        ),
        (
            "nan.obj",
            obj("v 0 0 0\nv NaN 0 0\nv 0 1 0\nf 1 2 3\n"),
            "nan.obj",
            Refused(&[":2:", "non-finite"]),
        ),
        (
            "inf.obj",
            obj("v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n"),
            "inf.obj",
            Refused(&[":2:", "non-finite"]),
        ),
        (
            "word.obj",
            obj("v 0 0 0\nv one 0 0\nv 0 1 0\nf 1 2 3\n"),
            "word.obj",
            Refused(&[":2:", "'one'"]),
        ),
        (
            "twovertices.obj",
            obj("v 0 0 0\nv 1 0 0\nf 1 2\n"),
            "twovertices.obj",
            Refused(&[":3:", "at least 3"]),
        ),
        (
            "binary.obj",
            vec![0xff, 0xfe, 0x00, 0x80, 0x81, b'\n', 0xc3],
            "binary.obj",
            Refused(&["cannot read"]),
        ),
        (
            "degenerate.obj",
            obj("v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n"),
            "degenerate.obj",
            Refused(&["no triangles"]),
        ),
        (
            "huge.obj",
            obj("v -1e30 0 0\nv 1e30 0 0\nv 0 1e30 0\nf 1 2 3\n"),
            "huge.obj",
            Renders,
        ),
        (
            "nomtl.obj",
            obj("mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
            "nomtl.obj",
            Renders,
        ),
        // MTL (the OBJ falls back to a default material, with a warning naming the file)
        ("model.mtl", obj("newmtl painted\nKd 0.2\n"), model, Renders),
        (
            "model.mtl",
            obj("newmtl painted\nKd 1 1 1\nmap_Kd missing.png\n"),
            model,
            Renders,
        ),
        (
            "model.mtl",
            obj("newmtl painted\nNs -5\nKd -1 2 1e30\n"),
            model,
            Renders,
        ),
        ("model.mtl", vec![0x00, 0xff, 0x13, 0x37], model, Renders),
        // Textures
        ("tex.png", b"this is not a PNG".to_vec(), model, Renders),
        ("tex.png", png(8, 8)[..40].to_vec(), model, Renders),
        ("tex.png", png_claiming(100_000, 100_000), model, Renders),
        ("tex.png", png_claiming(0, 0), model, Renders),
        ("tex.png", vec![], model, Renders),
        // glTF
        (
            "notjson.gltf",
            b"{ this is not json".to_vec(),
            "notjson.gltf",
            Refused(&["cannot load glTF"]),
        ),
        ("noasset.gltf", b"{}".to_vec(), "noasset.gltf", Refused(&["glTF"])),
        (
            "accessor.gltf",
            gltf(|j| j.replace(r#""POSITION": 0"#, r#""POSITION": 7"#)),
            "accessor.gltf",
            Refused(&["accessor 7"]),
        ),
        (
            "vec2.gltf",
            gltf(|j| j.replacen(r#""type": "VEC3""#, r#""type": "VEC2""#, 1)),
            "vec2.gltf",
            Refused(&["POSITION", "Vec2"]),
        ),
        (
            "count.gltf",
            gltf(|j| j.replacen(r#""count": 3, "type": "VEC3""#, r#""count": 300, "type": "VEC3""#, 1)),
            "count.gltf",
            Refused(&["POSITION", "needs"]),
        ),
        (
            "view.gltf",
            gltf(|j| j.replace(r#""byteLength": 36}"#, r#""byteLength": 3600}"#)),
            "view.gltf",
            Refused(&["buffer view"]),
        ),
        (
            "uri.gltf",
            gltf(|j| j.replace("data:application/octet-stream;base64,AAAA", "missing.bin?")),
            "uri.gltf",
            Refused(&["glTF"]),
        ),
        (
            "base64.gltf",
            gltf(|j| j.replace("base64,AAAA", "base64,!!!!")),
            "base64.gltf",
            Refused(&["glTF"]),
        ),
        (
            "cycle.gltf",
            gltf(|j| j.replace(r#"{"mesh": 0}"#, r#"{"mesh": 0, "children": [0]}"#)),
            "cycle.gltf",
            Refused(&["node 0", "twice"]),
        ),
        (
            "index.gltf",
            gltf(|j| j.replace("AAABAAIAAAA=", "AAABAAkAAAA=")),
            "index.gltf",
            Refused(&["vertex 9"]),
        ),
        (
            "nocount.gltf",
            gltf(|j| j.replace(r#""count": 3, "type": "SCALAR""#, r#""count": 0, "type": "SCALAR""#)),
            "nocount.gltf",
            Refused(&["no elements"]),
        ),
        (
            "stride.gltf",
            gltf(|j| {
                j.replace(
                    r#"{"buffer": 0, "byteLength": 36}"#,
                    r#"{"buffer": 0, "byteLength": 36, "byteStride": 4}"#,
                )
            }),
            "stride.gltf",
            Refused(&["stride 4"]),
        ),
        ("ok.gltf", gltf(|j| j), "ok.gltf", Renders),
        // GLB
        (
            "short.glb",
            b"glTF\x02\x00\x00\x00\x04\x00\x00\x00".to_vec(),
            "short.glb",
            Refused(&["GLB"]),
        ),
        ("magic.glb", b"glTF".to_vec(), "magic.glb", Refused(&["GLB"])),
        (
            "long.glb",
            glb(&gltf(|j| j), Some(1 << 30)),
            "long.glb",
            Refused(&["glTF"]),
        ),
        ("ok.glb", glb(&gltf(|j| j), None), "ok.glb", Renders),
        // Scene files
        (
            "syntax.toml",
            scene("[[object]\nmesh = 1"),
            "syntax.toml",
            Refused(&["syntax.toml", "line 1"]),
        ),
        (
            "unknown.toml",
            scene("[[object]]\nmesh = \"model.obj\"\ncolour = 3\n"),
            "unknown.toml",
            Refused(&["colour"]),
        ),
        (
            "missing.toml",
            scene("[[object]]\nmesh = \"nowhere.obj\"\n"),
            "missing.toml",
            Refused(&["nowhere.obj"]),
        ),
        (
            "subdiv.toml",
            scene(
                "[[object]]\nshape = \"sphere\"\nmaterial = \"m\"\nsubdivisions = 99999999\n[material.m]\ndiffuse = [1.0, 1.0, 1.0]\n",
            ),
            "subdiv.toml",
            Refused(&["subdivisions"]),
        ),
        (
            "period.toml",
            scene(
                "[[object]]\nmesh = \"model.obj\"\n[object.motion]\nspin = { axis = [0.0, 1.0, 0.0], period = 0.0 }\n",
            ),
            "period.toml",
            Refused(&["period"]),
        ),
        (
            "view.toml",
            scene(
                "[[object]]\nmesh = \"model.obj\"\n[[view]]\nname = \"v\"\neye = [1.0, 1.0, 1.0]\ntarget = [1.0, 1.0, 1.0]\n",
            ),
            "view.toml",
            Refused(&["view 'v'", "two different"]),
        ),
        (
            "nan.toml",
            scene("[[object]]\nmesh = \"model.obj\"\nscale = nan\n"),
            "nan.toml",
            Refused(&["nan.toml"]),
        ),
        (
            "self.toml",
            scene("[[object]]\nmesh = \"self.toml\"\n"),
            "self.toml",
            Refused(&["self.toml"]),
        ),
    ]
}

#[test]
fn every_broken_file_is_refused_naming_it_or_renders() {
    let gpu = common::gpu();
    let limit = Duration::from_secs(20);
    let mut table = Vec::new();
    let mut failures = Vec::new();
    for (broken, bytes, entry, expect) in corpus() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("model.obj"), OBJ).unwrap();
        std::fs::write(dir.path().join("model.mtl"), MTL).unwrap();
        std::fs::write(dir.path().join("tex.png"), png(4, 4)).unwrap();
        std::fs::write(dir.path().join(broken), &bytes).unwrap();
        let path = dir.path().join(entry);
        let start = Instant::now();
        let loaded = std::panic::catch_unwind(|| srrt::scene::load(path.to_str().unwrap()));
        let outcome = match (loaded, &expect) {
            (Err(_), _) => Err("panicked".to_string()),
            (Ok(Err(e)), Refused(words)) => {
                let e = format!("{e:#}");
                let names_file = e.contains(entry) || e.contains(broken);
                match words.iter().find(|w| !e.contains(*w)) {
                    _ if !names_file => Err(format!("refused without naming the file: {e}")),
                    Some(w) => Err(format!("refused without saying '{w}': {e}")),
                    None => Ok(format!("refused: {}", e.replace(dir.path().to_str().unwrap(), "…"))),
                }
            }
            (Ok(Err(e)), Renders) => Err(format!("refused, expected to render: {e:#}")),
            (Ok(Ok(_)), Refused(_)) => Err("loaded, expected an error".to_string()),
            (Ok(Ok(scene)), Renders) => render_small(&gpu, &scene).map(|()| "renders".to_string()),
        };
        let seconds = start.elapsed();
        let outcome = outcome.and_then(|o| {
            if seconds > limit {
                Err(format!("took {seconds:?}"))
            } else {
                Ok(o)
            }
        });
        match outcome {
            Ok(o) => {
                // Files of one name (model.mtl, tex.png) say which break they hold.
                let text: String = String::from_utf8_lossy(&bytes[..bytes.len().min(28)])
                    .chars()
                    .map(|c| match c {
                        '\n' => '⏎',
                        c if c.is_control() || c == char::REPLACEMENT_CHARACTER => '·',
                        c => c,
                    })
                    .collect();
                let what = if broken == entry {
                    String::new()
                } else {
                    format!(" ({} B: `{text}`)", bytes.len())
                };
                table.push(format!("| `{broken}`{what} → `{entry}` | {} |", o.replace('\n', " ")))
            }
            Err(e) => failures.push(format!("{broken} → {entry}: {e}")),
        }
    }
    eprintln!("{}", table.join("\n"));
    assert!(table.len() + failures.len() >= 30, "the corpus has at least 30 files");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn render_small(gpu: &srrt::Gpu, scene: &srrt::Scene) -> Result<(), String> {
    let (w, h) = (32, 18);
    let mut r = Renderer::new(gpu, scene, w, h).map_err(|e| format!("renderer: {e:#}"))?;
    let view = scene.view(None).map_err(|e| format!("{e:#}"))?;
    let camera = Camera::new(view, w, h, scene.bounds());
    r.render(&camera, &view.name, Scenario::Selective)
        .map(|_| ())
        .map_err(|e| format!("render: {e:#}"))
}
