//! `bench study`: the parameter-spread diagnosis finds the bundled 6-axis
//! robot's stick-slip joint 2 and nothing else, and nothing without the
//! stick-slip; the CLI writes the documented outputs.

use crate::common;

use calbench::plan::sets::plan;
use calbench::scenario;
use std::path::PathBuf;

fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"))
}

/// The seed paper's §5.2 diagnosis on the bundled 6-axis scenario: joint 2
/// (stick-slip: ±f_k/k = ±0.009° by approach direction) is flagged, with its
/// zero offset moving by about 2 f_k/k × 2 m ≈ 0.5 mm between the
/// directional campaigns; every other joint stays at the noise level. With
/// the stick-slip removed from the truth nothing is flagged.
#[test]
fn the_spread_diagnosis_flags_joint_2_and_only_it() {
    let mut sc = scenario::load(&scenario_path("six_axis")).unwrap();
    let poses = plan(&sc).unwrap();
    let d = calbench::study::spread::diagnose(&sc, &poses, 0).unwrap();
    for j in &d.joints {
        eprintln!(
            "{}: offset spread {:.3} mm, parameters {:.3} mm, codes {:.3} mm",
            j.joint, j.campaigns_mm, j.parameters_mm, j.codes_mm
        );
    }
    assert_eq!(d.flagged_joints, vec!["a2".to_string()]);
    let a2 = &d.joints[1];
    assert!(a2.campaigns_mm > 0.3 && a2.campaigns_mm < 1.0, "{a2:?}");
    for j in d.joints.iter().filter(|j| j.joint != "a2") {
        assert!(j.campaigns_mm < 0.1, "{j:?}");
    }

    sc.cell.tolerances.friction.clear();
    let d = calbench::study::spread::diagnose(&sc, &poses, 0).unwrap();
    assert!(d.flagged_joints.is_empty(), "{:?}", d.joints);
    for j in &d.joints {
        assert!(j.campaigns_mm < 0.05, "{j:?}");
    }
}

/// `bench study` on the SCARA: every output, the documented keys of
/// `study.json`, the rank analysis naming the dependent combinations, and the
/// sweeps' expected trends.
#[test]
fn study_cli_writes_the_report() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let sc = scenario_path("scara");
    let (ok, stdout, err) = common::bench(&[
        "study",
        sc.to_str().unwrap(),
        "--robots",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(stdout.contains("flagged joints:"), "{stdout}");
    // Progress on stderr: a line per stage and per simulated robot.
    for stage in calbench::api::study::STAGES {
        assert!(err.contains(&format!("scara: {stage}")), "{stage}: {err}");
    }
    assert!(err.contains("robots simulated 2/2"), "{err}");
    for f in [
        "study.md",
        "study.json",
        "identifiability.csv",
        "pose_sweep.csv",
        "noise_sweep.csv",
        "spread.csv",
        "absorption.csv",
        "pose_sweep.svg",
        "o1_sweep.svg",
        "noise_sweep.svg",
        "correlation.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let md = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert!(md.contains("![pose sweep](pose_sweep.svg)"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    assert!(s["flagged_joints"].is_array());
    assert!(
        s["recommended_poses"].as_u64().is_some(),
        "{}",
        s["recommended_poses"]
    );
    let codes = s["codes"].as_array().unwrap();
    assert_eq!(codes.len(), 7);
    for c in codes {
        for k in [
            "code",
            "rank",
            "condition_number",
            "O1",
            "O2",
            "O3",
            "O4",
            "unidentifiable",
        ] {
            assert!(!c[k].is_null(), "{k} missing in {c}");
        }
    }
    // SCARA kinematics: the first joint's offset is the base's rotation about
    // the vertical, the screw's offset is the base height.
    let kin = codes.iter().find(|c| c["code"] == "00001").unwrap();
    let ns: Vec<&str> = kin["null_space"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(
        ns.iter()
            .any(|d| d.contains("j1.theta") && d.contains("base.rz")),
        "{ns:?}"
    );
    assert!(
        ns.iter()
            .any(|d| d.contains("j3.d") && d.contains("base.z")),
        "{ns:?}"
    );
    // Optimised selection observes better than random at every pose count.
    let sweep = s["pose_sweep"].as_array().unwrap();
    for p in sweep.iter().filter(|p| p["selection"] == "d-optimal") {
        let r = sweep
            .iter()
            .find(|q| q["selection"] == "random" && q["poses"] == p["poses"])
            .unwrap();
        assert!(
            p["O1"].as_f64().unwrap() > r["O1"].as_f64().unwrap(),
            "{p} vs {r}"
        );
    }
    // A noisier theodolite measures worse and never calibrates better.
    let noise: Vec<&serde_json::Value> = s["noise_sweep"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["instrument"] == "theodolites")
        .collect();
    let first = noise.first().unwrap();
    let last = noise.last().unwrap();
    assert!(
        last["measurement_error_mm"].as_f64().unwrap()
            > 3.0 * first["measurement_error_mm"].as_f64().unwrap()
    );
    assert!(last["mean_mm"].as_f64().unwrap() >= first["mean_mm"].as_f64().unwrap());
}

/// `bench study` takes `--select` as `bench run` does and `--quiet`
/// silences its progress; a bad selection stops before any work, naming
/// the flag, with nothing written.
#[test]
fn study_select_and_quiet() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scenario_path("scara");
    let out = tmp.path().join("rank");
    let (ok, stdout, err) = common::bench(&[
        "study",
        sc.to_str().unwrap(),
        "--robots",
        "1",
        "--select",
        "rank",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(err.is_empty(), "--quiet: {err}");
    assert!(
        stdout.contains("recommended identification poses"),
        "{stdout}"
    );
    assert!(out.join("study.json").is_file());
    let bad = tmp.path().join("bad");
    let (ok, _, err) = common::bench(&[
        "study",
        sc.to_str().unwrap(),
        "--select",
        "magic",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("--select: selection 'magic'"), "{err}");
    assert!(!bad.exists());
}

/// Every table of `bench study` (the absorption analysis's re-simulated
/// robots included, asked for at 2 robots) is the same on one thread as on
/// two, byte for byte; without `--absorption` 2 robots do not run it, and
/// `study.md` says why.
#[test]
fn study_tables_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scenario_path("scara");
    let run = |threads: &str| {
        let out = tmp.path().join(format!("t{threads}"));
        let (ok, _, err) = common::bench(&[
            "study",
            sc.to_str().unwrap(),
            "--robots",
            "2",
            "--threads",
            threads,
            "--absorption",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
        out
    };
    let (one, two) = (run("1"), run("2"));
    let analysed = std::fs::read_to_string(one.join("absorption.csv")).unwrap();
    assert!(analysed.lines().count() > 1, "{analysed}");
    let plain = tmp.path().join("plain");
    let (ok, _, err) = common::bench(&[
        "study",
        sc.to_str().unwrap(),
        "--robots",
        "2",
        "--quiet",
        "--out",
        plain.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let csv = std::fs::read_to_string(plain.join("absorption.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1, "{csv}");
    let md = std::fs::read_to_string(plain.join("study.md")).unwrap();
    assert!(
        md.contains("Not analysed: with 2 robots") && md.contains("--absorption"),
        "{md}"
    );
    for f in calbench::report::study_files::OUTPUTS
        .iter()
        .filter(|f| f.ends_with(".csv"))
    {
        let a = std::fs::read(one.join(f)).unwrap();
        let b = std::fs::read(two.join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
}
