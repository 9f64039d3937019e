//! The raw results of a run: one JSON line per robot (`robots.jsonl`, every
//! number the tables, histograms, compensation line and `robots.csv` are
//! computed from; JSON numbers round-trip exactly) and a manifest saying
//! what produced them (`manifest.json`). A shard writes these instead of
//! tables; `bench merge` recomputes the tables from them.

use crate::bench::robot::RobotResult;
use crate::bench::shard::Shard;
use crate::error::{Error, Result};
use crate::io::output_set::commit;
use crate::plan::sets::PoseSets;
use crate::scenario::Scenario;
use crate::scenario::sha256_hex;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The manifest of a shard directory.
pub const MANIFEST: &str = "manifest.json";
/// The raw rows of a shard directory.
pub const ROBOTS: &str = "robots.jsonl";
/// Every file a shard writes into its output directory.
pub const SHARD_OUTPUTS: [&str; 2] = [MANIFEST, ROBOTS];
/// Version of the raw format (bumped when a field changes meaning).
pub const FORMAT: u32 = 1;

/// What the results of a run depend on: shards, merges and resumed runs
/// must agree on every field.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity {
    /// Raw format version ([`FORMAT`]).
    pub format: u32,
    /// Scenario name.
    pub scenario: String,
    /// SHA-256 of the scenario and its nominal robot
    /// ([`crate::scenario::content_hash`]).
    pub scenario_hash: String,
    /// calbench version.
    pub version: String,
    /// Seed.
    pub seed: u64,
    /// Monte-Carlo robots of the whole run.
    pub robots: usize,
    /// Model selection of the identifications.
    pub select: String,
    /// Pose plans of the run.
    #[serde(default = "one")]
    pub plans: usize,
}

impl Identity {
    /// The identity of a run of `robots` robots of `sc`.
    pub fn of(sc: &Scenario, robots: usize) -> Identity {
        Identity {
            format: FORMAT,
            scenario: sc.name.clone(),
            scenario_hash: sc.content_hash.clone(),
            version: env!("CARGO_PKG_VERSION").into(),
            seed: sc.cell.seed,
            robots,
            select: sc.identify.select.name().into(),
            plans: sc.plans_for(robots),
        }
    }

    /// The fields in which `other` differs from `self`, as `key: a ≠ b`.
    pub fn differences(&self, other: &Identity) -> Vec<String> {
        let mut d = Vec::new();
        let mut cmp = |k: &str, a: String, b: String| {
            if a != b {
                d.push(format!("{k}: {a} ≠ {b}"));
            }
        };
        cmp("format", self.format.to_string(), other.format.to_string());
        cmp("scenario", self.scenario.clone(), other.scenario.clone());
        cmp(
            "scenario_hash",
            self.scenario_hash.clone(),
            other.scenario_hash.clone(),
        );
        cmp("version", self.version.clone(), other.version.clone());
        cmp("seed", self.seed.to_string(), other.seed.to_string());
        cmp("robots", self.robots.to_string(), other.robots.to_string());
        cmp("select", self.select.clone(), other.select.clone());
        cmp("plans", self.plans.to_string(), other.plans.to_string());
        d
    }
}

/// What the pose planning found (for `metadata.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Planning {
    /// Candidates of the identification pool.
    pub identification_candidates: usize,
    /// Candidates of the verification pool.
    pub verification_candidates: usize,
    /// Parameters the selection optimised.
    pub selected_parameters: usize,
    /// O1 of the selected identification poses.
    pub o1: f64,
    /// O1 of as many random candidates.
    pub o1_random: f64,
    /// Pose plans of the run (the figures above are plan 0's).
    #[serde(default = "one")]
    pub plans: usize,
    /// O1 of every plan's identification poses, in plan order (empty with
    /// one plan).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub o1_plans: Vec<f64>,
}

fn one() -> usize {
    1
}

impl Planning {
    /// The figures of the planned `poses` of a run (one entry per plan;
    /// plan 0's pools and O1, every plan's O1).
    pub fn of(poses: &[PoseSets]) -> Planning {
        let p0 = &poses[0];
        Planning {
            identification_candidates: p0.identification_candidates,
            verification_candidates: p0.verification_candidates,
            selected_parameters: p0.selected_parameters,
            o1: p0.o1,
            o1_random: p0.o1_random,
            plans: poses.len(),
            o1_plans: if poses.len() > 1 {
                poses.iter().map(|p| p.o1).collect()
            } else {
                Vec::new()
            },
        }
    }
}

