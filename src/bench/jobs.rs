//! Several scenarios in one process (`bench run A.toml B.toml …`, or the
//! cells of a campaign): every scenario plans its poses and runs its robots
//! as tasks of one rayon pool, so the work units (scenario, robot) of all
//! scenarios share the cores and one scenario's planning overlaps another's
//! robots. Each scenario's outputs are exactly what its own `bench run`
//! writes (its tables are computed from its robots in robot order); each
//! keeps its own progress for `--resume`, and with a shard each writes its
//! own raw rows and manifest.

use crate::bench::progress::{Progress, Resumed, remaining};
use crate::bench::raw::{Identity, Manifest, Planning, write_shard};
use crate::bench::robot::RobotResult;
use crate::bench::run::{self, Run, RunOptions};
use crate::bench::shard::Shard;
use crate::bench::table;
use crate::error::Result;
use crate::helpers::thread_pool;
use crate::io::output_set::commit;
use crate::plan::sets::PoseSets;
use crate::scenario::Scenario;
use crate::watch::Watch;
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// One scenario to run.
pub struct Job {
    /// The scenario.
    pub sc: Scenario,
    /// Monte-Carlo robots.
    pub robots: usize,
    /// Output directory.
    pub out: PathBuf,
    /// The scenario file as the command line named it (for the manifest).
    pub given: PathBuf,
    /// Files written with the outputs (a campaign cell's `scenario.toml`).
    pub extra: Vec<(String, String)>,
}

/// The files of a finished run (file name, contents): the rendering the
/// caller chooses ([`crate::report::run_files::render`] for `bench run`).
pub type Render = dyn Fn(&Scenario, &Run) -> Result<Vec<(String, String)>> + Sync;

/// How the jobs run.
pub struct Options<'a> {
    /// Worker threads of the one pool.
    pub threads: usize,
    /// No progress bar or per-robot lines.
    pub quiet: bool,
    /// Run only this shard of every job's robots.
    pub shard: Option<&'a Shard>,
    /// Resume interrupted jobs from their progress.
    pub resume: bool,
    /// Renders a finished run's files.
    pub render: &'a Render,
    /// The files a run owns in its directory (replaced by a new run).
    pub outputs: &'a [&'a str],
    /// Hears every finished robot and may stop the run between robots:
    /// then no output is written, and the progress goes too unless
    /// `resume`.
    pub watch: &'a dyn Watch,
}

/// What a job produced.
pub enum Done {
    /// A whole run, its outputs in place.
    Run(Box<Run>),
    /// A shard, its raw rows and manifest in place.
    Shard(Box<Manifest>),
}

/// A job's new robots, its plans and its wall time (s).
type Finished = (Vec<RobotResult>, Vec<PoseSets>, f64);

struct Prepared<'a> {
    job: &'a Job,
    identity: Identity,
    progress: Progress,
    owned: Vec<u64>,
    todo: Vec<u64>,
    done: Vec<RobotResult>,
    plan: Option<Vec<PoseSets>>,
}

