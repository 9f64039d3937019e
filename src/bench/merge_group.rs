//! `bench merge` of the shards of several scenarios at once: a campaign run
//! or a multi-scenario run with `--shard` writes, per shard, one shard
//! directory per scenario (`<shard>/<cell>/manifest.json`), and a campaign
//! shard also [`CAMPAIGN_SHARD`] naming its campaign file and cells. Given
//! such shard roots, merge finds the members every root holds, merges each
//! member's shards as one run ([`crate::bench::merge`]), and a campaign's
//! `campaign.md/.csv/.svg` are rebuilt from the merged cells.

use crate::bench::raw::MANIFEST;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file a campaign's shard root holds.
pub const CAMPAIGN_SHARD: &str = "campaign-shard.json";

/// [`CAMPAIGN_SHARD`]: the campaign a shard root belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignShard {
    /// The campaign file, as given on the command line.
    pub campaign_file: String,
    /// The campaign file, absolute (what `bench merge` reads).
    pub campaign_path: String,
    /// Its cells, in grid order (the member directories).
    pub cells: Vec<String>,
    /// The run's command-line overrides of every cell (absent in markers
    /// of older runs: none).
    #[serde(default)]
    pub overrides: crate::scenario::campaign::Overrides,
}

/// One member of a group: its name (directory) and its shard directories,
/// one per root in the order given.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    /// The member's directory name.
    pub name: String,
    /// Its shards.
    pub dirs: Vec<PathBuf>,
}

/// The shard roots given to `bench merge`, grouped.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardGroup {
    /// The campaign of the roots (`None`: several scenarios).
    pub campaign: Option<CampaignShard>,
    /// The members, in the campaign's cell order or by name.
    pub members: Vec<Member>,
}

/// Whether `dir` is a shard root of several scenarios rather than one
/// scenario's shard: no manifest of its own, and a campaign file or a
/// subdirectory with one.
pub fn is_group(dir: &Path) -> bool {
    !dir.join(MANIFEST).exists()
        && (dir.join(CAMPAIGN_SHARD).exists() || !subshards(dir).is_empty())
}

/// The subdirectories of `dir` that hold a shard manifest, by name.
fn subshards(dir: &Path) -> Vec<String> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<String> = rd
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join(MANIFEST).is_file())
        .filter_map(|e| e.file_name().to_str().map(String::from))
        .collect();
    v.sort();
    v
}

fn read_campaign(dir: &Path) -> Result<Option<CampaignShard>> {
    let p = dir.join(CAMPAIGN_SHARD);
    if !p.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&p).map_err(|e| Error::io(p.display().to_string(), e))?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| Error::run(p.display(), format!("not a calbench campaign shard: {e}")))
}

/// Groups the shard roots `dirs`: every root must hold the same members
/// (and, for a campaign, the same campaign and cells); one error names the
/// root that differs and how.
pub fn group(dirs: &[PathBuf]) -> Result<ShardGroup> {
    let first = dirs
        .first()
        .ok_or_else(|| Error::Option("bench merge: give the shard directories".into()))?;
    let campaign = read_campaign(first)?;
    let names = match &campaign {
        Some(c) => c.cells.clone(),
        None => subshards(first),
    };
    if names.is_empty() {
        return Err(Error::run(
            first.display(),
            "holds no shard: neither a manifest.json nor subdirectories with one",
        ));
    }
    for d in dirs {
        if d.join(MANIFEST).exists() {
            return Err(Error::run(
                d.display(),
                format!(
                    "is the shard of one scenario, {} holds the shards of several: merge them separately",
                    first.display()
                ),
            ));
        }
        let c = read_campaign(d)?;
        if c != campaign {
            return Err(Error::run(
                d.display(),
                format!(
                    "is not a shard of the same campaign as {} ({})",
                    first.display(),
                    match (&c, &campaign) {
                        (Some(a), Some(b)) if a.campaign_path != b.campaign_path =>
                            format!("{} ≠ {}", a.campaign_path, b.campaign_path),
                        (Some(_), Some(_)) => "other cells".into(),
                        (Some(_), None) => "a campaign shard among scenario shards".into(),
                        _ => "no campaign-shard.json".into(),
                    }
                ),
            ));
        }
        let missing: Vec<&String> = names
            .iter()
            .filter(|n| !d.join(n).join(MANIFEST).is_file())
            .collect();
        if !missing.is_empty() {
            return Err(Error::run(
                d.display(),
                format!(
                    "has no shard of {} (every shard root must hold the same scenarios)",
                    missing
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
        if campaign.is_none() {
            let here = subshards(d);
            if here != names {
                let extra: Vec<&String> = here.iter().filter(|n| !names.contains(n)).collect();
                return Err(Error::run(
                    d.display(),
                    format!(
                        "holds shards that {} does not: {}",
                        first.display(),
                        extra
                            .iter()
                            .map(|s| s.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
    }
    Ok(ShardGroup {
        campaign,
        members: names
            .into_iter()
            .map(|n| Member {
                dirs: dirs.iter().map(|d| d.join(&n)).collect(),
                name: n,
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shard(root: &Path, name: &str) {
        let d = root.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(MANIFEST), "{}").unwrap();
    }

    #[test]
    fn roots_are_grouped_by_their_members_and_must_agree() {
        let t = tempfile::tempdir().unwrap();
        let (a, b) = (t.path().join("shard-0"), t.path().join("shard-1"));
        for r in [&a, &b] {
            shard(r, "x");
            shard(r, "y");
        }
        assert!(is_group(&a));
        let g = group(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(g.campaign, None);
        assert_eq!(g.members.len(), 2);
        assert_eq!(g.members[1].dirs, [a.join("y"), b.join("y")]);
        // A root without one of the members is named.
        std::fs::remove_dir_all(b.join("y")).unwrap();
        let e = group(&[a.clone(), b.clone()]).unwrap_err().to_string();
        assert!(e.contains("shard-1") && e.contains("y"), "{e}");
        // A single scenario's shard is not a group.
        shard(t.path(), "single");
        assert!(!is_group(&t.path().join("single")));
    }

    #[test]
    fn a_campaign_root_names_its_campaign_and_cells() {
        let t = tempfile::tempdir().unwrap();
        let (a, b) = (t.path().join("s0"), t.path().join("s1"));
        let c = CampaignShard {
            campaign_file: "c.toml".into(),
            campaign_path: "/x/c.toml".into(),
            cells: vec!["c0".into(), "c1".into()],
            overrides: crate::scenario::campaign::Overrides {
                robots: Some(2),
                ..Default::default()
            },
        };
        for r in [&a, &b] {
            shard(r, "c0");
            shard(r, "c1");
            std::fs::write(r.join(CAMPAIGN_SHARD), serde_json::to_string(&c).unwrap()).unwrap();
        }
        let g = group(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(g.campaign.as_ref(), Some(&c));
        // A marker of an older run (no overrides) still reads: none.
        let old: CampaignShard =
            serde_json::from_str(r#"{"campaign_file":"c","campaign_path":"/c","cells":[]}"#)
                .unwrap();
        assert_eq!(old.overrides, Default::default());
        assert_eq!(g.members[0].name, "c0");
        let other = CampaignShard {
            campaign_path: "/y/d.toml".into(),
            ..c
        };
        std::fs::write(
            b.join(CAMPAIGN_SHARD),
            serde_json::to_string(&other).unwrap(),
        )
        .unwrap();
        let e = group(&[a, b]).unwrap_err().to_string();
        assert!(e.contains("/y/d.toml ≠ /x/c.toml"), "{e}");
    }
}
