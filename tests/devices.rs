//! The same images on every device the renderer may meet: the default one (lavapipe without a
//! GPU), the same within exactly WebGPU's default limits (`--limits webgpu`), and SwiftShader,
//! Google's CPU Vulkan — a second conformant implementation, whose fragment shaders run on many
//! threads at once (lavapipe's one at a time) and whose 10 storage buffers per stage refused
//! every tracing scenario before issue 30. Each frame is rendered by the `srrt` binary in a
//! process of its own, so that each sees the Vulkan drivers it is given (the loader reads
//! `VK_ICD_FILENAMES` once, when it starts).

mod common;
use image::RgbImage;
use serde_json::Value;
use srrt::metrics::compare;
use std::path::{Path, PathBuf};

/// Debian's SwiftShader manifest (package chromium-common; `scripts/setup.sh` installs it), or
/// the one `SRRT_SWIFTSHADER_ICD` names.
fn swiftshader_icd() -> Option<PathBuf> {
    let path = std::env::var_os("SRRT_SWIFTSHADER_ICD")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/lib/chromium/vk_swiftshader_icd.json"));
    path.exists().then_some(path)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Device<'a> {
    /// What the loader finds by itself, all its limits.
    Default,
    /// The same adapter opened with exactly `wgpu::Limits::default()`.
    WebgpuLimits,
    /// SwiftShader alone (its manifest).
    SwiftShader(&'a Path),
}

const SIZE: (u32, u32) = (320, 180);

/// One frame of `scene`'s default view rendered by `srrt render` on `device` and its
/// statistics (checked to say that it ran where it was sent), or what `srrt` said when it
/// refused.
fn render(
    scene: &str,
    (scenario, layout, screen_space): (&str, &str, &str),
    device: Device,
    dir: &Path,
) -> Result<(RgbImage, Value), String> {
    let name = format!("{scene}-{scenario}-{layout}-{screen_space}-{}", device_name(device));
    let (png, json) = (dir.join(format!("{name}.png")), dir.join(format!("{name}.json")));
    let (w, h) = (SIZE.0.to_string(), SIZE.1.to_string());
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_srrt"));
    cmd.args(["render", "--scene", scene, "--scenario", scenario, "--layout", layout])
        .args(["--screen-space", screen_space])
        .args(["--width", &w, "--height", &h, "--abuffer", "512", "--snap-vertices"])
        .arg("--out")
        .arg(&png)
        .arg("--stats")
        .arg(&json)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .env_remove("SRRT_ADAPTER")
        .env_remove("SRRT_LIMITS");
    match device {
        Device::Default => {
            cmd.env_remove("VK_ICD_FILENAMES");
        }
        Device::WebgpuLimits => {
            cmd.env_remove("VK_ICD_FILENAMES").args(["--limits", "webgpu"]);
        }
        Device::SwiftShader(icd) => {
            cmd.env("VK_ICD_FILENAMES", icd);
        }
    }
    let out = cmd.output().expect("srrt runs");
    if !out.status.success() {
        return Err(format!("{name}: {}", String::from_utf8_lossy(&out.stderr)));
    }
    let stats: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let adapter = stats["adapter"].as_str().unwrap_or_default();
    let limits = stats["device"]["limits"].as_str().unwrap_or_default();
    assert_eq!(
        limits,
        if device == Device::WebgpuLimits {
            "webgpu"
        } else {
            "adapter"
        },
        "{name}"
    );
    if let Device::SwiftShader(_) = device {
        assert!(adapter.contains("SwiftShader"), "{name} ran on {adapter}");
    }
    Ok((image::open(&png).unwrap().to_rgb8(), stats))
}

/// Bytes of A-buffer entries a frame needed (paged: the pages it asked for).
fn entry_bytes(stats: &Value) -> u64 {
    let a = &stats["abuffer"];
    match a["layout"].as_str() {
        Some("paged") => a["requested_pages"].as_u64().unwrap() * 4 * a["entry_bytes"].as_u64().unwrap(),
        _ => {
            ["x", "y", "z"]
                .iter()
                .map(|axis| a[axis]["entries"].as_u64().unwrap())
                .sum::<u64>()
                * a["entry_bytes"].as_u64().unwrap()
        }
    }
}

fn device_name(device: Device) -> &'static str {
    match device {
        Device::Default => "default",
        Device::WebgpuLimits => "webgpu",
        Device::SwiftShader(_) => "swiftshader",
    }
}

