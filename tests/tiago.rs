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

    // All four markers: 4R·7 + 2P + 3 + 3·3 extra points = 42 identifiable,
    // every one significant with four markers' residuals.
    let r = calibrate(&dir, &train, &valid, &tmp.path().join("all"), &[]);
    assert_eq!(r["rank"], 42);
    let (tr4, va4) = rms(&r);
    assert!(va4 < 4.3, "four markers: validation {va4} mm");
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

    // Marker 1 alone, as in the published figures: base registration only
    // reproduces them (3.37 / 4.87 mm), which checks URDF import and registration.
    let (t1, v1) = (tmp.path().join("t1.csv"), tmp.path().join("v1.csv"));
    one_marker(&train, 1, &t1);
    one_marker(&valid, 1, &v1);
    let r = calibrate(&dir, &t1, &v1, &tmp.path().join("m1"), &[]);
    let before_t = r["identification"]["before"]["rms_mm"].as_f64().unwrap();
    let before_v = r["verification"]["before"]["rms_mm"].as_f64().unwrap();
    assert!((before_t - 3.37).abs() < 0.01, "{before_t}");
    assert!((before_v - 4.87).abs() < 0.01, "{before_v}");
    // Default (statistically supported rank): the two wrist twists whose
    // predicted standard deviations exceed twice the plausible 1° are dropped;
    // FIGAROH (31 parameters): 1.64 / 3.07 mm.
    assert_eq!(not_significant(&r), ["j6.alpha", "j7.alpha"]);
    assert_eq!(r["rank"], 31);
    let (tr, va) = rms(&r);
    assert!(tr <= 1.70, "training RMS {tr} mm");
    assert!(va <= 3.07, "validation RMS {va} mm");
    // The numerical rank alone keeps all 33 and extrapolates (4.17 mm).
    let r0 = calibrate(
        &dir,
        &t1,
        &v1,
        &tmp.path().join("m1r"),
        &["--select", "rank"],
    );
    assert_eq!(r0["rank"], 33);
    let (_, va0) = rms(&r0);
    assert!(va0 > 4.0, "numerical rank: validation {va0} mm");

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
    assert!(vac < 3.9, "cv validation {vac} mm");
    eprintln!(
        "tiago: 4 markers train {tr4:.3} / valid {va4:.3} mm; marker 1 train {tr:.3} / valid {va:.3} mm (rank only {va0:.3}); 4 markers cv {} train {trc:.3} / valid {vac:.3} mm",
        rc["selection"]["chosen"]
    );
}
