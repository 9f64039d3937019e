//! The cache of pose selections: a D-optimal selection of the same scenario
//! (same content hash: scenario text and nominal robot), count and binary is
//! read back instead of recomputed, so `bench study`, repeated runs, resumed
//! runs and the shards of a cluster run do not redo it.
//!
//! Off unless a program enables it ([`enable`]); the `bench` CLI does, in
//! `$CALBENCH_PLAN_CACHE` if set (`off` disables it), else
//! `$XDG_CACHE_HOME/calbench/plans`, else `~/.cache/calbench/plans`
//! (`--no-plan-cache` disables it for one command). An entry is
//! `<key>.json`, the key a SHA-256 of the scenario's content hash, the
//! planning seed (one per plan of a run), the selection, the count, and the path, size and modification time of the
//! running binary (a rebuilt binary never reads an older one's plans).
//! Entries are written to a temporary name and renamed; an unreadable or
//! mismatching entry, or one whose content no longer matches its SHA-256
//! checksum (edited to other valid indices), is reported on stderr and
//! recomputed.

use crate::error::Result;
use crate::plan::spec::PlanSpec;
use crate::scenario::PoseSelection;
use std::path::{Path, PathBuf};
use std::sync::RwLock;

/// The directory of the process's cache, `None` while it is off.
static DIR: RwLock<Option<PathBuf>> = RwLock::new(None);

/// Format of an entry; part of the key.
const FORMAT: &str = "calbench plan cache 2";

/// Turns the cache on in `dir` (created when first written), or off.
pub fn enable(dir: Option<PathBuf>) {
    *DIR.write().unwrap_or_else(|e| e.into_inner()) = dir;
}

/// Turns the cache on where the process environment says
/// ([`dir_from_env`]), or off (`--no-plan-cache`, `plan_cache=False`).
pub fn enable_from_env(on: bool) {
    enable(if on {
        dir_from_env(|k| std::env::var(k).ok())
    } else {
        None
    });
}

/// The cache directory a program should use from its environment (see the
/// module documentation): `None` when `CALBENCH_PLAN_CACHE` is `off` (or
/// `0`, `false`, empty) or no cache home is known.
pub fn dir_from_env(var: impl Fn(&str) -> Option<String>) -> Option<PathBuf> {
    match var("CALBENCH_PLAN_CACHE") {
        Some(v) if matches!(v.trim(), "off" | "0" | "false" | "") => None,
        Some(v) => Some(PathBuf::from(v)),
        None => var("XDG_CACHE_HOME")
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
            .or_else(|| var("HOME").map(|h| Path::new(&h).join(".cache")))
            .map(|d| d.join("calbench").join("plans")),
    }
}

/// The current cache directory, if the cache is on.
pub fn dir() -> Option<PathBuf> {
    DIR.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// An entry: the selected pool indices of one scenario, selection and
/// count, with the SHA-256 of its content ([`checksum`]).
#[derive(serde::Serialize, serde::Deserialize)]
struct Entry {
    key: String,
    scenario: String,
    count: usize,
    pool: usize,
    chosen: Vec<usize>,
    checksum: String,
}

/// SHA-256 of an entry's key, count, pool and chosen indices: an entry
/// edited to other valid indices no longer matches it.
fn checksum(key: &str, count: usize, pool: usize, chosen: &[usize]) -> String {
    let idx: Vec<String> = chosen.iter().map(|c| c.to_string()).collect();
    crate::scenario::sha256_hex(&[
        key.as_bytes(),
        count.to_string().as_bytes(),
        pool.to_string().as_bytes(),
        idx.join(",").as_bytes(),
    ])
}

/// The running binary's identity (path, size, modification time), if it
/// can be read.
fn binary() -> Option<String> {
    let exe = std::env::current_exe().ok()?;
    let meta = std::fs::metadata(&exe).ok()?;
    let t = meta
        .modified()
        .ok()?
        .duration_since(std::time::UNIX_EPOCH)
        .ok()?;
    Some(format!(
        "{}\0{}\0{}",
        exe.display(),
        meta.len(),
        t.as_nanos()
    ))
}

/// The key of a selection of `count` poses of `sc`.
fn key(sc: &PlanSpec, selection: PoseSelection, count: usize, bin: &str) -> String {
    crate::scenario::sha256_hex(&[
        FORMAT.as_bytes(),
        env!("CARGO_PKG_VERSION").as_bytes(),
        bin.as_bytes(),
        sc.content_hash.as_bytes(),
        sc.poses.seed.to_string().as_bytes(),
        format!("{selection:?}").as_bytes(),
        count.to_string().as_bytes(),
    ])
}

/// The selection of `count` of `pool` candidates from the cache, or
/// computed by `compute` and stored (`sets::select` sends the D-optimal
/// selections here; a random one is the first candidates, nothing to keep). A cache that cannot be read or
/// written is reported on stderr and bypassed: the cache never changes a
/// result, only whether it is recomputed.
pub fn selection(
    sc: &PlanSpec,
    selection: PoseSelection,
    count: usize,
    pool: usize,
    compute: impl FnOnce() -> Result<Vec<usize>>,
) -> Result<Vec<usize>> {
    let (Some(dir), Some(bin)) = (dir(), binary()) else {
        return compute();
    };
    let key = key(sc, selection, count, &bin);
    let path = dir.join(format!("{key}.json"));
    if path.exists() {
        match read(&path, &key, count, pool) {
            Ok(chosen) => return Ok(chosen),
            Err(why) => eprintln!(
                "warning: plan cache {}: {why}; selecting again",
                path.display()
            ),
        }
    }
    let chosen = compute()?;
    let entry = Entry {
        checksum: checksum(&key, count, pool, &chosen),
        key,
        scenario: sc.name.to_string(),
        count,
        pool,
        chosen,
    };
    if let Err(why) = write(&dir, &path, &entry) {
        eprintln!(
            "warning: plan cache {}: cannot write it ({why})",
            path.display()
        );
    }
    Ok(entry.chosen)
}

/// An entry read back and checked against what it must be.
fn read(
    path: &Path,
    key: &str,
    count: usize,
    pool: usize,
) -> std::result::Result<Vec<usize>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let e: Entry = serde_json::from_str(&text).map_err(|e| format!("unreadable ({e})"))?;
    if e.key != key || e.count != count || e.pool != pool || e.chosen.len() != count {
        return Err("it is not this selection's entry".into());
    }
    let mut seen = vec![false; pool];
    for &c in &e.chosen {
        if c >= pool || seen[c] {
            return Err(format!("pose index {c} is out of range or repeated"));
        }
        seen[c] = true;
    }
    if e.checksum != checksum(&e.key, e.count, e.pool, &e.chosen) {
        return Err("its checksum does not match its content (edited or damaged)".into());
    }
    Ok(e.chosen)
}

