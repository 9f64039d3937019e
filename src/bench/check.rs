//! `bench check`: a run's `summary.json` against a baseline, cell by cell —
//! per row the mean, standard deviation, 95th percentile, fraction below
//! 1 mm and ratio to the uncalibrated mean, and the compensation's mean
//! after — for regression tests of accuracy tables.
//!
//! - **The same sample** — the same scenario (name and content hash), robot
//!   seed, planning seed, robot count and plan count: every cell must be
//!   equal within 1e-9 relative; any other change is a regression.
//! - **Another sample of the same design** (only seeds or counts differ):
//!   per cell the Welch statistic `t = (run − baseline) / √(SE_run² +
//!   SE_base²)` on the Welch–Satterthwaite degrees of freedom
//!   `ν = SE⁴ / (SE_run⁴/ν_run + SE_base⁴/ν_base)` (Welch 1947), each
//!   summary's `ν` being its rows' `mean_se_df` (plans − 1, or robots − 1
//!   with one plan); the standard errors are the mean's two-level SE and, for
//!   the other cells, the bootstrap intervals as `SE = width / 3.92`. The
//!   two-sided p-values are adjusted over all compared cells by Holm's step-down
//!   method (Holm 1979), which holds the family-wise error rate at `alpha`
//!   under any dependence between the cells. A cell regresses when its
//!   adjusted p-value is below `alpha` *and* it moved by more than the
//!   practical tolerance (the larger of `tol_mm` for cells in mm and
//!   `tol_rel` × the baseline value); a cell without standard errors in
//!   both summaries is held to the practical tolerance alone. The
//!   false-alarm and detection rates of this test are measured in
//!   `results/check_calibration/`.
//! - **The same robots** ([`check_paired`]: a baseline run directory whose
//!   `robots.csv` carries the robots' truth and plan hashes): the robots
//!   whose hashes agree are paired ([`crate::bench::paired`]) and each cell
//!   with a per-robot value (every code's `mean_mm` and
//!   `ratio_to_uncalibrated`, the compensation's `after_mean_mm`) is tested
//!   by the mean paired difference `d̄` over its standard error (two-stage
//!   with plans) on Student's t; the cells without a per-robot value
//!   (`std_mm`, `p95_mm`, `frac_below_1mm`) by the Welch test above, which
//!   is conservative for correlated samples. Holm's adjustment runs over all
//!   of them; a paired cell regresses when its adjusted p-value is below
//!   `alpha` and `|d̄|` exceeds `tol_rel` × the baseline value (the same
//!   robots leave no scatter for an absolute floor to cover), or when a code
//!   failed on a robot in the run only.
//! - A run of another scenario (name or [`crate::scenario::design_hash`])
//!   is refused by the CLI unless `--allow-other-scenario`.

use crate::bench::paired::{PairedDifference, Pairing, RobotRow, difference};
use crate::error::{Error, Result};
use crate::student_t;
use serde::Serialize;
use serde_json::Value;

/// Relative equality of the same sample.
pub const SAME_SAMPLE_REL: f64 = 1e-9;

/// Family-wise false-alarm rate of a check of another sample, per check
/// (`--alpha`): a CI job run on every commit that failed one time in 20 on
/// an unchanged program would be ignored; 1 % keeps the measured false
/// alarms rare and still detects the injected regressions (see
/// `results/check_calibration/`).
pub const DEFAULT_ALPHA: f64 = 0.01;

/// Practical tolerance of a cell (mm) for another sample, when none is
/// given (`bench check --tol-mm`).
pub const DEFAULT_TOL_MM: f64 = 0.005;

/// Practical tolerance of a cell relative to the baseline value for another
/// sample, when none is given (`bench check --tol-rel`).
pub const DEFAULT_TOL_REL: f64 = 0.01;

/// The identity of a sample: equal in both summaries for the exact
/// comparison.
pub const IDENTITY: [&str; 6] = [
    "scenario",
    "scenario_hash",
    "seed",
    "planning_seed",
    "robots",
    "plans",
];

