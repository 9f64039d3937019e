//! Acceptance on `../shared/data/kr150_synthetic` (known truth).
//!
//! The true parameters are given in another parameterisation (modified DH with
//! a different base convention), so they are compared in calbench's own: the
//! model is fitted to the noise-free true kinematics with the same gauge (the
//! parameters found unidentifiable stay at the same values), which gives the
//! true value of every identified parameter in calbench's parameterisation.

use crate::common;

use calbench::identify::options::CalibrateOptions;
use calbench::identify::pipeline::calibrate;
use calbench::identify::solve::problem::{Observation, error_norms};
use calbench::io::measurements::{Split, Units, read_csv};
use calbench::model::KinematicModel;
use calbench::model::robot_toml::load_robot;
use calbench::model::transform::{Axis, Elementary, Frame};
use nalgebra::Point3;
use serde_json::Value;

/// The dataset's convention: `Trans(x,y,z) Rz Ry Rx · Π Rx(α) Tx(a) Ry(β) Rz(θ+q) Tz(d) · t`.
fn true_point(truth: &Value, q: &[f64]) -> Point3<f64> {
    let b = &truth["base"];
    let g = |v: &Value, k: &str| v[k].as_f64().unwrap();
    let mut f = Frame::identity()
        .then(Elementary::Trans(Axis::X), g(b, "x"))
        .then(Elementary::Trans(Axis::Y), g(b, "y"))
        .then(Elementary::Trans(Axis::Z), g(b, "z"))
        .then(Elementary::Rot(Axis::Z), g(b, "rz"))
        .then(Elementary::Rot(Axis::Y), g(b, "ry"))
        .then(Elementary::Rot(Axis::X), g(b, "rx"));
    for (i, j) in truth["joints"].as_array().unwrap().iter().enumerate() {
        f = f
            .then(Elementary::Rot(Axis::X), g(j, "alpha"))
            .then(Elementary::Trans(Axis::X), g(j, "a"))
            .then(Elementary::Rot(Axis::Y), g(j, "beta"))
            .then(Elementary::Rot(Axis::Z), g(j, "theta") + q[i])
            .then(Elementary::Trans(Axis::Z), g(j, "d"));
    }
    let t = &truth["tool"];
    f.transform_point(&Point3::new(g(t, "tx"), g(t, "ty"), g(t, "tz")))
}