/// Runs `jobs` on one pool and writes each one's outputs (or shard) into
/// its directory; `note` receives the lines worth telling the user
/// (resumed robots, discarded progress).
pub fn execute(jobs: &[Job], o: &Options, note: &(dyn Fn(String) + Sync)) -> Result<Vec<Done>> {
    let mut prepared = Vec::with_capacity(jobs.len());
    for job in jobs {
        let identity = Identity::of(&job.sc, job.robots);
        let (progress, Resumed { robots, plan }, discarded) =
            Progress::open(&job.out, &identity, o.shard, o.resume)?;
        if discarded > 0 {
            note(format!(
                "{}: discarded the {discarded} finished robots of an interrupted run in {} (--resume keeps them)",
                job.sc.name,
                crate::bench::progress::dir_for(&job.out).display()
            ));
        }
        let owned: Vec<u64> = match o.shard {
            Some(s) => s.robots(job.robots),
            None => (0..job.robots as u64).collect(),
        };
        let (todo, resumed) = remaining(&owned, &robots);
        if let Some(n) = resumed {
            note(format!("{}: {n}", job.sc.name));
        }
        prepared.push(Prepared {
            job,
            identity,
            progress,
            owned,
            todo,
            done: robots,
            plan,
        });
    }
    let pool = thread_pool(o.threads)?;
    let single = jobs.len() == 1;
    let results: Vec<Result<Finished>> = pool.install(|| {
        prepared
            .par_iter_mut()
            .map(|p| {
                let t0 = Instant::now();
                let opts = RunOptions {
                    quiet: o.quiet,
                    progress: Some(&p.progress),
                    plan: p.plan.take(),
                    watch: o.watch,
                };
                run::run_units(&p.job.sc, p.job.robots, &p.todo, &opts, single)
                    .map(|(r, poses)| (r, poses, t0.elapsed().as_secs_f64()))
                    .map_err(|e| e.context(&format!("running {}", p.job.given.display())))
            })
            .collect()
    });
    // Every robot's step heard before anything is written: a watcher that
    // asks to stop on the last one still stops the run.
    o.watch.flush();
    let cancelled = o.watch.cancelled()
        || results.iter().any(
            |r| matches!(r, Err(e) if matches!(e.innermost(), crate::error::Error::Cancelled(_))),
        );
    let mut first_error = None;
    let mut finished = Vec::new();
    for (p, r) in prepared.into_iter().zip(results) {
        match r {
            // A cancelled run leaves nothing (with `resume`, its finished
            // robots stay for the next resume).
            _ if cancelled && !o.resume => p.progress.discard(),
            _ if cancelled => p.progress.abandon(),
            Ok(v) => finished.push((p, v)),
            Err(e) => {
                // Finished robots stay for --resume; an empty progress goes.
                p.progress.abandon();
                first_error.get_or_insert(e);
            }
        }
    }
    if cancelled {
        return Err(crate::error::Error::Cancelled(
            "the run stopped between robots; nothing was written".into(),
        ));
    }
    // The other jobs' robots are kept too: `--resume` does not redo them.
    if let Some(e) = first_error {
        return Err(e);
    }
    let mut out = Vec::with_capacity(finished.len());
    for (p, (new, poses, wall)) in finished {
        out.push(write(p, new, &poses, wall, o)?);
    }
    Ok(out)
}

/// Writes one finished job's outputs (or shard) and removes its progress.
fn write(
    p: Prepared,
    new: Vec<RobotResult>,
    poses: &[PoseSets],
    wall: f64,
    o: &Options,
) -> Result<Done> {
    let job = p.job;
    let mut done = p.done;
    done.extend(new);
    done.sort_by_key(|r| r.index);
    let planning = Planning::of(poses);
    let result = if let Some(s) = o.shard {
        let manifest = Manifest {
            identity: p.identity,
            scenario_file: job.given.display().to_string(),
            scenario_path: std::path::absolute(&job.sc.file)
                .unwrap_or_else(|_| job.sc.file.clone())
                .display()
                .to_string(),
            git_commit: crate::helpers::git_commit(),
            shard: Some(s.clone()),
            shard_robots: p.owned,
            planning,
            threads: o.threads,
            wall_s: wall,
            robots_sha256: None, // set by write_shard
        };
        write_shard(&job.out, &manifest, &done, &job.extra)?;
        Done::Shard(Box::new(manifest))
    } else {
        let r = Run {
            summary: table::summarise(&job.sc, &done, wall, o.threads),
            robots: done,
            planning,
            shards: None,
        };
        let mut files = (o.render)(&job.sc, &r)?;
        files.extend(job.extra.iter().cloned());
        let mut owned: Vec<&str> = o.outputs.to_vec();
        owned.extend(job.extra.iter().map(|(n, _)| n.as_str()));
        commit(&job.out, &files, &owned)?;
        Done::Run(Box::new(r))
    };
    p.progress.finish()?;
    Ok(result)
}
