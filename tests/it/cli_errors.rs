//! Bad input to `bench calibrate`: a one-line error naming the file and the
//! line/column or key, a non-zero exit code, no panic, no partial output.

use crate::common;

use std::path::Path;

const ROBOT: &str = r#"
name = "rrr"
[[joints]]
name = "a"
type = "revolute"
point = [0, 0, 0]
direction = [0, 0, 1]
[[joints]]
name = "b"
type = "revolute"
point = [0, 0, 0.5]
direction = [0, 1, 0]
[[joints]]
name = "c"
type = "revolute"
point = [0.6, 0, 0.5]
direction = [0, 1, 0]
[[tool]]
name = "tcp"
point = [1.0, 0, 0.5]
"#;

const URDF: &str = r#"<?xml version="1.0"?>
<robot name="two">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"#;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// Measurements of the `ROBOT` 3R arm from its own kinematics (the
/// measuring frame 2 m away along x), with a small deterministic error.
fn good_csv(rows: usize) -> String {
    // Rotation by `t` about the y axis through `(cx, 0, cz)`.
    let about_y = |p: [f64; 3], cx: f64, cz: f64, t: f64| {
        let (x, z) = (p[0] - cx, p[2] - cz);
        [
            cx + x * t.cos() + z * t.sin(),
            p[1],
            cz - x * t.sin() + z * t.cos(),
        ]
    };
    let mut s = String::from("a,b,c,x,y,z\n");
    for i in 0..rows {
        let t = i as f64 * 0.37;
        let (a, b, c) = (t.sin(), 0.5 * t.cos(), 0.3 * (0.5 * t).sin());
        let p = about_y([1.0, 0.0, 0.5], 0.6, 0.5, c);
        let p = about_y(p, 0.0, 0.5, b);
        let (x, y) = (
            p[0] * a.cos() - p[1] * a.sin(),
            p[0] * a.sin() + p[1] * a.cos(),
        );
        let e = 1e-4 * (3.0 * t).sin();
        s.push_str(&format!(
            "{a},{b},{c},{},{},{}\n",
            2.0 + x + e,
            y - e,
            p[2] + e
        ));
    }
    s
}

