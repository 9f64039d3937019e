//! `bench plan`: the measurement plan to run on the real robot — the
//! scenario's D-optimal, visible identification poses in an order short in
//! travel time with every joint approached from both sides
//! ([`crate::plan::route`]), every pose and every move between rows clear
//! of a margin ([`crate::plan::clearance`]), and the accuracy this exact
//! plan predicts: simulated robots moved through its rows (vias moved
//! through, not measured), measured and calibrated by every code of the
//! scenario, verified on the scenario's verification poses.
//!
//! The prediction per code is the mean over the robots of each robot's
//! mean verification error norm, with its 95 % Student-t interval
//! `m ± t(0.975, R−1) s/√R`, the interval another sample of `R` robots'
//! mean falls in with 95 % (`m ± t s √(2/R)`), and the robots' 5–95 %
//! range. The robots are the bench's robots 0…R−1 of the scenario's seed
//! (those of `bench run`); another sample is `bench simulate --robot-index`
//! of other indices.

use crate::cell::Cell;
use crate::error::{Error, Result};
use crate::identify::pipeline::calibrate;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::params::GroupSet;
use crate::plan::candidates::link_capsules;
use crate::plan::clearance::Clearance;
use crate::plan::route::{
    Row, approach_counts, approach_signs, balanced, improve, nearest_neighbour, travel_time,
};
use crate::plan::sets::{o1, plan_from, pools};
use crate::scenario::Scenario;
use nalgebra::DMatrix;

/// Margin on the link capsules and the floor when none is given (m).
pub const DEFAULT_MARGIN_M: f64 = 0.05;

/// Simulated robots of the prediction when none are given.
pub const DEFAULT_ROBOTS: usize = 8;

/// Options of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// Identification poses (default: the scenario's).
    pub poses: Option<usize>,
    /// Margin (m).
    pub margin_m: f64,
    /// Simulated robots of the prediction (≥ 8).
    pub robots: usize,
    /// Seconds at each measured pose (settling and measuring); default by
    /// instrument ([`dwell_default`]).
    pub dwell_s: Option<f64>,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            poses: None,
            margin_m: DEFAULT_MARGIN_M,
            robots: DEFAULT_ROBOTS,
            dwell_s: None,
        }
    }
}

/// Seconds at a measured pose by instrument, stated assumptions (not
/// measured): two theodolite stations sighting each point 60 s, a laser
/// tracker 10 s, motion capture 2 s.
pub fn dwell_default(sc: &Scenario) -> f64 {
    let m = &sc.cell.measurement;
    if m.mocap.is_some() {
        2.0
    } else if m.tracker.is_some() {
        10.0
    } else {
        60.0
    }
}

/// What a row of the plan is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// An identification pose, measured.
    Measure,
    /// A via point, moved through, not measured.
    Via,
    /// A verification pose, measured after the identification poses.
    Verify,
}

impl RowKind {
    /// The `kind` column's word.
    pub fn word(self) -> &'static str {
        match self {
            RowKind::Measure => "measure",
            RowKind::Via => "via",
            RowKind::Verify => "verify",
        }
    }
}

/// One row of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRow {
    /// Joint values (rad, m).
    pub q: Vec<f64>,
    /// Motor values (what the controller commands).
    pub h: Vec<f64>,
    /// What the row is for.
    pub kind: RowKind,
    /// Per joint, the sign of its last move into the row.
    pub dir: Vec<f64>,
    /// Per measured point, the stations (1-based) that see it at the
    /// nominal model (the tracker or mocap: station 1); empty for a via.
    pub seen: Vec<Vec<usize>>,
    /// The first measured point at the nominal model, in the measuring
    /// frame (m), for the figure.
    pub point: nalgebra::Point3<f64>,
}

/// What the plan predicts for one code.
#[derive(Debug, Clone, PartialEq)]
pub struct CodePrediction {
    /// The code.
    pub code: GroupSet,
    /// Robots whose calibration with the code succeeded.
    pub robots: usize,
    /// Mean over the robots of their mean verification error (mm).
    pub mean_mm: f64,
    /// Its 95 % interval (mm).
    pub ci95_mm: [f64; 2],
    /// Where another sample of as many robots' mean falls with 95 % (mm).
    pub next_sample95_mm: [f64; 2],
    /// The robots' 5 % and 95 % quantiles of their means (mm).
    pub robot_range_mm: [f64; 2],
    /// Parameters of the code (with the registration).
    pub params: usize,
    /// Rank of its scaled Jacobian at the nominal model over the plan.
    pub rank: usize,
    /// Condition number of that Jacobian on its rank.
    pub condition: f64,
}

