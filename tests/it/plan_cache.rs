//! The plan cache (`src/plan/cache.rs`) through the CLI: a second run of the
//! same scenario reads the selection instead of recomputing it and writes
//! the same outputs; a damaged entry is reported and recomputed; the
//! opt-out flag leaves no entry; without the cache the outputs are the same.

use crate::common;
use common::{assert_same_outputs, s};
use std::path::Path;

/// Runs SCARA with 2 robots into `out` with the plan cache in `cache` (or
/// `off`) and the `extra` arguments; requires success and returns stderr.
fn run(cache: &str, out: &Path, extra: &[&str]) -> String {
    let sc = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/scara.toml");
    let out = common::command()
        .env("CALBENCH_PLAN_CACHE", cache)
        .args(["run", sc, "--robots", "2", "--quiet", "--out", s(out)])
        .args(if extra.contains(&"--plans") {
            &[][..]
        } else {
            &["--plans", "1"][..]
        })
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "bench: {err}");
    err
}

/// The cache's entries.
fn entries(dir: &Path) -> Vec<std::path::PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<_> = rd.map(|e| e.unwrap().path()).collect();
    v.sort();
    v
}

#[test]
fn a_cached_selection_is_read_back_and_changes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let out = |k: &str| tmp.path().join(k);
    run(s(&cache), &out("first"), &[]);
    let e = entries(&cache);
    assert_eq!(e.len(), 1, "one selection cached: {e:?}");
    // Two plans: one entry per planning seed, plan 0's the same as before.
    let two = tmp.path().join("cache2");
    run(s(&two), &out("two"), &["--plans", "2"]);
    let e2 = entries(&two);
    assert_eq!(e2.len(), 2, "one selection per plan: {e2:?}");
    assert!(e2.iter().any(|p| p.file_name() == e[0].file_name()));
    let written = std::fs::read(&e[0]).unwrap();
    let stamp = std::fs::metadata(&e[0]).unwrap().modified().unwrap();
    // The second run reads the entry: not rewritten, same outputs.
    let err = run(s(&cache), &out("second"), &[]);
    assert!(!err.contains("warning"), "{err}");
    assert_eq!(std::fs::metadata(&e[0]).unwrap().modified().unwrap(), stamp);
    assert_same_outputs(&out("first"), &out("second"));
    // Without the cache: the same outputs again (the cache changes nothing).
    run("off", &out("fresh"), &[]);
    assert_same_outputs(&out("first"), &out("fresh"));
    // A damaged entry: a warning naming it, the selection recomputed and
    // stored again, the same outputs.
    std::fs::write(&e[0], "{\"key\": 1").unwrap();
    let err = run(s(&cache), &out("damaged"), &[]);
    assert!(
        err.contains("warning: plan cache") && err.contains(s(&e[0])) && err.contains("unreadable"),
        "{err}"
    );
    assert_eq!(std::fs::read(&e[0]).unwrap(), written);
    assert_same_outputs(&out("first"), &out("damaged"));
    // An entry of another selection under this key (edited by hand): refused.
    let mut v: serde_json::Value = serde_json::from_slice(&written).unwrap();
    v["chosen"][0] = v["chosen"][1].clone();
    std::fs::write(&e[0], v.to_string()).unwrap();
    let err = run(s(&cache), &out("edited"), &[]);
    assert!(err.contains("repeated"), "{err}");
    assert_same_outputs(&out("first"), &out("edited"));
    // Edited to other valid indices (a pool index not chosen): its checksum
    // tells, the selection is recomputed, the outputs stay.
    let mut v: serde_json::Value = serde_json::from_slice(&written).unwrap();
    let pool = v["pool"].as_u64().unwrap();
    let chosen: Vec<u64> = v["chosen"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .collect();
    let free = (0..pool).find(|i| !chosen.contains(i)).unwrap();
    v["chosen"][0] = serde_json::json!(free);
    std::fs::write(&e[0], v.to_string()).unwrap();
    let err = run(s(&cache), &out("valid_edit"), &[]);
    assert!(err.contains("checksum"), "{err}");
    assert_same_outputs(&out("first"), &out("valid_edit"));
    // The opt-out flag writes nothing.
    let other = tmp.path().join("other");
    run(s(&other), &out("flag"), &["--no-plan-cache"]);
    assert!(entries(&other).is_empty());
}
