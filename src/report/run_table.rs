//! The accuracy table of a run as Markdown and CSV (`table.md`,
//! `table.csv`; `summary.json` is the same data serialised).

use crate::bench::table::Summary;
use crate::report::table::Table;
use std::fmt::Write;

/// The table in the paper's layout (code, mean, standard deviation) plus the
/// bench's columns, as Markdown.
pub fn markdown(s: &Summary) -> String {
    let mut t = Table::new(&[
        "code",
        "groups",
        "mean (mm)",
        "std (mm)",
        "max (mm)",
        "p95 (mm)",
        "< 0.5 mm",
        "< 1 mm",
        "ratio",
        "robot means (mm)",
        "rank",
    ]);
    for r in &s.rows {
        let rank = if r.rank_min == r.rank_max {
            r.rank_min.to_string()
        } else {
            format!("{}–{}", r.rank_min, r.rank_max)
        };
        let failed = if r.failed_robots > 0 || r.unconverged_robots > 0 {
            format!(
                " ({} failed, {} not converged)",
                r.failed_robots, r.unconverged_robots
            )
        } else {
            String::new()
        };
        t.row(vec![
            format!("`{}`", r.code),
            r.groups.join(" + "),
            format!("{:.3}", r.mean_mm),
            format!("{:.3}", r.std_mm),
            format!("{:.3}", r.max_mm),
            format!("{:.3}", r.p95_mm),
            format!("{:.1} %", 100.0 * r.frac_below_0_5mm),
            format!("{:.1} %", 100.0 * r.frac_below_1mm),
            format!("{:.3}", r.ratio_to_uncalibrated),
            format!("{:.3}–{:.3}", r.robot_mean_mm_min, r.robot_mean_mm_max),
            format!("{rank}{failed}"),
        ]);
    }
    t.markdown()
}

/// The table as CSV (one row per code, the `summary.json` row keys).
pub fn csv(s: &Summary) -> String {
    let mut t = String::from(
        "code,groups,mean_mm,std_mm,max_mm,p95_mm,frac_below_0_5mm,frac_below_1mm,ratio_to_uncalibrated,robot_mean_mm_min,robot_mean_mm_max,points,failed_robots,unconverged_robots,rank_min,rank_max\n",
    );
    for r in &s.rows {
        let _ = writeln!(
            t,
            "{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{}",
            r.code,
            r.groups.join("+"),
            r.mean_mm,
            r.std_mm,
            r.max_mm,
            r.p95_mm,
            r.frac_below_0_5mm,
            r.frac_below_1mm,
            r.ratio_to_uncalibrated,
            r.robot_mean_mm_min,
            r.robot_mean_mm_max,
            r.points,
            r.failed_robots,
            r.unconverged_robots,
            r.rank_min,
            r.rank_max
        );
    }
    t
}
