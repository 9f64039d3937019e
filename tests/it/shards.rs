//! Shards, merge and resume: a run split into shards (by `--shard` or a
//! Slurm array's environment) and merged, or interrupted and resumed, writes
//! the same outputs as one uninterrupted process, byte for byte (wall time,
//! threads and shard bookkeeping aside); shards that are not one whole run
//! are refused naming the robots and shards.

use crate::common;
use common::{assert_same_outputs, bench, kill_after_robots, run_ok as run, s};
use std::path::{Path, PathBuf};

fn scara() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/scara.toml")
        .display()
        .to_string()
}

fn bundled(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("scenarios/{name}.toml"))
        .display()
        .to_string()
}

/// The bundled scenario `name` with one line edited, its robot path made
/// absolute, written into `dir`.
fn edited(dir: &Path, name: &str, from: &str, to: &str) -> String {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join(format!("scenarios/{name}.toml")))
        .unwrap()
        .replace(
            &format!("robot = \"robots/{name}.toml\""),
            &format!(
                "robot = \"{}\"",
                root.join(format!("scenarios/robots/{name}.toml")).display()
            ),
        );
    assert!(text.contains(from), "{from}");
    let p = dir.join(format!("{name}_{}.toml", to.len()));
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p.display().to_string()
}

/// Shards 0/4 … 3/4 of `sc` (8 robots) in `dir`, the shard of index 1 on
/// one thread, the others on two.
fn shards(sc: &str, dir: &Path) -> Vec<PathBuf> {
    (0..4)
        .map(|i| {
            let d = dir.join(format!("shard{i}"));
            let threads = if i == 1 { "1" } else { "2" };
            let shard = format!("{i}/4");
            let out = run(&[
                "run",
                sc,
                "--robots",
                "8",
                "--quiet",
                "--threads",
                threads,
                "--shard",
                &shard,
                "--out",
                s(&d),
            ]);
            assert!(out.contains(&format!("shard {i}/4")), "{out}");
            let mut names: Vec<String> = std::fs::read_dir(&d)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            assert_eq!(
                names,
                ["manifest.json", "robots.jsonl"],
                "a shard writes its raw rows and manifest only"
            );
            d
        })
        .collect()
}

#[test]
fn shards_merge_to_the_single_process_run() {
    for name in ["scara", "six_axis"] {
        let tmp = tempfile::tempdir().unwrap();
        let sc = bundled(name);
        let full = tmp.path().join("full");
        run(&["run", &sc, "--robots", "8", "--quiet", "--out", s(&full)]);
        let dirs = shards(&sc, tmp.path());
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
        assert_eq!(meta["shards"]["count"], 4, "{name}");
        assert_eq!(meta["shards"]["sources"][0], "--shard");
    }
}

