//! What a parameter group's gain absorbs. A group `G` that lowers the
//! verification error need not be modelling its own effect: on the
//! KR-range six-axis robot the eccentricity terms gain as much without any
//! true eccentricity, because they absorb backlash (docs/guide/study.md). For
//! every non-kinematic group of the scenario's codes, the study compares
//! `F ∪ G` against `F ∖ G` (`F` the final code) on the study robots —
//! paired per robot, the gain `g_r = 1 − ē_with / ē_without` of the mean
//! verification errors, its mean and standard error over the robots — as
//! drawn, and again with each true effect that could compete switched off
//! in the truth (eccentricity, backlash of the revolute joints, friction,
//! link bending, a wrong ratio: those the scenario draws). Switching an
//! effect off scales the same random draws to zero, so every other true
//! parameter, the poses and the measuring noise stay the robot's own: the
//! difference of two gains is that effect's part, paired per robot. The
//! effect whose removal takes the largest part (more than two standard
//! errors of the paired difference and at least half of the gain; the gain
//! itself more than two standard errors and [`MIN_GAIN_PCT`]) is what `G`
//! absorbs; `G`'s own effect taking it means the
//! gain is real. The bench compares against its own truth here, as its
//! campaigns do; the calibration never reads it. The truth as drawn is
//! simulated again like the others (the chosen identification poses, then
//! the verification poses, one noise stream), not taken from the study's
//! pool states: a settled state depends on the path to it (backlash,
//! friction), so only states reached the same way pair.

use crate::cell::Cell;
use crate::error::Result;
use crate::identify::solve::problem::Observation;
use crate::model::params::{Group, GroupSet};
use crate::scenario::Scenario;
use crate::seeds;
use crate::study::data::{measure_all, visit};
use crate::study::sweeps::{Measured, robot_errors};
use crate::truth::sampler::Tolerances;
use rayon::prelude::*;
use serde::Serialize;

/// A true effect the analysis can switch off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrueEffect {
    /// Gear eccentricity (`truth.eccentricity_deg`).
    Eccentricity,
    /// Backlash of the revolute joints (`truth.backlash_arcmin`).
    Backlash,
    /// Joint friction (`truth.friction`).
    Friction,
    /// Link bending (`truth.link_ei`).
    LinkBending,
    /// The one wrong transmission coefficient (`truth.wrong_ratio`).
    WrongRatio,
    /// The higher harmonics of the transmission error
    /// (`truth.harmonics_deg`), which no group models.
    Harmonics,
}

impl TrueEffect {
    /// The scenario key that draws it.
    pub fn key(self) -> &'static str {
        match self {
            TrueEffect::Eccentricity => "truth.eccentricity_deg",
            TrueEffect::Backlash => "truth.backlash_arcmin",
            TrueEffect::Friction => "truth.friction",
            TrueEffect::LinkBending => "truth.link_ei",
            TrueEffect::WrongRatio => "truth.wrong_ratio",
            TrueEffect::Harmonics => "truth.harmonics_deg",
        }
    }

    /// The group that models it, if one does.
    pub fn group(self) -> Option<Group> {
        match self {
            TrueEffect::Eccentricity => Some(Group::Eccentricity),
            TrueEffect::LinkBending => Some(Group::LinkElasticity),
            TrueEffect::WrongRatio => Some(Group::Transmission),
            TrueEffect::Backlash | TrueEffect::Friction | TrueEffect::Harmonics => None,
        }
    }

    /// Whether `t` draws it at all.
    fn present(self, t: &Tolerances) -> bool {
        match self {
            TrueEffect::Eccentricity => t.eccentricity > 0.0,
            TrueEffect::Backlash => t.backlash > 0.0,
            TrueEffect::Friction => t.friction.iter().any(|&f| f > 0.0),
            TrueEffect::LinkBending => t.link_ei.iter().any(|&e| e > 0.0),
            TrueEffect::WrongRatio => t.wrong_ratio.is_some(),
            TrueEffect::Harmonics => t.harmonics > 0.0,
        }
    }

    /// `t` with the effect switched off (the same draws, scaled to zero).
    fn off(self, t: &Tolerances) -> Tolerances {
        let mut t = t.clone();
        match self {
            TrueEffect::Eccentricity => t.eccentricity = 0.0,
            TrueEffect::Backlash => t.backlash = 0.0,
            TrueEffect::Friction => t.friction.iter_mut().for_each(|f| *f = 0.0),
            TrueEffect::LinkBending => t.link_ei.iter_mut().for_each(|e| *e = 0.0),
            TrueEffect::WrongRatio => t.wrong_ratio = None,
            TrueEffect::Harmonics => t.harmonics = 0.0,
        }
        t
    }
}

