//! The pose sets of a bench scenario (docs/DESIGN.md §3), planned once on the nominal
//! model before any robot is simulated: identification poses selected from a
//! candidate pool (D-optimal or random), verification poses drawn from an
//! independent pool, never used in identification.

use crate::error::{Error, Result};
use crate::identify::solve::gauss_newton::LeastSquares;
use crate::identify::solve::hfti::hfti;
use crate::identify::solve::observability::Observability;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::measure::Capsule;
use crate::measure::setup::MeasuringSetup;
use crate::model::configuration::random_configuration;
use crate::model::params::Group;
use crate::plan::candidates::{
    CandidateRules, Rejection, Rejections, candidates_counted, collision, link_capsules,
};
use crate::plan::d_optimal::select_d_optimal;
use crate::plan::preflight::link_names;
use crate::plan::spec::PlanSpec;
use crate::scenario::PoseSelection;
use crate::seeds;
use nalgebra::Point3;

/// The planned poses (motor encoder values).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseSets {
    /// Identification poses, in the order they are visited.
    pub identification: Vec<Vec<f64>>,
    /// Verification poses.
    pub verification: Vec<Vec<f64>>,
    /// Candidates kept for identification (of `Scenario::candidates` drawn).
    pub identification_candidates: usize,
    /// Candidates kept for verification.
    pub verification_candidates: usize,
    /// Parameters the selection optimised (identifiable on the whole pool).
    pub selected_parameters: usize,
    /// Observability O1 of the identification set on those parameters.
    pub o1: f64,
    /// O1 of the first random candidates of the same count, for comparison.
    pub o1_random: f64,
}

impl PoseSets {
    /// A hash of the poses in their order (identification, then
    /// verification; the first 16 hex digits of the SHA-256 of every motor
    /// value's IEEE bits, little-endian, each set preceded by its length):
    /// equal in two runs exactly when their robots visited the same poses in
    /// the same order, so a regression check can pair them (`bench check`).
    pub fn hash(&self) -> String {
        let mut bytes = Vec::new();
        for set in [&self.identification, &self.verification] {
            bytes.extend_from_slice(&(set.len() as u64).to_le_bytes());
            for pose in set {
                bytes.extend_from_slice(&(pose.len() as u64).to_le_bytes());
                for v in pose {
                    bytes.extend_from_slice(&v.to_bits().to_le_bytes());
                }
            }
        }
        crate::helpers::sha256_hex(&[&bytes])[..16].to_string()
    }
}

/// The candidate pools of a scenario and the parameters a selection optimises.
pub struct Pools {
    /// Identification candidates (motor values; `Some` marks a point the
    /// planner expects to be measured), in the order drawn.
    pub identification: Vec<Observation>,
    /// Verification candidates, from an independent stream.
    pub verification: Vec<Observation>,
    /// Parameters of `poses.select_for` identifiable on the whole pool.
    pub cols: Vec<usize>,
}

/// Draws the candidate pools of `sc` (checks the stations first).
pub fn pools<'a>(spec: impl Into<PlanSpec<'a>>) -> Result<Pools> {
    let sc = &spec.into();
    let model = sc.model;
    let p = model.params.nominal();
    let file = sc.file.display().to_string();
    // The planner sees the instrument as surveyed (no set-up error).
    let campaign = sc.cell.measuring_setup(0);
    check_stations(sc, &campaign)?;
    let visible = |_k: usize, x: &Point3<f64>, caps: &[Capsule]| campaign.visible(x, caps);
    let radius = sc.cell.measurement.link_radius;
    let rules = CandidateRules {
        link_radius: radius,
        floor_z: sc.poses.floor_z,
        visible: &visible,
        loaded: sc.poses.select_for.contains(Group::Backlash),
    };
    let mut rng = seeds::rng(sc.poses.seed, 0, "plan.identification");
    let (pool, counts) = candidates_counted(model, &p, &rules, sc.poses.candidates, &mut rng);
    if pool.len() < sc.poses.identification {
        return Err(Error::description(
            &file,
            format!(
                "key 'poses.identification': {} poses wanted, but only {} of {} random configurations are collision free and measured ({}; {})",
                sc.poses.identification,
                pool.len(),
                sc.poses.candidates,
                counts.describe(&link_names(model)),
                remedy(&counts)
            ),
        ));
    }
    let rules_v = CandidateRules {
        loaded: false,
        ..rules
    };
    let mut rng_v = seeds::rng(sc.poses.seed, 0, "plan.verification");
    let (vpool, vcounts) = candidates_counted(model, &p, &rules_v, sc.poses.candidates, &mut rng_v);
    if vpool.len() < sc.poses.verification {
        return Err(Error::description(
            &file,
            format!(
                "key 'poses.verification': {} poses wanted, but only {} of {} random configurations are collision free and measured ({}; {})",
                sc.poses.verification,
                vpool.len(),
                sc.poses.candidates,
                vcounts.describe(&link_names(model)),
                remedy(&vcounts)
            ),
        ));
    }
    // Parameters to optimise: those of `select_for` identifiable on the pool.
    let all = model.params.selected(sc.poses.select_for);
    let pb = CalibrationProblem::new(model, &pool);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    pb.jacobian(&p, &all, &mut jac, &mut res);
    let h = hfti(jac.as_ref(), &res, sc.rank_tolerance)?;
    let cols: Vec<usize> = h.perm[..h.rank].iter().map(|&j| all[j]).collect();
    Ok(Pools {
        identification: pool,
        verification: vpool,
        cols,
    })
}

