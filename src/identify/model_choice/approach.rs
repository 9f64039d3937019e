//! Which joints get an approach-direction (lost-motion) term, decided from
//! the identification data alone.
//!
//! The term `q_j += h_j d_j` (`crate::model::gear`, `d_j` the sign of the
//! joint's last move, `crate::model::approach`) is a hypothesis about the
//! robot, tested here like any added regressor: forward stepwise selection
//! with a t test on the identification residuals.
//!
//! 1. Candidates: every joint whose last-move sign is +1 at
//!    [`MIN_POSES_PER_SIGN`] or more identification poses and −1 at as many
//!    (with one sign only, `h_j` is a joint offset).
//! 2. Each step refits the chosen model (the groups, the significance rule,
//!    registration) with one more candidate's `h_j` free, for every remaining
//!    candidate, and takes the one of largest `|t| = |ĥ_j| / σ(ĥ_j)`,
//!    `σ(ĥ_j) = σ̂ √[(J_sᵀJ_s)⁻¹]_jj · scale_j` at that fit.
//! 3. It is kept if `|t|` exceeds the two-sided Student-t quantile at a
//!    family-wise level [`ALPHA`] over the `m` candidates (Bonferroni,
//!    `t_{1 − α/(2m), ν}`, `ν` the residual degrees of freedom of that fit);
//!    otherwise selection stops.
//!
//! Under the null hypothesis (no lost motion on any joint) the first step's
//! largest `|t|` passes with probability at most `α`, so a robot without
//! lost motion gets no term 95 % of the time whatever the number of joints.
//! Only the identification poses are used; the verification poses never
//! decide.

use crate::error::Result;
use crate::identify::model_choice::significance::{Significance, fit_supported, sigma_hat};
use crate::identify::solve::fit::register_before;
use crate::identify::solve::gauss_newton::GnOptions;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use crate::student_t;
use serde::Serialize;

/// Family-wise false-inclusion level of the automatic selection.
pub const ALPHA: f64 = 0.05;

/// Poses of each move sign a joint needs to be a candidate.
pub const MIN_POSES_PER_SIGN: usize = 3;

/// How the approach-direction terms are chosen.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ApproachMode {
    /// Forward selection on the identification data (module docs).
    Auto,
    /// No approach-direction term.
    Off,
    /// Exactly these joints (indices).
    Joints(Vec<usize>),
}

impl ApproachMode {
    /// Parses `auto`, `off`, `all` or a comma-separated list of joint names
    /// (or `q<i>`) of `model`.
    pub fn parse(s: &str, joints: &[String]) -> std::result::Result<ApproachMode, String> {
        match s.trim() {
            "auto" => Ok(ApproachMode::Auto),
            "off" | "none" => Ok(ApproachMode::Off),
            "all" => Ok(ApproachMode::Joints((0..joints.len()).collect())),
            list => {
                let mut v = Vec::new();
                for name in list.split(',').map(str::trim) {
                    let j = joints
                        .iter()
                        .enumerate()
                        .position(|(i, j)| j == name || format!("q{}", i + 1) == name)
                        .ok_or_else(|| {
                            format!(
                                "--approach '{s}': no joint '{name}' (expected auto, off, all or joint names: {})",
                                joints.join(", ")
                            )
                        })?;
                    if !v.contains(&j) {
                        v.push(j);
                    }
                }
                Ok(ApproachMode::Joints(v))
            }
        }
    }
}

/// One joint's test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApproachTest {
    /// Joint name.
    pub joint: String,
    /// Identification poses reached moving up / down.
    pub up: usize,
    /// See `up`.
    pub down: usize,
    /// Whether the joint was a candidate (both signs often enough).
    pub candidate: bool,
    /// `ĥ_j` (rad or m) at the step the joint was last tested.
    pub h: Option<f64>,
    /// Its standard deviation.
    pub std: Option<f64>,
    /// `t = ĥ_j / σ(ĥ_j)`.
    pub t: Option<f64>,
    /// Selection step (1-based) at which the joint was chosen.
    pub chosen_at: Option<usize>,
}

