//! Residual diagnostics for data you did not simulate (the seed paper's
//! §5.2 spread diagnosis, made from one data set):
//!
//! - **Joint trend**: the mean error norm of the evaluated poses binned by
//!   every joint's value — a trend means an unmodelled, joint-dependent error.
//! - **Previous move**: a hysteresis or lag of joint `j` (backlash, stick-slip,
//!   joint values read before the arm has settled) shifts the joint by `b`
//!   against the direction `s_i = sign(q_j,i − q_j,i−1)` of the move that
//!   reached the pose. The residuals are regressed on that effect,
//!   `r_i ≈ b · s_i · ∂x/∂q_j (q_i)` (least squares over every measured
//!   coordinate; `∂x/∂q_j` of the calibrated model by central differences);
//!   `effect_mm = |b| · RMS‖∂x/∂q_j‖` is its TCP size, `noise_mm` the same
//!   for the standard error of `b`. A joint is flagged when the effect is
//!   both statistically and practically significant: above
//!   [`PREVIOUS_MOVE_FACTOR`] times its noise, and above
//!   [`PREVIOUS_MOVE_SHARE`] of the residual RMS per coordinate (an effect
//!   that explains at least a quarter of the residual variance). With
//!   thousands of points a lag of a few µm is "significant" but no reason to
//!   distrust the data; the second bound keeps it unflagged.

use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use serde::Serialize;

/// A joint's previous-move effect is flagged when it exceeds this many
/// standard errors (4: the outlier threshold; with 6–8 joints a false flag
/// of Gaussian noise has odds of about 5e-4).
pub const PREVIOUS_MOVE_FACTOR: f64 = 4.0;

/// A flagged previous-move effect is at least this share of the residual RMS
/// per coordinate (0.5² = a quarter of the residual variance).
pub const PREVIOUS_MOVE_SHARE: f64 = 0.5;

/// Number of bins of the joint trend.
pub const TREND_BINS: usize = 8;

/// Previous-move (hysteresis / lag) effect of one joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PreviousMove {
    /// Joint name.
    pub joint: String,
    /// Lag `b` (rad or m): the joint stops `b` behind its move direction
    /// (negative: ahead of it).
    pub lag: f64,
    /// TCP effect of the lag (mm).
    pub effect_mm: f64,
    /// TCP effect of the lag's standard error (mm).
    pub noise_mm: f64,
    /// Residual RMS per coordinate of the evaluated poses (mm).
    pub residual_mm: f64,
    /// Poses that count (a previous pose, a move of this joint).
    pub poses: usize,
    /// Whether `effect_mm > max(PREVIOUS_MOVE_FACTOR · noise_mm,
    /// PREVIOUS_MOVE_SHARE · residual_mm)`.
    pub flagged: bool,
}

/// One bin of a joint trend.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrendBin {
    /// Lower joint value (rad or m).
    pub from: f64,
    /// Upper joint value.
    pub to: f64,
    /// Mean error norm of the points in the bin (mm).
    pub mean_mm: f64,
    /// Points in the bin.
    pub n: usize,
}

/// Error norm against one joint's value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointTrend {
    /// Joint name.
    pub joint: String,
    /// Bins over the evaluated poses' range of the joint.
    pub bins: Vec<TrendBin>,
}

/// The diagnostics of one calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Diagnostics {
    /// Which poses were evaluated (`verification` or `identification`).
    pub evaluated: String,
    /// Per joint, the previous-move effect.
    pub previous_move: Vec<PreviousMove>,
    /// Per joint, the error norm against the joint value.
    pub joint_trend: Vec<JointTrend>,
}

/// Diagnoses the residuals of `eval` under `(model, p)`. `previous[i]` is the
/// pose visited before `eval[i]` (its joint values), if known.
pub fn diagnose(
    model: &KinematicModel,
    p: &[f64],
    eval: &[Observation],
    previous: &[Option<Vec<f64>>],
    evaluated: &str,
) -> Diagnostics {
    let names: Vec<String> = model.chain.joints.iter().map(|j| j.name.clone()).collect();
    let pb = CalibrationProblem::new(model, eval);
    let mut res = Vec::new();
    pb.residuals_m(p, &mut res);
    let norms = pb.norms(p);
    // Rows (residual index of the first coordinate) of every pose's points.
    let mut first_row = Vec::with_capacity(eval.len());
    let mut row = 0;
    for o in eval {
        first_row.push(row);
        row += 3 * o.measured();
    }
    let residual_mm = if res.is_empty() {
        0.0
    } else {
        (res.iter().map(|v| v * v).sum::<f64>() / res.len() as f64).sqrt() * 1e3
    };
    let ctx = Residuals {
        res: &res,
        first_row: &first_row,
        residual_mm,
    };
    let previous_move = names
        .iter()
        .enumerate()
        .map(|(j, name)| previous_move(model, p, eval, previous, &ctx, j, name))
        .collect();
    let joint_trend = names
        .iter()
        .enumerate()
        .map(|(j, name)| joint_trend(eval, &norms, j, name))
        .collect();
    Diagnostics {
        evaluated: evaluated.to_string(),
        previous_move,
        joint_trend,
    }
}

