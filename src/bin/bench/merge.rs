//! `bench merge`: the shards of a run into the single-process outputs.

use crate::run_summary::{report_problems, report_run};
use anyhow::Result;
use calbench::api;
use calbench::io::count::count;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct MergeArgs {
    /// Shard directories (each written by `bench run --shard`); or the
    /// shard roots of a campaign or of several scenarios (each holding one
    /// shard directory per scenario), merged member by member, with the
    /// campaign table rebuilt.
    #[arg(required = true)]
    pub(crate) dirs: Vec<PathBuf>,
    /// Output directory (default: results/SCENARIO, or
    /// results/CAMPAIGN for a campaign's shards).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
}

/// `bench merge`: one run's shards ([`calbench::api::merge_shards`]), or
/// shard roots of several scenarios ([`calbench::api::merge::merge_group`]).
pub(crate) fn run_merge(a: &MergeArgs) -> Result<()> {
    if a.dirs.first().is_some_and(|d| api::merge::is_group(d)) {
        return merge_group(a);
    }
    let (sc, r) = api::merge_shards(&a.dirs)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    api::write_run(&sc, &r, &out)?;
    report_run(&r, &out);
    Ok(())
}

/// Shard roots of several scenarios, merged member by member: each
/// member's problems and summary, then a campaign's table.
fn merge_group(a: &MergeArgs) -> Result<()> {
    let g = api::merge::merge_group(&a.dirs, a.out.as_deref())?;
    for (dir, run) in &g.members {
        report_problems(run);
        let s = &run.summary;
        out!(
            "{}: {} from {}, compensated {:.3} mm; wrote {}",
            s.scenario,
            count(s.robots, "robot", "robots"),
            count(
                run.shards.as_ref().map_or(1, |x| x.count),
                "shard",
                "shards"
            ),
            s.compensation.after_mean_mm,
            dir.display()
        );
    }
    if let Some((name, table)) = &g.campaign {
        out!(
            "campaign {name}: {} cells; wrote {}",
            g.members.len(),
            table.display()
        );
    }
    Ok(())
}