/// The practical tolerance of a different sample.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    /// Absolute, for cells in mm.
    pub mm: f64,
    /// Relative to the baseline value, for every cell.
    pub rel: f64,
    /// Family-wise false-alarm rate of the test ([`DEFAULT_ALPHA`]).
    pub alpha: f64,
}

/// How a check compared its two summaries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Comparison {
    /// The same sample, every cell equal within 1e-9 relative.
    Exact,
    /// The same robots, paired by their hashes.
    Paired,
    /// Two samples, Welch tests.
    TwoSample,
}

/// One compared cell.
#[derive(Debug, Clone, Serialize)]
pub struct CheckedCell {
    /// Row (`00101`, or `compensation`).
    pub row: String,
    /// Key (`mean_mm`, …).
    pub cell: String,
    /// Baseline value (`None`: the cell is missing there).
    pub baseline: Option<f64>,
    /// Run value (`None`: the cell is missing there).
    pub run: Option<f64>,
    /// What the verdict judges: the mean paired difference over the paired
    /// robots for a paired cell, else `run − baseline`.
    pub difference: Option<f64>,
    /// Robots the paired difference is the mean of (`None`: not paired).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paired_robots: Option<usize>,
    /// How far it may move: the practical tolerance, or the change at which
    /// the test rejects even as the cell with the smallest p-value
    /// (Bonferroni's `t_{1−α/2m, ν}` · SE, an upper bound of Holm's), if
    /// larger.
    pub allowed: f64,
    /// The standard error of `difference`: of the mean paired difference,
    /// or the two summaries' combined (`None`: exact comparison, or no
    /// standard error in one of the summaries).
    pub combined_se: Option<f64>,
    /// Degrees of freedom of the statistic (paired: plans − 1, or robots −
    /// 1; else Welch–Satterthwaite's).
    pub df: Option<f64>,
    /// The statistic `difference / combined_se`.
    pub statistic: Option<f64>,
    /// Its two-sided p-value.
    pub p_value: Option<f64>,
    /// The p-value adjusted by Holm's method over the compared cells.
    pub p_holm: Option<f64>,
    /// The shift this check finds with 95 % power from another sample of
    /// the same size: `(t_{1−α/2m, ν} + t_{0.95, ν}) · SE` (the Bonferroni
    /// bound, conservative for Holm; the normal-approximation power of a
    /// two-sided test, Cohen 1988 §2.3, with t quantiles). `None` for the
    /// same sample (every change is found) or without standard errors.
    pub detectable: Option<f64>,
    /// Whether it moved by more than allowed.
    pub regression: bool,
    /// A regression whatever the test says (a code that failed on a robot
    /// in the run only).
    #[serde(skip)]
    failed_in_run: bool,
}

/// The outcome of a check.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// How the summaries were compared.
    pub comparison: Comparison,
    /// How the robots paired (a baseline run directory with robot hashes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pairing: Option<Pairing>,
    /// Same scenario, seeds and counts.
    pub same_sample: bool,
    /// The identity fields that differ (`key: run ≠ baseline`).
    pub differences: Vec<String>,
    /// Family-wise false-alarm rate of the test.
    pub alpha: f64,
    /// The relative practical tolerance (of the baseline value).
    pub tol_rel: f64,
    /// Every compared cell.
    pub cells: Vec<CheckedCell>,
    /// Cells that regressed.
    pub regressions: usize,
    /// Remarks (missing standard errors, different scenario names).
    pub notes: Vec<String>,
}

fn num(v: &Value, k: &str) -> Option<f64> {
    v.get(k).and_then(Value::as_f64)
}

/// SE of a cell from its summary row.
fn se(row: &Value, cell: &str) -> Option<f64> {
    let width = |k: &str| {
        let a = row.get(k)?.as_array()?;
        Some((a.get(1)?.as_f64()? - a.first()?.as_f64()?) / 3.92)
    };
    match cell {
        "mean_mm" | "after_mean_mm" => num(row, "mean_se_mm"),
        "p95_mm" => width("p95_ci95_mm"),
        "std_mm" => width("std_ci95_mm"),
        "frac_below_1mm" => width("frac_below_1mm_ci95"),
        // The bootstrap of the ratio itself; else the mean's SE alone (the
        // uncalibrated mean's scatter left out).
        "ratio_to_uncalibrated" => width("ratio_ci95")
            .or_else(|| Some(num(row, "mean_se_mm")? * num(row, cell)? / num(row, "mean_mm")?)),
        _ => None,
    }
}

