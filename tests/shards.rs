//! Shards, merge and resume: a run split into shards (by `--shard` or a
//! Slurm array's environment) and merged, or interrupted and resumed, writes
//! the same outputs as one uninterrupted process, byte for byte (wall time,
//! threads and shard bookkeeping aside); shards that are not one whole run
//! are refused naming the robots and shards.

mod common;
use common::bench;
use std::path::{Path, PathBuf};

fn scara() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/scara.toml")
        .display()
        .to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn run(args: &[&str]) -> String {
    let (ok, out, err) = bench(args);
    assert!(ok, "bench {args:?}: {err}");
    out
}

/// `summary.json` without the wall time and the thread count.
fn summary_rows(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("summary.json"))
        .unwrap()
        .lines()
        .filter(|l| !l.contains("\"wall_s\"") && !l.contains("\"threads\""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The outputs that must be identical to the byte.
fn assert_same_outputs(a: &Path, b: &Path) {
    for f in ["table.csv", "robots.csv", "histogram.txt", "histogram.svg"] {
        let x = std::fs::read(a.join(f)).unwrap();
        let y = std::fs::read(b.join(f)).unwrap();
        assert!(x == y, "{f} differs between {a:?} and {b:?}");
    }
    assert_eq!(summary_rows(a), summary_rows(b), "summary.json rows differ");
    // table.md: all but its last line (wall time and threads).
    let md = |d: &Path| {
        let t = std::fs::read_to_string(d.join("table.md")).unwrap();
        let mut l: Vec<String> = t.lines().map(String::from).collect();
        l.retain(|x| !x.contains("wall time"));
        l
    };
    assert_eq!(md(a), md(b), "table.md differs");
}

#[test]
fn shards_merge_to_the_single_process_run() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scara();
    let full = tmp.path().join("full");
    run(&["run", &sc, "--robots", "7", "--quiet", "--out", s(&full)]);
    // Three shards by flag, on one and two threads.
    let mut dirs = Vec::new();
    for i in 0..3 {
        let d = tmp.path().join(format!("shard{i}"));
        let threads = if i == 1 { "1" } else { "2" };
        let shard = format!("{i}/3");
        let out = run(&[
            "run",
            &sc,
            "--robots",
            "7",
            "--quiet",
            "--threads",
            threads,
            "--shard",
            &shard,
            "--out",
            s(&d),
        ]);
        assert!(out.contains(&format!("shard {i}/3")), "{out}");
        let names: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names.len(),
            2,
            "a shard writes its raw rows and manifest only: {names:?}"
        );
        dirs.push(d);
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["merge"];
    // Given in any order.
    for d in dirs.iter().rev() {
        args.push(s(d));
    }
    args.extend(["--out", s(&merged)]);
    run(&args);
    assert_same_outputs(&full, &merged);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("metadata.json")).unwrap())
            .unwrap();
    assert_eq!(meta["shards"]["count"], 3);
    assert_eq!(meta["shards"]["sources"][0], "--shard");

    // A Slurm array task (not 0-based) is the same shard as its flag.
    let slurm = tmp.path().join("slurm");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(["run", &sc, "--robots", "7", "--quiet", "--out", s(&slurm)])
        .env("SLURM_ARRAY_TASK_ID", "11")
        .env("SLURM_ARRAY_TASK_MIN", "10")
        .env("SLURM_ARRAY_TASK_MAX", "12")
        .env("SLURM_ARRAY_TASK_STEP", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read(slurm.join("robots.jsonl")).unwrap(),
        std::fs::read(dirs[1].join("robots.jsonl")).unwrap()
    );
    let m = std::fs::read_to_string(slurm.join("manifest.json")).unwrap();
    assert!(m.contains("\"source\": \"slurm\""), "{m}");

    // Not one whole run: each a one-line error naming robots and shards.
    let cases: Vec<(Vec<&Path>, &str)> = vec![
        (
            vec![&dirs[0], &dirs[1]],
            "robots 2, 5 are missing (shards 2 of 3)",
        ),
        (
            vec![&dirs[0], &dirs[1], &dirs[2], &dirs[1]],
            "robots 1, 4 are there more than once",
        ),
    ];
    let bad = tmp.path().join("bad");
    for (ds, want) in cases {
        let mut args = vec!["merge"];
        args.extend(ds.iter().map(|d| s(d)));
        args.extend(["--out", s(&bad)]);
        let (ok, _, err) = bench(&args);
        assert!(!ok && err.contains(want), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!bad.exists());
    }
    // A shard of another run (another robot count; another seed likewise).
    let other = tmp.path().join("other");
    run(&[
        "run",
        &sc,
        "--robots",
        "8",
        "--quiet",
        "--shard",
        "2/3",
        "--out",
        s(&other),
    ]);
    let (ok, _, err) = bench(&["merge", s(&dirs[0]), s(&dirs[1]), s(&other)]);
    assert!(!ok && err.contains("robots: 7 ≠ 8"), "{err}");
}

