//! Plausibility and extrapolation warnings of a calibration (`report.json`
//! `warnings`): what a user must know before trusting the calibrated robot.

use crate::identify::model_choice::significance::ToleranceSize;
use crate::identify::solve::problem::Observation;
use crate::model::params::Param;
use crate::units::Units;
use serde::Serialize;
use serde_json::{Value, json};

/// |t| below which a kept parameter is reported as weak.
pub const WEAK_T: f64 = 2.0;

/// Verification points listed as the worst predicted.
pub const WORST_POINTS: usize = 5;

/// One warning: its kind (`large_correction`, `weak_parameter`,
/// `extrapolation`, `worst_points`, `outliers`, `previous_move`,
/// `model_form`), a sentence, and the data behind it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// Kind of the warning.
    pub kind: String,
    /// What it means, in one sentence.
    pub message: String,
    /// Details (parameters, poses, …); merged into the warning's JSON object.
    #[serde(flatten)]
    pub details: serde_json::Map<String, Value>,
}

impl Warning {
    /// A warning with details (an object; anything else is dropped).
    pub fn new(kind: &str, message: String, details: Value) -> Warning {
        Warning {
            kind: kind.into(),
            message,
            details: match details {
                Value::Object(m) => m,
                _ => serde_json::Map::new(),
            },
        }
    }
}

/// Kinematic and non-geometric corrections larger than the description's
/// tolerance would explain (registration parameters excluded).
pub fn large_corrections(
    params: &[Param],
    p: &[f64],
    identified: &[usize],
    plausible: &ToleranceSize,
) -> Option<Warning> {
    let big: Vec<Value> = identified
        .iter()
        .filter(|&&i| plausible.exceeded(&params[i], p[i] - params[i].nominal))
        .map(|&i| {
            json!({"parameter": params[i].name, "correction": p[i] - params[i].nominal,
                   "plausible": plausible.units(&params[i]) * params[i].scale})
        })
        .collect();
    if big.is_empty() {
        return None;
    }
    let names: Vec<&str> = big.iter().filter_map(|v| v["parameter"].as_str()).collect();
    Some(Warning::new(
        "large_correction",
        format!(
            "{} correction(s) larger than a tolerance explains (angle > {:.3}°, length or TCP effect > {:.1} mm): {} — check units, zero positions and the description",
            big.len(),
            plausible.angle.to_degrees(),
            plausible.length * 1e3,
            names.join(", ")
        ),
        json!({ "parameters": big }),
    ))
}

/// Kept (non-registration) parameters with |t| < [`WEAK_T`]: `(name, t)`.
pub fn weak_parameters(weak: &[(String, f64)]) -> Option<Warning> {
    if weak.is_empty() {
        return None;
    }
    let list: Vec<Value> = weak
        .iter()
        .map(|(n, t)| json!({"parameter": n, "t": t}))
        .collect();
    Some(Warning::new(
        "weak_parameter",
        format!(
            "{} identified parameter(s) with |t| < {WEAK_T} (correction within two standard deviations of nominal): {}",
            weak.len(),
            weak.iter()
                .map(|(n, t)| format!("{n} ({t:+.2})"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        json!({ "parameters": list }),
    ))
}

/// A joint as the warnings name it: its name and whether its value is a
/// length.
#[derive(Debug, Clone)]
pub struct JointUnit {
    /// The joint's name.
    pub name: String,
    /// Prismatic (a length), else revolute (an angle).
    pub prismatic: bool,
}

/// Where verification observations came from: one file name per
/// observation, the files' units, the joints.
pub struct Origin<'a> {
    /// The file of each verification observation.
    pub files: &'a [&'a str],
    /// The units of the files (joint values are quoted in them).
    pub units: Units,
    /// The joints, in the model's order.
    pub joints: &'a [JointUnit],
    /// The measured points' names, in order (`point3`, `tcp`: the naming
    /// rule of [`crate::model::polygon::measured_points`]).
    pub points: &'a [String],
}

impl Origin<'_> {
    /// Joint `j`'s value `v` (SI) in the file's unit, with its name.
    fn value(&self, j: usize, v: f64) -> (f64, &'static str) {
        self.units.joint(self.joints[j].prismatic, v)
    }

    /// The name of measured point `k` (1-based); `point {k}` where none is
    /// known.
    fn point_name(&self, k: usize) -> String {
        self.points
            .get(k - 1)
            .cloned()
            .unwrap_or_else(|| format!("point {k}"))
    }
}

