//! The robots of two runs paired for `bench check`: the per-robot rows of
//! both `robots.csv`, matched where a robot's truth hash and plan hash agree
//! (the same true robot, measured in the same cell at the same poses in the
//! same order), and the mean paired difference of a cell with its standard
//! error.
//!
//! A change of code that keeps the scenario and seeds keeps the true robots
//! and their plans, so the difference `d_r = run_r − baseline_r` of robot
//! `r`'s value cancels the robot-to-robot scatter that dominates a table's
//! standard error (Student 1908; the paired t test). The estimate is the mean
//! difference over the `N` paired robots, `d̄ = Σ d_r / N`. Its standard
//! error follows the two-stage sample of the run's summary
//! (`bench/uncertainty.rs`; Cochran 1977, §10.2, with-replacement
//! primary units): robots nested in `K ≥ 2` pose plans, plan `k` holding
//! `n_k` of them with mean difference `D_k`, give
//! `SE² = K/(K−1) · Σ_k n_k² (D_k − d̄)² / N²` on `K − 1` degrees of freedom
//! (with one robot per plan, or one plan, the textbook
//! `SE = s_d / √N` on `N − 1`).

use crate::error::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One robot's row of `robots.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotRow {
    /// Monte-Carlo index.
    pub index: u64,
    /// Its pose plan.
    pub plan: u64,
    /// Hash of its drawn truth and campaign.
    pub truth_hash: String,
    /// Hash of its pose plan.
    pub plan_hash: String,
    /// Every numeric column by name (`mean_mm_00101`,
    /// `compensated_mean_mm`, …; `NaN` where a code failed).
    pub values: BTreeMap<String, f64>,
}

impl RobotRow {
    /// The robot's value of summary cell `cell` of row `row`: a code's
    /// `mean_mm` and `ratio_to_uncalibrated` (its mean over the uncalibrated
    /// mean), the compensation's `after_mean_mm`; `None` for a cell without
    /// a per-robot value (`std_mm`, `p95_mm`, `frac_below_1mm`).
    pub fn cell(&self, row: &str, cell: &str) -> Option<f64> {
        let v = |k: &str| self.values.get(k).copied();
        match (row, cell) {
            ("compensation", "after_mean_mm") => v("compensated_mean_mm"),
            (code, "mean_mm") => v(&format!("mean_mm_{code}")),
            (code, "ratio_to_uncalibrated") => {
                Some(v(&format!("mean_mm_{code}"))? / v("uncalibrated_mean_mm")?)
            }
            _ => None,
        }
    }
}

/// The robots of a run directory's `robots.csv`; `Ok(None)` when the file
/// has no hash columns (a run written before pairing existed).
pub fn read_robots(file: &Path) -> Result<Option<Vec<RobotRow>>> {
    let text = std::fs::read_to_string(file).map_err(|error| Error::Io {
        file: file.display().to_string(),
        error,
    })?;
    parse_robots(&text).map_err(|e| Error::run(file.display(), e))
}

