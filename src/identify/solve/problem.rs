//! The least-squares problem of identification: measured points at poses,
//! residuals `T(p, q) − M` and the (column-scaled) Jacobian (docs/DESIGN.md §3).

use crate::model::KinematicModel;
use crate::model::chain::PoseFrames;
use crate::model::params::TCP_SCALE;
use crate::model::polygon::JointKind;
use crate::model::statics::PoseLoads;
use crate::model::transform::Elementary;
use faer::Mat;
use nalgebra::{Point3, Vector3};
use std::sync::OnceLock;

/// One measured pose: joint values (SI) and the measured points (`None` where a
/// point was not measured), in the measuring frame (m).
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Joint values, rad or m, in the model's joint order.
    pub q: Vec<f64>,
    /// Measured position of every tool point, if measured.
    pub points: Vec<Option<Point3<f64>>>,
    /// Line of the pose in its source file (for messages), 0 if none.
    pub line: usize,
    /// Per joint, the sign of its last move before this pose (−1, 0 where
    /// unknown, +1), for the approach-direction terms; empty: all unknown.
    pub approach: Vec<f64>,
}

impl Observation {
    /// Number of measured points.
    pub fn measured(&self) -> usize {
        self.points.iter().filter(|p| p.is_some()).count()
    }
}

/// Number of residuals (3 per measured point) of a set of observations.
pub fn residual_count(obs: &[Observation]) -> usize {
    obs.iter().map(|o| 3 * o.measured()).sum()
}

/// Predicted minus measured position of every measured point, stacked
/// (x, y, z per point, poses in order), in metres.
pub fn residuals(model: &KinematicModel, p: &[f64], obs: &[Observation], out: &mut Vec<f64>) {
    CalibrationProblem::new(model, obs).residuals_m(p, out);
}

/// Error norms `‖T(p, q) − M‖` of every measured point (m).
pub fn error_norms(model: &KinematicModel, p: &[f64], obs: &[Observation]) -> Vec<f64> {
    CalibrationProblem::new(model, obs).norms(p)
}

/// The identification problem: a model, its observations, and the static
/// loads of every pose (computed once, from the nominal model, the first
/// time a prediction depends on them).
pub struct CalibrationProblem<'a> {
    /// The calibration model.
    pub model: &'a KinematicModel,
    /// The measured poses (joint columns are motor encoder values `h`).
    pub obs: &'a [Observation],
    loads: OnceLock<Vec<PoseLoads>>,
    /// The loads of a pose where no load term is active: zero joint loads
    /// and backlash signs, no beams.
    no_loads: PoseLoads,
    var_elements: Vec<usize>,
}

impl<'a> CalibrationProblem<'a> {
    /// Sets up the problem (the loads are computed on first use).
    pub fn new(model: &'a KinematicModel, obs: &'a [Observation]) -> Self {
        let n = model.chain.dof();
        let var_elements = (0..model.chain.dof())
            .map(|j| {
                model
                    .chain
                    .elements
                    .iter()
                    .position(|e| e.joint == Some(j))
                    .unwrap_or(0)
            })
            .collect();
        CalibrationProblem {
            model,
            obs,
            loads: OnceLock::new(),
            no_loads: PoseLoads {
                joint: vec![0.0; n],
                sign: vec![0.0; n],
                beams: Vec::new(),
            },
            var_elements,
        }
    }

    /// Static loads per pose, from the nominal model (computed on the first
    /// call).
    pub fn loads(&self) -> &[PoseLoads] {
        self.loads.get_or_init(|| {
            let nominal = self.model.params.nominal();
            self.obs
                .iter()
                .map(|o| self.model.loads_at(&nominal, &o.q))
                .collect()
        })
    }

