//! `bench`: the calbench command line.

use anyhow::{Context, Result, bail};
use calbench::api::settings::{
    DEFAULT_FOLDS, DEFAULT_OUTLIER_THRESHOLD, DEFAULT_PLAUSIBLE_DEG, DEFAULT_PLAUSIBLE_MM,
};
use calbench::api::{self, CalibrateSettings, Limits, Naming, Robot};
use calbench::calibrate::{CalibrateOptions, Select};
use calbench::identify::approach::ApproachMode;
use calbench::identify::gauss_newton::GnOptions;

use calbench::io::measurements::{Units, check_limits};
use calbench::io::output_set::{check_writable, commit, write_file};
use calbench::model::KinematicModel;
use calbench::model::describe::{load_robot, to_toml_string};
use calbench::model::polygon::PolyTool;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// `println!` that ends the process quietly when stdout is a closed pipe
/// (`bench calibrate … | head`), with the status a shell gives a process
/// killed by SIGPIPE (141), as Unix tools do; any other write error is one
/// line on stderr and status 1.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($t)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(141);
            }
            say!("error: writing to stdout: {e}");
            std::process::exit(1);
        }
    }};
}

/// `eprintln!` that never panics: a message that cannot be written to
/// stderr (a full disk, a closed pipe) is dropped, so the exit status stays
/// the command's own.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($t)*);
    }};
}

#[path = "bench/merge_bench.rs"]
mod merge_bench;
#[path = "bench/sessions.rs"]
mod sessions;
#[path = "bench/verify.rs"]
mod verify;

/// calbench: a virtual robot calibration bench (Duelen & Schröer, 1991).
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a bench scenario: Monte-Carlo true robots, pose selection,
    /// identification of every code, verification, off-line compensation;
    /// writes the accuracy table, summary.json and histograms.
    Run(RunArgs),
    /// Study a scenario before measuring: identifiability of every code, the
    /// pose count and measuring noise needed, and the parameter-spread
    /// diagnosis of unmodelled or stochastic errors.
    Study(StudyArgs),
    /// Calibrate a robot on measured data: identify, verify, write a report and
    /// the calibrated robot description.
    Calibrate(Box<CalibrateArgs>),
    /// Verify a calibrated robot on new data (another day): base frame and
    /// measured points re-registered, nothing else fitted; the calibrated and
    /// nominal errors and the drift test of every joint's zero offset.
    Verify(verify::VerifyArgs),
    /// Write the polygon-model TOML of a robot description (e.g. of a URDF, to
    /// add masses, gear data and stiffness to it).
    Describe(DescribeArgs),
    /// Simulate a true robot measured by theodolites: writes a `calibrate` CSV.
    Simulate(SimulateArgs),
    /// Merge the shards of a run (`bench run --shard I/N`) into the outputs
    /// of the single-process run.
    Merge(MergeArgs),
    /// Compare a run's summary.json with a baseline (a Markdown diff table
    /// on stdout). Exit 0: no cell moved beyond its allowance; 1: a
    /// regression; 2: an error (bad input, a missing or unreadable file, a
    /// baseline of another scenario without --allow-other-scenario).
    Check(CheckArgs),
}

#[derive(clap::Args)]
struct CheckArgs {
    /// The run: its output directory or its summary.json.
    run: PathBuf,
    /// The baseline summary.json (e.g. results/six_axis/summary.json).
    #[arg(long)]
    baseline: PathBuf,
    /// Practical tolerance of cells in mm, for a different seed or robot
    /// count.
    #[arg(long, default_value_t = 0.005)]
    tol_mm: f64,
    /// Practical tolerance relative to the baseline value, for a different
    /// seed or robot count.
    #[arg(long, default_value_t = 0.01)]
    tol_rel: f64,
    /// Family-wise false-alarm rate of the cell tests of another sample
    /// (Welch t tests, Holm-adjusted over all cells).
    #[arg(long, default_value_t = calbench::bench::check::DEFAULT_ALPHA)]
    alpha: f64,
    /// The outcome as JSON instead of Markdown.
    #[arg(long)]
    json: bool,
    /// Rewrite the baseline with the run's summary (after printing the diff).
    #[arg(long)]
    update: bool,
    /// Compare with a baseline of another scenario (its `scenario` name or
    /// its design hash — the scenario without seeds and counts — differs)
    /// instead of refusing.
    #[arg(long)]
    allow_other_scenario: bool,
}