/// Runs calibrate on `robot` and `data` into `out` with `extra` options and
/// checks that it succeeds; returns (stdout, stderr).
fn calibrates(robot: &str, data: &str, out: &Path, extra: &[&str]) -> (String, String) {
    let mut args = vec![
        "calibrate",
        "--robot",
        robot,
        "--data",
        data,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (ok, stdout, stderr) = common::bench(&args);
    assert!(ok, "{stderr}");
    (stdout, stderr)
}

/// Runs calibrate and checks the failure contract; returns stderr.
fn fails(dir: &Path, robot: &str, data: &str, extra: &[&str]) -> String {
    let out = dir.join("out");
    let mut args = vec![
        "calibrate",
        "--robot",
        robot,
        "--data",
        data,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (ok, _stdout, stderr) = common::bench(&args);
    assert!(!ok, "must fail: {stderr}");
    assert!(!stderr.contains("panicked"), "no panic: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(!out.exists(), "no partial output");
    stderr
}

#[test]
fn bad_csv_files() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let robot = write(d, "r.toml", ROBOT);
    let cases = [
        (
            "missing.csv",
            "a,b,x,y,z\n1,2,3,4,5\n",
            "missing.csv:1: missing joint column 'c' (or 'q3')",
        ),
        (
            "nan.csv",
            "a,b,c,x,y,z\n1,2,3,4,five,6\n",
            "nan.csv:2: column 'y': 'five' is not a number",
        ),
        (
            "joints.csv",
            "q1,q2,q3,q4,x,y,z\n1,2,3,4,5,6,7\n",
            "joints.csv:1: column 'q4' but the robot has 3 joints",
        ),
    ];
    for (name, text, want) in cases {
        let data = write(d, name, text);
        let e = fails(d, &robot, &data, &[]);
        assert!(e.contains(want), "got {e}");
    }
    // Fewer residuals than parameters: 2 poses (6 residuals).
    let data = write(d, "few.csv", &good_csv(2));
    let e = fails(d, &robot, &data, &[]);
    assert!(
        e.contains("6 residuals") && e.contains("parameters"),
        "got {e}"
    );
}

#[test]
fn bad_robot_descriptions() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let data = write(d, "d.csv", &good_csv(30));
    let unknown = write(
        d,
        "unknown.toml",
        &ROBOT.replace("name = \"tcp\"", "name = \"tcp\"\nmass = 3"),
    );
    let e = fails(d, &unknown, &data, &[]);
    assert!(
        e.contains("unknown.toml: line 20: unknown field `mass`"),
        "got {e}"
    );
    let zero = write(
        d,
        "zero.toml",
        &ROBOT.replace(
            "direction = [0, 1, 0]\n[[joints]]\nname = \"c\"",
            "direction = [0, 0, 0]\n[[joints]]\nname = \"c\"",
        ),
    );
    let e = fails(d, &zero, &data, &[]);
    assert!(
        e.contains("zero.toml: joint 'b': axis direction has zero length"),
        "got {e}"
    );
    let urdf = write(d, "two.urdf", URDF);
    let e = fails(d, &urdf, &data, &["--tip", "l7"]);
    assert!(e.contains("two.urdf: unknown link 'l7' (--tip)"), "got {e}");
    let e = fails(d, &urdf, &data, &["--root", "l2", "--tip", "l1"]);
    assert!(
        e.contains("tip link 'l1' is not below root link 'l2'"),
        "got {e}"
    );
    let e = fails(d, &robot_path(d), &data, &["--groups", "kinematik"]);
    assert!(e.contains("unknown group 'kinematik'"), "got {e}");
}

fn robot_path(d: &Path) -> String {
    write(d, "ok.toml", ROBOT)
}

#[test]
fn good_input_writes_every_output() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let robot = write(d, "r.toml", ROBOT);
    let data = write(d, "d.csv", &good_csv(30));
    let out = d.join("out");
    let (ok, stdout, stderr) = common::bench(&[
        "calibrate",
        "--robot",
        &robot,
        "--data",
        &data,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("code 00001"), "{stdout}");
    let r = common::report(&out);
    for key in [
        "parameters",
        "rank",
        "unidentifiable",
        "condition_number",
        "termination",
        "iterations",
        "identification",
        "verification",
        "timing",
    ] {
        assert!(r.get(key).is_some(), "report.json has '{key}'");
    }
    let p = &r["parameters"][0];
    for key in ["name", "group", "nominal", "value", "std", "identified"] {
        assert!(p.get(key).is_some(), "parameter entry has '{key}'");
    }
    let t = &r["timing"];
    let ms = |k: &str| t[k].as_f64().unwrap_or_else(|| panic!("timing.{k}"));
    assert!(ms("identify_ms") > 0.0);
    // The split adds up to identify_ms, every part measured.
    let parts = ["registration_ms", "rank_analysis_ms", "iterations_ms"];
    assert!(parts.iter().all(|k| ms(k) > 0.0), "{t}");
    let sum: f64 = parts.iter().map(|k| ms(k)).sum();
    assert!(
        (sum - ms("identify_ms")).abs() <= 1e-9 * ms("identify_ms"),
        "{t}"
    );
    assert!(ms("statistics_ms") > 0.0, "{t}");
}

/// Bad mass, gear and beam data: a clear error naming the key.
#[test]
fn bad_non_geometric_data() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let data = write(d, "d.csv", &good_csv(30));
    let body = ROBOT.replace(
        "name = \"b\"\ntype = \"revolute\"\n",
        "name = \"b\"\ntype = \"revolute\"\nstiffness = 1e5\nbody = { mass = 5.0, cog = [0.3, 0, 0.5] }\n",
    );
    let cases = [
        (
            "coupling.toml",
            format!(
                "{body}\n[[coupling]]\njoint = \"b\"\nmotor = \"c\"\nvalue = 1.0\n[[coupling]]\njoint = \"c\"\nmotor = \"b\"\nvalue = 1.0\n"
            ),
            "key 'coupling': the gear matrix C (ratios and couplings) is not invertible",
        ),
        (
            "mass.toml",
            body.replace("mass = 5.0", "mass = -5.0"),
            "joint 'b': key 'body': mass must be positive",
        ),
        (
            "stiff.toml",
            body.replace("stiffness = 1e5", "stiffness = 0"),
            "joint 'b': key 'stiffness' must be positive",
        ),
        (
            "beam.toml",
            format!("{body}\n[[beams]]\nname = \"j2.d\"\nk_xy = 1e-9\nk_z = 1e-9\n"),
            "key 'beams': 'j2.d' is not a beam of this robot",
        ),
        (
            "payload.toml",
            format!("{body}\n[payload]\ncog = [1, 0, 0.5]\n"),
            "missing field `mass`",
        ),
        (
            "payload0.toml",
            format!("{body}\n[payload]\nmass = 0\ncog = [1, 0, 0.5]\n"),
            "key 'payload': mass must be positive",
        ),
        (
            "inertia.toml",
            format!(
                "{body}\n[payload]\nmass = 1\ncog = [1, 0, 0.5]\ninertia = [-0.1, 0.2, 0.2, 0, 0, 0]\n"
            ),
            "key 'payload': inertia [-0.1, 0.2, 0.2, 0.0, 0.0, 0.0] has a negative principal moment",
        ),
        (
            "triangle.toml",
            format!(
                "{body}\n[payload]\nmass = 1\ncog = [1, 0, 0.5]\ninertia = [0.1, 0.1, 0.5, 0, 0, 0]\n"
            ),
            "break the triangle inequality",
        ),
    ];
    for (name, text, want) in cases {
        let robot = write(d, name, &text);
        let e = fails(d, &robot, &data, &[]);
        assert!(e.contains(name) && e.contains(want), "{name}: got {e}");
    }
}

