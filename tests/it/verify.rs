//! `bench verify`: a calibrated robot checked on other data with the base
//! frame and points re-registered, and the drift test of the joint offsets.

use crate::common;

use std::path::Path;

/// The rows of a dataset file with `split = verif`, joint `q3` shifted by
/// `dq3` (rad): a joint re-homed since the calibration.
fn verification_rows(src: &Path, dq3: f64, out: &Path) {
    let mut rdr = csv::Reader::from_path(src).unwrap();
    let h = rdr.headers().unwrap().clone();
    let (split, q3) = (
        h.iter().position(|c| c == "split").unwrap(),
        h.iter().position(|c| c == "q3").unwrap(),
    );
    let mut w = csv::Writer::from_path(out).unwrap();
    w.write_record(&h).unwrap();
    for r in rdr.records() {
        let r = r.unwrap();
        if &r[split] != "verif" {
            continue;
        }
        let mut row: Vec<String> = r.iter().map(str::to_string).collect();
        row[q3] = format!("{:?}", row[q3].parse::<f64>().unwrap() + dq3);
        w.write_record(&row).unwrap();
    }
    w.flush().unwrap();
}

fn run(args: &[&str]) -> serde_json::Value {
    let (ok, stdout, stderr) = common::bench(args);
    assert!(ok, "{stderr}");
    eprint!("{stdout}");
    let out = args[args.iter().position(|a| *a == "--out").unwrap() + 1];
    common::report(Path::new(out))
}

fn flagged(r: &serde_json::Value) -> Vec<String> {
    r["drift"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["flagged"] == true)
        .map(|d| d["joint"].as_str().unwrap().to_string())
        .collect()
}

/// kr150: verified on its own verification rows, re-registered, the
/// calibration gives calibrate's figure (0.0368 mm) to within the
/// re-registration's gain and no offset drifts; with joint 3's values
/// shifted by +0.05°, the drift test names joint 3 and only it, and asks
/// for −0.05°.
#[test]
fn kr150_verification_and_drift_test() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let urdf = dir.join("kr150_like.urdf");
    let data = dir.join("six_axis_200.csv");
    let cal = t.join("cal");
    let rc = run(&[
        "calibrate",
        "--robot",
        urdf.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--out",
        cal.to_str().unwrap(),
    ]);
    let cal_rms = rc["verification"]["after"]["rms_mm"].as_f64().unwrap();
    let clean = t.join("verif.csv");
    verification_rows(&data, 0.0, &clean);
    let v = run(&[
        "verify",
        "--calibrated",
        cal.to_str().unwrap(),
        "--data",
        clean.to_str().unwrap(),
        "--nominal",
        urdf.to_str().unwrap(),
        "--out",
        t.join("v").to_str().unwrap(),
    ]);
    let rms = v["calibrated"]["rms_mm"].as_f64().unwrap();
    let nominal = v["nominal"]["rms_mm"].as_f64().unwrap();
    assert_eq!(v["calibrated"]["poses"], 100);
    assert!(
        rms <= cal_rms && rms > 0.98 * cal_rms,
        "{rms} vs calibrate's {cal_rms} mm"
    );
    assert!(nominal > 50.0 * rms, "nominal {nominal} mm");
    assert!(flagged(&v).is_empty(), "{:?}", v["drift"]);
    for f in ["report.json", "report.md", "residuals.csv"] {
        assert!(t.join("v").join(f).is_file(), "{f}");
    }

    let shifted = t.join("verif_q3.csv");
    verification_rows(&data, 0.05f64.to_radians(), &shifted);
    let d = run(&[
        "verify",
        "--calibrated",
        cal.join("calibrated.toml").to_str().unwrap(),
        "--data",
        shifted.to_str().unwrap(),
        "--out",
        t.join("d").to_str().unwrap(),
    ]);
    assert_eq!(flagged(&d), ["joint3"]);
    let j3 = &d["drift"][2];
    let change = j3["change"].as_f64().unwrap().to_degrees();
    assert!((change + 0.05).abs() < 0.002, "joint 3 moves {change}°");
    assert!(
        d["warnings"][0].as_str().unwrap().contains("joint3"),
        "{:?}",
        d["warnings"]
    );
    eprintln!(
        "kr150 verify: {rms:.4} mm (calibrate {cal_rms:.4}, nominal {nominal:.4}); joint 3 +0.05° found as {change:+.4}°"
    );
}

