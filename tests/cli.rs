//! The command line as a user runs it: its contract (docs/ARCHITECTURE.md, README.md).

use std::path::Path;
use std::process::Command;

fn srrt(args: &[&str]) -> std::process::Output {
    srrt_env(args, &[])
}

fn srrt_env(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_srrt"));
    cmd.args(args).env("XDG_RUNTIME_DIR", std::env::temp_dir());
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("srrt runs")
}

#[test]
fn render_writes_image_and_stats() {
    let dir = tempfile::tempdir().unwrap();
    let (png, json) = (dir.path().join("out/sphere.png"), dir.path().join("sphere.json"));
    let out = srrt(&[
        "render",
        "--scenario",
        "none",
        "--width",
        "160",
        "--height",
        "90",
        "--out",
        png.to_str().unwrap(),
        "--stats",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (160, 90));
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(stats["scenario"], "none");
    assert_eq!(stats["scene"], "sphere", "the default scene");
    assert_eq!(
        (stats["width"].as_u64(), stats["height"].as_u64()),
        (Some(160), Some(90))
    );
    for pass in ["gbuffer", "shade", "total"] {
        assert!(stats["timings_ms"][pass].as_f64().unwrap() >= 0.0, "timings_ms.{pass}");
    }
    for axis in ["x", "y", "z"] {
        for key in ["entries", "used_bytes", "allocated_bytes", "waste_bytes"] {
            assert!(stats["abuffer"][axis][key].is_u64(), "abuffer.{axis}.{key}");
        }
    }
    assert!(stats["abuffer"]["overflow"].is_u64());
    assert!(stats["voxels"]["resolution"].is_u64() && stats["voxels"]["filled"].is_u64());
    assert!(stats["reflective_pixels"].as_u64().unwrap() > 0);
    assert_eq!(stats["traced_pixels"], 0, "scenario none traces nothing");
}

#[test]
fn selective_builds_and_measures_the_representation() {
    let dir = tempfile::tempdir().unwrap();
    let (png, json) = (dir.path().join("t.png"), dir.path().join("t.json"));
    let out = srrt(&[
        "render",
        "--scene",
        "teapot",
        "--scenario",
        "selective",
        "--width",
        "64",
        "--height",
        "36",
        "--voxels",
        "32",
        "--abuffer",
        "256",
        // The measured frame (after the warm-up) rebuilds, as the paper measures.
        "--refresh",
        "all",
        "--debug",
        "voxels",
        "--debug",
        "abuffer",
        "--out",
        png.to_str().unwrap(),
        "--stats",
        json.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(stats["abuffer"]["resolution"], 256);
    assert_eq!(stats["abuffer"]["layout"], "packed");
    assert_eq!(stats["abuffer"]["entry_bytes"], 8, "the packed layout's lean entries");
    assert_eq!(stats["device"]["limits"], "adapter");
    assert_eq!(stats["voxels"]["resolution"], 32);
    assert_eq!(stats["traced_pixels"], stats["reflective_pixels"]);
    assert!(stats["traced_pixels"].as_u64().unwrap() > 0);
    for group in ["construction", "deferred", "ray_tracing", "others", "total"] {
        assert!(stats["table2_ms"][group].as_f64().unwrap() > 0.0, "table2_ms.{group}");
    }
    assert!(stats["voxels"]["filled"].as_u64().unwrap() > 0);
    for axis in ["x", "y", "z"] {
        let a = &stats["abuffer"][axis];
        assert!(a["entries"].as_u64().unwrap() > 0, "{axis}");
        assert!(a["allocated_bytes"].as_u64().unwrap() >= a["used_bytes"].as_u64().unwrap());
    }
    for pass in ["voxels", "abuffers"] {
        assert!(stats["timings_ms"][pass].as_f64().is_some(), "{pass} is timed");
    }
    for (name, w, h) in [("t_voxels.png", 3 * 256, 256), ("t_abuffer.png", 3 * 256, 256)] {
        let img = image::open(dir.path().join(name)).unwrap();
        assert_eq!((img.width(), img.height()), (w, h), "{name}");
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[[object]]\nshape = 3\n").unwrap();
    let png = dir.path().join("x.png");
    for args in [
        vec![
            "render",
            "--scene",
            bad.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
        ],
        vec![
            "render",
            "--scene",
            "sphere",
            "--view",
            "nowhere",
            "--out",
            png.to_str().unwrap(),
        ],
        vec!["render", "--width", "0", "--out", png.to_str().unwrap()],
        vec!["--adapter", "no such adapter", "info"],
    ] {
        let out = srrt(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("error: ") && !err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn info_names_the_adapter_and_limits() {
    let out = srrt(&["info"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("adapter:") && text.contains("TIMESTAMP_QUERY") && text.contains("max storage buffer binding"),
        "{text}"
    );
}

/// `--limits webgpu` (or SRRT_LIMITS) opens the device with exactly WebGPU's defaults and
/// only WebGPU's features; anything else is refused by name.
#[test]
fn limits_open_the_device_with_webgpus_defaults() {
    let text = |out: &std::process::Output| String::from_utf8_lossy(&out.stdout).into_owned();
    for out in [
        srrt(&["info", "--limits", "webgpu"]),
        srrt_env(&["info"], &[("SRRT_LIMITS", "webgpu")]),
    ] {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let t = text(&out);
        assert!(t.contains("limits:   webgpu"), "{t}");
        // wgpu::Limits::default(): 128 MiB per storage binding, 256 MiB per buffer, 8 storage
        // buffers per stage; timestamps inside encoders are native only.
        assert!(t.contains("max storage buffer binding:  128 MiB"), "{t}");
        assert!(t.contains("max buffer size:             256 MiB"), "{t}");
        assert!(t.contains("storage buffers per stage:   8\n"), "{t}");
        assert!(t.contains("TIMESTAMP_QUERY_INSIDE_ENCODERS: no"), "{t}");
    }
    let t = text(&srrt(&["info"]));
    assert!(t.contains("limits:   adapter"), "{t}");
    for (args, env, says) in [
        (
            &["info", "--limits", "browser"][..],
            None,
            "expected 'adapter' or 'webgpu'",
        ),
        (
            &["info"][..],
            Some("browser"),
            "SRRT_LIMITS: limits 'browser': expected 'adapter' or 'webgpu'",
        ),
    ] {
        let out = match env {
            Some(v) => srrt_env(args, &[("SRRT_LIMITS", v)]),
            None => srrt(args),
        };
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(says), "{err}");
    }
}

#[test]
fn wall_clock_timings_without_timestamp_queries() {
    let dir = tempfile::tempdir().unwrap();
    let (png, json) = (dir.path().join("a.png"), dir.path().join("a.json"));
    let args = [
        "render",
        "--width",
        "64",
        "--height",
        "64",
        // Every pass of the measured frame, construction included.
        "--refresh",
        "all",
        "--out",
        png.to_str().unwrap(),
        "--stats",
        json.to_str().unwrap(),
    ];
    let out = srrt_env(&args, &[("SRRT_NO_TIMESTAMPS", "1")]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(stats["timing_source"], "wall_clock");
    let timings = stats["timings_ms"].as_object().unwrap();
    let passes: Vec<f64> = timings
        .iter()
        .filter(|(k, _)| *k != "total")
        .map(|(_, v)| v.as_f64().unwrap())
        .collect();
    assert!(
        passes.len() >= 6 && passes.iter().all(|&ms| ms > 0.0),
        "every pass timed: {timings:?}"
    );
    let total = timings["total"].as_f64().unwrap();
    assert!(
        (total - passes.iter().sum::<f64>()).abs() < 1e-6,
        "total = sum of the passes"
    );
}

#[test]
fn frames_write_a_numbered_sequence_and_json_lines() {
    let dir = tempfile::tempdir().unwrap();
    let (png, stats) = (dir.path().join("seq/moon.png"), dir.path().join("seq/moon.jsonl"));
    std::fs::create_dir_all(dir.path().join("seq")).unwrap();
    let args = [
        "render",
        "--scene",
        "sphere-animated",
        "--width",
        "64",
        "--height",
        "36",
        "--abuffer",
        "128",
        "--frames",
        "3",
        "--fps",
        "4",
        "--time",
        "1",
        "--out",
        png.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ];
    let out = srrt(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for i in 0..3 {
        let frame = image::open(dir.path().join(format!("seq/moon_{i:04}.png"))).unwrap();
        assert_eq!((frame.width(), frame.height()), (64, 36));
    }
    assert!(!png.exists(), "a sequence writes numbered frames only");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&stats)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    for (i, line) in lines.iter().enumerate() {
        assert_eq!(line["frame"], i);
        assert_eq!(line["time"].as_f64().unwrap(), 1.0 + i as f64 / 4.0);
        assert!(
            line["timings_ms"]["animate"].as_f64().unwrap() > 0.0,
            "the animation pass ran"
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("3 frames") && text.contains("p95"), "{text}");
}

/// A clean headless run prints no line that starts with "error", even where the environment
/// names no XDG runtime directory (Mesa's drivers complain about it through libwayland).
#[test]
fn a_clean_headless_run_prints_no_error() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("quiet.png");
    let out = Command::new(env!("CARGO_BIN_EXE_srrt"))
        .args([
            "render",
            "--scenario",
            "selective",
            "--width",
            "64",
            "--height",
            "36",
            "--abuffer",
            "128",
        ])
        .args(["--out", png.to_str().unwrap()])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .expect("srrt runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for stream in [&out.stdout, &out.stderr] {
        let text = String::from_utf8_lossy(stream);
        assert!(
            !text.lines().any(|l| l.trim_start().to_lowercase().starts_with("error")),
            "{text}"
        );
    }
}

/// Scenario `bvh` (the contract: `bvh.build_ms`, `bvh.nodes`, `bvh.bytes`) and Embree on the
/// same rays (`reference --reflection-rays`): both trace the reflective pixels.
#[test]
fn bvh_and_embree_trace_the_reflective_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let (png, json) = (dir.path().join("bvh.png"), dir.path().join("bvh.json"));
    let size = ["--width", "160", "--height", "90"];
    let mut args = vec!["render", "--scenario", "bvh", "--out", png.to_str().unwrap()];
    args.extend(["--stats", json.to_str().unwrap()]);
    args.extend(size);
    let out = srrt(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(stats["scenario"], "bvh");
    let bvh = &stats["bvh"];
    assert!(bvh["build_ms"].as_f64().unwrap() > 0.0, "{bvh}");
    let nodes = bvh["nodes"].as_u64().unwrap();
    assert!(nodes > 1000 && bvh["bytes"].as_u64().unwrap() >= 64 * nodes, "{bvh}");
    let reflective = stats["reflective_pixels"].as_u64().unwrap();
    assert!(reflective > 0);
    assert_eq!(stats["traced_pixels"].as_u64(), Some(reflective));
    assert!(stats["trace"]["nodes_visited"].as_u64().unwrap() > reflective);
    // The abuffer is not built: no construction but the tree's (kept after the warm-up).
    assert_eq!(stats["abuffer"]["resolution"], 0);

    let rays_json = dir.path().join("rays.json");
    let mut args = vec!["reference", "--reflection-rays", "--stats", rays_json.to_str().unwrap()];
    args.extend(size);
    let out = srrt(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("Mrays/s"));
    let rays: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&rays_json).unwrap()).unwrap();
    assert_eq!(rays["rays"].as_u64(), Some(reflective), "the same rays: {rays}");
    let hits = rays["hits"].as_u64().unwrap();
    assert!(hits > 0 && hits <= reflective, "{rays}");
    assert!(rays["mrays_per_s"].as_f64().unwrap() > 0.0);
}

/// A GPU validation error is an error: one sentence naming where in the frame, a non-zero
/// exit, no panic (wgpu's default handler would panic).
#[test]
fn a_gpu_error_is_a_clean_error() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("e.png");
    let args = [
        "render",
        "--width",
        "64",
        "--height",
        "36",
        "--out",
        png.to_str().unwrap(),
    ];
    let out = srrt_env(&args, &[("SRRT_TEST_GPU_ERROR", "1")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let line = err.lines().find(|l| l.starts_with("error:")).expect("an error line");
    assert!(
        line.contains("the GPU reported an error") && line.contains("pass 'gbuffer'"),
        "{line}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!png.exists(), "no image from a failed frame");
    let ok = srrt(&args);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
}

/// `--eye --target --fov` set the camera: the scene's own view given on the command line renders
/// the same image as the view itself (render and reference), another eye another image, and a
/// malformed point is refused with what was expected.
#[test]
fn the_camera_can_be_set_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let view = srrt::scene::load("sphere").unwrap().view(None).unwrap().clone();
    let point = |p: glam::Vec3| format!("{},{},{}", p.x, p.y, p.z);
    let (eye, target, fov) = (point(view.eye), point(view.target), view.fov_y_deg.to_string());
    for command in ["render", "reference"] {
        let image = |name: &str, camera: &[&str]| {
            let out = dir.path().join(format!("{command}_{name}.png"));
            let mut args = vec![
                command,
                "--width",
                "64",
                "--height",
                "36",
                "--out",
                out.to_str().unwrap(),
            ];
            if command == "render" {
                args.extend(["--scenario", "none"]);
            }
            args.extend(camera);
            let run = srrt(&args);
            assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
            image::open(&out).unwrap().to_rgb8()
        };
        let own = image("own", &[]);
        let given = image("given", &["--eye", &eye, "--target", &target, "--fov", &fov]);
        assert!(
            own == given,
            "{command}: the view's own camera given by flags renders the same"
        );
        let moved = image("moved", &["--eye", "0,3,6"]);
        assert!(own != moved, "{command}: --eye moves the camera");
        let narrow = image("narrow", &["--fov", "20"]);
        assert!(own != narrow, "{command}: --fov changes the field of view");
    }
    let bad = srrt(&["render", "--eye", "1,2", "--out", "x.png"]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("--eye") && err.contains("X,Y,Z"), "{err}");
    let bad = srrt(&[
        "render", "--fov", "200", "--width", "8", "--height", "8", "--out", "x.png",
    ]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--fov must be between 0 and 180"));
}

/// The viewer's camera print (`View::toml_block`) pasted into a scene file is that view again.
#[test]
fn a_printed_view_block_reads_back_as_the_same_view() {
    let mut view = srrt::scene::load("sphere").unwrap().view(None).unwrap().clone();
    view.name = "pasted".into();
    view.eye += glam::Vec3::new(0.125, -0.5, 0.3);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("scene.toml");
    let text = format!(
        "[[object]]\nshape = \"quad\"\nmaterial = \"m\"\n[material.m]\ndiffuse = [0.5, 0.5, 0.5]\n{}",
        view.toml_block()
    );
    std::fs::write(&file, text).unwrap();
    let scene = srrt::scene::load(file.to_str().unwrap()).unwrap();
    let back = scene.view(Some("pasted")).unwrap();
    assert_eq!(
        (back.eye, back.target, back.up, back.fov_y_deg),
        (view.eye, view.target, view.up, view.fov_y_deg)
    );
}

/// The reference's work is bounded: an image beyond the largest side, or too many samples, is
/// refused at once.
#[test]
fn the_reference_refuses_unbounded_work() {
    for args in [["--width", "20000", "--spp", "1"], ["--width", "64", "--spp", "100000"]] {
        let out = srrt(&[&["reference", "--height", "8", "--out", "x.png"], &args[..]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("beyond the reference's bounds"),
            "{err}"
        );
    }
}

/// Counts of frames and times are checked as the command line is read: `--frames 0` or
/// `--repeat 0` is refused (it rendered one frame), and so is a time that is not a finite number
/// (`--time NaN` reached the animation and ended in an absurd A-buffer estimate).
#[test]
fn zero_frames_and_times_that_are_not_numbers_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let png = png.to_str().unwrap();
    let bench = dir.path().join("bench");
    let cases: [(&[&str], &str); 7] = [
        (&["render", "--frames", "0", "--out", png], "--frames"),
        (&["render", "--repeat", "0", "--out", png], "--repeat"),
        (
            &["bench", "--quick", "--repeat", "0", "--out", bench.to_str().unwrap()],
            "--repeat",
        ),
        (&["view", "--screenshot", png, "--frames", "0"], "--frames"),
        (&["render", "--time", "NaN", "--out", png], "finite number"),
        (&["render", "--time", "inf", "--out", png], "finite number"),
        (
            &[
                "reference",
                "--time",
                "NaN",
                "--width",
                "8",
                "--height",
                "8",
                "--out",
                png,
            ],
            "finite number",
        ),
    ];
    for (args, says) in cases {
        let out = srrt(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} ran");
        assert!(err.contains(says) && !err.contains("panicked"), "{args:?}: {err}");
        assert!(!Path::new(png).exists() && !bench.exists(), "{args:?} wrote something");
    }
}

/// A paged pool that overflowed asks for more pages than the lists need (a fragment that finds
/// it full asks again), so that request alone must not refuse a frame: all-axes lists that fit
/// in WebGPU's one 128 MiB binding (about 98 MiB of pages at M = 384) but asked for 227 MiB
/// from the first, small pool render, grown to the binding's size.
#[test]
fn an_overflowing_pool_grows_to_the_bindings_before_it_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let (png, json) = (dir.path().join("full.png"), dir.path().join("full.json"));
    #[rustfmt::skip]
    let out = srrt(&[
        "render", "--scene", "sphere", "--scenario", "full", "--layout", "paged",
        "--limits", "webgpu", "--abuffer", "384", "--width", "64", "--height", "36",
        "--warmup", "0", "--out", png.to_str().unwrap(), "--stats", json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let abuffer = &stats["abuffer"];
    assert!(
        abuffer["regrowths"].as_u64().unwrap() >= 1,
        "the first pool must have overflowed: {abuffer}"
    );
    assert_eq!(abuffer["overflow"], 0, "{abuffer}");
    assert!(abuffer["pool_bytes"].as_u64().unwrap() <= 128 << 20, "{abuffer}");
}
