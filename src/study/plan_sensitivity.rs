//! Plan sensitivity: how much of a code's verification error is the pose
//! plan's. The identification pool is split into `P` disjoint parts (every
//! `P`-th candidate, the pool being in random order), and a D-optimal set of
//! the scenario's pose count is selected from each part with the scenario's
//! criterion: `P` equally valid plans, each identified on every study robot
//! (the robots' settled states are measured once, as for the sweeps), all
//! verified on the same verification poses. The error means `y_{pr}` of plan
//! `p` and robot `r` form a crossed layout without replication; the
//! two-way random-effects ANOVA (Searle, Casella & McCulloch, *Variance
//! Components*, 1992, §4.3) gives
//! `σ²_plan = max(0, (MS_plan − MS_e) / R)`, `σ²_robot = max(0, (MS_robot −
//! MS_e) / P)`, `σ²_e = MS_e`, and the plans' share of one run's variance
//! `σ²_plan / (σ²_plan + σ²_robot + σ²_e)`. A model whose error depends on
//! the plan absorbs an un-modelled effect differently in every plan: an
//! identifiability finding (SCARA `00001` with its wrong transmission
//! coefficient).

use crate::error::Result;
use crate::identify::solve::problem::Observation;
use crate::plan::d_optimal::select_d_optimal;
use crate::plan::sets::Pools;
use crate::scenario::Scenario;
use crate::study::sweeps::{Measured, robot_errors};
use rayon::prelude::*;
use serde::Serialize;

/// Most plans of the analysis.
pub const MAX_PLANS: usize = 4;

/// One code's plan sensitivity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CodePlans {
    /// The code.
    pub code: String,
    /// Mean verification error of every plan over the robots (mm).
    pub plan_means_mm: Vec<f64>,
    /// Standard deviation of the plan effect (mm).
    pub plan_sd_mm: f64,
    /// Standard deviation of the robot effect (mm).
    pub robot_sd_mm: f64,
    /// Residual (plan × robot) standard deviation (mm).
    pub residual_sd_mm: f64,
    /// The plans' share of one run's variance (0–1).
    pub plan_share: f64,
    /// (plan, robot) identifications that failed (left out).
    pub failed: usize,
}

/// The plan sensitivity of every code.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanSensitivity {
    /// Plans (disjoint parts of the identification pool).
    pub plans: usize,
    /// Candidates per part.
    pub pool_per_plan: usize,
    /// Identification poses per plan (the scenario's count).
    pub poses: usize,
    /// Per code, in the scenario's order.
    pub codes: Vec<CodePlans>,
}

/// The two-way ANOVA of `y[plan][robot]` (complete rows only): the plan,
/// robot and residual standard deviations and the plans' share.
pub fn components(y: &[Vec<f64>]) -> Option<(f64, f64, f64, f64)> {
    let p = y.len();
    let r = y.first()?.len();
    if p < 2 || r < 2 || y.iter().any(|row| row.len() != r) {
        return None;
    }
    let grand = y.iter().flatten().sum::<f64>() / (p * r) as f64;
    let pm: Vec<f64> = y
        .iter()
        .map(|row| row.iter().sum::<f64>() / r as f64)
        .collect();
    let rm: Vec<f64> = (0..r)
        .map(|j| y.iter().map(|row| row[j]).sum::<f64>() / p as f64)
        .collect();
    let ms_plan = r as f64 * pm.iter().map(|m| (m - grand).powi(2)).sum::<f64>() / (p - 1) as f64;
    let ms_robot = p as f64 * rm.iter().map(|m| (m - grand).powi(2)).sum::<f64>() / (r - 1) as f64;
    let mut ss_e = 0.0;
    for (i, row) in y.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            ss_e += (v - pm[i] - rm[j] + grand).powi(2);
        }
    }
    let ms_e = ss_e / ((p - 1) * (r - 1)) as f64;
    let vp = ((ms_plan - ms_e) / r as f64).max(0.0);
    let vr = ((ms_robot - ms_e) / p as f64).max(0.0);
    let total = vp + vr + ms_e;
    let share = if total > 0.0 { vp / total } else { 0.0 };
    Some((vp.sqrt(), vr.sqrt(), ms_e.sqrt(), share))
}

