//! `bench init` (issue "Your robot on the bench"): a scenario for a robot
//! description that `bench run` and `bench study` take as written; the
//! truth and cell of a real calibration (`--truth-from`); the settle cap's
//! warning.

use crate::common;
use std::path::{Path, PathBuf};

/// `bench init ARGS --out DIR`, then `bench run` with 20 robots: the run's
/// first stdout line and the summary.
fn init_and_run(dir: &Path, args: &[&str]) -> (String, serde_json::Value) {
    let d = dir.to_str().unwrap();
    let mut a = vec!["init"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--out", d]);
    let (ok, out, err) = common::bench(&a);
    assert!(ok, "init {args:?}: {err}");
    assert!(out.contains("next: bench run"), "{out}");
    let sc = dir.join("scenario.toml");
    let run = dir.join("run");
    let (ok, out, err) = common::bench(&[
        "run",
        sc.to_str().unwrap(),
        "--robots",
        "20",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(ok, "run {args:?}: {err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    (out, summary)
}

/// The robots' share of dropped poses is at most 1 %, every row calibrated.
fn check_run(what: &str, out: &str, s: &serde_json::Value) {
    let simulated = s["simulated_poses"].as_f64().unwrap();
    let dropped = s["dropped_poses"].as_f64().unwrap();
    assert!(simulated > 3000.0, "{what}: {out}");
    assert!(
        dropped <= 0.01 * simulated,
        "{what}: {dropped} of {simulated} poses dropped: {out}"
    );
    assert!(out.contains("| `00101` |"), "{what}: {out}");
}

/// Five public descriptions (tests/data/robots) and the two real robots of
/// ../shared/data: init, then run (20 robots) and study, as written.
#[test]
fn init_then_run_and_study_on_real_descriptions() {
    let tmp = tempfile::tempdir().unwrap();
    let data = common::root().join("tests/data/robots");
    let mut cases: Vec<(&str, Vec<String>)> = vec![
        (
            "ur5",
            vec![
                "--robot".into(),
                "ur5.urdf".into(),
                "--tip".into(),
                "tool0".into(),
            ],
        ),
        (
            "ur10e",
            vec![
                "--robot".into(),
                "ur10e.urdf".into(),
                "--tip".into(),
                "tool0".into(),
            ],
        ),
        (
            "panda",
            vec![
                "--robot".into(),
                "panda.urdf".into(),
                "--tip".into(),
                "panda_link8".into(),
            ],
        ),
        (
            "kr16",
            vec![
                "--robot".into(),
                "kr16_2.urdf".into(),
                "--tip".into(),
                "tool0".into(),
            ],
        ),
        (
            "so100",
            vec![
                "--robot".into(),
                "so100.urdf".into(),
                "--tip".into(),
                "gripper".into(),
            ],
        ),
    ];
    for c in &mut cases {
        c.1[1] = data.join(&c.1[1]).display().to_string();
    }
    if let Some(irb) = common::dataset("abb_irb120_laser_tracker") {
        cases.push((
            "irb120",
            vec![
                "--robot".into(),
                irb.join("irb120.urdf").display().to_string(),
                "--instrument".into(),
                "tracker".into(),
            ],
        ));
    }
    if let Some(t) = common::dataset("tiago_mocap") {
        cases.push((
            "tiago",
            vec![
                "--robot".into(),
                t.join("tiago_48_schunk.urdf").display().to_string(),
                "--tip".into(),
                "wrist_ft_tool_link".into(),
                "--instrument".into(),
                "mocap".into(),
            ],
        ));
    }
    for (name, args) in &cases {
        let dir = tmp.path().join(name);
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (out, s) = init_and_run(&dir, &a);
        check_run(name, &out, &s);
        let text = std::fs::read_to_string(dir.join("robot.toml")).unwrap();
        // Every joint's derived values say where they came from.
        assert!(text.contains(": radius "), "{name}: {text}");
        let sc = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
        assert!(sc.contains("joint_stiffness = {"), "{name}: {sc}");
        let (ok, _, err) = common::bench(&[
            "study",
            dir.join("scenario.toml").to_str().unwrap(),
            "--out",
            dir.join("study").to_str().unwrap(),
            "--quiet",
        ]);
        assert!(ok, "study {name}: {err}");
        assert!(dir.join("study/study.md").exists());
    }
}

/// Nothing is written when the scenario cannot be made: a bad option or an
/// unreadable calibration leaves no directory.
#[test]
fn init_writes_all_or_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let robot = common::root().join("tests/data/robots/ur5.urdf");
    let out = tmp.path().join("x");
    for (extra, want) in [
        (vec!["--instrument", "laser"], "--instrument 'laser'"),
        (vec!["--noise=-1"], "--noise -1"),
        (
            vec!["--truth-from", "/nonexistent"],
            "--truth-from /nonexistent",
        ),
        (
            vec!["--tool", "0.05,0"],
            "--tool: give three finite numbers",
        ),
    ] {
        let mut a = vec![
            "init",
            "--robot",
            robot.to_str().unwrap(),
            "--tip",
            "tool0",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(&extra);
        let (ok, _, err) = common::bench(&a);
        assert!(!ok, "{extra:?} accepted");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?}: output written");
    }
    // A tool given in the tip link's frame (UR5 tool0: z out of the flange).
    let (ok, _, err) = common::bench(&[
        "init",
        "--robot",
        robot.to_str().unwrap(),
        "--tip",
        "tool0",
        "--tool",
        "0.05,0,0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(out.join("robot.toml")).unwrap();
    assert!(
        text.contains(
            "tool point1: --tool 0.05,0,0.1, in the tip link's frame: 0.1118 m from the tip"
        ),
        "{text}"
    );
}

/// `--truth-from` a calibration of the bundled demo data: the true robot is
/// the calibrated one (truth.toml), uncertain by the RMS of the identified
/// parameters' standard errors per kind (recomputed here from
/// report.json); the base is the registered one, the poses the data's
/// (poses.csv), the joint ranges the data's.
#[test]
fn truth_from_a_calibration_takes_its_robot_and_cell() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let robot = root.join("scenarios/robots/six_axis_kinematic.toml");
    let cal = tmp.path().join("cal");
    let (ok, _, err) = common::bench(&[
        "calibrate",
        "--robot",
        robot.to_str().unwrap(),
        "--data",
        root.join("scenarios/data/six_axis_demo.csv")
            .to_str()
            .unwrap(),
        "--groups",
        "00001",
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let r = common::report(&cal);
    let out = tmp.path().join("pred");
    let (ok, stdout, err) = common::bench(&[
        "init",
        "--robot",
        robot.to_str().unwrap(),
        "--truth-from",
        cal.to_str().unwrap(),
        "--instrument",
        "tracker",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("the tracker at the measuring frame's origin"),
        "{stdout}"
    );
    // What the model did not fit (σ̂ 0.020 mm against the tracker's 0.01)
    // goes to the truth as transmission harmonics (the sizing itself:
    // init::harmonics's unit test).
    assert!(
        err.contains("given to the truth as the 2nd to 4th harmonics"),
        "{err}"
    );
    let sc: toml::Table = std::fs::read_to_string(out.join("scenario.toml"))
        .unwrap()
        .parse()
        .unwrap();
    // The tolerances, recomputed.
    let mut sums = [0.0f64; 3];
    let mut n = [0usize; 3];
    for p in r["parameters"].as_array().unwrap() {
        if p["identified"] != true {
            continue;
        }
        let name = p["name"].as_str().unwrap();
        let (joint, what) = name.split_once('.').unwrap();
        if joint == "base" || joint == "tool" {
            continue;
        }
        let k = match what {
            "a" | "d" | "s" | "x" | "y" | "z" => 0,
            "alpha" | "beta" => 1,
            "theta" => 2,
            _ => continue,
        };
        let s = p["std"].as_f64().unwrap();
        sums[k] += s * s;
        n[k] += 1;
    }
    // The truth is the calibrated robot, uncertain by the identified
    // parameters' standard errors (RMS per kind).
    let rms = |k: usize| (sums[k] / n[k] as f64).sqrt();
    let truth = sc["truth"].as_table().unwrap();
    let close = |got: f64, want: f64| (got - want).abs() <= 0.05 * want.abs().max(1e-12);
    assert!(
        close(truth["length_mm"].as_float().unwrap(), rms(0) * 1e3),
        "{truth:?}"
    );
    assert!(
        close(truth["angle_deg"].as_float().unwrap(), rms(1).to_degrees()),
        "{truth:?}"
    );
    assert!(
        close(truth["offset_deg"].as_float().unwrap(), rms(2).to_degrees()),
        "{truth:?}"
    );
    // Significant compliances become the true gears' stiffness.
    let ks = truth["joint_stiffness"].as_table().unwrap();
    for p in r["parameters"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        if let Some(j) = name.strip_suffix(".compliance")
            && p["identified"] == true
            && p["t"].as_f64().unwrap() > 2.0
        {
            let i: usize = j[1..].parse().unwrap();
            let joint = format!("j{i}");
            let k = ks[&joint].as_float().unwrap();
            let want = 1.0 / p["value"].as_f64().unwrap();
            assert!((k / want - 1.0).abs() < 0.01, "{joint}: {k} vs {want}");
        }
    }
    let h = truth["harmonics_deg"].as_float().unwrap();
    assert!(
        h > 0.0 && err.contains(&format!("truth.harmonics_deg = {h}")),
        "{h}: {err}"
    );
    assert_eq!(truth["robot"].as_str(), Some("truth.toml"));
    assert!(
        std::fs::read_to_string(out.join("truth.toml"))
            .unwrap()
            .ends_with(&std::fs::read_to_string(cal.join("calibrated.toml")).unwrap())
    );
    assert_eq!(
        std::fs::read_to_string(out.join("poses.csv")).unwrap(),
        std::fs::read_to_string(cal.join("poses.csv")).unwrap()
    );
    assert_eq!(sc["poses"]["file"].as_str(), Some("poses.csv"));
    // The cell: counts, base, ranges.
    let poses = sc["poses"].as_table().unwrap();
    assert_eq!(
        poses["identification"].as_integer().unwrap() as u64,
        r["identification"]["poses"].as_u64().unwrap()
    );
    let base = sc["measurement"]["base"]["xyz"].as_array().unwrap();
    for (c, b) in base.iter().zip(r["base_frame"]["xyz"].as_array().unwrap()) {
        assert!((c.as_float().unwrap() - b.as_f64().unwrap()).abs() < 1e-6);
    }
    let robot_toml: toml::Table = std::fs::read_to_string(out.join("robot.toml"))
        .unwrap()
        .parse()
        .unwrap();
    for (j, range) in robot_toml["joints"]
        .as_array()
        .unwrap()
        .iter()
        .zip(r["joint_ranges"].as_array().unwrap())
    {
        let lim = j["limits"].as_array().unwrap();
        assert!((lim[0].as_float().unwrap() - range["min"].as_f64().unwrap()).abs() < 1e-6);
        assert!((lim[1].as_float().unwrap() - range["max"].as_f64().unwrap()).abs() < 1e-6);
    }
    // And it runs as written.
    let (ok, _, err) = common::bench(&[
        "run",
        out.join("scenario.toml").to_str().unwrap(),
        "--robots",
        "4",
        "--out",
        out.join("run").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(ok, "{err}");
}

/// A settle that hits its cap names the key to change and what it cost.
#[test]
fn a_settle_cap_names_its_key() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let text = std::fs::read_to_string(root.join("scenarios/scara.toml"))
        .unwrap()
        .replace("max_steps = 20000", "max_steps = 3")
        .replace("static_below = 1e-3 ", "static_below = 0.0 ")
        .replace(
            "robot = \"robots/scara.toml\"",
            &format!(
                "robot = {:?}",
                root.join("scenarios/robots/scara.toml")
                    .display()
                    .to_string()
            ),
        );
    assert!(text.contains("max_steps = 3"));
    let sc: PathBuf = tmp.path().join("capped.toml");
    std::fs::write(&sc, text).unwrap();
    let (_, _, err) = common::bench(&[
        "run",
        sc.to_str().unwrap(),
        "--robots",
        "1",
        "--out",
        tmp.path().join("out").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        err.contains("did not settle within 3 steps (raise simulation.max_steps, or set simulation.static_below"),
        "{err}"
    );
}
