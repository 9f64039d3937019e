//! `bench check`'s outcome as a Markdown diff table.

use crate::bench::check::{Comparison, Outcome};
use crate::report::table::Table;
use std::fmt::Write;

/// What another sample can find: the range, over the `mean_mm` cells and
/// the compensated mean, of the 95 %-power shift relative to the baseline.
fn power_line(o: &Outcome) -> Option<String> {
    let rel: Vec<f64> = o
        .cells
        .iter()
        .filter(|c| c.cell == "mean_mm" || c.cell == "after_mean_mm")
        .filter_map(|c| Some(c.detectable? / c.baseline?.abs()))
        .filter(|v| v.is_finite())
        .collect();
    let lo = rel.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = rel.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (!rel.is_empty()).then(|| {
        let advice = if o.comparison == Comparison::Paired {
            "with these robots"
        } else {
            "smaller regressions of code need the same sample (rerun the baseline's seeds, check against its run directory)"
        };
        format!(
            "With 95 % power this check finds shifts of the mean errors of {:.1}–{:.1} % of the baseline (per cell: `detectable`); {advice}.",
            100.0 * lo,
            100.0 * hi
        )
    })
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
        match (o.comparison, &o.pairing) {
            (Comparison::Exact, _) =>
                "the same sample (scenario, seeds and counts): equal within 1e-9 relative"
                    .to_string(),
            (Comparison::Paired, Some(p)) => format!(
                "the same robots, {} paired{}: per cell the mean paired difference over the robots and its t test (std, p95 and fraction below 1 mm, without per-robot values: Welch t tests of the summaries), Holm-adjusted to a family-wise α = {}, and the practical tolerance of {} % of the baseline",
                p.paired,
                if p.unpaired > 0 {
                    format!(", {} not ({})", p.unpaired, p.why.join("; "))
                } else {
                    String::new()
                },
                o.alpha,
                100.0 * o.tol_rel
            ),
            _ => format!(
                "another sample ({}): Welch t tests, Holm-adjusted to a family-wise α = {}, and the practical tolerance",
                if o.differences.is_empty() {
                    "its robots did not pair".to_string()
                } else {
                    o.differences.join("; ")
                },
                o.alpha
            ),
        }
    );
    if let Some(line) = power_line(o) {
        let _ = writeln!(t, "{line}\n");
    }
    let change_header = format!(
        "change{}",
        if o.comparison == Comparison::Paired {
            " (paired: mean over the robots)"
        } else {
            ""
        }
    );
    let mut table = Table::new(&[
        "row",
        "cell",
        "baseline",
        "run",
        &change_header,
        "SE",
        "t",
        "p (Holm)",
        "allowed",
        "detectable (95 % power)",
        "",
    ]);
    for c in &o.cells {
        let change = c.difference;
        table.row(vec![
            c.row.to_string(),
            c.cell.to_string(),
            fmt(c.baseline),
            fmt(c.run),
            change.map_or("—".into(), |d| {
                if d == 0.0 {
                    "0".into()
                } else {
                    format!("{d:+.3e}")
                }
            }),
            c.combined_se.map_or("—".into(), |v| format!("{v:.3e}")),
            c.statistic.map_or("—".into(), |v| format!("{v:+.2}")),
            c.p_holm.map_or("—".into(), |v| format!("{v:.3}")),
            format!("{:.3e}", c.allowed),
            c.detectable.map_or("—".into(), |v| format!("{v:.3e}")),
            if c.regression { "**moved**" } else { "ok" }.to_string(),
        ]);
    }
    t.push_str(&table.markdown());
    for n in &o.notes {
        let _ = writeln!(t, "\nnote: {n}");
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::check::check;
    use crate::bench::check::tests::{TOL, summary};

    /// The moved cells are rows of the table; another sample's check says
    /// what it can detect.
    #[test]
    fn the_table_names_the_moved_cells_and_the_detectable_shift() {
        let b = summary(1, 20, 0.4, 0.02);
        let moved = summary(1, 20, 0.4 * (1.0 + 1e-7), 0.02);
        let o = check(&moved, &b, TOL).unwrap();
        assert!(
            markdown(&o).contains("| 00001 | mean_mm |"),
            "{}",
            markdown(&o)
        );
        let o = check(&summary(2, 20, 0.4, 0.02), &b, TOL).unwrap();
        let md = markdown(&o);
        assert!(
            md.contains("With 95 % power this check finds shifts"),
            "{md}"
        );
    }
}
