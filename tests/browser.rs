//! The browser build (web/): headless Chromium loads the page (`scripts/web.sh --build-only`),
//! whose WebGPU runs on SwiftShader, and renders sphere and teapot at 320×180 in every
//! scenario (`none`, `selective`, `full`, `bvh`; the paged lists and a moving scene once), a
//! GLB dropped onto it and Sponza served beside it; each canvas is within 0.1% perceptible
//! pixels of the native frame of the same settings (lavapipe, `srrt render`), and the page
//! reports no error. Both snap the G-buffer's vertices to 1/16 pixel (SwiftShader's rasterizer
//! does, lavapipe's does not: `--snap-vertices`, tests/devices.rs).

mod common;
use serde_json::Value;
use srrt::metrics::compare;
use std::path::{Path, PathBuf};
use std::process::Command;

const SIZE: (u32, u32) = (320, 180);

/// What the browser test needs that the machine may lack, or `None` when it has it all.
fn missing() -> Option<String> {
    let chromium = std::env::var_os("SRRT_CHROMIUM").map_or_else(|| PathBuf::from("/usr/bin/chromium"), PathBuf::from);
    if !chromium.exists() {
        return Some(format!(
            "{} is absent (Debian's chromium: scripts/setup.sh installs it)",
            chromium.display()
        ));
    }
    if Command::new("node").arg("--version").output().is_err() {
        return Some("node is absent (Node.js drives Chromium: scripts/setup.sh installs it)".into());
    }
    if !Path::new("web/test/node_modules/puppeteer-core").exists() {
        return Some("web/test/node_modules lacks puppeteer-core (scripts/test.sh runs `npm ci` there)".into());
    }
    None
}