/// Every scenario in both layouts (`none` and `bvh` build no A-buffers: once) on each device:
/// within 0.05% perceptible pixels of the default device's image, and as close to the exact
/// reference as that one (±0.05 points); the traced ones within the paper's 0.55% of it. Every
/// frame snaps the G-buffer's vertices to 1/16 pixel (`--snap-vertices`), so that lavapipe
/// (which rasterizes at 1/256) and SwiftShader (at 1/16) rasterize the same vertices: without
/// it a silhouette pixel whose centre lies near a triangle's edge goes to different triangles,
/// 0.085% of the teapot's pixels in `full` at 320×180 (0.045% at 640×360); with it, at most
/// 0.009% (where the two drivers' arithmetic differs in the last bits). Within WebGPU's limits the entries have one 128 MiB binding: a frame that needs
/// more is refused, saying so.
fn check(scene_name: &str) {
    let swiftshader = swiftshader_icd();
    let mut devices = vec![Device::WebgpuLimits];
    match &swiftshader {
        Some(icd) => devices.push(Device::SwiftShader(icd)),
        None => common::skip(
            "SwiftShader is not installed (/usr/lib/chromium/vk_swiftshader_icd.json, Debian's chromium-common: \
             scripts/setup.sh installs it); checked --limits webgpu only",
        ),
    }
    let scene = srrt::scene::load(scene_name).unwrap();
    let reference = common::reference(&scene, SIZE.0, SIZE.1);
    let dir = tempfile::tempdir().unwrap();
    // (Scenario, layout, screen space first.)
    let runs = [
        ("none", "packed", "off"),
        ("full", "packed", "off"),
        ("full", "paged", "off"),
        ("selective", "packed", "off"),
        ("selective", "paged", "off"),
        ("bvh", "packed", "off"),
        ("selective", "packed", "on"),
        ("bvh", "packed", "on"),
    ];
    for run in runs {
        let (scenario, layout, screen_space) = run;
        let (base, base_stats) = render(scene_name, run, Device::Default, dir.path()).unwrap();
        let (base_to_reference, _) = compare(&reference, &base, None).unwrap();
        if scenario != "none" {
            assert!(
                base_to_reference.perceptible_percent <= 0.55,
                "{scene_name} {scenario} {layout}: {base_to_reference}"
            );
        }
        for &device in &devices {
            let image = match render(scene_name, run, device, dir.path()) {
                Ok((image, _)) => image,
                Err(refusal) if device == Device::WebgpuLimits && entry_bytes(&base_stats) > 128 << 20 => {
                    eprintln!("{refusal}");
                    assert!(refusal.contains("more than the 128 MiB"), "{refusal}");
                    continue;
                }
                Err(refusal) => panic!("{refusal}"),
            };
            let (to_base, _) = compare(&base, &image, None).unwrap();
            let (to_reference, _) = compare(&reference, &image, None).unwrap();
            let what = format!(
                "{scene_name} {scenario} {layout} (screen space {screen_space}) on {}",
                device_name(device)
            );
            eprintln!(
                "{what}: {:.4}% perceptible against the default device's, {:.4}% against the reference ({:.4}% there)",
                to_base.perceptible_percent, to_reference.perceptible_percent, base_to_reference.perceptible_percent
            );
            assert!(to_base.perceptible_percent <= 0.05, "{what}: {to_base}");
            assert!(
                (to_reference.perceptible_percent - base_to_reference.perceptible_percent).abs() <= 0.05,
                "{what}: {to_reference} against the reference, the default device {base_to_reference}"
            );
        }
    }
}

#[test]
fn every_scenario_renders_alike_on_every_device_sphere() {
    check("sphere");
}

#[test]
fn every_scenario_renders_alike_on_every_device_teapot() {
    check("teapot");
}
