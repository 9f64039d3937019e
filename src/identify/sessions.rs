//! Several measuring sessions of one robot: the robot's parameters are
//! shared, and every session has its own measuring frame (the instrument set
//! up anew) and, optionally, its own measured points (markers re-mounted).
//!
//! Session 0 uses the model's own registration parameters (`base.*`, the
//! tool points). Every further session `s` gets copies (`s2.base.x`, …,
//! `s2.<point>.x`, …), registration parameters like them, and its own
//! registered `base_pre`. The least-squares problem stacks the sessions:
//! the rows of session `s` are those of [`CalibrationProblem`] on its
//! observations, evaluated with the session's copies in place of the
//! originals — so its Jacobian columns of the copies are the original
//! columns on its rows, and zero elsewhere. Nothing else changes: the
//! identification, the rank analysis and the significance rule run on the
//! stacked problem as on one session.

use crate::error::{Error, Result};
use crate::identify::model_choice::significance::{Significance, SupportedFit, fit_supported};
use crate::identify::report::BaseFrame;
use crate::identify::solve::gauss_newton::{GnOptions, GnResult, LeastSquares, identify};
use crate::identify::solve::problem::{CalibrationProblem, Observation, residual_count};
use crate::identify::solve::registration::register;
use crate::identify::stats::ErrorStats;
use crate::model::KinematicModel;
use crate::model::params::{GroupSet, Param};
use crate::model::transform::Frame;
use faer::Mat;
use serde::Serialize;

/// One session's data and set-up.
#[derive(Debug, Clone)]
pub struct Session {
    /// Identification observations (in visiting order).
    pub ident: Vec<Observation>,
    /// Verification observations of the same set-up.
    pub verif: Vec<Observation>,
}

/// The stacked model: the shared model with the sessions' copies of the
/// registration parameters, and every session's registered frame.
#[derive(Debug, Clone)]
pub struct SessionModel {
    /// The shared model (its params include every session's copies).
    pub model: KinematicModel,
    /// Per session, its registered `base_pre`.
    pub frames: Vec<Frame>,
    /// Per session, the shared model with that session's `base_pre`.
    pub models: Vec<KinematicModel>,
    /// Per session, (original, copy) parameter pairs (empty for session 0).
    pub maps: Vec<Vec<(usize, usize)>>,
}

impl SessionModel {
    /// Adds the copies of the registration parameters for `count` sessions
    /// (the points' too when `own_points`), and with `own_offsets` of every
    /// joint's zero offset (`s2.j3.theta`: the joint re-homed between the
    /// sessions; identified like the shared parameters, not registered).
    pub fn new(
        model: &KinematicModel,
        count: usize,
        own_points: bool,
        own_offsets: bool,
    ) -> SessionModel {
        let mut m = model.clone();
        let mut originals: Vec<usize> = model
            .params
            .params
            .iter()
            .enumerate()
            .filter(|(_, p)| p.registration && (own_points || p.name.starts_with("base.")))
            .map(|(i, _)| i)
            .collect();
        if own_offsets {
            originals.extend((0..model.chain.dof()).filter_map(|j| model.offset_parameter(j)));
        }
        let mut maps = vec![Vec::new()];
        for s in 1..count {
            let map = originals
                .iter()
                .map(|&i| {
                    let p = &model.params.params[i];
                    let copy = m.params.push(Param {
                        name: format!("s{}.{}", s + 1, p.name),
                        ..p.clone()
                    });
                    (i, copy)
                })
                .collect();
            maps.push(map);
        }
        SessionModel {
            models: vec![m.clone(); count],
            model: m,
            frames: vec![model.chain.base_pre; count],
            maps,
        }
    }

    /// The model of session `s` (its frame) and its parameter vector from
    /// the stacked `p`.
    pub fn session(&self, s: usize, p: &[f64]) -> (&KinematicModel, Vec<f64>) {
        (&self.models[s], self.session_p(s, p))
    }

    fn session_p(&self, s: usize, p: &[f64]) -> Vec<f64> {
        let mut ps = p.to_vec();
        for &(o, c) in &self.maps[s] {
            ps[o] = p[c];
        }
        ps
    }

