//! Shared helpers of the integration tests.

use std::path::PathBuf;

/// The repository root (the crate's manifest directory).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/data/<name>` beside the crate, or `None` (with a message) if
/// absent. Under `CI=true` an absent dataset is a failure, not a skip.
pub fn dataset(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("shared")
        .join("data")
        .join(name);
    if p.is_dir() {
        Some(p)
    } else if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "dataset folder {} is absent, and CI=true: dataset tests must run in CI",
            p.display()
        );
    } else {
        eprintln!("SKIPPED: dataset folder {} is absent", p.display());
        None
    }
}

/// The `bench` binary as a command, with the plan cache off (every test
/// plans its poses itself unless it sets `CALBENCH_PLAN_CACHE`).
pub fn command() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_bench"));
    c.env("CALBENCH_PLAN_CACHE", "off");
    c
}

/// Runs the `bench` binary; returns (exit success, stdout, stderr).
pub fn bench(args: &[&str]) -> (bool, String, String) {
    let out = command().args(args).output().expect("run bench");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Reads `DIR/report.json`.
pub fn report(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

/// Whitespace-separated numbers, one row per line.
pub fn read_table(path: &std::path::Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|s| s.to_string()).collect())
        .collect()
}

/// The true parameters in a calibration's parameterisation and gauge: the
/// identified parameters fitted to noise-free true positions `exact`, the
/// others kept as calibrated. Panics unless the fit is exact to `tol` (m):
/// 1 nm where the kept parameters are exactly redundant; where the rank
/// analysis dropped nearly redundant parameters whose true values are not
/// nominal, their tiny remaining effect shows here.
pub fn truth_in_gauge_tol(
    model: &calbench::model::KinematicModel,
    p: &[f64],
    identified: &[usize],
    exact: &[calbench::identify::solve::problem::Observation],
    tol: f64,
) -> Vec<f64> {
    use calbench::identify::solve::gauss_newton::{GnOptions, identify};
    use calbench::identify::solve::problem::{CalibrationProblem, error_norms};
    let pb = CalibrationProblem::new(model, exact);
    let opts = GnOptions {
        step_tolerance: 1e-8,
        ..GnOptions::default()
    };
    let fit = identify(&pb, p, identified, &opts).unwrap();
    let worst = error_norms(model, &fit.p, exact)
        .into_iter()
        .fold(0.0, f64::max);
    assert!(
        worst < tol,
        "the model reproduces the truth exactly: {worst} m"
    );
    fit.p
}

/// [`truth_in_gauge_tol`] with 1 nm.
pub fn truth_in_gauge(
    model: &calbench::model::KinematicModel,
    p: &[f64],
    identified: &[usize],
    exact: &[calbench::identify::solve::problem::Observation],
) -> Vec<f64> {
    truth_in_gauge_tol(model, p, identified, exact, 1e-9)
}

/// A path as a `&str` argument.
pub fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `bench` and requires success; returns its stdout.
pub fn run_ok(args: &[&str]) -> String {
    let (ok, out, err) = bench(args);
    assert!(ok, "bench {args:?}: {err}");
    out
}

/// Starts `bench args` (stderr piped: a line per finished robot without a
/// terminal), kills it once `n` robots are done, and waits for it.
pub fn kill_after_robots(args: &[&str], n: usize) {
    let mut child = command()
        .args(args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut done = 0;
    for line in std::io::BufRead::lines(std::io::BufReader::new(stderr)) {
        if line.unwrap().contains("done") {
            done += 1;
            if done == n {
                break;
            }
        }
    }
    assert_eq!(done, n, "the run ended before {n} robots were done");
    child.kill().unwrap();
    let _ = child.wait();
}

/// `summary.json` of `dir` without the wall time and the thread count.
pub fn summary_rows(dir: &std::path::Path) -> String {
    std::fs::read_to_string(dir.join("summary.json"))
        .unwrap()
        .lines()
        .filter(|l| !l.contains("\"wall_s\"") && !l.contains("\"threads\""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The outputs of two runs are the same to the byte (wall time and threads
/// aside): `table.csv`, `robots.csv`, the histograms, the `summary.json`
/// rows and `table.md` but its wall-time line.
pub fn assert_same_outputs(a: &std::path::Path, b: &std::path::Path) {
    for f in ["table.csv", "robots.csv", "histogram.txt", "histogram.svg"] {
        let x = std::fs::read(a.join(f)).unwrap();
        let y = std::fs::read(b.join(f)).unwrap();
        assert!(x == y, "{f} differs between {a:?} and {b:?}");
    }
    assert_eq!(summary_rows(a), summary_rows(b), "summary.json rows differ");
    let md = |d: &std::path::Path| {
        let t = std::fs::read_to_string(d.join("table.md")).unwrap();
        t.lines()
            .filter(|x| !x.contains("wall time"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(md(a), md(b), "table.md differs");
}