/// The outcome of the approach-direction selection (`report.json`
/// `approach`).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct ApproachSelection {
    /// `auto`, `off`, `joints` or `group` (the approach group in the code).
    pub mode: String,
    /// Family-wise level (auto).
    pub alpha: Option<f64>,
    /// The |t| threshold of the last step (auto).
    pub threshold: Option<f64>,
    /// Per joint, its test (auto).
    pub tests: Vec<ApproachTest>,
    /// Joints with a term.
    pub chosen: Vec<String>,
    /// The rule, in words.
    pub reason: String,
}

/// Identification poses reached moving up and down, per joint.
pub fn sign_counts(dof: usize, ident: &[Observation]) -> Vec<(usize, usize)> {
    (0..dof)
        .map(|j| {
            let up = ident
                .iter()
                .filter(|o| o.approach.get(j) == Some(&1.0))
                .count();
            let down = ident
                .iter()
                .filter(|o| o.approach.get(j) == Some(&-1.0))
                .count();
            (up, down)
        })
        .collect()
}

/// Every joint's record before any test: its move-sign counts on `ident`
/// and whether it is a candidate.
pub fn untested(names: &[String], ident: &[Observation]) -> Vec<ApproachTest> {
    names
        .iter()
        .zip(sign_counts(names.len(), ident))
        .map(|(n, (up, down))| ApproachTest {
            joint: n.clone(),
            up,
            down,
            candidate: up >= MIN_POSES_PER_SIGN && down >= MIN_POSES_PER_SIGN,
            h: None,
            std: None,
            t: None,
            chosen_at: None,
        })
        .collect()
}

/// The approach parameter (index) of joint `j`.
pub fn parameter(model: &KinematicModel, j: usize) -> usize {
    model.gear.joints[j].approach
}