/// The native frame of `scene` (a built-in name or a file): `srrt render` on the default device.
fn native(scene: &str, (scenario, layout): (&str, &str), dir: &Path) -> image::RgbImage {
    let name = Path::new(scene).file_stem().unwrap().to_string_lossy();
    let png = dir.join(format!("{name}-{scenario}-{layout}-native.png"));
    let (w, h) = (SIZE.0.to_string(), SIZE.1.to_string());
    let out = Command::new(env!("CARGO_BIN_EXE_srrt"))
        .args(["render", "--scene", scene, "--scenario", scenario, "--layout", layout])
        .arg("--snap-vertices")
        // The page's first frame: the same lobe samples, no denoiser's history.
        .args(["--warmup", "0"])
        .args(["--width", &w, "--height", &h, "--out"])
        .arg(&png)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .env_remove("SRRT_LIMITS")
        .env_remove("VK_ICD_FILENAMES")
        .output()
        .expect("srrt runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    image::open(&png).unwrap().to_rgb8()
}

/// Builds the page (once per test binary) and loads each of `queries` in Chromium: the
/// results and the canvases, in order.
fn capture(queries: &[String], dir: &Path) -> Vec<(Value, image::RgbImage)> {
    static BUILD: std::sync::Once = std::sync::Once::new();
    BUILD.call_once(|| {
        let build = Command::new("scripts/web.sh")
            .arg("--build-only")
            .output()
            .expect("scripts/web.sh runs");
        assert!(build.status.success(), "{}", String::from_utf8_lossy(&build.stderr));
    });
    let out = dir.join("capture");
    let capture = Command::new("node")
        .arg("web/test/capture.mjs")
        .arg(&out)
        .args(queries)
        .output()
        .expect("node runs");
    eprintln!("{}", String::from_utf8_lossy(&capture.stderr));
    assert!(capture.status.success(), "the capture failed");
    let results: Vec<Value> = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(results.len(), queries.len());
    results
        .into_iter()
        .enumerate()
        .map(|(i, r)| (r, image::open(out.join(format!("{i}.png"))).unwrap().to_rgb8()))
        .collect()
}

/// That the page rendered `scene` in `scenario` on WebGPU without an error; then that its
/// frame is within 0.1% perceptible pixels of `native`.
fn check_page(
    what: &str,
    (result, page): &(Value, image::RgbImage),
    (scene, scenario): (&str, &str),
    native: &image::RgbImage,
) {
    assert_eq!(result["title"], "srrt: ready", "{what}: {result:#}");
    assert_eq!(
        result["errors"],
        Value::Array(vec![]),
        "{what}: the page reported errors"
    );
    let stats = &result["stats"];
    assert_eq!(stats["scenario"], scenario, "{what}");
    assert_eq!(stats["scene"], scene, "{what}");
    assert!(
        stats["adapter"].as_str().unwrap_or_default().contains("webgpu"),
        "{what}: ran on {}",
        stats["adapter"]
    );
    assert_eq!(
        stats["traced_pixels"].as_u64().unwrap() > 0,
        scenario != "none",
        "{what}: traced {}",
        stats["traced_pixels"]
    );
    assert_eq!(page.dimensions(), SIZE, "{what}");
    let (to_native, _) = compare(native, page, None).unwrap();
    eprintln!(
        "{what}: {:.4}% perceptible against the native frame; first frame after {:.0} ms",
        to_native.perceptible_percent,
        result["firstFrameMs"].as_f64().unwrap_or(f64::NAN)
    );
    assert!(to_native.perceptible_percent <= 0.1, "{what}: {to_native}");
}

#[test]
fn the_page_renders_every_scenario_as_the_native_renderer_does() {
    if let Some(reason) = missing() {
        common::skip(format!("the browser test: {reason}"));
        return;
    }
    // (Scene, scenario, layout): every scenario on both scenes, the paged lists and a moving
    // scene (its first frame, at time 0) once.
    let mut runs: Vec<(&str, &str, &str)> = ["sphere", "teapot"]
        .into_iter()
        .flat_map(|scene| ["none", "selective", "full", "bvh"].map(|scenario| (scene, scenario, "packed")))
        .collect();
    runs.extend([
        ("sphere", "selective", "paged"),
        ("sphere-animated", "selective", "packed"),
    ]);
    let queries: Vec<String> = runs
        .iter()
        .map(|(scene, scenario, layout)| {
            format!(
                "scene={scene}&scenario={scenario}&layout={layout}&width={}&height={}&snap=1",
                SIZE.0, SIZE.1
            )
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let pages = capture(&queries, dir.path());
    for (&(scene, scenario, layout), page) in runs.iter().zip(&pages) {
        let what = format!("{scene} {scenario} ({layout}) in the browser");
        assert_eq!(page.0["stats"]["abuffer"]["layout"], layout, "{what}");
        let native = native(scene, (scenario, layout), dir.path());
        check_page(&what, page, (scene, scenario), &native);
    }
}

/// A GLB (a JSON and a binary chunk) of a red box on a mirror floor: the cube's mesh twice,
/// under two materials.
fn write_glb(dir: &Path) -> std::path::PathBuf {
    let (buffers, _) = common::write_cube(dir);
    let mut bin = std::fs::read(dir.join("box.bin")).unwrap();
    let buffers = buffers.replace(r#""uri": "box.bin", "#, "");
    let mesh = |material: u32| {
        format!(
            r#"{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": {material}}}]}}"#
        )
    };
    let mut json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0, 1]}}],
      "nodes": [{{"mesh": 0, "scale": [6, 0.1, 6], "translation": [0, -0.55, 0]}}, {{"mesh": 1, "translation": [0, 0.1, 0]}}],
      "meshes": [{}, {}],
      "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.9, 0.9, 0.9, 1], "metallicFactor": 1, "roughnessFactor": 0}}}},
                    {{"pbrMetallicRoughness": {{"baseColorFactor": [0.8, 0.1, 0.1, 1], "metallicFactor": 0, "roughnessFactor": 0.8}}}}],
      {buffers}}}"#,
        mesh(0),
        mesh(1)
    )
    .into_bytes();
    json.resize(json.len().next_multiple_of(4), b' ');
    bin.resize(bin.len().next_multiple_of(4), 0);
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    for part in [
        &b"glTF"[..],
        &2u32.to_le_bytes(),
        &(total as u32).to_le_bytes(),
        &(json.len() as u32).to_le_bytes(),
        b"JSON",
        &json,
        &(bin.len() as u32).to_le_bytes(),
        b"BIN\0",
        &bin,
    ] {
        glb.extend_from_slice(part);
    }
    let path = dir.join("mirror-box.glb");
    std::fs::write(&path, glb).unwrap();
    path
}

/// A GLB dropped onto the page, as a user would, loads; its frame is the native renderer's of
/// the same file.
#[test]
fn a_glb_dropped_on_the_page_renders_as_the_native_renderer_does() {
    if let Some(reason) = missing() {
        common::skip(format!("the browser test: {reason}"));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let glb = write_glb(dir.path());
    let query = format!(
        "scene=sphere&scenario=selective&width={}&height={}&snap=1&drop={}",
        SIZE.0,
        SIZE.1,
        glb.display()
    );
    let pages = capture(&[query], dir.path());
    let native = native(glb.to_str().unwrap(), ("selective", "packed"), dir.path());
    check_page("the dropped GLB", &pages[0], ("mirror-box", "selective"), &native);
}

/// Crytek Sponza, served beside the page (`scripts/web.sh` links it when `../shared/scenes`
/// has it): its OBJ, MTL and textures fetched by the page and read by the same loaders.
#[test]
fn sponza_served_beside_the_page_renders_as_the_native_renderer_does() {
    if let Some(reason) = missing() {
        common::skip(format!("the browser test: {reason}"));
        return;
    }
    if common::sponza_dir().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let query = format!(
        "scene=sponza&scenario=selective&width={}&height={}&snap=1",
        SIZE.0, SIZE.1
    );
    let pages = capture(&[query], dir.path());
    let native = native("sponza", ("selective", "packed"), dir.path());
    check_page("Sponza in the browser", &pages[0], ("sponza", "selective"), &native);
}
