//! `bench run`: plan the poses, run the Monte-Carlo robots in parallel
//! (rayon, one robot per task, results collected in robot order so the
//! output is bit-identical for any thread count), summarise and render.

use crate::bench::progress::Progress;
use crate::bench::raw::Planning;
use crate::bench::robot::{RobotResult, run_robot};
use crate::bench::table::Summary;
use crate::error::Result;
use crate::plan::sets::{PoseSets, plans};
use crate::scenario::Scenario;
use crate::watch::{Step, Watch, go_on};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::io::IsTerminal;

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
    /// Hears every finished robot; asked before planning and before each
    /// robot whether to stop.
    pub watch: &'a dyn Watch,
}

/// Plans the poses (unless `opts.plan` has them: [`crate::plan::sets::plans`],
/// `robots` decides how many with [`Scenario::plans_for`]) and runs the
/// Monte-Carlo robots `which` of `sc` (robot `r` on plan `r mod plans`) — the work units of a run or of its shard — in
/// parallel on the current rayon pool (`bench::jobs` runs the units of all
/// its scenarios on one pool); the results come back in the order of
/// `which`, whatever the thread count. Every finished robot is kept in
/// `opts.progress`. A progress bar only if `bar`, else a line per finished
/// robot unless `opts.quiet`. Stops with [`crate::error::Error::Cancelled`]
/// when `opts.watch` asks, before planning or before a robot.
pub fn run_units(
    sc: &Scenario,
    robots: usize,
    which: &[u64],
    opts: &RunOptions,
    bar: bool,
) -> Result<(Vec<RobotResult>, Vec<PoseSets>)> {
    let count = sc.plans_for(robots);
    go_on(opts.watch, &format!("{}: planning", sc.name))?;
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
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<RobotResult>> = which
        .par_iter()
        .map(|&r| {
            go_on(opts.watch, &format!("{}: robot {r}", sc.name))?;
            let out = run_robot(sc, &poses[r as usize % count], r)
                .map_err(|e| e.context(&format!("robot {r}")))
                .and_then(|res| match opts.progress {
                    Some(p) => p.save(&res).map(|_| res),
                    None => Ok(res),
                });
            bar.inc(1);
            if out.is_ok() {
                let done = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                opts.watch.step(Step {
                    job: &sc.name,
                    stage: "robots",
                    done,
                    total: which.len(),
                });
            }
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
