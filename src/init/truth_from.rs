//! `bench init --truth-from DIR`: the truth and the cell of a real
//! calibration (the output of `bench calibrate`), so that the bench
//! describes *that* robot in *that* cell (docs/DESIGN.md §4.3).
//!
//! - Tolerances: per kind, the root mean square of the identified geometric
//!   corrections with their own estimation variance taken out,
//!   `σ² = mean(δ² − s²)` (lengths; directions; revolute zero offsets) —
//!   the registration (`base.*`, `tool.*`) is the cell, not the robot.
//! - Stiffness: `1 / c` of every identified compliance that is positive
//!   and significant (`t > 2`); the others keep the class rule.
//! - Lost motion: with approach-direction terms identified, the backlash
//!   bound `√3 ·` their RMS (a uniform half width on `[0, B]` has that RMS).
//! - The cell: the measured points where the calibration put them, the
//!   robot's base in the measuring frame as registered (the instrument at
//!   the measuring frame's origin), the identification and verification
//!   counts, and the joint ranges of the data as the robot's limits.
//!
//! The instrument's noise stays the instrument's; what the real residual
//! leaves beyond it is given to the truth as transmission harmonics
//! ([`crate::init::harmonics`]).

use crate::error::{Error, Result};
use crate::model::polygon::{JointKind, PolyTool, Polygon};
use crate::model::transform::Frame;
use nalgebra::Point3;
use std::path::Path;

/// What a real calibration says of its robot and cell.
#[derive(Debug, Clone, PartialEq)]
pub struct RealCell {
    /// The calibration directory.
    pub dir: String,
    /// Its code.
    pub code: String,
    /// Positions σ (mm), or `None` with no length identified.
    pub length_mm: Option<f64>,
    /// Directions σ (°).
    pub angle_deg: Option<f64>,
    /// Revolute zero offsets σ (°).
    pub offset_deg: Option<f64>,
    /// How many corrections of each kind the RMS is over.
    pub counts: [usize; 3],
    /// Per joint: the identified stiffness (N·m/rad, N/m) and its t, where
    /// the compliance is positive and significant.
    pub stiffness: Vec<Option<(f64, f64)>>,
    /// Backlash bound (arcmin) from identified approach terms.
    pub backlash_arcmin: Option<f64>,
    /// The measured points (robot frame, zero position).
    pub tools: Vec<PolyTool>,
    /// The robot's base in the measuring frame.
    pub base: Frame,
    /// Identification and verification poses.
    pub poses: (usize, usize),
    /// Per joint, the data's range (rad, m).
    pub ranges: Vec<[f64; 2]>,
    /// The identification's noise estimate per coordinate (mm).
    pub sigma_hat_mm: f64,
    /// Per kind (lengths mm, directions °, zero offsets °), the RMS of the
    /// identified corrections' standard errors: how well the calibration
    /// knows the robot.
    pub std_rms: [Option<f64>; 3],
    /// `calibrated.toml`'s text: the robot as the calibration found it.
    pub calibrated_toml: String,
    /// `poses.csv`'s text: the calibration's poses (SI).
    pub poses_csv: String,
    /// Its verification mean and RMS (mm), for the comparison.
    pub verification: Option<(f64, f64)>,
}

fn bad(dir: &str, what: impl std::fmt::Display) -> Error {
    Error::Option(format!("--truth-from {dir}: {what}"))
}

