//! A measured data set of one true robot (`bench simulate`): random
//! configurations within the joint limits, commanded through the nominal
//! gear, settled and measured in the virtual cell.

use crate::cell::{Cell, CellSpec};
use crate::error::{Error, Result};
use crate::identify::solve::problem::Observation;
use crate::model::KinematicModel;
use crate::model::configuration::random_configuration;
use crate::seeds;

/// The measured poses of one robot and those that could not be measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Identification poses (motor values and measured points).
    pub identification: Vec<Observation>,
    /// Verification poses.
    pub verification: Vec<Observation>,
    /// Poses dropped, with the reason.
    pub dropped: Vec<String>,
}

/// Simulates `poses` identification and `verif` verification poses of robot
/// `robot`: configurations drawn from the stream (seed, robot, `poses`),
/// motor values `h = C⁻¹ q` from the nominal gear (what the controller
/// knows), settled and measured in the cell.
pub fn simulate(
    spec: &CellSpec,
    model: &KinematicModel,
    robot: u64,
    poses: usize,
    verif: usize,
) -> Result<Dataset> {
    simulate_session(spec, model, robot, poses, verif, 1)
}

/// [`simulate`] of measuring session `session` (1-based): the same robot,
/// the instrument set up anew ([`Cell::for_session`]) and other poses
/// (stream `poses.s<k>`); session 1 is [`simulate`].
pub fn simulate_session(
    spec: &CellSpec,
    model: &KinematicModel,
    robot: u64,
    poses: usize,
    verif: usize,
    session: u32,
) -> Result<Dataset> {
    let total = poses
        .checked_add(verif)
        .ok_or_else(|| Error::Option(format!("{poses} + {verif} poses overflow the pose count")))?;
    let mut cell = Cell::for_session(spec, robot, session)?;
    let purpose = if session <= 1 {
        "poses".to_string()
    } else {
        format!("poses.s{session}")
    };
    let mut rng = seeds::rng(spec.seed, robot, &purpose);
    let mut out = Dataset {
        identification: Vec::new(),
        verification: Vec::new(),
        dropped: Vec::new(),
    };
    for p in 0..total {
        let q = random_configuration(spec.nominal.joints.iter().map(|j| j.limits), &mut rng);
        let h = model
            .nominal_motor_values(&q)
            .ok_or_else(|| Error::Model("the nominal gear matrix is singular".into()))?;
        match cell.measure(&h, p + 1) {
            Ok(Some(o)) if p < poses => out.identification.push(o),
            Ok(Some(o)) => out.verification.push(o),
            Ok(None) => out.dropped.push(format!(
                "pose {}: no point measured (hidden from the instrument)",
                p + 1
            )),
            Err(e) => out.dropped.push(format!("pose {}: {e}", p + 1)),
        }
    }
    Ok(out)
}
