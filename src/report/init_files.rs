//! The files `bench init` writes: `scenario.toml`, commented key by key,
//! and `robot.toml`, the robot's polygon TOML with every derived value's
//! source above its joint.

use crate::init::{InitDesign, Instrument, POSES_FILE, ROBOT_FILE, SCENARIO_FILE, TRUTH_FILE};
use crate::model::robot_toml::to_toml_string;
use std::fmt::Write as _;

/// `v` as TOML writes a float (always with a point or exponent).
fn num(v: f64) -> String {
    let s = format!("{v}");
    if s.contains(['.', 'e', 'E']) || !v.is_finite() {
        s
    } else {
        format!("{s}.0")
    }
}

/// A point as a TOML array.
fn arr(p: &nalgebra::Point3<f64>) -> String {
    format!("[{}, {}, {}]", num(p.x), num(p.y), num(p.z))
}

/// Every line of `text` as a `# ` comment.
fn comment(out: &mut String, text: &str) {
    for l in text.lines() {
        let _ = writeln!(out, "# {l}");
    }
}

/// The robot's TOML: the polygon, its header, and above every `[[joints]]`
/// the sources of that joint's derived values.
pub fn robot_toml(d: &InitDesign) -> String {
    let mut header = format!(
        "{} for a calbench scenario, written by bench init (calbench {}) from\n{}.\nUnits: m, rad, kg, N·m/rad; everything at the zero position in the robot frame.\nReach {:.3} m (the chain's length at the zero position).",
        d.polygon.name,
        env!("CARGO_PKG_VERSION"),
        d.source,
        d.reach
    );
    for s in &d.sources.robot {
        header.push('\n');
        header.push_str(s);
    }
    let text = to_toml_string(&d.polygon, &header);
    let mut out = String::new();
    let mut k = 0;
    for line in text.lines() {
        if line == "[[joints]]" {
            if let Some(src) = d.sources.joints.get(k) {
                out.push('\n');
                for s in src {
                    let _ = writeln!(out, "# {}: {s}", d.polygon.joints[k].name);
                }
            }
            k += 1;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// `truth.toml`: the calibrated description, with a header saying so.
pub fn truth_toml(d: &InitDesign) -> Option<String> {
    let rc = d.real.as_ref()?;
    let mut s = String::new();
    comment(
        &mut s,
        &format!(
            "The true robot of this scenario: calibrated.toml of {} (code {}), unchanged below.\nThe controller knows robot.toml; the simulated robots are drawn around this one.",
            rc.dir, rc.code
        ),
    );
    s.push_str(&rc.calibrated_toml);
    Some(s)
}

/// `poses.csv`: the calibration's poses.
pub fn poses_csv(d: &InitDesign) -> Option<String> {
    d.real.as_ref().map(|rc| rc.poses_csv.clone())
}

/// The scenario's TOML, each key with its source.
pub fn scenario_toml(d: &InitDesign, name: &str) -> String {
    let mut s = String::new();
    comment(
        &mut s,
        &format!(
            "A scenario for {}, written by bench init (calbench {}).\nRun it as written: bench run {SCENARIO_FILE}; bench study {SCENARIO_FILE}.\nEvery key not written takes its default (README, \"Scenario keys\"); every\nderived value says where it came from (the class rule: docs/DESIGN.md §4.2).",
            d.source,
            env!("CARGO_PKG_VERSION")
        ),
    );
    for n in &d.notes {
        comment(&mut s, &format!("Note: {n}"));
    }
    let _ = writeln!(s, "name = \"{name}\"");
    let _ = writeln!(s, "robot = \"{ROBOT_FILE}\"");
    let _ = writeln!(s, "seed = 1\n");
    let _ = writeln!(s, "[monte_carlo]\nrobots = 20\n");
    let _ = writeln!(s, "[poses]");
    comment(
        &mut s,
        if d.real.is_some() {
            "The real calibration's identification and verification counts."
        } else {
            "Identification: three per parameter of the largest code (100 to 300)."
        },
    );
    if d.real.is_some() {
        comment(
            &mut s,
            "The calibration's own poses, measured as given (SI; not planned).",
        );
        let _ = writeln!(s, "file = \"{POSES_FILE}\"");
    }
    let _ = writeln!(s, "identification = {}", d.poses.0);
    let _ = writeln!(s, "verification = {}", d.poses.1);
    let _ = writeln!(
        s,
        "floor_z = 0.0                # m: the robot stands on the floor at z = 0 of its frame\n"
    );
    let _ = writeln!(s, "[identify]");
    comment(
        &mut s,
        "The codes the description supports: uncalibrated, kinematic, + transmission,\n+ eccentricity, + joint elasticity (masses and stiffness are in robot.toml).\nLink elasticity needs compliant true links (truth.link_ei): add both if yours bend.",
    );
    let _ = writeln!(
        s,
        "codes = [{}]",
        d.codes
            .iter()
            .map(|c| format!("\"{c}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(s);
    truth_section(&mut s, d);
    measurement_section(&mut s, d);
    s
}

/// `[truth]`, each key with its source.
fn truth_section(s: &mut String, d: &InitDesign) {
    let t = &d.tolerances;
    let _ = writeln!(s, "[truth]");
    comment(s, &d.tolerance_source);
    if d.real.is_some() {
        let _ = writeln!(s, "robot = \"{TRUTH_FILE}\"");
    }
    let _ = writeln!(s, "length_mm = {}", num(t.length_mm));
    let _ = writeln!(s, "angle_deg = {}", num(t.angle_deg));
    let _ = writeln!(s, "offset_deg = {}", num(t.offset_deg));
    if d.joint_stiffness.iter().any(Option::is_some) {
        comment(
            s,
            "The true gears' stiffness (the controller's robot.toml does not know it):",
        );
        for (j, k) in d.polygon.joints.iter().zip(&d.joint_stiffness) {
            if let Some((_, why)) = k {
                comment(s, &format!("  {}: {why}", j.name));
            }
        }
        let _ = writeln!(
            s,
            "joint_stiffness = {{ {} }}",
            d.polygon
                .joints
                .iter()
                .zip(&d.joint_stiffness)
                .filter_map(|(j, k)| k
                    .as_ref()
                    .map(|(k, _)| format!("{:?} = {}", j.name, num(*k))))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(b) = d.backlash_arcmin {
        comment(
            s,
            "Lost motion: √3 × the RMS of the approach-direction terms the calibration\nidentified (a half width uniform on [0, B] has RMS B/√3).",
        );
        let _ = writeln!(
            s,
            "backlash_arcmin = {}",
            num(crate::init::class_rule::round_sig(b, 2))
        );
    }
    if let Some((h, why)) = &d.harmonics {
        comment(s, why);
        let _ = writeln!(s, "harmonics_deg = {}", num(*h));
    }
    comment(
        s,
        "Gear ratios 1e-4, eccentricity 0.005°, stiffness ±10 %, backlash ≤ 1 arcmin\n(unless set above), masses ±5 %, centres of gravity 5 mm: the schema's\ndefaults (paper class).",
    );
    let _ = writeln!(s);
}

/// `[simulation]` and `[measurement]`, each key with its source.
fn measurement_section(s: &mut String, d: &InitDesign) {
    let m = &d.measurement;
    let _ = writeln!(s, "[simulation]");
    comment(
        s,
        "The validated defaults (docs/DESIGN.md §4.1): dt 10 ms, 0.2 s moves, the static\nsettle right after the move (the truth has no stick-slip).",
    );
    let _ = writeln!(s, "dt = 0.01\nmove_time = 0.2\nstatic_below = 1e9\n");
    let _ = writeln!(s, "[measurement]");
    match d.instrument {
        Instrument::Theodolites => {
            comment(
                s,
                "Precision theodolites (0.5″ per reading unless --noise), stations surveyed\nto 0.01 mm and 1″.",
            );
            let _ = writeln!(s, "sigma_arcsec = {}", num(d.noise));
            let _ = writeln!(s, "setup_error_mm = 0.01\nsetup_error_arcsec = 1.0");
        }
        Instrument::Tracker => {
            comment(
                s,
                "A laser tracker: 1″ angles, distance noise 0.01 mm unless --noise (data\nsheets' MPE / 2).",
            );
            let _ = writeln!(s, "sigma_arcsec = 1.0");
        }
        Instrument::Mocap => {
            comment(
                s,
                "Motion capture: isotropic noise per coordinate (0.1 mm unless --noise).",
            );
        }
    }
    comment(
        s,
        "Capsule radius of a link without body.radius (every link in robot.toml has one).",
    );
    let _ = writeln!(s, "link_radius = {}", num(m.link_radius));
    comment(s, &format!("Placed: {}.", d.placement));
    if d.real.is_some() && d.instrument != Instrument::Theodolites {
        let b = &m.base;
        let rpy = b.rpy().map(|v| (v.to_degrees() * 1e6).round() / 1e6);
        comment(
            s,
            "The robot's base in the measuring frame, as the calibration registered it.",
        );
        let _ = writeln!(
            s,
            "base = {{ xyz = {}, rpy_deg = [{}, {}, {}] }}",
            arr(&nalgebra::Point3::from(
                b.origin.coords.map(|v| (v * 1e6).round() / 1e6)
            )),
            num(rpy[0]),
            num(rpy[1]),
            num(rpy[2])
        );
    }
    for st in &m.stations {
        let _ = writeln!(
            s,
            "\n[[measurement.stations]]\nposition = {}\nyaw_deg = {}",
            arr(&st.position),
            num(st.yaw.to_degrees().round())
        );
    }
    if let Some(tr) = &m.tracker {
        let _ = writeln!(
            s,
            "tracker = {{ position = {}, yaw_deg = {}, sigma_distance_mm = {} }}",
            arr(&tr.position),
            num(tr.yaw.to_degrees().round()),
            num(tr.sigma_distance * 1e3)
        );
    }
    if let Some(sigma) = m.mocap {
        let _ = writeln!(s, "mocap = {{ sigma_mm = {} }}", num(sigma * 1e3));
    }
}