fn read_summary(p: &std::path::Path) -> Result<(PathBuf, serde_json::Value)> {
    let file = if p.is_dir() {
        p.join("summary.json")
    } else {
        p.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).with_context(|| format!("{}", file.display()))?;
    let v = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", file.display()))?;
    Ok((file, v))
}

/// `bench check`: `Ok(true)` when no cell regressed.
fn run_check(a: &CheckArgs) -> Result<bool> {
    use calbench::bench::check::{Tolerance, check, markdown, other_scenario};
    for (k, v) in [("--tol-mm", a.tol_mm), ("--tol-rel", a.tol_rel)] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{k} must be a finite value ≥ 0, got {v}");
        }
    }
    if !(a.alpha > 0.0 && a.alpha < 1.0) {
        bail!("--alpha must be in (0, 1), got {}", a.alpha);
    }
    let (rfile, run) = read_summary(&a.run)?;
    let (bfile, base) = read_summary(&a.baseline)?;
    if let Some(why) = other_scenario(&run, &base)
        && !a.allow_other_scenario
    {
        bail!(
            "{} against {}: {why} (--allow-other-scenario compares anyway)",
            rfile.display(),
            bfile.display()
        );
    }
    let o = check(
        &run,
        &base,
        Tolerance {
            mm: a.tol_mm,
            rel: a.tol_rel,
            alpha: a.alpha,
        },
    )
    .with_context(|| format!("{} against {}", rfile.display(), bfile.display()))?;
    if a.json {
        out!("{}", calbench::bench::run::json(&o)?.trim_end());
    } else {
        out!("{}", markdown(&o).trim_end());
    }
    if a.update {
        let text =
            std::fs::read_to_string(&rfile).with_context(|| format!("{}", rfile.display()))?;
        write_file(&bfile, &text)?;
        say!("updated {}", bfile.display());
        return Ok(true);
    }
    Ok(o.regressions == 0)
}

#[derive(clap::Args)]
struct RunArgs {
    /// Scenario files (TOML), or campaign files (a base scenario and a grid
    /// of overrides); all their robots run on one pool.
    #[arg(required = true)]
    scenarios: Vec<PathBuf>,
    /// Monte-Carlo robots (default: the scenario's `monte_carlo.robots`).
    #[arg(long)]
    robots: Option<usize>,
    /// Independent pose plans the robots are spread over, robot r on plan
    /// r mod PLANS (default: the scenario's `monte_carlo.plans`; at most one
    /// per robot).
    #[arg(long)]
    plans: Option<usize>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory (default: results/<scenario name>); with several
    /// scenarios or a campaign, the directory that holds one per scenario
    /// (results/<campaign name> for a campaign).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Model selection, overriding the scenario's `identify.select`: rank,
    /// significance or cv.
    #[arg(long)]
    select: Option<String>,
    /// Run only shard I of N (0-based): robots r with r mod N = I; writes
    /// the raw rows and a manifest for `bench merge` instead of tables.
    /// Without it a Slurm array task (SLURM_ARRAY_TASK_ID/_MIN/_COUNT) or a
    /// Kubernetes Indexed Job (JOB_COMPLETION_INDEX, with --shards) is a
    /// shard.
    #[arg(long)]
    shard: Option<String>,
    /// The number of shards of a Kubernetes Indexed Job (its completions).
    #[arg(long)]
    shards: Option<usize>,
    /// Resume an interrupted run (or shard) into the same --out: the robots
    /// it finished are read back from <out>.partial, not recomputed.
    #[arg(long)]
    resume: bool,
    /// Select the poses again instead of reading the plan cache
    /// (`$CALBENCH_PLAN_CACHE`, else `$XDG_CACHE_HOME/calbench/plans` or
    /// `~/.cache/calbench/plans`; `CALBENCH_PLAN_CACHE=off` disables it).
    #[arg(long)]
    no_plan_cache: bool,
}

