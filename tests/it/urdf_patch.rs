//! `calibrated.urdf` is the user's own URDF with the identified geometry
//! folded into its joint origins: checked with a small URDF reader and
//! forward kinematics written here (independent of urdf-rs and of the
//! project's chain code), on kr150 (known truth) and TIAGo (56 links, meshes,
//! fixed joints along the chain).

use crate::common;

use calbench::identify::model_choice::approach::ApproachMode;
use calbench::identify::options::CalibrateOptions;
use calbench::identify::pipeline::calibrate;
use calbench::identify::solve::problem::{CalibrationProblem, Observation};
use calbench::io::measurements::{Split, Units, read_csv};
use calbench::model::KinematicModel;
use calbench::model::params::{Group, Quantity};
use calbench::model::robot_toml::load_robot;
use calbench::report::calibration::{UrdfSource, render};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// One `<joint>` of a URDF, as a hand-written reader sees it.
#[derive(Debug, Clone)]
struct J {
    name: String,
    kind: String,
    parent: String,
    child: String,
    origin: Isometry3<f64>,
    axis: Vector3<f64>,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=");
    let i = tag.find(&key)? + key.len();
    let q = tag[i..].chars().next()?;
    let rest = &tag[i + 1..];
    Some(rest[..rest.find(q)?].to_string())
}

fn nums(s: &str) -> [f64; 3] {
    let v: Vec<f64> = s.split_whitespace().map(|x| x.parse().unwrap()).collect();
    [v[0], v[1], v[2]]
}

/// Every joint outside comments; tags found by plain text search.
fn joints(text: &str) -> Vec<J> {
    let mut clean = String::new();
    let mut rest = text;
    while let Some(s) = rest.find("<!--") {
        clean.push_str(&rest[..s]);
        let e = rest[s..].find("-->").unwrap() + s + 3;
        rest = &rest[e..];
    }
    clean.push_str(rest);
    let mut out = Vec::new();
    for piece in clean.split("<joint").skip(1) {
        if !piece.starts_with(char::is_whitespace) {
            continue;
        }
        let head = &piece[..piece.find('>').unwrap()];
        // A <transmission>'s <joint> has no type: not a kinematic joint.
        if attr(&format!(" {}", head.trim()), "type").is_none() {
            continue;
        }
        let body = &piece[..piece.find("</joint>").unwrap_or(piece.len())];
        let tag = |t: &str| -> Option<String> {
            let i = body.find(&format!("<{t}"))?;
            Some(body[i..i + body[i..].find('>')?].to_string())
        };
        let (xyz, rpy) = match tag("origin") {
            Some(o) => (
                attr(&o, "xyz").map_or([0.0; 3], |v| nums(&v)),
                attr(&o, "rpy").map_or([0.0; 3], |v| nums(&v)),
            ),
            None => ([0.0; 3], [0.0; 3]),
        };
        let axis = tag("axis")
            .and_then(|a| attr(&a, "xyz"))
            .map_or([1.0, 0.0, 0.0], |v| nums(&v));
        out.push(J {
            name: attr(&format!(" {}", head.trim()), "name").unwrap(),
            kind: attr(&format!(" {}", head.trim()), "type").unwrap(),
            parent: attr(&tag("parent").unwrap(), "link").unwrap(),
            child: attr(&tag("child").unwrap(), "link").unwrap(),
            origin: Isometry3::from_parts(
                Translation3::new(xyz[0], xyz[1], xyz[2]),
                UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
            ),
            axis: Vector3::from(axis).normalize(),
        });
    }
    out
}

