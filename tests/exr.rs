//! OpenEXR output: the linear frame before sRGB encoding, and the AOVs beside it, read back
//! equal to what the renderer holds; the command line refuses other extensions and `compare`
//! reads EXR.

mod common;
use srrt::color::encode_srgb8;
use srrt::render::frame::aov::{Aov, exr_channels};
use srrt::{Camera, Renderer, Scenario};
use std::collections::HashMap;

/// Every channel of an EXR file by name, as f32.
fn read_channels(path: &std::path::Path) -> HashMap<String, Vec<f32>> {
    use exr::prelude::*;
    let image = read_all_flat_layers_from_file(path).unwrap();
    let layer = &image.layer_data[0];
    layer
        .channel_data
        .list
        .iter()
        .map(|c| {
            let values = match &c.sample_data {
                FlatSamples::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
                FlatSamples::F32(v) => v.clone(),
                FlatSamples::U32(v) => v.iter().map(|&u| u as f32).collect(),
            };
            (c.name.to_string(), values)
        })
        .collect()
}

#[test]
fn exr_round_trip_holds_the_linear_frame_and_the_aovs() {
    let scene = srrt::scene::load("sphere").unwrap();
    let gpu = common::gpu();
    let (w, h) = (96, 54);
    let mut r = Renderer::new(&gpu, &scene, w, h).unwrap();
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, w, h, scene.bounds());
    r.render(&camera, &view.name, Scenario::Selective).unwrap();
    let all = [Aov::Normal, Aov::Depth, Aov::Reflectivity, Aov::Reflection, Aov::Mask];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frame.exr");
    srrt::output::save_exr(&path, w, h, exr_channels(&r, &camera, &all).unwrap()).unwrap();
    let back = read_channels(&path);

    // The colour: the linear frame, bit for bit (it is half precision on the GPU already), and
    // the 8-bit output is that frame sRGB-encoded (within the rounding of half precision).
    let linear = r.read_linear_output().unwrap();
    let srgb = r.read_output().unwrap();
    for (c, name) in ["R", "G", "B", "A"].iter().enumerate() {
        let expected: Vec<f32> = linear.iter().map(|p| p[c]).collect();
        assert!(back[*name] == expected, "channel {name} is the linear frame");
    }
    let mut off = 0;
    for (i, p) in linear.iter().enumerate() {
        let encoded = encode_srgb8(glam::Vec3::new(p[0], p[1], p[2]));
        let shown = &srgb.as_raw()[i * 4..i * 4 + 3];
        for c in 0..3 {
            let d = (encoded[c] as i32 - shown[c] as i32).abs();
            assert!(d <= 1, "pixel {i}: {encoded:?} vs {shown:?}");
            off += (d > 0) as u32;
        }
    }
    assert!(off < w * h / 4, "{off} channels off by one");

    // The AOVs: the G-buffer's, the reflective mask, depth along the view, the reflections.
    let g = r.read_gbuffer().unwrap();
    let mask = g.reflective_mask();
    let close = |a: f32, b: f32| (a - b).abs() <= 1e-3 * b.abs().max(1.0);
    let forward = (view.target - view.eye).normalize();
    let (mut reflected, mut reflective) = (0, 0);
    for (i, &[px, py, pz, id]) in g.position_id.iter().enumerate() {
        let covered = id >= 0.0;
        for (c, axis) in ["X", "Y", "Z"].iter().enumerate() {
            let n = if covered { g.normal_material[i][c] } else { 0.0 };
            assert!(close(back[&format!("normal.{axis}")][i], n), "normal at {i}");
        }
        let depth = back["depth.Z"][i];
        if covered {
            let expected = (glam::Vec3::new(px, py, pz) - view.eye).dot(forward);
            assert!(
                (depth - expected).abs() <= 1e-3 * expected.abs().max(1.0),
                "{depth} vs {expected}"
            );
        } else {
            assert_eq!(depth, f32::INFINITY);
        }
        let r_expected = if covered { g.diffuse_reflectivity[i][3] } else { 0.0 };
        assert!(close(back["reflectivity.Y"][i], r_expected));
        let is_reflective = mask.as_raw()[i] == 255;
        assert_eq!(back["mask.Y"][i], if is_reflective { 1.0 } else { 0.0 });
        let reflection = [
            back["reflection.R"][i],
            back["reflection.G"][i],
            back["reflection.B"][i],
        ];
        if is_reflective {
            reflective += 1;
            reflected += reflection.iter().any(|&v| v > 0.0) as u32;
        } else {
            assert_eq!(reflection, [0.0; 3], "no reflection off the reflective pixels");
        }
    }
    assert!(
        reflective > 0 && reflected > reflective * 9 / 10,
        "{reflected} of {reflective}"
    );
}

#[test]
fn the_command_line_writes_exr_refuses_other_extensions_and_compares_exr() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let size = ["--width", "64", "--height", "36"];
    for (command, stem) in [("render", "frame"), ("reference", "truth")] {
        for ext in ["png", "exr"] {
            let out = path(&format!("{stem}.{ext}"));
            let run = common::srrt(&[&[command, "--out", out.as_str()], &size[..]].concat());
            assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        }
        let exr = std::fs::read(path(&format!("{stem}.exr"))).unwrap();
        assert_eq!(&exr[..4], &[0x76, 0x2f, 0x31, 0x01], "{command}: an OpenEXR file");
        // The EXR, encoded for comparison, is the PNG's frame.
        let run = common::srrt(&[
            "compare",
            "--json",
            &path(&format!("{stem}.png")),
            &path(&format!("{stem}.exr")),
        ]);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let c: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        assert_eq!(c["perceptible"], 0, "{command}: {c}");
    }
    for bad in ["frame.jpg", "frame"] {
        let run = common::srrt(&[&["render", "--out", path(bad).as_str()], &size[..]].concat());
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(
            !run.status.success() && err.contains(bad) && err.contains(".png") && err.contains(".exr"),
            "{err}"
        );
    }
    let run = common::srrt(&[
        "compare",
        &path("frame.png"),
        &path("frame.png"),
        "--diff",
        &path("flip.exr"),
    ]);
    assert!(String::from_utf8_lossy(&run.stderr).contains("written as PNG"));
}