/// `count` identification poses from the pool (indices into it); a
/// D-optimal selection goes through the plan cache ([`crate::plan::cache`]).
pub fn select<'a>(
    spec: impl Into<PlanSpec<'a>>,
    pools: &Pools,
    selection: PoseSelection,
    count: usize,
) -> Result<Vec<usize>> {
    let sc = &spec.into();
    let p = sc.model.params.nominal();
    match selection {
        PoseSelection::DOptimal => {
            crate::plan::cache::selection(sc, selection, count, pools.identification.len(), || {
                select_d_optimal(sc.model, &p, &pools.identification, &pools.cols, count)
            })
        }
        PoseSelection::Random => {
            if count > pools.identification.len() {
                return Err(Error::Identification(format!(
                    "pose selection: {count} poses wanted from {} candidates",
                    pools.identification.len()
                )));
            }
            Ok((0..count).collect())
        }
    }
}

/// O1 of the pool poses `idx` for the pool's parameters, at the nominal model.
pub fn o1<'a>(spec: impl Into<PlanSpec<'a>>, pools: &Pools, idx: &[usize]) -> Result<f64> {
    let sc = &spec.into();
    let p = sc.model.params.nominal();
    let set: Vec<Observation> = idx
        .iter()
        .map(|&i| pools.identification[i].clone())
        .collect();
    let pb = CalibrationProblem::new(sc.model, &set);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    pb.jacobian(&p, &pools.cols, &mut jac, &mut res);
    Ok(Observability::of(jac.as_ref(), set.len())?.o1)
}

/// The pool poses `idx` in visiting order: nearest-first from the zero
/// position, so the moves stay short (the approach direction still varies
/// from pose to pose).
pub fn visiting_order(pool: &[Observation], idx: &[usize]) -> Vec<Vec<f64>> {
    let mut order = Vec::with_capacity(idx.len());
    let mut left = idx.to_vec();
    let mut at = vec![0.0; pool.first().map_or(0, |o| o.q.len())];
    while !left.is_empty() {
        let (k, _) = left
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                let d: f64 = pool[c]
                    .q
                    .iter()
                    .zip(&at)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum();
                (k, d)
            })
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        let c = left.swap_remove(k);
        at = pool[c].q.clone();
        order.push(at.clone());
    }
    order
}

/// Plans the identification and verification poses of `sc` (the poses of
/// `poses.file` as given, where the scenario has one).
pub fn plan<'a>(spec: impl Into<PlanSpec<'a>>) -> Result<PoseSets> {
    let sc = &spec.into();
    if let Some(f) = &sc.poses.fixed {
        return fixed(sc, f);
    }
    plan_from(sc, &pools(sc)?).map(|(p, _)| p)
}

/// The pose sets of a pose file: its poses in its order, O1 over the
/// identification poses' identifiable parameters (the same as the random
/// O1: nothing was selected).
fn fixed(sc: &PlanSpec, f: &crate::scenario::procedure::FixedPoses) -> Result<PoseSets> {
    let model = sc.model;
    let p = model.params.nominal();
    let obs: Vec<Observation> = f
        .identification
        .iter()
        .map(|h| {
            let q = model.nominal_joint_values(h);
            let mut pf = crate::model::chain::PoseFrames::default();
            model.chain.frames_into(&p, &q, &mut pf);
            Observation {
                q: h.clone(),
                points: (0..model.chain.tools.len())
                    .map(|k| Some(model.chain.tool_position(&pf, &p, k)))
                    .collect(),
                line: 0,
                approach: Vec::new(),
            }
        })
        .collect();
    let all = model.params.selected(sc.poses.select_for);
    let pb = CalibrationProblem::new(model, &obs);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    pb.jacobian(&p, &all, &mut jac, &mut res);
    let h = hfti(jac.as_ref(), &res, sc.rank_tolerance)?;
    let cols: Vec<usize> = h.perm[..h.rank].iter().map(|&j| all[j]).collect();
    let pools = Pools {
        identification: obs,
        verification: Vec::new(),
        cols,
    };
    let idx: Vec<usize> = (0..f.identification.len()).collect();
    let o1 = o1(sc, &pools, &idx)?;
    Ok(PoseSets {
        identification: f.identification.clone(),
        verification: f.verification.clone(),
        identification_candidates: f.identification.len(),
        verification_candidates: f.verification.len(),
        selected_parameters: pools.cols.len(),
        o1,
        o1_random: o1,
    })
}