#[test]
fn kr150_rank_accuracy_and_parameters_within_3_sigma() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let poly = load_robot(&dir.join("kr150_like.urdf"), None, None).unwrap();
    let data = read_csv(&dir.join("six_axis_200.csv"), &poly, Units::default()).unwrap();
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("six_axis_200.json")).unwrap())
            .unwrap();
    let (ident, verif) = (data.of(Split::Ident), data.of(Split::Verif));
    assert_eq!((ident.len(), verif.len()), (200, 100));
    let model = KinematicModel::from_polygon(poly);
    let cal = calibrate(model, &ident, &verif, &CalibrateOptions::default()).unwrap();
    let r = &cal.report;

    // Rank analysis with no hint: exactly 27 identifiable parameters.
    assert_eq!(r.rank, 27, "unidentifiable: {:?}", r.unidentifiable);
    assert_eq!(cal.gn.identified.len(), 27);
    assert!(r.converged, "{:?}", r.termination);
    // Of exactly dependent parameters the registration is identified and
    // the joint parameter reported (docs/guide/calibrate.md, "What `bench calibrate` does").
    assert_eq!(r.unidentifiable, ["j1.theta", "j1.d", "j6.theta"]);

    // Verification RMS 0.0368 mm (independent tools) within 2 %.
    let v = r.verification.as_ref().unwrap();
    assert!(
        (v.after.rms_mm - 0.0368).abs() <= 0.02 * 0.0368,
        "verification RMS {} mm",
        v.after.rms_mm
    );

    // Against the noise-free verification positions (results/real/kr150.md: 0.0079 mm RMS).
    let truth_xyz = json["verif_noise_free_xyz"].as_array().unwrap();
    let noise_free: Vec<Observation> = verif
        .iter()
        .zip(truth_xyz)
        .map(|(o, t)| {
            let t: Vec<f64> = t
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            Observation {
                q: o.q.clone(),
                points: vec![Some(Point3::new(t[0], t[1], t[2]))],
                line: o.line,
                approach: Vec::new(),
            }
        })
        .collect();
    let e = error_norms(&cal.model, &cal.p, &noise_free);
    let rms_true = (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt() * 1e3;
    assert!(
        rms_true < 0.012,
        "RMS against noise-free positions {rms_true} mm"
    );
    // The JSON's true model reproduces its own noise-free positions.
    for (o, t) in noise_free.iter().zip(truth_xyz) {
        let x = true_point(&json["true"], &o.q);
        let t: Vec<f64> = t
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!(
            (x - Point3::new(t[0], t[1], t[2])).norm() < 1e-9,
            "convention check"
        );
    }

    // True parameters in calbench's parameterisation and gauge: fit the model
    // (identified parameters only, the rest as calibrated) to noise-free true
    // positions at all 300 poses plus 300 more spread over the joint ranges.
    let mut poses: Vec<Vec<f64>> = ident.iter().chain(&verif).map(|o| o.q.clone()).collect();
    for i in 0..300 {
        let q: Vec<f64> = (0..6)
            .map(|j| {
                let lo = json["joint_limits_rad"]["min"][j].as_f64().unwrap();
                let hi = json["joint_limits_rad"]["max"][j].as_f64().unwrap();
                lo + (hi - lo) * (((i * 7 + j * 13) % 97) as f64 + 0.5) / 97.0
            })
            .collect();
        poses.push(q);
    }
    let exact: Vec<Observation> = poses
        .iter()
        .map(|q| Observation {
            q: q.clone(),
            points: vec![Some(true_point(&json["true"], q))],
            line: 0,
            approach: Vec::new(),
        })
        .collect();
    let truth = common::truth_in_gauge(&cal.model, &cal.p, &cal.gn.identified, &exact);
    let mut worst = (String::new(), 0.0);
    for &i in &cal.gn.identified {
        let p = &r.parameters[i];
        let z = (p.value - truth[i]).abs() / p.std.unwrap();
        if z > worst.1 {
            worst = (p.name.clone(), z);
        }
        assert!(
            z <= 3.0,
            "{}: identified {} true {} std {} ({z:.2} σ)",
            p.name,
            p.value,
            truth[i],
            p.std.unwrap()
        );
    }
    eprintln!(
        "kr150: rank {}, verification RMS {:.4} mm ({:.4} mm against noise-free), worst parameter {} at {:.2} σ",
        r.rank, v.after.rms_mm, rms_true, worst.0, worst.1
    );
}

