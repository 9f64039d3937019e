//! Off-line compensation (docs/DESIGN.md §6, the paper's §4.3). The controller knows
//! only its nominal model `f_st` (the rigid nominal chain and the nominal gear
//! matrix) and its inverse. For a target position `X_t` of a measured point:
//! solve the calibrated model for motor values `h*` with `T(p*, h*) = X_t`
//! (from the controller's own solution), then program the compensation pose
//! `X_comp = f_st(h*)` — a flange pose, since a position alone leaves a 6R arm
//! redundant — which the controller's pose inverse (closed form where there is
//! one, nearest to its current configuration) turns back into `h*`.

use crate::error::{Error, Result};
use crate::model::KinematicModel;
use crate::model::inverse::{IkOptions, inverse, inverse_pose_joints};
use crate::model::transform::Frame;
use nalgebra::Point3;

/// A compensated target.
#[derive(Debug, Clone, PartialEq)]
pub struct Compensated {
    /// Motor values that the calibrated model predicts to reach the target.
    pub motors: Vec<f64>,
    /// The flange pose to program in the nominal controller.
    pub program: Frame,
}

/// What the nominal controller does with a programmed flange pose: its pose
/// inverse nearest to the current motor values `h0`, through its nominal gear.
pub fn controller_motors(
    nominal: (&KinematicModel, &[f64]),
    program: &Frame,
    h0: &[f64],
) -> Result<Vec<f64>> {
    let q0 = nominal.0.nominal_joint_values(h0);
    let q = inverse_pose_joints(nominal.0, nominal.1, program, &q0)?;
    nominal
        .0
        .nominal_motor_values(&q)
        .ok_or_else(|| Error::Compensation("the nominal gear matrix is singular".into()))
}

/// Compensates `target` of point `k`: `nominal` with `p_nom` is the
/// controller's model, `calibrated` with `p_cal` the identified one; `h0` is
/// the current configuration, which selects the solution.
pub fn compensate(
    nominal: (&KinematicModel, &[f64]),
    calibrated: (&KinematicModel, &[f64]),
    target: &Point3<f64>,
    k: usize,
    h0: &[f64],
) -> Result<Compensated> {
    let opts = IkOptions::default();
    // The controller's own solution, then the calibrated model from there.
    let h_nom = inverse(nominal.0, nominal.1, target, k, h0, &opts)?;
    let motors = inverse(calibrated.0, calibrated.1, target, k, &h_nom, &opts)?;
    let program = nominal
        .0
        .chain
        .flange(nominal.1, &nominal.0.nominal_joint_values(&motors));
    Ok(Compensated { motors, program })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Group;
    use crate::model::robot_toml::load_robot;

    /// With a "calibrated" model that differs from the nominal one, the
    /// programmed position sent to the nominal controller gives back motor
    /// values at which the calibrated model reaches the target.
    #[test]
    fn compensation_round_trip() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/six_axis.toml");
        let nominal = KinematicModel::new(load_robot(&path, None, None).unwrap(), "six").unwrap();
        let p_nom = nominal.params.nominal();
        let mut p_cal = p_nom.clone();
        for (i, q) in nominal.params.params.iter().enumerate() {
            if q.group == Group::Kinematic && !q.registration {
                p_cal[i] += 3e-4 * ((i as f64) * 1.3).sin();
            }
        }
        let h0 = [0.3, -0.8, 0.6, 0.2, -0.5, 0.4];
        let target = nominal.point(&p_nom, &[0.32, -0.78, 0.62, 0.2, -0.52, 0.41], 0);
        let c = compensate((&nominal, &p_nom), (&nominal, &p_cal), &target, 0, &h0).unwrap();
        // The calibrated model reaches the target at h*.
        assert!((nominal.point(&p_cal, &c.motors, 0) - target).norm() < 1e-9);
        // The controller, from where it stands, turns the programmed pose back into h*.
        let back = controller_motors((&nominal, &p_nom), &c.program, &h0).unwrap();
        let d = back
            .iter()
            .zip(&c.motors)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-9, "{back:?} vs {:?}", c.motors);
        assert!((nominal.point(&p_cal, &back, 0) - target).norm() < 1e-9);
        // The programmed pose differs from the uncompensated one by the model difference.
        let plain = nominal.chain.flange(
            &p_nom,
            &nominal.nominal_joint_values(
                &inverse(&nominal, &p_nom, &target, 0, &h0, &IkOptions::default()).unwrap(),
            ),
        );
        let shift = (c.program.origin - plain.origin).norm();
        assert!(shift > 1e-4 && shift < 0.05, "{shift}");
    }
}
