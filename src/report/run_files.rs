//! The files of a run (`bench run`, `bench merge`): `table.md`,
//! `table.csv`, `summary.json`, the histograms, `robots.csv`,
//! `metadata.json` — rendered from the run's data.

use crate::bench::robot::RobotResult;
use crate::bench::run::{Run, ShardsMeta};
use crate::bench::table::{self, Summary};
use crate::error::Result;
use crate::helpers::{git_commit, json};
use crate::report::histogram;
use crate::report::table::Table;
use crate::scenario::Scenario;
use serde::Serialize;
use std::fmt::Write;

/// Every file `bench run` writes into its output directory (the rest of
/// the directory, e.g. `study/`, is carried over untouched).
pub const OUTPUTS: [&str; 7] = [
    "table.md",
    "table.csv",
    "summary.json",
    "histogram.txt",
    "histogram.svg",
    "robots.csv",
    "metadata.json",
];

/// Run metadata (`metadata.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Metadata {
    /// Scenario file as given.
    pub scenario_file: String,
    /// Seed.
    pub seed: u64,
    /// Robots.
    pub robots: usize,
    /// Threads.
    pub threads: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// calbench version.
    pub version: String,
    /// Git commit of the source tree, when it can be read (`-dirty` if
    /// `src`, `scenarios` or the manifests differ from it).
    pub git_commit: String,
    /// Poses simulated and dropped.
    pub simulated_poses: usize,
    /// Dropped poses.
    pub dropped_poses: usize,
    /// Candidate pools (identification, verification).
    pub candidates: [usize; 2],
    /// Parameters the selection optimised, O1 of the selected set and of a random set.
    pub selected_parameters: usize,
    /// O1 of the selected identification poses.
    pub o1_selected: f64,
    /// O1 of as many random candidates.
    pub o1_random: f64,
    /// Simulation time step (s) and seconds per move.
    pub dt_s: f64,
    /// Seconds per move.
    pub move_s: f64,
    /// Model selection of the identifications (`identify.select` or `--select`).
    pub select: String,
    /// Significance factor `k` (`identify.significance`).
    pub significance: f64,
    /// SHA-256 of the scenario and its nominal robot.
    pub scenario_hash: String,
    /// The shards a merged run came from (absent for one process).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shards: Option<ShardsMeta>,
}

/// The files of a run: `table.md`, `table.csv`, `summary.json`,
/// `histogram.txt`, `histogram.svg`, `robots.csv`, `metadata.json`.
pub fn render(sc: &Scenario, run: &Run) -> Result<Vec<(String, String)>> {
    let s = &run.summary;
    // The final model: the one compensation uses.
    let final_code = sc.identify.compensation;
    let values = table::pooled(sc, &run.robots, final_code);
    let w = histogram::bin_width(&values);
    let title = format!(
        "{}: verification error norms after identification with code {} ({})",
        sc.name,
        final_code.code(),
        crate::io::count::count(s.robots, "robot", "robots")
    );
    Ok(vec![
        ("table.md".into(), table_markdown(sc, s)),
        ("table.csv".into(), crate::report::run_table::csv(s)),
        ("summary.json".into(), json(s)?),
        ("histogram.txt".into(), histogram::text(&title, &values, w)),
        ("histogram.svg".into(), histogram::svg(&title, &values, w)?),
        (
            "robots.csv".into(),
            robots_csv(sc, &run.robots, s.plans.max(1) as u64),
        ),
        ("metadata.json".into(), json(&metadata(sc, run))?),
    ])
}

/// `table.md`: the run, the table, the compensation line, the work done.
fn table_markdown(sc: &Scenario, s: &Summary) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# {} — accuracy table\n", sc.name);
    let _ = writeln!(
        md,
        "`bench run {}`: {} (seed {}), {} identification poses ({}) and {} verification poses per robot; every measured verification point of every robot pooled. Uncalibrated (base frame and points fitted): mean {:.3} mm, std {:.3} mm, max {:.3} mm.\n",
        sc.file.display(),
        crate::io::count::count(s.robots, "Monte-Carlo robot", "Monte-Carlo robots"),
        s.seed,
        s.identification_poses,
        s.selection,
        s.verification_poses,
        s.uncalibrated.mean_mm,
        s.uncalibrated.std_mm,
        s.uncalibrated.max_mm
    );
    md.push_str(&crate::report::run_table::markdown(s));
    if s.plans > 1 {
        md.push_str(&plan_level_markdown(s));
    }
    let c = &s.compensation;
    let _ = writeln!(
        md,
        "\nOff-line compensation with code `{}` on the simulated robots ({} targets, {} failed): positioning error of the first point {:.3} mm before, **{:.3} mm after** (std {:.3}, max {:.3}); the prediction error of that code at the same points is {:.3} mm ({:+.1} %).",
        c.code,
        c.targets,
        c.failed,
        c.before_mean_mm,
        c.after_mean_mm,
        c.after_std_mm,
        c.after_max_mm,
        c.predicted_mean_mm,
        100.0 * c.relative_to_prediction
    );
    let _ = writeln!(
        md,
        "\n{} poses simulated, {} dropped (not measured by two stations, or not settled); wall time {:.1} s on {}.",
        s.simulated_poses,
        s.dropped_poses,
        s.wall_s,
        crate::io::count::count(s.threads, "thread", "threads")
    );
    md
}

