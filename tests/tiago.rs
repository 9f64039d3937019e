//! Acceptance on `../shared/data/tiago_mocap` (real robot, motion capture,
//! URDF with a prismatic torso and 7 revolute joints, 4 markers): identify on
//! the training file, verify on the validation file.

mod common;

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

fn calibrate(dir: &Path, train: &Path, valid: &Path, out: &Path) -> serde_json::Value {
    let urdf = dir.join("tiago_48_schunk.urdf");
    let (ok, stdout, stderr) = common::bench(&[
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
    ]);
    assert!(ok, "{stderr}");
    eprint!("{stdout}");
    common::report(out)
}

#[test]
fn tiago_kinematic_calibration() {
    let Some(dir) = common::dataset("tiago_mocap") else {
        return;
    };
    let train = dir.join("qualisys_2021-11-30_static_postures.csv");
    let valid = dir.join("qualisys_2021-11-26_static_postures.csv");
    let tmp = tempfile::tempdir().unwrap();

    // All four markers: 4R·7 + 2P + 3 + 3·3 extra points = 42 identifiable.
    let r = calibrate(&dir, &train, &valid, &tmp.path().join("all"));
    assert_eq!(r["rank"], 42);
    let (tr4, va4) = (
        r["identification"]["rms_mm"].as_f64().unwrap(),
        r["verification"]["after"]["rms_mm"].as_f64().unwrap(),
    );

    // Marker 1 alone, as in the published figures: base registration only
    // reproduces them (3.37 / 4.87 mm), which checks URDF import and registration.
    let (t1, v1) = (tmp.path().join("t1.csv"), tmp.path().join("v1.csv"));
    one_marker(&train, 1, &t1);
    one_marker(&valid, 1, &v1);
    let r = calibrate(&dir, &t1, &v1, &tmp.path().join("m1"));
    assert_eq!(r["rank"], 33);
    let before_t = r["identification"]["before"]["rms_mm"].as_f64().unwrap();
    let before_v = r["verification"]["before"]["rms_mm"].as_f64().unwrap();
    assert!((before_t - 3.37).abs() < 0.01, "{before_t}");
    assert!((before_v - 4.87).abs() < 0.01, "{before_v}");
    let tr = r["identification"]["rms_mm"].as_f64().unwrap();
    let va = r["verification"]["after"]["rms_mm"].as_f64().unwrap();
    // Training at or below the published full-parameter 1.64 mm.
    assert!(tr <= 1.64, "training RMS {tr} mm");
    // Validation does NOT reach the published 3.07 mm: two validation poses
    // outside the training range (lines 2 and 6 of the file) are predicted
    // 16–21 mm off; see results/real/tiago.md. Regression bound on today's value.
    assert!(va < 4.3, "validation RMS {va} mm");
    eprintln!(
        "tiago: 4 markers train {tr4:.3} / valid {va4:.3} mm; marker 1 train {tr:.3} / valid {va:.3} mm"
    );
}