/// A campaign (2 cells, robots spread over 2 pose plans) run as 2 shards
/// and merged from the shard roots: every cell and the campaign table as
/// the single-process campaign writes them.
#[test]
fn campaign_shards_merge_to_the_single_process_campaign() {
    let tmp = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let camp = tmp.path().join("camp.toml");
    std::fs::write(
        &camp,
        format!(
            "name = \"c\"\nbase = \"{}\"\n[grid]\n\"measurement.sigma_arcsec\" = [0.5, 2.0]\n",
            root.join("scenarios/scara.toml").display()
        ),
    )
    .unwrap();
    let args = |out: &Path, shard: Option<&str>| {
        let mut a = vec![
            "run".to_string(),
            s(&camp).to_string(),
            "--robots".into(),
            "3".into(),
            "--plans".into(),
            "2".into(),
            "--quiet".into(),
            "--out".into(),
            s(out).to_string(),
        ];
        if let Some(x) = shard {
            a.extend(["--shard".into(), x.into()]);
        }
        a
    };
    // The single-process campaign is run where the merge will write, then
    // moved aside: the tables name the cells' scenario files by path.
    let merged = tmp.path().join("w2").join("merged");
    run(&args(&merged, None)
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    let full = tmp.path().join("full");
    std::fs::rename(&merged, &full).unwrap();
    let roots: Vec<PathBuf> = (0..2)
        .map(|i| tmp.path().join("w2").join(format!("shard-{i}")))
        .collect();
    for (i, r) in roots.iter().enumerate() {
        let a = args(r, Some(&format!("{i}/2")));
        run(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(r.join("campaign-shard.json").is_file());
    }
    run(&["merge", s(&roots[1]), s(&roots[0]), "--out", s(&merged)]);
    for f in ["campaign.csv", "campaign.svg", "campaign.md"] {
        assert!(
            std::fs::read(full.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
            "{f} differs"
        );
    }
    let cells: Vec<_> = std::fs::read_dir(&full)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(cells.len(), 2);
    for c in cells {
        assert_same_outputs(&full.join(&c), &merged.join(&c));
        assert!(
            std::fs::read(full.join(&c).join("scenario.toml")).unwrap()
                == std::fs::read(merged.join(&c).join("scenario.toml")).unwrap()
        );
    }
    // A root without one of the cells is named.
    let cell0 = std::fs::read_dir(&roots[1])
        .unwrap()
        .filter_map(|e| e.ok())
        .find(|e| e.path().is_dir())
        .unwrap()
        .path();
    std::fs::remove_dir_all(&cell0).unwrap();
    let (ok, _, err) = bench(&[
        "merge",
        s(&roots[0]),
        s(&roots[1]),
        "--out",
        s(&tmp.path().join("m2")),
    ]);
    assert!(!ok && err.contains("shard-1"), "{err}");
}

#[test]
fn a_slurm_array_task_is_the_shard_of_its_index() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scara();
    let by_flag = tmp.path().join("flag");
    run(&[
        "run",
        &sc,
        "--robots",
        "7",
        "--quiet",
        "--shard",
        "1/3",
        "--out",
        s(&by_flag),
    ]);
    // A Slurm array need not start at 0: task 11 of 10-12 is shard 1 of 3.
    let slurm = tmp.path().join("slurm");
    let out = common::command()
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
        std::fs::read(by_flag.join("robots.jsonl")).unwrap()
    );
    let m = std::fs::read_to_string(slurm.join("manifest.json")).unwrap();
    assert!(m.contains("\"source\": \"slurm\""), "{m}");
    assert!(m.contains("\"shard_robots\": [\n    1,\n    4\n  ]"), "{m}");
}

#[test]
fn shards_that_are_not_one_whole_run_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scara();
    let dirs = shards(&sc, tmp.path());
    // Shard 3 of another version of the scenario, and of another seed.
    let other = |what: &str, from: &str, to: &str| {
        let f = edited(tmp.path(), "scara", from, to);
        let d = tmp.path().join(what);
        run(&[
            "run",
            &f,
            "--robots",
            "8",
            "--quiet",
            "--shard",
            "3/4",
            "--out",
            s(&d),
        ]);
        d
    };
    let version = other("version", "sigma_arcsec = 0.5", "sigma_arcsec = 0.6");
    let seed = other("seed", "seed = 1991", "seed = 5");
    let cases: Vec<(Vec<&Path>, &str)> = vec![
        (
            vec![&dirs[0], &dirs[1], &dirs[2]],
            "robots 3, 7 are missing (shards 3 of 4)",
        ),
        (
            vec![&dirs[0], &dirs[1], &dirs[2], &dirs[3], &dirs[1]],
            "robots 1, 5 are there more than once",
        ),
        (
            vec![&dirs[0], &dirs[1], &dirs[2], &version],
            "scenario_hash",
        ),
        (vec![&dirs[0], &dirs[1], &dirs[2], &seed], "seed: 1991 ≠ 5"),
    ];
    let bad = tmp.path().join("bad");
    for (ds, want) in cases {
        let mut args = vec!["merge"];
        args.extend(ds.iter().map(|d| s(d)));
        args.extend(["--out", s(&bad)]);
        let (ok, _, err) = bench(&args);
        assert!(!ok && err.contains(want), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!bad.exists(), "merge wrote outputs: {err}");
    }
    for (d, what) in [(&version, "version"), (&seed, "seed")] {
        let (_, _, err) = bench(&["merge", s(&dirs[0]), s(&dirs[1]), s(&dirs[2]), s(d)]);
        assert!(err.contains(&format!("{}", d.display())), "{what}: {err}");
    }
    // A shard's rows edited after the run (still valid JSON: one value
    // × 1.5) are refused, naming the shard; the untouched shards merge.
    let rows = dirs[2].join("robots.jsonl");
    let text = std::fs::read_to_string(&rows).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut v: serde_json::Value = serde_json::from_str(&lines[0]).unwrap();
    let x = v["rows"][1]["norms_mm"][0].as_f64().unwrap();
    v["rows"][1]["norms_mm"][0] = serde_json::json!(1.5 * x);
    lines[0] = serde_json::to_string(&v).unwrap();
    std::fs::write(&rows, lines.join("\n") + "\n").unwrap();
    let (ok, _, err) = bench(&[
        "merge",
        s(&dirs[0]),
        s(&dirs[1]),
        s(&dirs[2]),
        s(&dirs[3]),
        "--out",
        s(&bad),
    ]);
    assert!(
        !ok && err.contains("was changed after the shard ran"),
        "{err}"
    );
    assert!(err.contains(&dirs[2].display().to_string()), "{err}");
    assert!(!bad.exists());
    std::fs::write(&rows, text).unwrap();
    let (ok, _, err) = bench(&[
        "merge",
        s(&dirs[0]),
        s(&dirs[1]),
        s(&dirs[2]),
        s(&dirs[3]),
        "--out",
        s(&bad),
    ]);
    assert!(ok, "{err}");
}