    /// Registers every session on its identification poses (Kabsch and
    /// point updates, then the registration Gauss–Newton of that session
    /// alone): the stacked start vector.
    pub fn register(&mut self, sessions: &[Session], gn: &GnOptions) -> Result<Vec<f64>> {
        let mut p = self.model.params.nominal();
        for (s, sess) in sessions.iter().enumerate() {
            let mut m = self.model.clone();
            let mut ps = m.params.nominal();
            register(&mut m, &mut ps, &sess.ident).map_err(|e| at_session(s, e))?;
            let reg: Vec<usize> = if s == 0 {
                m.params
                    .registration()
                    .into_iter()
                    .filter(|&i| !self.is_copy(i))
                    .collect()
            } else {
                self.maps[s]
                    .iter()
                    .filter(|&&(o, _)| self.model.params.params[o].registration)
                    .map(|&(o, _)| o)
                    .collect()
            };
            let fit = identify(&CalibrationProblem::new(&m, &sess.ident), &ps, &reg, gn)
                .map_err(|e| at_session(s, e))?;
            self.frames[s] = m.chain.base_pre;
            self.models[s].chain.base_pre = m.chain.base_pre;
            if s == 0 {
                // Session 0's points are also those of the sessions without
                // their own.
                for &i in &reg {
                    p[i] = fit.p[i];
                }
            } else {
                for &(o, c) in &self.maps[s] {
                    if self.model.params.params[o].registration {
                        p[c] = fit.p[o];
                    }
                }
            }
        }
        Ok(p)
    }

    fn is_copy(&self, i: usize) -> bool {
        self.maps.iter().flatten().any(|&(_, c)| c == i)
    }
}

fn at_session(s: usize, e: Error) -> Error {
    match e {
        Error::Identification(m) => Error::Identification(format!("session {}: {m}", s + 1)),
        Error::Refused(m) => Error::Refused(format!("session {}: {m}", s + 1)),
        e => e,
    }
}

/// The stacked least-squares problem (module docs).
pub struct SessionProblem<'a> {
    stack: &'a SessionModel,
    parts: Vec<CalibrationProblem<'a>>,
}

impl<'a> SessionProblem<'a> {
    /// The problem of `obs[s]` (one slice per session).
    pub fn new(stack: &'a SessionModel, obs: Vec<&'a [Observation]>) -> Self {
        let parts = obs
            .into_iter()
            .zip(&stack.models)
            .map(|(o, m)| CalibrationProblem::new(m, o))
            .collect();
        SessionProblem { stack, parts }
    }
}

impl LeastSquares for SessionProblem<'_> {
    fn rows(&self) -> usize {
        self.parts.iter().map(|pb| residual_count(pb.obs)).sum()
    }
    fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
        out.clear();
        let mut part = Vec::new();
        for (s, pb) in self.parts.iter().enumerate() {
            pb.residuals(&self.stack.session_p(s, p), &mut part);
            out.extend_from_slice(&part);
        }
    }
    fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
        let rows = self.rows();
        *jac = Mat::zeros(rows, cols.len());
        res.clear();
        let mut row = 0;
        for (s, pb) in self.parts.iter().enumerate() {
            let map = &self.stack.maps[s];
            // Column j of the stack on this session's rows: the original's
            // column where cols[j] is this session's copy; nothing where it
            // is an original this session replaces, or another session's copy.
            let mut sub_cols = Vec::new();
            let mut target = Vec::new();
            for (j, &c) in cols.iter().enumerate() {
                if let Some(&(o, _)) = map.iter().find(|&&(_, k)| k == c) {
                    sub_cols.push(o);
                    target.push(j);
                } else if map.iter().any(|&(o, _)| o == c) || self.stack.is_copy(c) {
                    continue;
                } else {
                    sub_cols.push(c);
                    target.push(j);
                }
            }
            let (mut sj, mut sr) = (Mat::zeros(0, 0), Vec::new());
            pb.scaled_jacobian(&self.stack.session_p(s, p), &sub_cols, &mut sj, &mut sr);
            for (k, &j) in target.iter().enumerate() {
                for i in 0..sr.len() {
                    jac[(row + i, j)] = sj[(i, k)];
                }
            }
            row += sr.len();
            res.extend_from_slice(&sr);
        }
    }
    fn scales(&self) -> Vec<f64> {
        self.stack.model.params.scales()
    }
    fn taken_first(&self, param: usize) -> bool {
        self.stack.model.params.params[param].registration
    }
}

/// A calibration over several sessions.
#[derive(Debug, Clone)]
pub struct SessionCalibration {
    /// The stacked model.
    pub stack: SessionModel,
    /// Registration only (every session's frame and points).
    pub before: Vec<f64>,
    /// The supported fit.
    pub fit: SupportedFit,
    /// Per session, identification and verification errors after the fit.
    pub per_session: Vec<(ErrorStats, Option<ErrorStats>)>,
    /// The verification of every session pooled.
    pub pooled: Option<ErrorStats>,
}