#[derive(clap::Args)]
pub(crate) struct MergeArgs {
    /// Shard directories (each written by `bench run --shard`); or the
    /// shard roots of a campaign or of several scenarios (each holding one
    /// shard directory per scenario), merged member by member, with the
    /// campaign table rebuilt.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output directory (default: results/<scenario name>, or
    /// results/<campaign name> for a campaign's shards).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Worker threads: `--threads` capped at the machine's cores (more only
/// slow the run down), with a warning; all cores by default.
fn threads(requested: Option<usize>) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match requested {
        Some(0) => bail!("--threads must be at least 1"),
        Some(t) if t > cores => {
            say!("warning: --threads {t}: capped at the {cores} cores of this machine");
            Ok(cores)
        }
        Some(t) => Ok(t),
        None => Ok(cores),
    }
}

/// `--robots`, else the scenario's, within the scenario bound.
fn robots(requested: Option<usize>, default: usize) -> Result<usize> {
    use calbench::scenario::MAX_ROBOTS;
    let r = requested.unwrap_or(default);
    if r == 0 || r > MAX_ROBOTS {
        bail!("--robots must be 1 to {MAX_ROBOTS}, got {r}");
    }
    Ok(r)
}

/// A campaign of a `bench run`, with the cells it expanded to (their jobs
/// are `jobs[first..first + cells.len()]`).
struct CampaignRun {
    campaign: calbench::scenario::campaign::Campaign,
    cells: Vec<calbench::scenario::campaign::Cell>,
    out: PathBuf,
    first: usize,
}

