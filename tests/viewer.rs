//! The viewer in a real window, under a virtual X server (`xvfb-run`, which the setup
//! installs): `--screenshot` renders frames in the window and saves the last one.

use std::process::Command;

/// The paper's scenario, and the peer `bvh`: the viewer switches to it like the others.
#[test]
fn the_viewer_renders_in_a_window_and_takes_a_screenshot() {
    if Command::new("xvfb-run").arg("--help").output().is_err() {
        // scripts/setup.sh installs it; say so rather than pass silently.
        panic!("xvfb-run is missing: run ./scripts/setup.sh (it installs xvfb)");
    }
    for scenario in ["selective", "bvh"] {
        screenshot(scenario);
    }
}

fn screenshot(scenario: &str) {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("shot.png");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24"])
        .arg(env!("CARGO_BIN_EXE_srrt"))
        .args([
            "view",
            "--scene",
            "sphere-animated",
            "--width",
            "200",
            "--height",
            "120",
            "--abuffer",
            "256",
            "--scenario",
            scenario,
        ])
        .arg("--screenshot")
        .arg(&shot)
        .args(["--frames", "3"])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .expect("xvfb-run runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{scenario}: {err}");
    let image = image::open(&shot).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (200, 120));
    let first = image.get_pixel(0, 0);
    let distinct = image.pixels().filter(|p| *p != first).count();
    assert!(
        distinct > 200 * 120 / 2,
        "{scenario}: a blank screenshot: {distinct} pixels differ from the corner"
    );
}
