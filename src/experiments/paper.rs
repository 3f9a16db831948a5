//! The paper's published figures (§4), for the report to set beside ours. `paper.toml` is the
//! shared transcription of the paper's tables (`shared/paper/paper-results.toml`), embedded so
//! that `srrt bench` works anywhere.

use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Debug, Deserialize)]
pub struct Paper {
    pub table1: BTreeMap<String, MemoryRow>,
    pub table2: BTreeMap<String, BTreeMap<String, StageRow>>,
    pub table3: BTreeMap<String, SpeedupRow>,
    pub figure8: Figure8,
}

#[derive(Debug, Deserialize)]
pub struct MemoryRow {
    pub hu_mb: f64,
    pub ours_mb: f64,
    pub gain_percent: f64,
}

#[derive(Debug, Deserialize)]
pub struct StageRow {
    pub construction: f64,
    pub deferred: f64,
    pub rt: f64,
    pub others: f64,
    pub total: f64,
}

#[derive(Debug, Deserialize)]
pub struct SpeedupRow {
    pub selective_over_full: f64,
    pub none_over_selective: f64,
}

#[derive(Debug, Deserialize)]
pub struct Figure8 {
    pub sponza_perceptible_percent: f64,
}

/// The paper's figures (parsed from the embedded transcription).
pub fn paper() -> Paper {
    toml::from_str(include_str!("paper.toml")).expect("the embedded paper.toml parses")
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_transcription_parses() {
        let p = super::paper();
        assert_eq!(p.table1["sponza"].gain_percent, 64.73);
        assert_eq!(p.table2["teapot"]["selective"].total, 54.22);
        assert_eq!(p.table3.len(), 3);
    }
}