#[test]
fn bad_model_selection_options() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let robot = write(d, "r.toml", ROBOT);
    let data = write(d, "good.csv", &good_csv(40));
    let cases: [(&[&str], &str); 16] = [
        (&["--approach", "j9"], "--approach 'j9': no joint 'j9'"),
        (
            &["--groups", "auto", "--select", "cv"],
            "--groups auto chooses the groups by the evidence and --select cv by cross-validation",
        ),
        (
            &["--groups", "auto", "--split-at", "3"],
            "--groups auto: with several sessions the evidence of the pooled fit is not computed",
        ),
        (&["--auto-groups", "00001,2"], "--auto-groups"),
        (
            &["--points", "2"],
            "has 1 measured points per pose, no point 2",
        ),
        (&["--points", "0"], "'0' is not a point number"),
        (
            &["--shared-points"],
            "--shared-points needs several --data files",
        ),
        (
            &["--per-session", "offsets"],
            "--per-session needs several sessions",
        ),
        (
            &["--split-at", "3", "--per-session", "gains"],
            "--per-session 'gains': the one per-session choice is 'offsets'",
        ),
        (
            &["--groups", "00001,00101"],
            "several codes need --select cv",
        ),
        (
            &["--select", "magic"],
            "selection 'magic': expected rank, significance, cv or map",
        ),
        (
            &["--outliers", "maybe"],
            "outlier mode 'maybe': expected report, reject or off",
        ),
        (
            &["--select", "cv", "--folds", "1"],
            "--folds must be at least 2",
        ),
        (&["--sigma-mm=-1"], "--sigma-mm must be a positive number"),
        (
            &["--significance=-0.5"],
            "--significance must be a number ≥ 0",
        ),
        (
            &[
                "--select",
                "cv",
                "--groups",
                "00001,00101",
                "--cv-groups",
                "00001",
            ],
            "give the codes to choose among once",
        ),
    ];
    for (extra, want) in cases {
        let e = fails(d, &robot, &data, extra);
        assert!(e.contains(want), "{extra:?}: got {e}");
    }
    // A well-formed cross-validation over two codes writes its selection.
    let out = d.join("cv");
    let (stdout, _) = calibrates(
        &robot,
        &data,
        &out,
        &["--select", "cv", "--groups", "00000,00001"],
    );
    assert!(stdout.contains("selection: cv chose"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("selection.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 6, "{csv}");
}

/// Data that make no physical sense never give a calibrated robot: points in
/// mm read as m, m read as mm, joint angles in degrees read as radians.
#[test]
fn implausible_units_stop_with_a_hint() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let robot = write(d, "r.toml", ROBOT);
    let good = good_csv(40);
    let rows: Vec<Vec<f64>> = good
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let table = |f: &dyn Fn(&[f64]) -> Vec<f64>| {
        let mut s = String::from("a,b,c,x,y,z\n");
        for r in &rows {
            let v: Vec<String> = f(r).iter().map(|x| x.to_string()).collect();
            s.push_str(&(v.join(",") + "\n"));
        }
        s
    };
    let mm = write(
        d,
        "mm.csv",
        &table(&|r| {
            [
                &r[..3],
                &r[3..].iter().map(|x| x * 1e3).collect::<Vec<_>>()[..],
            ]
            .concat()
        }),
    );
    let e = fails(d, &robot, &mm, &[]);
    assert!(e.contains("spread") && e.contains("--length-unit"), "{e}");
    let e = fails(
        d,
        &robot,
        &write(d, "m.csv", &good),
        &["--length-unit", "mm"],
    );
    assert!(e.contains("--length-unit"), "{e}");
    let deg = write(
        d,
        "deg.csv",
        &table(&|r| {
            [
                &r[..3].iter().map(|x| x.to_degrees()).collect::<Vec<_>>()[..],
                &r[3..],
            ]
            .concat()
        }),
    );
    let e = fails(d, &robot, &deg, &[]);
    assert!(e.contains("--angle-unit"), "{e}");
    // The same files with the right units calibrate.
    for (file, extra) in [
        (mm, vec!["--length-unit", "mm"]),
        (deg, vec!["--angle-unit", "deg"]),
    ] {
        let out = d.join(format!("ok_{}", extra[1]));
        calibrates(&robot, &file, &out, &extra);
    }
}

/// `bench calibrate … | head`: a closed stdout ends the command quietly
/// (status 141, as a process killed by SIGPIPE), never a panic.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let robot = write(d, "r.toml", ROBOT);
    let data = write(d, "d.csv", &good_csv(30));
    let out = d.join("out");
    // The pipe's read end is closed before the command starts: its first
    // line to stdout meets a closed pipe.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(["calibrate", "--robot", &robot, "--data", &data, "--out"])
        .arg(&out)
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(o.status.code(), Some(141), "{stderr}");
    assert!(
        out.join("report.json").is_file(),
        "outputs are written before the summary"
    );
}

