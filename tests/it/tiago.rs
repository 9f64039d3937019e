//! Acceptance on `../shared/data/tiago_mocap` (real robot, motion capture,
//! URDF with a prismatic torso and 7 revolute joints, 4 markers): identify on
//! the training file, verify on the validation file.

use crate::common;

use std::path::Path;

/// Keeps only marker `k` of a dataset file (the published figures use one point).
fn one_marker(src: &Path, k: usize, out: &Path) {
    let mut rdr = csv::Reader::from_path(src).unwrap();
    let h = rdr.headers().unwrap().clone();
    let keep: Vec<usize> = h
        .iter()
        .enumerate()
        .filter(|(_, n)| {
            !(n.len() == 2 && "xyz".contains(&n[..1]) && n[1..].parse::<usize>().is_ok())
                || n[1..] == *k.to_string()
        })
        .map(|(i, _)| i)
        .collect();
    let mut w = csv::Writer::from_path(out).unwrap();
    w.write_record(keep.iter().map(|&i| h[i].to_string()))
        .unwrap();
    for r in rdr.records() {
        let r = r.unwrap();
        w.write_record(keep.iter().map(|&i| r[i].to_string()))
            .unwrap();
    }
    w.flush().unwrap();
}

fn calibrate(
    dir: &Path,
    train: &Path,
    valid: &Path,
    out: &Path,
    extra: &[&str],
) -> serde_json::Value {
    let urdf = dir.join("tiago_48_schunk.urdf");
    let mut args = vec![
        "calibrate",
        "--robot",
        urdf.to_str().unwrap(),
        "--tip",
        "wrist_ft_tool_link",
        "--data",
        train.to_str().unwrap(),
        "--verify",
        valid.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (ok, stdout, stderr) = common::bench(&args);
    assert!(ok, "{stderr}");
    eprint!("{stdout}");
    common::report(out)
}

fn rms(r: &serde_json::Value) -> (f64, f64) {
    (
        r["identification"]["rms_mm"].as_f64().unwrap(),
        r["verification"]["after"]["rms_mm"].as_f64().unwrap(),
    )
}

/// The joints that got an approach-direction term.
fn approach_terms(r: &serde_json::Value) -> Vec<String> {
    r["approach"]["chosen"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect()
}

/// RMS (mm) of the after-calibration norms of one point in one set of
/// `residuals.csv`.
fn point_rms(out: &Path, set: &str, point: &str) -> f64 {
    let mut rdr = csv::Reader::from_path(out.join("residuals.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (cs, cp, ca) = (col("set"), col("point"), col("after_mm"));
    let v: Vec<f64> = rdr
        .records()
        .map(|r| r.unwrap())
        .filter(|r| &r[cs] == set && &r[cp] == point)
        .map(|r| r[ca].parse().unwrap())
        .collect();
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn not_significant(r: &serde_json::Value) -> Vec<String> {
    r["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["dropped"] == "not_significant")
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn tiago_kinematic_calibration() {
    let Some(dir) = common::dataset("tiago_mocap") else {
        return;
    };
    let train = dir.join("qualisys_2021-11-30_static_postures.csv");
    let valid = dir.join("qualisys_2021-11-26_static_postures.csv");
    let tmp = tempfile::tempdir().unwrap();

    // All four markers, kinematic only: 4R·7 + 2P + 3 + 3·3 extra points =
    // 42 identifiable kinematic parameters, every one significant with four
    // markers' residuals, plus the approach-direction terms the training
    // file supports (arm_6 first, as the previous-move diagnostic says).
    let rk = calibrate(
        &dir,
        &train,
        &valid,
        &tmp.path().join("all00001"),
        &["--groups", "00001"],
    );
    // The clean file has no step (the largest six-parameter step explains
    // 30 % of the residuals, below the half a set-up change must).
    assert_eq!(rk["step"]["flagged"], false, "{}", rk["step"]);
    let chosen4k = approach_terms(&rk);
    assert_eq!(chosen4k[0], "arm_6_joint", "{chosen4k:?}");
    assert_eq!(rk["rank"], 42 + chosen4k.len());
    // The registration is identified whole; of the parameters exactly
    // dependent on it, the joints' are reported: the torso's and arm_1's
    // offsets along and about the vertical, arm_7's about its axis
    // (docs/guide/calibrate.md, "What `bench calibrate` does"). The pivoting alone kept arm_1's rotation
    // (`j2.theta`) and reported `base.rz`.
    let unid: Vec<&str> = rk["unidentifiable"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(unid, ["j1.d", "j2.theta", "j2.d", "j8.theta"]);
    // Regression bound on 3.485 mm (4.201 without approach terms).
    let (_, va4k) = rms(&rk);
    assert!(va4k <= 3.49, "four markers, 00001: validation {va4k} mm");

    // The default (`--groups auto`): the evidence of the training file
    // ranks 11111 first, whose fit is refused (j7.ratio −26 %), then
    // 01111 (kinematic, transmission, joint and link elasticity).
    let r = calibrate(&dir, &train, &valid, &tmp.path().join("all"), &[]);
    assert_eq!(r["step"]["flagged"], false, "{}", r["step"]);
    assert_eq!(r["code"], "01111", "{}", r["selection"]["reason"]);
    let ev = r["selection"]["evidence"].as_array().unwrap();
    assert_eq!(ev.len(), 7);
    assert!(
        ev.iter()
            .any(|e| e["groups"] == "11111" && e["failed"].is_string()),
        "{ev:?}"
    );
    let chosen4 = approach_terms(&r);
    assert_eq!(chosen4[0], "arm_6_joint", "{chosen4:?}");
    let (tr4, va4) = rms(&r);
    // The targets (≤ 3.4, marker 1 ≤ 2.75 mm) and regression
    // bounds on today's 2.868 and 2.382 mm.
    assert!(va4 <= 2.87, "four markers: validation {va4} mm");
    let va4_m1 = point_rms(&tmp.path().join("all"), "verif", "1");
    assert!(
        va4_m1 <= 2.39,
        "four markers: marker-1 validation {va4_m1} mm"
    );
    // The validation poses outside the training range are named.
    let kinds: Vec<&str> = r["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"extrapolation") && kinds.contains(&"worst_points"),
        "{kinds:?}"
    );

    // Marker 1 alone, as in the published figures (`--points 1`): base
    // registration only reproduces them (3.37 / 4.87 mm), which checks URDF
    // import and registration.
    let r = calibrate(
        &dir,
        &train,
        &valid,
        &tmp.path().join("m1"),
        &["--points", "1"],
    );
    let before_t = r["identification"]["before"]["rms_mm"].as_f64().unwrap();
    let before_v = r["verification"]["before"]["rms_mm"].as_f64().unwrap();
    assert!((before_t - 3.37).abs() < 0.01, "{before_t}");
    assert!((before_v - 4.87).abs() < 0.01, "{before_v}");
    // Defaults (groups by the evidence: 00101, within 0.2 nat of 00111 and
    // 11111 and smaller; k = 1; approach terms by the t test on the
    // training file). FIGAROH (31 parameters): 1.64 / 3.07 mm.
    assert_eq!(r["step"]["flagged"], false, "{}", r["step"]);
    assert_eq!(r["code"], "00101", "{}", r["selection"]["reason"]);
    let chosen1 = approach_terms(&r);
    assert!(chosen1.contains(&"arm_6_joint".to_string()), "{chosen1:?}");
    let (tr, va) = rms(&r);
    // Regression bounds on today's 0.757 / 2.150 mm (the target
    // 2.6 mm).
    assert!(tr <= 0.76, "training RMS {tr} mm");
    assert!(va <= 2.16, "validation RMS {va} mm");
    // Kinematic only (the default before the evidence chose the groups):
    // 0.956 / 2.583 mm.
    let rk1 = calibrate(
        &dir,
        &train,
        &valid,
        &tmp.path().join("m1k"),
        &["--points", "1", "--groups", "00001"],
    );
    let (_, vak) = rms(&rk1);
    assert!(vak <= 2.59 && vak > va, "00001: validation {vak} mm");
    // The prior-informed fit (--select map, the prior's weight from the
    // evidence of the training file) of the kinematic code validates worse
    // than the significance rule here (3.154 mm).
    let rm = calibrate(
        &dir,
        &train,
        &valid,
        &tmp.path().join("m1map"),
        &["--points", "1", "--groups", "00001", "--select", "map"],
    );
    let (_, vam) = rms(&rm);
    assert!(rm["map"]["alpha"].as_f64().unwrap() > 0.0);
    assert!(!rm["map"]["parameters"].as_array().unwrap().is_empty());
    assert!(vam > vak && vam < 3.2, "map: validation {vam} mm");
    // `--points 1` is the file cut to marker 1.
    let (t1, v1) = (tmp.path().join("t1.csv"), tmp.path().join("v1.csv"));
    one_marker(&train, 1, &t1);
    one_marker(&valid, 1, &v1);
    let rc1 = calibrate(&dir, &t1, &v1, &tmp.path().join("m1cut"), &[]);
    assert_eq!(rms(&rc1), rms(&r));
    // The previous default (k = 1/2, no approach terms): 1.643 / 3.063 mm,
    // the two wrist twists whose predicted standard deviations exceed twice
    // the plausible 1° dropped.
    let ro = calibrate(
        &dir,
        &t1,
        &v1,
        &tmp.path().join("m1old"),
        &[
            "--groups",
            "00001",
            "--approach",
            "off",
            "--significance",
            "0.5",
        ],
    );
    assert_eq!(not_significant(&ro), ["j6.alpha", "j7.alpha"]);
    assert_eq!(ro["rank"], 31);
    let (tro, vao) = rms(&ro);
    assert!(tro <= 1.70 && vao <= 3.07, "old default {tro} / {vao} mm");
    // The numerical rank alone keeps all 33 and extrapolates (4.17 mm).
    let r0 = calibrate(
        &dir,
        &t1,
        &v1,
        &tmp.path().join("m1r"),
        &["--groups", "00001", "--select", "rank", "--approach", "off"],
    );
    assert_eq!(r0["rank"], 33);
    let (_, va0) = rms(&r0);
    assert!(va0 > 4.0, "numerical rank: validation {va0} mm");

    // A refused elasticity gets elasticity advice (masses, payload, stiffness
    // units), not geometry advice; a refused ratio the ratio's.
    let urdf = dir.join("tiago_48_schunk.urdf");
    for (groups, select, want) in [
        ("00111", "rank", "check the description's masses"),
        ("11111", "significance", "check the joint's gear ratio"),
    ] {
        let out = tmp.path().join(format!("refused{groups}"));
        let (ok, _, stderr) = common::bench(&[
            "calibrate",
            "--robot",
            urdf.to_str().unwrap(),
            "--tip",
            "wrist_ft_tool_link",
            "--data",
            train.to_str().unwrap(),
            "--groups",
            groups,
            "--select",
            select,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!ok && stderr.contains(want), "{groups}: {stderr}");
        assert!(!stderr.contains("axis direction"), "{stderr}");
        // A refused calibration reports, marked failed, with no calibrated
        // description (issue 25 item 3).
        assert_eq!(common::report(&out)["status"], "failed", "{groups}");
        assert!(
            !out.join("calibrated.toml").exists() && !out.join("calibrated.urdf").exists(),
            "{groups}: no calibrated description"
        );
    }

    // Cross-validated choice among three codes on four markers (regression
    // bound on today's 3.81 mm; the 3.07 mm goal is not reached, see
    // results/real/tiago.md).
    let rc = calibrate(
        &dir,
        &train,
        &valid,
        &tmp.path().join("cv"),
        &["--select", "cv", "--cv-groups", "00001,00101,00111"],
    );
    let (trc, vac) = rms(&rc);
    assert_eq!(rc["selection"]["method"], "cv");
    assert_eq!(rc["selection"]["candidates"].as_array().unwrap().len(), 18);
    assert!(tmp.path().join("cv/selection.csv").is_file());
    assert!(tmp.path().join("cv/selection.svg").is_file());
    // Regression bound on today's 2.995 mm (3.806 without approach terms).
    assert!(vac <= 3.0, "cv validation {vac} mm");
    eprintln!(
        "tiago: 4 markers train {tr4:.3} / valid {va4:.3} mm (marker 1 {va4_m1:.3}, approach {chosen4:?}); marker 1 train {tr:.3} / valid {va:.3} mm (approach {chosen1:?}; old default {vao:.3}, rank only {va0:.3}); 4 markers cv {} train {trc:.3} / valid {vac:.3} mm",
        rc["selection"]["chosen"]
    );
}

/// The refusal the new user met (issue 25 item 3): TIAGo with code 00111
/// and every numerically identifiable parameter stops on `j6.compliance`
/// with the advice of an elasticity (masses, payload, stiffness units — not
/// the geometry's), in its SI unit, and writes a report marked failed for
/// the diagnosis, without a calibrated description.
#[test]
fn a_refused_elasticity_gets_elasticity_advice_and_a_failed_report() {
    let Some(dir) = common::dataset("tiago_mocap") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let urdf = dir.join("tiago_48_schunk.urdf");
    let data = dir.join("qualisys_2021-11-30_static_postures.csv");
    let (ok, _, stderr) = common::bench(&[
        "calibrate",
        "--robot",
        common::s(&urdf),
        "--tip",
        "wrist_ft_tool_link",
        "--data",
        common::s(&data),
        "--groups",
        "00111",
        "--select",
        "rank",
        "--out",
        common::s(&out),
    ]);
    assert!(!ok, "{stderr}");
    assert!(
        stderr.contains("j6.compliance by") && stderr.contains("rad/(N·m)"),
        "{stderr}"
    );
    assert!(
        stderr.contains("masses") && stderr.contains("stiffness units"),
        "{stderr}"
    );
    assert!(!stderr.contains("axis direction"), "{stderr}");
    let r = common::report(&out);
    assert_eq!(r["status"], "failed");
    assert_eq!(r["groups"], "00111");
    assert_eq!(r["select"], "rank");
    assert!(r["error"].as_str().unwrap().contains("j6.compliance"));
    assert!(!out.join("calibrated.toml").exists() && !out.join("calibrated.urdf").exists());
}

/// One naming rule for measured points (docs/guide/calibrate.md, "Measured points are named
/// by one rule"): a URDF names none, so each is `point{k}` after its file
/// columns, alone or with others — in the parameters, `calibrated.urdf`'s
/// links and the warnings.
#[test]
fn measured_points_are_named_after_their_file_columns() {
    let Some(dir) = common::dataset("tiago_mocap") else {
        return;
    };
    let train = dir.join("qualisys_2021-11-30_static_postures.csv");
    let valid = dir.join("qualisys_2021-11-26_static_postures.csv");
    let tmp = tempfile::tempdir().unwrap();
    for (points, names) in [
        ("1", vec!["point1"]),
        ("3", vec!["point3"]),
        ("2,4", vec!["point2", "point4"]),
        ("1,2,3,4", vec!["point1", "point2", "point3", "point4"]),
    ] {
        let out = tmp.path().join(points.replace(',', "_"));
        let r = calibrate(
            &dir,
            &train,
            &valid,
            &out,
            &["--points", points, "--groups", "00001", "--approach", "off"],
        );
        let tools: Vec<String> = r["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|p| {
                p["name"]
                    .as_str()?
                    .strip_prefix("tool.")?
                    .strip_suffix(".x")
            })
            .map(str::to_string)
            .collect();
        assert_eq!(tools, names, "--points {points}");
        let urdf = std::fs::read_to_string(out.join("calibrated.urdf")).unwrap();
        for n in &names {
            assert!(
                urdf.contains(&format!("<link name=\"{n}_measured\"/>")),
                "{n}"
            );
        }
        let links = urdf
            .lines()
            .filter(|l| l.contains("<link name=") && l.contains("_measured\"/>"))
            .count();
        assert_eq!(links, names.len());
        let worst = r["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .find(|w| w["kind"] == "worst_points")
            .expect("worst_points warning");
        let message = worst["message"].as_str().unwrap();
        assert!(
            names.iter().any(|n| message.contains(&format!(" {n} "))),
            "{message}"
        );
        assert!(!message.contains(" point 1 "), "{message}");
    }
}