/// Pose of `link` in `root`'s frame for joint values `q` (by joint name;
/// joints not named are at 0).
fn fk(js: &[J], root: &str, link: &str, q: &HashMap<String, f64>) -> Isometry3<f64> {
    let by_child: HashMap<&str, &J> = js.iter().map(|j| (j.child.as_str(), j)).collect();
    let mut f = Isometry3::identity();
    let mut cur = link;
    while cur != root {
        let j = by_child[cur];
        let v = q.get(&j.name).copied().unwrap_or(0.0);
        let motion = match j.kind.as_str() {
            "revolute" | "continuous" => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_scaled_axis(j.axis * v),
            ),
            "prismatic" => {
                Isometry3::from_parts(Translation3::from(j.axis * v), UnitQuaternion::identity())
            }
            _ => Isometry3::identity(),
        };
        f = j.origin * motion * f;
        cur = &j.parent;
    }
    f
}

struct Case {
    cal: calbench::identify::pipeline::Calibration,
    text: String,
    patched: String,
    names: Vec<String>,
}

fn case(urdf: &Path, tip: Option<&str>, ident: &[Observation], verif: &[Observation]) -> Case {
    let poly = load_robot(urdf, None, tip).unwrap();
    let model = KinematicModel::from_polygon(poly);
    let names = model.chain.joints.iter().map(|j| j.name.clone()).collect();
    // A geometric calibration (no approach-direction terms, which a URDF has
    // no place for), whose URDF must reproduce the calibrated model.
    let opts = CalibrateOptions {
        approach: ApproachMode::Off,
        ..CalibrateOptions::default()
    };
    let cal = calibrate(model, ident, verif, &opts).unwrap();
    let text = std::fs::read_to_string(urdf).unwrap();
    let patched = calibrated_urdf(&rendered(&cal, urdf, &text, tip, true));
    Case {
        cal,
        text,
        patched,
        names,
    }
}

/// The output files of `cal` rendered from the source URDF `urdf` (chain to
/// `tip`), `calibrated.urdf` rooted at the measuring frame or at its own root.
fn rendered(
    cal: &calbench::identify::pipeline::Calibration,
    urdf: &Path,
    text: &str,
    tip: Option<&str>,
    measuring_root: bool,
) -> Vec<(String, String)> {
    let src = UrdfSource {
        text: text.to_string(),
        file: urdf.display().to_string(),
        root: None,
        tip: tip.map(String::from),
    };
    render(cal, Some(&src), measuring_root).unwrap()
}

/// `calibrated.urdf` of an output set.
fn calibrated_urdf(files: &[(String, String)]) -> String {
    files
        .iter()
        .find(|f| f.0 == "calibrated.urdf")
        .unwrap()
        .1
        .clone()
}

/// The patched URDF's FK reproduces the calibrated model at every
/// verification pose (to 1e-9 m) and so the report's verification RMS.
fn check_fk(c: &Case, point_links: &[String]) {
    let js = joints(&c.patched);
    let pv = CalibrationProblem::new(&c.cal.model, &c.cal.verif);
    let mut r = Vec::new();
    pv.residuals_m(&c.cal.p, &mut r);
    let mut worst: f64 = 0.0;
    let mut sq = 0.0;
    let mut n = 0;
    let mut row = 0;
    for o in &c.cal.verif {
        let q: HashMap<String, f64> = c.names.iter().cloned().zip(o.q.iter().copied()).collect();
        for (k, m) in o.points.iter().enumerate() {
            let Some(m) = m else { continue };
            let x = fk(&js, "measuring_frame", &point_links[k], &q) * Point3::origin();
            let predicted = m + Vector3::new(r[row], r[row + 1], r[row + 2]);
            worst = worst.max((x - predicted).norm());
            sq += (x - m).norm_squared();
            n += 1;
            row += 3;
        }
    }
    assert!(worst < 1e-9, "patched URDF vs calibrated model: {worst} m");
    let rms_mm = (sq / n as f64).sqrt() * 1e3;
    let report = c.cal.report.verification.as_ref().unwrap().after.rms_mm;
    assert!((rms_mm - report).abs() < 1e-6, "{rms_mm} vs {report} mm");
}