/// A measurement plan.
#[derive(Debug, Clone)]
pub struct MeasurementPlan {
    /// The rows in run order.
    pub rows: Vec<PlanRow>,
    /// Verification poses (rows of kind `verify`).
    pub verification: usize,
    /// Per joint, the speed the travel time uses (rad/s, m/s).
    pub speeds: Vec<f64>,
    /// Where the speeds came from.
    pub speeds_source: String,
    /// Travel time of all the rows (s).
    pub travel_s: f64,
    /// Travel time up to the last identification pose (s).
    pub travel_ident_s: f64,
    /// Travel time of the same poses in nearest-neighbour order (s).
    pub travel_nearest_s: f64,
    /// Travel time of today's bench order (nearest neighbour in joint
    /// distance, `plan::sets::visiting_order`) of the same poses (s).
    pub travel_bench_s: f64,
    /// Seconds at each measured pose.
    pub dwell_s: f64,
    /// Per joint, measured rows approached from above and from below.
    pub approach: Vec<(usize, usize)>,
    /// Poses dropped, with the reason.
    pub dropped: Vec<String>,
    /// Moves routed through a detour.
    pub routed: usize,
    /// Candidates left out of the selection for the margin (of those drawn).
    pub too_close: (usize, usize),
    /// Via rows that set an approach direction.
    pub balance_vias: usize,
    /// Margin (m).
    pub margin_m: f64,
    /// O1 of the measured poses, and of as many random candidates.
    pub o1: (f64, f64),
    /// Per code, the prediction.
    pub codes: Vec<CodePrediction>,
    /// Simulated robots asked for.
    pub robots: usize,
    /// The instrument's stations (the tracker) in the measuring frame (m);
    /// empty for motion capture.
    pub instrument: Vec<nalgebra::Point3<f64>>,
    /// The robot's base in the measuring frame (m).
    pub base: nalgebra::Point3<f64>,
}