/// Degrees of freedom of a row's standard errors: its `mean_se_df`, else
/// the summary's robots − 1.
fn dof(row: &Value, summary: &Value) -> Option<f64> {
    num(row, "mean_se_df")
        .or_else(|| Some(num(summary, "robots")? - 1.0))
        .filter(|d| *d >= 1.0)
}

const ROW_CELLS: [&str; 5] = [
    "mean_mm",
    "std_mm",
    "p95_mm",
    "frac_below_1mm",
    "ratio_to_uncalibrated",
];

/// A row to compare: its name, the baseline's and the run's, the cells.
type Pair<'a> = (
    String,
    Option<&'a Value>,
    Option<&'a Value>,
    Vec<&'static str>,
);

/// Why `run` is not a sample of `base`'s scenario (its name or its design
/// hash differs), if it is not.
pub fn other_scenario(run: &Value, base: &Value) -> Option<String> {
    let g = |v: &Value, k: &str| v.get(k).cloned().unwrap_or(Value::Null);
    if g(run, "scenario") != g(base, "scenario") {
        return Some(format!(
            "another scenario: a run of {} against a baseline of {}",
            g(run, "scenario"),
            g(base, "scenario")
        ));
    }
    let (a, b) = (g(run, "design_hash"), g(base, "design_hash"));
    (!a.is_null() && !b.is_null() && a != b).then(|| {
        format!(
            "another scenario: {} with other settings than the baseline's (the design hash differs: more than seeds or counts changed)",
            g(run, "scenario")
        )
    })
}

/// Compares a run's summary with a baseline's: the same sample within
/// 1e-9, another by Welch tests.
pub fn check(run: &Value, base: &Value, tol: Tolerance) -> Result<Outcome> {
    check_with(run, base, tol, Mode::Summaries)
}

/// Compares a run's summary with a baseline's by Welch tests, even for the
/// same sample (its robots did not pair: the comparison says why).
pub fn check_two_sample(run: &Value, base: &Value, tol: Tolerance) -> Result<Outcome> {
    check_with(run, base, tol, Mode::TwoSample)
}

/// Compares a run with a baseline robot by robot: `pairs` are the robots
/// paired by [`crate::bench::paired::pair`] (at least two), `pairing` how
/// they paired.
pub fn check_paired(
    run: &Value,
    base: &Value,
    tol: Tolerance,
    pairs: &[(&RobotRow, &RobotRow)],
    pairing: Pairing,
) -> Result<Outcome> {
    let mut o = check_with(run, base, tol, Mode::Paired(pairs))?;
    o.pairing = Some(pairing);
    Ok(o)
}

/// How [`check_with`] compares.
#[derive(Clone, Copy)]
enum Mode<'a> {
    /// Exact for the same sample, else Welch.
    Summaries,
    /// Welch.
    TwoSample,
    /// Paired where a cell has per-robot values, else Welch.
    Paired(&'a [(&'a RobotRow, &'a RobotRow)]),
}