/// The plans of the analysis: D-optimal sets of the scenario's count from
/// `P` disjoint parts of the pool (indices into the whole pool); `None`
/// when the pool cannot give two parts of that count.
fn plans(sc: &Scenario, pools: &Pools) -> Result<Option<(usize, Vec<Vec<usize>>)>> {
    let n = pools.identification.len();
    let count = sc.poses.identification;
    let parts = (n / count.max(1)).min(MAX_PLANS);
    if parts < 2 {
        return Ok(None);
    }
    let p = sc.model.params.nominal();
    let sets = (0..parts)
        .into_par_iter()
        .map(|k| {
            let idx: Vec<usize> = (k..n).step_by(parts).collect();
            let part: Vec<Observation> = idx
                .iter()
                .map(|&i| pools.identification[i].clone())
                .collect();
            let chosen = select_d_optimal(&sc.model, &p, &part, &pools.cols, count)?;
            Ok(chosen.into_iter().map(|c| idx[c]).collect())
        })
        .collect::<Result<Vec<Vec<usize>>>>()?;
    Ok(Some((n / parts, sets)))
}

/// The plan sensitivity of every code of `sc` on the study's robots.
pub fn plan_sensitivity(
    sc: &Scenario,
    pools: &Pools,
    measured: &[Measured],
) -> Result<Option<PlanSensitivity>> {
    let Some((per, sets)) = plans(sc, pools)? else {
        return Ok(None);
    };
    let codes = sc
        .identify
        .codes
        .iter()
        .map(|&code| {
            // y[plan][robot]: the robot's mean verification error (mm).
            let y: Vec<Vec<Option<f64>>> = sets
                .iter()
                .map(|idx| {
                    robot_errors(sc, measured, idx, code)
                        .into_iter()
                        .map(|v| {
                            v.filter(|v| !v.is_empty())
                                .map(|v| v.iter().sum::<f64>() / v.len() as f64)
                        })
                        .collect()
                })
                .collect();
            let failed = y.iter().flatten().filter(|v| v.is_none()).count();
            // Robots whose every plan succeeded.
            let ok: Vec<usize> = (0..measured.len())
                .filter(|&j| y.iter().all(|row| row[j].is_some()))
                .collect();
            let full: Vec<Vec<f64>> = y
                .iter()
                .map(|row| ok.iter().filter_map(|&j| row[j]).collect())
                .collect();
            let (plan_sd, robot_sd, res_sd, share) =
                components(&full).unwrap_or((f64::NAN, f64::NAN, f64::NAN, f64::NAN));
            CodePlans {
                code: code.code(),
                plan_means_mm: full
                    .iter()
                    .map(|row| row.iter().sum::<f64>() / row.len().max(1) as f64)
                    .collect(),
                plan_sd_mm: plan_sd,
                robot_sd_mm: robot_sd,
                residual_sd_mm: res_sd,
                plan_share: share,
                failed,
            }
        })
        .collect();
    Ok(Some(PlanSensitivity {
        plans: sets.len(),
        pool_per_plan: per,
        poses: sc.poses.identification,
        codes,
    }))
}

#[cfg(test)]
mod tests {
    use super::components;

    #[test]
    fn the_anova_separates_plans_robots_and_residual() {
        // y = plan effect + robot effect exactly: no residual.
        let plan = [0.0, 0.2, -0.2];
        let robot = [0.1, -0.1, 0.0, 0.0];
        let y: Vec<Vec<f64>> = plan
            .iter()
            .map(|p| robot.iter().map(|r| 1.0 + p + r).collect())
            .collect();
        let (sp, sr, se, share) = components(&y).unwrap();
        assert!(se < 1e-12);
        // MS_plan = 4 · 0.08 / 2 = 0.16 → σ² = 0.04; MS_robot = 3 · 0.02 / 3
        // = 0.02 → σ² = 0.00667.
        assert!((sp - 0.2).abs() < 1e-12 && (sr - (0.02f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((share - 0.04 / (0.04 + 0.02 / 3.0)).abs() < 1e-12);
        assert!(components(&y[..1]).is_none());
    }
}