/// The plan of scenario `sc` (module docs).
pub fn plan_measurement(sc: &Scenario, o: &PlanOptions) -> Result<MeasurementPlan> {
    check_options(sc, o)?;
    let mut sc2 = sc.clone();
    if let Some(n) = o.poses {
        if n == 0 {
            return Err(Error::Option("--poses must be at least 1".into()));
        }
        sc2.poses.identification = n;
    }
    let model = &sc.model;
    let clear = Clearance {
        model,
        link_radius: sc.cell.measurement.link_radius,
        margin: o.margin_m,
        floor_z: sc.poses.floor_z,
    };
    let (pools, replaced, drawn) = clear_pools(sc, &sc2, &clear, o.margin_m)?;
    let (sets, chosen) = plan_from(&sc2, &pools)?;
    let mut dropped = Vec::new();
    let kept: Vec<usize> = chosen.clone(); // pool indices
    let poses: Vec<Vec<f64>> = kept
        .iter()
        .map(|&c| model.nominal_joint_values(&pools.identification[c].q))
        .collect();
    let n = model.chain.dof();
    let start = vec![0.0; n];
    let (speeds, speeds_source) = joint_speeds(sc);
    let nn = nearest_neighbour(&start, &poses, &speeds);
    let order = improve(&start, &poses, nn.clone(), &speeds, 50);
    let verif_q: Vec<Vec<f64>> = sets
        .verification
        .iter()
        .map(|h| model.nominal_joint_values(h))
        .collect();
    let (mut safe, routed, mut why_dropped, balance_vias) =
        route(&clear, &start, &poses, &order, &verif_q, &speeds);
    dropped.append(&mut why_dropped);
    // A via whose pose was dropped is still moved through; one at the end
    // is removed.
    while safe.last().is_some_and(|r| r.1 == RowKind::Via) {
        safe.pop();
    }
    if !safe.iter().any(|r| r.1 == RowKind::Measure) {
        return Err(Error::Option(format!(
            "{}: no pose of the plan clears the margin of {} m (--margin-m)",
            sc.file.display(),
            o.margin_m
        )));
    }
    let kinds_of: Vec<RowKind> = safe.iter().map(|r| r.1).collect();
    let safe: Vec<Row> = safe
        .into_iter()
        .map(|(r, k)| Row {
            q: r.q,
            pose: if k == RowKind::Measure { r.pose } else { None },
        })
        .collect();
    let dirs = approach_signs(&start, &safe);
    let approach = approach_counts(&start, &safe);
    let campaign = sc.cell.measuring_setup(0);
    let plan_rows: Vec<PlanRow> = safe
        .iter()
        .zip(dirs)
        .zip(&kinds_of)
        .map(|((r, dir), &kind)| plan_row(sc, &campaign, &r.q, dir, kind))
        .collect();
    let measured_idx: Vec<usize> = safe
        .iter()
        .filter_map(|r| r.pose.map(|i| kept[i]))
        .collect();
    let o1_plan = o1(&sc2, &pools, &measured_idx)?;
    let o1_random = o1(&sc2, &pools, &(0..measured_idx.len()).collect::<Vec<_>>())?;
    let rq: Vec<&[f64]> = safe.iter().map(|r| &r.q[..]).collect();
    let bench_order: Vec<Vec<f64>> = sets
        .identification
        .iter()
        .map(|h| model.nominal_joint_values(h))
        .collect();
    let obs: Vec<Observation> = measured_idx
        .iter()
        .map(|&c| pools.identification[c].clone())
        .collect();
    let codes = predict(sc, &plan_rows, &obs, o.robots)?;
    let verification = plan_rows
        .iter()
        .filter(|r| r.kind == RowKind::Verify)
        .count();
    let last_ident = kinds_of
        .iter()
        .rposition(|k| *k == RowKind::Measure)
        .map_or(0, |i| i + 1);
    Ok(MeasurementPlan {
        travel_s: travel_time(&start, &rq, &speeds),
        travel_ident_s: travel_time(&start, &rq[..last_ident], &speeds),
        travel_nearest_s: secured_time(&clear, &start, &poses, &nn, &speeds),
        travel_bench_s: secured_time(
            &clear,
            &start,
            &bench_order,
            &(0..bench_order.len()).collect::<Vec<_>>(),
            &speeds,
        ),
        rows: plan_rows,
        verification,
        speeds,
        speeds_source,
        dwell_s: o.dwell_s.unwrap_or_else(|| dwell_default(sc)),
        approach,
        dropped,
        routed,
        too_close: (replaced, drawn),
        balance_vias,
        margin_m: o.margin_m,
        o1: (o1_plan, o1_random),
        codes,
        robots: o.robots,
        instrument: instrument_positions(&campaign),
        base: campaign.base.transform_point(&nalgebra::Point3::origin()),
    })
}

/// The options a plan refuses before any work.
fn check_options(sc: &Scenario, o: &PlanOptions) -> Result<()> {
    if sc.poses.fixed.is_some() {
        return Err(Error::Option(format!(
            "{}: the scenario gives its poses (poses.file); bench plan plans them: remove poses.file",
            sc.file.display()
        )));
    }
    if o.robots < DEFAULT_ROBOTS {
        return Err(Error::Option(format!(
            "--robots {}: the prediction needs at least {DEFAULT_ROBOTS} simulated robots",
            o.robots
        )));
    }
    if !(o.margin_m.is_finite() && o.margin_m >= 0.0) {
        return Err(Error::Option(format!(
            "--margin-m {}: a margin is a length ≥ 0 (m)",
            o.margin_m
        )));
    }
    Ok(())
}

/// The scenario's candidate pools with the candidates that do not clear
/// the margin left out (the selection then replaces a pose too close by the
/// next best), how many were left out and how many were drawn.
fn clear_pools(
    sc: &Scenario,
    sc2: &Scenario,
    clear: &Clearance,
    margin_m: f64,
) -> Result<(crate::plan::sets::Pools, usize, usize)> {
    let model = &sc.model;
    // The selection runs on the candidates that clear the margin: a pose
    // too close is replaced by the next best, not dropped.
    let mut pools = pools(sc2)?;
    let drawn = pools.identification.len();
    pools
        .identification
        .retain(|o| clear.pose(&model.nominal_joint_values(&o.q)).is_none());
    if pools.identification.len() < sc2.poses.identification {
        return Err(Error::Option(format!(
            "{}: {} identification poses wanted, but only {} of the {drawn} candidates clear the margin of {} m: a smaller --margin-m, or more poses.candidates",
            sc.file.display(),
            sc2.poses.identification,
            pools.identification.len(),
            margin_m
        )));
    }
    let replaced = drawn - pools.identification.len();
    pools
        .verification
        .retain(|o| clear.pose(&model.nominal_joint_values(&o.q)).is_none());
    if pools.verification.len() < sc2.poses.verification {
        return Err(Error::Option(format!(
            "{}: {} verification poses wanted, but only {} candidates clear the margin of {} m: a smaller --margin-m, or more poses.candidates",
            sc.file.display(),
            sc2.poses.verification,
            pools.verification.len(),
            margin_m
        )));
    }
    Ok((pools, replaced, drawn))
}

