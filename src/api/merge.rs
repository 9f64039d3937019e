//! `bench merge` of one run's shards as a library call: the shards read
//! and checked, merged into the run the single process would have made,
//! and its files rendered or written as a separate step. (The merge of
//! shard roots holding several scenarios is `bench::merge_group`.)

use crate::bench::merge;
use crate::bench::run::Run;
use crate::error::Result;
use crate::io::output_set::{check_writable, commit};
use crate::report::run_files;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// Reads the shard directories `dirs` (each written by `bench run --shard`)
/// and merges them: the scenario they ran and the whole run. Nothing is
/// written.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<(Scenario, Run)> {
    let shards = merge::read(dirs)?;
    let sc = merge::scenario(&shards.manifests[0].1)?;
    let r = merge::merge(&sc, shards);
    Ok((sc, r))
}

/// A run's files (`table.md`, `summary.json`, …), rendered without writing.
pub fn run_outputs(sc: &Scenario, r: &Run) -> Result<Vec<(String, String)>> {
    run_files::render(sc, r)
}

/// Writes a run's files into `dir`, all or nothing.
pub fn write_run(sc: &Scenario, r: &Run, dir: &Path) -> Result<()> {
    check_writable(dir, true)?;
    let files = run_outputs(sc, r)?;
    commit(dir, &files, &run_files::OUTPUTS)
}
