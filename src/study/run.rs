//! `bench study`: identifiability of every code, the pose-count and noise
//! sweeps on reused simulated states, and the parameter-spread diagnosis;
//! `study.json`, a Markdown report with the SVG figures, and CSVs.

use crate::error::Result;
use crate::identify::pipeline::calibrate;
use crate::identify::solve::problem::Observation;
use crate::plan::sets::{plan_from, pools};
use crate::scenario::Scenario;
use crate::study::data::{RobotStates, simulate_robot, subset};
use crate::study::identifiability::{
    AtRobots, CodeIdentifiability, analyse, at_robots, measuring_sigma_um,
};
use crate::study::spread::{Spread, diagnose};
use crate::study::sweeps::{
    Measured, NoisePoint, PosePoint, measure_robot, noise_sweep, pose_sweep,
};
use crate::watch::{Step, Watch, go_on};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// One code's identifiability.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CodeEntry {
    /// At the nominal model on the scenario's selected poses.
    #[serde(flatten)]
    pub nominal: CodeIdentifiability,
    /// At the parameters identified on the study's robots.
    pub at_robots: AtRobots,
}

/// `study.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Monte-Carlo robots of the sweeps.
    pub robots: usize,
    /// The final code (the scenario's compensation code) of the sweeps.
    pub final_code: String,
    /// Predicted measuring noise per coordinate (µm).
    pub measuring_sigma_um: f64,
    /// Joints flagged by the spread diagnosis.
    pub flagged_joints: Vec<String>,
    /// Smallest D-optimal pose count whose mean verification error is within
    /// the target (null if none).
    pub recommended_poses: Option<usize>,
    /// The target (mm).
    pub target_mm: f64,
    /// Where the target comes from.
    pub target_from: String,
    /// Per code.
    pub codes: Vec<CodeEntry>,
    /// Pose-count sweep.
    pub pose_sweep: Vec<PosePoint>,
    /// Noise sweep.
    pub noise_sweep: Vec<NoisePoint>,
    /// Spread diagnosis.
    pub spread: Spread,
    /// What every non-kinematic group's gain absorbs.
    pub absorption: crate::study::absorption::Absorption,
    /// How much of every code's error is the pose plan's (`None`: the pool
    /// holds fewer than two disjoint plans' worth of candidates).
    pub plan_sensitivity: Option<crate::study::plan_sensitivity::PlanSensitivity>,
    /// Wall time (s).
    pub wall_s: f64,
    /// Threads.
    pub threads: usize,
    /// The correlations of the final code's identified parameters at the
    /// nominal model (names, matrix; `correlation.svg`).
    #[serde(skip)]
    pub final_correlations: Correlations,
}

/// Runs the study of `sc` with `robots` robots on `threads` threads;
/// `watch` hears each stage and each simulated robot, and may stop the study
/// between them ([`crate::error::Error::Cancelled`]). `absorption`: run the
/// absorption analysis (`Some(true)`), skip it, or (`None`) run it with at
/// least [`crate::study::absorption::MIN_ROBOTS`] robots.
pub fn study(
    sc: &Scenario,
    robots: usize,
    target_mm: Option<f64>,
    threads: usize,
    absorption: Option<bool>,
    watch: &dyn Watch,
) -> Result<Study> {
    let t0 = Instant::now();
    crate::helpers::thread_pool(threads)?
        .install(|| run(sc, robots, target_mm, threads, absorption, t0, watch))
}

/// The stages of a study, in order (the `stage` of its [`Step`]s).
pub const STAGES: [&str; 9] = [
    "pose plan",
    "identifiability at the nominal model",
    "robots simulated",
    "identifiability at the robots",
    "pose sweep",
    "noise sweep",
    "plan sensitivity",
    "spread diagnosis",
    "what the groups absorb",
];