/// The rows of a plan: the identification poses in `order` with the vias
/// that balance the approach directions, then the verification poses in
/// their own short order from the last of them, every move made clear of
/// the margin ([`secure`]). The rows, the moves routed, why poses were
/// dropped, and the balancing vias.
fn route(
    clear: &Clearance,
    start: &[f64],
    poses: &[Vec<f64>],
    order: &[usize],
    verif_q: &[Vec<f64>],
    speeds: &[f64],
) -> (Vec<(Row, RowKind)>, usize, Vec<String>, usize) {
    let model = clear.model;
    let kinds: Vec<_> = model.polygon.joints.iter().map(|j| j.kind).collect();
    let limits: Vec<_> = model.polygon.joints.iter().map(|j| j.limits).collect();
    let accept = |a: &[f64], v: &[f64], b: &[f64]| {
        clear.segment(a, v).is_none() && clear.segment(v, b).is_none()
    };
    let rows = balanced(start, poses, order, &kinds, &limits, speeds, &accept);
    let balance_vias = rows.iter().filter(|r| r.pose.is_none()).count();
    // Every move between consecutive rows at the margin: routed, or the
    // pose dropped. Then the verification poses, in their own short order
    // from the last identification pose, checked the same way.
    let ident_rows: Vec<(Row, RowKind)> = rows
        .into_iter()
        .map(|r| {
            let k = if r.pose.is_some() {
                RowKind::Measure
            } else {
                RowKind::Via
            };
            (r, k)
        })
        .collect();
    let last = ident_rows
        .iter()
        .rev()
        .find(|r| r.0.pose.is_some())
        .map_or(start.to_vec(), |r| r.0.q.clone());
    let vorder = improve(
        &last,
        verif_q,
        nearest_neighbour(&last, verif_q, speeds),
        speeds,
        50,
    );
    let verif_rows = vorder.iter().map(|&i| {
        (
            Row {
                q: verif_q[i].clone(),
                pose: Some(i),
            },
            RowKind::Verify,
        )
    });
    let (safe, routed, dropped) = secure(
        clear,
        start,
        ident_rows.into_iter().chain(verif_rows).collect(),
    );
    (safe, routed, dropped, balance_vias)
}

/// One row of `poses.csv`: joint values `q`, the approach `dir`, the
/// points each station sees at the nominal model, the first point in the
/// measuring frame.
fn plan_row(
    sc: &Scenario,
    campaign: &crate::measure::setup::MeasuringSetup,
    q: &[f64],
    dir: Vec<f64>,
    kind: RowKind,
) -> PlanRow {
    let model = &sc.model;
    let p = model.params.nominal();
    let h = model.nominal_motor_values(q).unwrap_or_else(|| q.to_vec());
    let seen = match kind {
        RowKind::Measure | RowKind::Verify => {
            let caps = link_capsules(model, &p, &h, sc.cell.measurement.link_radius);
            let hide = &caps[..caps.len().saturating_sub(1)];
            (0..model.chain.tools.len())
                .map(|k| {
                    let x = model.chain.point(&p, q, k);
                    campaign
                        .seen_by(&x, hide)
                        .into_iter()
                        .map(|s| s + 1)
                        .collect()
                })
                .collect()
        }
        RowKind::Via => Vec::new(),
    };
    let point = campaign.base.transform_point(&model.chain.point(&p, q, 0));
    PlanRow {
        q: q.to_vec(),
        h,
        kind,
        dir,
        seen,
        point,
    }
}

/// The instrument's stations (the tracker) in the measuring frame.
fn instrument_positions(
    campaign: &crate::measure::setup::MeasuringSetup,
) -> Vec<nalgebra::Point3<f64>> {
    match &campaign.tracker {
        Some(t) => vec![t.position],
        None if campaign.mocap.is_some() => Vec::new(),
        None => campaign
            .system
            .stations
            .iter()
            .map(|s| s.position)
            .collect(),
    }
}