/// The jobs of `bench run`'s arguments: every scenario, and every cell of
/// every campaign, each with its output directory.
fn run_jobs(a: &RunArgs) -> Result<(Vec<calbench::bench::jobs::Job>, Vec<CampaignRun>)> {
    use calbench::bench::jobs::Job;
    use calbench::scenario::campaign;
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
        if campaign::is_campaign(&text) {
            let c = campaign::load(path)?;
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
fn lock_outputs(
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

/// Turns the plan cache on (from the environment) unless `off`.
fn plan_cache(off: bool) {
    calbench::plan::cache::enable(if off {
        None
    } else {
        calbench::plan::cache::dir_from_env(|k| std::env::var(k).ok())
    });
}

fn run_bench(a: &RunArgs) -> Result<()> {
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
        let files = calbench::bench::campaign::render(&c.campaign, &cells)?;
        commit(&c.out, &files, &calbench::bench::campaign::OUTPUTS)?;
        out!(
            "campaign {}: {} cells; wrote {}",
            c.campaign.name,
            cells.len(),
            c.out.join("campaign.md").display()
        );
    }
    Ok(())
}

fn run_merge(a: &MergeArgs) -> Result<()> {
    use calbench::bench::{merge, merge_group, run};
    if a.dirs.first().is_some_and(|d| merge_group::is_group(d)) {
        return merge_bench::group(a);
    }
    let shards = merge::read(&a.dirs)?;
    let sc = merge::scenario(&shards.manifests[0].1)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    check_writable(&out, true)?;
    let r = merge::merge(&sc, shards);
    let files = run::render(&sc, &r)?;
    commit(&out, &files, &run::OUTPUTS)?;
    report_run(&r, &out);
    Ok(())
}

/// The problems of a run on stderr, its table on stdout.
fn report_run(r: &calbench::bench::run::Run, out: &std::path::Path) {
    report_problems(r);
    report_table(r, out);
}

/// The first problems of every kind of a run, with counts, on stderr.
pub(crate) fn report_problems(r: &calbench::bench::run::Run) {
    // Reported, not hidden: the first problems of every kind, with counts.
    let report = |what: &str, items: Vec<String>| {
        for m in items.iter().take(5) {
            say!("warning: {what}: {m}");
        }
        if items.len() > 5 {
            say!("warning: … and {} more {what} problems", items.len() - 5);
        }
    };
    let tag = |rb: &calbench::bench::robot::RobotResult, v: &[String]| {
        v.iter()
            .map(|m| format!("robot {}: {m}", rb.index))
            .collect::<Vec<_>>()
    };
    report(
        "pose",
        r.robots
            .iter()
            .flat_map(|rb| tag(rb, &rb.dropped))
            .collect(),
    );
    report(
        "compensation",
        r.robots
            .iter()
            .flat_map(|rb| tag(rb, &rb.compensation.failed))
            .collect(),
    );
    report(
        "identification",
        r.robots
            .iter()
            .flat_map(|rb| {
                let v: Vec<String> = rb
                    .rows
                    .iter()
                    .filter_map(|c| {
                        c.error
                            .as_ref()
                            .map(|e| format!("code {}: {e}", c.code.code()))
                    })
                    .collect();
                tag(rb, &v)
            })
            .collect(),
    );
}

/// The table of a run on stdout.
fn report_table(r: &calbench::bench::run::Run, out: &std::path::Path) {
    let s = &r.summary;
    out!(
        "{}: {} × ({} + {} poses), {} simulated, {} dropped, {:.1} s on {}",
        s.scenario,
        calbench::io::count::count(s.robots, "robot", "robots"),
        s.identification_poses,
        s.verification_poses,
        s.simulated_poses,
        s.dropped_poses,
        s.wall_s,
        calbench::io::count::count(s.threads, "thread", "threads")
    );
    out!(
        "uncalibrated: mean {:.3} mm, std {:.3} mm",
        s.uncalibrated.mean_mm,
        s.uncalibrated.std_mm
    );
    print!("{}", calbench::bench::table::markdown(s));
    let c = &s.compensation;
    out!(
        "compensation ({}): positioning {:.3} mm before, {:.3} mm after (max {:.3}); prediction {:.3} mm",
        c.code,
        c.before_mean_mm,
        c.after_mean_mm,
        c.after_max_mm,
        c.predicted_mean_mm
    );
    out!("wrote {}", out.display());
}

#[derive(clap::Args)]
struct StudyArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Output directory (default: results/<scenario name>/study).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Target mean verification error (mm) for the recommended pose count
    /// (default: within 10 % of the best the sweep reaches).
    #[arg(long)]
    target_mm: Option<f64>,
    /// Monte-Carlo robots of the sweeps.
    #[arg(long, default_value_t = 4)]
    robots: usize,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Select the poses again instead of reading the plan cache
    /// (`$CALBENCH_PLAN_CACHE`, else `$XDG_CACHE_HOME/calbench/plans` or
    /// `~/.cache/calbench/plans`; `CALBENCH_PLAN_CACHE=off` disables it).
    #[arg(long)]
    no_plan_cache: bool,
}

fn run_study(a: &StudyArgs) -> Result<()> {
    let robots = robots(Some(a.robots), 4)?;
    if let Some(t) = a.target_mm
        && !(t.is_finite() && t > 0.0)
    {
        bail!("--target-mm must be a positive number of millimetres");
    }
    let threads = threads(a.threads)?;
    plan_cache(a.no_plan_cache);
    let sc = calbench::scenario::load(&a.scenario)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name).join("study"));
    check_writable(&out, true)?;
    let (s, files) = calbench::study::run::study(&sc, robots, a.target_mm, threads)
        .with_context(|| format!("studying {}", a.scenario.display()))?;
    commit(&out, &files, &calbench::study::run::OUTPUTS)?;
    out!(
        "{}: {}, {:.1} s on {}",
        s.scenario,
        calbench::io::count::count(s.robots, "robot", "robots"),
        s.wall_s,
        calbench::io::count::count(s.threads, "thread", "threads")
    );
    for c in &s.codes {
        out!(
            "code {}: rank {} of {}, condition {:.1}, O1 {:.3e}; unidentifiable: {}",
            c.nominal.code,
            c.nominal.rank,
            c.nominal.parameters,
            c.nominal.condition_number,
            c.nominal.o1,
            if c.nominal.unidentifiable.is_empty() {
                "none".to_string()
            } else {
                c.nominal.unidentifiable.join(", ")
            }
        );
    }
    out!(
        "recommended identification poses: {} (mean ≤ {:.3} mm, {})",
        s.recommended_poses
            .map_or("none reaches the target".to_string(), |n| n.to_string()),
        s.target_mm,
        s.target_from
    );
    out!(
        "flagged joints: {}",
        if s.flagged_joints.is_empty() {
            "none".to_string()
        } else {
            s.flagged_joints.join(", ")
        }
    );
    out!("wrote {}", out.display());
    Ok(())
}

