//! Acceptance on `../shared/data/abb_irb120_laser_tracker` (real robot, laser
//! tracker): identify on poses 0–199 with all three reflectors, verify on
//! 200–999, through the `bench calibrate` command line.

use crate::common;

use std::path::Path;

/// Writes the dataset as a `bench calibrate` CSV (degrees, mm).
fn write_csv(dir: &Path, joints: &str, out: &Path) {
    let j = common::read_table(&dir.join(joints));
    let s: Vec<Vec<Vec<String>>> = (1..=3)
        .map(|k| common::read_table(&dir.join(format!("measured_SMR_{k}.txt"))))
        .collect();
    let mut text = String::from("q1,q2,q3,q4,q5,q6,x1,y1,z1,x2,y2,z2,x3,y3,z3,split\n");
    for i in 0..j.len() {
        let mut row = j[i].clone();
        for sk in &s {
            row.extend(sk[i].iter().cloned());
        }
        row.push(if i < 200 { "ident" } else { "verif" }.to_string());
        text.push_str(&row.join(","));
        text.push('\n');
    }
    std::fs::write(out, text).unwrap();
}

fn run(dir: &Path, joints: &str, tmp: &Path, extra: &[&str]) -> serde_json::Value {
    let urdf = dir.join("irb120.urdf");
    run_with(dir, joints, tmp, urdf.to_str().unwrap(), "kinematic", extra)
}

