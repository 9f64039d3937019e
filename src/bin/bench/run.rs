//! `bench run`: scenarios and campaigns on one pool, whole or as a shard.

use crate::common::{plan_cache, robots, threads};
use crate::run_summary::{report_problems, report_run};
use anyhow::{Context, Result, bail};
use calbench::calibrate::Select;
use calbench::io::output_set::{check_writable, commit};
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
    /// Output directory (default: results/<scenario name>); with several
    /// scenarios or a campaign, the directory that holds one per scenario
    /// (results/<campaign name> for a campaign).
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
    /// it finished are read back from <out>.partial, not recomputed.
    #[arg(long)]
    pub(crate) resume: bool,
    /// Select the poses again instead of reading the plan cache
    /// (`$CALBENCH_PLAN_CACHE`, else `$XDG_CACHE_HOME/calbench/plans` or
    /// `~/.cache/calbench/plans`; `CALBENCH_PLAN_CACHE=off` disables it).
    #[arg(long)]
    pub(crate) no_plan_cache: bool,
}

/// A campaign of a `bench run`, with the cells it expanded to (their jobs
/// are `jobs[first..first + cells.len()]`).
pub(crate) struct CampaignRun {
    pub(crate) campaign: calbench::scenario::grid::Grid,
    pub(crate) cells: Vec<calbench::scenario::grid::GridCell>,
    pub(crate) out: PathBuf,
    pub(crate) first: usize,
}