#[derive(clap::Args)]
struct SimulateArgs {
    /// Scenario file (TOML): any bench scenario; `[poses]` and `[identify]`
    /// are not needed.
    scenario: PathBuf,
    /// Identification poses.
    #[arg(long, default_value_t = 200)]
    poses: usize,
    /// Verification poses (rows with split = verif).
    #[arg(long, default_value_t = 0)]
    verif: usize,
    /// Which Monte-Carlo robot of the seed to simulate.
    #[arg(long, default_value_t = 0)]
    robot: u64,
    /// Measuring session (1-based): the same robot, the instrument set up
    /// anew, other poses and noise (for `bench calibrate --data` per session).
    #[arg(long, default_value_t = 1)]
    session: u32,
    /// Seed (default: the scenario's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Output CSV.
    #[arg(long)]
    out: PathBuf,
}

fn run_simulate(a: &SimulateArgs) -> Result<()> {
    check_writable(&a.out, false)?;
    let d = api::simulate(&a.scenario, a.poses, a.verif, a.robot, a.session, a.seed)?;
    for m in &d.dropped {
        say!("warning: {m}: not used as a measurement");
    }
    let written = d.csv.lines().count() - 1;
    write_file(&a.out, &d.csv)?;
    out!(
        "{} (robot {}, seed {}): {} poses measured ({} dropped); wrote {}",
        a.scenario.display(),
        a.robot,
        d.seed,
        written,
        d.dropped.len(),
        a.out.display()
    );
    Ok(())
}

/// The robot description arguments shared by the commands.
#[derive(clap::Args)]
pub(crate) struct RobotArgs {
    /// Robot description: a polygon-model TOML or a URDF.
    #[arg(long)]
    robot: PathBuf,
    /// URDF root link of the measured chain (default: the URDF's root).
    #[arg(long)]
    root: Option<String>,
    /// URDF tip link (default: the only leaf of a serial robot).
    #[arg(long)]
    tip: Option<String>,
}

impl RobotArgs {
    fn load(&self) -> Result<calbench::model::polygon::Polygon> {
        Ok(load_robot(
            &self.robot,
            self.root.as_deref(),
            self.tip.as_deref(),
        )?)
    }
}

#[derive(clap::Args)]
struct DescribeArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Output TOML file.
    #[arg(long)]
    out: PathBuf,
}

fn run_describe(a: &DescribeArgs) -> Result<()> {
    check_writable(&a.out, false)?;
    let poly = a.robot.load()?;
    let model = KinematicModel::new(poly, &a.robot.robot.display().to_string())?;
    let header = format!(
        "Polygon model of {} (calbench {}).\nUnits: m, rad; joint axes and points at the zero position in the robot frame.",
        a.robot.robot.display(),
        env!("CARGO_PKG_VERSION")
    );
    let text = to_toml_string(&model.polygon, &header);
    write_file(&a.out, &text)?;
    out!(
        "{}: {}, {}, {}; wrote {}",
        model.polygon.name,
        calbench::io::count::count(model.chain.dof(), "joint", "joints"),
        calbench::io::count::count(model.chain.tools.len(), "measured point", "measured points"),
        calbench::io::count::count(model.chain.beams.len(), "beam", "beams"),
        a.out.display()
    );
    for n in &model.notes {
        out!("note: {n}");
    }
    Ok(())
}