/// [`read_robots`] on the file's text.
pub fn parse_robots(text: &str) -> std::result::Result<Option<Vec<RobotRow>>, String> {
    let mut r = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let head: Vec<String> = r
        .headers()
        .map_err(|e| format!("not a robots.csv: {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    let col = |k: &str| head.iter().position(|h| h == k);
    let (Some(ti), Some(pi), Some(ri)) = (col("truth_hash"), col("plan_hash"), col("robot")) else {
        return Ok(None);
    };
    let plan_col = col("plan");
    let mut rows = Vec::new();
    for (n, rec) in r.records().enumerate() {
        let line = n + 2;
        let rec = rec.map_err(|e| format!("line {line}: {e}"))?;
        let field = |i: usize| rec.get(i).unwrap_or("");
        let int = |i: usize, what: &str| {
            field(i)
                .parse::<u64>()
                .map_err(|_| format!("line {line}: {what} = {:?} is not a whole number", field(i)))
        };
        let mut values = BTreeMap::new();
        for (i, h) in head.iter().enumerate() {
            if [Some(ti), Some(pi), Some(ri), plan_col].contains(&Some(i)) {
                continue;
            }
            let v = field(i)
                .parse::<f64>()
                .map_err(|_| format!("line {line}: {h} = {:?} is not a number", field(i)))?;
            values.insert(h.clone(), v);
        }
        rows.push(RobotRow {
            index: int(ri, "robot")?,
            plan: plan_col.map_or(Ok(0), |i| int(i, "plan"))?,
            truth_hash: field(ti).to_string(),
            plan_hash: field(pi).to_string(),
            values,
        });
    }
    Ok(Some(rows))
}

/// How the robots of two runs paired.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pairing {
    /// Robots in both runs with the same truth and plan hashes.
    pub paired: usize,
    /// Robots of either run without a partner (another index, truth or
    /// plan).
    pub unpaired: usize,
    /// Why robots did not pair, when some did not (the first reasons).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub why: Vec<String>,
}

/// The robots of `run` and `base` paired by index where both hashes agree
/// (in the baseline's order), and how they paired.
pub fn pair<'a>(
    run: &'a [RobotRow],
    base: &'a [RobotRow],
) -> (Vec<(&'a RobotRow, &'a RobotRow)>, Pairing) {
    let mut pairs = Vec::new();
    let (mut truth, mut plan, mut missing) = (0, 0, 0);
    for b in base {
        match run.iter().find(|r| r.index == b.index) {
            None => missing += 1,
            Some(r) if r.truth_hash.is_empty() || r.truth_hash != b.truth_hash => truth += 1,
            Some(r) if r.plan_hash != b.plan_hash => plan += 1,
            Some(r) => pairs.push((r, b)),
        }
    }
    let extra = run
        .iter()
        .filter(|r| !base.iter().any(|b| b.index == r.index))
        .count();
    let mut why = Vec::new();
    if truth > 0 {
        why.push(format!(
            "{truth} robots drew another truth (the truth sampler, the tolerances or the seed changed)"
        ));
    }
    if plan > 0 {
        why.push(format!(
            "{plan} robots visited other poses (the pose planner or the planning seed changed)"
        ));
    }
    if missing + extra > 0 {
        why.push(format!("{} robots are in one run only", missing + extra));
    }
    let unpaired = base.len() + run.len() - 2 * pairs.len();
    let paired = pairs.len();
    (
        pairs,
        Pairing {
            paired,
            unpaired,
            why,
        },
    )
}

/// The mean paired difference of one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedDifference {
    /// `d̄`, the mean of `run − baseline` over the robots with both values.
    pub mean: f64,
    /// Its standard error (two-stage with several plans).
    pub se: f64,
    /// Degrees of freedom of `se`: plans − 1 with several plans, else
    /// robots − 1.
    pub df: f64,
    /// Robots with both values.
    pub robots: usize,
    /// Robots with a value in the baseline and none in the run (the code
    /// failed there only).
    pub failed_in_run: usize,
}

