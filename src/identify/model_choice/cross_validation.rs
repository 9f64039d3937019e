//! Cross-validated model selection (`--select cv`): k-fold over poses (a
//! pose's points stay together; folds from a seeded shuffle), choosing among
//! candidate models — group codes × significance factors `k` — the one with
//! the lowest cross-validated prediction RMS, with the one-standard-error
//! rule toward the simpler model (Hastie, Tibshirani & Friedman, *The
//! Elements of Statistical Learning*, 2nd ed., §7.10): among the candidates
//! whose mean fold RMS is within one standard error of the best, the one with
//! the fewest identified parameters (ties: the larger `k`, then the earlier
//! candidate).

use crate::error::{Error, Result};
use crate::identify::model_choice::significance::{
    Significance, continue_supported, fit_supported,
};
use crate::identify::solve::fit::register_before;
use crate::identify::solve::gauss_newton::GnOptions;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use crate::model::params::GroupSet;
use rand::seq::SliceRandom;
use serde::Serialize;

/// The significance factors a cross-validation tries by default (0 is the
/// numerical rank only).
pub const DEFAULT_K_GRID: [f64; 6] = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0];

/// One candidate model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Groups identified.
    pub groups: GroupSet,
    /// Significance factor (0: numerical rank only).
    pub k: f64,
}

impl Candidate {
    /// `"<code> k=<k>"`, e.g. `00001 k=1`.
    pub fn name(&self) -> String {
        format!("{} k={}", self.groups.code(), self.k)
    }
}

/// Cross-validation result of one candidate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateScore {
    /// Candidate name (`<code> k=<k>`).
    pub name: String,
    /// Group code.
    pub groups: String,
    /// Significance factor.
    pub k: f64,
    /// Mean number of identified parameters over the folds.
    pub rank: f64,
    /// Mean over folds of the held-out prediction RMS (mm).
    pub cv_rms_mm: f64,
    /// Standard error of that mean (fold standard deviation / √folds, mm).
    pub cv_se_mm: f64,
    /// Folds whose fit failed (counted as not selectable).
    pub failed_folds: usize,
}

/// The outcome of a selection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    /// `rank`, `significance` or `cv`.
    pub method: String,
    /// Name of the chosen candidate.
    pub chosen: String,
    /// Why it was chosen.
    pub reason: String,
    /// Every candidate tried (empty unless `cv`).
    pub candidates: Vec<CandidateScore>,
    /// With `--groups auto`: every candidate code's evidence, in the order
    /// given (`crate::identify::model_choice::evidence_choice`); empty otherwise.
    pub evidence: Vec<crate::identify::model_choice::evidence_choice::EvidenceScore>,
}

/// Settings of a cross-validation.
#[derive(Debug, Clone, PartialEq)]
pub struct CvOptions {
    /// Number of folds (≥ 2).
    pub folds: usize,
    /// Seed of the fold assignment.
    pub seed: u64,
    /// Group codes to choose among.
    pub groups: Vec<GroupSet>,
    /// Significance factors to choose among.
    pub k_grid: Vec<f64>,
}

/// Fold of every pose: a seeded shuffle of the pose indices dealt round-robin
/// into `folds` folds (sizes differ by at most one).
pub fn folds(poses: usize, folds: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..poses).collect();
    order.shuffle(&mut crate::seeds::rng(seed, 0, "cv-folds"));
    let mut f = vec![0; poses];
    for (pos, &i) in order.iter().enumerate() {
        f[i] = pos % folds;
    }
    f
}

/// RMS of the held-out error norms (mm) of a fit's prediction.
fn held_out_rms(model: &KinematicModel, p: &[f64], held: &[Observation]) -> f64 {
    let n = CalibrationProblem::new(model, held).norms(p);
    if n.is_empty() {
        return f64::NAN;
    }
    (n.iter().map(|v| v * v).sum::<f64>() / n.len() as f64).sqrt() * 1e3
}