/// Writes an entry to a temporary name and renames it into place.
fn write(dir: &Path, path: &Path, e: &Entry) -> std::result::Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let text = serde_json::to_string(e).map_err(|e| e.to_string())?;
    let tmp = dir.join(format!(".{}.{}.tmp", e.key, std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| e.to_string())?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        e.to_string()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_directory_comes_from_the_environment() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(dir_from_env(env(&[("CALBENCH_PLAN_CACHE", "off")])), None);
        assert_eq!(dir_from_env(env(&[("CALBENCH_PLAN_CACHE", "0")])), None);
        assert_eq!(
            dir_from_env(env(&[("CALBENCH_PLAN_CACHE", "/x"), ("HOME", "/h")])),
            Some(PathBuf::from("/x"))
        );
        assert_eq!(
            dir_from_env(env(&[("XDG_CACHE_HOME", "/c"), ("HOME", "/h")])),
            Some(PathBuf::from("/c/calbench/plans"))
        );
        assert_eq!(
            dir_from_env(env(&[("HOME", "/h")])),
            Some(PathBuf::from("/h/.cache/calbench/plans"))
        );
        assert_eq!(dir_from_env(env(&[])), None);
    }

    #[test]
    fn an_entry_is_checked_before_it_is_used() {
        let dir = std::env::temp_dir().join(format!("calbench-plan-cache-{}", std::process::id()));
        let path = dir.join("k.json");
        let e = Entry {
            key: "k".into(),
            scenario: "s".into(),
            count: 3,
            pool: 5,
            chosen: vec![4, 0, 2],
            checksum: checksum("k", 3, 5, &[4, 0, 2]),
        };
        write(&dir, &path, &e).unwrap();
        assert_eq!(read(&path, "k", 3, 5).unwrap(), vec![4, 0, 2]);
        assert!(read(&path, "other", 3, 5).is_err());
        assert!(read(&path, "k", 3, 4).is_err());
        // Edited to other valid indices: the checksum tells.
        let edited = Entry {
            chosen: vec![1, 0, 2],
            checksum: e.checksum.clone(),
            key: e.key.clone(),
            scenario: e.scenario.clone(),
            ..e
        };
        write(&dir, &path, &edited).unwrap();
        assert!(read(&path, "k", 3, 5).unwrap_err().contains("checksum"));
        let bad = Entry {
            chosen: vec![4, 4, 2],
            checksum: checksum("k", 3, 5, &[4, 4, 2]),
            ..edited
        };
        write(&dir, &path, &bad).unwrap();
        assert!(read(&path, "k", 3, 5).unwrap_err().contains("repeated"));
        std::fs::write(&path, "{").unwrap();
        assert!(read(&path, "k", 3, 5).unwrap_err().contains("unreadable"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