#[derive(clap::Args)]
pub(crate) struct CalibrateArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Measurement CSV (rows with split = verif are verification poses).
    /// Given several times: one measuring session per file (the robot
    /// shared, each session with its own measuring frame and points).
    #[arg(long, required = true)]
    data: Vec<PathBuf>,
    /// With several --data: the measured points are the same in every
    /// session (markers not re-mounted); default: each session its own.
    #[arg(long)]
    shared_points: bool,
    /// Split the one --data file at this line into two sessions (lines
    /// count from the header's, 1): the rows before it and the rows from it
    /// on, each with its own base frame and points (a step the report
    /// names, the robot bumped or the instrument moved, then fits as two
    /// set-ups).
    #[arg(long)]
    split_at: Option<usize>,
    /// With sessions: `offsets` gives every session beyond the first its
    /// own joint zero offsets (`s2.j3.theta`: a joint re-homed between the
    /// sessions), identified with the shared parameters.
    #[arg(long)]
    per_session: Option<String>,
    /// Extra verification CSV (all its rows are verification poses).
    #[arg(long)]
    verify: Option<PathBuf>,
    /// Groups to identify: names (kinematic,joint_elasticity), a bit code
    /// (00001), or auto: the code among --auto-groups with the highest
    /// evidence of the identification data (ties within 1 nat to the
    /// smaller model). Default: auto; kinematic with several sessions.
    #[arg(long)]
    groups: Option<String>,
    /// Codes among which `--groups auto` chooses, comma-separated.
    #[arg(long, default_value_t = calbench::identify::evidence_choice::DEFAULT_CANDIDATES.join(","))]
    auto_groups: String,
    /// Length unit of the CSV files: m or mm.
    #[arg(long, default_value = "m")]
    length_unit: String,
    /// Angle unit of the CSV files: rad or deg.
    #[arg(long, default_value = "rad")]
    angle_unit: String,
    /// Pseudo-rank tolerance on |R_jj| of the scaled Jacobian (µm per scale unit).
    #[arg(long, default_value_t = GnOptions::default().rank_tolerance)]
    rank_tolerance: f64,
    /// Model selection: rank (numerical only), significance (statistically
    /// supported rank), cv (cross-validated choice of groups and k) or map
    /// (prior-informed, the prior's weight from the evidence).
    #[arg(long, default_value = "significance")]
    select: String,
    /// Significance factor k of `--select significance`: keep a parameter if
    /// a tolerance-sized error of it moves the residuals by k σ.
    #[arg(long, default_value_t = calbench::identify::significance::DEFAULT_K)]
    significance: f64,
    /// Known noise of one measured coordinate (mm); default: estimated.
    #[arg(long)]
    sigma_mm: Option<f64>,
    /// Cross-validation folds (`--select cv`).
    #[arg(long, default_value_t = DEFAULT_FOLDS)]
    folds: usize,
    /// Codes among which `--select cv` chooses, comma-separated (default:
    /// --groups, which may itself be such a list with --select cv).
    #[arg(long)]
    cv_groups: Option<String>,
    /// Approach-direction (lost-motion) terms `q += h·d`, `d` the sign of the
    /// joint's last move (from the rows' order, or `dir_<joint>` columns):
    /// auto (joints chosen by a t test on the identification data), off,
    /// all, or joint names joined by commas.
    #[arg(long, default_value = "auto")]
    approach: String,
    /// Measured points to use, 1-based, comma-separated (e.g. `1,3`);
    /// default: every point of the file.
    #[arg(long)]
    points: Option<String>,
    /// Gross errors: report, reject or off.
    #[arg(long, default_value = "report")]
    outliers: String,
    /// Studentized-residual threshold of the outlier analysis.
    #[arg(long, default_value_t = DEFAULT_OUTLIER_THRESHOLD)]
    outlier_threshold: f64,
    /// Accept joint values outside the description's limits.
    #[arg(long)]
    allow_outside_limits: bool,
    /// Largest plausible angular correction (deg): significance δ and warnings.
    #[arg(long, default_value_t = DEFAULT_PLAUSIBLE_DEG)]
    plausible_deg: f64,
    /// Largest plausible length correction (mm): significance δ and warnings.
    #[arg(long, default_value_t = DEFAULT_PLAUSIBLE_MM)]
    plausible_mm: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

impl CalibrateArgs {
    /// Several sessions (`--data` twice, or `--split-at`).
    fn sessions(&self) -> bool {
        self.data.len() > 1 || self.split_at.is_some()
    }

    /// `--groups`, or its default ([`CalibrateSettings::groups_or_default`]).
    fn groups(&self) -> String {
        self.settings()
            .groups_or_default(self.sessions())
            .to_string()
    }

