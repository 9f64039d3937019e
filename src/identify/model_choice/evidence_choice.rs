//! Which parameter groups to identify, chosen from the identification data
//! by the evidence (`--groups auto`).
//!
//! Every candidate code is fitted prior-informed ([`crate::identify::model_choice::map`]),
//! which gives its log evidence `ln p(y | code)`: the probability of the
//! identification data under the model, its parameters integrated over
//! their priors (plausible sizes `δ`, weight `α` from the same evidence).
//! Extra parameters that the data do not need lower it (the Occam factor
//! `Π σ_post/σ_prior`), so it compares codes of different sizes without a
//! held-out set (MacKay 1992, "Bayesian interpolation", §3; Bishop 2006,
//! §3.4).
//!
//! The rule, fixed before any dataset was looked at with it: the candidate
//! with the highest log evidence, except that among those within
//! [`NEGLIGIBLE_NATS`] of it — a Bayes factor below `e`, "not worth more
//! than a bare mention" on Jeffreys' scale (Kass & Raftery 1995, Table 1)
//! — the one with the fewest identified parameters. The other candidates
//! follow in decreasing evidence: a candidate whose final fit is refused
//! (an implausible correction) gives way to the next, and the report says
//! so.

use serde::Serialize;

/// The codes `--groups auto` chooses among by default: the paper's model
/// hierarchy as the bench's tables run it (kinematic; + transmission; +
/// eccentricity; + joint elasticity; + link elasticity). Codes whose
/// groups the description cannot carry (elasticity without masses) fit
/// no more parameters than the code without them and lose the tie.
pub const DEFAULT_CANDIDATES: [&str; 7] = [
    "00001", "00011", "10011", "00101", "00111", "01111", "11111",
];

/// A log-evidence difference below which two codes count as equally
/// supported (nats; Jeffreys' "not worth more than a bare mention").
pub const NEGLIGIBLE_NATS: f64 = 1.0;

/// One candidate's evidence (`report.json` `selection.evidence`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvidenceScore {
    /// Group code.
    pub groups: String,
    /// Log evidence of its MAP fit (nats, up to a constant shared by the
    /// candidates); `None` when the MAP fit failed.
    pub log_evidence: Option<f64>,
    /// Identified parameters of the MAP fit.
    pub parameters: usize,
    /// Parameters the code selects (identifiable or not): between codes
    /// that identify as many, the one that selects fewer is the simpler
    /// (elasticity on a description without masses adds none).
    pub code_parameters: usize,
    /// Parameters the data determine (`γ` of the evidence).
    pub well_determined: f64,
    /// Why the candidate could not be used (its MAP fit failed, or its final
    /// fit was refused); `None` for a usable candidate.
    pub failed: Option<String>,
}

/// The order in which the candidates are tried (indices into `scores`):
/// the module's rule first, then decreasing evidence; candidates without an
/// evidence are left out.
pub fn order(scores: &[EvidenceScore]) -> Vec<usize> {
    let mut ok: Vec<usize> = (0..scores.len())
        .filter(|&i| scores[i].log_evidence.is_some_and(f64::is_finite))
        .collect();
    let ev = |i: usize| scores[i].log_evidence.unwrap_or(f64::NEG_INFINITY);
    ok.sort_by(|&a, &b| ev(b).total_cmp(&ev(a)).then(a.cmp(&b)));
    let Some(&best) = ok.first() else {
        return Vec::new();
    };
    let first = ok
        .iter()
        .copied()
        .filter(|&i| ev(best) - ev(i) < NEGLIGIBLE_NATS)
        .min_by(|&a, &b| {
            scores[a]
                .parameters
                .cmp(&scores[b].parameters)
                .then(scores[a].code_parameters.cmp(&scores[b].code_parameters))
                .then(ev(b).total_cmp(&ev(a)))
                .then(a.cmp(&b))
        })
        .unwrap_or(best);
    let mut out = vec![first];
    out.extend(ok.into_iter().filter(|&i| i != first));
    out
}

