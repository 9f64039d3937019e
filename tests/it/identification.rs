//! Identification with known truth on synthetic data drawn from the model
//! itself: exact recovery without noise, statistically consistent standard
//! deviations with noise, and rank deficiency reported by name.

use crate::common;

use calbench::identify::options::CalibrateOptions;
use calbench::identify::pipeline::calibrate;
use calbench::identify::solve::problem::Observation;
use calbench::model::KinematicModel;
use calbench::model::params::Quantity;
use calbench::model::robot_toml::load_robot;
use calbench::model::transform::Frame;
use nalgebra::Point3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Nominal model, and a "true" one: every parameter perturbed (lengths
/// N(0, 0.5 mm), angles N(0, 0.05°)), measuring frame 2.6 m away, turned 35°.
fn models(seed: u64) -> (KinematicModel, KinematicModel, Vec<f64>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/robots/six_axis_kinematic.toml");
    let nominal = KinematicModel::from_polygon(load_robot(&path, None, None).unwrap());
    let mut truth = nominal.clone();
    truth.chain.base_pre = Frame::from_xyz_rpy([2.6, -0.4, 0.1], [0.01, -0.02, 35f64.to_radians()]);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p = truth.params.nominal();
    for (v, q) in p.iter_mut().zip(&truth.params.params) {
        let s = match q.quantity {
            Quantity::Length => 0.5e-3,
            Quantity::Angle => 0.05f64.to_radians(),
        };
        *v += Normal::new(0.0, s).unwrap().sample(&mut rng);
    }
    (nominal, truth, p)
}

fn poses(n: usize, seed: u64, fix6: bool) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut q: Vec<f64> = (0..6).map(|_| rng.random_range(-2.0..2.0)).collect();
            if fix6 {
                q[5] = 0.3;
            }
            q
        })
        .collect()
}

fn measure(
    truth: &KinematicModel,
    p: &[f64],
    qs: &[Vec<f64>],
    noise: f64,
    seed: u64,
) -> Vec<Observation> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, noise.max(1e-300)).unwrap();
    qs.iter()
        .map(|q| Observation {
            q: q.clone(),
            points: (0..truth.chain.tools.len())
                .map(|k| {
                    let x = truth.chain.point(p, q, k);
                    let mut e = || if noise > 0.0 { n.sample(&mut rng) } else { 0.0 };
                    Some(Point3::new(x.x + e(), x.y + e(), x.z + e()))
                })
                .collect(),
            line: 0,
            approach: Vec::new(),
        })
        .collect()
}

#[test]
fn noise_free_data_is_recovered_exactly() {
    let (nominal, truth, pt) = models(1);
    let ident = measure(&truth, &pt, &poses(60, 2, false), 0.0, 0);
    let verif = measure(&truth, &pt, &poses(40, 3, false), 0.0, 0);
    let cal = calibrate(nominal, &ident, &verif, &CalibrateOptions::default()).unwrap();
    // 27 kinematic + 3 for the second point.
    assert_eq!(cal.report.rank, 30, "{:?}", cal.report.unidentifiable);
    let v = cal.report.verification.unwrap();
    assert!(
        v.before.rms_mm > 0.5,
        "the perturbation matters: {}",
        v.before.rms_mm
    );
    assert!(
        v.after.max_mm < 1e-5,
        "exact recovery: {} mm",
        v.after.max_mm
    );
}

/// With noise σ = 20 µm, over 16 noise draws: the estimated σ matches, and the
/// parameter errors (against the truth in the calibration's gauge) divided by
/// their reported standard deviations have an RMS near 1.
#[test]
fn with_noise_the_standard_deviations_are_consistent() {
    let (nominal, truth, pt) = models(4);
    let qs = poses(80, 5, false);
    let mut z2 = Vec::new();
    for draw in 0..16 {
        let ident = measure(&truth, &pt, &qs, 20e-6, 100 + draw);
        let cal = calibrate(nominal.clone(), &ident, &[], &CalibrateOptions::default()).unwrap();
        let sigma = cal.report.identification.sigma_mm;
        assert!((sigma - 0.020).abs() < 0.003, "σ̂ = {sigma} mm");
        // Truth in the calibration's gauge: fit the identified parameters to
        // noise-free data (unidentifiable ones stay as calibrated).
        let exact = measure(&truth, &pt, &poses(300, 6, false), 0.0, 0);
        let truth = common::truth_in_gauge(&cal.model, &cal.p, &cal.gn.identified, &exact);
        for &i in &cal.gn.identified {
            let p = &cal.report.parameters[i];
            z2.push(((p.value - truth[i]) / p.std.unwrap()).powi(2));
        }
    }
    let rms_z = (z2.iter().sum::<f64>() / z2.len() as f64).sqrt();
    assert!(
        (rms_z - 1.0).abs() < 0.15,
        "RMS z-score {rms_z} over {} estimates",
        z2.len()
    );
}

/// With joint 6 never moved, the rotation about it is not observable: the rank
/// analysis drops the parameters it cannot separate, names them, keeps them at
/// their start values, and the fit is still exact at poses of the same kind.
#[test]
fn rank_deficiency_is_reported_by_name() {
    let (nominal, truth, pt) = models(7);
    let ident = measure(&truth, &pt, &poses(60, 8, true), 0.0, 0);
    let verif = measure(&truth, &pt, &poses(30, 9, true), 0.0, 0);
    let cal = calibrate(
        nominal.clone(),
        &ident,
        &verif,
        &CalibrateOptions::default(),
    )
    .unwrap();
    let r = &cal.report;
    assert!(r.rank < 30, "rank {}", r.rank);
    assert!(r.unidentifiable.len() > 3, "{:?}", r.unidentifiable);
    assert!(
        r.unidentifiable
            .iter()
            .any(|n| n.starts_with("j6.") || n.starts_with("j5.") || n.starts_with("tool"))
    );
    for n in &r.unidentifiable {
        let p = r.parameters.iter().find(|p| &p.name == n).unwrap();
        assert!(!p.identified && p.std.is_none());
        assert_eq!(
            p.value,
            cal.p_before[nominal.params.index_of(n).unwrap()],
            "{n} kept"
        );
    }
    assert!(r.converged);
    assert!(r.verification.as_ref().unwrap().after.max_mm < 1e-5);
}