/// A duplicate or aliased joint column is an error, and so is a joint value
/// outside the description's limits (unless `--allow-outside-limits`).
#[test]
fn duplicate_columns_and_joint_values_outside_limits() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let robot = write(d, "r.toml", ROBOT);
    let good = good_csv(30);
    let body: String = good.lines().skip(1).map(|l| format!("{l}\n")).collect();
    let dup = write(d, "dup.csv", &format!("a,b,c,x,y,a\n{body}"));
    let e = fails(d, &robot, &dup, &[]);
    assert!(
        e.contains("dup.csv:1: column 'a' appears twice (columns 1 and 6)"),
        "{e}"
    );
    let alias = write(
        d,
        "alias.csv",
        &format!(
            "a,b,c,x,y,z,q1\n{}",
            good.lines()
                .skip(1)
                .map(|l| format!("{l},0\n"))
                .collect::<String>()
        ),
    );
    let e = fails(d, &robot, &alias, &[]);
    assert!(
        e.contains("joint 1 is given twice: columns 'a' and 'q1'"),
        "{e}"
    );
    // Joint a limited to ±3 rad; line 5 says 8 turns more (the same pose).
    let limited = write(
        d,
        "lim.toml",
        &ROBOT.replacen(
            "direction = [0, 0, 1]",
            "direction = [0, 0, 1]\nlimits = [-3, 3]",
            1,
        ),
    );
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[4].split(',').map(String::from).collect();
    let a: f64 = cells[0].parse().unwrap();
    cells[0] = (a + 16.0 * std::f64::consts::PI).to_string();
    lines[4] = cells.join(",");
    let far = write(d, "far.csv", &(lines.join("\n") + "\n"));
    let e = fails(d, &limited, &far, &[]);
    assert!(
        e.contains("far.csv:5: joint 1 'a' = 5")
            && e.contains("rad is outside its limits [-3, 3] rad"),
        "{e}"
    );
    // In the file's units: a degree file is answered in degrees.
    let mut deg = cells.clone();
    deg[0] = "200".into();
    let mut deg_lines = lines.clone();
    deg_lines[4] = deg.join(",");
    let far_deg = write(d, "far_deg.csv", &(deg_lines.join("\n") + "\n"));
    let e = fails(d, &limited, &far_deg, &["--angle-unit", "deg"]);
    assert!(
        e.contains("far_deg.csv:5: joint 1 'a' = 200 deg is outside its limits [-171.887339, 171.887339] deg"),
        "{e}"
    );
    // Accepted on request: the same pose, so the data fit.
    let out = d.join("allowed");
    calibrates(&limited, &far, &out, &["--allow-outside-limits"]);
}