impl SessionCalibration {
    /// The identification result.
    pub fn gn(&self) -> &GnResult {
        &self.fit.gn
    }

    /// The report, sessions named by `names` (their files).
    pub fn report(&self, names: &[String]) -> SessionsReport {
        let params = &self.stack.model.params.params;
        let gn = &self.fit.gn;
        let sigma = self.fit.sigma;
        SessionsReport {
            version: env!("CARGO_PKG_VERSION").to_string(),
            robot: self.stack.model.polygon.name.clone(),
            rank: gn.rank,
            sigma_hat_mm: sigma * crate::model::params::TCP_SCALE * 1e3,
            sessions: self
                .per_session
                .iter()
                .enumerate()
                .map(|(s, (i, v))| {
                    let (m, ps) = self.stack.session(s, &gn.p);
                    SessionEntry {
                        data: names.get(s).cloned().unwrap_or_default(),
                        identification: *i,
                        verification: *v,
                        base_frame: BaseFrame::of(&m.robot_frame(&ps)),
                    }
                })
                .collect(),
            pooled_verification: self.pooled,
            parameters: params
                .iter()
                .enumerate()
                .filter(|(i, q)| {
                    q.registration || self.fit.free.contains(i) || gn.p[*i] != q.nominal
                })
                .map(|(i, q)| SessionParameter {
                    name: q.name.clone(),
                    nominal: q.nominal,
                    value: gn.p[i],
                    std: gn.std_of(i, sigma, q.scale),
                    identified: gn.identified.contains(&i),
                })
                .collect(),
            unidentifiable: gn
                .unidentifiable
                .iter()
                .map(|&i| params[i].name.clone())
                .collect(),
            not_significant: self
                .fit
                .not_significant
                .iter()
                .map(|&i| params[i].name.clone())
                .collect(),
        }
    }
}

/// One session in a [`SessionsReport`].
#[derive(Debug, Clone, Serialize)]
pub struct SessionEntry {
    /// Its data file.
    pub data: String,
    /// Identification errors after the pooled fit (mm).
    pub identification: ErrorStats,
    /// Verification errors (mm), if the session has verification poses.
    pub verification: Option<ErrorStats>,
    /// Its measuring frame (the robot frame in the instrument's frame).
    pub base_frame: BaseFrame,
}

/// One parameter of a several-session calibration.
#[derive(Debug, Clone, Serialize)]
pub struct SessionParameter {
    /// Name (`s2.base.x`: session 2's copy).
    pub name: String,
    /// Nominal value (SI).
    pub nominal: f64,
    /// Identified value.
    pub value: f64,
    /// Standard deviation, if identified.
    pub std: Option<f64>,
    /// Whether identified.
    pub identified: bool,
}

/// `report.json` of `bench calibrate` with several `--data` files.
#[derive(Debug, Clone, Serialize)]
pub struct SessionsReport {
    /// calbench version.
    pub version: String,
    /// Robot name.
    pub robot: String,
    /// Pseudo-rank of the pooled fit.
    pub rank: usize,
    /// Noise per coordinate of the pooled fit (mm).
    pub sigma_hat_mm: f64,
    /// Per session.
    pub sessions: Vec<SessionEntry>,
    /// Every session's verification poses pooled (mm).
    pub pooled_verification: Option<ErrorStats>,
    /// The robot's and the sessions' parameters.
    pub parameters: Vec<SessionParameter>,
    /// Parameters the rank analysis found dependent.
    pub unidentifiable: Vec<String>,
    /// Parameters dropped as not significant.
    pub not_significant: Vec<String>,
}