/// The jobs of `bench run`'s arguments: every scenario, and every cell of
/// every campaign, each with its output directory.
pub(crate) fn run_jobs(a: &RunArgs) -> Result<(Vec<calbench::bench::jobs::Job>, Vec<CampaignRun>)> {
    use calbench::bench::jobs::Job;
    use calbench::scenario::grid;
    let several = a.scenarios.len() > 1;
    let mut jobs: Vec<Job> = Vec::new();
    let mut campaigns = Vec::new();
    let select = a.select.as_deref().map(Select::parse).transpose()?;
    // `--out` itself for one scenario or campaign, else a directory in it.
    let out_dir = |name: &str| match (&a.out, several) {
        (Some(o), false) => o.clone(),
        (Some(o), true) => o.join(name),
        (None, _) => PathBuf::from("results").join(name),
    };
    let finish = |mut sc: calbench::scenario::Scenario,
                  out: PathBuf,
                  given: &std::path::Path,
                  extra|
     -> Result<Job> {
        if let Some(s) = select {
            sc.set_select(s);
        }
        if let Some(k) = a.plans {
            if k == 0 {
                anyhow::bail!("--plans 0: give at least one plan");
            }
            sc.set_plans(k);
        }
        let robots = robots(a.robots, sc.identify.robots)?;
        Ok(Job {
            sc,
            robots,
            out,
            given: given.to_path_buf(),
            extra,
        })
    };
    for path in &a.scenarios {
        let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
        if grid::is_campaign(&text) {
            let c = grid::load(path)?;
            let out = out_dir(&c.name);
            let cells = c.expand(&out)?;
            let first = jobs.len();
            for cell in &cells {
                let dir = out.join(&cell.name);
                let file = dir.join("scenario.toml");
                let sc = calbench::scenario::load_text(&file, &cell.text)
                    .with_context(|| format!("campaign {} cell {}", path.display(), cell.name))?;
                jobs.push(finish(
                    sc,
                    dir,
                    &file,
                    vec![("scenario.toml".into(), cell.text.clone())],
                )?);
            }
            campaigns.push(CampaignRun {
                campaign: c,
                cells,
                out,
                first,
            });
        } else {
            let sc = calbench::scenario::load(path)?;
            let out = out_dir(&sc.name);
            jobs.push(finish(sc, out, path, Vec::new())?);
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    for j in &jobs {
        if !seen.insert(j.out.clone()) {
            bail!(
                "two scenarios would write into {} (scenario name '{}'): give them different names",
                j.out.display(),
                j.sc.name
            );
        }
        check_writable(&j.out, true)?;
    }
    Ok((jobs, campaigns))
}

/// The locks of every output a run writes (each job's directory, each
/// campaign's), held until the run ends.
pub(crate) fn lock_outputs(
    jobs: &[calbench::bench::jobs::Job],
    campaigns: &[CampaignRun],
) -> Result<Vec<calbench::io::output_lock::OutputLock>> {
    let mut dirs: Vec<&std::path::Path> = jobs.iter().map(|j| j.out.as_path()).collect();
    for c in campaigns {
        check_writable(&c.out, true)?;
        dirs.push(&c.out);
    }
    Ok(dirs
        .into_iter()
        .map(calbench::io::output_lock::lock_output)
        .collect::<calbench::error::Result<Vec<_>>>()?)
}

pub(crate) fn run_bench(a: &RunArgs) -> Result<()> {
    use calbench::bench::jobs::{Done, Options, execute};
    use calbench::bench::shard::Shard;
    plan_cache(a.no_plan_cache);
    let threads = threads(a.threads)?;
    let shard = match &a.shard {
        Some(s) => Some(Shard::parse(s)?),
        None => Shard::from_env(|k| std::env::var(k).ok(), a.shards)?,
    };
    if a.shards.is_some() && shard.as_ref().is_none_or(|s| s.source != "kubernetes") {
        bail!(
            "--shards is the count of a Kubernetes Indexed Job: it needs JOB_COMPLETION_INDEX (use --shard I/N otherwise)"
        );
    }
    let (jobs, campaigns) = run_jobs(a)?;
    let _locks = lock_outputs(&jobs, &campaigns)?;
    let opts = Options {
        threads,
        quiet: a.quiet,
        shard: shard.as_ref(),
        resume: a.resume,
    };
    let done = execute(&jobs, &opts, &|m| say!("{m}"))?;
    let several = jobs.len() > 1;
    for (job, d) in jobs.iter().zip(&done) {
        match d {
            Done::Shard(m) => out!(
                "{}: shard {}/{} ({}): robots {} in {:.1} s on {}; wrote {}",
                job.sc.name,
                m.shard.as_ref().map_or(0, |s| s.index),
                m.shard.as_ref().map_or(1, |s| s.count),
                m.shard.as_ref().map_or("", |s| s.source.as_str()),
                calbench::bench::raw::ranges(&m.shard_robots),
                m.wall_s,
                calbench::io::count::count(threads, "thread", "threads"),
                job.out.display()
            ),
            Done::Run(r) if several => {
                report_problems(r);
                let s = &r.summary;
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
            Done::Run(r) => report_run(r, &job.out),
        }
    }
    if shard.is_some() {
        // A campaign's shard root names its campaign, so that `bench merge`
        // of the roots rebuilds the campaign table too.
        for c in &campaigns {
            use calbench::bench::merge_group::{CAMPAIGN_SHARD, CampaignShard};
            let m = CampaignShard {
                campaign_file: c.campaign.file.display().to_string(),
                campaign_path: std::path::absolute(&c.campaign.file)
                    .unwrap_or_else(|_| c.campaign.file.clone())
                    .display()
                    .to_string(),
                cells: c.cells.iter().map(|x| x.name.clone()).collect(),
            };
            let text = calbench::bench::run::json(&m)?;
            commit(&c.out, &[(CAMPAIGN_SHARD.into(), text)], &[CAMPAIGN_SHARD])?;
            say!(
                "campaign {}: shard written; `bench merge` of every shard's {} rebuilds the cells and the campaign table",
                c.campaign.name,
                c.out.display()
            );
        }
        return Ok(());
    }
    for c in campaigns {
        let cells: Vec<_> = c
            .cells
            .into_iter()
            .zip(&done[c.first..])
            .filter_map(|(cell, d)| match d {
                Done::Run(r) => Some((cell, r.summary.clone())),
                Done::Shard(_) => None,
            })
            .collect();
        let files = calbench::bench::grid_table::render(&c.campaign, &cells)?;
        commit(&c.out, &files, &calbench::bench::grid_table::OUTPUTS)?;
        out!(
            "campaign {}: {} cells; wrote {}",
            c.campaign.name,
            cells.len(),
            c.out.join("campaign.md").display()
        );
    }
    Ok(())
}
