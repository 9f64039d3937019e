//! Simulated states reused across the study's sweeps: each Monte-Carlo robot
//! visits the whole identification pool and the verification poses once;
//! every sweep point then measures a subset of those settled states with its
//! own instrument, instead of re-simulating where the physics is the same.
//! (The approximation: a pose of a subset was approached from the pool's
//! previous pose, not from the subset's.)

use crate::bench::poses::Pools;
use crate::bench::scenario::Scenario;
use crate::error::Result;
use crate::identify::problem::Observation;
use crate::simulate::{Campaign, quantise};
use crate::truth::sampler::sample;
use crate::truth::sim::SimRobot;
use nalgebra::Point3;
use rand::Rng;

/// A settled true state.
#[derive(Debug, Clone, PartialEq)]
pub struct TruePose {
    /// Commanded motor values.
    pub h: Vec<f64>,
    /// True joint axis points (robot frame), for the lines of sight.
    pub links: Vec<Point3<f64>>,
    /// True measured points (robot frame).
    pub tools: Vec<Point3<f64>>,
}

/// One robot's settled states: `None` where the pose did not settle.
pub struct RobotStates {
    /// Monte-Carlo index.
    pub index: u64,
    /// Per identification-pool candidate.
    pub pool: Vec<Option<TruePose>>,
    /// Per verification pose.
    pub verification: Vec<Option<TruePose>>,
}

/// Moves through `targets` in order; the settled states.
pub fn visit(sc: &Scenario, sim: &mut SimRobot, targets: &[Vec<f64>]) -> Vec<Option<TruePose>> {
    let l = &sc.loaded;
    targets
        .iter()
        .map(|h| {
            let mut h = h.clone();
            quantise(l, &mut h);
            let s = sim.move_and_settle(&h, l.move_time).ok()?;
            Some(TruePose {
                h,
                links: sim.link_points(),
                tools: s.tools,
            })
        })
        .collect()
}

/// Simulates robot `index` over the pool and `verification` verification poses.
pub fn simulate_robot(
    sc: &Scenario,
    pools: &Pools,
    verification: usize,
    index: u64,
) -> Result<RobotStates> {
    let l = &sc.loaded;
    let truth = sample(&l.nominal, &l.tolerances, &l.settings, l.seed, index);
    let mut sim = SimRobot::new(truth.spec)?;
    let pool_targets: Vec<Vec<f64>> = pools.identification.iter().map(|o| o.q.clone()).collect();
    let verif_targets: Vec<Vec<f64>> = pools.verification[..verification]
        .iter()
        .map(|o| o.q.clone())
        .collect();
    let pool = visit(sc, &mut sim, &pool_targets);
    let verification = visit(sc, &mut sim, &verif_targets);
    Ok(RobotStates {
        index,
        pool,
        verification,
    })
}

/// Measures every stored state once (`None` where not settled or not
/// measured), so subsets share the same measurement noise.
pub fn measure_all(
    campaign: &Campaign,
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
            })
        })
        .collect()
}

/// The measured observations of `idx` (those that exist).
pub fn subset(all: &[Option<Observation>], idx: &[usize]) -> Vec<Observation> {
    idx.iter().filter_map(|&i| all[i].clone()).collect()
}
