//! `bench run`: scenarios and campaigns on one pool, whole or as a shard.

use crate::common::plan_cache;
use crate::run_summary::{report_problems, report_run};
use anyhow::{Result, bail};
use calbench::api::{self, RunSettings};
use calbench::bench::jobs::Done;
use calbench::bench::shard::Shard;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct RunArgs {
    /// Scenario files (TOML), or campaign files (a base scenario and a grid
    /// of overrides); all their robots run on one pool.
    #[arg(required = true)]
    pub(crate) scenarios: Vec<PathBuf>,
    /// Monte-Carlo robots (default: the scenario's `monte_carlo.robots`).
    #[arg(long)]
    pub(crate) robots: Option<usize>,
    /// Independent pose plans the robots are spread over, robot r on plan
    /// r mod PLANS (default: the scenario's `monte_carlo.plans`; at most one
    /// per robot).
    #[arg(long)]
    pub(crate) plans: Option<usize>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Output directory (default: results/SCENARIO); with several
    /// scenarios or a campaign, the directory that holds one per scenario
    /// (results/CAMPAIGN for a campaign).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Model selection, overriding the scenario's `identify.select`: rank,
    /// significance or cv.
    #[arg(long)]
    pub(crate) select: Option<String>,
    /// Run only shard I of N (0-based): robots r with r mod N = I; writes
    /// the raw rows and a manifest for `bench merge` instead of tables.
    /// Without it a Slurm array task (SLURM_ARRAY_TASK_ID/_MIN/_COUNT) or a
    /// Kubernetes Indexed Job (JOB_COMPLETION_INDEX, with --shards) is a
    /// shard.
    #[arg(long)]
    pub(crate) shard: Option<String>,
    /// The number of shards of a Kubernetes Indexed Job (its completions).
    #[arg(long)]
    pub(crate) shards: Option<usize>,
    /// Resume an interrupted run (or shard) into the same --out: the robots
    /// it finished are read back from OUT.partial, not recomputed.
    #[arg(long)]
    pub(crate) resume: bool,
    /// Select the poses again instead of reading the plan cache
    /// (`$CALBENCH_PLAN_CACHE`, else `$XDG_CACHE_HOME/calbench/plans` or
    /// `~/.cache/calbench/plans`; `CALBENCH_PLAN_CACHE=off` disables it).
    #[arg(long)]
    pub(crate) no_plan_cache: bool,
}

/// The library's run settings from the flags (the shard from `--shard`, or
/// from a Slurm array task or a Kubernetes Indexed Job).
fn settings(a: &RunArgs) -> Result<RunSettings> {
    let shard = match &a.shard {
        Some(s) => Some(Shard::parse(s)?),
        None => Shard::from_env(|k| std::env::var(k).ok(), a.shards)?,
    };
    if a.shards.is_some() && shard.as_ref().is_none_or(|s| s.source != "kubernetes") {
        bail!(
            "--shards is the count of a Kubernetes Indexed Job: it needs JOB_COMPLETION_INDEX (use --shard I/N otherwise)"
        );
    }
    Ok(RunSettings {
        robots: a.robots,
        plans: a.plans,
        threads: a.threads,
        out: a.out.clone(),
        quiet: a.quiet,
        select: a.select.clone(),
        shard,
        resume: a.resume,
    })
}

pub(crate) fn run_bench(a: &RunArgs) -> Result<()> {
    plan_cache(a.no_plan_cache);
    let r = api::run(&a.scenarios, &settings(a)?, &|m| say!("{m}"))?;
    let several = r.jobs.len() > 1;
    for (job, d) in r.jobs.iter().zip(&r.done) {
        match d {
            Done::Shard(m) => out!(
                "{}: shard {}/{} ({}): robots {} in {:.1} s on {}; wrote {}",
                job.sc.name,
                m.shard.as_ref().map_or(0, |s| s.index),
                m.shard.as_ref().map_or(1, |s| s.count),
                m.shard.as_ref().map_or("", |s| s.source.as_str()),
                calbench::bench::raw::ranges(&m.shard_robots),
                m.wall_s,
                calbench::io::count::count(r.threads, "thread", "threads"),
                job.out.display()
            ),
            Done::Run(run) if several => {
                report_problems(run);
                let s = &run.summary;
                let f = s.rows.iter().find(|x| x.code == s.compensation.code);
                out!(
                    "{}: {} robots, final {} mean {:.3} mm (± {:.3}), compensated {:.3} mm; wrote {}",
                    s.scenario,
                    s.robots,
                    s.compensation.code,
                    f.map_or(f64::NAN, |x| x.mean_mm),
                    f.and_then(|x| x.uncertainty.mean_se_mm).unwrap_or(f64::NAN),
                    s.compensation.after_mean_mm,
                    job.out.display()
                );
            }
            Done::Run(run) => report_run(run, &job.out),
        }
    }
    if r.shard.is_some() {
        return Ok(());
    }
    for c in &r.campaigns {
        out!(
            "campaign {}: {} cells; wrote {}",
            c.campaign.name,
            c.cells.len(),
            c.out.join("campaign.md").display()
        );
    }
    Ok(())
}
