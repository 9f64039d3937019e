//! `bench merge` of shard roots that hold several scenarios (a campaign's
//! or a multi-scenario run's shards, `calbench::bench::merge_group`): every
//! member merged as one run into `<out>/<member>`, and a campaign's table
//! rebuilt in `<out>`. Everything is computed before anything is written.

use crate::run_summary::report_problems;
use anyhow::{Context, Result};
use calbench::bench::merge_group::{ShardGroup, group as group_of};
use calbench::bench::{merge, run};
use calbench::io::output_set::{check_writable, commit};
use calbench::report::grid_table as campaign_table;
use std::path::PathBuf;

/// One merged member: its directory, files and the files it owns.
struct Merged {
    dir: PathBuf,
    files: Vec<(String, String)>,
    owned: Vec<&'static str>,
    run: run::Run,
}

/// Merges the shard roots `dirs` member by member into `out` (default:
/// `results/CAMPAIGN`, or `results`), and rebuilds a campaign's table.
pub(crate) fn group(dirs: &[PathBuf], out: Option<&PathBuf>) -> Result<()> {
    let g: ShardGroup = group_of(dirs)?;
    let campaign = shards_campaign(&g)?;
    // The flags the shards ran with (every cell's overrides).
    let overrides = g
        .campaign
        .as_ref()
        .map(|c| c.overrides.clone())
        .unwrap_or_default();
    let out = match (out, &campaign) {
        (Some(o), _) => o.clone(),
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
                anyhow::bail!(
                    "{}: the campaign's cells are now {} but the shards hold {} (the campaign file changed since the shards ran)",
                    c.file.display(),
                    want.join(", "),
                    have.join(", ")
                );
            }
            Some(cells)
        }
        None => None,
    };
    check_writable(&out, true)?;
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
        let mut files = calbench::report::run_files::render(&sc, &r)?;
        let mut owned: Vec<&'static str> = calbench::report::run_files::OUTPUTS.to_vec();
        if !extra.is_empty() {
            owned.push("scenario.toml");
        }
        files.extend(extra);
        merged.push(Merged {
            dir,
            files,
            owned,
            run: r,
        });
    }
    let table = match (&campaign, cells) {
        (Some(c), Some(cells)) => {
            let pairs: Vec<_> = cells
                .into_iter()
                .zip(&merged)
                .map(|(cell, m)| (cell, m.run.summary.clone()))
                .collect();
            Some(campaign_table::render(c, &pairs, &overrides.flags())?)
        }
        _ => None,
    };
    for m in &merged {
        commit(&m.dir, &m.files, &m.owned)?;
        report_problems(&m.run);
        let s = &m.run.summary;
        out!(
            "{}: {} from {}, compensated {:.3} mm; wrote {}",
            s.scenario,
            calbench::io::count::count(s.robots, "robot", "robots"),
            calbench::io::count::count(
                m.run.shards.as_ref().map_or(1, |x| x.count),
                "shard",
                "shards"
            ),
            s.compensation.after_mean_mm,
            m.dir.display()
        );
    }
    if let (Some(files), Some(c)) = (table, &campaign) {
        commit(&out, &files, &campaign_table::OUTPUTS)?;
        out!(
            "campaign {}: {} cells; wrote {}",
            c.name,
            merged.len(),
            out.join("campaign.md").display()
        );
    }
    Ok(())
}

/// The campaign the shards ran, when they are a campaign's: its file as the
/// shards were given it, if that still resolves to the same file from here
/// (the tables then name the base scenario as the single-process run does),
/// else the absolute path.
fn shards_campaign(g: &ShardGroup) -> Result<Option<calbench::scenario::grid::Grid>> {
    Ok(match &g.campaign {
        Some(c) => {
            let given = std::path::Path::new(&c.campaign_file);
            let same = std::path::absolute(given)
                .is_ok_and(|p| p.display().to_string() == c.campaign_path);
            let path = if same && given.is_file() {
                given
            } else {
                std::path::Path::new(&c.campaign_path)
            };
            let mut camp = calbench::scenario::grid::load(path)
                .with_context(|| "the shards' campaign".to_string())?;
            camp.file = PathBuf::from(&c.campaign_file);
            Some(camp)
        }
        None => None,
    })
}
