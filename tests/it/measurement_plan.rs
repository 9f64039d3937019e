//! `bench plan`: the measurement plan of a scenario, and the loop it
//! closes — `bench simulate --poses-from` the plan on other simulated
//! robots, `bench calibrate` on those data, the mean verification error
//! inside the interval `plan.md` gives for another sample.

use crate::common;
use calbench::plan::clearance::Clearance;
use std::path::Path;

/// `plan.md`'s interval for another sample's mean of code `code` (mm).
fn next_sample_interval(plan_md: &str, code: &str) -> (f64, f64, usize) {
    let row = plan_md
        .lines()
        .find(|l| l.starts_with(&format!("| `{code}` |")))
        .unwrap_or_else(|| panic!("no row {code} in\n{plan_md}"));
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let robots: usize = cells[6].parse().unwrap();
    let (lo, hi) = cells[9].split_once('–').unwrap();
    (lo.parse().unwrap(), hi.parse().unwrap(), robots)
}

/// The plan's rows: kind and joint values (SI), in order.
fn rows(poses: &Path, joints: usize) -> Vec<(String, Vec<f64>)> {
    std::fs::read_to_string(poses)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[1].to_string(),
                c[2..2 + joints]
                    .iter()
                    .map(|v| v.parse().unwrap())
                    .collect(),
            )
        })
        .collect()
}

/// Plans `scenario`, checks the set, then measures the plan on simulated
/// robots 100–107 and calibrates each with the kinematic code.
fn plan_and_close_the_loop(scenario: &Path, robot: &Path, tmp: &Path) {
    let out = tmp.join("plan");
    let (ok, stdout, err) = common::bench(&[
        "plan",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    eprint!("{stdout}");
    for f in ["poses.csv", "plan.md", "plan.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let sc = calbench::scenario::load(scenario).unwrap();
    let n = sc.model.chain.dof();
    let rows = rows(&out.join("poses.csv"), n);
    let measured = rows.iter().filter(|r| r.0 == "measure").count();
    assert!(
        measured >= sc.poses.identification * 9 / 10,
        "{measured} measured"
    );
    assert_eq!(
        rows.iter().filter(|r| r.0 == "verify").count(),
        sc.poses.verification
    );
    // Every move between rows clears the margin.
    let clear = Clearance {
        model: &sc.model,
        link_radius: sc.cell.measurement.link_radius,
        margin: 0.05,
        floor_z: sc.poses.floor_z,
    };
    let mut at = vec![0.0; n];
    for (k, q) in &rows {
        assert!(clear.segment(&at, q).is_none(), "{k} row {q:?}");
        at = q.clone();
    }
    let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
    let (lo, hi, robots) = next_sample_interval(&md, "00001");
    assert!(robots >= 8);
    let mut means = Vec::new();
    for r in 100..108 {
        let data = tmp.join(format!("sim{r}.csv"));
        let (ok, _, err) = common::bench(&[
            "simulate",
            scenario.to_str().unwrap(),
            "--poses-from",
            out.join("poses.csv").to_str().unwrap(),
            "--robot-index",
            &r.to_string(),
            "--out",
            data.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
        let cal = tmp.join(format!("cal{r}"));
        // Calibrated as the prediction is (the scenario's [identify]).
        let flags = calbench::plan::measurement::calibrate_flags(&sc);
        let mut args = vec![
            "calibrate",
            "--robot",
            robot.to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
            "--groups",
            "00001",
            "--out",
            cal.to_str().unwrap(),
        ];
        args.extend(flags.iter().map(String::as_str));
        let (ok, _, err) = common::bench(&args);
        assert!(ok, "{err}");
        means.push(
            common::report(&cal)["verification"]["after"]["mean_mm"]
                .as_f64()
                .unwrap(),
        );
    }
    let m = means.iter().sum::<f64>() / means.len() as f64;
    eprintln!(
        "{}: 8 other robots on the plan, kinematic {m:.4} mm; plan.md's interval {lo:.4}–{hi:.4}",
        sc.name
    );
    assert!(lo <= m && m <= hi, "{m} outside {lo}–{hi}: {means:?}");
}

#[test]
fn six_axis_plan_predicts_other_robots() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    plan_and_close_the_loop(
        &root.join("scenarios/six_axis.toml"),
        &root.join("scenarios/robots/six_axis.toml"),
        tmp.path(),
    );
}

#[test]
fn scara_plan_predicts_other_robots() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    plan_and_close_the_loop(
        &root.join("scenarios/scara.toml"),
        &root.join("scenarios/robots/scara.toml"),
        tmp.path(),
    );
}

/// The IRB 120 as `bench init` wrote it (results/robots/abb_irb120).
#[test]
fn irb120_plan_predicts_other_robots() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    plan_and_close_the_loop(
        &root.join("results/robots/abb_irb120/scenario.toml"),
        &root.join("results/robots/abb_irb120/robot.toml"),
        tmp.path(),
    );
}

/// A margin of 0.2 m on six_axis forces detours: the plan says how many,
/// and every move of poses.csv clears that margin.
#[test]
fn a_wide_margin_routes_the_moves() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let scenario = root.join("scenarios/six_axis.toml");
    let out = tmp.path().join("plan");
    let (ok, _, err) = common::bench(&[
        "plan",
        scenario.to_str().unwrap(),
        "--margin-m",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
    let routed: usize = md
        .split(" routed through a detour")
        .next()
        .and_then(|s| s.rsplit("; ").next())
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{md}"));
    assert!(routed > 0, "{md}");
    let sc = calbench::scenario::load(&scenario).unwrap();
    let n = sc.model.chain.dof();
    let clear = Clearance {
        model: &sc.model,
        link_radius: sc.cell.measurement.link_radius,
        margin: 0.2,
        floor_z: sc.poses.floor_z,
    };
    let rows = rows(&out.join("poses.csv"), n);
    assert!(rows.iter().any(|r| r.0 == "via"));
    let mut at = vec![0.0; n];
    for (k, q) in &rows {
        assert!(clear.segment(&at, q).is_none(), "{k} row {q:?}");
        at = q.clone();
    }
    // A margin no candidate clears is refused, naming the option.
    let (ok, _, err) = common::bench(&[
        "plan",
        scenario.to_str().unwrap(),
        "--margin-m",
        "2",
        "--out",
        tmp.path().join("none").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("--margin-m"), "{err}");
    assert!(!tmp.path().join("none").exists());
}
