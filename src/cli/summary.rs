//! `srrt summary`: the runs of scripts/gpu-bench.sh gathered into one Markdown table.

use anyhow::{Context, Result};
use srrt::output::save_text;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct SummaryArgs {
    /// The runs' statistics files (NAME.stats.json), in the order of the table's rows.
    #[arg(required = true)]
    stats: Vec<PathBuf>,
    /// Perceptible pixels (Yee), % of the image, that an image may differ by from its expected
    /// one (the tests' bound against the reference: 0.55, the paper's Figure 8).
    #[arg(long, default_value_t = 0.55)]
    bound: f64,
    /// A text file (the adapter, the settings) shown above the table.
    #[arg(long)]
    info: Option<PathBuf>,
    /// Where to write the table (Markdown).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: SummaryArgs) -> Result<()> {
    let info = args
        .info
        .as_deref()
        .map(|p| std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display())))
        .transpose()?;
    let s = srrt::experiments::summary::summarize(&args.stats, args.bound, info.as_deref())?;
    save_text(&args.out, &s.markdown)?;
    println!("{}: {} runs", args.out.display(), args.stats.len());
    if !s.problems.is_empty() {
        anyhow::bail!(
            "{} of {} runs: {}",
            s.problems.len(),
            args.stats.len(),
            s.problems.join("; ")
        );
    }
    Ok(())
}
