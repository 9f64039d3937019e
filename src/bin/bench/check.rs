//! `bench check`: a run's summary against a baseline.

use anyhow::{Context, Result, bail};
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

pub(crate) fn read_summary(p: &std::path::Path) -> Result<(PathBuf, serde_json::Value)> {
    let file = if p.is_dir() {
        p.join("summary.json")
    } else {
        p.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).with_context(|| format!("{}", file.display()))?;
    let v = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", file.display()))?;
    Ok((file, v))
}

/// `bench check`: `Ok(true)` when no cell regressed.
pub(crate) fn run_check(a: &CheckArgs) -> Result<bool> {
    use calbench::bench::check::{Tolerance, check, other_scenario};
    use calbench::report::check_table::markdown;
    for (k, v) in [("--tol-mm", a.tol_mm), ("--tol-rel", a.tol_rel)] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{k} must be a finite value ≥ 0, got {v}");
        }
    }
    if !(a.alpha > 0.0 && a.alpha < 1.0) {
        bail!("--alpha must be in (0, 1), got {}", a.alpha);
    }
    let (rfile, run) = read_summary(&a.run)?;
    let (bfile, base) = read_summary(&a.baseline)?;
    if let Some(why) = other_scenario(&run, &base)
        && !a.allow_other_scenario
    {
        bail!(
            "{} against {}: {why} (--allow-other-scenario compares anyway)",
            rfile.display(),
            bfile.display()
        );
    }
    let o = check(
        &run,
        &base,
        Tolerance {
            mm: a.tol_mm,
            rel: a.tol_rel,
            alpha: a.alpha,
        },
    )
    .with_context(|| format!("{} against {}", rfile.display(), bfile.display()))?;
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