/// A description off by 150 mm (joint c's axis placed at x = 0.75 m instead
/// of 0.6 m) is not calibrated into a robot: the correction is named.
#[test]
fn an_absurd_correction_is_a_failed_calibration() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let wrong = write(
        d,
        "wrong.toml",
        &ROBOT.replacen("point = [0.6, 0, 0.5]", "point = [0.75, 0, 0.5]", 1),
    );
    let data = write(d, "d.csv", &good_csv(40));
    // Refused: exit ≠ 0, the reason on stderr, and a report to diagnose
    // with — report.json marked failed, report.md — but no calibrated
    // description (a stale one from an earlier run goes too).
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("calibrated.toml"), "stale").unwrap();
    let (ok, _, e) = common::bench(&[
        "calibrate",
        "--robot",
        &wrong,
        "--data",
        &data,
        "--out",
        common::s(&out),
    ]);
    assert!(!ok && !e.contains("panicked"), "{e}");
    assert!(
        e.contains("more than 10 times a plausible correction")
            && e.contains("check that parameter's joint")
            && e.contains(" m from its nominal"),
        "{e}"
    );
    assert!(e.contains("calibration failed: wrote"), "{e}");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|f| f.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["report.json", "report.md"]);
    let r = common::report(&out);
    assert_eq!(r["status"], "failed");
    assert_eq!(r["data"], data.as_str());
    assert_eq!(r["identification_poses"], 40);
    assert!(
        r["error"]
            .as_str()
            .unwrap()
            .contains("plausible correction")
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.starts_with("# Calibration failed") && md.contains("No calibrated description"));
    // The bound follows the plausible sizes: with 20 mm the same fit passes.
    let out = d.join("ok");
    let (_, stderr) = calibrates(&wrong, &data, &out, &["--plausible-mm", "20"]);
    assert!(stderr.contains("large_correction"), "{stderr}");
}

/// A re-run into the same directory leaves no file of the earlier run's set
/// beside the new one (here the cross-validation's `selection.*`).
#[test]
fn a_rerun_leaves_no_stale_output() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let robot = write(d, "r.toml", ROBOT);
    let data = write(d, "d.csv", &good_csv(40));
    let out = d.join("out");
    let run = |extra: &[&str]| {
        calibrates(&robot, &data, &out, extra);
    };
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    run(&["--select", "cv"]);
    assert!(out.join("selection.csv").is_file() && out.join("selection.svg").is_file());
    // No approach terms: the synthetic "noise" of good_csv is a smooth
    // function of the row, as are the joint values, so the move signs
    // explain part of it; a TOML robot's URDF is written for a purely
    // kinematic calibration only.
    run(&["--approach", "off"]);
    assert!(!out.join("selection.csv").exists() && !out.join("selection.svg").exists());
    assert!(out.join("report.json").is_file() && out.join("calibrated.urdf").is_file());
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine",
        "other files are kept"
    );
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

/// Names with XML's special characters are escaped in `calibrated.urdf`,
/// which `describe` then reads back.
#[test]
fn calibrated_urdf_escapes_names() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let robot = write(
        d,
        "r.toml",
        &ROBOT
            .replacen("name = \"rrr\"", "name = \"R&D \\\"arm\\\" <1>\"", 1)
            .replacen("name = \"tcp\"", "name = \"tip & 'point'\"", 1),
    );
    let data = write(d, "d.csv", &good_csv(30));
    let out = d.join("out");
    // Purely kinematic (see a_rerun_leaves_no_stale_output): a URDF.
    calibrates(&robot, &data, &out, &["--approach", "off"]);
    let urdf = std::fs::read_to_string(out.join("calibrated.urdf")).unwrap();
    assert!(
        urdf.contains("<robot name=\"R&amp;D &quot;arm&quot; &lt;1&gt;\">"),
        "{urdf}"
    );
    let toml = d.join("again.toml");
    let (ok, _, stderr) = common::bench(&[
        "describe",
        "--robot",
        out.join("calibrated.urdf").to_str().unwrap(),
        "--out",
        toml.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(
        std::fs::read_to_string(&toml)
            .unwrap()
            .contains("R&D \"arm\" <1>")
    );
}

/// An error printed to a full stderr (`2>/dev/full`) still exits 1, not
/// with a panic's 101.
#[test]
fn an_error_on_a_full_stderr_is_not_a_panic() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("SKIPPED: no /dev/full on this system");
        return;
    };
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(["run", "no/such/scenario.toml"])
        .stderr(full)
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(1));
}