/// Reads the calibration in `dir` for the nominal robot `nominal`.
pub fn read(dir: &Path, nominal: &Polygon) -> Result<RealCell> {
    let d = dir.display().to_string();
    let report_path = dir.join("report.json");
    let text = std::fs::read_to_string(&report_path).map_err(|e| {
        bad(
            &d,
            format!("cannot read report.json ({e}): give the output directory of bench calibrate"),
        )
    })?;
    let r: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| bad(&d, format!("report.json is not JSON: {e}")))?;
    let robot = r["robot"].as_str().unwrap_or("");
    if robot != nominal.name {
        return Err(bad(
            &d,
            format!(
                "the calibration is of robot '{robot}', the description given is '{}'",
                nominal.name
            ),
        ));
    }
    let cal_toml = dir.join("calibrated.toml");
    let cal = crate::model::robot_toml::load_robot(&cal_toml, None, None).map_err(|e| {
        bad(
            &d,
            format!("calibrated.toml: {e} (a failed calibration has none)"),
        )
    })?;
    if cal.joints.len() != nominal.joints.len()
        || cal
            .joints
            .iter()
            .zip(&nominal.joints)
            .any(|(a, b)| a.name != b.name)
    {
        return Err(bad(
            &d,
            "calibrated.toml's joints are not the description's (names or count differ)",
        ));
    }
    let params = r["parameters"]
        .as_array()
        .ok_or_else(|| bad(&d, "report.json has no parameters"))?;
    let Corrections {
        sums,
        std_sums,
        counts,
        stiffness,
        approach,
    } = corrections(params, nominal);
    let rms = |k: usize, to: fn(f64) -> f64| {
        (counts[k] > 0).then(|| to((sums[k] / counts[k] as f64).max(0.0).sqrt()))
    };
    let backlash_arcmin = (!approach.is_empty()).then(|| {
        let r = (approach.iter().map(|h| h * h).sum::<f64>() / approach.len() as f64).sqrt();
        3f64.sqrt() * r.to_degrees() * 60.0
    });
    let bf = &r["base_frame"];
    let v3 = |v: &serde_json::Value| -> Option<[f64; 3]> {
        let a = v.as_array()?;
        Some([
            a.first()?.as_f64()?,
            a.get(1)?.as_f64()?,
            a.get(2)?.as_f64()?,
        ])
    };
    let base = match (v3(&bf["xyz"]), v3(&bf["rpy"])) {
        (Some(x), Some(rpy)) => Frame::from_xyz_rpy(x, rpy),
        _ => return Err(bad(&d, "report.json has no base_frame")),
    };
    let ident = r["identification"]["poses"].as_u64().unwrap_or(0) as usize;
    let verif = r["verification"]["after"]["poses"].as_u64().unwrap_or(0) as usize;
    if ident == 0 {
        return Err(bad(&d, "report.json has no identification poses"));
    }
    let ranges_json = r["joint_ranges"].as_array().ok_or_else(|| {
        bad(
            &d,
            "report.json has no joint_ranges (written by bench calibrate since this version): calibrate again",
        )
    })?;
    let mut ranges = Vec::new();
    for (j, jr) in nominal.joints.iter().zip(ranges_json) {
        match (jr["joint"].as_str(), jr["min"].as_f64(), jr["max"].as_f64()) {
            (Some(n), Some(lo), Some(hi)) if n == j.name && lo <= hi => ranges.push([lo, hi]),
            _ => {
                return Err(bad(
                    &d,
                    format!("report.json: joint_ranges of '{}' unreadable", j.name),
                ));
            }
        }
    }
    if ranges.len() != nominal.joints.len() {
        return Err(bad(
            &d,
            "report.json: joint_ranges do not cover every joint",
        ));
    }
    let std_rms = [
        (counts[0] > 0).then(|| (std_sums[0] / counts[0] as f64).sqrt() * 1e3),
        (counts[1] > 0).then(|| (std_sums[1] / counts[1] as f64).sqrt().to_degrees()),
        (counts[2] > 0).then(|| (std_sums[2] / counts[2] as f64).sqrt().to_degrees()),
    ];
    let calibrated_toml =
        std::fs::read_to_string(&cal_toml).map_err(|e| bad(&d, format!("calibrated.toml: {e}")))?;
    let poses_csv = std::fs::read_to_string(dir.join("poses.csv")).map_err(|e| {
        bad(
            &d,
            format!("cannot read poses.csv ({e}): written by bench calibrate since this version; calibrate again"),
        )
    })?;
    let verification = r["verification"]["after"]["mean_mm"]
        .as_f64()
        .zip(r["verification"]["after"]["rms_mm"].as_f64());
    Ok(RealCell {
        dir: d,
        code: r["code"].as_str().unwrap_or("").to_string(),
        length_mm: rms(0, |v| v * 1e3),
        angle_deg: rms(1, f64::to_degrees),
        offset_deg: rms(2, f64::to_degrees),
        counts,
        stiffness,
        backlash_arcmin,
        tools: cal
            .tools
            .iter()
            .map(|t| PolyTool {
                name: t.name.clone(),
                point: Point3::from(t.point.coords.map(|v| (v * 1e6).round() / 1e6)),
            })
            .collect(),
        base,
        poses: (ident, verif),
        ranges,
        sigma_hat_mm: r["sigma_hat_mm"].as_f64().unwrap_or(0.0),
        std_rms,
        calibrated_toml,
        poses_csv,
        verification,
    })
}

/// The identified parameters of a report, summed per kind (lengths,
/// directions, revolute zero offsets: `δ² − s²` and `s²`), the significant
/// positive compliances as stiffness (with their t), and the approach terms.
struct Corrections {
    sums: [f64; 3],
    std_sums: [f64; 3],
    counts: [usize; 3],
    stiffness: Vec<Option<(f64, f64)>>,
    approach: Vec<f64>,
}

/// [`Corrections`] of report.json's `parameters` for the robot `nominal`
/// (`base.*` and `tool.*` are the cell, left out).
fn corrections(params: &[serde_json::Value], nominal: &Polygon) -> Corrections {
    let kind_of = |joint: &str| {
        joint
            .strip_prefix('j')
            .and_then(|n| n.parse::<usize>().ok())
            .and_then(|n| nominal.joints.get(n.wrapping_sub(1)))
            .map(|j| j.kind)
    };
    let mut sums = [0.0f64; 3];
    let mut std_sums = [0.0f64; 3];
    let mut counts = [0usize; 3];
    let mut stiffness = vec![None; nominal.joints.len()];
    let mut approach = Vec::new();
    for p in params {
        if p["identified"].as_bool() != Some(true) {
            continue;
        }
        let name = p["name"].as_str().unwrap_or("");
        let (Some(v), Some(n), Some(s)) = (
            p["value"].as_f64(),
            p["nominal"].as_f64(),
            p["std"].as_f64(),
        ) else {
            continue;
        };
        let delta = v - n;
        let Some((joint, what)) = name.split_once('.') else {
            continue;
        };
        if joint == "base" || joint == "tool" {
            continue;
        }
        let kind = kind_of(joint);
        let slot = match (what, kind) {
            ("a" | "d" | "s" | "x" | "y" | "z", _) => Some(0),
            ("alpha" | "beta", _) => Some(1),
            ("theta", Some(JointKind::Revolute)) => Some(2),
            ("theta", _) => Some(1),
            ("compliance", _) => {
                let t = p["t"].as_f64().unwrap_or(0.0);
                if v > 0.0 && t > 2.0 {
                    let j: usize = joint[1..].parse().unwrap_or(0);
                    if (1..=stiffness.len()).contains(&j) {
                        stiffness[j - 1] = Some((1.0 / v, t));
                    }
                }
                None
            }
            ("approach", _) => {
                approach.push(delta);
                None
            }
            _ => None,
        };
        if let Some(k) = slot {
            sums[k] += delta * delta - s * s;
            std_sums[k] += s * s;
            counts[k] += 1;
        }
    }
    Corrections {
        sums,
        std_sums,
        counts,
        stiffness,
        approach,
    }
}