/// Identifies `groups` on every session's identification poses at once
/// (module docs) and verifies each session on its verification poses.
pub fn calibrate_sessions(
    model: &KinematicModel,
    sessions: &[Session],
    own_points: bool,
    own_offsets: bool,
    groups: GroupSet,
    gn: &GnOptions,
    sig: &Significance,
) -> Result<SessionCalibration> {
    if sessions.is_empty() {
        return Err(Error::Identification("no session".into()));
    }
    let mut stack = SessionModel::new(model, sessions.len(), own_points, own_offsets);
    let p0 = stack.register(sessions, gn)?;
    let obs: Vec<&[Observation]> = sessions.iter().map(|s| s.ident.as_slice()).collect();
    let pb = SessionProblem::new(&stack, obs);
    let reg = stack.model.params.registration();
    let before = identify(&pb, &p0, &reg, gn)?;
    let free = stack.model.params.selected(groups);
    let fit = fit_supported(&pb, &before.p, &free, &stack.model.params.params, gn, sig)?;
    let mut per_session = Vec::new();
    let mut pooled_norms = Vec::new();
    let mut pooled_poses = 0;
    for (s, sess) in sessions.iter().enumerate() {
        let (m, ps) = stack.session(s, &fit.gn.p);
        let ni = CalibrationProblem::new(m, &sess.ident).norms(&ps);
        let v = (!sess.verif.is_empty()).then(|| {
            let nv = CalibrationProblem::new(m, &sess.verif).norms(&ps);
            pooled_norms.extend_from_slice(&nv);
            pooled_poses += sess.verif.len();
            ErrorStats::from_norms_m(&nv, sess.verif.len())
        });
        per_session.push((ErrorStats::from_norms_m(&ni, sess.ident.len()), v));
    }
    let pooled = (pooled_poses > 0).then(|| ErrorStats::from_norms_m(&pooled_norms, pooled_poses));
    Ok(SessionCalibration {
        stack,
        before: before.p,
        fit,
        per_session,
        pooled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::solve::problem::residuals;
    use crate::model::params::Group;
    use crate::model::robot_toml::parse_toml;
    use crate::test_support::SIX_R;
    use nalgebra::Point3;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Poses of a 6R arm with known geometry errors, measured in session
    /// frames `frame` (and, with `shift`, a point moved by `shift`),
    /// Gaussian-like noise `noise` (m per coordinate).
    fn measure(
        model: &KinematicModel,
        truth: &[f64],
        frame: Frame,
        shift: [f64; 3],
        n: usize,
        noise: f64,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Observation> {
        let mut m = model.clone();
        m.chain.base_pre = frame;
        let mut t = truth.to_vec();
        for tool in &m.chain.tools {
            for a in 0..3 {
                t[tool.params[a]] += shift[a];
            }
        }
        (0..n)
            .map(|i| {
                let q: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
                let mut o = Observation {
                    q,
                    points: vec![Some(Point3::origin()); m.chain.tools.len()],
                    line: i + 2,
                    approach: Vec::new(),
                };
                let mut r = Vec::new();
                residuals(&m, &t, std::slice::from_ref(&o), &mut r);
                o.points = r
                    .chunks_exact(3)
                    .map(|c| {
                        let mut e = || noise * 3f64.sqrt() * rng.random_range(-1.0..1.0);
                        Some(Point3::new(c[0] + e(), c[1] + e(), c[2] + e()))
                    })
                    .collect();
                o
            })
            .collect()
    }

    fn truth(model: &KinematicModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let mut t = model.params.nominal();
        for (v, q) in t.iter_mut().zip(&model.params.params) {
            if q.group == Group::Kinematic && !q.registration {
                *v += q.scale * rng.random_range(-2000.0..2000.0);
            }
        }
        t
    }

    /// Three sessions, the instrument set up anew each time (and, in the
    /// second case, the marker re-mounted 5 mm away): noise-free, the shared
    /// geometry and every session's frame are recovered exactly; with
    /// 20 µm noise, 3 × 12 poses pooled verify session 1 better than its
    /// own 12 poses alone (by 20 % at least with the point shared).
    #[test]
    fn shared_parameters_with_per_session_registration() {
        let model = KinematicModel::new(parse_toml(SIX_R, "t.toml").unwrap(), "t.toml").unwrap();
        let frames = [
            Frame::from_xyz_rpy([2.0, 0.5, 0.1], [0.01, -0.02, 0.3]),
            Frame::from_xyz_rpy([-1.5, 2.2, -0.3], [-0.02, 0.03, 2.1]),
            Frame::from_xyz_rpy([0.4, -2.8, 0.2], [0.03, 0.01, -1.2]),
        ];
        let gn = GnOptions::default();
        let sig = Significance {
            k: 0.0,
            ..Significance::default()
        };
        for own_points in [false, true] {
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let t = truth(&model, &mut rng);
            let shift = |s: usize| {
                if own_points && s == 1 {
                    [0.005, -0.003, 0.002]
                } else {
                    [0.0; 3]
                }
            };
            let sessions = |noise: f64, n: usize, rng: &mut ChaCha8Rng| -> Vec<Session> {
                frames
                    .iter()
                    .enumerate()
                    .map(|(s, f)| Session {
                        ident: measure(&model, &t, *f, shift(s), n, noise, rng),
                        verif: measure(&model, &t, *f, shift(s), 30, noise, rng),
                    })
                    .collect()
            };
            let exact = sessions(0.0, 12, &mut rng);
            let c = calibrate_sessions(
                &model,
                &exact,
                own_points,
                false,
                GroupSet::KINEMATIC,
                &gn,
                &sig,
            )
            .unwrap();
            let pooled = c.pooled.unwrap();
            assert!(pooled.max_mm < 1e-6, "noise-free: {pooled:?}");
            let noisy = sessions(2e-5, 12, &mut rng);
            let c = calibrate_sessions(
                &model,
                &noisy,
                own_points,
                false,
                GroupSet::KINEMATIC,
                &gn,
                &sig,
            )
            .unwrap();
            let pooled = c.pooled.unwrap().rms_mm;
            let one = calibrate_sessions(
                &model,
                &noisy[..1],
                own_points,
                false,
                GroupSet::KINEMATIC,
                &gn,
                &sig,
            )
            .unwrap();
            let alone = one.per_session[0].1.unwrap().rms_mm;
            let pooled_first = c.per_session[0].1.unwrap().rms_mm;
            // Measured: 0.82 × alone with every session's own point (three
            // more registrations to pay for), less with the point shared.
            let bound = if own_points { 1.0 } else { 0.8 };
            assert!(
                pooled_first < bound * alone,
                "own points {own_points}: session 1 verifies at {pooled_first} mm pooled, {alone} mm alone"
            );
            assert!(pooled < alone, "{pooled} vs {alone}");
            eprintln!(
                "own points {own_points}: session 1 verifies at {pooled_first:.4} mm pooled, {alone:.4} mm alone; all sessions pooled {pooled:.4} mm"
            );
        }
    }

    /// Joint 3 re-homed between sessions 1 and 2 (+0.05°): with per-session
    /// offsets the fit finds it on session 2's copy within 3σ and verifies
    /// at the noise; with shared offsets it cannot, and verifies worse.
    #[test]
    fn a_joint_re_homed_between_sessions_is_found_on_its_copy() {
        let model = KinematicModel::new(parse_toml(SIX_R, "t.toml").unwrap(), "t.toml").unwrap();
        let frames = [
            Frame::from_xyz_rpy([2.0, 0.5, 0.1], [0.01, -0.02, 0.3]),
            Frame::from_xyz_rpy([-1.5, 2.2, -0.3], [-0.02, 0.03, 2.1]),
        ];
        let gn = GnOptions::default();
        let sig = Significance {
            k: 0.0,
            ..Significance::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let t = truth(&model, &mut rng);
        let j3 = model.offset_parameter(2).unwrap();
        let step = 0.05f64.to_radians();
        let sessions: Vec<Session> = frames
            .iter()
            .enumerate()
            .map(|(s, f)| {
                let mut ts = t.clone();
                if s == 1 {
                    ts[j3] += step;
                }
                Session {
                    ident: measure(&model, &ts, *f, [0.0; 3], 40, 2e-5, &mut rng),
                    verif: measure(&model, &ts, *f, [0.0; 3], 30, 2e-5, &mut rng),
                }
            })
            .collect();
        let own = calibrate_sessions(
            &model,
            &sessions,
            false,
            true,
            GroupSet::KINEMATIC,
            &gn,
            &sig,
        )
        .unwrap();
        let shared = calibrate_sessions(
            &model,
            &sessions,
            false,
            false,
            GroupSet::KINEMATIC,
            &gn,
            &sig,
        )
        .unwrap();
        let params = &own.stack.model.params;
        let copy = params.index_of("s2.j3.theta").expect("the copy");
        let gn_own = own.gn();
        let found = gn_own.p[copy] - gn_own.p[j3];
        let sd = gn_own.std_of(copy, own.fit.sigma, params.params[copy].scale);
        assert!(gn_own.identified.contains(&copy));
        assert!(
            (found - step).abs() < 3.0 * sd.unwrap_or(0.0) + 1e-9,
            "found {}° ± {:?}, want 0.05°",
            found.to_degrees(),
            sd.map(f64::to_degrees)
        );
        let (a, b) = (own.pooled.unwrap().rms_mm, shared.pooled.unwrap().rms_mm);
        assert!(a < 0.05 && b > 2.0 * a, "own offsets {a} mm, shared {b} mm");
        eprintln!(
            "own offsets {a:.4} mm, shared {b:.4} mm, found {:.4}°",
            found.to_degrees()
        );
    }
}
