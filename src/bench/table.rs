//! The accuracy table of a bench run: per code, the verification error norms
//! of every robot pooled (mean, standard deviation, max, p95, fractions under
//! 0.5 and 1 mm, ratio to the uncalibrated mean, spread of the robot means),
//! and the off-line compensation figures. `summary.json` is this, serialised;
//! its keys are documented in docs/reference/outputs.md and stable.

use crate::bench::robot::RobotResult;
use crate::bench::uncertainty::{self, Uncertainty};
use crate::identify::stats::ErrorStats;
use crate::model::params::GroupSet;
use crate::scenario::Scenario;
use crate::seeds;
use serde::Serialize;

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Bit code (`00101`).
    pub code: String,
    /// Group names of the code.
    pub groups: Vec<String>,
    /// Mean verification error norm over all robots and points (mm).
    pub mean_mm: f64,
    /// Standard deviation of the norms (mm).
    pub std_mm: f64,
    /// Largest norm (mm).
    pub max_mm: f64,
    /// 95th percentile (mm).
    pub p95_mm: f64,
    /// Fraction of norms below 0.5 mm.
    pub frac_below_0_5mm: f64,
    /// Fraction of norms below 1 mm.
    pub frac_below_1mm: f64,
    /// `mean_mm` over the uncalibrated mean.
    pub ratio_to_uncalibrated: f64,
    /// Smallest per-robot mean (mm).
    pub robot_mean_mm_min: f64,
    /// Largest per-robot mean (mm).
    pub robot_mean_mm_max: f64,
    /// Norms pooled.
    pub points: usize,
    /// Robots whose identification failed for this code (not pooled).
    pub failed_robots: usize,
    /// Robots whose identification stopped without converging (pooled).
    pub unconverged_robots: usize,
    /// Smallest and largest pseudo-rank over the robots.
    pub rank_min: usize,
    /// Largest pseudo-rank.
    pub rank_max: usize,
    /// Monte-Carlo uncertainty of `mean_mm` and `p95_mm` over the robots.
    #[serde(flatten)]
    pub uncertainty: Uncertainty,
}

/// Off-line compensation (docs/DESIGN.md §6) with one code.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompensationSummary {
    /// The code.
    pub code: String,
    /// Mean positioning error of the first point without compensation (mm).
    pub before_mean_mm: f64,
    /// Mean positioning error after compensation (mm).
    pub after_mean_mm: f64,
    /// Largest positioning error after compensation (mm).
    pub after_max_mm: f64,
    /// Standard deviation after compensation (mm).
    pub after_std_mm: f64,
    /// Mean prediction error of the same code at the same points (mm).
    pub predicted_mean_mm: f64,
    /// `after_mean_mm / predicted_mean_mm − 1`.
    pub relative_to_prediction: f64,
    /// Targets compensated and reached.
    pub targets: usize,
    /// Targets that failed (no inverse, or the simulation did not settle).
    pub failed: usize,
    /// Monte-Carlo uncertainty of `after_mean_mm` (and of the 95th
    /// percentile after compensation) over the robots.
    #[serde(flatten)]
    pub uncertainty: Uncertainty,
}

/// The uncalibrated robot (base frame and points fitted: code `00000`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Uncalibrated {
    /// Mean verification error norm (mm).
    pub mean_mm: f64,
    /// Standard deviation (mm).
    pub std_mm: f64,
    /// Largest norm (mm).
    pub max_mm: f64,
}

/// The machine-readable summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Monte-Carlo robots.
    pub robots: usize,
    /// Pose plans the robots were spread over (robot `r` on plan `r mod
    /// plans`).
    pub plans: usize,
    /// The planning seed (`poses.seed`; plan `k` derives its own from it).
    pub planning_seed: u64,
    /// SHA-256 of the scenario and its nominal robot (the same sample
    /// needs the same hash, seeds and counts).
    pub scenario_hash: String,
    /// SHA-256 of the scenario without its seeds and counts
    /// ([`crate::scenario::design_hash`]: runs of one design are samples
    /// of one experiment).
    pub design_hash: String,
    /// Identification poses planned per robot.
    pub identification_poses: usize,
    /// Verification poses planned per robot.
    pub verification_poses: usize,
    /// Pose selection method.
    pub selection: String,
    /// The uncalibrated robot.
    pub uncalibrated: Uncalibrated,
    /// One row per code.
    pub rows: Vec<Row>,
    /// Off-line compensation.
    pub compensation: CompensationSummary,
    /// Poses dropped over all robots (not measured or not settled).
    pub dropped_poses: usize,
    /// Poses simulated over all robots (moves and settles).
    pub simulated_poses: usize,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Threads used.
    pub threads: usize,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn stats(mm: &[f64]) -> ErrorStats {
    let m: Vec<f64> = mm.iter().map(|v| v * 1e-3).collect();
    ErrorStats::from_norms_m(&m, 0)
}

fn frac_below(mm: &[f64], t: f64) -> f64 {
    if mm.is_empty() {
        f64::NAN
    } else {
        mm.iter().filter(|&&v| v < t).count() as f64 / mm.len() as f64
    }
}