/// Forward selection (module docs): returns the chosen joints, in the order
/// chosen, and the record. `base` are the free parameters without any
/// approach term.
pub fn select(
    model: &KinematicModel,
    ident: &[Observation],
    base: &[usize],
    gn: &GnOptions,
    sig: &Significance,
) -> Result<(Vec<usize>, ApproachSelection)> {
    let names: Vec<String> = model.chain.joints.iter().map(|j| j.name.clone()).collect();
    let mut tests = untested(&names, ident);
    let candidates: Vec<usize> = (0..names.len()).filter(|&j| tests[j].candidate).collect();
    let m = candidates.len();
    let mut chosen: Vec<usize> = Vec::new();
    let mut threshold = None;
    if m > 0 {
        let (reg, before) = register_before(model, ident, gn)?;
        let pb = CalibrationProblem::new(&reg, ident);
        loop {
            let mut best: Option<(usize, f64, f64)> = None;
            for &j in candidates.iter().filter(|j| !chosen.contains(j)) {
                let mut free = base.to_vec();
                free.extend(chosen.iter().map(|&c| parameter(&reg, c)));
                let pj = parameter(&reg, j);
                free.push(pj);
                let f = fit_supported(&pb, &before.p, &free, &reg.params.params, gn, sig)?;
                let sigma = sig.sigma.unwrap_or_else(|| sigma_hat(&f.gn));
                let q = &reg.params.params[pj];
                let (t, h, sd) = match f.gn.std_of(pj, sigma, q.scale) {
                    Some(sd) => {
                        let h = f.gn.p[pj] - q.nominal;
                        (h / sd, Some(h), Some(sd))
                    }
                    None => (0.0, None, None),
                };
                tests[j].h = h;
                tests[j].std = sd;
                tests[j].t = h.map(|_| t);
                let nu = f.gn.final_residuals.len().saturating_sub(f.gn.rank).max(1) as f64;
                if best.is_none_or(|b| t.abs() > b.1.abs()) {
                    best = Some((j, t, nu));
                }
            }
            let Some((j, t, nu)) = best else { break };
            let crit = student_t::quantile(1.0 - ALPHA / (2.0 * m as f64), nu);
            threshold = Some(crit);
            if t.abs() <= crit {
                break;
            }
            chosen.push(j);
            tests[j].chosen_at = Some(chosen.len());
        }
    }
    let sel = ApproachSelection {
        mode: "auto".into(),
        alpha: Some(ALPHA),
        threshold,
        chosen: chosen.iter().map(|&j| names[j].clone()).collect(),
        reason: format!(
            "forward selection on the identification poses: a joint's term h·d (d the sign of its last move) is added while the largest |t| of the remaining candidates exceeds the two-sided Student-t quantile at a family-wise {ALPHA} over {m} candidate joint(s) (Bonferroni); a candidate has ≥ {MIN_POSES_PER_SIGN} poses reached moving up and as many moving down"
        ),
        tests,
    };
    Ok((chosen, sel))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::solve::problem::Observation;
    use crate::model::approach::sequence_signs;
    use crate::model::params::GroupSet;
    use crate::model::robot_toml::parse_toml;
    use crate::test_support::six_r_masses;
    use nalgebra::Point3;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Synthetic data of a 6R arm whose joint 3 has lost motion `h`, with
    /// 20 µm noise; the approach signs from the visiting order.
    fn data(h: f64, seed: u64) -> (KinematicModel, Vec<Observation>) {
        let model =
            KinematicModel::new(parse_toml(&six_r_masses(), "t.toml").unwrap(), "t.toml").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let qs: Vec<Vec<f64>> = (0..60)
            .map(|_| (0..6).map(|_| rng.random_range(-1.2..1.2)).collect())
            .collect();
        let dirs = sequence_signs(qs.iter().map(|q| q.as_slice()));
        let mut truth = model.params.nominal();
        truth[parameter(&model, 2)] = h;
        let obs = qs
            .iter()
            .zip(dirs)
            .enumerate()
            .map(|(i, (q, d))| {
                let mut o = Observation {
                    q: q.clone(),
                    points: vec![Some(Point3::origin()); model.chain.tools.len()],
                    line: i + 2,
                    approach: d,
                };
                let mut r = Vec::new();
                crate::identify::solve::problem::residuals(
                    &model,
                    &truth,
                    std::slice::from_ref(&o),
                    &mut r,
                );
                o.points = r
                    .chunks_exact(3)
                    .map(|c| {
                        let mut n = || rng.random_range(-1.0..1.0) * 2e-5 * 3f64.sqrt();
                        Some(Point3::new(c[0] + n(), c[1] + n(), c[2] + n()))
                    })
                    .collect();
                o
            })
            .collect();
        (model, obs)
    }

    /// A lost motion of 0.05° on joint 3 is found, on that joint only, and
    /// recovered within three standard deviations; without one, no term.
    #[test]
    fn finds_the_joint_with_lost_motion_and_only_it() {
        let sig = Significance::default();
        let gn = GnOptions::default();
        let (model, obs) = data(0.05f64.to_radians(), 3);
        let base = model.params.selected(GroupSet::KINEMATIC);
        let (chosen, sel) = select(&model, &obs, &base, &gn, &sig).unwrap();
        assert_eq!(chosen, vec![2], "{sel:?}");
        let t3 = &sel.tests[2];
        let (h, sd) = (t3.h.unwrap(), t3.std.unwrap());
        assert!((h - 0.05f64.to_radians()).abs() < 3.0 * sd, "{h} ± {sd}");
        let mut false_picks = 0;
        for seed in 0..10 {
            let (model, obs) = data(0.0, 100 + seed);
            let (chosen, _) = select(&model, &obs, &base, &gn, &sig).unwrap();
            false_picks += usize::from(!chosen.is_empty());
        }
        // α = 0.05 per data set: 10 sets pick none with probability 0.6,
        // at most one with 0.91, more than two with < 0.012.
        assert!(
            false_picks <= 2,
            "{false_picks} of 10 null data sets got a term"
        );
    }

    #[test]
    fn modes_parse() {
        let j = ["a".to_string(), "b".to_string()];
        assert_eq!(ApproachMode::parse("auto", &j), Ok(ApproachMode::Auto));
        assert_eq!(ApproachMode::parse("off", &j), Ok(ApproachMode::Off));
        assert_eq!(
            ApproachMode::parse("all", &j),
            Ok(ApproachMode::Joints(vec![0, 1]))
        );
        assert_eq!(
            ApproachMode::parse("b,q1", &j),
            Ok(ApproachMode::Joints(vec![1, 0]))
        );
        let e = ApproachMode::parse("c", &j).unwrap_err();
        assert!(e.contains("no joint 'c'"), "{e}");
    }
}
