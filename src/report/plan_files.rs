//! `bench plan`'s files: `poses.csv` (the rows to run on the robot) and
//! `plan.md` (what the plan is and predicts).

use crate::model::polygon::JointKind;
use crate::plan::measurement::{MeasurementPlan, RowKind};
use crate::report::table::Table;
use crate::scenario::Scenario;
use crate::units::Units;
use std::fmt::Write;

/// A joint value in the plan's units.
fn in_units(u: &Units, kind: JointKind, v: f64) -> f64 {
    match kind {
        JointKind::Revolute => v / u.angle,
        JointKind::Prismatic => v / u.length,
    }
}

/// The units' names.
fn unit_names(u: &Units) -> (&'static str, &'static str) {
    (
        if u.length == 1.0 { "m" } else { "mm" },
        if u.angle == 1.0 { "rad" } else { "deg" },
    )
}

/// The instrument's station column names.
fn station_names(sc: &Scenario) -> Vec<String> {
    let m = &sc.cell.measurement;
    if m.mocap.is_some() {
        vec!["seen_mocap".into()]
    } else if m.tracker.is_some() {
        vec!["seen_tracker".into()]
    } else {
        (1..=m.stations.len())
            .map(|k| format!("seen_station{k}"))
            .collect()
    }
}

/// `poses.csv`: `row,kind,<joint>…,dir_<joint>…,seen_<station>…` — the rows
/// in run order, `kind` `measure` or `via`, joint values in `u`, the sign of
/// each joint's last move (what `bench calibrate` reads from `dir_`
/// columns), and per station the points it sees (`1;2`).
pub fn poses_csv(sc: &Scenario, plan: &MeasurementPlan, u: Units) -> String {
    let joints = &sc.model.polygon.joints;
    let stations = station_names(sc);
    let mut s = String::from("row,kind");
    for j in joints {
        let _ = write!(s, ",{}", j.name);
    }
    for j in joints {
        let _ = write!(s, ",dir_{}", j.name);
    }
    for st in &stations {
        let _ = write!(s, ",{st}");
    }
    s.push('\n');
    for (i, r) in plan.rows.iter().enumerate() {
        let _ = write!(s, "{},{}", i + 1, r.kind.word());
        for (j, v) in joints.iter().zip(&r.q) {
            let _ = write!(s, ",{:.9}", in_units(&u, j.kind, *v));
        }
        for d in &r.dir {
            let _ = write!(s, ",{}", *d as i32);
        }
        for k in 1..=stations.len() {
            let pts: Vec<String> = r
                .seen
                .iter()
                .enumerate()
                .filter(|(_, st)| st.contains(&k))
                .map(|(p, _)| (p + 1).to_string())
                .collect();
            let _ = write!(s, ",{}", pts.join(";"));
        }
        s.push('\n');
    }
    s
}

/// `plan.md`.
pub fn plan_md(sc: &Scenario, plan: &MeasurementPlan, u: Units, command: &str) -> String {
    let (lu, au) = unit_names(&u);
    let count = |k: RowKind| plan.rows.iter().filter(|r| r.kind == k).count();
    let (measured, vias) = (count(RowKind::Measure), count(RowKind::Via));
    let mut s = format!(
        "# Measurement plan: {}\n\n`{command}` (calbench {}). `poses.csv` holds the {} rows in run order ({measured} identification poses to measure, {vias} via rows to move through, then the {} verification poses; joint values in {lu} and {au}, `dir_<joint>` the sign of each joint's last move, which `bench calibrate` reads).\n\n",
        sc.name,
        env!("CARGO_PKG_VERSION"),
        plan.rows.len(),
        plan.verification
    );
    let _ = writeln!(
        s,
        "## The route\n\n- Travel through the identification poses {:.1} s (nearest neighbour in travel time: {:.1} s; the bench's own order of the same poses: {:.1} s), {:.1} s with the verification poses, with {}.",
        plan.travel_ident_s,
        plan.travel_nearest_s,
        plan.travel_bench_s,
        plan.travel_s,
        plan.speeds_source
    );
    let _ = writeln!(
        s,
        "- Expected measuring time {:.1} min: the travel and {:.0} s at each of the {} poses, verification included (settling and measuring; a stated assumption for this instrument, `--dwell-s`).",
        (plan.travel_s + plan.dwell_s * (measured + plan.verification) as f64) / 60.0,
        plan.dwell_s,
        measured + plan.verification
    );
    let _ = writeln!(
        s,
        "- Clearance: every pose and every move between consecutive rows clears the link capsules and the floor by {} m (moves bisected until no capsule end moves more than the margin between samples); the poses were selected from the {} of {} candidates that clear it; {} move{} routed through a detour, {} pose{} dropped.",
        plan.margin_m,
        plan.too_close.1 - plan.too_close.0,
        plan.too_close.1,
        plan.routed,
        if plan.routed == 1 { "" } else { "s" },
        plan.dropped.len(),
        if plan.dropped.len() == 1 { "" } else { "s" }
    );
    for d in &plan.dropped {
        let _ = writeln!(s, "  - dropped: {d}");
    }
    let _ = writeln!(
        s,
        "- Approach directions: {} via row{} set a joint's approach so that every joint reaches its poses from each side in at least 40 % of them where the order alone does not.\n",
        plan.balance_vias,
        if plan.balance_vias == 1 { "" } else { "s" }
    );
    let mut t = Table::new(&["joint", "from below (+)", "from above (−)"]);
    for (j, (up, down)) in sc.model.polygon.joints.iter().zip(&plan.approach) {
        t.row(vec![
            format!("`{}`", j.name),
            up.to_string(),
            down.to_string(),
        ]);
    }
    s.push_str(&t.markdown());
    let _ = writeln!(
        s,
        "\n## What this plan predicts\n\n{} simulated robots of the scenario (the bench's robots 0–{}) moved through these rows, measured, calibrated with each code and verified on the plan's {} verification poses: the mean over the robots of each robot's mean error norm (mm), its 95 % interval, where another sample of {} robots' mean falls with 95 %, and the robots' 5–95 % range. Parameters, rank and condition number: the code's scaled Jacobian at the nominal model over the {measured} poses. O1 of the poses {:.4e} (as many random candidates: {:.4e}). The calibrations are the scenario's `[identify]`: on the real robot's data, `bench calibrate --groups CODE {}` calibrates the same way.\n",
        plan.robots,
        plan.robots - 1,
        plan.verification,
        plan.robots,
        plan.o1.0,
        plan.o1.1,
        crate::plan::measurement::calibrate_flags(sc).join(" ")
    );
    let mut t = Table::new(&[
        "code",
        "groups",
        "parameters",
        "rank",
        "condition",
        "robots",
        "mean (mm)",
        "95 % interval",
        "another sample's mean, 95 %",
        "robots 5–95 %",
    ]);
    for c in &plan.codes {
        t.row(vec![
            format!("`{}`", c.code.code()),
            crate::bench::table::groups(c.code).join(" + "),
            c.params.to_string(),
            c.rank.to_string(),
            format!("{:.1}", c.condition),
            c.robots.to_string(),
            format!("{:.4}", c.mean_mm),
            format!("{:.4}–{:.4}", c.ci95_mm[0], c.ci95_mm[1]),
            format!("{:.4}–{:.4}", c.next_sample95_mm[0], c.next_sample95_mm[1]),
            format!("{:.4}–{:.4}", c.robot_range_mm[0], c.robot_range_mm[1]),
        ]);
    }
    s.push_str(&t.markdown());
    s
}