/// TIAGo identified on 2021-11-30 (marker 1) and verified on 2021-11-26
/// re-registered: the calibration still beats the nominal robot by far.
#[test]
fn tiago_verified_on_another_day() {
    let Some(dir) = common::dataset("tiago_mocap") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let urdf = dir.join("tiago_48_schunk.urdf");
    let cal = t.join("cal");
    run(&[
        "calibrate",
        "--robot",
        urdf.to_str().unwrap(),
        "--tip",
        "wrist_ft_tool_link",
        "--data",
        dir.join("qualisys_2021-11-30_static_postures.csv")
            .to_str()
            .unwrap(),
        "--points",
        "1",
        "--out",
        cal.to_str().unwrap(),
    ]);
    let v = run(&[
        "verify",
        "--calibrated",
        cal.to_str().unwrap(),
        "--data",
        dir.join("qualisys_2021-11-26_static_postures.csv")
            .to_str()
            .unwrap(),
        "--points",
        "1",
        "--nominal",
        urdf.to_str().unwrap(),
        "--tip",
        "wrist_ft_tool_link",
        "--out",
        t.join("v").to_str().unwrap(),
    ]);
    let rms = v["calibrated"]["rms_mm"].as_f64().unwrap();
    let nominal = v["nominal"]["rms_mm"].as_f64().unwrap();
    assert_eq!(v["calibrated"]["poses"], 62);
    // Regression bounds on today's 1.733 mm (nominal 4.272 mm).
    assert!(rms <= 1.75, "calibrated, re-registered: {rms} mm");
    assert!(nominal > 2.0 * rms, "nominal {nominal} mm");
    eprintln!(
        "tiago verify: {rms:.4} mm, nominal {nominal:.4} mm, drift {:?}",
        flagged(&v)
    );
}