/// The `count` independent pose plans of a run of `sc` (the Monte-Carlo
/// level above the robots, `[monte_carlo] plans`): plan `k` is planned
/// with the planning seed [`crate::seeds::plan_seed`]`(poses.seed, k)`, so
/// plan 0 is [`plan`]`(sc)`. Planned in parallel, returned in plan order.
pub fn plans<'a>(spec: impl Into<PlanSpec<'a>>, count: usize) -> Result<Vec<PoseSets>> {
    let sc = &spec.into();
    use rayon::prelude::*;
    (0..count)
        .into_par_iter()
        .map(|k| {
            plan(sc.for_plan(k)).map_err(|e| {
                if count > 1 {
                    e.context(&format!("plan {k}"))
                } else {
                    e
                }
            })
        })
        .collect()
}

/// The pose sets from drawn pools, and the selected pool indices.
pub fn plan_from<'a>(
    spec: impl Into<PlanSpec<'a>>,
    pools: &Pools,
) -> Result<(PoseSets, Vec<usize>)> {
    let sc = &spec.into();
    let chosen = select(sc, pools, sc.poses.selection, sc.poses.identification)?;
    let o1_sel = o1(sc, pools, &chosen)?;
    let o1_random = o1(sc, pools, &(0..sc.poses.identification).collect::<Vec<_>>())?;
    let sets = PoseSets {
        identification: visiting_order(&pools.identification, &chosen),
        verification: pools.verification[..sc.poses.verification]
            .iter()
            .map(|o| o.q.clone())
            .collect(),
        identification_candidates: pools.identification.len(),
        verification_candidates: pools.verification.len(),
        selected_parameters: pools.cols.len(),
        o1: o1_sel,
        o1_random,
    };
    Ok((sets, chosen))
}

/// What to change when too few configurations are candidates: the check
/// that rejected the most of them names its key.
fn remedy(c: &Rejections) -> &'static str {
    let worst = [
        (
            c.self_collisions(),
            "thinner link capsules: measurement.link_radius or the links' body.radius",
        ),
        (
            c.below_floor(),
            "a lower poses.floor_z, or thinner link capsules",
        ),
        (
            c.unseen,
            "move the instrument (or the tool point out of the links' capsules)",
        ),
        (
            c.unloaded,
            "raise poses.candidates (backlash needs loaded joints)",
        ),
        (c.no_motor_values, "check the gear ratios and couplings"),
    ];
    worst
        .iter()
        .max_by_key(|(n, _)| *n)
        .filter(|(n, _)| *n > 0)
        .map_or("raise poses.candidates", |(_, r)| r)
}

/// Every station must see some of the robot's points in collision-free poses
/// (a station that sees nothing is a mistake in the scenario).
fn check_stations(sc: &PlanSpec, campaign: &MeasuringSetup) -> Result<()> {
    if campaign.tracker.is_some() || campaign.mocap.is_some() {
        return Ok(());
    }
    let model = sc.model;
    let p = model.params.nominal();
    let radius = sc.cell.measurement.link_radius;
    let mut rng = seeds::rng(sc.poses.seed, 0, "plan.stations");
    let mut seen = vec![0usize; campaign.system.stations.len()];
    let mut tried = 0;
    let mut counts = Rejections::default();
    for _ in 0..400 {
        let q = random_configuration(model.chain.joints.iter().map(|j| j.limits), &mut rng);
        let Some(h) = model.nominal_motor_values(&q) else {
            counts.add(Some(Rejection::NoMotorValues));
            continue;
        };
        let caps = link_capsules(model, &p, &h, radius);
        if let Some(c) = collision(&caps, sc.poses.floor_z) {
            counts.add(Some(Rejection::Collision(c)));
            continue;
        }
        counts.add(None);
        tried += 1;
        let mut pf = crate::model::chain::PoseFrames::default();
        model.chain.frames_into(&p, &q, &mut pf);
        for k in 0..model.chain.tools.len() {
            let x = model.chain.tool_position(&pf, &p, k);
            for s in campaign.seen_by(&x, &caps[..caps.len().saturating_sub(1)]) {
                seen[s] += 1;
            }
        }
    }
    if tried == 0 {
        let key = if counts.below_floor() >= counts.self_collisions() {
            format!(
                "key 'poses.floor_z': none of 400 random configurations keeps the links above the floor at z = {} m (the robot stands at z = 0 of its frame)",
                sc.poses.floor_z
            )
        } else {
            format!(
                "key 'measurement.link_radius': none of 400 random configurations is free of self-collision with link capsules of radius {radius} m"
            )
        };
        return Err(Error::description(
            sc.file.display().to_string(),
            format!(
                "{key} ({}; {})",
                counts.describe(&link_names(model)),
                remedy(&counts)
            ),
        ));
    }
    if let Some(s) = seen.iter().position(|&c| c == 0) {
        return Err(Error::description(
            sc.file.display().to_string(),
            format!(
                "key 'measurement.stations[{s}]': the station sees none of the robot's points in {tried} collision-free poses (check its position and the robot's base)"
            ),
        ));
    }
    Ok(())
}
