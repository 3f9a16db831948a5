//! `scripts/gpu-bench.sh --quick` on this machine's adapter (lavapipe in CI), so that the script
//! a GPU machine runs cannot rot: every run writes its image and statistics, each image is
//! within the bound of the exact reference of the same frame, and summary.md holds the table.

use std::path::Path;
use std::process::Command;

const SCENES: [&str; 2] = ["sphere", "teapot"];
/// The runs per scene, as the script names them.
const RUNS: [&str; 7] = [
    "none",
    "full_packed",
    "full_paged",
    "selective_packed",
    "selective_paged",
    "bvh",
    "selective_packed_kept",
];

fn script(args: &[&Path]) -> std::process::Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Command::new(root.join("scripts/gpu-bench.sh"))
        .arg("--quick")
        .arg("--bin")
        .arg(env!("CARGO_BIN_EXE_srrt"))
        .args(args)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .expect("the script runs")
}

#[test]
fn the_quick_gpu_bench_renders_every_run_within_the_bound_of_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let (expected, out) = (dir.path().join("expected"), dir.path().join("out"));
    let made = script(&["--make-expected".as_ref(), &expected]);
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let ran = script(&["--expected".as_ref(), &expected, &out]);
    let log = format!(
        "{}\n{}",
        String::from_utf8_lossy(&ran.stdout),
        String::from_utf8_lossy(&ran.stderr)
    );
    assert!(ran.status.success(), "{log}");

    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let rows: Vec<&str> = summary.lines().filter(|l| l.starts_with("| ")).collect();
    assert!(rows[0].starts_with("| run | scene | scenario |") && rows[0].contains("| total | perceptible % |"));
    assert_eq!(rows.len(), 1 + SCENES.len() * RUNS.len(), "{summary}");
    for scene in SCENES {
        for run in RUNS {
            let name = format!("{scene}_{run}");
            let image = image::open(out.join(format!("{name}.png"))).unwrap();
            assert_eq!((image.width(), image.height()), (480, 270), "{name}");
            let stats: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join(format!("{name}.stats.json"))).unwrap())
                    .unwrap();
            assert_eq!(stats["scene"], scene);
            assert_eq!(stats["scenario"], run.split('_').next().unwrap(), "{name}");
            let compared: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join(format!("{name}.compare.json"))).unwrap())
                    .unwrap();
            let p = compared["perceptible_percent"].as_f64().unwrap();
            assert!(p <= 0.55, "{name}: {p}% perceptible against the reference");
            let row = rows.iter().find(|r| r.starts_with(&format!("| {name} |"))).unwrap();
            assert!(row.ends_with(&format!(" {p:.4} |")), "{row}");
        }
    }
}
