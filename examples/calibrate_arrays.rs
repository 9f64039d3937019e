//! Calibrate a robot from arrays through the front door (`calbench::api`):
//! joint values and measured points as plain `f64` arrays — here taken from
//! a simulated data set of the bundled six-axis scenario, in a real cell
//! from the controller and the instrument —, the settings of `bench
//! calibrate` with their defaults, and the calibrated robot's predictions.
//!
//!     cargo run --release --example calibrate_arrays

use calbench::api::{self, CalibrateSettings, Split};
use std::path::Path;

fn main() -> calbench::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // Robot 0 of the scenario: 80 identification, 40 verification poses.
    let sim = api::simulate(&root.join("scenarios/six_axis.toml"), 80, 40, 0, 1, None)?;
    let robot = &sim.robot; // the nominal robot, as its controller knows it
    let n = robot.dof();
    // q: poses × joints (rad); points: poses × points × 3 (m, NaN = not seen).
    let (mut q, mut points, mut split) = (Vec::new(), Vec::new(), Vec::new());
    for line in sim.csv.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let (joints, rest) = cells.split_at(n);
        let (xyz, tag) = rest.split_at(rest.len() - 1);
        q.extend(joints.iter().map(|c| c.parse::<f64>().unwrap()));
        points.extend(xyz.iter().map(|c| c.parse().unwrap_or(f64::NAN)));
        split.push(if tag[0] == "verif" {
            Split::Verif
        } else {
            Split::Ident
        });
    }
    let count = points.len() / 3 / split.len();
    let data = api::measurements_from_arrays(robot, &q, &points, count, Some(&split))?;
    let cal = api::calibrate(robot, &data, None, &CalibrateSettings::default())?;
    let r = &cal.report;
    let v = r
        .verification
        .as_ref()
        .expect("verification poses were given");
    println!(
        "code {} chosen by {}, rank {}",
        r.code, r.selection.method, r.rank
    );
    println!(
        "verification RMS {:.3} mm before, {:.3} mm after",
        v.before.rms_mm, v.after.rms_mm
    );
    // The calibrated robot predicts its points in the measuring frame (m).
    let x = api::Robot::calibrated(&cal, robot).forward(&q[..n], None)?;
    println!("pose 1, point 1 predicted at {:.4?} m", &x[..3]);
    Ok(())
}
