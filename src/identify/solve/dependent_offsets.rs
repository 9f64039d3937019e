//! Which joint zero offsets a re-registration absorbs exactly, decided from
//! the structure of the chain, not from a numerical rank (`bench verify`'s
//! drift test; the exactly dependent parameters `calibrate` reports).
//!
//! In the product of exponentials `T(q) = B e^{ξ_1 q_1} ⋯ e^{ξ_n q_n} M`
//! (`ξ_i` the joints' twists at the zero position, `B` the base frame, `M`
//! the flange, the measured points free in it), an offset `δ` of joint `j`
//! is the factor `e^{ξ_j δ}` beside `e^{ξ_j q_j}`. It moves to the base
//! past every proximal factor that commutes with it — Lie bracket
//! `[ξ_i, ξ] = (ω_i × ω, ω_i × v − ω × v_i) = 0`: coaxial rotations, a
//! rotation and a translation along its axis, two translations — and past
//! a joint that does not move in the data (a constant factor `e^{ξ_i c}`,
//! which turns `ξ` into `Ad_{e^{ξ_i c}} ξ`). Reaching the base, it is a
//! constant change of `B`: the registration takes it whatever the data, so
//! the offset cannot be tested there. The same to the right: past the
//! distal factors to `M`, a constant rigid motion of the measured points.
//! A first joint is always absorbed by the base; a last joint always by
//! the points. (TIAGo's arm_1 after the torso's lift along the same
//! vertical: the rank called it identifiable, with a "drift" of 82° and
//! t = 4.9 on a pair of real sessions.)
//!
//! Twists commute here when `|ω_i × ω| ≤ ANGLE` (2°) and the translational
//! part `≤ LENGTH` (5 mm): the structure is the design's, and a calibration
//! tilts axes that the design makes parallel by far less than designs tilt
//! axes that are not (TIAGo's calibrated arm_1 is 0.9° off the torso's
//! lift, which leaves its offset a standard deviation of 4.4° on 62 poses:
//! what the rank calls testable is the near-dependence, not a test).

use crate::identify::solve::problem::Observation;
use crate::model::KinematicModel;
use crate::model::polygon::JointKind;
use nalgebra::{Rotation3, Unit, Vector3};

/// Largest direction mismatch (rad) of two axes taken as parallel.
pub const ANGLE: f64 = 0.035;

/// Largest distance (m) between two axes taken as coaxial.
pub const LENGTH: f64 = 5e-3;

/// A joint's value range in the data (rad, m) below which it does not move.
const STILL: f64 = 1e-9;

/// What a re-registration absorbs an offset into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AbsorbedBy {
    /// The base frame (every proximal joint commutes with it or stays).
    Base,
    /// The measured points (every distal joint commutes with it or stays).
    Points,
}

/// A twist `(ω, v)` at the zero position.
#[derive(Debug, Clone, Copy)]
struct Twist {
    w: Vector3<f64>,
    v: Vector3<f64>,
}

impl Twist {
    fn of(model: &KinematicModel, i: usize) -> Twist {
        let j = &model.polygon.joints[i];
        match j.kind {
            JointKind::Revolute => Twist {
                w: j.direction,
                v: -j.direction.cross(&j.point.coords),
            },
            JointKind::Prismatic => Twist {
                w: Vector3::zeros(),
                v: j.direction,
            },
        }
    }

    /// Whether `[self, o] = 0` within [`ANGLE`] and [`LENGTH`].
    fn commutes(&self, o: &Twist) -> bool {
        let rot = self.w.cross(&o.w);
        let trans = self.w.cross(&o.v) - o.w.cross(&self.v);
        // A translation's v is unitless (a direction): compare as an angle.
        let both_rot = self.w.norm() > 0.0 && o.w.norm() > 0.0;
        rot.norm() <= ANGLE && trans.norm() <= if both_rot { LENGTH } else { ANGLE }
    }

    /// `Ad_g self` for the rigid motion `g = e^{ξ_s c}` of the joint with
    /// twist `s` at value `c` (`x ↦ R x + t`): a rotation's axis moves with
    /// `g` (`ω' = R ω`, a point `p' = R p + t`), a translation turns (`v' = R v`).
    fn moved_by(&self, s: &Twist, c: f64) -> Twist {
        let (r, t) = if s.w.norm() > 0.0 {
            let r = Rotation3::from_axis_angle(&Unit::new_normalize(s.w), c);
            let p = s.w.cross(&s.v) / s.w.norm_squared();
            (r, p - r * p)
        } else {
            (Rotation3::identity(), s.v * c)
        };
        if self.w.norm() > 0.0 {
            let p = self.w.cross(&self.v) / self.w.norm_squared();
            let w = r * self.w;
            Twist {
                w,
                v: -w.cross(&(r * p + t)),
            }
        } else {
            Twist {
                w: self.w,
                v: r * self.v,
            }
        }
    }
}