/// Verification poses with a joint value outside the identification poses'
/// range of that joint: `file:line joint = value unit outside [lo, hi] unit`,
/// in the units of the data file; the JSON has the SI values (`value`,
/// `range`) and the file's (`in_file`).
pub fn extrapolation(at: &Origin, ident: &[Observation], verif: &[Observation]) -> Option<Warning> {
    let n = at.joints.len();
    let mut lo = vec![f64::INFINITY; n];
    let mut hi = vec![f64::NEG_INFINITY; n];
    for o in ident {
        for j in 0..n {
            lo[j] = lo[j].min(o.q[j]);
            hi[j] = hi[j].max(o.q[j]);
        }
    }
    let mut out = Vec::new();
    let mut text = Vec::new();
    let mut poses = std::collections::BTreeSet::new();
    for (o, file) in verif.iter().zip(at.files) {
        for j in 0..n {
            if o.q[j] < lo[j] || o.q[j] > hi[j] {
                let (v, unit) = at.value(j, o.q[j]);
                let (a, b) = (at.value(j, lo[j]).0, at.value(j, hi[j]).0);
                let name = &at.joints[j].name;
                poses.insert((file.to_string(), o.line));
                if text.len() < 6 {
                    text.push(format!(
                        "{file}:{} {name} = {v:.4} {unit} outside [{a:.4}, {b:.4}] {unit}",
                        o.line
                    ));
                }
                out.push(
                    json!({"file": file, "line": o.line, "joint": name, "value": o.q[j],
                                "range": [lo[j], hi[j]],
                                "in_file": {"value": v, "range": [a, b], "unit": unit}}),
                );
            }
        }
    }
    if out.is_empty() {
        return None;
    }
    Some(Warning::new(
        "extrapolation",
        format!(
            "{} verification pose(s) have joint values outside the identification poses' range (the model extrapolates there): {}{}",
            poses.len(),
            text.join("; "),
            if out.len() > text.len() { "; …" } else { "" }
        ),
        json!({ "poses": out }),
    ))
}

