//! `bench merge`: the shards of a run into the single-process outputs.

use crate::run_summary::report_run;
use anyhow::Result;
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

/// `bench merge` of one run's shards (shard roots of several scenarios:
/// `crate::merge_group`, chosen by `main`).
pub(crate) fn run_merge(a: &MergeArgs) -> Result<()> {
    let (sc, r) = calbench::api::merge_shards(&a.dirs)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    calbench::api::write_run(&sc, &r, &out)?;
    report_run(&r, &out);
    Ok(())
}