/// `calibrated.toml` and `calibrated.urdf` are usable again as `--robot`, and
/// reproduce the calibrated predictions: their "before" model (base frame and
/// points re-registered) is as good as the calibrated one.
#[test]
fn calibrated_descriptions_round_trip_through_the_cli() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let urdf = dir.join("kr150_like.urdf");
    let csv = dir.join("six_axis_200.csv");
    let run = |robot: &str, out: &str| {
        let out = tmp.path().join(out);
        let (ok, _, stderr) = common::bench(&[
            "calibrate",
            "--robot",
            robot,
            "--data",
            csv.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{stderr}");
        (common::report(&out), out)
    };
    let (first, out) = run(urdf.to_str().unwrap(), "first");
    let after = first["verification"]["after"]["rms_mm"].as_f64().unwrap();
    for file in ["calibrated.toml", "calibrated.urdf"] {
        let (again, _) = run(out.join(file).to_str().unwrap(), file);
        let before = again["verification"]["before"]["rms_mm"].as_f64().unwrap();
        assert!(
            (before - after).abs() < 1e-6,
            "{file}: before {before} mm, calibrated {after} mm"
        );
    }
}

/// One measured coordinate of one identification pose corrupted by +50 mm
/// (a mis-sighted instrument): `report` names its line; `reject` removes it
/// and verifies within 5 % of the clean fit.
/// The kr150 model and its identification and verification rows.
fn kr150_rows(dir: &std::path::Path) -> (KinematicModel, Vec<Observation>, Vec<Observation>) {
    let poly = load_robot(&dir.join("kr150_like.urdf"), None, None).unwrap();
    let data = read_csv(&dir.join("six_axis_200.csv"), &poly, Units::default()).unwrap();
    let (ident, verif) = (data.of(Split::Ident), data.of(Split::Verif));
    (KinematicModel::from_polygon(poly), ident, verif)
}

#[test]
fn kr150_gross_error_is_flagged_and_rejected() {
    use calbench::identify::checks::outliers::OutlierMode;
    use calbench::identify::options::DataOrigin;
    use calbench::identify::pipeline::calibrate_from;
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let (model, mut ident, verif) = kr150_rows(&dir);
    let opts = CalibrateOptions::default();
    let origin = DataOrigin {
        source: "six_axis_200.csv".into(),
        ..DataOrigin::default()
    };
    let calibrate = |m, i: &[_], v: &[_], o: &CalibrateOptions| calibrate_from(m, i, v, o, &origin);
    let clean = calibrate(model.clone(), &ident, &verif, &opts).unwrap();
    assert!(
        clean.report.outliers.is_empty(),
        "{:?}",
        clean.report.outliers
    );
    let clean_rms = clean.report.verification.as_ref().unwrap().after.rms_mm;
    let bad = 117;
    let line = ident[bad].line;
    if let Some(p) = ident[bad].points[0].as_mut() {
        p.y += 0.050;
    }
    let reported = calibrate(model.clone(), &ident, &verif, &opts).unwrap();
    let r = &reported.report;
    assert_eq!(r.outliers.len(), 1, "{:?}", r.outliers);
    assert_eq!((r.outliers[0].line, r.outliers[0].point), (line, 1));
    assert_eq!(r.outliers[0].file, "six_axis_200.csv");
    assert!(!r.outliers[0].removed);
    assert!(r.warnings.iter().any(|w| w.kind == "outliers"));
    let corrupted_rms = r.verification.as_ref().unwrap().after.rms_mm;
    let rejected = calibrate(
        model,
        &ident,
        &verif,
        &CalibrateOptions {
            outliers: OutlierMode::Reject,
            ..opts
        },
    )
    .unwrap();
    let r = &rejected.report;
    assert_eq!(r.outliers.len(), 1);
    assert!(r.outliers[0].removed);
    assert_eq!(r.identification.points, 199);
    assert_eq!(r.rank, 27);
    let after = r.verification.as_ref().unwrap().after.rms_mm;
    assert!(
        (after - clean_rms).abs() <= 0.05 * clean_rms,
        "rejected {after} mm vs clean {clean_rms} mm (corrupted {corrupted_rms} mm)"
    );
    eprintln!(
        "kr150 +50 mm at line {line}: clean {clean_rms:.4}, corrupted {corrupted_rms:.4}, rejected {after:.4} mm; t = {:.1}",
        r.outliers[0].studentized
    );
}

/// Half of the identification rows (every other one: no step in file order)
/// moved by 20 mm along x, with `--outliers reject`: the fit is reported as
/// not one noise population; the clean file is not.
#[test]
fn half_the_rows_in_another_frame_is_not_one_population() {
    use calbench::identify::checks::outliers::OutlierMode;
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let (model, mut ident, verif) = kr150_rows(&dir);
    let opts = CalibrateOptions {
        outliers: OutlierMode::Reject,
        ..CalibrateOptions::default()
    };
    let mixed = |r: &calbench::identify::report::Report| {
        r.warnings
            .iter()
            .find(|w| w.kind == "mixed_residuals")
            .map(|w| w.details["ratio"].as_f64().unwrap())
    };
    let clean = calibrate(model.clone(), &ident, &verif, &opts).unwrap();
    assert_eq!(mixed(&clean.report), None);
    for o in ident.iter_mut().step_by(2) {
        if let Some(p) = o.points[0].as_mut() {
            p.x += 0.020;
        }
    }
    let r = calibrate(model, &ident, &verif, &opts).unwrap();
    let ratio = mixed(&r.report).expect("mixed_residuals warning");
    assert!(ratio > 2.5, "{ratio}");
    assert!(!r.report.step.as_ref().is_some_and(|s| s.flagged));
}

/// `src` written to `path` with x + 5 mm on every row from line `from` on
/// (the header is line 1), only on the identification rows if `ident_only`.
fn with_step(src: &std::path::Path, path: &std::path::Path, from: usize, ident_only: bool) {
    let mut rdr = csv::Reader::from_path(src).unwrap();
    let h = rdr.headers().unwrap().clone();
    let (x, split) = (
        h.iter().position(|c| c == "x").unwrap(),
        h.iter().position(|c| c == "split").unwrap(),
    );
    let mut w = csv::Writer::from_path(path).unwrap();
    w.write_record(&h).unwrap();
    for (i, r) in rdr.records().enumerate() {
        let mut row: Vec<String> = r.unwrap().iter().map(str::to_string).collect();
        if i + 2 >= from && (!ident_only || row[split] == "ident") {
            row[x] = format!("{:?}", row[x].parse::<f64>().unwrap() + 0.005);
        }
        w.write_record(&row).unwrap();
    }
    w.flush().unwrap();
}

/// A base step of 5 mm (every identification pose from line `k` on measured
/// 5 mm further along x) is found at its line, with its size, and named in
/// a `step` warning; the clean file has none.
#[test]
fn a_step_inside_the_file_is_found_at_its_line() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let urdf = dir.join("kr150_like.urdf");
    let src = dir.join("six_axis_200.csv");
    let calibrate = |data: &std::path::Path, out: &str| {
        let out = tmp.path().join(out);
        let (ok, _, stderr) = common::bench(&[
            "calibrate",
            "--robot",
            urdf.to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{stderr}");
        (common::report(&out), stderr)
    };
    let (clean, _) = calibrate(&src, "clean");
    assert_eq!(clean["step"]["flagged"], false, "{}", clean["step"]);
    for k in [30usize, 101, 170] {
        let path = tmp.path().join(format!("step{k}.csv"));
        with_step(&src, &path, k, true);
        let (r, stderr) = calibrate(&path, &format!("out{k}"));
        let s = &r["step"];
        assert_eq!(s["flagged"], true, "{s}");
        let line = s["line"].as_u64().unwrap() as usize;
        assert!(
            line.abs_diff(k) <= 1,
            "step at line {line}, injected at {k}"
        );
        let t = s["translation_mm"][0].as_f64().unwrap();
        assert!((t - 5.0).abs() < 0.05, "step of {t} mm");
        assert!(
            stderr.contains(&format!("step{k}.csv:{line} on")),
            "{stderr}"
        );
    }
}

/// The file with a 5 mm step at line 101, split there into two sessions
/// (`--data` twice, each its own measuring frame and point): the pooled
/// calibration verifies within 5 % of the clean file's, where the unsplit
/// file is off by millimetres.
#[test]
fn a_step_split_into_two_sessions_calibrates_as_the_clean_file() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let urdf = dir.join("kr150_like.urdf");
    let src = dir.join("six_axis_200.csv");
    let mut rdr = csv::Reader::from_path(&src).unwrap();
    let h = rdr.headers().unwrap().clone();
    let (x, split) = (
        h.iter().position(|c| c == "x").unwrap(),
        h.iter().position(|c| c == "split").unwrap(),
    );
    let (p1, p2) = (tmp.path().join("s1.csv"), tmp.path().join("s2.csv"));
    let (mut w1, mut w2) = (
        csv::Writer::from_path(&p1).unwrap(),
        csv::Writer::from_path(&p2).unwrap(),
    );
    w1.write_record(&h).unwrap();
    w2.write_record(&h).unwrap();
    for (i, r) in rdr.records().enumerate() {
        let mut row: Vec<String> = r.unwrap().iter().map(str::to_string).collect();
        if i + 2 >= 101 && row[split] == "ident" {
            row[x] = format!("{:?}", row[x].parse::<f64>().unwrap() + 0.005);
            w2.write_record(&row).unwrap();
        } else {
            w1.write_record(&row).unwrap();
        }
    }
    w1.flush().unwrap();
    w2.flush().unwrap();
    let run = |args: &[&str], out: &str| {
        let out = tmp.path().join(out);
        let mut a = vec!["calibrate", "--robot", urdf.to_str().unwrap()];
        a.extend_from_slice(args);
        a.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let (ok, stdout, stderr) = common::bench(&a);
        assert!(ok, "{stderr}");
        eprint!("{stdout}");
        common::report(&out)
    };
    let clean = run(&["--data", src.to_str().unwrap()], "clean");
    let clean_rms = clean["verification"]["after"]["rms_mm"].as_f64().unwrap();
    let pooled = run(
        &[
            "--data",
            p1.to_str().unwrap(),
            "--data",
            p2.to_str().unwrap(),
        ],
        "sessions",
    );
    assert_eq!(pooled["sessions"].as_array().unwrap().len(), 2);
    let rms = pooled["pooled_verification"]["rms_mm"].as_f64().unwrap();
    assert!(
        (rms - clean_rms).abs() <= 0.05 * clean_rms,
        "split: {rms} mm, clean {clean_rms} mm"
    );
    // Session 2's frame is session 1's moved by the step (5 mm along x).
    let b1 = &pooled["sessions"][0]["base_frame"]["xyz"];
    let b2 = &pooled["sessions"][1]["base_frame"]["xyz"];
    let dx = b2[0].as_f64().unwrap() - b1[0].as_f64().unwrap();
    assert!((dx - 0.005).abs() < 1e-4, "step between the frames {dx} m");
}

/// A 5 mm step on every row from line 101 on (the instrument moved), split
/// there with `--split-at 101`: two sessions, the second frame moved by the
/// step, and verification as good as the clean file's; a split with one
/// side empty, or with two files, is a one-line error.
#[test]
fn split_at_turns_one_file_into_two_sessions() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let urdf = dir.join("kr150_like.urdf");
    let src = dir.join("six_axis_200.csv");
    let path = tmp.path().join("step.csv");
    with_step(&src, &path, 101, false);
    let run = |args: &[&str], out: &str| {
        let out = tmp.path().join(out);
        let mut a = vec!["calibrate", "--robot", urdf.to_str().unwrap()];
        a.extend_from_slice(args);
        a.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let r = common::bench(&a);
        (r, out)
    };
    let ((ok, _, err), out) = run(&["--data", src.to_str().unwrap()], "clean");
    assert!(ok, "{err}");
    let clean = common::report(&out)["verification"]["after"]["rms_mm"]
        .as_f64()
        .unwrap();
    let p = path.to_str().unwrap();
    let ((ok, stdout, err), out) = run(&["--data", p, "--split-at", "101"], "split");
    assert!(ok, "{err}");
    assert!(
        stdout.contains("step.csv:2-100") && stdout.contains("step.csv:101-"),
        "{stdout}"
    );
    let r = common::report(&out);
    assert_eq!(r["sessions"].as_array().unwrap().len(), 2);
    let rms = r["pooled_verification"]["rms_mm"].as_f64().unwrap();
    assert!(
        (rms - clean).abs() <= 0.05 * clean,
        "split {rms} mm, clean {clean} mm"
    );
    let b1 = &r["sessions"][0]["base_frame"]["xyz"];
    let b2 = &r["sessions"][1]["base_frame"]["xyz"];
    let dx = b2[0].as_f64().unwrap() - b1[0].as_f64().unwrap();
    assert!((dx - 0.005).abs() < 1e-4, "step between the frames {dx} m");
    for (args, want) in [
        (
            vec!["--data", p, "--split-at", "2"],
            "one side of the split would be empty",
        ),
        (
            vec!["--data", p, "--data", p, "--split-at", "50"],
            "give one file",
        ),
    ] {
        let ((ok, _, err), _) = run(&args, "bad");
        assert!(
            !ok && err.contains(want) && err.trim().lines().count() == 1,
            "{err}"
        );
    }
}