    /// The settings as given, checked by the library.
    fn settings(&self) -> CalibrateSettings {
        CalibrateSettings {
            groups: self.groups.clone(),
            auto_groups: self.auto_groups.clone(),
            select: self.select.clone(),
            significance: self.significance,
            sigma_mm: self.sigma_mm,
            folds: self.folds,
            cv_groups: self.cv_groups.clone(),
            approach: self.approach.clone(),
            outliers: self.outliers.clone(),
            outlier_threshold: self.outlier_threshold,
            plausible_deg: self.plausible_deg,
            plausible_mm: self.plausible_mm,
            rank_tolerance: self.rank_tolerance,
            naming: Naming::Flags,
        }
    }
}

/// The calibration options of the command line, checked before any file is read.
pub(crate) fn calibrate_options(a: &CalibrateArgs) -> Result<CalibrateOptions> {
    Ok(a.settings()
        .options(None, &a.data[0].display().to_string(), a.sessions())?)
}

fn run_calibrate(a: &CalibrateArgs) -> Result<()> {
    if a.sessions() {
        if a.groups().trim() == "auto" {
            bail!(
                "--groups auto: with several sessions the evidence of the pooled fit is not computed; give a code (--groups 00101), chosen e.g. by `--groups auto` on one session"
            );
        }
        return sessions::run_sessions(a);
    }
    if a.shared_points {
        bail!("--shared-points needs several --data files (sessions)");
    }
    if a.per_session.is_some() {
        bail!("--per-session needs several sessions (--data twice, or --split-at)");
    }
    let mut opts = calibrate_options(a)?;
    let units = Units::parse(&a.length_unit, &a.angle_unit)?;
    check_writable(&a.out, true)?;
    let robot = Robot::load(
        &a.robot.robot,
        a.robot.root.as_deref(),
        a.robot.tip.as_deref(),
    )?;
    opts.approach =
        ApproachMode::parse(&a.approach, &robot.joint_names()).map_err(anyhow::Error::msg)?;
    let mut data = api::load_measurements(&a.data[0], &robot, units)?;
    let keep = a
        .points
        .as_deref()
        .map(|s| point_selection(s, data.points, &a.data[0].display().to_string()))
        .transpose()?;
    if let Some(k) = &keep {
        data.keep_points(k);
    }
    let limits = if a.allow_outside_limits {
        Limits::Allow
    } else {
        Limits::Check
    };
    let vd = match &a.verify {
        Some(v) => {
            let mut vd = api::load_measurements(v, &robot, units)?;
            if let Some(k) = &keep {
                if let Some(&bad) = k.iter().find(|&&i| i >= vd.points) {
                    bail!(
                        "--points: {} has {} measured points per pose, no point {}",
                        v.display(),
                        vd.points,
                        bad + 1
                    );
                }
                vd.keep_points(k);
            }
            if limits == Limits::Check {
                let all: Vec<_> = vd.rows.iter().map(|r| r.1.clone()).collect();
                check_limits(&all, &robot.model.polygon, &v.display().to_string())?;
            }
            if vd.points != data.points {
                bail!(
                    "{}: {} measured points per pose, {} has {}",
                    v.display(),
                    vd.points,
                    a.data[0].display(),
                    data.points
                );
            }
            Some(vd)
        }
        None => None,
    };
    let cal = api::calibrate(&robot, &data, vd.as_ref(), &opts, limits)
        .with_context(|| format!("calibrating on {}", a.data[0].display()))?;
    api::write_calibration(&cal, &robot, &a.out)?;
    print_calibration(&cal.report)?;
    out!("wrote {}", a.out.display());
    Ok(())
}

/// `--points 1,3`: the 0-based indices of the chosen points, each within
/// the file's `count`.
pub(crate) fn point_selection(s: &str, count: usize, file: &str) -> Result<Vec<usize>> {
    let mut v = Vec::new();
    for t in s.split(',').map(str::trim) {
        let k: usize =
            t.parse().ok().filter(|&k| k >= 1).with_context(|| {
                format!("--points '{s}': '{t}' is not a point number (1, 2, …)")
            })?;
        if k > count {
            bail!("--points '{s}': {file} has {count} measured points per pose, no point {k}");
        }
        if v.contains(&(k - 1)) {
            bail!("--points '{s}': point {k} is given twice");
        }
        v.push(k - 1);
    }
    Ok(v)
}