/// The fewest robots with which a study runs the analysis unless asked
/// (`bench study --absorption`): its verdict is the largest of several
/// paired differences judged at two standard errors, and on `n − 1`
/// degrees of freedom one of k = 4 effects with no part in a gain clears
/// that bar by chance with probability about `1 − (1 − P(t_{n−1} > 2))^k`:
/// 25 % at 4 robots, 13 % at 12. With fewer robots the stage (each true
/// effect switched off is one more simulation of every robot: 3.5 of the
/// 8 s of the bundled six-axis study) is asked for, not run by default.
pub const MIN_ROBOTS: usize = 12;

/// The smallest gain (%) the analysis explains: below it a group changes
/// the error by less than the study's robots tell apart from nothing.
pub const MIN_GAIN_PCT: f64 = 0.5;

/// Every effect, in report order.
const EFFECTS: [TrueEffect; 6] = [
    TrueEffect::Eccentricity,
    TrueEffect::Backlash,
    TrueEffect::Friction,
    TrueEffect::LinkBending,
    TrueEffect::WrongRatio,
    TrueEffect::Harmonics,
];

/// The groups analysed: the non-kinematic groups a code of the scenario
/// models (the diagnostic backlash and the approach terms aside).
const GROUPS: [Group; 4] = [
    Group::Transmission,
    Group::JointElasticity,
    Group::LinkElasticity,
    Group::Eccentricity,
];

/// A group's paired gain on one truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gain {
    /// `all` (the truth as drawn) or the effect switched off.
    pub truth: String,
    /// Mean of the robots' gains `1 − ē_with / ē_without` (%).
    pub gain_pct: f64,
    /// Its standard error over the robots (%; `None` with one robot).
    pub se_pct: Option<f64>,
    /// Robots with both fits.
    pub robots: usize,
    /// Each robot's gain (%; `None` where a fit failed), by robot index.
    pub per_robot: Vec<Option<f64>>,
}

/// One group's analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupAbsorption {
    /// The group.
    pub group: String,
    /// The code with the group.
    pub with: String,
    /// The code without it.
    pub without: String,
    /// The gain on the truth as drawn, then with each present effect off.
    pub gains: Vec<Gain>,
    /// The effect that takes most of the gain (see the module docs), if one
    /// does.
    pub absorbs: Option<TrueEffect>,
    /// The finding in one sentence.
    pub finding: String,
}

/// The analysis of every group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Absorption {
    /// The effects the scenario draws (those switched off).
    pub effects: Vec<TrueEffect>,
    /// Whether the analysis ran: with at least [`MIN_ROBOTS`] robots, or
    /// when asked; otherwise `groups` is empty.
    pub analysed: bool,
    /// Whether the effects were switched off: only when some group's gain
    /// on the truth as drawn stands out ([`stands_out`]); otherwise there is
    /// nothing to explain, and each group's `gains` holds that truth only.
    pub switched_off: bool,
    /// Per group.
    pub groups: Vec<GroupAbsorption>,
}

/// The robots' observations on `tol`: the identification poses `targets`
/// (pool order as `chosen`) and the verification poses, measured with one
/// noise stream per robot whatever the truth.
fn measured_on(
    sc: &Scenario,
    tol: &Tolerances,
    ident: &[Vec<f64>],
    verif: &[Vec<f64>],
    robots: usize,
) -> Result<Vec<Measured>> {
    let mut spec = sc.cell.clone();
    spec.tolerances = tol.clone();
    (0..robots as u64)
        .into_par_iter()
        .map(|r| {
            let mut cell = Cell::new(&spec, r)?;
            let pool_states = visit(&mut cell, ident);
            let verif_states = visit(&mut cell, verif);
            let campaign = sc.cell.measuring_setup(r);
            let mut rng = seeds::rng(sc.cell.seed, r, "study.absorption.noise");
            let pool = measure_all(&campaign, &pool_states, &mut rng);
            let verification: Vec<Observation> = measure_all(&campaign, &verif_states, &mut rng)
                .into_iter()
                .flatten()
                .collect();
            Ok(Measured { pool, verification })
        })
        .collect()
}

/// Each robot's mean verification error (mm; `None` where the fit
/// failed) after identifying `code` on all of `measured`'s poses.
fn robot_means(sc: &Scenario, measured: &[Measured], code: GroupSet) -> Vec<Option<f64>> {
    let idx: Vec<usize> = (0..measured.first().map_or(0, |m| m.pool.len())).collect();
    robot_errors(sc, measured, &idx, code)
        .into_iter()
        .map(|e| e.map(|v| v.iter().sum::<f64>() / v.len().max(1) as f64))
        .collect()
}

