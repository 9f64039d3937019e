//! The progress of a run, kept so that an interrupted run (or shard) can
//! resume: `<out>.partial/` beside the output directory holds what the run
//! is (`identity.json`: [`Identity`] and shard), its planned poses
//! (`plans.json`, every plan of the run) and one file per finished robot (`robot-<index>.json`),
//! each written to a temporary name and renamed, so a file there is whole.
//! A robot that was half done has no file and is redone. The directory is
//! removed when the run's outputs are in place.

use crate::bench::raw::{Identity, ranges};
use crate::bench::robot::RobotResult;
use crate::bench::shard::Shard;
use crate::error::{Error, Result};
use crate::io::output_set::write_file;
use crate::plan::sets::PoseSets;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `identity.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Key {
    identity: Identity,
    shard: Option<Shard>,
}

/// The progress directory of one run.
pub struct Progress {
    dir: PathBuf,
}

/// What an opened progress directory already holds.
pub struct Resumed {
    /// Finished robots, in robot order.
    pub robots: Vec<RobotResult>,
    /// The planned poses (one entry per plan), if the run got that far.
    pub plan: Option<Vec<PoseSets>>,
}

/// The progress directory of output directory `out`: `<out>.partial`.
pub fn dir_for(out: &Path) -> PathBuf {
    let mut name = out
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_else(|| "run".into());
    name.push(".partial");
    out.with_file_name(name)
}

fn io(p: &Path, e: std::io::Error) -> Error {
    Error::io(p.display().to_string(), e)
}

impl Progress {
    /// Opens the progress of a run into `out`. With `resume`, an existing
    /// progress directory must be of the same run (same identity and shard,
    /// else an error naming what differs) and its finished robots and plan
    /// are returned; without, an earlier one is discarded (`discarded` says
    /// how many finished robots that threw away).
    pub fn open(
        out: &Path,
        identity: &Identity,
        shard: Option<&Shard>,
        resume: bool,
    ) -> Result<(Progress, Resumed, usize)> {
        let dir = dir_for(out);
        let key = Key {
            identity: identity.clone(),
            shard: shard.cloned(),
        };
        let kpath = dir.join("identity.json");
        let mut discarded = 0;
        if dir.exists() {
            if resume {
                let p = Progress { dir: dir.clone() };
                let resumed = p.check_and_load(&kpath, &key)?;
                return Ok((p, resumed, 0));
            }
            discarded = finished_files(&dir)?.len();
            std::fs::remove_dir_all(&dir).map_err(|e| io(&dir, e))?;
        }
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
        write_file(&kpath, &crate::helpers::json(&key)?)?;
        let resumed = Resumed {
            robots: Vec::new(),
            plan: None,
        };
        Ok((Progress { dir }, resumed, discarded))
    }

    fn check_and_load(&self, kpath: &Path, key: &Key) -> Result<Resumed> {
        let text = std::fs::read_to_string(kpath).map_err(|e| io(kpath, e))?;
        let old: Key = serde_json::from_str(&text)
            .map_err(|e| Error::run(kpath.display(), format!("cannot resume: {e}")))?;
        let mut diff = old.identity.differences(&key.identity);
        if old.shard != key.shard {
            let s = |s: &Option<Shard>| {
                s.as_ref()
                    .map_or("none".into(), |s| format!("{}/{}", s.index, s.count))
            };
            diff.push(format!("shard: {} ≠ {}", s(&old.shard), s(&key.shard)));
        }
        if !diff.is_empty() {
            return Err(Error::run(
                self.dir.display(),
                format!(
                    "cannot resume: the interrupted run differs ({}); run without --resume to start over",
                    diff.join("; ")
                ),
            ));
        }
        let mut robots = Vec::new();
        for path in finished_files(&self.dir)? {
            let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
            let r: RobotResult = serde_json::from_str(&text)
                .map_err(|e| Error::run(path.display(), format!("cannot resume from it: {e}")))?;
            robots.push(r);
        }
        robots.sort_by_key(|r| r.index);
        let ppath = self.dir.join("plans.json");
        let plan =
            if ppath.exists() {
                let text = std::fs::read_to_string(&ppath).map_err(|e| io(&ppath, e))?;
                Some(serde_json::from_str(&text).map_err(|e| {
                    Error::run(ppath.display(), format!("cannot resume from it: {e}"))
                })?)
            } else {
                None
            };
        Ok(Resumed { robots, plan })
    }

    /// Keeps the planned poses (every plan of the run, in plan order).
    pub fn save_plan(&self, plans: &[PoseSets]) -> Result<()> {
        write_file(&self.dir.join("plans.json"), &crate::helpers::json(&plans)?)
    }

    /// Keeps a finished robot.
    pub fn save(&self, r: &RobotResult) -> Result<()> {
        let path = self.dir.join(format!("robot-{}.json", r.index));
        write_file(&path, &crate::bench::raw::line(r)?)
    }

    /// Removes the progress directory (the outputs are in place, or nothing
    /// was finished).
    pub fn finish(self) -> Result<()> {
        std::fs::remove_dir_all(&self.dir).map_err(|e| io(&self.dir, e))
    }

    /// Removes the progress directory, finished robots and all (a run
    /// cancelled by its caller leaves nothing behind).
    pub fn discard(self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }

    /// Removes the progress directory if no robot was finished (a run that
    /// failed before, e.g. in planning, leaves nothing behind).
    pub fn abandon(self) {
        if finished_files(&self.dir).is_ok_and(|f| f.is_empty()) {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// The `robot-<index>.json` files of a progress directory.
fn finished_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let e = e.map_err(|e| io(dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let is_robot = name
            .strip_prefix("robot-")
            .and_then(|n| n.strip_suffix(".json"))
            .is_some_and(|n| n.parse::<u64>().is_ok());
        if is_robot {
            out.push(e.path());
        }
    }
    Ok(out)
}

/// The robots of `owned` not among `done`, in order, and a line saying how
/// many were resumed.
pub fn remaining(owned: &[u64], done: &[RobotResult]) -> (Vec<u64>, Option<String>) {
    let have: std::collections::BTreeSet<u64> = done.iter().map(|r| r.index).collect();
    let todo: Vec<u64> = owned
        .iter()
        .copied()
        .filter(|r| !have.contains(r))
        .collect();
    let note = (!have.is_empty()).then(|| {
        let v: Vec<u64> = have.iter().copied().collect();
        format!(
            "resuming: robots {} already finished, {} to run",
            ranges(&v),
            todo.len()
        )
    });
    (todo, note)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_progress_directory_is_beside_the_output() {
        assert_eq!(
            dir_for(Path::new("results/six_axis")),
            PathBuf::from("results/six_axis.partial")
        );
        assert_eq!(dir_for(Path::new("out")), PathBuf::from("out.partial"));
    }
}
