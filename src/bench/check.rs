//! `bench check`: a run's `summary.json` against a baseline, cell by cell —
//! per row the mean, standard deviation, 95th percentile, fraction below
//! 1 mm and ratio to the uncalibrated mean, and the compensation's mean
//! after — for regression tests of accuracy tables.
//!
//! - Same seed and robot count (the same Monte-Carlo sample): every cell must
//!   be equal within 1e-9 relative; any other change is a regression.
//! - Otherwise a cell regresses only if it moved by more than
//!   `max(practical tolerance, 3 × √(SE_run² + SE_baseline²))`, the practical
//!   tolerance being the larger of `tol_mm` (cells in mm) and `tol_rel` ×
//!   the baseline value; the standard errors come from the summaries (the
//!   mean's cluster SE, the bootstrap intervals as `SE = width / 3.92`).

use crate::error::{Error, Result};
use serde::Serialize;
use serde_json::Value;
use std::fmt::Write as _;

/// Relative equality of the same sample.
pub const SAME_SAMPLE_REL: f64 = 1e-9;

/// The practical tolerance of a different sample.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    /// Absolute, for cells in mm.
    pub mm: f64,
    /// Relative to the baseline value, for every cell.
    pub rel: f64,
}

/// One compared cell.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// Row (`00101`, or `compensation`).
    pub row: String,
    /// Key (`mean_mm`, …).
    pub cell: String,
    /// Baseline value (`None`: the cell is missing there).
    pub baseline: Option<f64>,
    /// Run value (`None`: the cell is missing there).
    pub run: Option<f64>,
    /// How far it may move.
    pub allowed: f64,
    /// The combined standard error the allowance used (`None`: same sample,
    /// or no standard error in one of the summaries).
    pub combined_se: Option<f64>,
    /// Whether it moved by more than allowed.
    pub regression: bool,
}

/// The outcome of a check.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// Same seed and robot count: compared within 1e-9 relative.
    pub same_sample: bool,
    /// Every compared cell.
    pub cells: Vec<Cell>,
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

/// Compares a run's summary with a baseline's.
pub fn check(run: &Value, base: &Value, tol: Tolerance) -> Result<Outcome> {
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
    let same_sample =
        run.get("seed") == base.get("seed") && run.get("robots") == base.get("robots");
    let mut notes = Vec::new();
    if run.get("scenario") != base.get("scenario") {
        notes.push(format!(
            "scenario {} against a baseline of {}",
            run.get("scenario").unwrap_or(&Value::Null),
            base.get("scenario").unwrap_or(&Value::Null)
        ));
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
            cells.push(compare(&row, k, b, r, same_sample, tol, &mut notes));
        }
    }
    let regressions = cells.iter().filter(|c| c.regression).count();
    Ok(Outcome {
        same_sample,
        cells,
        regressions,
        notes,
    })
}

fn compare(
    row: &str,
    k: &str,
    b: Option<&Value>,
    r: Option<&Value>,
    same_sample: bool,
    tol: Tolerance,
    notes: &mut Vec<String>,
) -> Cell {
    let bv = b.and_then(|b| num(b, k));
    let rv = r.and_then(|r| num(r, k));
    let mut cell = Cell {
        row: row.into(),
        cell: k.into(),
        baseline: bv,
        run: rv,
        allowed: 0.0,
        combined_se: None,
        regression: true,
    };
    let (Some(x), Some(y)) = (bv, rv) else {
        return cell;
    };
    if same_sample {
        cell.allowed = SAME_SAMPLE_REL * x.abs().max(y.abs());
    } else {
        let practical = if k.ends_with("_mm") { tol.mm } else { 0.0 }.max(tol.rel * x.abs());
        let ses = b.and_then(|b| se(b, k)).zip(r.and_then(|r| se(r, k)));
        cell.combined_se = ses.map(|(p, q)| (p * p + q * q).sqrt());
        if cell.combined_se.is_none() {
            notes.push(format!(
                "{row} {k}: no standard error in both summaries, practical tolerance only"
            ));
        }
        cell.allowed = practical.max(3.0 * cell.combined_se.unwrap_or(0.0));
    }
    cell.regression = (y - x).abs() > cell.allowed;
    cell
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{v:.6}"))
}

/// The outcome as Markdown: a line, then the table of every compared cell
/// (the regressions marked).
pub fn markdown(o: &Outcome) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} of {} cells moved beyond their allowance ({}).\n",
        o.regressions,
        o.cells.len(),
        if o.same_sample {
            "same seed and robots: equal within 1e-9 relative"
        } else {
            "another sample: max(practical tolerance, 3 combined standard errors)"
        }
    );
    let _ = writeln!(
        t,
        "| row | cell | baseline | run | change | combined SE | allowed | |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|");
    for c in &o.cells {
        let change = c.baseline.zip(c.run).map(|(b, r)| r - b);
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {:.3e} | {} |",
            c.row,
            c.cell,
            fmt(c.baseline),
            fmt(c.run),
            change.map_or("—".into(), |d| format!("{d:+.3e}")),
            c.combined_se.map_or("—".into(), |v| format!("{v:.3e}")),
            c.allowed,
            if c.regression { "**moved**" } else { "ok" }
        );
    }
    for n in &o.notes {
        let _ = writeln!(t, "\nnote: {n}");
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn summary(seed: u64, robots: u64, mean: f64, se: f64) -> Value {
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

    const TOL: Tolerance = Tolerance {
        mm: 0.005,
        rel: 0.01,
    };

    #[test]
    fn the_same_sample_must_be_equal_to_1e_9() {
        let b = summary(1, 20, 0.4, 0.02);
        let o = check(&b, &b, TOL).unwrap();
        assert!(o.same_sample && o.regressions == 0, "{o:?}");
        let moved = summary(1, 20, 0.4 * (1.0 + 1e-7), 0.02);
        let o = check(&moved, &b, TOL).unwrap();
        // mean, ratio and compensation moved; nothing else did.
        assert_eq!(o.regressions, 3, "{}", markdown(&o));
        assert!(markdown(&o).contains("| 00001 | mean_mm |"));
    }

    #[test]
    fn another_sample_may_move_by_three_standard_errors() {
        let b = summary(1, 20, 0.4, 0.02);
        // 3 √2 · 0.02 = 0.085 mm allowed.
        let near = summary(2, 8, 0.48, 0.02);
        assert_eq!(check(&near, &b, TOL).unwrap().regressions, 0);
        let far = summary(2, 8, 0.50, 0.02);
        let o = check(&far, &b, TOL).unwrap();
        assert!(!o.same_sample);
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
    }

    #[test]
    fn a_missing_row_is_a_regression_and_garbage_an_error() {
        let b = summary(1, 20, 0.4, 0.02);
        let mut r = b.clone();
        r["rows"][0]["code"] = json!("00011");
        let o = check(&r, &b, TOL).unwrap();
        assert_eq!(o.regressions, 10, "{}", markdown(&o));
        assert!(check(&json!({"x": 1}), &b, TOL).is_err());
    }
}