/// The [`WORST_POINTS`] verification points predicted worst (`file:line
/// name e mm`, the point by its name), with their joint values (SI, and in the file's units).
/// `norms` (m) in point order of `verif`.
pub fn worst_points(at: &Origin, verif: &[Observation], norms: &[f64]) -> Option<Warning> {
    let mut pts = Vec::new();
    let mut k = 0;
    for (o, file) in verif.iter().zip(at.files) {
        for (pi, m) in o.points.iter().enumerate() {
            if m.is_some() {
                pts.push((norms[k], *file, o.line, pi + 1, &o.q));
                k += 1;
            }
        }
    }
    if pts.is_empty() {
        return None;
    }
    pts.sort_by(|a, b| b.0.total_cmp(&a.0));
    let worst: Vec<Value> = pts
        .iter()
        .take(WORST_POINTS)
        .map(|(e, file, line, pt, q)| {
            let in_file: Vec<f64> = q
                .iter()
                .enumerate()
                .map(|(j, &v)| at.value(j, v).0)
                .collect();
            let units: Vec<&str> = (0..q.len()).map(|j| at.value(j, 0.0).1).collect();
            json!({"file": file, "line": line, "point": pt, "point_name": at.point_name(*pt),
                   "error_mm": e * 1e3, "joints": q,
                   "in_file": {"joints": in_file, "units": units}})
        })
        .collect();
    Some(Warning::new(
        "worst_points",
        format!(
            "worst predicted verification points: {}",
            pts.iter()
                .take(WORST_POINTS)
                .map(|(e, file, line, pt, _)| {
                    format!("{file}:{line} {} {:.3} mm", at.point_name(*pt), e * 1e3)
                })
                .collect::<Vec<_>>()
                .join(", ")
        ),
        json!({ "points": worst }),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::{Group, Quantity};
    use nalgebra::Point3;

    fn param(name: &str, quantity: Quantity, registration: bool) -> Param {
        Param {
            name: name.into(),
            group: Group::Kinematic,
            quantity,
            nominal: 0.1,
            scale: 1e-6,
            registration,
        }
    }

    fn obs(q: &[f64], line: usize) -> Observation {
        Observation {
            q: q.to_vec(),
            points: vec![Some(Point3::origin())],
            line,
            approach: Vec::new(),
        }
    }

    #[test]
    fn large_corrections_use_the_plausible_sizes_and_skip_registration() {
        let params = [
            param("j1.theta", Quantity::Angle, false),
            param("j2.d", Quantity::Length, false),
            param("base.x", Quantity::Length, true),
            param("j3.alpha", Quantity::Angle, false),
        ];
        let pl = ToleranceSize::default();
        // 1.2° and 12 mm too large; the base frame may move anywhere; 0.5° fine.
        let p = [
            0.1 + 1.2f64.to_radians(),
            0.1 + 0.012,
            0.1 + 5.0,
            0.1 + 0.5f64.to_radians(),
        ];
        let w = large_corrections(&params, &p, &[0, 1, 2, 3], &pl).unwrap();
        assert_eq!(w.kind, "large_correction");
        let names: Vec<&str> = w.details["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v["parameter"].as_str().unwrap())
            .collect();
        assert_eq!(names, ["j1.theta", "j2.d"]);
        let p_ok = [0.1 + 0.9f64.to_radians(), 0.1 + 0.009, 5.0, 0.1];
        assert!(large_corrections(&params, &p_ok, &[0, 1, 2, 3], &pl).is_none());
    }

    #[test]
    fn weak_parameters_are_listed_with_their_t() {
        assert!(weak_parameters(&[]).is_none());
        let w = weak_parameters(&[("j7.alpha".into(), 1.4)]).unwrap();
        assert_eq!(w.kind, "weak_parameter");
        assert!(w.message.contains("j7.alpha (+1.40)"), "{}", w.message);
    }

    fn joints(names: &[(&str, bool)]) -> Vec<JointUnit> {
        names
            .iter()
            .map(|&(n, prismatic)| JointUnit {
                name: n.into(),
                prismatic,
            })
            .collect()
    }

    #[test]
    fn extrapolation_names_file_line_joint_and_value_in_the_file_units() {
        let joints = joints(&[("a", false), ("b", false), ("c", true)]);
        let units = Units::parse("mm", "deg").unwrap();
        let files = ["data.csv", "verify.csv"];
        let at = Origin {
            files: &files,
            units,
            joints: &joints,
            points: &[],
        };
        let ident = [obs(&[0.0, -1.0, 0.1], 2), obs(&[1.0, 1.0, 0.2], 3)];
        assert!(extrapolation(&at, &ident, &[obs(&[0.5, 0.0, 0.15], 9)]).is_none());
        let w = extrapolation(
            &at,
            &ident,
            &[obs(&[0.5, 0.0, 0.15], 9), obs(&[0.5, 1.5, 0.25], 10)],
        )
        .unwrap();
        assert_eq!(w.kind, "extrapolation");
        let poses = w.details["poses"].as_array().unwrap();
        assert_eq!(poses.len(), 2);
        assert_eq!(poses[0]["file"], "verify.csv");
        assert_eq!(poses[0]["line"], 10);
        assert_eq!(poses[0]["joint"], "b");
        assert_eq!(poses[0]["value"], 1.5);
        assert_eq!(poses[0]["range"], json!([-1.0, 1.0]));
        let deg = poses[0]["in_file"]["value"].as_f64().unwrap();
        assert!((deg - 1.5f64.to_degrees()).abs() < 1e-12);
        assert_eq!(poses[0]["in_file"]["unit"], "deg");
        assert_eq!(poses[1]["in_file"]["unit"], "mm");
        assert!(
            w.message
                .contains("verify.csv:10 b = 85.9437 deg outside [-57.2958, 57.2958] deg"),
            "{}",
            w.message
        );
        assert!(
            w.message
                .contains("verify.csv:10 c = 250.0000 mm outside [100.0000, 200.0000] mm"),
            "{}",
            w.message
        );
        assert!(
            w.message.starts_with("1 verification pose(s)"),
            "{}",
            w.message
        );
    }

    #[test]
    fn worst_points_are_the_five_largest_with_file_line_and_joints() {
        let verif: Vec<Observation> = (0..7).map(|i| obs(&[i as f64], 10 + i)).collect();
        let norms = [1e-3, 7e-3, 2e-3, 6e-3, 3e-3, 5e-3, 4e-3];
        let joints = joints(&[("a", false)]);
        let files = [
            "d.csv", "d.csv", "d.csv", "d.csv", "v.csv", "v.csv", "v.csv",
        ];
        let at = Origin {
            files: &files,
            units: Units::parse("m", "deg").unwrap(),
            joints: &joints,
            points: &[],
        };
        let w = worst_points(&at, &verif, &norms).unwrap();
        let pts = w.details["points"].as_array().unwrap();
        let lines: Vec<u64> = pts.iter().map(|p| p["line"].as_u64().unwrap()).collect();
        assert_eq!(lines, [11, 13, 15, 16, 14]);
        assert_eq!(pts[0]["joints"], json!([1.0]));
        assert_eq!(pts[0]["file"], "d.csv");
        assert_eq!(pts[2]["file"], "v.csv");
        assert_eq!(pts[0]["in_file"]["units"], json!(["deg"]));
        assert!((pts[0]["error_mm"].as_f64().unwrap() - 7.0).abs() < 1e-12);
        assert!(
            w.message.contains("d.csv:11 point 1 7.000 mm, d.csv:13"),
            "{}",
            w.message
        );
        assert!(worst_points(&at, &[], &[]).is_none());
    }
}