/// Moves `cell` through the plan's rows (vias moved through) and measures
/// the others: the identification and verification observations (`line`
/// the row's line in `poses.csv`, the header being line 1); a row that
/// does not settle or is not seen is left out.
pub fn measure_rows(cell: &mut Cell<'_>, rows: &[PlanRow]) -> (Vec<Observation>, Vec<Observation>) {
    let (mut ident, mut verif) = (Vec::new(), Vec::new());
    for (k, row) in rows.iter().enumerate() {
        let Ok(pose) = cell.visit(&row.h) else {
            continue;
        };
        let o = match row.kind {
            RowKind::Via => continue,
            _ => cell.observe(&pose, k + 2),
        };
        match (row.kind, o) {
            (RowKind::Measure, Some(o)) => ident.push(o),
            (RowKind::Verify, Some(o)) => verif.push(o),
            _ => {}
        }
    }
    (ident, verif)
}

/// The rows with every move between consecutive rows clear of the margin:
/// a move that is not goes through a detour ([`Clearance::detour`]), or its
/// pose is dropped (a via whose move fails is left out). The rows kept, the
/// moves routed, and why poses were dropped.
fn secure(
    clear: &Clearance,
    start: &[f64],
    rows: Vec<(Row, RowKind)>,
) -> (Vec<(Row, RowKind)>, usize, Vec<String>) {
    let mut safe: Vec<(Row, RowKind)> = Vec::with_capacity(rows.len());
    let (mut routed, mut dropped) = (0, Vec::new());
    for (r, kind) in rows {
        let at = safe.last().map_or(start, |x| &x.0.q[..]);
        if clear.segment(at, &r.q).is_none() {
            safe.push((r, kind));
            continue;
        }
        match clear.detour(at, &r.q, start) {
            Some(vias) => {
                routed += 1;
                safe.extend(
                    vias.into_iter()
                        .map(|q| (Row { q, pose: None }, RowKind::Via)),
                );
                safe.push((r, kind));
            }
            None if kind == RowKind::Via => {}
            None => {
                let (s, why) = clear
                    .segment(at, &r.q)
                    .unwrap_or((0.0, crate::plan::candidates::Collision::Floor(0)));
                dropped.push(format!(
                    "{} pose: the move to it collides at {:.0} % of the way ({}) and no detour clears",
                    kind.word(),
                    100.0 * s,
                    describe(clear.model, why)
                ));
            }
        }
    }
    (safe, routed, dropped)
}

/// The travel time of `order` of `poses` from `start` made clear of the
/// margin as the plan is ([`secure`]): what another order would cost in the
/// same cell.
fn secured_time(
    clear: &Clearance,
    start: &[f64],
    poses: &[Vec<f64>],
    order: &[usize],
    speeds: &[f64],
) -> f64 {
    let rows = order
        .iter()
        .map(|&i| {
            (
                Row {
                    q: poses[i].clone(),
                    pose: Some(i),
                },
                RowKind::Measure,
            )
        })
        .collect();
    let (safe, _, _) = secure(clear, start, rows);
    let q: Vec<&[f64]> = safe.iter().map(|r| &r.0.q[..]).collect();
    travel_time(start, &q, speeds)
}

/// A collision in the links' names.
fn describe(model: &crate::model::KinematicModel, c: crate::plan::candidates::Collision) -> String {
    let names = crate::plan::preflight::link_names(model);
    let n = |i: usize| names.get(i).cloned().unwrap_or_else(|| format!("link {i}"));
    match c {
        crate::plan::candidates::Collision::Floor(i) => format!("{} below the floor", n(i)),
        crate::plan::candidates::Collision::Links(a, b) => format!("{} against {}", n(a), n(b)),
    }
}

/// The `bench calibrate` options that calibrate as the prediction does
/// (the scenario's `[identify]`): `--select`, `--significance`,
/// `--approach`, `--rank-tolerance`.
pub fn calibrate_flags(sc: &Scenario) -> Vec<String> {
    let i = &sc.identify;
    vec![
        "--select".into(),
        format!("{:?}", i.select).to_lowercase(),
        "--significance".into(),
        i.significance.to_string(),
        "--approach".into(),
        if i.approach_auto { "auto" } else { "off" }.into(),
        "--rank-tolerance".into(),
        i.rank_tolerance.to_string(),
    ]
}