/// Whether joint `j`'s zero offset is absorbed exactly by the
/// re-registration of the base frame and the measured points on `obs`
/// (motor values), and by which (module docs).
pub fn absorbed_offset(
    model: &KinematicModel,
    obs: &[Observation],
    j: usize,
) -> Option<AbsorbedBy> {
    let n = model.polygon.joints.len();
    if j >= n || obs.is_empty() {
        return None;
    }
    let qs: Vec<Vec<f64>> = obs
        .iter()
        .map(|o| model.nominal_joint_values(&o.q))
        .collect();
    let still = |i: usize| -> Option<f64> {
        let (lo, hi) = qs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
                (a.min(q[i]), b.max(q[i]))
            });
        (hi - lo <= STILL).then_some(lo)
    };
    let xj = Twist::of(model, j);
    // To the base: past joints j−1 … 1.
    let mut x = xj;
    let mut to_base = true;
    for i in (0..j).rev() {
        let s = Twist::of(model, i);
        match still(i) {
            Some(c) => x = x.moved_by(&s, c),
            None if s.commutes(&x) => {}
            None => {
                to_base = false;
                break;
            }
        }
    }
    if to_base {
        return Some(AbsorbedBy::Base);
    }
    // To the flange: past joints j+1 … n (Ad by the inverse, e^{−ξ c}).
    let mut x = xj;
    for i in j + 1..n {
        let s = Twist::of(model, i);
        match still(i) {
            Some(c) => x = x.moved_by(&s, -c),
            None if s.commutes(&x) => {}
            None => return None,
        }
    }
    Some(AbsorbedBy::Points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::solve::gauss_newton::GnOptions;
    use crate::model::robot_toml::parse_toml;
    use rand::RngExt;

    /// TIAGo's structure: a lift along z, then a rotation about z (its
    /// calibrated axis 0.9° off), a shoulder, an elbow and a wrist.
    const LIFT: &str = r#"
name = "lift"
[[joints]]
name = "lift"
type = "prismatic"
point = [0, 0, 0.8]
direction = [0, 0, 1]
[[joints]]
name = "turn"
type = "revolute"
point = [0.1, 0.0, 0.7]
direction = [0.0032, 0.0156, 0.99987]
[[joints]]
name = "shoulder"
type = "revolute"
point = [0.2, 0, 0.7]
direction = [0, 1, 0]
[[joints]]
name = "elbow"
type = "revolute"
point = [0.5, 0, 0.7]
direction = [0, 1, 0]
[[joints]]
name = "wrist"
type = "revolute"
point = [0.8, 0, 0.7]
direction = [1, 0, 0]
[[tool]]
name = "p"
point = [0.9, 0.05, 0.72]
"#;

    fn observations(model: &KinematicModel, still: &[usize], seed: u64) -> Vec<Observation> {
        let mut rng = crate::seeds::rng(seed, 0, "test.dependent_offsets");
        let p = model.params.nominal();
        (0..40)
            .map(|_| {
                let q: Vec<f64> = (0..model.chain.dof())
                    .map(|i| {
                        if still.contains(&i) {
                            0.2
                        } else if model.polygon.joints[i].kind == JointKind::Prismatic {
                            rng.random_range(0.0..0.3)
                        } else {
                            rng.random_range(-1.5..1.5)
                        }
                    })
                    .collect();
                let h = model.nominal_motor_values(&q).unwrap();
                let points = model
                    .points(&p, &h)
                    .into_iter()
                    .map(|x| {
                        Some(x + nalgebra::Vector3::from_fn(|_, _| rng.random_range(-1e-4..1e-4)))
                    })
                    .collect();
                Observation {
                    q: h,
                    points,
                    line: 0,
                    approach: Vec::new(),
                }
            })
            .collect()
    }

    #[test]
    fn offsets_absorbed_by_the_structure() {
        let model = KinematicModel::new(parse_toml(LIFT, "t.toml").unwrap(), "t.toml").unwrap();
        let obs = observations(&model, &[], 1);
        let got: Vec<Option<AbsorbedBy>> =
            (0..5).map(|j| absorbed_offset(&model, &obs, j)).collect();
        // The lift (first), the turn after a lift along its axis, the wrist
        // (last); not the shoulder and elbow.
        assert_eq!(
            got,
            [
                Some(AbsorbedBy::Base),
                Some(AbsorbedBy::Base),
                None,
                None,
                Some(AbsorbedBy::Points)
            ]
        );
        // With the turn held still the shoulder's axis, turned by it, still
        // does not commute with the moving lift; with the lift held too the
        // shoulder is the first moving joint: absorbed by the base through
        // the constant lift and turn. The elbow never is.
        let turn = observations(&model, &[1], 2);
        assert_eq!(absorbed_offset(&model, &turn, 2), None);
        let held = observations(&model, &[0, 1], 2);
        assert_eq!(absorbed_offset(&model, &held, 2), Some(AbsorbedBy::Base));
        assert_eq!(absorbed_offset(&model, &held, 3), None);
        // With the wrist held, the elbow's offset is a rigid motion of the
        // point (absorbed by the points), not the shoulder's.
        let wrist = observations(&model, &[4], 3);
        assert_eq!(absorbed_offset(&model, &wrist, 3), Some(AbsorbedBy::Points));
        assert_eq!(absorbed_offset(&model, &wrist, 2), None);
    }

    /// The drift test on data of that robot reports the turn's offset as
    /// absorbed by the base frame (its axis 0.9° off the lift's: on the
    /// real TIAGo the rank alone tested it, std 4.4°), the wrist's by the
    /// points; the shoulder stays testable.
    #[test]
    fn the_drift_test_names_the_absorbed_offsets() {
        let model = KinematicModel::new(parse_toml(LIFT, "t.toml").unwrap(), "t.toml").unwrap();
        let obs = observations(&model, &[], 4);
        let v = crate::identify::verify::verify(&model, None, &obs, "d.csv", &GnOptions::default())
            .unwrap();
        let by = |name: &str| {
            v.report
                .drift
                .iter()
                .find(|d| d.joint == name)
                .map(|d| (d.testable, d.absorbed_by.clone()))
                .unwrap()
        };
        assert_eq!(by("turn"), (false, Some("base.*".to_string())));
        assert_eq!(by("wrist"), (false, Some("tool.*".to_string())));
        assert_eq!(by("shoulder"), (true, None));
    }
}