fn check_with(run: &Value, base: &Value, tol: Tolerance, mode: Mode) -> Result<Outcome> {
    let bad = |what: &str| {
        Error::Option(format!(
            "bench check: the {what} is not a calbench summary.json"
        ))
    };
    let rows = |v: &Value, what: &str| -> Result<Vec<Value>> {
        v.get("rows")
            .and_then(Value::as_array)
            .cloned()
            .ok_or_else(|| bad(what))
    };
    let (rr, br) = (rows(run, "run")?, rows(base, "baseline")?);
    let differences: Vec<String> = IDENTITY
        .iter()
        .filter(|k| run.get(**k) != base.get(**k))
        .map(|k| {
            let g = |v: &Value| v.get(*k).cloned().unwrap_or(Value::Null);
            format!("{k}: {} ≠ {}", g(run), g(base))
        })
        .collect();
    let same_sample = differences.is_empty();
    let comparison = match mode {
        Mode::Paired(_) => Comparison::Paired,
        Mode::Summaries if same_sample => Comparison::Exact,
        _ => Comparison::TwoSample,
    };
    let mut notes = Vec::new();
    if let Some(why) = other_scenario(run, base) {
        notes.push(why);
    }
    let code = |r: &Value| {
        r.get("code")
            .and_then(Value::as_str)
            .unwrap_or("?")
            .to_string()
    };
    let mut pairs: Vec<Pair> = Vec::new();
    for b in &br {
        let c = code(b);
        pairs.push((
            c.clone(),
            Some(b),
            rr.iter().find(|r| code(r) == c),
            ROW_CELLS.to_vec(),
        ));
    }
    for r in &rr {
        if !br.iter().any(|b| code(b) == code(r)) {
            pairs.push((code(r), None, Some(r), ROW_CELLS.to_vec()));
        }
    }
    pairs.push((
        "compensation".into(),
        base.get("compensation"),
        run.get("compensation"),
        vec!["after_mean_mm"],
    ));
    let mut cells = Vec::new();
    for (row, b, r, keys) in pairs {
        for k in keys {
            // A cell that is there but not a number is bad input, not a
            // regression (a missing cell stays one).
            for (side, v) in [("baseline", b), ("run", r)] {
                if let Some(x) = v.and_then(|v| v.get(k))
                    && !x.is_number()
                    && !x.is_null()
                {
                    return Err(Error::Option(format!(
                        "bench check: the {side}'s row {row} has {k} = {x}, not a number"
                    )));
                }
            }
            let side = |s: Option<&Value>, summary: &Value| {
                s.and_then(|s| Some((se(s, k)?, dof(s, summary)?)))
            };
            let ses = side(b, base).zip(side(r, run));
            let stat = match mode {
                Mode::Paired(pairs) => match difference(pairs, &row, k) {
                    Some(d) => Stat::Paired(d),
                    None => Stat::Welch(ses),
                },
                _ if comparison == Comparison::Exact => Stat::Exact,
                _ => Stat::Welch(ses),
            };
            cells.push(compare(&row, k, b, r, stat, tol, &mut notes));
        }
    }
    if comparison != Comparison::Exact {
        holm(&mut cells, tol);
    }
    let regressions = cells.iter().filter(|c| c.regression).count();
    Ok(Outcome {
        comparison,
        pairing: None,
        same_sample,
        differences,
        alpha: tol.alpha,
        tol_rel: tol.rel,
        cells,
        regressions,
        notes,
    })
}

/// What a cell is tested with.
enum Stat {
    /// Equal within 1e-9 relative.
    Exact,
    /// The two summaries' standard errors and degrees of freedom
    /// (baseline, run), if both have them.
    Welch(Option<((f64, f64), (f64, f64))>),
    /// The mean paired difference of the robots.
    Paired(PairedDifference),
}

