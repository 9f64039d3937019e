//! `bench merge` as library calls: one run's shards read and checked,
//! merged into the run the single process would have made, its files
//! rendered or written as a separate step ([`merge_shards`]); and shard
//! roots holding several scenarios (a campaign's or a multi-scenario run's
//! shards, [`crate::bench::merge_group`]) merged member by member, a
//! campaign's table rebuilt ([`merge_group`]).

use crate::bench::merge;
use crate::bench::merge_group::{ShardGroup, group};
use crate::bench::run::Run;
use crate::error::{Error, Result};
use crate::io::output_set::{check_writable, commit};
use crate::report::campaign_table;
use crate::report::run_files;
use crate::scenario::Scenario;
use crate::scenario::campaign::Campaign;
use std::path::{Path, PathBuf};

pub use crate::bench::merge_group::is_group;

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

/// The shard roots `dirs` merged member by member ([`merge_group`]).
pub struct MergedGroup {
    /// Every member's output directory and merged run, in order.
    pub members: Vec<(PathBuf, Run)>,
    /// A campaign's name and the table written (`campaign.md` in `out`).
    pub campaign: Option<(String, PathBuf)>,
}

/// Merges the shard roots `dirs` (each holding one shard directory per
/// scenario, [`is_group`]) member by member into `out` (default:
/// `results/CAMPAIGN`, or `results`): every member as one run into
/// `<out>/<member>`, a campaign's cells named and written as the
/// single-process campaign writes them, and its table rebuilt in `out`.
/// Everything is computed before anything is written.
pub fn merge_group(dirs: &[PathBuf], out: Option<&Path>) -> Result<MergedGroup> {
    let g: ShardGroup = group(dirs)?;
    let campaign = shards_campaign(&g)?;
    // The flags the shards ran with (every cell's overrides).
    let overrides = g
        .campaign
        .as_ref()
        .map(|c| c.overrides.clone())
        .unwrap_or_default();
    let out = match (out, &campaign) {
        (Some(o), _) => o.to_path_buf(),
        (None, Some(c)) => PathBuf::from("results").join(&c.name),
        (None, None) => PathBuf::from("results"),
    };
    // The campaign's cells as they would be written under `out`.
    let cells = match &campaign {
        Some(c) => {
            let cells = c.expand(&out, &overrides)?;
            let want: Vec<&str> = cells.iter().map(|x| x.name.as_str()).collect();
            let have: Vec<&str> = g.members.iter().map(|m| m.name.as_str()).collect();
            if want != have {
                return Err(Error::run(
                    c.file.display(),
                    format!(
                        "the campaign's cells are now {} but the shards hold {} (the campaign file changed since the shards ran)",
                        want.join(", "),
                        have.join(", ")
                    ),
                ));
            }
            Some(cells)
        }
        None => None,
    };
    check_writable(&out, true)?;
    // Every member's directory, files, the files it owns, and run.
    let mut merged = Vec::with_capacity(g.members.len());
    for (k, m) in g.members.iter().enumerate() {
        let shards = merge::read(&m.dirs)?;
        let mut sc = merge::scenario(&shards.manifests[0].1)?;
        let dir = out.join(&m.name);
        let mut extra = Vec::new();
        if let Some(cells) = &cells {
            // As the single-process campaign names and writes its cells.
            sc.file = dir.join("scenario.toml");
            extra.push(("scenario.toml".to_string(), cells[k].text.clone()));
        }
        check_writable(&dir, true)?;
        let r = merge::merge(&sc, shards);
        let mut files = run_files::render(&sc, &r)?;
        let mut owned: Vec<&'static str> = run_files::OUTPUTS.to_vec();
        if !extra.is_empty() {
            owned.push("scenario.toml");
        }
        files.extend(extra);
        merged.push((dir, files, owned, r));
    }
    let table = match (&campaign, cells) {
        (Some(c), Some(cells)) => {
            let pairs: Vec<_> = cells
                .into_iter()
                .zip(&merged)
                .map(|(cell, m)| (cell, m.3.summary.clone()))
                .collect();
            Some(campaign_table::render(c, &pairs, &overrides.flags())?)
        }
        _ => None,
    };
    for (dir, files, owned, _) in &merged {
        commit(dir, files, owned)?;
    }
    let campaign = match (table, &campaign) {
        (Some(files), Some(c)) => {
            commit(&out, &files, &campaign_table::OUTPUTS)?;
            Some((c.name.clone(), out.join("campaign.md")))
        }
        _ => None,
    };
    Ok(MergedGroup {
        members: merged.into_iter().map(|(d, _, _, r)| (d, r)).collect(),
        campaign,
    })
}

/// The campaign the shards ran, when they are a campaign's: its file as the
/// shards were given it, if that still resolves to the same file from here
/// (the tables then name the base scenario as the single-process run does),
/// else the absolute path.
fn shards_campaign(g: &ShardGroup) -> Result<Option<Campaign>> {
    Ok(match &g.campaign {
        Some(c) => {
            let given = Path::new(&c.campaign_file);
            let same = std::path::absolute(given)
                .is_ok_and(|p| p.display().to_string() == c.campaign_path);
            let path = if same && given.is_file() {
                given
            } else {
                Path::new(&c.campaign_path)
            };
            let mut camp = crate::scenario::campaign::load(path)
                .map_err(|e| Error::within("the shards' campaign", e))?;
            camp.file = PathBuf::from(&c.campaign_file);
            Some(camp)
        }
        None => None,
    })
}