/// With several pose plans: per code the mean's two-level standard error,
/// its t interval and, where every plan has two robots or more, the parts
/// of the robots and of the plans and the plans' share of the variance.
fn plan_level_markdown(s: &Summary) -> String {
    let mut md = format!(
        "\nThe robots ran on {} independent pose plans (robot r on plan r mod {}; planning seed {}): the intervals contain the plan's scatter. Standard error of the mean over plans and robots, its t interval on plans − 1 degrees of freedom, and its parts:\n\n",
        s.plans, s.plans, s.planning_seed
    );
    let mut t = Table::new(&[
        "code",
        "mean (mm)",
        "SE (mm)",
        "95 % interval (mm)",
        "robots' part (mm)",
        "plans' part (mm)",
        "plans' share of a robot's variance",
    ]);
    let f = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.4}"));
    for r in &s.rows {
        let u = &r.uncertainty;
        t.row(vec![
            format!("`{}`", r.code),
            format!("{:.3}", r.mean_mm),
            f(u.mean_se_mm),
            u.mean_ci95_mm
                .map_or("—".into(), |c| format!("{:.3}–{:.3}", c[0], c[1])),
            f(u.mean_se_robots_mm),
            f(u.mean_se_plans_mm),
            u.plan_variance_share
                .map_or("—".into(), |v| format!("{:.0} %", 100.0 * v)),
        ]);
    }
    md.push_str(&t.markdown());
    md
}

/// `robots.csv`: per robot, poses measured and dropped, the mean of every
/// code and after compensation, its pose plan (robot r on plan r mod plans)
/// and the hashes of its truth and of its plan (what `bench check` pairs
/// robots by).
fn robots_csv(sc: &Scenario, robots: &[RobotResult], plans: u64) -> String {
    let mut robots_csv =
        String::from("robot,identification,verification,dropped,uncalibrated_mean_mm");
    for c in &sc.identify.codes {
        let _ = write!(robots_csv, ",mean_mm_{}", c.code());
    }
    robots_csv.push_str(",compensated_mean_mm,plan,truth_hash,plan_hash\n");
    for r in robots {
        let m = |v: &[f64]| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let _ = write!(
            robots_csv,
            "{},{},{},{},{:.6}",
            r.index,
            r.identification,
            r.verification,
            r.dropped.len(),
            m(&r.uncalibrated_mm)
        );
        for c in &r.rows {
            let _ = write!(robots_csv, ",{:.6}", m(&c.norms_mm));
        }
        let _ = writeln!(
            robots_csv,
            ",{:.6},{},{},{}",
            m(&r.compensation.after_mm),
            r.index % plans,
            r.truth_hash,
            r.plan_hash
        );
    }
    robots_csv
}

/// `metadata.json`.
fn metadata(sc: &Scenario, run: &Run) -> Metadata {
    let s = &run.summary;
    Metadata {
        scenario_file: sc.file.display().to_string(),
        seed: s.seed,
        robots: s.robots,
        threads: s.threads,
        wall_s: s.wall_s,
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: git_commit(),
        simulated_poses: s.simulated_poses,
        dropped_poses: s.dropped_poses,
        candidates: [
            run.planning.identification_candidates,
            run.planning.verification_candidates,
        ],
        selected_parameters: run.planning.selected_parameters,
        o1_selected: run.planning.o1,
        o1_random: run.planning.o1_random,
        dt_s: sc.cell.settings.dt,
        move_s: sc.cell.move_time,
        select: sc.identify.select.name().into(),
        significance: sc.identify.significance,
        scenario_hash: sc.content_hash.clone(),
        shards: run.shards.clone(),
    }
}