/// The residuals of the evaluated poses: stacked (m), the row of every
/// pose's first coordinate, and their RMS (mm).
struct Residuals<'a> {
    res: &'a [f64],
    first_row: &'a [usize],
    residual_mm: f64,
}

/// The previous-move regression of joint `j` (see the module documentation).
fn previous_move(
    model: &KinematicModel,
    p: &[f64],
    eval: &[Observation],
    previous: &[Option<Vec<f64>>],
    ctx: &Residuals<'_>,
    j: usize,
    name: &str,
) -> PreviousMove {
    // ∂x/∂q_j at every pose: central differences of the prediction.
    let h = 1e-6;
    let shifted = |d: f64| {
        let o: Vec<Observation> = eval
            .iter()
            .map(|o| {
                let mut o = o.clone();
                o.q[j] += d;
                o
            })
            .collect();
        let mut r = Vec::new();
        CalibrationProblem::new(model, &o).residuals_m(p, &mut r);
        r
    };
    let (rp, rm) = (shifted(h), shifted(-h));
    let (mut sgr, mut sgg, mut g2, mut n, mut poses) = (0.0, 0.0, 0.0, 0usize, 0usize);
    let mut used = Vec::new();
    for (i, o) in eval.iter().enumerate() {
        let Some(prev) = &previous[i] else { continue };
        let dq = o.q[j] - prev[j];
        if dq.abs() < 1e-9 {
            continue;
        }
        let s = dq.signum();
        poses += 1;
        let r0 = ctx.first_row[i];
        for c in r0..r0 + 3 * o.measured() {
            let g = s * (rp[c] - rm[c]) / (2.0 * h);
            sgr += g * ctx.res[c];
            sgg += g * g;
            used.push((c, g));
        }
        for pt in 0..o.measured() {
            let c = r0 + 3 * pt;
            g2 += (0..3)
                .map(|a| ((rp[c + a] - rm[c + a]) / (2.0 * h)).powi(2))
                .sum::<f64>();
            n += 1;
        }
    }
    if poses < 3 || sgg <= 0.0 {
        return PreviousMove {
            joint: name.to_string(),
            lag: 0.0,
            effect_mm: 0.0,
            noise_mm: 0.0,
            residual_mm: ctx.residual_mm,
            poses,
            flagged: false,
        };
    }
    // A joint stopped b behind its move is at q − b s: the measured point is
    // x(q) − b s g, so the residual (predicted − measured) is r ≈ b s g.
    let b = sgr / sgg;
    let rss: f64 = used
        .iter()
        .map(|&(c, g)| (ctx.res[c] - b * g).powi(2))
        .sum();
    let var = rss / (used.len().saturating_sub(1).max(1)) as f64;
    let se = (var / sgg).sqrt();
    let gr = (g2 / n as f64).sqrt();
    let (effect, noise) = (b.abs() * gr * 1e3, se * gr * 1e3);
    PreviousMove {
        joint: name.to_string(),
        lag: b,
        effect_mm: effect,
        noise_mm: noise,
        residual_mm: ctx.residual_mm,
        poses,
        flagged: effect > (PREVIOUS_MOVE_FACTOR * noise).max(PREVIOUS_MOVE_SHARE * ctx.residual_mm),
    }
}

/// The mean error norm of the poses in each of [`TREND_BINS`] bins of joint
/// `j`'s value.
fn joint_trend(eval: &[Observation], norms: &[f64], j: usize, name: &str) -> JointTrend {
    let (lo, hi) = eval
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, o| {
            (a.0.min(o.q[j]), a.1.max(o.q[j]))
        });
    if !(lo.is_finite() && hi > lo) {
        return JointTrend {
            joint: name.to_string(),
            bins: Vec::new(),
        };
    }
    let w = (hi - lo) / TREND_BINS as f64;
    let mut sum = [0.0; TREND_BINS];
    let mut cnt = [0usize; TREND_BINS];
    let mut k = 0;
    for o in eval {
        let b = (((o.q[j] - lo) / w) as usize).min(TREND_BINS - 1);
        for _ in 0..o.measured() {
            sum[b] += norms[k];
            cnt[b] += 1;
            k += 1;
        }
    }
    JointTrend {
        joint: name.to_string(),
        bins: (0..TREND_BINS)
            .map(|b| TrendBin {
                from: lo + w * b as f64,
                to: lo + w * (b + 1) as f64,
                mean_mm: if cnt[b] > 0 {
                    sum[b] / cnt[b] as f64 * 1e3
                } else {
                    f64::NAN
                },
                n: cnt[b],
            })
            .collect(),
    }
}