/// Per joint the description's speed (`velocity`), or 1 rad/s (1 m/s)
/// for all when it gives none; a joint without one where others have one
/// takes the slowest given.
fn joint_speeds(sc: &Scenario) -> (Vec<f64>, String) {
    let given: Vec<Option<f64>> = sc
        .model
        .polygon
        .joints
        .iter()
        .map(|j| j.drive.map(|d| d[1]).filter(|v| *v > 0.0))
        .collect();
    let slowest = given
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    if slowest.is_finite() {
        let missing = given.iter().filter(|g| g.is_none()).count();
        (
            given.iter().map(|g| g.unwrap_or(slowest)).collect(),
            if missing == 0 {
                "the description's joint speeds (velocity)".into()
            } else {
                format!(
                    "the description's joint speeds; {missing} joint(s) without one take the slowest, {slowest} per s"
                )
            },
        )
    } else {
        (
            vec![1.0; given.len()],
            "equal joint speeds, 1 rad/s (1 m/s): the description gives none".into(),
        )
    }
}

/// The prediction per code (module docs), and what each code identifies
/// at the nominal model over the plan's measured poses `obs`.
fn predict(
    sc: &Scenario,
    rows: &[PlanRow],
    obs: &[Observation],
    robots: usize,
) -> Result<Vec<CodePrediction>> {
    use rayon::prelude::*;
    let per_robot: Vec<Vec<Option<f64>>> = (0..robots as u64)
        .into_par_iter()
        .map(|r| -> Result<Vec<Option<f64>>> {
            let mut cell = Cell::new(&sc.cell, r)?;
            let (ident, verif) = measure_rows(&mut cell, rows);
            Ok(sc
                .identify
                .codes
                .iter()
                .map(|&code| {
                    let cal = calibrate(
                        sc.model.clone(),
                        &ident,
                        &verif,
                        &sc.calibrate_options(code),
                    )
                    .ok()?;
                    let norms = CalibrationProblem::new(&cal.model, &cal.verif).norms(&cal.p);
                    (!norms.is_empty())
                        .then(|| 1e3 * norms.iter().sum::<f64>() / norms.len() as f64)
                })
                .collect())
        })
        .collect::<Result<_>>()?;
    let p = sc.model.params.nominal();
    sc.identify
        .codes
        .iter()
        .enumerate()
        .map(|(c, &code)| {
            let mut means: Vec<f64> = per_robot.iter().filter_map(|m| m[c]).collect();
            means.sort_by(f64::total_cmp);
            let r = means.len();
            let m = means.iter().sum::<f64>() / r.max(1) as f64;
            let s = if r > 1 {
                (means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (r - 1) as f64).sqrt()
            } else {
                f64::NAN
            };
            let t = if r > 1 {
                crate::student_t::quantile(0.975, (r - 1) as f64)
            } else {
                f64::NAN
            };
            let half = t * s / (r as f64).sqrt();
            let next = t * s * (2.0 / r as f64).sqrt();
            let q = |f: f64| {
                means
                    .get(((f * (r.max(1) - 1) as f64).round()) as usize)
                    .copied()
                    .unwrap_or(f64::NAN)
            };
            let (params, rank, condition) = identifiability(sc, &p, obs, code);
            Ok(CodePrediction {
                code,
                robots: r,
                mean_mm: m,
                ci95_mm: [m - half, m + half],
                next_sample95_mm: [m - next, m + next],
                robot_range_mm: [q(0.05), q(0.95)],
                params,
                rank,
                condition,
            })
        })
        .collect()
}

/// Parameters, rank and condition number of code `code`'s scaled Jacobian
/// at the nominal model over `obs` (singular values above the scenario's
/// rank tolerance count).
fn identifiability(
    sc: &Scenario,
    p: &[f64],
    obs: &[Observation],
    code: GroupSet,
) -> (usize, usize, f64) {
    let cols = sc.model.params.selected(code);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    CalibrationProblem::new(&sc.model, obs).scaled_jacobian(p, &cols, &mut jac, &mut res);
    let j = DMatrix::from_fn(jac.nrows(), jac.ncols(), |r, c| jac[(r, c)]);
    let sv = j.singular_values();
    let kept: Vec<f64> = sv
        .iter()
        .copied()
        .filter(|&s| s > sc.identify.rank_tolerance)
        .collect();
    let (hi, lo) = kept
        .iter()
        .fold((0.0f64, f64::INFINITY), |(h, l), &s| (h.max(s), l.min(s)));
    let cond = if lo.is_finite() && lo > 0.0 {
        hi / lo
    } else {
        f64::NAN
    };
    (cols.len(), kept.len(), cond)
}