/// The row of code `i` of the scenario, over the robots whose
/// identification of it succeeded; `uncalibrated_mm` is the pooled
/// uncalibrated mean (the ratio's denominator).
fn code_row(sc: &Scenario, robots: &[RobotResult], i: usize, uncalibrated_mm: f64) -> Row {
    let code = sc.identify.codes[i];
    let per: Vec<_> = robots.iter().map(|r| &r.rows[i]).collect();
    let ok: Vec<_> = per.iter().filter(|c| c.error.is_none()).collect();
    let plans = sc.plans_for(robots.len());
    let plan_of: Vec<usize> = robots
        .iter()
        .filter(|r| r.rows[i].error.is_none())
        .map(|r| r.index as usize % plans)
        .collect();
    let pooled: Vec<f64> = ok.iter().flat_map(|c| c.norms_mm.iter().copied()).collect();
    let s = stats(&pooled);
    let means: Vec<f64> = ok.iter().map(|c| mean(&c.norms_mm)).collect();
    let norms: Vec<&[f64]> = ok.iter().map(|c| c.norms_mm.as_slice()).collect();
    // The uncalibrated errors of the same robots.
    let unc: Vec<&[f64]> = robots
        .iter()
        .filter(|r| r.rows[i].error.is_none())
        .map(|r| r.uncalibrated_mm.as_slice())
        .collect();
    let mut rng = seeds::rng(sc.cell.seed, i as u64, "bootstrap");
    Row {
        code: code.code(),
        groups: groups(code),
        mean_mm: s.mean_mm,
        std_mm: s.std_mm,
        max_mm: s.max_mm,
        p95_mm: s.p95_mm,
        frac_below_0_5mm: frac_below(&pooled, 0.5),
        frac_below_1mm: frac_below(&pooled, 1.0),
        ratio_to_uncalibrated: s.mean_mm / uncalibrated_mm,
        robot_mean_mm_min: means.iter().copied().fold(f64::INFINITY, f64::min),
        robot_mean_mm_max: means.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        points: pooled.len(),
        failed_robots: per.len() - ok.len(),
        unconverged_robots: ok.iter().filter(|c| !c.converged).count(),
        rank_min: ok.iter().map(|c| c.rank).min().unwrap_or(0),
        rank_max: ok.iter().map(|c| c.rank).max().unwrap_or(0),
        uncertainty: uncertainty::of(&norms, &plan_of, Some(&unc), &mut rng),
    }
}

/// Builds the summary from the robots' results (in robot order, so the
/// pooled sums do not depend on the thread count).
pub fn summarise(sc: &Scenario, robots: &[RobotResult], wall_s: f64, threads: usize) -> Summary {
    let unc: Vec<f64> = robots
        .iter()
        .flat_map(|r| r.uncalibrated_mm.iter().copied())
        .collect();
    let us = stats(&unc);
    let rows = (0..sc.identify.codes.len())
        .map(|i| code_row(sc, robots, i, us.mean_mm))
        .collect();
    let before: Vec<f64> = robots
        .iter()
        .flat_map(|r| r.compensation.before_mm.iter().copied())
        .collect();
    let after: Vec<f64> = robots
        .iter()
        .flat_map(|r| r.compensation.after_mm.iter().copied())
        .collect();
    let predicted: Vec<f64> = robots
        .iter()
        .flat_map(|r| r.compensation.predicted_mm.iter().copied())
        .collect();
    let a = stats(&after);
    let pm = mean(&predicted);
    Summary {
        scenario: sc.name.clone(),
        seed: sc.cell.seed,
        robots: robots.len(),
        plans: sc.plans_for(robots.len()),
        planning_seed: sc.poses.seed,
        scenario_hash: sc.content_hash.clone(),
        design_hash: sc.design_hash.clone(),
        identification_poses: sc.poses.identification,
        verification_poses: sc.poses.verification,
        selection: sc.poses.selection.name().into(),
        uncalibrated: Uncalibrated {
            mean_mm: us.mean_mm,
            std_mm: us.std_mm,
            max_mm: us.max_mm,
        },
        rows,
        compensation: CompensationSummary {
            code: sc.identify.compensation.code(),
            before_mean_mm: mean(&before),
            after_mean_mm: a.mean_mm,
            after_max_mm: a.max_mm,
            after_std_mm: a.std_mm,
            predicted_mean_mm: pm,
            relative_to_prediction: a.mean_mm / pm - 1.0,
            targets: after.len(),
            failed: robots.iter().map(|r| r.compensation.failed.len()).sum(),
            uncertainty: {
                let per: Vec<&[f64]> = robots
                    .iter()
                    .map(|r| r.compensation.after_mm.as_slice())
                    .collect();
                let plans = sc.plans_for(robots.len());
                let plan_of: Vec<usize> = robots.iter().map(|r| r.index as usize % plans).collect();
                uncertainty::of(
                    &per,
                    &plan_of,
                    None,
                    &mut seeds::rng(sc.cell.seed, 0, "bootstrap compensation"),
                )
            },
        },
        dropped_poses: robots.iter().map(|r| r.dropped.len()).sum(),
        simulated_poses: robots.iter().map(|r| r.simulated_poses).sum(),
        wall_s,
        threads,
    }
}

/// Group names of a code (`uncalibrated` for `00000`).
pub fn groups(code: GroupSet) -> Vec<String> {
    let g: Vec<String> = code.groups().iter().map(|g| g.name().to_string()).collect();
    if g.is_empty() {
        vec!["uncalibrated".into()]
    } else {
        g
    }
}

/// The norms of the row of `code`, pooled over the robots (for histograms).
pub fn pooled(sc: &Scenario, robots: &[RobotResult], code: GroupSet) -> Vec<f64> {
    let Some(i) = sc.identify.codes.iter().position(|&c| c == code) else {
        return Vec::new();
    };
    robots
        .iter()
        .flat_map(|r| r.rows[i].norms_mm.iter().copied())
        .collect()
}