/// The paired gain of the robots' means `with` over `without`.
fn gain(with: &[Option<f64>], without: &[Option<f64>], truth: &str) -> Gain {
    let per_robot: Vec<Option<f64>> = with
        .iter()
        .zip(without)
        .map(|(a, b)| Some(100.0 * (1.0 - (*a)? / (*b)?)))
        .collect();
    let g: Vec<f64> = per_robot.iter().flatten().copied().collect();
    let (m, se) = mean_se(&g);
    Gain {
        truth: truth.into(),
        gain_pct: m,
        se_pct: se,
        robots: g.len(),
        per_robot,
    }
}

/// Mean and standard error of the mean (`None` below two values).
fn mean_se(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len();
    let m = v.iter().sum::<f64>() / n.max(1) as f64;
    let se = (n >= 2).then(|| {
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
        (var / n as f64).sqrt()
    });
    (m, se)
}

/// Whether a gain stands out: at least [`MIN_GAIN_PCT`] and more than two
/// standard errors. Only such a gain is worth explaining.
pub fn stands_out(g: &Gain) -> bool {
    g.gain_pct >= MIN_GAIN_PCT && g.gain_pct > 2.0 * g.se_pct.unwrap_or(f64::INFINITY)
}

/// The effect taking most of the gain (module docs), and the sentence;
/// `gains` is the truth as drawn, then (when they were simulated) each of
/// `effects` switched off.
fn finding(group: Group, gains: &[Gain], effects: &[TrueEffect]) -> (Option<TrueEffect>, String) {
    let all = &gains[0];
    // The effect's part, paired over the robots with both gains.
    let part = |e: usize| {
        let d: Vec<f64> = all
            .per_robot
            .iter()
            .zip(&gains[e + 1].per_robot)
            .filter_map(|(a, b)| Some((*a)? - (*b)?))
            .collect();
        let (m, se) = mean_se(&d);
        (m, se.unwrap_or(f64::INFINITY))
    };
    let switched_off = gains.len() > effects.len();
    let best = (0..effects.len())
        .filter(|_| switched_off)
        .map(|e| (e, part(e)))
        .max_by(|a, b| a.1.0.total_cmp(&b.1.0));
    let name = group.name();
    // Only a gain that stands out (two standard errors, and at least
    // MIN_GAIN_PCT) is worth explaining.
    let real = stands_out(all);
    let absorbs = best.and_then(|(e, (d, s))| {
        (real && d > 2.0 * s && d >= 0.5 * all.gain_pct).then_some(effects[e])
    });
    let fmt = |g: &Gain| match g.se_pct {
        Some(s) => format!("{:.1} ± {:.1} %", g.gain_pct, s),
        None => format!("{:.1} %", g.gain_pct),
    };
    let text = match absorbs {
        Some(e) if e.group() == Some(group) => format!(
            "{name} gains {} and {} with {} off: the gain is its own effect",
            fmt(all),
            fmt(&gains[effects.iter().position(|&x| x == e).unwrap_or(0) + 1]),
            e.key()
        ),
        Some(e) => {
            let own = effects
                .iter()
                .position(|x| x.group() == Some(group))
                .map(|k| {
                    format!(
                        "; with its own {} off it gains {}",
                        effects[k].key(),
                        fmt(&gains[k + 1])
                    )
                })
                .unwrap_or_default();
            format!(
                "{name} gains {} and {} with {} off: it mostly absorbs that effect, not its own{own}",
                fmt(all),
                fmt(&gains[effects.iter().position(|&x| x == e).unwrap_or(0) + 1]),
                e.key()
            )
        }
        None if !real => format!("{name} gains {}: nothing to explain", fmt(all)),
        None => format!(
            "{name} gains {}; no single true effect switched off takes most of it",
            fmt(all)
        ),
    };
    (absorbs, text)
}

