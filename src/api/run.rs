//! `bench run` as a library call: scenarios and campaign files expanded into
//! jobs, run on one pool (whole, or one shard of every job's robots), each
//! job's outputs written into its directory as it finishes (its progress
//! lives beside it for a resume), and the campaign tables (or a campaign
//! shard's marker) after all of them.

use crate::bench::jobs::{Done, Job, Options, execute};
use crate::bench::merge_group::{CAMPAIGN_SHARD, CampaignShard};
use crate::bench::shard::Shard;
use crate::error::{Error, Result};
use crate::helpers::json;
use crate::identify::options::Select;
use crate::io::output_lock::{OutputLock, lock_output};
use crate::io::output_set::{check_writable, commit};
use crate::report::{campaign_table, run_files};
use crate::scenario::campaign::{self, Campaign, CampaignCell, Overrides};
use crate::scenario::{MAX_ROBOTS, Scenario};
use crate::watch::{Unwatched, Watch};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// How a run goes; `None` takes the scenario's value (or all cores).
#[derive(Debug, Clone, Default)]
pub struct RunSettings {
    /// Monte-Carlo robots (default: the scenario's `monte_carlo.robots`).
    pub robots: Option<usize>,
    /// Pose plans the robots are spread over (default: the scenario's).
    pub plans: Option<usize>,
    /// Worker threads (default: all cores; more are capped at the cores).
    pub threads: Option<usize>,
    /// Output directory (default: `results/<scenario or campaign name>`;
    /// with several inputs, the directory that holds one per input).
    pub out: Option<PathBuf>,
    /// No progress bar or per-robot lines.
    pub quiet: bool,
    /// Model selection instead of the scenario's `identify.select`.
    pub select: Option<String>,
    /// Run only this shard of every job's robots.
    pub shard: Option<Shard>,
    /// Resume interrupted jobs from their progress (`<out>.partial`).
    pub resume: bool,
}

impl RunSettings {
    /// The settings that override every cell of a campaign.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            robots: self.robots,
            plans: self.plans,
            select: self.select.clone(),
        }
    }
}

/// A campaign of a run, with the cells it expanded to (their jobs are
/// `jobs[first..first + cells.len()]`).
pub struct CampaignRun {
    /// The campaign.
    pub campaign: Campaign,
    /// Its cells.
    pub cells: Vec<CampaignCell>,
    /// Its directory.
    pub out: PathBuf,
    /// Index of its first cell's job.
    pub first: usize,
}

/// What a run did: every job's result (in the order of the inputs, a
/// campaign's cells in place of the campaign) and its campaigns.
pub struct RunOutcome {
    /// The jobs, each with its output directory.
    pub jobs: Vec<Job>,
    /// What each job produced.
    pub done: Vec<Done>,
    /// The campaigns.
    pub campaigns: Vec<CampaignRun>,
    /// Worker threads used.
    pub threads: usize,
    /// The shard run, if the run was one.
    pub shard: Option<Shard>,
}

/// Worker threads: `requested` capped at the machine's cores (more only
/// slow the run down, `note` says so), all cores by default.
pub fn threads(requested: Option<usize>, note: &dyn Fn(String)) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match requested {
        Some(0) => Err(Error::Option("--threads must be at least 1".into())),
        Some(t) if t > cores => {
            note(format!(
                "warning: --threads {t}: capped at the {cores} cores of this machine"
            ));
            Ok(cores)
        }
        Some(t) => Ok(t),
        None => Ok(cores),
    }
}

/// `requested` robots, else the scenario's `default`, within the scenario
/// bound.
pub fn robots(requested: Option<usize>, default: usize) -> Result<usize> {
    let r = requested.unwrap_or(default);
    if r == 0 || r > MAX_ROBOTS {
        return Err(Error::Option(format!(
            "--robots must be 1 to {MAX_ROBOTS}, got {r}"
        )));
    }
    Ok(r)
}

/// The jobs of `inputs` (scenario or campaign files): every scenario, and
/// every cell of every campaign, each with its output directory; checked
/// (names, writable directories) before any work.
pub fn plan_run(inputs: &[PathBuf], s: &RunSettings) -> Result<(Vec<Job>, Vec<CampaignRun>)> {
    let several = inputs.len() > 1;
    let mut jobs: Vec<Job> = Vec::new();
    let mut campaigns = Vec::new();
    let select = s.select.as_deref().map(Select::parse).transpose()?;
    // `out` itself for one scenario or campaign, else a directory in it.
    let out_dir = |name: &str| match (&s.out, several) {
        (Some(o), false) => o.clone(),
        (Some(o), true) => o.join(name),
        (None, _) => PathBuf::from("results").join(name),
    };
    let finish = |mut sc: Scenario, out: PathBuf, given: &Path, extra| -> Result<Job> {
        if let Some(sel) = select {
            sc.set_select(sel);
        }
        if let Some(k) = s.plans {
            if k == 0 {
                return Err(Error::Option("--plans 0: give at least one plan".into()));
            }
            sc.set_plans(k);
        }
        let robots = robots(s.robots, sc.identify.robots)?;
        Ok(Job {
            sc,
            robots,
            out,
            given: given.to_path_buf(),
            extra,
        })
    };
    for path in inputs {
        let text = std::fs::read_to_string(path).map_err(|error| Error::Io {
            file: path.display().to_string(),
            error,
        })?;
        if campaign::is_campaign(&text) {
            let c = campaign::load(path)?;
            let out = out_dir(&c.name);
            let cells = c.expand(&out, &s.overrides())?;
            let first = jobs.len();
            for cell in &cells {
                let dir = out.join(&cell.name);
                let file = dir.join("scenario.toml");
                let sc = crate::scenario::load_text(&file, &cell.text).map_err(|e| {
                    Error::within(format!("campaign {} cell {}", path.display(), cell.name), e)
                })?;
                let extra = vec![("scenario.toml".into(), cell.text.clone())];
                jobs.push(finish(sc, dir, &file, extra)?);
            }
            campaigns.push(CampaignRun {
                campaign: c,
                cells,
                out,
                first,
            });
        } else {
            let sc = crate::scenario::load(path)?;
            let out = out_dir(&sc.name);
            jobs.push(finish(sc, out, path, Vec::new())?);
        }
    }
    let mut seen = BTreeSet::new();
    for j in &jobs {
        if !seen.insert(j.out.clone()) {
            return Err(Error::Option(format!(
                "two scenarios would write into {} (scenario name '{}'): give them different names",
                j.out.display(),
                j.sc.name
            )));
        }
        check_writable(&j.out, true)?;
    }
    Ok((jobs, campaigns))
}