/// The statistic of one cell (and, for the exact comparison, its verdict).
fn compare(
    row: &str,
    k: &str,
    b: Option<&Value>,
    r: Option<&Value>,
    stat: Stat,
    tol: Tolerance,
    notes: &mut Vec<String>,
) -> CheckedCell {
    let bv = b.and_then(|b| num(b, k));
    let rv = r.and_then(|r| num(r, k));
    let mut cell = CheckedCell {
        row: row.into(),
        cell: k.into(),
        baseline: bv,
        run: rv,
        difference: None,
        paired_robots: None,
        allowed: 0.0,
        combined_se: None,
        df: None,
        statistic: None,
        p_value: None,
        p_holm: None,
        detectable: None,
        regression: true,
        failed_in_run: false,
    };
    let (Some(x), Some(y)) = (bv, rv) else {
        return cell;
    };
    cell.difference = Some(y - x);
    match stat {
        Stat::Exact => {
            cell.allowed = SAME_SAMPLE_REL * x.abs().max(y.abs());
            cell.regression = (y - x).abs() > cell.allowed;
            return cell;
        }
        Stat::Paired(d) => {
            cell.allowed = tol.rel * x.abs();
            cell.difference = Some(d.mean);
            cell.paired_robots = Some(d.robots);
            cell.combined_se = Some(d.se);
            cell.df = Some(d.df);
            if d.se > 0.0 {
                let t = d.mean / d.se;
                cell.statistic = Some(t);
                cell.p_value = Some(student_t::two_sided_p(t, d.df));
            } else {
                // Every robot moved by the same amount: no scatter to test
                // against; a shift is certain, none is none.
                cell.p_value = Some(if d.mean == 0.0 { 1.0 } else { 0.0 });
            }
            cell.failed_in_run = d.failed_in_run > 0;
            cell.regression = cell.failed_in_run || d.mean.abs() > cell.allowed;
            if d.failed_in_run > 0 {
                notes.push(format!(
                    "{row} {k}: the code failed on {} robots in the run that it calibrated in the baseline",
                    d.failed_in_run
                ));
            }
            return cell;
        }
        Stat::Welch(ses) => {
            cell.allowed = if k.ends_with("_mm") { tol.mm } else { 0.0 }.max(tol.rel * x.abs());
            match ses {
                Some(((sb, nb), (sr, nr))) if sb > 0.0 || sr > 0.0 => {
                    let v = sb * sb + sr * sr;
                    let df = v * v / (sb.powi(4) / nb + sr.powi(4) / nr);
                    let t = (y - x) / v.sqrt();
                    cell.combined_se = Some(v.sqrt());
                    cell.df = Some(df);
                    cell.statistic = Some(t);
                    cell.p_value = Some(student_t::two_sided_p(t, df));
                }
                _ => notes.push(format!(
                    "{row} {k}: no standard error in both summaries, practical tolerance only"
                )),
            }
            cell.regression = (y - x).abs() > cell.allowed;
        }
    }
    cell
}

