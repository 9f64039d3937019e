//! `bench run`: plan the poses, run the Monte-Carlo robots in parallel
//! (rayon, one robot per task, results collected in robot order so the
//! output is bit-identical for any thread count), summarise and render.

use crate::bench::histogram;
use crate::bench::progress::Progress;
use crate::bench::raw::Planning;
use crate::bench::robot::{RobotResult, run_robot};
use crate::bench::table::{self, Summary};
use crate::error::Result;
use crate::helpers::{git_commit, json};
use crate::plan::sets::{PoseSets, plans};
use crate::scenario::Scenario;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write;
use std::io::IsTerminal;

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

/// A finished run.
pub struct Run {
    /// The summary (`summary.json`).
    pub summary: Summary,
    /// Per-robot results, in robot order.
    pub robots: Vec<RobotResult>,
    /// What the pose planning found.
    pub planning: Planning,
    /// The shards it was merged from (`None`: one process).
    pub shards: Option<ShardsMeta>,
}

/// The shard bookkeeping of a merged run (`metadata.json` `shards`).
#[derive(Debug, Clone, Serialize)]
pub struct ShardsMeta {
    /// Number of shards.
    pub count: usize,
    /// Where the shards took their index from (`--shard`, `slurm`, `kubernetes`).
    pub sources: Vec<String>,
    /// The shard directories merged, in shard order.
    pub dirs: Vec<String>,
    /// Wall time of every shard (s), in shard order.
    pub wall_s: Vec<f64>,
    /// Threads of every shard.
    pub threads: Vec<usize>,
}

/// How `run_units` runs.
pub struct RunOptions<'a> {
    /// No progress bar or per-robot lines.
    pub quiet: bool,
    /// Where finished robots and the plan are kept for `--resume`.
    pub progress: Option<&'a Progress>,
    /// The plans of an interrupted run, if it got that far.
    pub plan: Option<Vec<PoseSets>>,
}

/// Plans the poses (unless `opts.plan` has them: [`crate::plan::sets::plans`],
/// `robots` decides how many with [`Scenario::plans_for`]) and runs the
/// Monte-Carlo robots `which` of `sc` (robot `r` on plan `r mod plans`) — the work units of a run or of its shard — in
/// parallel on the current rayon pool (`bench::jobs` runs the units of all
/// its scenarios on one pool); the results come back in the order of
/// `which`, whatever the thread count. Every finished robot is kept in
/// `opts.progress`. A progress bar only if `bar`, else a line per finished
/// robot unless `opts.quiet`.
pub fn run_units(
    sc: &Scenario,
    robots: usize,
    which: &[u64],
    opts: &RunOptions,
    bar: bool,
) -> Result<(Vec<RobotResult>, Vec<PoseSets>)> {
    let count = sc.plans_for(robots);
    let poses = match &opts.plan {
        Some(p) if p.len() == count => p.clone(),
        // The pose selection scans its candidates in parallel, on the same pool.
        _ => {
            let p = plans(sc, count)?;
            if let Some(pr) = opts.progress {
                pr.save_plan(&p)?;
            }
            p
        }
    };
    // Without a terminal the bar is silent; a line per finished robot instead.
    let log = !opts.quiet && (!bar || !std::io::stderr().is_terminal());
    let bar = progress_bar(sc, which.len(), opts.quiet || !bar);
    let results: Vec<Result<RobotResult>> = which
        .par_iter()
        .map(|&r| {
            let out = run_robot(sc, &poses[r as usize % count], r)
                .map_err(|e| e.context(&format!("robot {r}")))
                .and_then(|res| match opts.progress {
                    Some(p) => p.save(&res).map(|_| res),
                    None => Ok(res),
                });
            bar.inc(1);
            if log && out.is_ok() {
                use std::io::Write as _;
                let _ = writeln!(std::io::stderr().lock(), "{}: robot {r} done", sc.name);
            }
            out
        })
        .collect();
    bar.finish_and_clear();
    let done = results.into_iter().collect::<Result<Vec<_>>>()?;
    Ok((done, poses))
}

fn progress_bar(sc: &Scenario, robots: usize, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(robots as u64), ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} robots, {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.set_message(sc.name.clone());
    b
}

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
        ("table.csv".into(), table::csv(s)),
        ("summary.json".into(), json(s)?),
        ("histogram.txt".into(), histogram::text(&title, &values, w)),
        ("histogram.svg".into(), histogram::svg(&title, &values, w)?),
        ("robots.csv".into(), robots_csv(sc, &run.robots)),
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
    md.push_str(&table::markdown(s));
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
        "\nThe robots ran on {} independent pose plans (robot r on plan r mod {}; planning seed {}): the intervals contain the plan's scatter. Standard error of the mean over plans and robots, its t interval on plans − 1 degrees of freedom, and its parts:\n\n| code | mean (mm) | SE (mm) | 95 % interval (mm) | robots' part (mm) | plans' part (mm) | plans' share of a robot's variance |\n|---|---|---|---|---|---|---|\n",
        s.plans, s.plans, s.planning_seed
    );
    let f = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.4}"));
    for r in &s.rows {
        let u = &r.uncertainty;
        let _ = writeln!(
            md,
            "| `{}` | {:.3} | {} | {} | {} | {} | {} |",
            r.code,
            r.mean_mm,
            f(u.mean_se_mm),
            u.mean_ci95_mm
                .map_or("—".into(), |c| format!("{:.3}–{:.3}", c[0], c[1])),
            f(u.mean_se_robots_mm),
            f(u.mean_se_plans_mm),
            u.plan_variance_share
                .map_or("—".into(), |v| format!("{:.0} %", 100.0 * v))
        );
    }
    md
}

/// `robots.csv`: per robot, poses measured and dropped, the mean of every
/// code and after compensation.
fn robots_csv(sc: &Scenario, robots: &[RobotResult]) -> String {
    let mut robots_csv =
        String::from("robot,identification,verification,dropped,uncalibrated_mean_mm");
    for c in &sc.identify.codes {
        let _ = write!(robots_csv, ",mean_mm_{}", c.code());
    }
    robots_csv.push_str(",compensated_mean_mm\n");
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
        let _ = writeln!(robots_csv, ",{:.6}", m(&r.compensation.after_mm));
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