/// A description with one measured point stands for all the data's points;
/// otherwise the counts must agree.
pub(crate) fn match_points(
    poly: &mut calbench::model::polygon::Polygon,
    points: usize,
    a: &CalibrateArgs,
) -> Result<()> {
    if poly.tools.len() != points {
        if poly.tools.len() == 1 {
            let t = poly.tools[0].clone();
            poly.tools = (1..=points)
                .map(|k| PolyTool {
                    name: format!("point{k}"),
                    point: t.point,
                })
                .collect();
        } else {
            bail!(
                "{}: the robot describes {} measured points (key 'tool'), {} has {} per pose",
                a.robot.robot.display(),
                poly.tools.len(),
                a.data[0].display(),
                points
            );
        }
    }
    Ok(())
}

/// The user's URDF, when the description is one (`calibrated.urdf` patches it).
/// The calibration's summary on stdout and its warnings on stderr.
fn print_calibration(r: &calbench::identify::report::Report) -> Result<()> {
    let not_significant = r
        .parameters
        .iter()
        .filter(|p| p.dropped == Some("not_significant"))
        .count();
    out!(
        "{}: code {} — rank {} of {} selected, {} unidentifiable, {} not significant, condition {:.1}, {} after {} iterations ({:.2} ms)",
        r.robot,
        r.code,
        r.rank,
        r.rank + r.unidentifiable.len() + not_significant,
        r.unidentifiable.len(),
        not_significant,
        r.condition_number,
        serde_json::to_string(&r.termination)?.trim_matches('"'),
        r.iterations,
        r.timing.identify_ms
    );
    out!(
        "identification: {} poses, RMS {:.4} mm (before {:.4} mm)",
        r.identification.poses,
        r.identification.rms_mm,
        r.identification.before.rms_mm
    );
    if let Some(v) = &r.verification {
        out!(
            "verification:   {} poses, RMS {:.4} mm, mean {:.4}, max {:.4} (before: RMS {:.4}, mean {:.4}, max {:.4})",
            v.after.poses,
            v.after.rms_mm,
            v.after.mean_mm,
            v.after.max_mm,
            v.before.rms_mm,
            v.before.mean_mm,
            v.before.max_mm
        );
    }
    out!(
        "selection: {} chose {} — {}",
        r.selection.method,
        r.selection.chosen,
        r.selection.reason
    );
    let a = &r.approach;
    let terms: Vec<String> = a
        .chosen
        .iter()
        .map(|j| {
            let t = a.tests.iter().find(|t| &t.joint == j);
            match t.and_then(|t| t.t) {
                Some(t) => format!("{j} (t = {t:.1})"),
                None => j.clone(),
            }
        })
        .collect();
    out!(
        "approach ({}): {}",
        a.mode,
        if terms.is_empty() {
            "no joint".to_string()
        } else {
            terms.join(", ")
        }
    );
    for w in &r.warnings {
        say!("warning ({}): {}", w.kind, w.message);
    }
    if !r.converged {
        say!(
            "warning: the identification did not converge ({:?})",
            r.termination
        );
    }
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(a) => run_bench(a),
        Command::Study(a) => run_study(a),
        Command::Calibrate(a) => run_calibrate(a),
        Command::Verify(a) => verify::run_verify(a),
        Command::Describe(a) => run_describe(a),
        Command::Simulate(a) => run_simulate(a),
        Command::Merge(a) => run_merge(a),
        // Exit 1 is a regression; an error is 2, so that CI can tell them apart.
        Command::Check(a) => match run_check(a) {
            Ok(true) => Ok(()),
            Ok(false) => std::process::exit(1),
            Err(e) => {
                say!("error: {e:#}");
                std::process::exit(2);
            }
        },
    };
    if let Err(e) = result {
        say!("error: {e:#}");
        std::process::exit(1);
    }
}