fn run_with(
    dir: &Path,
    joints: &str,
    tmp: &Path,
    robot: &str,
    groups: &str,
    extra: &[&str],
) -> serde_json::Value {
    let csv = tmp.join(format!("{joints}.csv"));
    write_csv(dir, joints, &csv);
    let out = tmp.join(format!("out_{joints}_{groups}{}", extra.join("")));
    let mut args = vec![
        "calibrate",
        "--robot",
        robot,
        "--groups",
        groups,
        "--data",
        csv.to_str().unwrap(),
        "--length-unit",
        "mm",
        "--angle-unit",
        "deg",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (ok, stdout, stderr) = common::bench(&args);
    assert!(ok, "{stderr}");
    eprint!("{stdout}");
    for f in [
        "report.json",
        "report.md",
        "calibrated.toml",
        "residuals.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    // A URDF holds geometry only: written as the patched source URDF, or
    // from a TOML for a purely kinematic calibration.
    let r = common::report(&out);
    assert_eq!(
        out.join("calibrated.urdf").is_file(),
        robot.ends_with(".urdf") || r["purely_kinematic"] == true
    );
    r
}

#[test]
fn irb120_geometric_calibration_matches_the_reference() {
    let Some(dir) = common::dataset("abb_irb120_laser_tracker") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let r = run(&dir, "commanded_joints.txt", tmp.path(), &[]);
    // The 33 identifiable kinematic parameters, plus the approach-direction
    // terms the training poses support.
    let approach = r["approach"]["chosen"].as_array().unwrap().len();
    assert_eq!(
        r["rank"],
        33 + approach,
        "the 33 identifiable parameters and {approach} approach term(s)"
    );
    assert_eq!(r["converged"], true);
    let v = &r["verification"];
    let after = v["after"]["rms_mm"].as_f64().unwrap();
    let before = v["before"]["rms_mm"].as_f64().unwrap();
    assert_eq!(v["after"]["poses"], 800);
    assert_eq!(v["after"]["points"], 2400);
    // Reference (dataset README): before 0.864, geometric 0.290 mm RMS, given
    // to the µm; the least-squares optimum of the same model is unique.
    assert!((before - 0.864).abs() < 0.0015, "before {before}");
    assert!(after <= 0.2905, "geometric verification RMS {after} mm");

    assert_eq!(r["step"]["flagged"], false, "{}", r["step"]);
    // Without approach terms the commanded joints give the same figure.
    let off = run(
        &dir,
        "commanded_joints.txt",
        tmp.path(),
        &["--approach", "off"],
    );
    assert_eq!(off["rank"], 33);
    let after_off = off["verification"]["after"]["rms_mm"].as_f64().unwrap();
    assert!(
        after_off <= 0.2905,
        "geometric verification RMS {after_off} mm"
    );

    // Read-back joints: limited to about 0.6 mm by the read-back lag.
    let m = run(
        &dir,
        "measured_joints.txt",
        tmp.path(),
        &["--approach", "off"],
    );
    let after_m = m["verification"]["after"]["rms_mm"].as_f64().unwrap();
    assert!(
        after_m > 1.8 * after,
        "read-back joints are worse: {after_m} mm"
    );
    // The approach-direction terms absorb part of the lag: joint 1 gets one,
    // the verification improves and its previous-move effect is no longer
    // flagged.
    let a = run(&dir, "measured_joints.txt", tmp.path(), &[]);
    let after_a = a["verification"]["after"]["rms_mm"].as_f64().unwrap();
    let chosen: Vec<&str> = a["approach"]["chosen"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(chosen.contains(&"joint1"), "{chosen:?}");
    assert_eq!(a["step"]["flagged"], false, "{}", a["step"]);
    assert!(
        after_a < 0.95 * after_m,
        "read-back with approach terms {after_a} mm vs {after_m}"
    );
    eprintln!(
        "irb120: commanded {after:.4} mm ({approach} approach term(s)), off {after_off:.4} mm; read-back {after_m:.4} mm, with approach terms {chosen:?} {after_a:.4} mm"
    );
    // Residual diagnostics (previous-move effect): the read-back joints, read
    // before the arm has settled, lag their moves; the commanded ones do not.
    let flagged = |r: &serde_json::Value| -> Vec<String> {
        r["diagnostics"]["previous_move"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| d["flagged"] == true)
            .map(|d| d["joint"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(
        flagged(&r).is_empty(),
        "commanded joints flagged: {:?}",
        flagged(&r)
    );
    assert!(
        flagged(&m).contains(&"joint1".to_string()),
        "read-back joints not flagged: {:#?}",
        m["diagnostics"]["previous_move"]
    );
    let kinds = |r: &serde_json::Value| -> Vec<String> {
        r["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w["kind"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(kinds(&m).contains(&"previous_move".to_string()));
    assert!(!kinds(&r).contains(&"previous_move".to_string()));
    eprintln!(
        "irb120: commanded {after:.4} mm, read-back {after_m:.4} mm; read-back flagged {:?}",
        flagged(&m)
    );
}

/// Joint elasticity (estimated IRB 120 masses, `scenarios/robots/abb_irb120.toml`)
/// brings the verification RMS to or below the independent reference of
/// 0.143 mm; joint 1 (vertical) is found unidentifiable by the rank analysis.
#[test]
fn irb120_joint_elasticity_reaches_the_reference() {
    let Some(dir) = common::dataset("abb_irb120_laser_tracker") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let robot =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/abb_irb120.toml");
    let r = run_with(
        &dir,
        "commanded_joints.txt",
        tmp.path(),
        robot.to_str().unwrap(),
        "kinematic,joint_elasticity",
        &[],
    );
    assert_eq!(r["code"], "00101");
    assert_eq!(
        r["groups"],
        serde_json::json!(["kinematic", "joint_elasticity"])
    );
    let after = r["verification"]["after"]["rms_mm"].as_f64().unwrap();
    assert!(
        after <= 0.137,
        "verification RMS with joint elasticity {after} mm"
    );
    let un: Vec<&str> = r["unidentifiable"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(un.contains(&"j1.compliance"), "{un:?}");
    let kinds = |r: &serde_json::Value| -> Vec<String> {
        r["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w["kind"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(!kinds(&r).contains(&"no_masses".to_string()));
    // The dataset's URDF has no <inertial>: the same code says why its
    // compliances cannot be identified, and how to add masses.
    let urdf = dir.join("irb120.urdf");
    let nm = run_with(
        &dir,
        "commanded_joints.txt",
        tmp.path(),
        urdf.to_str().unwrap(),
        "00101",
        &[],
    );
    assert!(
        kinds(&nm).contains(&"no_masses".to_string()),
        "{}",
        nm["warnings"]
    );
    let w = nm["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|w| w["kind"] == "no_masses")
        .unwrap();
    assert!(
        w["message"].as_str().unwrap().contains("bench describe"),
        "{w}"
    );
    // calibrated.toml carries every group: reloaded, its "before" (base and
    // reflectors re-registered) reproduces the elastic calibration, to the
    // second-order change of the loads, which are computed from the nominal
    // (now the calibrated) geometry: ~0.1 µm here.
    let cal = tmp
        .path()
        .join("out_commanded_joints.txt_kinematic,joint_elasticity/calibrated.toml");
    let again = run_with(
        &dir,
        "commanded_joints.txt",
        tmp.path(),
        cal.to_str().unwrap(),
        "00000",
        &[],
    );
    let before = again["verification"]["before"]["rms_mm"].as_f64().unwrap();
    assert!(
        (before - after).abs() < 1e-3,
        "reloaded {before} mm vs calibrated {after} mm"
    );
    eprintln!("irb120 00101: verification RMS {after:.4} mm; reloaded {before:.4} mm");
}

/// Warnings quote joint values in the file's units and name `file:line`:
/// the ABB set in degrees and mm, identified on one file and verified on
/// another, extrapolates (joint 5 beyond the identification range) and
/// lists its worst points — on stderr and in `report.json`.
#[test]
fn warnings_quote_the_file_units_and_name_file_and_line() {
    let Some(dir) = common::dataset("abb_irb120_laser_tracker") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let all = tmp.path().join("all.csv");
    write_csv(&dir, "measured_joints.txt", &all);
    let text = std::fs::read_to_string(&all).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().trim_end_matches(",split");
    let (mut ident, mut verif) = (format!("{head}\n"), format!("{head}\n"));
    for l in lines {
        let (row, split) = l.rsplit_once(',').unwrap();
        let f = if split == "ident" {
            &mut ident
        } else {
            &mut verif
        };
        f.push_str(row);
        f.push('\n');
    }
    let (data, check) = (tmp.path().join("ident.csv"), tmp.path().join("check.csv"));
    std::fs::write(&data, ident).unwrap();
    std::fs::write(&check, verif).unwrap();
    let out = tmp.path().join("out");
    let urdf = dir.join("irb120.urdf");
    let (ok, _, stderr) = common::bench(&[
        "calibrate",
        "--robot",
        common::s(&urdf),
        "--groups",
        "00001",
        "--data",
        common::s(&data),
        "--verify",
        common::s(&check),
        "--length-unit",
        "mm",
        "--angle-unit",
        "deg",
        "--out",
        common::s(&out),
    ]);
    assert!(ok, "{stderr}");
    let check_name = common::s(&check).to_string();
    // stderr: file:line and degrees.
    let extrapolation = stderr
        .lines()
        .find(|l| l.contains("outside the identification poses' range"))
        .unwrap_or_else(|| panic!("no extrapolation warning: {stderr}"));
    assert!(
        extrapolation.contains(&format!("{check_name}:"))
            && extrapolation.contains(" deg outside ["),
        "{extrapolation}"
    );
    assert!(
        stderr.contains(&format!(
            "worst predicted verification points: {check_name}:"
        )),
        "{stderr}"
    );
    // report.json: the file of every pose, the value in the file's unit.
    let r = common::report(&out);
    let w = r["warnings"].as_array().unwrap();
    let ex = w.iter().find(|x| x["kind"] == "extrapolation").unwrap();
    for pose in ex["poses"].as_array().unwrap() {
        assert_eq!(pose["file"], check_name.as_str());
        assert_eq!(pose["in_file"]["unit"], "deg");
        let (si, deg) = (
            pose["value"].as_f64().unwrap(),
            pose["in_file"]["value"].as_f64().unwrap(),
        );
        assert!(
            (si.to_degrees() - deg).abs() < 1e-9,
            "{si} rad vs {deg} deg"
        );
        // The value is the one in the CSV at that line (degrees).
        let line = pose["line"].as_u64().unwrap() as usize;
        let row = std::fs::read_to_string(&check).unwrap();
        let row = row.lines().nth(line - 1).unwrap();
        let joint: usize = pose["joint"].as_str().unwrap()["joint".len()..]
            .parse()
            .unwrap();
        let csv_value: f64 = row.split(',').nth(joint - 1).unwrap().parse().unwrap();
        assert!(
            (csv_value - deg).abs() < 1e-9,
            "line {line}: {csv_value} vs {deg}"
        );
    }
    let worst = w.iter().find(|x| x["kind"] == "worst_points").unwrap();
    assert_eq!(worst["points"][0]["file"], check_name.as_str());
}

/// `--points 3` (the third reflector alone): the outputs name it by the
/// file's number — `residuals.csv`'s `point` column of `calibrate` and of
/// `verify` says 3, as `point3_measured` and the warnings do.
#[test]
fn one_chosen_point_keeps_its_file_number_in_the_residuals() {
    let Some(dir) = common::dataset("abb_irb120_laser_tracker") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let r = run(&dir, "commanded_joints.txt", tmp.path(), &["--points", "3"]);
    assert_eq!(
        r["identification"]["points"], 200,
        "{}",
        r["identification"]
    );
    let out = tmp
        .path()
        .join("out_commanded_joints.txt_kinematic--points3");
    let points = |csv: &Path, col: usize| -> Vec<String> {
        std::fs::read_to_string(csv)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(col).unwrap().to_string())
            .collect()
    };
    let p = points(&out.join("residuals.csv"), 2);
    assert_eq!(p.len(), 1000);
    assert!(p.iter().all(|k| k == "3"), "{:?}", &p[..3]);
    let csv = tmp.path().join("commanded_joints.txt.csv");
    let ver = tmp.path().join("ver");
    let (ok, _, err) = common::bench(&[
        "verify",
        "--calibrated",
        out.to_str().unwrap(),
        "--data",
        csv.to_str().unwrap(),
        "--length-unit",
        "mm",
        "--angle-unit",
        "deg",
        "--points",
        "3",
        "--out",
        ver.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let p = points(&ver.join("residuals.csv"), 1);
    assert_eq!(p.len(), 1000);
    assert!(p.iter().all(|k| k == "3"), "{:?}", &p[..3]);
}
