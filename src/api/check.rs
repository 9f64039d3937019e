//! `bench check` as a library call: a run against a baseline, every cell
//! tested, as data — robot by robot where the baseline is a run directory
//! whose robots pair with the run's (paired t tests), else the summaries
//! (the same sample to 1e-9; another sample by Welch tests); Holm-adjusted,
//! with practical tolerances.

use crate::bench::check::{DEFAULT_ALPHA, DEFAULT_TOL_MM, DEFAULT_TOL_REL, Outcome, Tolerance};
use crate::bench::paired::RobotRow;
use crate::error::{Error, Result};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// How a check judges: the tolerances and whether a baseline of another
/// scenario may be compared with.
#[derive(Debug, Clone, Copy)]
pub struct CheckSettings {
    /// Practical tolerance of a cell (mm), for another sample.
    pub tol_mm: f64,
    /// Practical tolerance relative to the baseline value, for another sample.
    pub tol_rel: f64,
    /// Family-wise false-alarm rate of the cell tests of another sample.
    pub alpha: f64,
    /// Compare with a baseline of another scenario instead of refusing.
    pub allow_other_scenario: bool,
    /// Compare the same sample cell by cell within 1e-9 relative (a
    /// reproducibility check), not robot by robot.
    pub exact: bool,
}

impl Default for CheckSettings {
    fn default() -> Self {
        CheckSettings {
            tol_mm: DEFAULT_TOL_MM,
            tol_rel: DEFAULT_TOL_REL,
            alpha: DEFAULT_ALPHA,
            allow_other_scenario: false,
            exact: false,
        }
    }
}

impl CheckSettings {
    /// The settings checked: tolerances finite and ≥ 0, `alpha` in (0, 1).
    pub fn checked(&self) -> Result<Tolerance> {
        for (k, v) in [("--tol-mm", self.tol_mm), ("--tol-rel", self.tol_rel)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Option(format!(
                    "{k} must be a finite value ≥ 0, got {v}"
                )));
            }
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(Error::Option(format!(
                "--alpha must be in (0, 1), got {}",
                self.alpha
            )));
        }
        Ok(Tolerance {
            mm: self.tol_mm,
            rel: self.tol_rel,
            alpha: self.alpha,
        })
    }
}

/// A summary read: its file (`<dir>/summary.json` for a run directory) and
/// its JSON.
pub fn read_summary(p: &Path) -> Result<(PathBuf, Value)> {
    let file = if p.is_dir() {
        p.join("summary.json")
    } else {
        p.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|error| Error::Io {
        file: file.display().to_string(),
        error,
    })?;
    let v = serde_json::from_str(&text)
        .map_err(|e| Error::run(file.display(), format!("not JSON: {e}")))?;
    Ok((file, v))
}

/// A check's outcome with the two summary files it compared.
pub struct Checked {
    /// The outcome, cell by cell.
    pub outcome: Outcome,
    /// The run's summary file.
    pub run_file: PathBuf,
    /// The baseline's summary file.
    pub baseline_file: PathBuf,
}

/// Checks the run at `run` (its directory or `summary.json`) against the
/// baseline `baseline`; refuses a baseline of another scenario (another
/// name or design) unless `s.allow_other_scenario`. A baseline directory
/// whose `robots.csv` has the robots' hashes is compared robot by robot with
/// the `robots.csv` beside the run's summary (unless `s.exact`); robots that
/// do not pair are named, and with fewer than two pairs the summaries are
/// compared as two samples. Nothing is written.
pub fn check(run: &Path, baseline: &Path, s: &CheckSettings) -> Result<Checked> {
    let tol = s.checked()?;
    let (rfile, r) = read_summary(run)?;
    let (bfile, b) = read_summary(baseline)?;
    let pair = || format!("{} against {}", rfile.display(), bfile.display());
    if let Some(why) = crate::bench::check::other_scenario(&r, &b)
        && !s.allow_other_scenario
    {
        return Err(Error::Option(format!(
            "{}: {why} (--allow-other-scenario compares anyway)",
            pair()
        )));
    }
    let outcome = if s.exact {
        let o = crate::bench::check::check(&r, &b, tol).map_err(|e| Error::within(pair(), e))?;
        if !o.same_sample {
            return Err(Error::Option(format!(
                "{}: --exact compares the same sample, but {}",
                pair(),
                o.differences.join("; ")
            )));
        }
        o
    } else {
        compare_robots(&r, &b, &rfile, baseline, tol).map_err(|e| Error::within(pair(), e))?
    };
    Ok(Checked {
        outcome,
        run_file: rfile,
        baseline_file: bfile,
    })
}

/// The robots of the run and of the baseline, when both can pair; else why
/// not (empty: a bare summary was given).
type RobotRows = std::result::Result<(Vec<RobotRow>, Vec<RobotRow>), String>;

/// The robots' rows of the run directory holding `summary` and of the
/// baseline directory `baseline`, when both have hashes; else why not.
fn robot_rows(summary: &Path, baseline: &Path) -> Result<RobotRows> {
    use crate::bench::paired::read_robots;
    if !baseline.is_dir() {
        return Ok(Err(String::new()));
    }
    let bfile = baseline.join("robots.csv");
    let rfile = summary.with_file_name("robots.csv");
    for f in [&bfile, &rfile] {
        if !f.exists() {
            return Ok(Err(format!(
                "no {} to pair the robots with: the summaries compared",
                f.display()
            )));
        }
    }
    let (Some(b), Some(r)) = (read_robots(&bfile)?, read_robots(&rfile)?) else {
        return Ok(Err(
            "a robots.csv without the robots' truth and plan hashes (written before pairing): the summaries compared"
                .into(),
        ));
    };
    Ok(Ok((r, b)))
}

/// The check of [`check`] without `--exact`: paired where the robots pair.
fn compare_robots(
    r: &Value,
    b: &Value,
    rfile: &Path,
    baseline: &Path,
    tol: Tolerance,
) -> Result<Outcome> {
    use crate::bench::check::{check as by_summaries, check_paired, check_two_sample};
    let (run_rows, base_rows) = match robot_rows(rfile, baseline)? {
        Ok(rows) => rows,
        Err(why) => {
            let mut o = by_summaries(r, b, tol)?;
            if !why.is_empty() {
                o.notes.push(why);
            }
            return Ok(o);
        }
    };
    let (pairs, pairing) = crate::bench::paired::pair(&run_rows, &base_rows);
    if pairs.len() < 2 {
        let mut o = check_two_sample(r, b, tol)?;
        o.notes.push(format!(
            "{} of {} baseline robots paired ({}): compared as two samples",
            pairing.paired,
            base_rows.len(),
            pairing.why.join("; ")
        ));
        o.pairing = Some(pairing);
        return Ok(o);
    }
    check_paired(r, b, tol, &pairs, pairing)
}
