//! Measurements into the front door: a measurement CSV read from a file or
//! from text, or arrays in SI units (what the Python package hands over).

use crate::api::Robot;
use crate::error::{Error, Result};
use crate::identify::solve::problem::Observation;
use crate::io::measurements::{Measurements, Split, Units, parse_csv, read_csv};
use crate::model::approach::sequence_signs;
use nalgebra::Point3;
use std::path::Path;

/// Reads a measurement CSV (docs/reference/file-formats.md, "Measurements, CSV") in `units`.
pub fn load_measurements(path: &Path, robot: &Robot, units: Units) -> Result<Measurements> {
    read_csv(path, &robot.model.polygon, units)
}

/// Parses measurement CSV text (e.g. a [`Simulation`](crate::api::Simulation)'s); `name` names it in
/// messages.
pub fn parse_measurements(
    text: &str,
    name: &str,
    robot: &Robot,
    units: Units,
) -> Result<Measurements> {
    parse_csv(text, name, &robot.model.polygon, units)
}

/// Measurements from arrays in SI units: `q` row-major `poses × dof` (rad,
/// m), `points` row-major `poses × count × 3` (m; a point not measured at a
/// pose is NaN in all three coordinates), `split` per pose (default: all
/// identification). Row `i` is numbered as line `i + 2` of a CSV with a
/// header, so messages and reports match the same data read from a file.
/// Approach directions: the sign of every joint's last move in row order.
pub fn measurements_from_arrays(
    robot: &Robot,
    q: &[f64],
    points: &[f64],
    count: usize,
    split: Option<&[Split]>,
) -> Result<Measurements> {
    let n = robot.dof();
    if count == 0 {
        return Err(Error::Input("points: no measured points per pose".into()));
    }
    if n == 0 || !q.len().is_multiple_of(n) {
        return Err(Error::Input(format!(
            "q: {} values are not a whole number of poses of {n} joints",
            q.len()
        )));
    }
    let poses = q.len() / n;
    if poses == 0 {
        return Err(Error::Input("q: no poses".into()));
    }
    if points.len() != poses * count * 3 {
        return Err(Error::Input(format!(
            "points: {} values, expected {poses} poses × {count} points × 3",
            points.len()
        )));
    }
    if let Some(s) = split
        && s.len() != poses
    {
        return Err(Error::Input(format!(
            "split: {} values for {poses} poses",
            s.len()
        )));
    }
    let mut rows = Vec::with_capacity(poses);
    for i in 0..poses {
        let qi = &q[i * n..(i + 1) * n];
        if let Some(j) = qi.iter().position(|v| !v.is_finite()) {
            return Err(Error::Input(format!(
                "q: pose {i} joint {j} is not a finite number"
            )));
        }
        let mut pts = Vec::with_capacity(count);
        for k in 0..count {
            let c = &points[(i * count + k) * 3..(i * count + k + 1) * 3];
            let nan = c.iter().filter(|v| v.is_nan()).count();
            pts.push(match nan {
                3 => None,
                0 if c.iter().all(|v| v.is_finite()) => Some(Point3::new(c[0], c[1], c[2])),
                _ => {
                    return Err(Error::Input(format!(
                        "points: pose {i} point {k}: all three coordinates finite, or all three NaN (not measured)"
                    )));
                }
            });
        }
        let s = split.map_or(Split::Ident, |s| s[i]);
        rows.push((
            s,
            Observation {
                q: qi.to_vec(),
                points: pts,
                line: i + 2,
                approach: vec![0.0; n],
            },
        ));
    }
    let signs = sequence_signs(rows.iter().map(|(_, o)| o.q.as_slice()));
    for ((_, o), d) in rows.iter_mut().zip(signs) {
        o.approach = d;
    }
    Ok(Measurements {
        rows,
        points: count,
        point_numbers: (1..=count).collect(),
        has_split: split.is_some(),
        file: "arrays".into(),
        units: Units::default(),
    })
}