/// `manifest.json` of a shard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// What the results depend on.
    #[serde(flatten)]
    pub identity: Identity,
    /// The scenario file as given on the command line.
    pub scenario_file: String,
    /// The scenario file, absolute (what `bench merge` reads).
    pub scenario_path: String,
    /// Git commit of the source tree (`-dirty` if it differs).
    pub git_commit: String,
    /// The shard (`None`: the whole run).
    pub shard: Option<Shard>,
    /// The robots of this shard, in order.
    pub shard_robots: Vec<u64>,
    /// The pose planning.
    pub planning: Planning,
    /// Threads.
    pub threads: usize,
    /// Wall time of the shard (s).
    pub wall_s: f64,
    /// SHA-256 of the shard's `robots.jsonl`, written with it; `bench merge`
    /// refuses a shard whose rows no longer match (`None`: an older shard).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robots_sha256: Option<String>,
}

impl Manifest {
    /// The number of shards of the run (1 for a whole run).
    pub fn shard_count(&self) -> usize {
        self.shard.as_ref().map_or(1, |s| s.count)
    }
}

/// Writes a shard's manifest and raw rows, and the `extra` files (a
/// campaign cell's scenario), into `out` (all or nothing).
pub fn write_shard(
    out: &Path,
    manifest: &Manifest,
    robots: &[RobotResult],
    extra: &[(String, String)],
) -> Result<()> {
    let mut lines = String::new();
    for r in robots {
        let _ = writeln!(lines, "{}", line(r)?);
    }
    let manifest = Manifest {
        robots_sha256: Some(sha256_hex(&[lines.as_bytes()])),
        ..manifest.clone()
    };
    let mut files = vec![
        (MANIFEST.to_string(), crate::helpers::json(&manifest)?),
        (ROBOTS.to_string(), lines),
    ];
    files.extend(extra.iter().cloned());
    let mut owned: Vec<&str> = SHARD_OUTPUTS.to_vec();
    owned.extend(extra.iter().map(|(n, _)| n.as_str()));
    commit(out, &files, &owned)
}

/// One robot as one JSON line.
pub fn line(r: &RobotResult) -> Result<String> {
    serde_json::to_string(r).map_err(|e| Error::Output(format!("robot {}: JSON: {e}", r.index)))
}

/// Reads a shard directory: its manifest and raw rows (checked against the
/// manifest's robot list).
pub fn read_shard(dir: &Path) -> Result<(Manifest, Vec<RobotResult>)> {
    let mpath = dir.join(MANIFEST);
    let text =
        std::fs::read_to_string(&mpath).map_err(|e| Error::io(mpath.display().to_string(), e))?;
    let manifest: Manifest = serde_json::from_str(&text).map_err(|e| {
        Error::run(
            mpath.display(),
            format!("not a calbench shard manifest: {e}"),
        )
    })?;
    let rpath = dir.join(ROBOTS);
    let text =
        std::fs::read_to_string(&rpath).map_err(|e| Error::io(rpath.display().to_string(), e))?;
    if let Some(want) = &manifest.robots_sha256
        && sha256_hex(&[text.as_bytes()]) != *want
    {
        return Err(Error::run(
            rpath.display(),
            "was changed after the shard ran: its SHA-256 differs from the one in manifest.json (re-run this shard)".to_string(),
        ));
    }
    let mut robots = Vec::new();
    for (k, l) in text.lines().enumerate() {
        let r: RobotResult = serde_json::from_str(l).map_err(|e| Error::Data {
            file: rpath.display().to_string(),
            line: k + 1,
            message: format!("not a robot's raw results: {e}"),
        })?;
        robots.push(r);
    }
    let got: Vec<u64> = robots.iter().map(|r| r.index).collect();
    if got != manifest.shard_robots {
        return Err(Error::run(
            rpath.display(),
            format!(
                "holds robots {} but its manifest lists {}",
                ranges(&got),
                ranges(&manifest.shard_robots)
            ),
        ));
    }
    Ok((manifest, robots))
}

/// Robot indices as compact ranges: `0-3, 7, 9-10`.
pub fn ranges(v: &[u64]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        out.push(if j > i {
            format!("{}-{}", v[i], v[j])
        } else {
            v[i].to_string()
        });
        i = j + 1;
    }
    if out.is_empty() {
        "none".into()
    } else {
        out.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_compact() {
        assert_eq!(ranges(&[0, 1, 2, 3, 7, 9, 10]), "0-3, 7, 9-10");
        assert_eq!(ranges(&[]), "none");
        assert_eq!(ranges(&[5]), "5");
    }
}
