//! The one writer of the bench's tables. A table is its rows: they go out whole as CSV and
//! JSON (every field, unrounded, for scripts), and through the columns a reader needs as a
//! Markdown table in report.md.

use crate::output::save_text;
use anyhow::Result;
use serde::Serialize;
use std::fmt::Write;
use std::path::Path;

/// One column of a Markdown table: its header and how a row's cell reads.
pub type Column<'h, R> = (&'h str, fn(&R) -> String);

/// `rows` as a Markdown table of `columns`, appended to `md`.
pub fn markdown<R>(md: &mut String, rows: &[R], columns: &[Column<R>]) {
    let line = |cells: Vec<String>| format!("| {} |", cells.join(" | "));
    let _ = writeln!(md, "{}", line(columns.iter().map(|(h, _)| h.to_string()).collect()));
    let _ = writeln!(md, "|{}", "---|".repeat(columns.len()));
    for row in rows {
        let _ = writeln!(md, "{}", line(columns.iter().map(|(_, cell)| cell(row)).collect()));
    }
}

/// Writes `NAME.csv` and `NAME.json` of `rows` into `out`.
pub fn write_rows<T: Serialize>(out: &Path, name: &str, rows: &[T]) -> Result<()> {
    let mut csv = csv::Writer::from_writer(Vec::new());
    for row in rows {
        csv.serialize(row)?;
    }
    let bytes = csv
        .into_inner()
        .map_err(|e| anyhow::anyhow!("writing {name}.csv: {e}"))?;
    save_text(&out.join(format!("{name}.csv")), &String::from_utf8(bytes)?)?;
    save_text(&out.join(format!("{name}.json")), &serde_json::to_string_pretty(rows)?)
}

/// `v` with `digits` decimals.
pub fn fixed(v: f64, digits: usize) -> String {
    format!("{v:.digits$}")
}

/// `v` with `digits` decimals, or "–" where there is none.
pub fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|v| fixed(v, digits)).unwrap_or_else(|| "–".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_has_its_header_a_rule_and_a_line_per_row() {
        let rows = [(1.0, Some(2.5)), (0.75, None)];
        let mut md = String::new();
        markdown(&mut md, &rows, &[("a", |r| fixed(r.0, 1)), ("b (ms)", |r| opt(r.1, 2))]);
        assert_eq!(md, "| a | b (ms) |\n|---|---|\n| 1.0 | 2.50 |\n| 0.8 | – |\n");
    }
}
