//! Simulated states reused across the study's sweeps: each Monte-Carlo robot
//! visits the whole identification pool and the verification poses once;
//! every sweep point then measures a subset of those settled states with its
//! own instrument, instead of re-simulating where the physics is the same.
//! (The approximation: a pose of a subset was approached from the pool's
//! previous pose, not from the subset's.)

use crate::cell::{Cell, TruePose};
use crate::error::Result;
use crate::identify::solve::problem::Observation;
use crate::measure::setup::MeasuringSetup;
use crate::plan::sets::Pools;
use crate::scenario::Scenario;
use rand::Rng;

/// One robot's settled states: `None` where the pose did not settle.
pub struct RobotStates {
    /// Monte-Carlo index.
    pub index: u64,
    /// Per identification-pool candidate.
    pub pool: Vec<Option<TruePose>>,
    /// Per verification pose.
    pub verification: Vec<Option<TruePose>>,
}

/// Moves `cell` through `targets` in order; the settled states.
pub fn visit(cell: &mut Cell<'_>, targets: &[Vec<f64>]) -> Vec<Option<TruePose>> {
    targets.iter().map(|h| cell.visit(h).ok()).collect()
}

/// Simulates robot `index` over the pool and `verification` verification poses.
pub fn simulate_robot(
    sc: &Scenario,
    pools: &Pools,
    verification: usize,
    index: u64,
) -> Result<RobotStates> {
    let mut cell = Cell::new(&sc.cell, index)?;
    let pool_targets: Vec<Vec<f64>> = pools.identification.iter().map(|o| o.q.clone()).collect();
    let verif_targets: Vec<Vec<f64>> = pools.verification[..verification]
        .iter()
        .map(|o| o.q.clone())
        .collect();
    let pool = visit(&mut cell, &pool_targets);
    let verification = visit(&mut cell, &verif_targets);
    Ok(RobotStates {
        index,
        pool,
        verification,
    })
}

/// Measures every stored state once (`None` where not settled or not
/// measured), so subsets share the same measurement noise.
pub fn measure_all(
    campaign: &MeasuringSetup,
    states: &[Option<TruePose>],
    rng: &mut impl Rng,
) -> Vec<Option<Observation>> {
    states
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let s = s.as_ref()?;
            let points = campaign.measure_points(&s.links, &s.tools, rng);
            points.iter().any(|p| p.is_some()).then(|| Observation {
                q: s.h.clone(),
                points,
                line: i + 1,
                approach: s.approach.clone(),
            })
        })
        .collect()
}

/// The measured observations of `idx` (those that exist).
pub fn subset(all: &[Option<Observation>], idx: &[usize]) -> Vec<Observation> {
    idx.iter().filter_map(|&i| all[i].clone()).collect()
}
