//! `bench study`: identifiability, pose count and noise before measuring.

use crate::common::{plan_cache, threads};
use anyhow::{Context, Result};
use calbench::api::run::robots;
use calbench::api::{self, study::DEFAULT_STUDY_ROBOTS};
use calbench::io::output_set::check_writable;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct StudyArgs {
    /// Scenario file (TOML).
    pub(crate) scenario: PathBuf,
    /// Output directory (default: results/SCENARIO/study).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Target mean verification error (mm) for the recommended pose count
    /// (default: within 10 % of the best the sweep reaches).
    #[arg(long)]
    pub(crate) target_mm: Option<f64>,
    /// Monte-Carlo robots of the sweeps.
    #[arg(long, default_value_t = DEFAULT_STUDY_ROBOTS)]
    pub(crate) robots: usize,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Select the poses again instead of reading the plan cache
    /// (`$CALBENCH_PLAN_CACHE`, else `$XDG_CACHE_HOME/calbench/plans` or
    /// `~/.cache/calbench/plans`; `CALBENCH_PLAN_CACHE=off` disables it).
    #[arg(long)]
    pub(crate) no_plan_cache: bool,
    /// Model selection, overriding the scenario's `identify.select`: rank,
    /// significance or cv (as `bench run --select`).
    #[arg(long)]
    pub(crate) select: Option<String>,
    /// No progress lines (each finished stage and simulated robot) on
    /// stderr.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Run the analysis of what the groups' gains absorb (each true effect
    /// switched off: one more simulation of every robot each) also with
    /// fewer than 12 robots, where it runs by default (with fewer, one of
    /// four effects with no part clears its two-standard-error bar by
    /// chance in about 25 % of studies at 4 robots).
    #[arg(long)]
    pub(crate) absorption: bool,
}

/// A line on stderr per finished stage and simulated robot of a study,
/// with the time since the start.
struct StageLines {
    t0: std::time::Instant,
}

impl calbench::api::Watch for StageLines {
    fn step(&self, s: calbench::api::Step<'_>) {
        use std::io::Write as _;
        let t = self.t0.elapsed().as_secs_f64();
        let what = if s.total > 1 {
            format!("{} {}/{}", s.stage, s.done, s.total)
        } else {
            format!("{} done", s.stage)
        };
        let _ = writeln!(std::io::stderr().lock(), "{}: {what} ({t:.1} s)", s.job);
    }
}

pub(crate) fn run_study(a: &StudyArgs) -> Result<()> {
    let robots = robots(Some(a.robots), DEFAULT_STUDY_ROBOTS)?;
    api::study::check_target(a.target_mm)?;
    let threads = threads(a.threads)?;
    plan_cache(a.no_plan_cache);
    let mut sc = calbench::scenario::load(&a.scenario)?;
    if let Some(sel) = &a.select {
        sc.set_select(api::Select::parse(sel).map_err(|e| anyhow::anyhow!("--select: {e}"))?);
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name).join("study"));
    check_writable(&out, true)?;
    for w in api::preflight_warnings(&sc) {
        say!("warning: {}: {w}", sc.name);
    }
    let lines = StageLines {
        t0: std::time::Instant::now(),
    };
    let watch: &dyn calbench::api::Watch = if a.quiet {
        &calbench::watch::Unwatched
    } else {
        &lines
    };
    let s = api::study_watched(
        &sc,
        robots,
        a.target_mm,
        threads,
        a.absorption.then_some(true),
        watch,
    )
    .with_context(|| format!("studying {}", a.scenario.display()))?;
    api::write_study(&sc, &s, &out)?;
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
