//! `srrt bench --quick`: a smoke test of the experiments (files written, values sane). Timings
//! are never asserted: they are what the bench measures.

use std::path::Path;
use std::process::Command;

fn srrt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_srrt"))
        .args(args)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .expect("srrt runs")
}

fn json(dir: &Path, name: &str) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
    serde_json::from_str::<serde_json::Value>(&text)
        .unwrap()
        .as_array()
        .unwrap()
        .clone()
}

#[test]
fn quick_bench_writes_every_table_chart_and_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    // A scene that cannot be loaded is skipped up front, and the report says so.
    let run = srrt(&[
        "bench",
        "--quick",
        "--scenes",
        "sphere,nowhere.obj",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));

    for name in [
        "table1",
        "figure5",
        "table2",
        "table3",
        "coverage",
        "coverage_fit",
        "figure8",
        "peers",
        "refresh",
    ] {
        let csv = std::fs::read_to_string(out.join(format!("{name}.csv"))).unwrap();
        let rows = json(&out, name);
        assert!(!rows.is_empty(), "{name}");
        assert_eq!(
            csv.lines().count(),
            rows.len() + 1,
            "{name}: a header and one line per row"
        );
    }
    for chart in ["figure5", "coverage_sphere", "peers_sphere", "peers_sphere-animated"] {
        let png = image::open(out.join(format!("{chart}.png"))).unwrap();
        assert_eq!((png.width(), png.height()), (960, 540), "{chart}");
        assert!(out.join(format!("{chart}.svg")).exists());
    }
    for image in ["selective", "bvh", "reference", "flip", "mask"] {
        let png = image::open(out.join("images").join(format!("sphere_{image}.png"))).unwrap();
        assert_eq!((png.width(), png.height()), (320, 180), "{image}");
    }

    // Table 1: all-axes stores at least what dominant does; the paper's figures are beside ours.
    let t1 = &json(&out, "table1")[0];
    let (hu, ours) = (t1["all_axes_mb"].as_f64().unwrap(), t1["dominant_mb"].as_f64().unwrap());
    assert!(ours > 0.0 && hu >= ours, "{t1}");
    assert!(
        t1["all_axes_entries"].as_u64() > t1["dominant_entries"].as_u64(),
        "{t1}"
    );
    assert_eq!(t1["paper_gain_percent"], 64.11);

    // The peers: per scene (static) and the flythrough, the representation in both layouts, the
    // GPU BVH and Embree, and (static) selective and bvh with the screen-space stage on;
    // selective, bvh and Embree trace the same rays, full more; ratios are over the first row,
    // selective.
    let peers = json(&out, "peers");
    let names: Vec<&str> = peers.iter().map(|r| r["peer"].as_str().unwrap()).collect();
    let each = [
        "selective (packed)",
        "full (packed)",
        "selective (paged)",
        "full (paged)",
        "bvh",
        "embree",
    ];
    let screen = ["selective (packed), screen space on", "bvh, screen space on"];
    let mut moving = each.to_vec();
    moving.insert(5, "selective (packed), refresh moving");
    assert_eq!(names, [&each[..], &screen, &moving].concat(), "static, then flythrough");
    let motions: Vec<&str> = peers.iter().map(|r| r["motion"].as_str().unwrap()).collect();
    assert_eq!(motions, [vec!["static"; 8], vec!["flythrough"; 7]].concat());
    let (fixed, flythrough) = peers.split_at(8);
    for screen_row in &fixed[6..] {
        assert_eq!(screen_row["rays"], fixed[0]["rays"]);
        let share = screen_row["screen_space_share"].as_f64().unwrap();
        assert!(share > 0.0 && share <= 1.0, "{screen_row}");
    }
    assert!(fixed[0]["screen_space_share"].is_null());
    // With the stage on, the memory counts the depth pyramid: every level over 320×180, two
    // floats a texel.
    let pyramid_texels: u32 = (0..9).map(|k| (320u32 >> k).max(1) * (180u32 >> k).max(1)).sum();
    let mb = |row: &serde_json::Value| row["memory_mb"].as_f64().unwrap();
    for (on, off) in [(&fixed[6], &fixed[0]), (&fixed[7], &fixed[4])] {
        let pyramid = mb(on) - mb(off);
        assert!((pyramid - 8e-6 * pyramid_texels as f64).abs() < 1e-6, "{on} {off}");
    }
    for rows in [fixed[..6].to_vec(), [&flythrough[..5], &flythrough[6..]].concat()] {
        let rays: Vec<u64> = rows.iter().map(|r| r["rays"].as_u64().unwrap()).collect();
        assert!(
            rays[0] > 0 && rays[1] > rays[0] && rays[4] == rays[0] && rays[5] == rays[0],
            "{rays:?}"
        );
        assert_eq!(rows[0]["trace_over_selective"], 1.0);
        assert!(rows[4]["memory_mb"].as_f64().unwrap() > 0.0 && rows[5]["memory_mb"].is_null());
        assert!(rows.iter().all(|r| r["mrays_per_s"].as_f64().unwrap() > 0.0));
    }
    // A static BVH is built once (in the warm-up); a moving one every frame.
    assert_eq!(peers[4]["construction_ms"], 0.0);
    assert!(peers[12]["construction_ms"].as_f64().unwrap() > 0.0);
    // --refresh moving in the flythrough traces what --refresh all does.
    assert_eq!(flythrough[5]["rays"], flythrough[0]["rays"]);

    // Table 2's refresh columns: a static view builds nothing after its first frame; the
    // flythrough rebuilds the moving ball only.
    let refresh = json(&out, "refresh");
    assert_eq!(refresh.len(), 2);
    assert_eq!(
        (refresh[0]["motion"].as_str(), refresh[1]["motion"].as_str()),
        (Some("static"), Some("flythrough"))
    );
    assert_eq!(refresh[0]["construction_moving_ms"], 0.0);
    assert!(refresh[0]["construction_all_ms"].as_f64().unwrap() > 0.0);
    let ratio = refresh[1]["construction_ratio"].as_f64().unwrap();
    assert!(ratio > 0.0 && ratio < 1.0, "{}", refresh[1]);

    // Table 2: the three scenarios; full traces every covered pixel, selective fewer, none none.
    let t2 = json(&out, "table2");
    let traced: Vec<u64> = t2.iter().map(|r| r["traced_pixels"].as_u64().unwrap()).collect();
    assert_eq!(t2.len(), 3);
    assert!(traced[0] == 0 && traced[1] > traced[2] && traced[2] > 0, "{traced:?}");

    // Figures 6–7: 33 steps whose traced pixels grow from nothing, and a finite fit.
    let coverage = json(&out, "coverage");
    assert_eq!(coverage.len(), 33);
    let pixels: Vec<u64> = coverage.iter().map(|p| p["traced_pixels"].as_u64().unwrap()).collect();
    assert_eq!(pixels[0], 0);
    assert!(
        pixels.windows(2).all(|w| w[0] <= w[1]) && pixels[32] > traced[2],
        "{pixels:?}"
    );
    let fit = &json(&out, "coverage_fit")[0];
    assert!(fit["r2"].as_f64().unwrap().is_finite() && fit["slope_ms_per_percent"].as_f64().unwrap() > 0.0);

    // Figure 8: all pixels and the reflective ones, percentages.
    let f8 = json(&out, "figure8");
    assert_eq!(f8.len(), 2);
    for row in &f8 {
        let p = row["perceptible_percent"].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&p), "{row}");
    }

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for heading in ["Table 1", "Figure 5", "Table 2", "Table 3", "Figures 6–7", "Figure 8"] {
        assert!(report.contains(heading), "report has {heading}");
    }
    assert!(report.contains("](figure5.png)") && report.contains("](coverage_sphere.png)"));
    assert!(report.contains("llvmpipe") || report.contains("adapter: "));
    assert!(report.contains("- **skipped** scene `nowhere.obj`: "), "{report}");
}

#[test]
fn bench_reports_a_bad_scene_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let run = srrt(&[
        "bench",
        "--quick",
        "--scenes",
        "nowhere.obj",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(err.contains("nowhere.obj") && !err.contains("panicked"), "{err}");
}
