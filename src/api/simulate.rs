//! `bench simulate` as a library call: one Monte-Carlo robot of a scenario
//! measured by its virtual instrument, as the measurement CSV the command
//! writes (so a program, the command line and the Python package read the
//! same numbers).

use crate::api::Robot;
use crate::error::{Error, Result};
use crate::scenario::{MAX_POSES, load_cell};
use std::path::Path;

/// Identification poses of a simulation when none are asked for (`bench
/// simulate --poses`).
pub const DEFAULT_POSES: usize = 200;

/// A simulated data set.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The measurement CSV (`bench simulate`'s output, SI units).
    pub csv: String,
    /// Poses that could not be used (not seen by two stations, not settled).
    pub dropped: Vec<String>,
    /// The seed used (the scenario's, or the one given).
    pub seed: u64,
    /// The scenario's nominal robot (what the controller knows), for reading
    /// the CSV and calibrating.
    pub robot: Robot,
}

/// Simulates robot `robot` (0-based) of the scenario at `path` in measuring
/// session `session` (1-based: the same robot, the instrument set up anew):
/// `poses` identification and `verif` verification poses, `seed` instead of
/// the scenario's.
pub fn simulate(
    path: &Path,
    poses: usize,
    verif: usize,
    robot: u64,
    session: u32,
    seed: Option<u64>,
) -> Result<Simulation> {
    for (what, v) in [("poses", poses), ("verify-poses", verif)] {
        if v > MAX_POSES {
            return Err(Error::Option(format!(
                "--{what} {v}: at most {MAX_POSES} poses"
            )));
        }
    }
    if poses == 0 {
        return Err(Error::Option("--poses must be at least 1".into()));
    }
    if session == 0 {
        return Err(Error::Option("--session 0: sessions count from 1".into()));
    }
    let mut sc = load_cell(path)?;
    if let Some(s) = seed {
        sc.cell.seed = s;
    }
    let d =
        crate::cell::dataset::simulate_session(&sc.cell, &sc.model, robot, poses, verif, session)?;
    if d.identification.is_empty() {
        return Err(Error::Identification(format!(
            "{}: none of the {poses} identification poses could be measured",
            path.display()
        )));
    }
    let joints: Vec<&str> = sc
        .cell
        .nominal
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    let csv = crate::io::dataset_csv::to_csv(
        &joints,
        sc.cell.nominal.tools.len(),
        &d.identification,
        &d.verification,
    );
    let source = path.display().to_string();
    let p = sc.model.params.nominal();
    Ok(Simulation {
        csv,
        dropped: d.dropped,
        seed: sc.cell.seed,
        robot: Robot {
            model: sc.model,
            p,
            urdf: None,
            source,
            measuring_root: false,
        },
    })
}

/// Simulates robot `robot` of the scenario at `path` measured on exactly
/// the plan `poses_file` (`bench plan`'s `poses.csv`, joint values in
/// `units`): its rows in order, `via` rows moved through and not measured,
/// `measure` rows the identification poses, `verify` rows the
/// verification poses; the CSV carries each pose's approach directions
/// (`dir_<joint>`). `seed` instead of the scenario's.
pub fn simulate_plan(
    path: &Path,
    poses_file: &Path,
    units: crate::units::Units,
    robot: u64,
    seed: Option<u64>,
) -> Result<Simulation> {
    use crate::plan::measurement::{PlanRow, RowKind, measure_rows};
    let mut sc = load_cell(path)?;
    if let Some(s) = seed {
        sc.cell.seed = s;
    }
    let f = poses_file.display().to_string();
    let bad = |m: String| Error::Input(format!("--poses-from {f}: {m}"));
    let text = std::fs::read_to_string(poses_file).map_err(|e| bad(e.to_string()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| bad("empty".into()))?
        .split(',')
        .map(str::trim)
        .collect();
    let kind_col = header
        .iter()
        .position(|h| *h == "kind")
        .ok_or_else(|| bad("no 'kind' column (bench plan's poses.csv has one)".into()))?;
    let joints = &sc.model.polygon.joints;
    let cols: Vec<usize> = joints
        .iter()
        .map(|j| {
            header
                .iter()
                .position(|h| *h == j.name)
                .ok_or_else(|| bad(format!("no column '{}'", j.name)))
        })
        .collect::<Result<_>>()?;
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let n = i + 2;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let kind = match cells.get(kind_col).copied() {
            Some("measure") => RowKind::Measure,
            Some("via") => RowKind::Via,
            Some("verify") => RowKind::Verify,
            other => {
                return Err(bad(format!(
                    "line {n}: kind {:?} is not measure, via or verify",
                    other.unwrap_or("")
                )));
            }
        };
        let q: Vec<f64> = joints
            .iter()
            .zip(&cols)
            .map(|(j, &c)| {
                let v = cells
                    .get(c)
                    .and_then(|v| v.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(format!("line {n}: column '{}' is not a number", j.name)))?;
                Ok(match j.kind {
                    crate::model::polygon::JointKind::Revolute => v * units.angle,
                    crate::model::polygon::JointKind::Prismatic => v * units.length,
                })
            })
            .collect::<Result<_>>()?;
        if let Some((j, lim)) = joints
            .iter()
            .zip(&q)
            .find(|(j, v)| {
                j.limits
                    .is_some_and(|[lo, hi]| **v < lo - 1e-9 || **v > hi + 1e-9)
            })
            .map(|(j, _)| (j, j.limits))
        {
            return Err(bad(format!(
                "line {n}: joint '{}' is outside its limits {lim:?} (check --length-unit and --angle-unit)",
                j.name
            )));
        }
        let h = sc
            .model
            .nominal_motor_values(&q)
            .ok_or_else(|| Error::Model("the nominal gear matrix is singular".into()))?;
        rows.push(PlanRow {
            q,
            h,
            kind,
            dir: Vec::new(),
            seen: Vec::new(),
            point: nalgebra::Point3::origin(),
        });
    }
    let wanted = rows.iter().filter(|r| r.kind == RowKind::Measure).count();
    if wanted == 0 {
        return Err(bad("no measure row".into()));
    }
    let mut cell = crate::cell::Cell::new(&sc.cell, robot)?;
    let (ident, verif) = measure_rows(&mut cell, &rows);
    if ident.is_empty() {
        return Err(Error::Identification(format!(
            "{}: none of the {wanted} identification poses of {f} could be measured",
            path.display()
        )));
    }
    let measured: std::collections::BTreeSet<usize> =
        ident.iter().chain(&verif).map(|o| o.line).collect();
    let dropped = rows
        .iter()
        .enumerate()
        .filter(|(k, r)| r.kind != RowKind::Via && !measured.contains(&(k + 2)))
        .map(|(k, _)| format!("{f}:{}: not measured (not settled, or not seen)", k + 2))
        .collect();
    let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
    let csv = crate::io::dataset_csv::to_csv_with_approach(
        &names,
        sc.cell.nominal.tools.len(),
        &ident,
        &verif,
    );
    let p = sc.model.params.nominal();
    Ok(Simulation {
        csv,
        dropped,
        seed: sc.cell.seed,
        robot: Robot {
            model: sc.model,
            p,
            urdf: None,
            source: path.display().to_string(),
            measuring_root: false,
        },
    })
}