#[test]
fn an_interrupted_run_resumes_without_redoing_finished_robots() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scara();
    let full = tmp.path().join("full");
    run(&["run", &sc, "--robots", "6", "--quiet", "--out", s(&full)]);
    let out = tmp.path().join("out");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        .args([
            "run",
            &sc,
            "--robots",
            "6",
            "--threads",
            "1",
            "--out",
            s(&out),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut done = 0;
    for line in std::io::BufRead::lines(std::io::BufReader::new(stderr)) {
        if line.unwrap().contains("done") {
            done += 1;
            if done == 2 {
                break;
            }
        }
    }
    assert_eq!(done, 2, "the run ended before two robots were done");
    child.kill().unwrap();
    let _ = child.wait();
    assert!(!out.exists(), "an interrupted run wrote outputs");
    let partial = tmp.path().join("out.partial");
    let kept = std::fs::read_dir(&partial)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("robot-")
        })
        .count();
    assert!(kept >= 2, "{kept} robots kept");
    // Another robot count is another run: refused, naming what differs.
    let (ok, _, err) = bench(&[
        "run",
        &sc,
        "--robots",
        "5",
        "--resume",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert!(!ok && err.contains("robots: 6 ≠ 5"), "{err}");
    let (ok, _, err) = bench(&["run", &sc, "--robots", "6", "--resume", "--out", s(&out)]);
    assert!(ok, "{err}");
    assert!(err.contains("already finished"), "{err}");
    // Only the robots that were not finished ran again.
    let reran = err.lines().filter(|l| l.contains("done")).count();
    assert_eq!(reran, 6 - kept, "{err}");
    assert_same_outputs(&full, &out);
    assert!(
        !partial.exists(),
        "the progress is removed once the outputs are in place"
    );
}

#[test]
fn check_flags_a_moved_cell_and_update_rewrites_the_baseline() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    run(&[
        "run",
        &scara(),
        "--robots",
        "3",
        "--quiet",
        "--out",
        s(&out),
    ]);
    let base = tmp.path().join("baseline.json");
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = v["rows"][2]["mean_mm"].as_f64().unwrap();
    v["rows"][2]["mean_mm"] = serde_json::json!(m * (1.0 + 1e-6));
    std::fs::write(&base, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let (ok, table, _) = bench(&["check", s(&out), "--baseline", s(&base)]);
    assert!(
        !ok,
        "a cell moved by 1e-6 of the same sample passed:\n{table}"
    );
    let moved: Vec<&str> = table.lines().filter(|l| l.contains("**moved**")).collect();
    assert_eq!(moved.len(), 1, "{table}");
    assert!(moved[0].starts_with("| 00011 | mean_mm |"), "{table}");
    let (ok, json, _) = bench(&["check", s(&out), "--baseline", s(&base), "--json"]);
    assert!(!ok);
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(j["regressions"], 1);
    let (ok, _, err) = bench(&["check", s(&out), "--baseline", s(&base), "--update"]);
    assert!(ok, "{err}");
    assert_eq!(std::fs::read_to_string(&base).unwrap(), text);
    let (ok, _, err) = bench(&["check", s(&out), "--baseline", s(&base)]);
    assert!(ok, "{err}");
    let (ok, _, err) = bench(&[
        "check",
        s(&out),
        "--baseline",
        s(&tmp.path().join("none.json")),
    ]);
    assert!(!ok && err.contains("none.json"), "{err}");
}