/// The mean paired difference of `cell` of `row` over `pairs` (robots
/// whose value is missing in both runs are left out); `None` without two
/// robots that have both values.
pub fn difference(
    pairs: &[(&RobotRow, &RobotRow)],
    row: &str,
    cell: &str,
) -> Option<PairedDifference> {
    let mut by_plan: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    let mut failed_in_run = 0;
    for (r, b) in pairs {
        let (x, y) = (b.cell(row, cell), r.cell(row, cell));
        match (x.filter(|v| v.is_finite()), y.filter(|v| v.is_finite())) {
            (Some(x), Some(y)) => by_plan.entry(b.plan).or_default().push(y - x),
            (Some(_), None) => failed_in_run += 1,
            _ => {}
        }
    }
    let n: usize = by_plan.values().map(Vec::len).sum();
    if n < 2 {
        return None;
    }
    let mean = by_plan.values().flatten().sum::<f64>() / n as f64;
    let k = by_plan.len();
    let (se, df) = if k >= 2 {
        let ss: f64 = by_plan
            .values()
            .map(|d| {
                let nk = d.len() as f64;
                let dk = d.iter().sum::<f64>() / nk;
                (nk * (dk - mean)).powi(2)
            })
            .sum();
        (
            (k as f64 / (k as f64 - 1.0) * ss).sqrt() / n as f64,
            (k - 1) as f64,
        )
    } else {
        let ss: f64 = by_plan.values().flatten().map(|d| (d - mean).powi(2)).sum();
        ((ss / (n as f64 - 1.0) / n as f64).sqrt(), (n - 1) as f64)
    };
    Some(PairedDifference {
        mean,
        se,
        df,
        robots: n,
        failed_in_run,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(index: u64, plan: u64, truth: &str, mean: f64) -> RobotRow {
        RobotRow {
            index,
            plan,
            truth_hash: truth.into(),
            plan_hash: format!("p{plan}"),
            values: [
                ("mean_mm_00001".to_string(), mean),
                ("uncalibrated_mean_mm".to_string(), 4.0),
                ("compensated_mean_mm".to_string(), mean),
            ]
            .into(),
        }
    }

    #[test]
    fn robots_pair_by_truth_and_plan_and_say_why_not() {
        let base: Vec<RobotRow> = (0..6)
            .map(|i| row(i, i % 3, &format!("t{i}"), 0.4))
            .collect();
        let mut run = base.clone();
        run[1].truth_hash = "other".into();
        run[2].plan_hash = "other".into();
        run.pop();
        let (pairs, p) = pair(&run, &base);
        assert_eq!((pairs.len(), p.paired, p.unpaired), (3, 3, 5));
        assert_eq!(p.why.len(), 3, "{p:?}");
        assert!(p.why[0].contains("1 robots drew another truth"), "{p:?}");
        assert!(p.why[1].contains("other poses"), "{p:?}");
        assert!(p.why[2].contains("1 robots are in one run only"), "{p:?}");
    }

    /// With one robot per plan the two-stage SE is the textbook
    /// `s_d / √N`; with two per plan it is the SE of the plan means.
    #[test]
    fn the_paired_standard_error_is_the_t_test_s() {
        let d = [0.010, 0.014, 0.008, 0.012, 0.011, 0.009];
        let base: Vec<RobotRow> = (0..6).map(|i| row(i, i, &format!("t{i}"), 0.4)).collect();
        let run: Vec<RobotRow> = (0..6)
            .map(|i| row(i, i, &format!("t{i}"), 0.4 + d[i as usize]))
            .collect();
        let (pairs, _) = pair(&run, &base);
        let p = difference(&pairs, "00001", "mean_mm").unwrap();
        let m = d.iter().sum::<f64>() / 6.0;
        let sd = (d.iter().map(|v| (v - m).powi(2)).sum::<f64>() / 5.0).sqrt();
        assert!((p.mean - m).abs() < 1e-12 && (p.se - sd / 6f64.sqrt()).abs() < 1e-12);
        assert_eq!((p.df, p.robots), (5.0, 6));
        // Two robots per plan: the plans' means are the units.
        let base2: Vec<RobotRow> = (0..6)
            .map(|i| row(i, i % 3, &format!("t{i}"), 0.4))
            .collect();
        let run2: Vec<RobotRow> = (0..6)
            .map(|i| row(i, i % 3, &format!("t{i}"), 0.4 + d[i as usize]))
            .collect();
        let (pairs, _) = pair(&run2, &base2);
        let p = difference(&pairs, "00001", "mean_mm").unwrap();
        let dk: Vec<f64> = (0..3).map(|k| (d[k] + d[k + 3]) / 2.0).collect();
        let sk = (dk.iter().map(|v| (v - m).powi(2)).sum::<f64>() / 2.0).sqrt();
        assert!((p.se - sk / 3f64.sqrt()).abs() < 1e-12, "{p:?}");
        assert_eq!(p.df, 2.0);
        // The ratio cell is the mean over the uncalibrated mean.
        let r = difference(&pairs, "00001", "ratio_to_uncalibrated").unwrap();
        assert!((r.mean - m / 4.0).abs() < 1e-12);
        // A code that failed on a robot in the run only is counted.
        let mut run3 = run2.clone();
        run3[0].values.insert("mean_mm_00001".into(), f64::NAN);
        let (pairs, _) = pair(&run3, &base2);
        let p = difference(&pairs, "00001", "mean_mm").unwrap();
        assert_eq!((p.robots, p.failed_in_run), (5, 1));
    }

    #[test]
    fn a_robots_csv_without_hashes_is_not_paired_and_garbage_is_named() {
        assert_eq!(parse_robots("robot,mean_mm_00001\n0,0.4\n").unwrap(), None);
        let ok = "robot,uncalibrated_mean_mm,mean_mm_00001,compensated_mean_mm,plan,truth_hash,plan_hash\n0,4.0,0.4,NaN,0,ab,cd\n";
        let rows = parse_robots(ok).unwrap().unwrap();
        assert_eq!(rows[0].truth_hash, "ab");
        assert!(rows[0].values["compensated_mean_mm"].is_nan());
        let bad = ok.replace("0.4,", "x,");
        let e = parse_robots(&bad).unwrap_err();
        assert!(
            e.contains("line 2: mean_mm_00001 = \"x\" is not a number"),
            "{e}"
        );
    }
}