/// At q = 0 every link frame is within the corrections' size of the
/// nominal one: rotation ≤ Σ|Δangle|, translation ≤ Σ|Δlength| + R Σ|Δangle|
/// (R the largest distance of a link origin from the root).
fn check_link_frames(c: &Case, root: &str) {
    let (orig, new) = (joints(&c.text), joints(&c.patched));
    let q = HashMap::new();
    let (mut sum_len, mut sum_ang) = (0.0, 0.0);
    for (i, par) in c.cal.model.params.params.iter().enumerate() {
        if par.registration || par.group != Group::Kinematic || !c.cal.gn.identified.contains(&i) {
            continue;
        }
        let d = (c.cal.p[i] - par.nominal).abs();
        match par.quantity {
            Quantity::Length => sum_len += d,
            Quantity::Angle => sum_ang += d,
        }
    }
    let links: Vec<&str> = orig.iter().map(|j| j.child.as_str()).collect();
    let radius = links
        .iter()
        .map(|l| fk(&orig, root, l, &q).translation.vector.norm())
        .fold(0.0, f64::max);
    let mut worst = (0.0f64, 0.0f64);
    for l in &links {
        let (a, b) = (fk(&orig, root, l, &q), fk(&new, root, l, &q));
        let dt = (a.translation.vector - b.translation.vector).norm();
        let da = a.rotation.angle_to(&b.rotation);
        worst = (worst.0.max(dt), worst.1.max(da));
        assert!(da <= sum_ang + 1e-12, "{l}: turned {da} rad > {sum_ang}");
        assert!(
            dt <= sum_len + radius * sum_ang + 1e-12,
            "{l}: moved {dt} m > {}",
            sum_len + radius * sum_ang
        );
    }
    eprintln!(
        "link frames at q = 0: moved ≤ {:.3} mm, turned ≤ {:.4}° (bounds {:.3} mm, {:.4}°)",
        worst.0 * 1e3,
        worst.1.to_degrees(),
        (sum_len + radius * sum_ang) * 1e3,
        sum_ang.to_degrees()
    );
}

/// Every line of the original is kept, but the origins of chain joints;
/// the additions come before `</robot>`.
fn check_untouched(c: &Case) -> usize {
    let a: Vec<&str> = c.text.lines().collect();
    let b: Vec<&str> = c.patched.lines().collect();
    let end = a.iter().rposition(|l| l.contains("</robot>")).unwrap();
    let added = b.len() - a.len();
    let mut changed = 0;
    for (i, l) in a.iter().enumerate() {
        let m = if i < end { b[i] } else { b[i + added] };
        if *l != m {
            assert!(
                l.contains("<origin") && m.contains("<origin"),
                "line {}: {l} → {m}",
                i + 1
            );
            changed += 1;
        }
    }
    changed
}

#[test]
fn kr150_patched_urdf_reproduces_the_calibration() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let urdf = dir.join("kr150_like.urdf");
    let poly = load_robot(&urdf, None, None).unwrap();
    let data = read_csv(&dir.join("six_axis_200.csv"), &poly, Units::default()).unwrap();
    let c = case(&urdf, None, &data.of(Split::Ident), &data.of(Split::Verif));
    check_fk(&c, &["point1_measured".to_string()]);
    check_link_frames(&c, "base_link");
    let changed = check_untouched(&c);
    assert!(changed <= 6, "{changed} origins changed");
    // joint1's origin is not touched by the calibration (its θ, d are not identifiable).
    assert!(
        c.patched
            .contains("<origin xyz=\"0 0 0.75\" rpy=\"0 -0 0\"/>")
    );
}