#[test]
fn an_interrupted_run_resumes_without_redoing_finished_robots() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scara();
    let full = tmp.path().join("full");
    run(&["run", &sc, "--robots", "6", "--quiet", "--out", s(&full)]);
    let out = tmp.path().join("out");
    kill_after_robots(
        &[
            "run",
            &sc,
            "--robots",
            "6",
            "--threads",
            "1",
            "--out",
            s(&out),
        ],
        2,
    );
    assert!(!out.exists(), "an interrupted run wrote outputs");
    let partial = tmp.path().join("out.partial");
    let finished: Vec<u64> = std::fs::read_dir(&partial)
        .unwrap()
        .filter_map(|e| {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            n.strip_prefix("robot-")?
                .strip_suffix(".json")?
                .parse()
                .ok()
        })
        .collect();
    assert!(
        finished.len() >= 2 && finished.len() < 6,
        "{finished:?} kept"
    );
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
    // Exactly the robots that were not finished ran again.
    let mut reran: Vec<u64> = err
        .lines()
        .filter_map(|l| {
            l.strip_prefix("scara: robot ")?
                .strip_suffix(" done")?
                .parse()
                .ok()
        })
        .collect();
    reran.sort_unstable();
    let unfinished: Vec<u64> = (0..6).filter(|r| !finished.contains(r)).collect();
    assert_eq!(reran, unfinished, "{err}");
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
    // A baseline whose final mean is 20 % lower: that cell is named.
    let lower = tmp.path().join("lower.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let code = v["compensation"]["code"].as_str().unwrap().to_string();
    let rows = v["rows"].as_array_mut().unwrap();
    let row = rows
        .iter_mut()
        .find(|r| r["code"] == code.as_str())
        .unwrap();
    let m = row["mean_mm"].as_f64().unwrap();
    row["mean_mm"] = serde_json::json!(0.8 * m);
    std::fs::write(&lower, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let (ok, table, _) = bench(&["check", s(&out), "--baseline", s(&lower)]);
    assert!(!ok);
    let moved: Vec<&str> = table.lines().filter(|l| l.contains("**moved**")).collect();
    assert_eq!(moved.len(), 1, "{table}");
    assert!(
        moved[0].starts_with(&format!("| {code} | mean_mm |")),
        "{table}"
    );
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
    // Exit codes: 1 a regression, 2 an error (a missing file, another
    // scenario unless allowed).
    let code = |args: &[&str]| common::command().args(args).output().unwrap().status.code();
    assert_eq!(code(&["check", s(&out), "--baseline", s(&lower)]), Some(1));
    assert_eq!(
        code(&[
            "check",
            s(&out),
            "--baseline",
            s(&tmp.path().join("none.json"))
        ]),
        Some(2)
    );
    let other = tmp.path().join("other.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["scenario"] = serde_json::json!("another");
    std::fs::write(&other, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let (ok, _, err) = bench(&["check", s(&out), "--baseline", s(&other)]);
    assert!(!ok && err.contains("another scenario"), "{err}");
    assert_eq!(code(&["check", s(&out), "--baseline", s(&other)]), Some(2));
    assert_eq!(
        code(&[
            "check",
            s(&out),
            "--baseline",
            s(&other),
            "--allow-other-scenario"
        ]),
        Some(0)
    );
    // Another design (a setting other than seeds and counts changed) is
    // another scenario; other seeds are another sample, tested cell by cell
    // with p-values in --json.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["design_hash"] = serde_json::json!("0".repeat(64));
    std::fs::write(&other, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let (ok, _, err) = bench(&["check", s(&out), "--baseline", s(&other)]);
    assert!(!ok && err.contains("design hash"), "{err}");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["planning_seed"] = serde_json::json!(7);
    std::fs::write(&other, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let (ok, json, err) = bench(&["check", s(&out), "--baseline", s(&other), "--json"]);
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(j["same_sample"], false);
    assert_eq!(j["differences"][0], "planning_seed: 1991 ≠ 7");
    let c = &j["cells"][0];
    assert!(
        c["p_value"].as_f64() == Some(1.0) && c["p_holm"].as_f64() == Some(1.0),
        "{c}"
    );
}