/// Mean and standard error over the folds of every candidate.
fn score(cands: &[Candidate], results: &[Vec<Option<(f64, f64)>>]) -> Vec<CandidateScore> {
    let mut scores = Vec::with_capacity(cands.len());
    for (c, res) in cands.iter().zip(results) {
        let rms: Vec<f64> = res.iter().flatten().map(|v| v.0).collect();
        let ranks: Vec<f64> = res.iter().flatten().map(|v| v.1).collect();
        let failed = res.iter().filter(|v| v.is_none()).count();
        let n = rms.len() as f64;
        let mean = rms.iter().sum::<f64>() / n;
        let sd = if rms.len() > 1 {
            (rms.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            f64::NAN
        };
        scores.push(CandidateScore {
            name: c.name(),
            groups: c.groups.code(),
            k: c.k,
            rank: ranks.iter().sum::<f64>() / n,
            cv_rms_mm: mean,
            cv_se_mm: sd / n.sqrt(),
            failed_folds: failed,
        });
    }
    scores
}

/// The (training, held-out) poses of every fold.
fn fold_sets(ident: &[Observation], cv: &CvOptions) -> Vec<(Vec<Observation>, Vec<Observation>)> {
    let fold = folds(ident.len(), cv.folds, cv.seed);
    (0..cv.folds)
        .map(|f| {
            let (mut train, mut held) = (Vec::new(), Vec::new());
            for (o, &fi) in ident.iter().zip(&fold) {
                if fi == f {
                    held.push(o.clone());
                } else {
                    train.push(o.clone());
                }
            }
            (train, held)
        })
        .collect()
}

/// The lowest mean held-out RMS among the candidates fitted on every fold,
/// then the one-standard-error rule toward fewer parameters (and a larger
/// k): the chosen candidate's index and why.
fn one_se_choice(scores: &[CandidateScore], folds: usize) -> Result<(usize, String)> {
    let ok: Vec<usize> = (0..scores.len())
        .filter(|&i| scores[i].failed_folds == 0 && scores[i].cv_rms_mm.is_finite())
        .collect();
    let Some(&best) = ok
        .iter()
        .min_by(|&&a, &&b| scores[a].cv_rms_mm.total_cmp(&scores[b].cv_rms_mm))
    else {
        return Err(Error::Identification(
            "cross-validation: no candidate model could be fitted on every fold".into(),
        ));
    };
    let limit = scores[best].cv_rms_mm + scores[best].cv_se_mm;
    let chosen = ok
        .iter()
        .copied()
        .filter(|&i| scores[i].cv_rms_mm <= limit)
        .min_by(|&a, &b| {
            scores[a]
                .rank
                .total_cmp(&scores[b].rank)
                .then(scores[b].k.total_cmp(&scores[a].k))
                .then(a.cmp(&b))
        })
        .unwrap_or(best);
    let reason = if chosen == best {
        format!(
            "lowest {}-fold cross-validated prediction RMS ({:.4} ± {:.4} mm), and no simpler candidate within one standard error",
            folds, scores[best].cv_rms_mm, scores[best].cv_se_mm
        )
    } else {
        format!(
            "one-standard-error rule: {:.4} mm ({:.1} parameters) is within one standard error of the lowest {}-fold cross-validated RMS {:.4} ± {:.4} mm ({}, {:.1} parameters)",
            scores[chosen].cv_rms_mm,
            scores[chosen].rank,
            folds,
            scores[best].cv_rms_mm,
            scores[best].cv_se_mm,
            scores[best].name,
            scores[best].rank
        )
    };
    Ok((chosen, reason))
}

/// Cross-validates every candidate (`groups × k_grid`) and picks one.
/// Returns the chosen candidate and the selection record.
pub fn cross_validate(
    model: &KinematicModel,
    ident: &[Observation],
    gn: &GnOptions,
    sig: &Significance,
    cv: &CvOptions,
) -> Result<(Candidate, Selection)> {
    if cv.folds < 2 || cv.folds > ident.len() {
        return Err(Error::Identification(format!(
            "cross-validation needs 2 to {} folds (one pose at least per fold), got {}",
            ident.len(),
            cv.folds
        )));
    }
    if cv.groups.is_empty() || cv.k_grid.is_empty() {
        return Err(Error::Identification(
            "cross-validation needs at least one candidate".into(),
        ));
    }
    let sets = fold_sets(ident, cv);
    // Per fold and code: register once, then walk the k grid upward, each
    // candidate going on from the previous one's fit (a larger k only drops
    // more), so that a k that drops nothing new costs no fit.
    let mut ks = cv.k_grid.clone();
    ks.sort_by(f64::total_cmp);
    ks.dedup();
    let mut cands = Vec::new();
    for &groups in &cv.groups {
        for &k in &ks {
            cands.push(Candidate { groups, k });
        }
    }
    // results[candidate] = per fold (held-out RMS, rank) or None.
    let mut results: Vec<Vec<Option<(f64, f64)>>> = vec![Vec::new(); cands.len()];
    for (train, held) in &sets {
        for (g, &groups) in cv.groups.iter().enumerate() {
            let base = g * ks.len();
            let prepared = register_before(model, train, gn).ok();
            let mut state = None;
            for (j, &k) in ks.iter().enumerate() {
                let s = Significance { k, ..*sig };
                let r = prepared.as_ref().and_then(|(m, before)| {
                    let pb = CalibrationProblem::new(m, train);
                    let params = &m.params.params;
                    let next = match state.take() {
                        None => fit_supported(
                            &pb,
                            &before.p,
                            &m.params.selected(groups),
                            params,
                            gn,
                            &s,
                        ),
                        Some(st) => continue_supported(&pb, &before.p, params, gn, &s, st),
                    }
                    .ok()?;
                    let out = next
                        .gn
                        .termination
                        .converged()
                        .then(|| (held_out_rms(m, &next.gn.p, held), next.gn.rank as f64));
                    state = Some(next);
                    out.filter(|v| v.0.is_finite())
                });
                results[base + j].push(r);
            }
        }
    }
    let scores = score(&cands, &results);
    let (chosen, reason) = one_se_choice(&scores, cv.folds)?;
    Ok((
        cands[chosen],
        Selection {
            method: "cv".into(),
            chosen: scores[chosen].name.clone(),
            reason,
            candidates: scores,
            evidence: Vec::new(),
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_are_deterministic_balanced_and_seeded() {
        let a = folds(37, 5, 7);
        assert_eq!(a, folds(37, 5, 7));
        assert_ne!(a, folds(37, 5, 8));
        let mut count = [0; 5];
        for &f in &a {
            count[f] += 1;
        }
        assert!(count.iter().all(|&c| c == 7 || c == 8), "{count:?}");
        // Not simply round-robin in file order.
        assert_ne!(a, (0..37).map(|i| i % 5).collect::<Vec<_>>());
    }
}