#[test]
fn tiago_patched_urdf_keeps_every_link_and_reproduces_the_calibration() {
    let Some(dir) = common::dataset("tiago_mocap") else {
        return;
    };
    let urdf = dir.join("tiago_48_schunk.urdf");
    let tip = "wrist_ft_tool_link";
    let poly = load_robot(&urdf, None, Some(tip)).unwrap();
    let train = read_csv(
        &dir.join("qualisys_2021-11-30_static_postures.csv"),
        &poly,
        Units::default(),
    )
    .unwrap();
    let valid = read_csv(
        &dir.join("qualisys_2021-11-26_static_postures.csv"),
        &poly,
        Units::default(),
    )
    .unwrap();
    let mut poly4 = poly.clone();
    poly4.tools = (1..=train.points)
        .map(|k| calbench::model::polygon::PolyTool {
            name: format!("point{k}"),
            point: poly.tools[0].point,
        })
        .collect();
    let tmp = tempfile::tempdir().unwrap();
    let desc = tmp.path().join("tiago.urdf");
    std::fs::copy(&urdf, &desc).unwrap();
    // Four markers: the description's one point stands for all four.
    let model = KinematicModel::from_polygon(poly4);
    let names: Vec<String> = model.chain.joints.iter().map(|j| j.name.clone()).collect();
    let verif: Vec<Observation> = valid.rows.into_iter().map(|(_, o)| o).collect();
    let cal = calibrate(
        model,
        &train.of(Split::Ident),
        &verif,
        &CalibrateOptions {
            approach: ApproachMode::Off,
            ..CalibrateOptions::default()
        },
    )
    .unwrap();
    let text = std::fs::read_to_string(&urdf).unwrap();
    let patched = calibrated_urdf(&rendered(&cal, &urdf, &text, Some(tip), true));
    // By default (--urdf-root robot) the file keeps its own root: the same
    // file without the measuring_frame link and joint, so in a TF tree
    // base_footprint keeps one parent (none); the base is in calibration.yaml.
    let own_files = rendered(&cal, &urdf, &text, Some(tip), false);
    let own_root = &calibrated_urdf(&own_files);
    let c = Case {
        cal,
        text,
        patched,
        names,
    };
    let count = |t: &str, s: &str| t.matches(s).count();
    assert_eq!(count(&c.text, "<link "), 56);
    assert_eq!(
        count(&c.patched, "<link "),
        56 + 4 + 1,
        "four points and the measuring frame"
    );
    for el in [
        "<visual",
        "<collision",
        "<inertial",
        "<limit",
        "<mesh",
        "<transmission",
    ] {
        assert_eq!(count(&c.text, el), count(&c.patched, el), "{el}");
    }
    let body = |t: &str| -> Vec<String> {
        t.lines()
            .filter(|l| !l.contains("measuring_frame") && !l.contains("<!-- calbench"))
            .map(String::from)
            .collect()
    };
    assert!(!own_root.contains("measuring_frame"));
    // Both are valid XML and URDF (a comment holds no "--").
    for t in [own_root.as_str(), c.patched.as_str()] {
        urdf_rs::read_from_string(t).expect("the patched URDF parses");
    }
    assert_eq!(body(own_root), body(&c.patched));
    assert_eq!(count(own_root, "<link "), 56 + 4);
    let points: Vec<String> = (1..=4).map(|k| format!("point{k}_measured")).collect();
    check_fk(&c, &points);
    check_link_frames(&c, "base_footprint");
    let changed = check_untouched(&c);
    assert!((1..=9).contains(&changed), "{changed} origins changed");
    assert!(own_files.iter().any(|f| f.0 == "calibration.yaml"));
}

/// `bench calibrate --urdf-root`: `robot` (the default) keeps the file's
/// own root, `measuring` adds `measuring_frame` above it, anything else is a
/// one-line error before any work, with nothing written.
#[test]
fn urdf_root_flag() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let urdf = dir.join("kr150_like.urdf");
    let csv = dir.join("six_axis_200.csv");
    let run = |extra: &[&str], out: &Path| {
        let mut args = vec![
            "calibrate",
            common::s(&urdf),
            "--data",
            common::s(&csv),
            "--out",
            common::s(out),
        ];
        args.insert(1, "--robot");
        args.extend_from_slice(extra);
        common::bench(&args)
    };
    let own = tmp.path().join("own");
    let (ok, _, err) = run(&[], &own);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(own.join("calibrated.urdf")).unwrap();
    assert!(
        !text.contains("measuring_frame"),
        "default: the file's own root"
    );
    assert!(
        std::fs::read_to_string(own.join("calibration.yaml"))
            .unwrap()
            .contains("base_frame")
    );
    let meas = tmp.path().join("meas");
    let (ok, _, err) = run(&["--urdf-root", "measuring"], &meas);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(meas.join("calibrated.urdf")).unwrap();
    assert!(text.contains("<link name=\"measuring_frame\"/>"));
    let bad = tmp.path().join("bad");
    let (ok, _, err) = run(&["--urdf-root", "up"], &bad);
    assert!(!ok && err.contains("--urdf-root 'up'"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!bad.exists());
}

