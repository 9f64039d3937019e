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