/// Holm's step-down adjustment over the cells with a p-value: the `i`-th
/// smallest of `m` gets `max_{j ≤ i} min(1, (m − j + 1) p_(j))`; a tested cell
/// regresses when that is below `alpha` and it moved by more than its
/// practical tolerance, which `allowed` then widens to Bonferroni's bound.
fn holm(cells: &mut [CheckedCell], tol: Tolerance) {
    let mut tested: Vec<usize> = (0..cells.len())
        .filter(|&i| cells[i].p_value.is_some())
        .collect();
    tested.sort_by(|&a, &b| {
        cells[a]
            .p_value
            .unwrap_or(1.0)
            .total_cmp(&cells[b].p_value.unwrap_or(1.0))
    });
    let m = tested.len();
    let mut running: f64 = 0.0;
    for (j, &i) in tested.iter().enumerate() {
        let c = &mut cells[i];
        let p = c.p_value.unwrap_or(1.0);
        running = running.max(((m - j) as f64 * p).min(1.0));
        c.p_holm = Some(running);
        let (Some(d), Some(se), Some(df)) = (c.difference, c.combined_se, c.df) else {
            continue;
        };
        let bound = student_t::quantile(1.0 - tol.alpha / (2.0 * m as f64), df) * se;
        c.detectable = Some(bound + student_t::quantile(0.95, df) * se);
        let practical = c.allowed;
        c.allowed = practical.max(bound);
        c.regression = c.failed_in_run || (running < tol.alpha && d.abs() > practical);
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use serde_json::json;

    /// A one-code summary of `robots` robots with the final mean `mean` and
    /// its standard error `se` (mm).
    pub(crate) fn summary(seed: u64, robots: u64, mean: f64, se: f64) -> Value {
        json!({
            "scenario": "s", "seed": seed, "robots": robots,
            "rows": [{
                "code": "00001", "mean_mm": mean, "std_mm": 0.2, "p95_mm": 0.9,
                "frac_below_1mm": 0.97, "ratio_to_uncalibrated": mean / 4.0,
                "mean_se_mm": se, "p95_ci95_mm": [0.8, 1.0],
                "std_ci95_mm": [0.18, 0.22], "frac_below_1mm_ci95": [0.95, 0.99]
            }],
            "compensation": {"after_mean_mm": mean, "mean_se_mm": se}
        })
    }

    pub(crate) const TOL: Tolerance = Tolerance {
        mm: 0.005,
        rel: 0.01,
        alpha: DEFAULT_ALPHA,
    };

    /// A cell of the wrong type is bad input (exit 2 at the command line),
    /// not a regression; a missing cell stays one.
    #[test]
    fn a_cell_that_is_not_a_number_is_bad_input() {
        let b = summary(1, 20, 0.4, 0.02);
        let mut bad = b.clone();
        bad["rows"][0]["mean_mm"] = json!("0.4");
        let e = check(&b, &bad, TOL).unwrap_err().to_string();
        assert!(
            e.contains("baseline's row 00001 has mean_mm = \"0.4\", not a number"),
            "{e}"
        );
        let mut missing = b.clone();
        missing["rows"][0]
            .as_object_mut()
            .unwrap()
            .remove("mean_mm");
        assert!(check(&b, &missing, TOL).unwrap().regressions > 0);
    }

    #[test]
    fn the_same_sample_must_be_equal_to_1e_9() {
        let b = summary(1, 20, 0.4, 0.02);
        let o = check(&b, &b, TOL).unwrap();
        assert!(o.same_sample && o.regressions == 0, "{o:?}");
        let moved = summary(1, 20, 0.4 * (1.0 + 1e-7), 0.02);
        let o = check(&moved, &b, TOL).unwrap();
        // mean, ratio and compensation moved; nothing else did.
        assert_eq!(o.regressions, 3, "{o:?}");
    }

    /// A shift of the `detectable` size is found in about 95 % of sample
    /// pairs, half of it far less often, and without a shift the rule keeps
    /// its family-wise rate: the means of both samples drawn around their
    /// true values with the standard errors the summaries state.
    #[test]
    fn the_detectable_shift_is_found_with_95_percent_power() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let (mu, se) = (0.4, 0.02);
        let o = check(&summary(2, 20, mu, se), &summary(1, 20, mu, se), TOL).unwrap();
        let d = o
            .cells
            .iter()
            .find(|c| c.cell == "mean_mm")
            .and_then(|c| c.detectable)
            .unwrap();
        // (t_{1−0.01/12, 38} + t_{0.95, 38}) · √2 · 0.02 ≈ (3.36 + 1.69) · 0.0283.
        assert!((d / (2f64.sqrt() * se) - 5.05).abs() < 0.1, "{d}");
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let noise = Normal::new(0.0, se).unwrap();
        let mut rate = |shift: f64| {
            let n = 400;
            let hit = (0..n)
                .filter(|_| {
                    let b = summary(1, 20, mu + noise.sample(&mut g), se);
                    let r = summary(2, 20, mu + shift + noise.sample(&mut g), se);
                    check(&r, &b, TOL).unwrap().regressions > 0
                })
                .count();
            hit as f64 / n as f64
        };
        let (full, half, none) = (rate(d), rate(d / 2.0), rate(0.0));
        assert!((0.92..=0.99).contains(&full), "power at d: {full}");
        assert!(half < 0.5, "power at d/2: {half}");
        assert!(none <= 0.02, "false alarms: {none}");
    }

    #[test]
    fn another_sample_is_tested_with_holm_adjusted_welch_tests() {
        let b = summary(1, 20, 0.4, 0.02);
        // SE √2 · 0.02 = 0.0283 mm on ν = 20.5 (19 and 7 degrees of
        // freedom); three cells move together (mean, ratio, compensation),
        // six are tested.
        let near = summary(2, 8, 0.48, 0.02);
        let o = check(&near, &b, TOL).unwrap();
        assert_eq!(o.regressions, 0, "{o:?}");
        let c = &o.cells[0];
        assert!((c.df.unwrap() - 20.46).abs() < 0.01, "{c:?}");
        assert!((c.statistic.unwrap() - 0.08 / 0.02 / 2f64.sqrt()).abs() < 1e-9);
        // p = 0.0102, times 6 by Holm: 0.061, not below 1 %.
        assert!((c.p_holm.unwrap() - 6.0 * c.p_value.unwrap()).abs() < 1e-12);
        let far = summary(2, 8, 0.52, 0.02);
        let o = check(&far, &b, TOL).unwrap();
        assert!(!o.same_sample);
        assert_eq!(o.differences, ["seed: 2 ≠ 1", "robots: 8 ≠ 20"]);
        let moved: Vec<&str> = o
            .cells
            .iter()
            .filter(|c| c.regression)
            .map(|c| c.cell.as_str())
            .collect();
        assert_eq!(moved, ["mean_mm", "ratio_to_uncalibrated", "after_mean_mm"]);
        // Without standard errors only the practical tolerance is left.
        let mut bare = summary(2, 8, 0.404, 0.0);
        bare["rows"][0]
            .as_object_mut()
            .unwrap()
            .remove("mean_se_mm");
        let o = check(&bare, &b, TOL).unwrap();
        assert!(
            o.notes
                .iter()
                .any(|n| n.contains("practical tolerance only"))
        );
        assert!(!o.cells[0].regression, "0.004 mm is within 0.005 mm");
        // Significant but within the practical tolerance: no regression.
        let b = summary(1, 20, 0.4, 0.0001);
        let tiny = summary(2, 20, 0.4035, 0.0001);
        let o = check(&tiny, &b, TOL).unwrap();
        assert!(o.cells[0].p_holm.unwrap() < 1e-6 && o.regressions == 0);
    }

    #[test]
    fn holm_steps_down_and_keeps_the_adjusted_values_monotone() {
        let mk = |p: f64| CheckedCell {
            row: "r".into(),
            cell: "mean_mm".into(),
            baseline: Some(0.0),
            run: Some(1.0),
            allowed: 0.0,
            combined_se: Some(0.1),
            df: Some(10.0),
            statistic: None,
            p_value: Some(p),
            p_holm: None,
            detectable: None,
            regression: false,
            failed_in_run: false,
            difference: Some(1.0),
            paired_robots: None,
        };
        let mut cells: Vec<CheckedCell> = [0.04, 0.001, 0.03, 0.2].map(mk).into();
        holm(&mut cells, TOL);
        let adj: Vec<f64> = cells.iter().map(|c| c.p_holm.unwrap()).collect();
        // 0.001·4, then max(0.004, 0.03·3), max(0.09, 0.04·2), max(…, 0.2).
        let want = [0.09, 0.004, 0.09, 0.2];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-12, "{adj:?}");
        }
        let flagged: Vec<bool> = cells.iter().map(|c| c.regression).collect();
        assert_eq!(flagged, [false, true, false, false]);
    }

    #[test]
    fn another_design_is_named_and_the_seeds_are_not_the_design() {
        let mut b = summary(1, 20, 0.4, 0.02);
        b["design_hash"] = json!("aa");
        let mut r = summary(2, 20, 0.4, 0.02);
        r["design_hash"] = json!("aa");
        assert_eq!(other_scenario(&r, &b), None);
        r["design_hash"] = json!("bb");
        assert!(other_scenario(&r, &b).unwrap().contains("design hash"));
        r["scenario"] = json!("t");
        assert!(other_scenario(&r, &b).unwrap().contains("a run of \"t\""));
    }

    #[test]
    fn a_missing_row_is_a_regression_and_garbage_an_error() {
        let b = summary(1, 20, 0.4, 0.02);
        let mut r = b.clone();
        r["rows"][0]["code"] = json!("00011");
        let o = check(&r, &b, TOL).unwrap();
        assert_eq!(o.regressions, 10, "{o:?}");
        assert!(check(&json!({"x": 1}), &b, TOL).is_err());
    }
}