/// A TOML robot's `calibrated.urdf` (the bare chain): rooted at the robot's
/// own root by default and at `measuring_frame` with `--urdf-root
/// measuring`, as a URDF robot's; `<limit>` effort and velocity from the
/// TOML's `effort`, `velocity` (which `describe` takes from a URDF), and
/// where the TOML has none, 0 with an `urdf_limits` warning naming the
/// joints; half a pair is a one-line error naming the key.
#[test]
fn a_toml_robots_urdf_roots_and_limits() {
    let Some(dir) = common::dataset("kr150_synthetic") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let csv = dir.join("six_axis_200.csv");
    let rated_toml = tmp.path().join("rated.toml");
    let (ok, _, err) = common::bench(&[
        "describe",
        "--robot",
        common::s(&dir.join("kr150_like.urdf")),
        "--out",
        common::s(&rated_toml),
    ]);
    assert!(ok, "{err}");
    let rated = std::fs::read_to_string(&rated_toml).unwrap();
    assert_eq!(rated.matches("effort = 1000.0").count(), 6, "{rated}");
    assert_eq!(rated.matches("velocity = 2.0").count(), 6, "{rated}");
    let bare_text: String = rated
        .lines()
        .filter(|l| !l.starts_with("effort = ") && !l.starts_with("velocity = "))
        .map(|l| format!("{l}\n"))
        .collect();
    let bare = tmp.path().join("bare.toml");
    std::fs::write(&bare, &bare_text).unwrap();
    let run = |robot: &Path, extra: &[&str], out: &Path| {
        let mut args = vec![
            "calibrate",
            "--robot",
            common::s(robot),
            "--data",
            common::s(&csv),
            "--groups",
            "00001",
            "--approach",
            "off",
            "--out",
            common::s(out),
        ];
        args.extend_from_slice(extra);
        common::bench(&args)
    };
    let own = tmp.path().join("own");
    let (ok, _, err) = run(&bare, &[], &own);
    assert!(ok, "{err}");
    let urdf = std::fs::read_to_string(own.join("calibrated.urdf")).unwrap();
    assert!(!urdf.contains("measuring_frame") && !urdf.contains("base_registration"));
    assert_eq!(urdf.matches("effort=\"0\" velocity=\"0\"").count(), 6);
    assert!(
        err.contains("warning (urdf_limits)")
            && err.contains("joint1, joint2, joint3, joint4, joint5, joint6"),
        "{err}"
    );
    let report = common::report(&own);
    assert!(
        report["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w["kind"] == "urdf_limits")
    );
    let meas = tmp.path().join("meas");
    let (ok, _, err) = run(&rated_toml, &["--urdf-root", "measuring"], &meas);
    assert!(ok, "{err}");
    let urdf = std::fs::read_to_string(meas.join("calibrated.urdf")).unwrap();
    assert!(urdf.contains("<link name=\"measuring_frame\"/>"));
    assert_eq!(
        urdf.matches("effort=\"1000\" velocity=\"2\"").count(),
        6,
        "{urdf}"
    );
    assert!(!err.contains("urdf_limits"), "{err}");
    // Half a pair.
    let half = tmp.path().join("half.toml");
    std::fs::write(&half, rated.replacen("velocity = 2.0\n", "", 1)).unwrap();
    let out = tmp.path().join("half");
    let (ok, _, err) = run(&half, &[], &out);
    assert!(
        !ok && err.contains("give 'effort' and 'velocity' together"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!out.exists());
}
