//! `srrt summary`: the runs of `scripts/gpu-bench.sh` as one Markdown table. Each run `NAME`
//! left `NAME.stats.json` (`render --stats`), `NAME.log` (what it printed) and, where an
//! expected image was given, `NAME.compare.json` (`compare --json` of its image against it).
//! A run without statistics failed: its row says why, from the log.

use anyhow::{Context, Result};
use serde_json::Value;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// One run, as read back from its files.
struct Run {
    name: String,
    stats: Option<Value>,
    /// Perceptible pixels (Yee), % of the image, against the expected image.
    perceptible_percent: Option<f64>,
    /// Why the run left no statistics.
    failure: Option<String>,
}

/// The table, and what in it is wrong: runs that failed, images beyond the bound.
pub struct Summary {
    pub markdown: String,
    pub problems: Vec<String>,
}

/// `NAME.stats.json` → `NAME.SUFFIX` beside it.
fn beside(stats: &Path, suffix: &str) -> (String, PathBuf) {
    let file = stats.file_name().and_then(|n| n.to_str()).unwrap_or("run");
    let name = file.strip_suffix(".stats.json").unwrap_or(file).to_string();
    let path = stats.with_file_name(format!("{name}.{suffix}"));
    (name, path)
}

fn read_run(stats_path: &Path) -> Result<Run> {
    let (name, compare_path) = beside(stats_path, "compare.json");
    let read_json = |p: &Path| -> Result<Value> {
        let text = std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", p.display()))
    };
    if !stats_path.exists() {
        let (_, log) = beside(stats_path, "log");
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        let reason = lines
            .iter()
            .rev()
            .find(|l| l.starts_with("error"))
            .or(lines.last())
            .map(|l| l.to_string())
            .unwrap_or_else(|| format!("no statistics and no log ({})", log.display()));
        return Ok(Run {
            name,
            stats: None,
            perceptible_percent: None,
            failure: Some(reason),
        });
    }
    let stats = read_json(stats_path)?;
    let perceptible_percent = if compare_path.exists() {
        let c = read_json(&compare_path)?;
        Some(
            c["perceptible_percent"]
                .as_f64()
                .with_context(|| format!("{} has no perceptible_percent", compare_path.display()))?,
        )
    } else {
        None
    };
    Ok(Run {
        name,
        stats: Some(stats),
        perceptible_percent,
        failure: None,
    })
}