/// URDFs as strict as TOML descriptions: inverted limits, a negative mass or
/// inertia, a `<mimic>` on the chain and an undeclared link are errors
/// naming the joint or link, not silently dropped.
#[test]
fn urdf_is_as_strict_as_toml() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let j2 = r#"<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#;
    let cases = [
        (
            "inverted limits",
            URDF.replacen(r#"lower="-3" upper="3""#, r#"lower="3" upper="-3""#, 1),
            "joint 'j1': <limit lower=\"3\" upper=\"-3\"> is inverted",
        ),
        (
            "negative mass",
            URDF.replace(
                r#"<link name="l1"/>"#,
                r#"<link name="l1"><inertial><mass value="-2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
            ),
            "link 'l1': <mass value=\"-2\">",
        ),
        (
            "negative inertia",
            URDF.replace(
                r#"<link name="l1"/>"#,
                r#"<link name="l1"><inertial><mass value="2"/><inertia ixx="-1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
            ),
            "link 'l1': inertia",
        ),
        (
            "mimic on the chain",
            URDF.replace(
                j2,
                r#"<limit lower="-3" upper="3" effort="1" velocity="1"/><mimic joint="j1" multiplier="1"/></joint>
</robot>"#,
            ),
            "joint 'j2': <mimic joint=\"j1\">",
        ),
        (
            "undeclared link",
            URDF.replace(r#"<link name="l2"/>"#, ""),
            "joint 'j2': child link 'l2' is not declared",
        ),
    ];
    for (what, text, want) in cases {
        let urdf = write(d, "bad.urdf", &text);
        let out = d.join("d.toml");
        let (ok, _, err) =
            common::bench(&["describe", "--robot", &urdf, "--out", out.to_str().unwrap()]);
        assert!(!ok, "{what}: accepted");
        assert!(
            err.contains("bad.urdf: ") && err.contains(want),
            "{what}: {err}"
        );
        assert!(!out.exists(), "{what}: output written");
    }
}

/// Nothing to identify under the prior (`--select map --groups 00000`, or
/// `--auto-groups 00000`) calibrates the registration alone or says why; it
/// never aborts in a decomposition of an empty matrix.
#[test]
fn map_with_nothing_under_the_prior_does_not_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let robot = root.join("scenarios/robots/six_axis_kinematic.toml");
    let data = root.join("scenarios/data/six_axis_demo.csv");
    for extra in [
        &["--select", "map", "--groups", "00000"][..],
        &["--auto-groups", "00000"][..],
    ] {
        let out = tmp.path().join(format!("out{}", extra.len()));
        let mut a = vec![
            "calibrate",
            "--robot",
            robot.to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        let (_, _, err) = common::bench(&a);
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
    }
}

/// A wrong unit is refused once, before any candidate fit, in one line that
/// names the unit at fault: radians read as degrees name the angle unit,
/// metres read as millimetres the length unit, degrees read as radians (out
/// of limits) say the values look like degrees.
#[test]
fn a_wrong_unit_is_named_once_before_any_fit() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let robot = root.join("scenarios/robots/six_axis_kinematic.toml");
    let data = root.join("scenarios/data/six_axis_demo.csv");
    let o = tmp.path().join("o");
    for (unit, want) in [
        (
            &["--angle-unit", "deg"][..],
            "if the file holds radians, read it with --angle-unit rad",
        ),
        (&["--length-unit", "mm"][..], "check the length unit"),
    ] {
        let mut a = vec![
            "calibrate",
            "--robot",
            robot.to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ];
        a.extend_from_slice(unit);
        let (ok, _, err) = common::bench(&a);
        assert!(!ok, "{unit:?}");
        assert!(err.contains(want), "{unit:?}: {err}");
        assert_eq!(
            err.matches("the measured points spread").count(),
            1,
            "{err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    // Degrees read as radians.
    let deg = tmp.path().join("deg.csv");
    let text = std::fs::read_to_string(&data).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            out.push_str(line);
        } else {
            let f: Vec<String> = line
                .split(',')
                .enumerate()
                .map(|(k, v)| {
                    if k < 6 {
                        format!("{}", v.parse::<f64>().unwrap().to_degrees())
                    } else {
                        v.to_string()
                    }
                })
                .collect();
            out.push_str(&f.join(","));
        }
        out.push('\n');
    }
    std::fs::write(&deg, out).unwrap();
    let (ok, _, err) = common::bench(&[
        "calibrate",
        "--robot",
        robot.to_str().unwrap(),
        "--data",
        deg.to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("they look like degrees (--angle-unit deg)"),
        "{err}"
    );
}

/// Sessions: the same data twice is refused (every pose would count twice),
/// `--outliers reject` is refused rather than ignored, and a `--split-at`
/// that leaves a session too few rows names the option and the rows.
#[test]
fn sessions_refuse_duplicates_unsupported_outliers_and_thin_splits() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let robot = root.join("scenarios/robots/six_axis_kinematic.toml");
    let data = root.join("scenarios/data/six_axis_demo.csv");
    let copy = tmp.path().join("copy.csv");
    std::fs::copy(&data, &copy).unwrap();
    let out = tmp.path().join("o");
    let (r, d, c, o) = (
        robot.to_str().unwrap(),
        data.to_str().unwrap(),
        copy.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    for (args, want) in [
        (vec!["--data", d, "--data", d], "the same data as session 1"),
        (vec!["--data", d, "--data", c], "the same data as session 1"),
        (
            vec!["--data", d, "--data", c, "--outliers", "reject"],
            "--outliers reject is not available with several sessions",
        ),
        (
            vec!["--data", d, "--split-at", "3"],
            "--split-at 3: the session before line 3 has 1 identification row(s)",
        ),
    ] {
        let mut a = vec!["calibrate", "--robot", r, "--out", o];
        a.extend_from_slice(&args);
        let (ok, _, err) = common::bench(&a);
        assert!(!ok, "{args:?}: accepted");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}: output written");
    }
}