/// A point count that does not match the calibrated robot is a one-line
/// error naming the file, and nothing is written.
#[test]
fn wrong_point_count_is_refused() {
    let Some(dir) = common::dataset("tiago_mocap") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let urdf = dir.join("tiago_48_schunk.urdf");
    let train = dir.join("qualisys_2021-11-30_static_postures.csv");
    let cal = t.join("cal");
    run(&[
        "calibrate",
        "--robot",
        urdf.to_str().unwrap(),
        "--tip",
        "wrist_ft_tool_link",
        "--data",
        train.to_str().unwrap(),
        "--points",
        "1",
        "--out",
        cal.to_str().unwrap(),
    ]);
    let out = t.join("v");
    let (ok, _, stderr) = common::bench(&[
        "verify",
        "--calibrated",
        cal.to_str().unwrap(),
        "--data",
        train.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("4 measured points per pose") && stderr.contains("--points"),
        "{stderr}"
    );
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(!out.exists());
}

/// `bench verify` refuses to write into the calibration's own directory (a
/// mixed set), and a calibrated.toml edited to other joints than its
/// report.json calibrated.
#[test]
fn verify_refuses_its_own_directory_and_an_edited_description() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let cal = tmp.path().join("cal");
    let data = root.join("scenarios/data/six_axis_demo.csv");
    let (ok, _, err) = common::bench(&[
        "calibrate",
        "--robot",
        root.join("scenarios/robots/six_axis_kinematic.toml")
            .to_str()
            .unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--groups",
        "00001",
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let before = std::fs::read_to_string(cal.join("report.json")).unwrap();
    let (ok, _, err) = common::bench(&[
        "verify",
        "--calibrated",
        cal.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("that is the calibration's directory"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(cal.join("report.json")).unwrap(),
        before
    );
    // The last joint removed from calibrated.toml.
    let text = std::fs::read_to_string(cal.join("calibrated.toml")).unwrap();
    let last = text.rfind("[[joints]]").unwrap();
    let tool = text.find("[[tool]]").unwrap();
    let edited = format!("{}{}", &text[..last], &text[tool..]);
    std::fs::write(cal.join("calibrated.toml"), edited).unwrap();
    let out = tmp.path().join("v");
    let (ok, _, err) = common::bench(&[
        "verify",
        "--calibrated",
        cal.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("5 joints, but the calibration's report.json beside it calibrated 6"),
        "{err}"
    );
    assert!(!out.exists());
}

/// The kr150 data set calibrated by default into `t/cal`: the data file
/// and the calibration's directory.
fn calibrated_kr150(dir: &Path, t: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let data = dir.join("six_axis_200.csv");
    let cal = t.join("cal");
    run(&[
        "calibrate",
        "--robot",
        dir.join("kr150_like.urdf").to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--out",
        cal.to_str().unwrap(),
    ]);
    (data, cal)
}

/// A gross error in the new data (one point 12 mm off): flagged by its
/// studentized residual as `calibrate` flags them, named by file line and
/// point, the figure given without it beside the figure with it; no joint
/// drifts.
#[test]
fn a_gross_error_in_the_new_data_is_flagged() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let (data, cal) = calibrated_kr150(&dir, t);
    let clean = t.join("verif.csv");
    verification_rows(&data, 0.0, &clean);
    // Row 10 of the file (line 11): x + 12 mm.
    let text = std::fs::read_to_string(&clean).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let x1 = header.iter().position(|c| *c == "x").unwrap();
    let mut cells: Vec<String> = lines[10].split(',').map(str::to_string).collect();
    cells[x1] = format!("{:?}", cells[x1].parse::<f64>().unwrap() + 0.012);
    lines[10] = cells.join(",");
    let bad = t.join("gross.csv");
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let v = run(&[
        "verify",
        "--calibrated",
        cal.to_str().unwrap(),
        "--data",
        bad.to_str().unwrap(),
        "--out",
        t.join("v").to_str().unwrap(),
    ]);
    let outliers = v["outliers"].as_array().unwrap();
    assert_eq!(outliers.len(), 1, "{outliers:?}");
    assert_eq!(outliers[0]["line"], 11);
    assert_eq!(outliers[0]["point"], 1);
    assert!(
        outliers[0]["residual_mm"].as_f64().unwrap() > 8.0,
        "{outliers:?}"
    );
    let with = v["calibrated"]["rms_mm"].as_f64().unwrap();
    let without = v["without_outliers"]["rms_mm"].as_f64().unwrap();
    assert!(without < 0.1 * with, "{without} vs {with}");
    assert!(flagged(&v).is_empty(), "{:?}", v["drift"]);
    let w = v["warnings"][0].as_str().unwrap();
    assert!(
        w.contains("looks like a gross error")
            && w.contains("gross.csv:11 point 1")
            && w.contains("without it"),
        "{w}"
    );
    let md = std::fs::read_to_string(t.join("v").join("report.md")).unwrap();
    assert!(
        md.contains("calibrated, without the 1 flagged point"),
        "{md}"
    );
    // The clean data flag nothing.
    let c = run(&[
        "verify",
        "--calibrated",
        cal.to_str().unwrap(),
        "--data",
        clean.to_str().unwrap(),
        "--out",
        t.join("c").to_str().unwrap(),
    ]);
    assert_eq!(c["outliers"].as_array().unwrap().len(), 0);
    assert!(c["without_outliers"].is_null());
}

/// New data read in the wrong length unit are refused as `calibrate`
/// refuses them (they verified at 1247 mm with "drifts" of tens of
/// degrees): one line naming `--length-unit`, nothing written.
#[test]
fn a_wrong_length_unit_is_refused() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let (data, cal) = calibrated_kr150(&dir, t);
    let rows = t.join("verif.csv");
    verification_rows(&data, 0.0, &rows);
    let out = t.join("v");
    let (ok, _, err) = common::bench(&[
        "verify",
        "--calibrated",
        cal.to_str().unwrap(),
        "--data",
        rows.to_str().unwrap(),
        "--length-unit",
        "mm",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("--length-unit"), "{err}");
    assert!(!out.exists());
}