/// The table of the runs whose statistics files are `stats_paths` (in that order), each image
/// judged against `bound` (% perceptible pixels); `info` (the adapter, the settings) goes above it.
pub fn summarize(stats_paths: &[PathBuf], bound: f64, info: Option<&str>) -> Result<Summary> {
    let runs = stats_paths.iter().map(|p| read_run(p)).collect::<Result<Vec<_>>>()?;
    // The pass columns: every pass any run timed, in the frame's order (a pass one run adds
    // goes right after the pass it follows in that run).
    let mut passes: Vec<String> = Vec::new();
    for stats in runs.iter().filter_map(|r| r.stats.as_ref()) {
        let mut after = 0;
        for name in stats["timings_ms"].as_object().into_iter().flat_map(|m| m.keys()) {
            if name == "total" {
                continue;
            }
            match passes.iter().position(|p| p == name) {
                Some(i) => after = i + 1,
                None => {
                    passes.insert(after, name.clone());
                    after += 1;
                }
            }
        }
    }
    let mut md = String::from("# GPU bench\n\n");
    if let Some(info) = info {
        let _ = writeln!(md, "```\n{}\n```\n", info.trim_end());
    }
    let adapters: Vec<String> = runs
        .iter()
        .filter_map(|r| r.stats.as_ref())
        .map(|s| {
            format!(
                "{} ({})",
                text(&s["adapter"]),
                text(&s["timing_source"]).replace('_', " ")
            )
        })
        .fold(Vec::new(), |mut v, a| {
            if !v.contains(&a) {
                v.push(a);
            }
            v
        });
    let _ = writeln!(
        md,
        "Milliseconds per frame, the median of the measured frames, on {}. Perceptible: Yee's \
         perceptibly different pixels against the expected image of the same frame, % (bound {bound}%).\n",
        if adapters.is_empty() {
            "no adapter".to_string()
        } else {
            adapters.join(", ")
        }
    );
    let _ = write!(md, "| run | scene | scenario | layout | refresh | reflective % |");
    for pass in &passes {
        let _ = write!(md, " {pass} |");
    }
    let _ = writeln!(md, " total | perceptible % |");
    let _ = writeln!(md, "|{}", "---|".repeat(8 + passes.len()));
    let mut problems = Vec::new();
    for run in &runs {
        let Some(s) = &run.stats else {
            let reason = run.failure.clone().unwrap_or_default();
            let _ = writeln!(md, "| {} | failed: {} |", run.name, reason.replace('|', "\\|"));
            problems.push(format!("{}: failed: {reason}", run.name));
            continue;
        };
        let traces = s["abuffer"]["resolution"].as_u64().unwrap_or(0) > 0;
        let layout = if traces {
            text(&s["abuffer"]["layout"])
        } else {
            "–".into()
        };
        let pixels = s["width"].as_f64().unwrap_or(0.0) * s["height"].as_f64().unwrap_or(0.0);
        let reflective = 100.0 * s["reflective_pixels"].as_f64().unwrap_or(0.0) / pixels.max(1.0);
        let _ = write!(
            md,
            "| {} | {} | {} | {layout} | {} | {reflective:.1} |",
            run.name,
            text(&s["scene"]),
            text(&s["scenario"]),
            text(&s["refresh"]["mode"]),
        );
        for pass in &passes {
            match s["timings_ms"][pass].as_f64() {
                Some(ms) => write!(md, " {ms:.2} |"),
                None => write!(md, " – |"),
            }
            .expect("writing to a String");
        }
        let perceptible = match run.perceptible_percent {
            Some(p) if p > bound => {
                problems.push(format!(
                    "{}: {p:.4}% perceptible pixels, over the bound of {bound}%",
                    run.name
                ));
                format!("**{p:.4}** (over {bound})")
            }
            Some(p) => format!("{p:.4}"),
            None => "–".into(),
        };
        let _ = writeln!(
            md,
            " {:.2} | {perceptible} |",
            s["timings_ms"]["total"].as_f64().unwrap_or(0.0)
        );
    }
    if !problems.is_empty() {
        let _ = writeln!(md, "\n**Problems:**\n");
        for p in &problems {
            let _ = writeln!(md, "- {p}");
        }
    }
    Ok(Summary { markdown: md, problems })
}

/// A JSON string's text, or the value as JSON.
fn text(v: &Value) -> String {
    v.as_str().map(str::to_string).unwrap_or_else(|| v.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    const STATS: &str = r#"{"scene":"sphere","scenario":"selective","adapter":"llvmpipe","timing_source":"wall_clock",
        "width":10,"height":10,"reflective_pixels":25,"timings_ms":{"gbuffer":1.5,"trace":2.25,"total":4.0},
        "abuffer":{"resolution":256,"layout":"packed"},"refresh":{"mode":"all"}}"#;

    #[test]
    fn rows_in_order_with_passes_failures_and_the_bound() {
        let dir = tempfile::tempdir().unwrap();
        let a = write(dir.path(), "a.stats.json", STATS);
        write(dir.path(), "a.compare.json", r#"{"perceptible_percent":0.5}"#);
        let b = write(
            dir.path(),
            "b.stats.json",
            &STATS.replace("\"trace\":2.25,", "\"shade\":0.5,"),
        );
        write(dir.path(), "b.compare.json", r#"{"perceptible_percent":0.75}"#);
        let c = dir.path().join("c.stats.json");
        write(
            dir.path(),
            "c.log",
            "[INFO srrt] loading\nerror: scene 'sponza' not found\n",
        );
        let s = summarize(&[b, a, c], 0.55, Some("adapter: x")).unwrap();
        let rows: Vec<&str> = s.markdown.lines().filter(|l| l.starts_with("| ")).collect();
        assert_eq!(
            rows[0],
            "| run | scene | scenario | layout | refresh | reflective % | gbuffer | trace | shade | total | perceptible % |"
        );
        assert_eq!(
            rows[1],
            "| b | sphere | selective | packed | all | 25.0 | 1.50 | – | 0.50 | 4.00 | **0.7500** (over 0.55) |"
        );
        assert_eq!(
            rows[2],
            "| a | sphere | selective | packed | all | 25.0 | 1.50 | 2.25 | – | 4.00 | 0.5000 |"
        );
        assert_eq!(rows[3], "| c | failed: error: scene 'sponza' not found |");
        assert_eq!(s.problems.len(), 2, "{:?}", s.problems);
        assert!(s.markdown.contains("```\nadapter: x\n```"));
        assert!(s.markdown.contains("llvmpipe (wall clock)"));
    }
}