    /// The loads a prediction at `p` with free columns `cols` depends on:
    /// `None` when every joint compliance, backlash and beam compliance is
    /// zero and fixed, so that every load term is `0 · load` (the loads of
    /// a pose are then zero: the same prediction, without the
    /// statics of every pose).
    fn active_loads(&self, p: &[f64], cols: &[usize]) -> Option<&[PoseLoads]> {
        let used = |i: usize| p[i] != 0.0 || cols.contains(&i);
        let active = self.model.beams_active(p, cols)
            || self
                .model
                .gear
                .joints
                .iter()
                .any(|g| used(g.compliance) || used(g.backlash));
        active.then(|| self.loads())
    }

    /// The loads of pose `k`: `loads[k]`, or zero loads.
    fn pose_loads<'s>(&'s self, loads: Option<&'s [PoseLoads]>, k: usize) -> &'s PoseLoads {
        loads.map_or(&self.no_loads, |l| &l[k])
    }

    /// Error norms `‖T(p, h) − M‖` of every measured point (m).
    pub fn norms(&self, p: &[f64]) -> Vec<f64> {
        let mut r = Vec::new();
        self.residuals_m(p, &mut r);
        r.chunks_exact(3)
            .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
            .collect()
    }

    /// Predicted minus measured positions (m).
    pub fn residuals_m(&self, p: &[f64], out: &mut Vec<f64>) {
        out.clear();
        let model = self.model;
        let beams_on = self.model.beams_active(p, &[]);
        let prep = model.chain.prepare(p, beams_on);
        let tools: Vec<Point3<f64>> = model
            .chain
            .tools
            .iter()
            .map(|t| Point3::new(p[t.params[0]], p[t.params[1]], p[t.params[2]]))
            .collect();
        let mut q = vec![0.0; model.chain.dof()];
        let mut bv = Vec::new();
        let loads = self.active_loads(p, &[]);
        for (k, o) in self.obs.iter().enumerate() {
            let l = self.pose_loads(loads, k);
            model
                .gear
                .joint_values(p, &o.q, &l.joint, &l.sign, &o.approach, &mut q, None);
            if beams_on {
                self.model.beam_values(p, l, &mut bv);
            }
            let f = prep.flange(&q, &bv);
            for (m, t) in o.points.iter().zip(&tools) {
                if let Some(m) = m {
                    let x = f.transform_point(t);
                    out.extend_from_slice(&[x.x - m.x, x.y - m.y, x.z - m.z]);
                }
            }
        }
    }

