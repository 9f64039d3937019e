//! `bench merge`: the run of a scenario from its shards. The manifests must
//! agree (scenario content hash, version, seed, robots, model selection,
//! shard count) and every robot must be present exactly once; the tables are
//! then recomputed from the raw rows, in robot order, exactly as the
//! single-process run computes them — never averaged from shard tables.

use crate::bench::raw::{Manifest, ranges, read_shard};
use crate::bench::robot::RobotResult;
use crate::bench::run::{Run, ShardsMeta};
use crate::bench::table;
use crate::error::{Error, Result};
use crate::identify::options::Select;
use crate::scenario::Scenario;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The shards of one run, read and checked.
pub struct Shards {
    /// Manifests, in the order given.
    pub manifests: Vec<(PathBuf, Manifest)>,
    /// Every robot once, in robot order.
    pub robots: Vec<RobotResult>,
}

/// Reads the shard directories `dirs` and checks that they are one run,
/// whole: one error naming the directories that differ, or the missing and
/// duplicated robots and the shards they belong to.
pub fn read(dirs: &[PathBuf]) -> Result<Shards> {
    if dirs.is_empty() {
        return Err(Error::Option(
            "bench merge: give the shard directories".into(),
        ));
    }
    let mut manifests = Vec::new();
    let mut by_robot: BTreeMap<u64, Vec<(usize, RobotResult)>> = BTreeMap::new();
    for (k, d) in dirs.iter().enumerate() {
        let (m, robots) = read_shard(d)?;
        for r in robots {
            by_robot.entry(r.index).or_default().push((k, r));
        }
        manifests.push((d.clone(), m));
    }
    let (d0, m0) = &manifests[0];
    for (d, m) in &manifests[1..] {
        let diff = m0.identity.differences(&m.identity);
        if !diff.is_empty() {
            return Err(Error::run(
                d.display(),
                format!(
                    "is not a shard of the same run as {} ({})",
                    d0.display(),
                    diff.join("; ")
                ),
            ));
        }
        if m.shard_count() != m0.shard_count() {
            return Err(Error::run(
                d.display(),
                format!(
                    "is a shard of {} but {} is of {}",
                    m.shard_count(),
                    d0.display(),
                    m0.shard_count()
                ),
            ));
        }
    }
    check_coverage(&manifests, &by_robot, m0.identity.robots)?;
    let robots = by_robot
        .into_values()
        .filter_map(|mut v| v.pop().map(|(_, r)| r))
        .collect();
    Ok(Shards { manifests, robots })
}

/// Every robot `0..robots` present exactly once.
fn check_coverage(
    manifests: &[(PathBuf, Manifest)],
    by_robot: &BTreeMap<u64, Vec<(usize, RobotResult)>>,
    robots: usize,
) -> Result<()> {
    let count = manifests[0].1.shard_count();
    let missing: Vec<u64> = (0..robots as u64)
        .filter(|r| !by_robot.contains_key(r))
        .collect();
    let extra: Vec<u64> = by_robot
        .keys()
        .copied()
        .filter(|&r| r >= robots as u64)
        .collect();
    let dup: Vec<(u64, Vec<String>)> = by_robot
        .iter()
        .filter(|(_, v)| v.len() > 1)
        .map(|(&r, v)| {
            let ds = v
                .iter()
                .map(|(k, _)| manifests[*k].0.display().to_string())
                .collect();
            (r, ds)
        })
        .collect();
    let mut problems = Vec::new();
    if !missing.is_empty() {
        let mut shards: Vec<u64> = missing.iter().map(|r| r % count as u64).collect();
        shards.sort_unstable();
        shards.dedup();
        problems.push(format!(
            "robots {} are missing (shards {} of {count})",
            ranges(&missing),
            ranges(&shards)
        ));
    }
    if let Some((r, ds)) = dup.first() {
        let all: Vec<u64> = dup.iter().map(|(r, _)| *r).collect();
        problems.push(format!(
            "robots {} are there more than once (robot {r} in {})",
            ranges(&all),
            ds.join(" and ")
        ));
    }
    if !extra.is_empty() {
        problems.push(format!(
            "robots {} are beyond the run's {robots}",
            ranges(&extra)
        ));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Error::run(
            format!("bench merge ({} directories)", manifests.len()),
            problems.join("; "),
        ))
    }
}

/// The scenario of the shards, read again from the path in their manifest
/// and checked against its content hash.
pub fn scenario(m: &Manifest) -> Result<Scenario> {
    let path = Path::new(&m.scenario_path);
    let mut sc = crate::scenario::load(path).map_err(|e| e.context("the shards' scenario"))?;
    if sc.content_hash != m.identity.scenario_hash {
        return Err(Error::run(
            path.display(),
            "has changed since the shards ran (its content hash, or its robot's, differs from the manifests')",
        ));
    }
    sc.set_select(Select::parse(&m.identity.select)?);
    // `--plans` of the shards' command line (the plan count the robots ran on).
    sc.set_plans(m.identity.plans);
    // The tables name the scenario file as the shards' command line did.
    sc.file = PathBuf::from(&m.scenario_file);
    Ok(sc)
}

/// The run the shards make up: the summary recomputed from every robot's
/// raw rows; wall time is the longest shard's, threads the shards' sum.
pub fn merge(sc: &Scenario, shards: Shards) -> Run {
    let mut ms: Vec<&(PathBuf, Manifest)> = shards.manifests.iter().collect();
    ms.sort_by_key(|(_, m)| m.shard.as_ref().map_or(0, |s| s.index));
    let wall = ms.iter().map(|(_, m)| m.wall_s).fold(0.0, f64::max);
    let threads = ms.iter().map(|(_, m)| m.threads).sum();
    let meta = ShardsMeta {
        count: ms.len(),
        sources: ms
            .iter()
            .map(|(_, m)| m.shard.as_ref().map_or("none".into(), |s| s.source.clone()))
            .collect(),
        dirs: ms.iter().map(|(d, _)| d.display().to_string()).collect(),
        wall_s: ms.iter().map(|(_, m)| m.wall_s).collect(),
        threads: ms.iter().map(|(_, m)| m.threads).collect(),
    };
    Run {
        summary: table::summarise(sc, &shards.robots, wall, threads),
        robots: shards.robots,
        planning: ms[0].1.planning.clone(),
        shards: Some(meta),
    }
}
