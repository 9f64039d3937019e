//! Writes measured poses in the `bench calibrate` CSV format read by
//! [`crate::io::measurements`]: one column per joint (motor values, SI),
//! `x{k},y{k},z{k}` per measured point (m, measuring frame; empty where a
//! point was not measured), and `split` (`ident` or `verif`).

use crate::identify::solve::problem::Observation;
use std::fmt::Write;

/// The CSV text of `identification` and `verification` poses of a robot
/// with joints `joints` and `points` measured points.
pub fn to_csv(
    joints: &[&str],
    points: usize,
    identification: &[Observation],
    verification: &[Observation],
) -> String {
    write_csv(joints, points, identification, verification, false)
}

/// [`to_csv`] with a `dir_<joint>` column per joint: the sign of its last
/// move before the pose (the observations' approach), which `bench
/// calibrate` reads instead of inferring it from the row order (a plan's
/// via rows are moved through but not in the file).
pub fn to_csv_with_approach(
    joints: &[&str],
    points: usize,
    identification: &[Observation],
    verification: &[Observation],
) -> String {
    write_csv(joints, points, identification, verification, true)
}

fn write_csv(
    joints: &[&str],
    points: usize,
    identification: &[Observation],
    verification: &[Observation],
    approach: bool,
) -> String {
    let mut csv = String::new();
    for j in joints {
        let _ = write!(csv, "{j},");
    }
    for t in 1..=points {
        let _ = write!(csv, "x{t},y{t},z{t},");
    }
    if approach {
        for j in joints {
            let _ = write!(csv, "dir_{j},");
        }
    }
    csv.push_str("split\n");
    let rows = identification
        .iter()
        .map(|o| (o, "ident"))
        .chain(verification.iter().map(|o| (o, "verif")));
    for (o, split) in rows {
        for v in &o.q {
            let _ = write!(csv, "{v:.12},");
        }
        for m in &o.points {
            match m {
                Some(x) => {
                    let _ = write!(csv, "{:.9},{:.9},{:.9},", x.x, x.y, x.z);
                }
                None => csv.push_str(",,,"),
            }
        }
        if approach {
            for j in 0..joints.len() {
                let d = o.approach.get(j).copied().unwrap_or(0.0);
                let _ = write!(csv, "{},", d as i32);
            }
        }
        csv.push_str(split);
        csv.push('\n');
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::measurements::{Split, Units, parse_csv};
    use crate::model::robot_toml::parse_toml;
    use nalgebra::Point3;

    /// What is written reads back to the same poses (to the digits written).
    #[test]
    fn round_trip_through_the_reader() {
        let robot = parse_toml(crate::test_support::RR, "rr.toml").unwrap();
        let o = |q: [f64; 2], x: Option<[f64; 3]>| Observation {
            q: q.to_vec(),
            points: vec![x.map(Point3::from)],
            line: 0,
            approach: Vec::new(),
        };
        let ident = [o([0.1, -0.2], Some([1.5, 0.25, -0.125]))];
        let verif = [o([0.3, 0.4], None), o([0.0, 0.5], Some([2.0, 0.0, 0.0]))];
        let csv = to_csv(&["a", "b"], 1, &ident, &verif);
        let m = parse_csv(&csv, "x.csv", &robot, Units::default()).unwrap();
        let (i, v) = (m.of(Split::Ident), m.of(Split::Verif));
        assert_eq!(i.len(), 1);
        assert_eq!(i[0].q, vec![0.1, -0.2]);
        assert_eq!(i[0].points, ident[0].points);
        assert_eq!(v.len(), 2);
        assert_eq!(v[0].points, vec![None]);
        assert_eq!(v[1].points, verif[1].points);
    }
}