/// The analysis (module docs) on the identification poses `ident` and the
/// verification poses `verif` (joint targets), over `robots` robots.
pub fn absorption(
    sc: &Scenario,
    ident: &[Vec<f64>],
    verif: &[Vec<f64>],
    robots: usize,
) -> Result<Absorption> {
    let tol = &sc.cell.tolerances;
    let effects: Vec<TrueEffect> = EFFECTS.into_iter().filter(|e| e.present(tol)).collect();
    let final_code = sc.identify.compensation;
    let union = sc.identify.codes.iter().fold(0, |a, c| a | c.0);
    let groups: Vec<Group> = GROUPS
        .into_iter()
        .filter(|&g| GroupSet(union).contains(g))
        .collect();
    if groups.is_empty() {
        return Ok(Absorption {
            effects,
            analysed: true,
            switched_off: false,
            groups: Vec::new(),
        });
    }
    // The codes with and without each group; the final code is among them
    // once per group, so each (truth, code) is identified once.
    let pairs: Vec<(Group, GroupSet, GroupSet)> = groups
        .iter()
        .map(|&g| {
            let bit = 1 << g.bit().unwrap_or(0);
            (
                g,
                GroupSet(final_code.0 | bit),
                GroupSet(final_code.0 & !bit),
            )
        })
        .collect();
    let mut codes: Vec<GroupSet> = pairs.iter().flat_map(|p| [p.1, p.2]).collect();
    codes.sort_by_key(|c| c.0);
    codes.dedup();
    let at = |c: GroupSet| codes.iter().position(|&x| x == c).unwrap_or(0);
    let means_on = |t: &Tolerances| -> Result<Vec<Vec<Option<f64>>>> {
        let m = measured_on(sc, t, ident, verif, robots)?;
        Ok(codes.iter().map(|&c| robot_means(sc, &m, c)).collect())
    };
    // The truth as drawn first: the effects are switched off (one more
    // simulation of every robot each) only when some gain stands out, as
    // there is nothing to explain otherwise.
    let mut means = vec![("all".to_string(), means_on(tol)?)];
    let switched_off = pairs.iter().any(|&(_, with, without)| {
        let m = &means[0].1;
        stands_out(&gain(&m[at(with)], &m[at(without)], "all"))
    });
    if switched_off {
        for e in &effects {
            means.push((format!("no {}", e.key()), means_on(&e.off(tol))?));
        }
    }
    let mut out = Vec::new();
    for (g, with, without) in pairs {
        let gains: Vec<Gain> = means
            .iter()
            .map(|(name, m)| gain(&m[at(with)], &m[at(without)], name))
            .collect();
        let (absorbs, text) = finding(g, &gains, &effects);
        out.push(GroupAbsorption {
            group: g.name().into(),
            with: with.code(),
            without: without.code(),
            gains,
            absorbs,
            finding: text,
        });
    }
    Ok(Absorption {
        effects,
        analysed: true,
        switched_off,
        groups: out,
    })
}

/// The analysis not run (fewer than [`MIN_ROBOTS`] robots, not asked for):
/// the effects the scenario draws, no groups.
pub fn not_run(sc: &Scenario) -> Absorption {
    let tol = &sc.cell.tolerances;
    Absorption {
        effects: EFFECTS.into_iter().filter(|e| e.present(tol)).collect(),
        analysed: false,
        switched_off: false,
        groups: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 20 robots around `gain`, spread ± `se`·√20 (so the standard error
    /// is about `se`).
    fn g(truth: &str, gain: f64, se: f64) -> Gain {
        let per_robot: Vec<Option<f64>> = (0..20)
            .map(|r| Some(gain + se * 20f64.sqrt() * if r % 2 == 0 { 1.0 } else { -1.0 } * 0.97))
            .collect();
        Gain {
            truth: truth.into(),
            gain_pct: gain,
            se_pct: Some(se),
            robots: 20,
            per_robot,
        }
    }

    /// The campaign's finding (docs/guide/study.md: KR range, 20 robots): 9.1 %
    /// with everything, 5.0 % without true eccentricity, 2.7 % without
    /// backlash — the eccentricity terms absorb backlash; a gain that only
    /// its own effect's removal takes is its own; one no removal takes is
    /// said so.
    #[test]
    fn the_effect_taking_most_of_the_gain_is_named() {
        let effects = [TrueEffect::Eccentricity, TrueEffect::Backlash];
        let gains = [g("all", 9.1, 1.2), g("e", 5.0, 1.1), g("b", 2.7, 0.9)];
        let (a, text) = finding(Group::Eccentricity, &gains, &effects);
        assert_eq!(a, Some(TrueEffect::Backlash));
        assert!(text.contains("absorbs"), "{text}");
        let own = [g("all", 9.1, 1.2), g("e", 0.3, 0.5), g("b", 8.8, 1.0)];
        let (a, text) = finding(Group::Eccentricity, &own, &effects);
        assert_eq!(a, Some(TrueEffect::Eccentricity));
        assert!(text.contains("its own effect"), "{text}");
        let none = [g("all", 9.1, 1.2), g("e", 7.0, 1.1), g("b", 6.5, 0.9)];
        assert_eq!(finding(Group::Eccentricity, &none, &effects).0, None);
        // A gain of nothing (the SCARA's joint elasticity) explains nothing.
        let zero = [
            g("all", 1e-4, 1e-5),
            g("e", -1e-4, 1e-5),
            g("b", 1e-4, 1e-5),
        ];
        let (a, text) = finding(Group::JointElasticity, &zero, &effects);
        assert_eq!(a, None);
        assert!(text.contains("nothing to explain"), "{text}");
    }
}
