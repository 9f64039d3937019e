//! The committed results are what the code computes (issue 25 item 7): every
//! committed `metadata.json` names a clean commit, and the cheap ones — the
//! SCARA variants' tables, the SCARA noise campaign, the SCARA study's
//! tables — equal a fresh run byte for byte. (`bench.rs` checks the six_axis
//! and SCARA tables against theirs; `tools/regenerate_results.sh` rebuilds
//! them all.)

use crate::common::{root, run_ok as run, s};
use std::path::Path;

/// Every `metadata.json` under `dir`.
fn metadata(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            metadata(&p, out);
        } else if p.file_name().is_some_and(|n| n == "metadata.json") {
            out.push(p);
        }
    }
}

#[test]
fn committed_results_name_a_clean_commit() {
    let mut files = Vec::new();
    metadata(&root().join("results"), &mut files);
    assert!(files.len() >= 20, "{} metadata.json files", files.len());
    for f in files {
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        let c = m["git_commit"].as_str().unwrap_or("");
        assert!(
            c.len() >= 40 && !c.ends_with("-dirty"),
            "{}: git_commit {c:?} (tools/regenerate_results.sh rebuilds it from a clean tree)",
            f.display()
        );
    }
}

fn same_file(committed: &Path, fresh: &Path) {
    let a = std::fs::read_to_string(committed).unwrap();
    let b = std::fs::read_to_string(fresh).unwrap();
    assert!(
        a == b,
        "{} differs from a fresh run ({}): run tools/regenerate_results.sh",
        committed.display(),
        fresh.display()
    );
}

#[test]
fn committed_scara_variants_equal_a_fresh_run() {
    let tmp = tempfile::tempdir().unwrap();
    let r = root();
    for name in ["scara_approach", "scara_no_lost_motion"] {
        let out = tmp.path().join(name);
        let sc = r.join(format!("scenarios/{name}.toml"));
        run(&["run", s(&sc), "--quiet", "--out", s(&out)]);
        for f in ["table.csv", "robots.csv"] {
            same_file(&r.join(format!("results/{name}/{f}")), &out.join(f));
        }
    }
    let out = tmp.path().join("noise_scara");
    let c = r.join("scenarios/campaigns/noise_scara.toml");
    run(&["run", s(&c), "--quiet", "--out", s(&out)]);
    same_file(
        &r.join("results/noise_scara/campaign.csv"),
        &out.join("campaign.csv"),
    );
}

#[test]
fn committed_scara_study_tables_equal_a_fresh_study() {
    let tmp = tempfile::tempdir().unwrap();
    let r = root();
    let out = tmp.path().join("study");
    let sc = r.join("scenarios/scara.toml");
    run(&["study", s(&sc), "--quiet", "--out", s(&out)]);
    for f in calbench::report::study_files::OUTPUTS
        .iter()
        .filter(|f| f.ends_with(".csv"))
    {
        same_file(&r.join(format!("results/scara/study/{f}")), &out.join(f));
    }
}