fn run(
    sc: &Scenario,
    robots: usize,
    target_mm: Option<f64>,
    threads: usize,
    absorption: Option<bool>,
    t0: Instant,
    watch: &dyn Watch,
) -> Result<Study> {
    // Stage `i` done (one unit), then ask whether to go on.
    let stage = |i: usize| -> Result<()> {
        watch.step(Step {
            job: &sc.name,
            stage: STAGES[i],
            done: 1,
            total: 1,
        });
        match STAGES.get(i + 1) {
            Some(next) => go_on(watch, &format!("{}: {next}", sc.name)),
            // The last stage heard before the study is written.
            None => {
                watch.flush();
                go_on(watch, &format!("{}: writing", sc.name))
            }
        }
    };
    go_on(watch, &format!("{}: {}", sc.name, STAGES[0]))?;
    let pools = pools(sc)?;
    let (poses, chosen) = plan_from(sc, &pools)?;
    stage(0)?;
    // 1. Identifiability at the nominal model.
    let nominal_obs: Vec<Observation> = chosen
        .iter()
        .map(|&i| pools.identification[i].clone())
        .collect();
    let sigma = measuring_sigma_um(sc, &nominal_obs);
    let (nominal, final_corr) = nominal_identifiability(sc, &nominal_obs, sigma)?;
    stage(1)?;
    // 2. The robots' settled states, once.
    let simulated = std::sync::atomic::AtomicUsize::new(0);
    let states: Vec<RobotStates> = (0..robots as u64)
        .into_par_iter()
        .map(|r| {
            go_on(watch, &format!("{}: robot {r}", sc.name))?;
            let st = simulate_robot(sc, &pools, sc.poses.verification, r)?;
            let done = simulated.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            watch.step(Step {
                job: &sc.name,
                stage: STAGES[2],
                done,
                total: robots,
            });
            Ok(st)
        })
        .collect::<Result<_>>()?;
    go_on(watch, &format!("{}: {}", sc.name, STAGES[3]))?;
    let measured: Vec<Measured> = states
        .par_iter()
        .map(|st| {
            measure_robot(
                sc,
                st,
                &sc.cell.measuring_setup(st.index),
                "study.noise.default",
            )
        })
        .collect();
    // 3. Identifiability at the identified parameters of each robot.
    let codes = robots_identifiability(sc, &measured, &chosen, nominal, sigma);
    stage(3)?;
    // 4. Sweeps and 5. the spread diagnosis.
    let pose = pose_sweep(sc, &pools, &measured)?;
    stage(4)?;
    let noise = noise_sweep(sc, &states, &chosen);
    stage(5)?;
    let plans = crate::study::plan_sensitivity::plan_sensitivity(sc, &pools, &measured)?;
    stage(6)?;
    let spread = diagnose(sc, &poses, 0)?;
    stage(7)?;
    let ident_targets: Vec<Vec<f64>> = chosen
        .iter()
        .map(|&i| pools.identification[i].q.clone())
        .collect();
    let verif_targets: Vec<Vec<f64>> = pools.verification[..sc.poses.verification]
        .iter()
        .map(|o| o.q.clone())
        .collect();
    // Run where it can decide, or when asked (absorption::MIN_ROBOTS).
    let absorption = if absorption.unwrap_or(robots >= crate::study::absorption::MIN_ROBOTS) {
        crate::study::absorption::absorption(sc, &ident_targets, &verif_targets, robots)?
    } else {
        crate::study::absorption::not_run(sc)
    };
    stage(8)?;
    let (recommended, target, from) = recommend(&pose, target_mm);
    let s = Study {
        scenario: sc.name.clone(),
        seed: sc.cell.seed,
        robots,
        final_code: sc.identify.compensation.code(),
        measuring_sigma_um: sigma,
        flagged_joints: spread.flagged_joints.clone(),
        recommended_poses: recommended,
        target_mm: target,
        target_from: from,
        codes,
        pose_sweep: pose,
        noise_sweep: noise,
        spread,
        absorption,
        plan_sensitivity: plans,
        wall_s: t0.elapsed().as_secs_f64(),
        threads,
        final_correlations: final_corr,
    };
    Ok(s)
}

/// The correlations of the final code's identified parameters (names,
/// matrix).
pub type Correlations = (Vec<String>, Vec<Vec<f64>>);

/// Identifiability of every code at the nominal model on the selected poses.
fn nominal_identifiability(
    sc: &Scenario,
    nominal_obs: &[Observation],
    sigma: f64,
) -> Result<(Vec<CodeIdentifiability>, Correlations)> {
    let p_nom = sc.model.params.nominal();
    let mut nominal = Vec::new();
    let mut final_corr = (Vec::new(), Vec::new());
    for &code in &sc.identify.codes {
        let (ci, ids, corr) = analyse(
            &sc.model,
            &p_nom,
            nominal_obs,
            code,
            sc.identify.rank_tolerance,
            sigma,
        )?;
        if code == sc.identify.compensation {
            final_corr = (
                ids.iter()
                    .map(|&i| sc.model.params.params[i].name.clone())
                    .collect(),
                corr,
            );
        }
        nominal.push(ci);
    }
    Ok((nominal, final_corr))
}

/// Identifiability at the identified parameters of each robot, per code.
fn robots_identifiability(
    sc: &Scenario,
    measured: &[Measured],
    chosen: &[usize],
    nominal: Vec<CodeIdentifiability>,
    sigma: f64,
) -> Vec<CodeEntry> {
    sc.identify
        .codes
        .iter()
        .zip(nominal)
        .map(|(&code, nominal)| {
            let all: Vec<Option<CodeIdentifiability>> = measured
                .par_iter()
                .map(|m| {
                    let ident = subset(&m.pool, chosen);
                    let opts = sc.calibrate_options(code);
                    let cal = calibrate(sc.model.clone(), &ident, &[], &opts).ok()?;
                    analyse(
                        &cal.model,
                        &cal.p,
                        &cal.ident,
                        code,
                        sc.identify.rank_tolerance,
                        sigma,
                    )
                    .ok()
                    .map(|a| a.0)
                })
                .collect();
            let failed = all.iter().filter(|a| a.is_none()).count();
            let per: Vec<CodeIdentifiability> = all.into_iter().flatten().collect();
            CodeEntry {
                at_robots: at_robots(code, &per, failed),
                nominal,
            }
        })
        .collect()
}

/// The recommended pose count: the smallest D-optimal count whose mean error
/// is within the target (`--target-mm`, else 1.1 × the sweep's best); with
/// the target and where it came from.
fn recommend(pose: &[PosePoint], target_mm: Option<f64>) -> (Option<usize>, f64, String) {
    let dopt: Vec<&PosePoint> = pose.iter().filter(|p| p.selection == "d-optimal").collect();
    let best = dopt
        .iter()
        .map(|p| p.accuracy.mean_mm)
        .fold(f64::INFINITY, f64::min);
    let (target, from) = match target_mm {
        Some(t) => (t, "--target-mm".to_string()),
        None => (
            1.1 * best,
            "1.1 × the smallest mean error of the sweep".to_string(),
        ),
    };
    let recommended = dopt
        .iter()
        .find(|p| p.accuracy.mean_mm <= target)
        .map(|p| p.poses);
    (recommended, target, from)
}
