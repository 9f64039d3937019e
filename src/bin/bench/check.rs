//! `bench check`: a run's summary against a baseline.

use anyhow::{Context, Result};
use calbench::api::{self, CheckSettings};
use calbench::io::output_set::write_file;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct CheckArgs {
    /// The run: its output directory or its summary.json.
    pub(crate) run: PathBuf,
    /// The baseline summary.json (e.g. results/six_axis/summary.json).
    #[arg(long)]
    pub(crate) baseline: PathBuf,
    /// Practical tolerance of cells in mm, for a different seed or robot
    /// count.
    #[arg(long, default_value_t = calbench::bench::check::DEFAULT_TOL_MM)]
    pub(crate) tol_mm: f64,
    /// Practical tolerance relative to the baseline value, for a different
    /// seed or robot count.
    #[arg(long, default_value_t = calbench::bench::check::DEFAULT_TOL_REL)]
    pub(crate) tol_rel: f64,
    /// Family-wise false-alarm rate of the cell tests of another sample
    /// (Welch t tests, Holm-adjusted over all cells).
    #[arg(long, default_value_t = calbench::bench::check::DEFAULT_ALPHA)]
    pub(crate) alpha: f64,
    /// The outcome as JSON instead of Markdown.
    #[arg(long)]
    pub(crate) json: bool,
    /// Rewrite the baseline with the run's summary (after printing the diff).
    #[arg(long)]
    pub(crate) update: bool,
    /// Compare with a baseline of another scenario (its `scenario` name or
    /// its design hash — the scenario without seeds and counts — differs)
    /// instead of refusing.
    #[arg(long)]
    pub(crate) allow_other_scenario: bool,
}

/// `bench check`: `Ok(true)` when no cell regressed.
pub(crate) fn run_check(a: &CheckArgs) -> Result<bool> {
    use calbench::report::check_table::markdown;
    let settings = CheckSettings {
        tol_mm: a.tol_mm,
        tol_rel: a.tol_rel,
        alpha: a.alpha,
        allow_other_scenario: a.allow_other_scenario,
    };
    let c = api::check(&a.run, &a.baseline, &settings)?;
    let (o, rfile, bfile) = (c.outcome, c.run_file, c.baseline_file);
    if a.json {
        out!("{}", calbench::helpers::json(&o)?.trim_end());
    } else {
        out!("{}", markdown(&o).trim_end());
    }
    if a.update {
        let text =
            std::fs::read_to_string(&rfile).with_context(|| format!("{}", rfile.display()))?;
        write_file(&bfile, &text)?;
        say!("updated {}", bfile.display());
        return Ok(true);
    }
    Ok(o.regressions == 0)
}