/// The pose visited before every pose of `eval`: the observations of one file
/// are visited in line order. When identification and verification lines
/// are all distinct they are taken as one file (a `split` column); otherwise
/// each set is its own sequence.
fn previous_poses(
    ident: &[Observation],
    verif: &[Observation],
    eval: &[Observation],
) -> Vec<Option<Vec<f64>>> {
    let mut lines: Vec<usize> = ident.iter().chain(verif).map(|o| o.line).collect();
    lines.sort_unstable();
    let distinct = lines.windows(2).all(|w| w[0] != w[1]);
    let mut seq: Vec<&Observation> = if distinct {
        ident.iter().chain(verif).collect()
    } else if std::ptr::eq(eval.as_ptr(), verif.as_ptr()) {
        verif.iter().collect()
    } else {
        ident.iter().collect()
    };
    seq.sort_by_key(|o| o.line);
    eval.iter()
        .map(|o| {
            let i = seq.partition_point(|s| s.line < o.line);
            (i > 0).then(|| seq[i - 1].q.clone())
        })
        .collect()
}

/// The residual diagnostics on the verification poses, else on the
/// identification poses `used`; empty unless `wanted`.
pub(crate) fn residual_diagnostics(
    wanted: bool,
    model: &KinematicModel,
    p: &[f64],
    used: &[Observation],
    verif: &[Observation],
) -> Diagnostics {
    if !wanted {
        return Diagnostics::default();
    }
    let (eval, what) = if verif.is_empty() {
        (used, "identification")
    } else {
        (verif, "verification")
    };
    let prev = previous_poses(used, verif, eval);
    diagnose(model, p, eval, &prev, what)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot_toml::load_robot;
    use nalgebra::Point3;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// A robot whose joint `lagging` stops `lag` behind every move (the
    /// commanded value is recorded), measured with 20 µm noise.
    fn lagged(lagging: Option<usize>, lag: f64) -> (KinematicModel, Vec<Observation>) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/robots/six_axis_kinematic.toml");
        let model = KinematicModel::from_polygon(load_robot(&path, None, None).unwrap());
        let p = model.params.nominal();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let noise = Normal::new(0.0, 2e-5).unwrap();
        let mut prev = vec![0.0; 6];
        let mut obs = Vec::new();
        for i in 0..150 {
            let q: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
            let mut actual = q.clone();
            if let Some(j) = lagging {
                actual[j] -= lag * (q[j] - prev[j]).signum();
            }
            let x = model.chain.point(&p, &actual, 0);
            let mut e = || noise.sample(&mut rng);
            obs.push(Observation {
                q: q.clone(),
                points: vec![Some(Point3::new(x.x + e(), x.y + e(), x.z + e()))],
                line: i + 2,
                approach: Vec::new(),
            });
            prev = q;
        }
        (model, obs)
    }

    fn previous(obs: &[Observation]) -> Vec<Option<Vec<f64>>> {
        (0..obs.len())
            .map(|i| (i > 0).then(|| obs[i - 1].q.clone()))
            .collect()
    }

    #[test]
    fn a_lagging_joint_is_flagged_and_the_others_are_not() {
        let (model, obs) = lagged(Some(1), 2e-4);
        let p = model.params.nominal();
        let d = diagnose(&model, &p, &obs, &previous(&obs), "verification");
        let flagged: Vec<&str> = d
            .previous_move
            .iter()
            .filter(|m| m.flagged)
            .map(|m| m.joint.as_str())
            .collect();
        assert_eq!(
            flagged,
            [model.chain.joints[1].name.as_str()],
            "{:#?}",
            d.previous_move
        );
        let m = &d.previous_move[1];
        assert!((m.lag - 2e-4).abs() < 0.1 * 2e-4, "lag {} rad", m.lag);
        assert_eq!(m.poses, 149);
        // The trend has every joint, every point binned once.
        assert_eq!(d.joint_trend.len(), 6);
        for t in &d.joint_trend {
            assert_eq!(t.bins.iter().map(|b| b.n).sum::<usize>(), 150);
        }
    }

    #[test]
    fn without_a_lag_nothing_is_flagged() {
        let (model, obs) = lagged(None, 0.0);
        let p = model.params.nominal();
        let d = diagnose(&model, &p, &obs, &previous(&obs), "verification");
        assert!(
            d.previous_move.iter().all(|m| !m.flagged),
            "{:#?}",
            d.previous_move
        );
    }
}
