//! `bench simulate` end to end: a bench scenario simulates a data set that
//! calibrates through `bench calibrate`; the same seed gives the same bits
//! for any thread count.

use crate::common;

use calbench::cell::Cell;
use calbench::cell::dataset::simulate;
use calbench::scenario::load_cell;
use rayon::prelude::*;
use std::path::PathBuf;

fn scenario() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/six_axis.toml")
}

/// The acceptance: the bundled bench scenario simulates 60 + 20
/// poses of one robot, and calibrating on them removes most of the error.
#[test]
fn simulate_then_calibrate() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("sim.csv");
    let sc = scenario();
    let (ok, stdout, stderr) = common::bench(&[
        "simulate",
        sc.to_str().unwrap(),
        "--poses",
        "60",
        "--verify-poses",
        "20",
        "--robot-index",
        "3",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("(robot 3, seed 1991)"), "{stdout}");
    let robot = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/six_axis.toml");
    let out = tmp.path().join("cal");
    let (ok, stdout, stderr) = common::bench(&[
        "calibrate",
        "--robot",
        robot.to_str().unwrap(),
        "--data",
        csv.to_str().unwrap(),
        "--groups",
        "00101",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    eprint!("{stdout}");
    let r = common::report(&out);
    let before = r["verification"]["before"]["rms_mm"].as_f64().unwrap();
    let after = r["verification"]["after"]["rms_mm"].as_f64().unwrap();
    // The truth's tolerances give millimetres before; calibration removes
    // most (what stays is joint 2's stick-slip, ≈ 0.4 mm in the bench table).
    assert!(before > 1.0, "before {before} mm");
    assert!(after < 0.3 * before, "after {after} mm, before {before} mm");
    // Another seed is another robot.
    let csv2 = tmp.path().join("sim2.csv");
    let (ok, _, stderr) = common::bench(&[
        "simulate",
        sc.to_str().unwrap(),
        "--poses",
        "3",
        "--robot-index",
        "3",
        "--seed",
        "7",
        "--out",
        csv2.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let a = std::fs::read_to_string(&csv).unwrap();
    let b = std::fs::read_to_string(&csv2).unwrap();
    assert_ne!(a.lines().nth(1), b.lines().nth(1));
}

/// Several robots simulated in parallel with 1 and with 2 threads: identical
/// states; and the data set of one robot is reproducible.
#[test]
fn bit_identical_for_any_thread_count() {
    let sc = load_cell(&scenario()).unwrap();
    let run = |threads: usize| -> Vec<Vec<u8>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            (0..3u64)
                .into_par_iter()
                .map(|r| {
                    let mut cell = Cell::new(&sc.cell, r).unwrap();
                    let mut bytes = Vec::new();
                    for k in 0..3 {
                        let h: Vec<f64> =
                            (0..6).map(|j| 0.3 * ((k * 6 + j) as f64).sin()).collect();
                        let s = cell.visit(&h).unwrap();
                        for p in s.tools.iter().chain(&s.links) {
                            for c in p.iter() {
                                bytes.extend_from_slice(&c.to_le_bytes());
                            }
                        }
                    }
                    bytes
                })
                .collect()
        })
    };
    assert_eq!(run(1), run(2));
    let a = simulate(&sc.cell, &sc.model, 1, 4, 1).unwrap();
    let b = simulate(&sc.cell, &sc.model, 1, 4, 1).unwrap();
    assert_eq!(a, b);
}

/// Bad scenarios: one-line errors naming the file and the key; a laser tracker
/// instead of theodolites works.
#[test]
fn scenario_errors_and_tracker() {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(scenario()).unwrap().replace(
        "robot = \"robots/six_axis.toml\"",
        &format!(
            "robot = \"{}\"",
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios/robots/six_axis.toml")
                .display()
        ),
    );
    let run = |name: &str, text: &str| {
        let p = tmp.path().join(name);
        std::fs::write(&p, text).unwrap();
        let out = tmp.path().join(format!("{name}.csv"));
        common::bench(&[
            "simulate",
            p.to_str().unwrap(),
            "--poses",
            "3",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (ok, _, e) = run(
        "unknown.toml",
        &base.replace("seed = 1991", "seed = 1991\nsed = 3"),
    );
    assert!(
        !ok && e.contains("unknown.toml: line") && e.contains("unknown field `sed`"),
        "{e}"
    );
    let (ok, _, e) = run(
        "joint.toml",
        &base.replace("friction = { a2 = 0.12 }", "friction = { b2 = 0.12 }"),
    );
    assert!(
        !ok && e.contains("key 'truth.friction': unknown joint 'b2'"),
        "{e}"
    );
    let one = base.replacen(
        "[[measurement.stations]]\nposition = [4.5, 3.5, 1.6]\nyaw_deg = -140.0\n",
        "",
        1,
    );
    let one = one.replacen(
        "[[measurement.stations]]\nposition = [-1.5, -4.5, 2.5]\nyaw_deg = 70.0\n",
        "",
        1,
    );
    let (ok, _, e) = run("one.toml", &one);
    assert!(!ok && e.contains("at least two theodolite stations"), "{e}");
    let tracker: String = base
        .split("[[measurement.stations]]")
        .next()
        .unwrap()
        .replace("link_radius = 0.15", "link_radius = 0.15\ntracker = { position = [4.0, 0.0, 3.0], yaw_deg = 180.0, sigma_distance_mm = 0.01 }");
    let (ok, out, e) = run("tracker.toml", &tracker);
    assert!(ok && out.contains("3 poses measured"), "{e}");
}

/// `--session`: session 1 is the default output; a later session is the
/// same robot measured anew (other poses and noise), and pooling three
/// sessions verifies them better than their own poses do, on average over
/// the sessions (kinematic code: not every session — 11 of 12 over 4 robots
/// in `results/sim/sessions.md`, where robot 0's session 3 is the
/// exception); session 0 is refused.
#[test]
fn sessions_of_one_robot() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scenario();
    let sim = |session: &str, out: &std::path::Path| {
        common::bench(&[
            "simulate",
            sc.to_str().unwrap(),
            "--poses",
            "40",
            "--verify-poses",
            "100",
            "--session",
            session,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let files: Vec<PathBuf> = (1..=3)
        .map(|s| tmp.path().join(format!("s{s}.csv")))
        .collect();
    for (s, f) in files.iter().enumerate() {
        let (ok, _, stderr) = sim(&(s + 1).to_string(), f);
        assert!(ok, "{stderr}");
    }
    let default = tmp.path().join("default.csv");
    let (ok, _, stderr) = sim("1", &default);
    assert!(ok, "{stderr}");
    let read = |p: &PathBuf| std::fs::read_to_string(p).unwrap();
    assert_eq!(read(&files[0]), read(&default));
    assert_ne!(read(&files[0]), read(&files[1]));
    let (ok, _, stderr) = sim("0", &tmp.path().join("zero.csv"));
    assert!(!ok && stderr.contains("sessions count from 1"), "{stderr}");

    let robot = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/six_axis.toml");
    let calibrate = |data: &[&PathBuf], out: &str| {
        let out = tmp.path().join(out);
        let mut args = vec![
            "calibrate",
            "--robot",
            robot.to_str().unwrap(),
            "--approach",
            "off",
            // The same code pooled and alone (a single session's default
            // would choose its groups by the evidence).
            "--groups",
            "00001",
        ];
        for d in data {
            args.extend_from_slice(&["--data", d.to_str().unwrap()]);
        }
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let (ok, _, stderr) = common::bench(&args);
        assert!(ok, "{stderr}");
        common::report(&out)
    };
    let pooled = calibrate(&[&files[0], &files[1], &files[2]], "pooled");
    let (mut a, mut p) = (0.0, 0.0);
    for (s, f) in files.iter().enumerate() {
        let alone = calibrate(&[f], &format!("alone{s}"));
        a += alone["verification"]["after"]["rms_mm"].as_f64().unwrap() / 3.0;
        p += pooled["sessions"][s]["verification"]["rms_mm"]
            .as_f64()
            .unwrap()
            / 3.0;
    }
    assert!(
        p < 0.98 * a,
        "pooled {p} mm, alone {a} mm (means over the sessions)"
    );
}

/// Robots drawn from the bundled scenarios' tolerances, simulated and
/// calibrated with `bench calibrate`'s defaults (docs/guide/verify-and-simulate.md: simulate →
/// calibrate), never get a `large_correction` warning on a non-geometric
/// parameter: its plausible size covers what the tolerances draw. (A
/// geometric one can: SCARA's σ 0.8° zero offsets draw beyond the 1°
/// default bound now and then — robot 1 here, 1.41° — as a real SCARA
/// homed that badly would.) SCARA's simulated data also pass the limit
/// check: its joint-3 encoder column includes the ball-screw coupling.
#[test]
fn bundled_robots_trip_no_non_geometric_plausibility_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for name in ["six_axis", "scara"] {
        for r in 0..4 {
            let csv = tmp.path().join(format!("{name}_{r}.csv"));
            let sc = root.join(format!("scenarios/{name}.toml"));
            let r_s = r.to_string();
            let (ok, _, stderr) = common::bench(&[
                "simulate",
                common::s(&sc),
                "--robot-index",
                &r_s,
                "--verify-poses",
                "50",
                "--out",
                common::s(&csv),
            ]);
            assert!(ok, "{stderr}");
            let out = tmp.path().join(format!("{name}_{r}"));
            let robot = root.join(format!("scenarios/robots/{name}.toml"));
            let (ok, _, stderr) = common::bench(&[
                "calibrate",
                "--robot",
                common::s(&robot),
                "--data",
                common::s(&csv),
                "--out",
                common::s(&out),
            ]);
            assert!(ok, "{name} robot {r}: {stderr}");
            let rep = common::report(&out);
            let groups: std::collections::HashMap<String, String> = rep["parameters"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    let s = |k: &str| p[k].as_str().unwrap().to_string();
                    (s("name"), s("group"))
                })
                .collect();
            for w in rep["warnings"].as_array().unwrap() {
                if w["kind"] != "large_correction" {
                    continue;
                }
                for p in w["parameters"].as_array().unwrap() {
                    let g = &groups[p["parameter"].as_str().unwrap()];
                    assert_eq!(
                        g, "kinematic",
                        "{name} robot {r}: a non-geometric large correction: {w}"
                    );
                }
            }
        }
    }
}

/// One meaning per flag name: `simulate --robot N` and `--verif N` (the old
/// spellings, which name a description file and a CSV file elsewhere) are
/// refused with a hint to `--robot-index` and `--verify-poses`.
#[test]
fn old_simulate_spellings_are_refused_with_a_hint() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("x.csv");
    let sc = scenario();
    for (flag, hint) in [
        ("--robot", "--robot-index 3"),
        ("--verif", "--verify-poses 3"),
    ] {
        let (ok, _, err) = common::bench(&[
            "simulate",
            common::s(&sc),
            flag,
            "3",
            "--out",
            common::s(&csv),
        ]);
        assert!(
            !ok && err.contains(hint) && !err.contains("panicked"),
            "{err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(!csv.exists());
    }
}