/// A description whose j4 axis was made parallel to j3 (the data are of the
/// perpendicular robot): refused before any candidate code's fit, in one
/// line saying it once (it ran 44 s and repeated the sentence for each of
/// the seven `--groups auto` candidates).
#[test]
fn a_wrong_axis_is_refused_once_before_the_candidate_fits() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let root = common::root();
    let text =
        std::fs::read_to_string(root.join("scenarios/robots/six_axis_kinematic.toml")).unwrap();
    let at = text.find("name = \"j4\"").unwrap();
    let (head, tail) = text.split_at(at);
    let tail = tail.replacen(
        "direction = [1.0, 0.0, 0.0]",
        "direction = [0.0, 1.0, 0.0]",
        1,
    );
    let robot = write(d, "j4_parallel.toml", &format!("{head}{tail}"));
    let data = root.join("scenarios/data/six_axis_demo.csv");
    let e = fails(d, &robot, data.to_str().unwrap(), &[]);
    assert_eq!(
        e.matches("the nominal robot misses the measured points")
            .count(),
        1,
        "{e}"
    );
    assert!(e.contains("the joint order and directions"), "{e}");
}

/// A rank tolerance above every pivot leaves nothing to identify: refused
/// (a calibrated robot that is the nominal one is not a calibration), in
/// one line naming the option, the candidates that met it said once.
#[test]
fn nothing_identifiable_is_not_a_calibration() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let robot = root.join("scenarios/robots/six_axis_kinematic.toml");
    let data = root.join("scenarios/data/six_axis_demo.csv");
    for extra in [
        &["--rank-tolerance", "1e300"][..],
        &["--rank-tolerance", "1e300", "--groups", "00001"][..],
    ] {
        let e = fails(
            tmp.path(),
            robot.to_str().unwrap(),
            data.to_str().unwrap(),
            extra,
        );
        assert!(
            e.contains("nothing to identify") && e.contains("--rank-tolerance 1e300"),
            "{e}"
        );
        assert_eq!(e.matches("nothing to identify").count(), 1, "{e}");
    }
}
