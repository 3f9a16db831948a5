//! The browser build (web/): headless Chromium loads the page (`scripts/web.sh --build-only`),
//! whose WebGPU runs on SwiftShader, and renders sphere and teapot at 320×180 in `selective`,
//! `full` and `bvh`; each canvas is within 0.1% perceptible pixels of the native frame of the
//! same settings (lavapipe, `srrt render`), and the page reports no error. Both snap the
//! G-buffer's vertices to 1/16 pixel (SwiftShader's rasterizer does, lavapipe's does not:
//! `--snap-vertices`, tests/devices.rs).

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

/// The native frame: `srrt render` on the default device.
fn native(scene: &str, scenario: &str, dir: &Path) -> image::RgbImage {
    let png = dir.join(format!("{scene}-{scenario}-native.png"));
    let (w, h) = (SIZE.0.to_string(), SIZE.1.to_string());
    let out = Command::new(env!("CARGO_BIN_EXE_srrt"))
        .args(["render", "--scene", scene, "--scenario", scenario, "--snap-vertices"])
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

#[test]
fn the_page_renders_every_scenario_as_the_native_renderer_does() {
    if let Some(reason) = missing() {
        common::skip(format!("the browser test: {reason}"));
        return;
    }
    let build = Command::new("scripts/web.sh")
        .arg("--build-only")
        .output()
        .expect("scripts/web.sh runs");
    assert!(build.status.success(), "{}", String::from_utf8_lossy(&build.stderr));

    let runs: Vec<(&str, &str)> = ["sphere", "teapot"]
        .into_iter()
        .flat_map(|scene| ["selective", "full", "bvh"].map(|scenario| (scene, scenario)))
        .collect();
    let queries: Vec<String> = runs
        .iter()
        .map(|(scene, scenario)| {
            format!(
                "scene={scene}&scenario={scenario}&width={}&height={}&snap=1",
                SIZE.0, SIZE.1
            )
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let capture = Command::new("node")
        .arg("web/test/capture.mjs")
        .arg(dir.path())
        .args(&queries)
        .output()
        .expect("node runs");
    eprintln!("{}", String::from_utf8_lossy(&capture.stderr));
    assert!(capture.status.success(), "the capture failed");
    let results: Vec<Value> = serde_json::from_slice(&std::fs::read(dir.path().join("results.json")).unwrap()).unwrap();
    assert_eq!(results.len(), runs.len());

    for (i, ((scene, scenario), result)) in runs.iter().zip(&results).enumerate() {
        let what = format!("{scene} {scenario} in the browser");
        assert_eq!(result["title"], "srrt: ready", "{what}: {result:#}");
        assert_eq!(
            result["errors"],
            Value::Array(vec![]),
            "{what}: the page reported errors"
        );
        let stats = &result["stats"];
        assert_eq!(stats["scenario"], *scenario, "{what}");
        assert_eq!(stats["scene"], *scene, "{what}");
        assert!(
            stats["adapter"].as_str().unwrap_or_default().contains("webgpu"),
            "{what}: ran on {}",
            stats["adapter"]
        );
        assert!(stats["traced_pixels"].as_u64().unwrap() > 0, "{what}: traced nothing");
        let page = image::open(dir.path().join(format!("{i}.png"))).unwrap().to_rgb8();
        assert_eq!(page.dimensions(), SIZE, "{what}");
        let (to_native, _) = compare(&native(scene, scenario, dir.path()), &page, None).unwrap();
        eprintln!(
            "{what}: {:.4}% perceptible against the native frame; first frame after {:.0} ms",
            to_native.perceptible_percent,
            result["firstFrameMs"].as_f64().unwrap_or(f64::NAN)
        );
        assert!(to_native.perceptible_percent <= 0.1, "{what}: {to_native}");
    }
}