/// The locks of every output a run writes (each job's directory, each
/// campaign's), held until the run ends.
fn lock_outputs(jobs: &[Job], campaigns: &[CampaignRun]) -> Result<Vec<OutputLock>> {
    let mut dirs: Vec<&Path> = jobs.iter().map(|j| j.out.as_path()).collect();
    for c in campaigns {
        check_writable(&c.out, true)?;
        dirs.push(&c.out);
    }
    dirs.into_iter().map(lock_output).collect()
}

/// Runs `inputs` (`bench run`): plans the jobs, locks their outputs, runs
/// them on one pool and writes every output — each job's directory, then
/// the campaign tables (or, for a shard, each campaign's marker for `bench
/// merge`). `note` receives the lines worth telling the user (resumed
/// robots, discarded progress, capped threads, a campaign shard written).
pub fn run(
    inputs: &[PathBuf],
    s: &RunSettings,
    note: &(dyn Fn(String) + Sync),
) -> Result<RunOutcome> {
    run_watched(inputs, s, note, &Unwatched)
}

/// [`run`] with `watch` hearing every finished robot: when it asks to stop
/// (checked before each robot), the run returns
/// [`Error::Cancelled`] with no output written (nor its progress, unless
/// `resume`).
pub fn run_watched(
    inputs: &[PathBuf],
    s: &RunSettings,
    note: &(dyn Fn(String) + Sync),
    watch: &dyn Watch,
) -> Result<RunOutcome> {
    let threads = threads(s.threads, note)?;
    let (jobs, campaigns) = plan_run(inputs, s)?;
    let mut said = BTreeSet::new();
    for j in &jobs {
        for w in crate::plan::preflight::warnings(&j.sc) {
            if said.insert(w.clone()) {
                note(format!("warning: {}: {w}", j.sc.name));
            }
        }
    }
    let _locks = lock_outputs(&jobs, &campaigns)?;
    let opts = Options {
        threads,
        quiet: s.quiet,
        shard: s.shard.as_ref(),
        resume: s.resume,
        render: &run_files::render,
        outputs: &run_files::OUTPUTS,
        watch,
    };
    let done = execute(&jobs, &opts, note)?;
    if s.shard.is_some() {
        for c in &campaigns {
            write_grid_shard(c, &s.overrides(), note)?;
        }
    } else {
        for c in &campaigns {
            write_grid_table(c, &done, &s.overrides())?;
        }
    }
    Ok(RunOutcome {
        jobs,
        done,
        campaigns,
        threads,
        shard: s.shard.clone(),
    })
}

/// A campaign's shard root names its campaign, so that `bench merge` of the
/// roots rebuilds the campaign table too.
fn write_grid_shard(c: &CampaignRun, overrides: &Overrides, note: &dyn Fn(String)) -> Result<()> {
    let m = CampaignShard {
        campaign_file: c.campaign.file.display().to_string(),
        campaign_path: std::path::absolute(&c.campaign.file)
            .unwrap_or_else(|_| c.campaign.file.clone())
            .display()
            .to_string(),
        cells: c.cells.iter().map(|x| x.name.clone()).collect(),
        overrides: overrides.clone(),
    };
    commit(
        &c.out,
        &[(CAMPAIGN_SHARD.into(), json(&m)?)],
        &[CAMPAIGN_SHARD],
    )?;
    note(format!(
        "campaign {}: shard written; `bench merge` of every shard's {} rebuilds the cells and the campaign table",
        c.campaign.name,
        c.out.display()
    ));
    Ok(())
}

/// A campaign's table from its cells' summaries.
fn write_grid_table(c: &CampaignRun, done: &[Done], overrides: &Overrides) -> Result<()> {
    let cells: Vec<_> = c
        .cells
        .iter()
        .cloned()
        .zip(&done[c.first..])
        .filter_map(|(cell, d)| match d {
            Done::Run(r) => Some((cell, r.summary.clone())),
            Done::Shard(_) => None,
        })
        .collect();
    let files = campaign_table::render(&c.campaign, &cells, &overrides.flags())?;
    commit(&c.out, &files, &campaign_table::OUTPUTS)
}