/// Why `chosen` was chosen, for the report.
pub fn reason(scores: &[EvidenceScore], chosen: usize) -> String {
    let ev = |i: usize| scores[i].log_evidence.unwrap_or(f64::NEG_INFINITY);
    let best = (0..scores.len())
        .max_by(|&a, &b| ev(a).total_cmp(&ev(b)).then(b.cmp(&a)))
        .unwrap_or(chosen);
    let refused: Vec<&str> = scores
        .iter()
        .filter(|s| s.failed.is_some() && s.log_evidence.is_some())
        .filter(|s| s.log_evidence.unwrap_or(f64::NEG_INFINITY) > ev(chosen))
        .map(|s| s.groups.as_str())
        .collect();
    let mut r = if best == chosen {
        format!(
            "highest log evidence of the identification data among {} candidate codes ({:.1} nats{})",
            scores.len(),
            ev(chosen),
            match runner_up(scores, chosen) {
                Some(j) => format!("; next {} at {:.1}", scores[j].groups, ev(chosen) - ev(j)),
                None => String::new(),
            }
        )
    } else if ev(best) - ev(chosen) < NEGLIGIBLE_NATS
        && scores[best].parameters == scores[chosen].parameters
    {
        format!(
            "{} identifies as many parameters ({}) as {} with the same evidence (within {NEGLIGIBLE_NATS} nat) and selects fewer ({} against {}): the smaller code",
            scores[chosen].groups,
            scores[chosen].parameters,
            scores[best].groups,
            scores[chosen].code_parameters,
            scores[best].code_parameters
        )
    } else if ev(best) - ev(chosen) < NEGLIGIBLE_NATS {
        format!(
            "fewest parameters ({}) among the codes within {NEGLIGIBLE_NATS} nat of the highest log evidence ({} with {} parameters, {:.2} nats more: a negligible Bayes factor)",
            scores[chosen].parameters,
            scores[best].groups,
            scores[best].parameters,
            ev(best) - ev(chosen)
        )
    } else {
        format!(
            "highest log evidence among the codes whose fit was accepted ({:.1} nats below {})",
            ev(best) - ev(chosen),
            scores[best].groups
        )
    };
    if !refused.is_empty() {
        r.push_str(&format!(
            "; refused before it: {} (see selection.evidence)",
            refused.join(", ")
        ));
    }
    r
}

/// The candidate with the next-highest evidence after `chosen`.
fn runner_up(scores: &[EvidenceScore], chosen: usize) -> Option<usize> {
    let ev = |i: usize| scores[i].log_evidence.unwrap_or(f64::NEG_INFINITY);
    (0..scores.len())
        .filter(|&i| i != chosen && scores[i].log_evidence.is_some())
        .max_by(|&a, &b| ev(a).total_cmp(&ev(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(code: &str, ev: Option<f64>, n: usize) -> EvidenceScore {
        EvidenceScore {
            groups: code.into(),
            log_evidence: ev,
            parameters: n,
            code_parameters: n,
            well_determined: 0.0,
            failed: None,
        }
    }

    #[test]
    fn highest_evidence_first_then_decreasing() {
        let v = [
            s("00001", Some(-10.0), 27),
            s("00101", Some(-3.0), 33),
            s("00111", Some(-5.0), 40),
            s("10011", None, 50),
        ];
        assert_eq!(order(&v), vec![1, 2, 0]);
        assert!(reason(&v, 1).starts_with("highest log evidence"));
    }

    #[test]
    fn a_negligible_difference_goes_to_the_smaller_model() {
        // TIAGo marker 1 measured: 00111 −878.57, 00101 −878.73.
        let v = [
            s("00001", Some(-882.14), 34),
            s("00101", Some(-878.73), 37),
            s("00111", Some(-878.57), 40),
        ];
        assert_eq!(order(&v), vec![1, 2, 0]);
        assert!(reason(&v, 1).contains("fewest parameters (37)"));
        // At exactly one nat it is no longer negligible.
        let w = [s("00001", Some(-11.0), 27), s("00101", Some(-10.0), 33)];
        assert_eq!(order(&w), vec![1, 0]);
        // Equal evidence and identified parameters (elasticity without
        // masses): the code that selects fewer, even if its evidence is
        // higher by rounding.
        let mut t = [
            s("00011", Some(-5.0), 39),
            s("00111", Some(-5.0 + 1e-9), 39),
        ];
        t[1].code_parameters = 45;
        assert_eq!(order(&t), vec![0, 1]);
    }

    #[test]
    fn nothing_to_choose_without_evidence() {
        assert!(order(&[s("00001", None, 27)]).is_empty());
        assert!(
            DEFAULT_CANDIDATES
                .iter()
                .all(|c| crate::model::params::GroupSet::parse(c).is_ok())
        );
    }
}