    /// Residuals (in units of [`TCP_SCALE`], i.e. µm) and the scaled Jacobian
    /// `J_s = J · diag(scale) / TCP_SCALE` for the parameters `cols`, so that a
    /// unit step in column `j` changes parameter `cols[j]` by its scale.
    /// Chain rule: kinematic parameters through the elementary transforms, gear
    /// parameters through `∂P/∂q_i · ∂q_i/∂p`, beam compliances through the
    /// beam's six differential sub-elements.
    pub fn scaled_jacobian(
        &self,
        p: &[f64],
        cols: &[usize],
        jac: &mut Mat<f64>,
        res: &mut Vec<f64>,
    ) {
        let model = self.model;
        let rows = residual_count(self.obs);
        if jac.nrows() != rows || jac.ncols() != cols.len() {
            *jac = Mat::zeros(rows, cols.len());
        } else {
            jac.fill(0.0);
        }
        res.clear();
        let scale: Vec<f64> = cols
            .iter()
            .map(|&c| model.params.params[c].scale / TCP_SCALE)
            .collect();
        let mut colmap = vec![None; model.params.len()];
        for (j, &c) in cols.iter().enumerate() {
            colmap[c] = Some(j);
        }
        let elems: Vec<(usize, usize, bool)> = model
            .chain
            .elements
            .iter()
            .enumerate()
            .filter_map(|(i, e)| {
                colmap[e.param].map(|c| (i, c, matches!(e.kind, Elementary::Rot(_))))
            })
            .collect();
        let tools: Vec<(Point3<f64>, [Option<usize>; 3])> = model
            .chain
            .tools
            .iter()
            .map(|t| {
                (
                    Point3::new(p[t.params[0]], p[t.params[1]], p[t.params[2]]),
                    t.params.map(|i| colmap[i]),
                )
            })
            .collect();
        let gear_cols = model.gear.any_parameter(|i| colmap[i].is_some());
        let beam_cols: Vec<(usize, Option<usize>, Option<usize>)> = model
            .beam_params
            .iter()
            .enumerate()
            .map(|(b, &(kxy, kz))| (b, colmap[kxy], kz.and_then(|k| colmap[k])))
            .filter(|(_, a, b)| a.is_some() || b.is_some())
            .collect();
        let beams_on = self.model.beams_active(p, cols);
        let mut pf = PoseFrames::default();
        let prep = model.chain.prepare(p, beams_on);
        let mut q = vec![0.0; model.chain.dof()];
        let mut dq: Vec<Vec<(usize, f64)>> = Vec::new();
        let mut bv = Vec::new();
        let mut row = 0;
        let loads = self.active_loads(p, cols);
        for (k, o) in self.obs.iter().enumerate() {
            let l = self.pose_loads(loads, k);
            model.gear.joint_values(
                p,
                &o.q,
                &l.joint,
                &l.sign,
                &o.approach,
                &mut q,
                gear_cols.then_some(&mut dq),
            );
            if beams_on {
                self.model.beam_values(p, l, &mut bv);
            }
            prep.frames_into(&q, &bv, &mut pf);
            for (m, (t, tcols)) in o.points.iter().zip(&tools) {
                let Some(m) = m else { continue };
                let x = pf.flange.transform_point(t);
                let mut add = |c: usize, d: Vector3<f64>| {
                    let col = jac.col_as_slice_mut(c);
                    col[row] += d.x * scale[c];
                    col[row + 1] += d.y * scale[c];
                    col[row + 2] += d.z * scale[c];
                };
                for &(i, c, rot) in &elems {
                    let ef = &pf.elements[i];
                    add(
                        c,
                        if rot {
                            ef.axis.cross(&(x - ef.origin))
                        } else {
                            ef.axis
                        },
                    );
                }
                for (a, tc) in tcols.iter().enumerate() {
                    if let Some(c) = *tc {
                        add(c, pf.flange.rot.column(a).into_owned());
                    }
                }
                if gear_cols {
                    for (j, d) in dq.iter().enumerate() {
                        let ef = &pf.elements[self.var_elements[j]];
                        let dpdq = match model.chain.joints[j].kind {
                            JointKind::Revolute => ef.axis.cross(&(x - ef.origin)),
                            JointKind::Prismatic => ef.axis,
                        };
                        for &(pi, v) in d {
                            if let Some(c) = colmap[pi] {
                                add(c, dpdq * v);
                            }
                        }
                    }
                }
                for &(b, cxy, cz) in &beam_cols {
                    let sub = &pf.beam_elements[b];
                    let dsub = |c: usize| {
                        let ef = &sub[c];
                        if c < 3 {
                            ef.axis
                        } else {
                            ef.axis.cross(&(x - ef.origin))
                        }
                    };
                    let (bend, tors) = &l.beams[b];
                    if let Some(c) = cxy {
                        let mut d = Vector3::zeros();
                        for (k, b) in bend.iter().enumerate().take(5) {
                            d += dsub(k) * *b;
                        }
                        add(c, d);
                    }
                    if let Some(c) = cz {
                        add(c, dsub(5) * tors[5]);
                    }
                }
                res.extend_from_slice(&[
                    (x.x - m.x) / TCP_SCALE,
                    (x.y - m.y) / TCP_SCALE,
                    (x.z - m.z) / TCP_SCALE,
                ]);
                row += 3;
            }
        }
    }
}

