//! `bench check`: a run's summary against a baseline.

use anyhow::{Context, Result};
use calbench::api::{self, CheckSettings};
use calbench::io::output_set::write_file;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct CheckArgs {
    /// The run: its output directory or its summary.json.
    pub(crate) run: PathBuf,
    /// The baseline: a run directory (e.g. results/six_axis), whose robots
    /// are paired with the run's by their truth and plan hashes and compared
    /// robot by robot; or a bare summary.json (the summaries compared: the
    /// same sample within 1e-9, another by Welch tests).
    #[arg(long)]
    pub(crate) baseline: PathBuf,
    /// Practical tolerance of cells in mm, for a different seed or robot
    /// count.
    #[arg(long, default_value_t = calbench::bench::check::DEFAULT_TOL_MM)]
    pub(crate) tol_mm: f64,
    /// Practical tolerance relative to the baseline value (the only one of
    /// a paired cell).
    #[arg(long, default_value_t = calbench::bench::check::DEFAULT_TOL_REL)]
    pub(crate) tol_rel: f64,
    /// Family-wise false-alarm rate of the cell tests (paired or Welch t
    /// tests, Holm-adjusted over all cells).
    #[arg(long, default_value_t = calbench::bench::check::DEFAULT_ALPHA)]
    pub(crate) alpha: f64,
    /// The outcome as JSON instead of Markdown.
    #[arg(long)]
    pub(crate) json: bool,
    /// Rewrite the baseline with the run (after printing the diff): a
    /// baseline directory takes every file of the run's directory, a bare
    /// summary.json the run's summary.
    #[arg(long)]
    pub(crate) update: bool,
    /// Compare with a baseline of another scenario (its `scenario` name or
    /// its design hash — the scenario without seeds and counts — differs)
    /// instead of refusing.
    #[arg(long)]
    pub(crate) allow_other_scenario: bool,
    /// Compare the same sample cell by cell within 1e-9 relative (a
    /// reproducibility check: any change of the 10th digit is reported)
    /// instead of robot by robot.
    #[arg(long)]
    pub(crate) exact: bool,
}

/// `bench check`: `Ok(true)` when no cell regressed.
pub(crate) fn run_check(a: &CheckArgs) -> Result<bool> {
    use calbench::report::check_table::markdown;
    let settings = CheckSettings {
        tol_mm: a.tol_mm,
        tol_rel: a.tol_rel,
        alpha: a.alpha,
        allow_other_scenario: a.allow_other_scenario,
        exact: a.exact,
    };
    let c = api::check(&a.run, &a.baseline, &settings)?;
    let (o, rfile, bfile) = (c.outcome, c.run_file, c.baseline_file);
    if a.json {
        out!("{}", calbench::helpers::json(&o)?.trim_end());
    } else {
        out!("{}", markdown(&o).trim_end());
    }
    if a.update {
        // A baseline directory takes every file the run wrote (its tables
        // and robots with its summary, for the next paired check); a bare
        // summary.json the run's summary.
        let files: Vec<PathBuf> = if a.baseline.is_dir() {
            let dir = rfile.parent().map(PathBuf::from).unwrap_or_default();
            let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
                .with_context(|| format!("{}", dir.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect();
            v.sort();
            v
        } else {
            vec![rfile.clone()]
        };
        for from in files {
            let to = match from.file_name() {
                Some(n) if a.baseline.is_dir() => a.baseline.join(n),
                _ => bfile.clone(),
            };
            let bytes = std::fs::read(&from).with_context(|| format!("{}", from.display()))?;
            let text = String::from_utf8(bytes)
                .with_context(|| format!("{}: not UTF-8 text", from.display()))?;
            write_file(&to, &text)?;
            say!("updated {}", to.display());
        }
        return Ok(true);
    }
    Ok(o.regressions == 0)
}