impl crate::identify::solve::gauss_newton::LeastSquares for CalibrationProblem<'_> {
    fn rows(&self) -> usize {
        residual_count(self.obs)
    }
    fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
        self.residuals_m(p, out);
        for v in out.iter_mut() {
            *v /= TCP_SCALE;
        }
    }
    fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
        self.scaled_jacobian(p, cols, jac, res);
    }
    fn scales(&self) -> Vec<f64> {
        self.model.params.scales()
    }
    fn taken_first(&self, param: usize) -> bool {
        self.model.params.params[param].registration
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot_toml::parse_toml;
    use crate::model::transform::Frame;
    use crate::test_support::{MIXED, RRP, SCARA, SIX_R};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Analytic Jacobian against central finite differences, every parameter
    /// (base, every joint form, structural offsets, tool points), seeded random
    /// poses and parameters; relative error ≤ 1e-6 per column.
    #[test]
    fn jacobian_matches_central_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        for text in [SIX_R, MIXED, SCARA, RRP] {
            let mut model = KinematicModel::from_polygon(parse_toml(text, "t.toml").unwrap());
            model.chain.base_pre = Frame::from_xyz_rpy([2.6, 0.4, -0.2], [0.05, -0.1, 0.61]);
            let mut p = model.params.nominal();
            for v in p.iter_mut() {
                *v += rng.random_range(-0.02..0.02);
            }
            let ntool = model.chain.tools.len();
            let obs: Vec<Observation> = (0..8)
                .map(|i| Observation {
                    q: (0..model.chain.dof())
                        .map(|_| rng.random_range(-2.5..2.5))
                        .collect(),
                    points: (0..ntool)
                        .map(|k| {
                            if (i + k) % 3 == 2 {
                                None
                            } else {
                                Some(Point3::new(1.0, 0.5, 0.2))
                            }
                        })
                        .collect(),
                    line: 0,
                    approach: Vec::new(),
                })
                .collect();
            let all: Vec<usize> = (0..model.params.len()).collect();
            let mut jac = Mat::zeros(0, 0);
            let mut res = Vec::new();
            CalibrationProblem::new(&model, &obs).scaled_jacobian(&p, &all, &mut jac, &mut res);
            let mut r0 = Vec::new();
            residuals(&model, &p, &obs, &mut r0);
            for (c, &i) in all.iter().enumerate() {
                let h = 1e-6;
                let mut pp = p.clone();
                pp[i] += h;
                let mut rp = Vec::new();
                residuals(&model, &pp, &obs, &mut rp);
                pp[i] -= 2.0 * h;
                let mut rm = Vec::new();
                residuals(&model, &pp, &obs, &mut rm);
                let s = model.params.params[i].scale / TCP_SCALE;
                let mut num = 0.0;
                let mut den = 0.0;
                for r in 0..rp.len() {
                    let fd = (rp[r] - rm[r]) / (2.0 * h) * s;
                    num += (jac[(r, c)] - fd).powi(2);
                    den += fd * fd;
                }
                let rel = (num / den.max(1e-300)).sqrt();
                assert!(
                    rel <= 1e-6,
                    "{}: {}: relative error {rel:e}",
                    text.lines().nth(1).unwrap_or(""),
                    model.params.params[i].name
                );
            }
            // Residuals in µm agree with the metre residuals (checked below).
            for (a, b) in res.iter().zip(&r0) {
                assert!((a * TCP_SCALE - b).abs() < 1e-15);
            }
        }
    }

    /// `n` poses with random joint values in ±2.5 and every point measured
    /// (at a fixed place: the Jacobian tests do not need a real measurement),
    /// visited in order (approach directions from the sequence).
    fn random_poses(model: &KinematicModel, rng: &mut ChaCha8Rng, n: usize) -> Vec<Observation> {
        let mut obs: Vec<Observation> = (0..n)
            .map(|_| Observation {
                q: (0..model.chain.dof())
                    .map(|_| rng.random_range(-2.5..2.5))
                    .collect(),
                points: vec![Some(Point3::new(1.0, 0.5, 0.2)); model.chain.tools.len()],
                line: 0,
                approach: Vec::new(),
            })
            .collect();
        let dirs = crate::model::approach::sequence_signs(obs.iter().map(|o| o.q.as_slice()));
        for (o, d) in obs.iter_mut().zip(dirs) {
            o.approach = d;
        }
        obs
    }

    /// The loads are computed only when a load term is active, and skipping
    /// them changes nothing: on models with masses, every compliance and
    /// backlash zero, the kinematic Jacobian and the
    /// residuals are the same bits as the columns and residuals of a
    /// Jacobian that has a compliance free (which uses the loads).
    #[test]
    fn loads_are_computed_only_when_a_load_term_is_active() {
        use crate::model::params::{Group, GroupSet};
        use crate::test_support::{scara_masses, six_r_masses};
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for text in [six_r_masses(), scara_masses()] {
            let model =
                KinematicModel::new(parse_toml(&text, "t.toml").unwrap(), "t.toml").unwrap();
            // No load term: compliances and backlash zero (their nominal
            // values may not be).
            let mut p = model.params.nominal();
            for (v, q) in p.iter_mut().zip(&model.params.params) {
                if matches!(
                    q.group,
                    Group::JointElasticity | Group::Backlash | Group::LinkElasticity
                ) {
                    *v = 0.0;
                }
            }
            let obs = random_poses(&model, &mut rng, 6);
            let kin = model.params.selected(GroupSet::KINEMATIC);
            let pb = CalibrationProblem::new(&model, &obs);
            let (mut jk, mut rk) = (Mat::zeros(0, 0), Vec::new());
            pb.scaled_jacobian(&p, &kin, &mut jk, &mut rk);
            let mut rm = Vec::new();
            pb.residuals_m(&p, &mut rm);
            assert!(
                pb.loads.get().is_none(),
                "loads computed for a kinematic fit"
            );
            let compliance = (0..model.params.len())
                .find(|&i| model.params.params[i].group == Group::JointElasticity)
                .unwrap();
            let mut with: Vec<usize> = kin.clone();
            with.push(compliance);
            let (mut jw, mut rw) = (Mat::zeros(0, 0), Vec::new());
            pb.scaled_jacobian(&p, &with, &mut jw, &mut rw);
            assert!(pb.loads.get().is_some());
            assert!(pb.loads().iter().any(|l| l.joint.iter().any(|t| *t != 0.0)));
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&rk), bits(&rw));
            for c in 0..kin.len() {
                assert_eq!(bits(jk.col_as_slice(c)), bits(jw.col_as_slice(c)));
            }
            // Non-zero compliances make the loads matter even when fixed.
            let mut pc = p.clone();
            for (v, q) in pc.iter_mut().zip(&model.params.params) {
                if q.group == Group::JointElasticity {
                    *v = 1e-6;
                }
            }
            let mut rc = Vec::new();
            CalibrationProblem::new(&model, &obs).residuals_m(&pc, &mut rc);
            assert!(rc.iter().zip(&rm).any(|(a, b)| a != b));
        }
    }

    /// Every group (kinematic, transmission and coupling, eccentricity, joint
    /// elasticity, backlash, link elasticity, approach direction) against
    /// central differences with
    /// a step of 10 scale units, on a 6R arm with a coupled wrist and a SCARA
    /// with a coupled screw axis; relative error ≤ 1e-6 per column.
    #[test]
    fn full_model_jacobian_matches_central_differences() {
        use crate::model::params::Group;
        use crate::test_support::{scara_masses, six_r_masses};
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        for text in [six_r_masses(), scara_masses()] {
            let mut model =
                KinematicModel::new(parse_toml(&text, "t.toml").unwrap(), "t.toml").unwrap();
            model.chain.base_pre = Frame::from_xyz_rpy([2.6, 0.4, -0.2], [0.05, -0.1, 0.61]);
            let mut p = model.params.nominal();
            // The approach terms draw from their own stream, so the other
            // parameters keep the values this test had before them.
            let mut rng_approach = ChaCha8Rng::seed_from_u64(78);
            for (v, q) in p.iter_mut().zip(&model.params.params) {
                *v += match q.group {
                    Group::Kinematic | Group::Structural => rng.random_range(-0.02..0.02),
                    Group::Approach => q.scale * rng_approach.random_range(200.0..1000.0),
                    _ => {
                        q.scale
                            * rng.random_range(200.0..1000.0)
                            * if rng.random_bool(0.5) { 1.0 } else { -1.0 }
                    }
                };
            }
            let obs = random_poses(&model, &mut rng, 8);
            let pb = CalibrationProblem::new(&model, &obs);
            let all: Vec<usize> = (0..model.params.len()).collect();
            let mut jac = Mat::zeros(0, 0);
            let mut res = Vec::new();
            pb.scaled_jacobian(&p, &all, &mut jac, &mut res);
            let mut seen = std::collections::HashSet::new();
            for (c, &i) in all.iter().enumerate() {
                let s = model.params.params[i].scale;
                let h = if matches!(
                    model.params.params[i].group,
                    Group::Kinematic | Group::Structural
                ) {
                    1e-6
                } else {
                    10.0 * s
                };
                let (mut rp, mut rm) = (Vec::new(), Vec::new());
                let mut pp = p.clone();
                pp[i] += h;
                pb.residuals_m(&pp, &mut rp);
                pp[i] -= 2.0 * h;
                pb.residuals_m(&pp, &mut rm);
                let (mut num, mut den, mut an) = (0.0, 0.0, 0.0);
                for r in 0..rp.len() {
                    let fd = (rp[r] - rm[r]) / (2.0 * h) * s / TCP_SCALE;
                    num += (jac[(r, c)] - fd).powi(2);
                    den += fd * fd;
                    an += jac[(r, c)].powi(2);
                }
                let name = &model.params.params[i].name;
                if den == 0.0 {
                    assert!(
                        an < 1e-20,
                        "{name}: analytic column non-zero where the model does not move"
                    );
                    continue;
                }
                let rel = (num / den).sqrt();
                assert!(rel <= 1e-6, "{name}: relative error {rel:e}");
                seen.insert(model.params.params[i].group);
            }
            for g in [
                Group::Kinematic,
                Group::Transmission,
                Group::Eccentricity,
                Group::JointElasticity,
                Group::Backlash,
                Group::LinkElasticity,
                Group::Approach,
            ] {
                assert!(seen.contains(&g), "{g:?} has a checked, non-zero column");
            }
        }
    }

    /// The prediction (`KinematicModel::points`) is the identification's residual against a point at
    /// the origin, to the bit, for the full six-axis model.
    #[test]
    fn points_are_the_residual_model() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/six_axis.toml");
        let model = KinematicModel::from_polygon(
            crate::model::robot_toml::load_robot(&path, None, None).unwrap(),
        );
        let mut p = model.params.nominal();
        for (i, v) in p.iter_mut().enumerate() {
            *v += 1e-4 * ((i as f64) * 0.7).sin();
        }
        let h = [0.3, -0.8, 0.6, 0.2, -0.4, 1.1];
        let x = model.points(&p, &h);
        let obs = [Observation {
            q: h.to_vec(),
            points: vec![Some(nalgebra::Point3::origin()); x.len()],
            line: 0,
            approach: Vec::new(),
        }];
        let mut r = Vec::new();
        residuals(&model, &p, &obs, &mut r);
        for (k, x) in x.iter().enumerate() {
            assert_eq!([x.x, x.y, x.z], [r[3 * k], r[3 * k + 1], r[3 * k + 2]]);
        }
    }
}
