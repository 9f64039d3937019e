//! Known truth in every parameter group, on data generated from the
//! calibration model itself (not the simulator) for the two bundled robots,
//! with realistic magnitudes and measurement noise; identifiability across
//! groups.

use crate::common;

use calbench::identify::options::CalibrateOptions;
use calbench::identify::pipeline::{Calibration, calibrate};
use calbench::identify::solve::problem::{CalibrationProblem, Observation, error_norms};
use calbench::model::KinematicModel;
use calbench::model::params::{Group, GroupSet};
use calbench::model::polygon::JointKind;
use calbench::model::robot_toml::load_robot;
use calbench::model::transform::Frame;
use nalgebra::Point3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn robot(name: &str) -> KinematicModel {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("scenarios/robots/{name}.toml"));
    let poly = load_robot(&path, None, None).unwrap();
    KinematicModel::new(poly, name).unwrap()
}

/// The true robot: every group perturbed at a realistic magnitude.
fn truth(nominal: &KinematicModel, seed: u64) -> (KinematicModel, Vec<f64>) {
    let mut t = nominal.clone();
    t.chain.base_pre = Frame::from_xyz_rpy([2.6, -0.4, 0.1], [0.002, -0.003, 35f64.to_radians()]);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut g = |s: f64| Normal::new(0.0, s).unwrap().sample(&mut rng);
    let mut p = t.params.nominal();
    for (i, q) in t.params.params.iter().enumerate() {
        let angle = q.quantity == calbench::model::params::Quantity::Angle;
        p[i] += match q.group {
            Group::Kinematic if !q.registration => {
                if angle {
                    g(0.05f64.to_radians())
                } else {
                    g(0.5e-3)
                }
            }
            // Ratio and coupling errors ~1e-4 relative.
            Group::Transmission => q.nominal * g(1e-4),
            // Eccentricity ~0.01° (10 µm for a screw).
            Group::Eccentricity => {
                if angle {
                    g(0.01f64.to_radians())
                } else {
                    g(10e-6)
                }
            }
            // Stiffness within ±20 % of nominal.
            Group::JointElasticity => q.nominal * g(0.2),
            // Backlash ~1 arcmin (10 µm for a screw).
            Group::Backlash => {
                (if angle {
                    (1.0f64 / 60.0).to_radians()
                } else {
                    10e-6
                }) * (1.0 + g(0.3))
            }
            // Beam compliance worth ~0.1 mm at the TCP (100 scale units).
            Group::LinkElasticity => q.scale * 100.0 * (1.0 + g(0.3)),
            _ => 0.0,
        };
    }
    (t, p)
}

fn poses(model: &KinematicModel, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            model
                .chain
                .joints
                .iter()
                .map(|j| {
                    let [lo, hi] = j.limits.unwrap_or([-3.0, 3.0]);
                    let (lo, hi) = match j.kind {
                        JointKind::Revolute => (lo.max(-3.0), hi.min(3.0)),
                        JointKind::Prismatic => (lo, hi),
                    };
                    rng.random_range(lo..hi)
                })
                .collect()
        })
        .collect()
}

/// Measured positions of the true model at encoder values `hs`, with noise.
fn measure(
    t: &KinematicModel,
    p: &[f64],
    hs: &[Vec<f64>],
    noise: f64,
    seed: u64,
) -> Vec<Observation> {
    let k = t.chain.tools.len();
    let zero: Vec<Observation> = hs
        .iter()
        .map(|h| Observation {
            q: h.clone(),
            points: vec![Some(Point3::origin()); k],
            line: 0,
            approach: Vec::new(),
        })
        .collect();
    let mut x = Vec::new();
    CalibrationProblem::new(t, &zero).residuals_m(p, &mut x);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, noise.max(1e-300)).unwrap();
    let mut it = x.chunks_exact(3);
    zero.into_iter()
        .map(|mut o| {
            for pt in o.points.iter_mut() {
                let c = it.next().unwrap();
                let mut e = || if noise > 0.0 { n.sample(&mut rng) } else { 0.0 };
                *pt = Some(Point3::new(c[0] + e(), c[1] + e(), c[2] + e()));
            }
            o
        })
        .collect()
}

fn calibrate_code(nominal: &KinematicModel, ident: &[Observation], code: &str) -> Calibration {
    let opts = CalibrateOptions {
        groups: GroupSet::parse(code).unwrap(),
        ..CalibrateOptions::default()
    };
    calibrate(nominal.clone(), ident, &[], &opts).unwrap()
}

/// All groups identified: every identified parameter within 3σ of its true
/// value (in the calibration's gauge), σ̂ equal to the noise.
fn recovers_every_group(name: &str, n_poses: usize, seed: u64) {
    let nominal = robot(name);
    let (t, pt) = truth(&nominal, seed);
    let hs = poses(&nominal, n_poses, seed + 1);
    let noise = 20e-6;
    let ident = measure(&t, &pt, &hs, noise, seed + 2);
    let cal = calibrate_code(&nominal, &ident, "111111");
    let r = &cal.report;
    assert!(r.converged, "{name}: {:?}", r.termination);
    let sigma = r.identification.sigma_mm;
    assert!((sigma - 0.020).abs() < 0.002, "{name}: σ̂ = {sigma} mm");
    let exact = measure(&t, &pt, &poses(&nominal, 400, seed + 3), 0.0, 0);
    // 0.1 µm (0.5 % of the noise): on the SCARA the rank analysis drops the
    // bending of the horizontal arms, nearly constant under vertical gravity.
    let truth = common::truth_in_gauge_tol(&cal.model, &cal.p, &cal.gn.identified, &exact, 1e-7);
    let mut table = Vec::new();
    for &i in &cal.gn.identified {
        let p = &r.parameters[i];
        let z = (p.value - truth[i]) / p.std.unwrap();
        if p.group != "kinematic" {
            table.push(format!(
                "{:<16} {:>13.6e} {:>13.6e} {:>10.3e} {:>6.2}",
                p.name,
                truth[i],
                p.value,
                p.std.unwrap(),
                z
            ));
        }
        assert!(
            z.abs() <= 3.0,
            "{name}: {} identified {} true {} std {} ({z:.2}σ)",
            p.name,
            p.value,
            truth[i],
            p.std.unwrap()
        );
    }
    eprintln!(
        "{name}: rank {}, unidentifiable {:?}",
        r.rank, r.unidentifiable
    );
    eprintln!(
        "{:<16} {:>13} {:>13} {:>10} {:>6}\n{}",
        "parameter",
        "true",
        "identified",
        "std",
        "z",
        table.join("\n")
    );
}

#[test]
fn six_axis_recovers_every_group_within_3_sigma() {
    recovers_every_group("six_axis", 200, 10);
}

#[test]
fn scara_recovers_every_group_within_3_sigma() {
    recovers_every_group("scara", 144, 20);
}

/// Identifying a subset leaves the residual that the missing groups explain:
/// the kinematic-only residual equals, in quadrature with the noise, the
/// residual of a kinematic-only fit to the noise-free truth.
#[test]
fn a_subset_leaves_the_residual_of_the_missing_groups() {
    let nominal = robot("six_axis");
    let (t, pt) = truth(&nominal, 30);
    let hs = poses(&nominal, 200, 31);
    let ident = measure(&t, &pt, &hs, 20e-6, 32);
    let exact = measure(&t, &pt, &hs, 0.0, 0);
    let sub = calibrate_code(&nominal, &ident, "00001");
    let clean = calibrate_code(&nominal, &exact, "00001");
    let full = calibrate_code(&nominal, &ident, "111111");
    let rms = |c: &Calibration, obs: &[Observation]| {
        let e = error_norms(&c.model, &c.p, obs);
        (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt() * 1e3
    };
    let (r_sub, r_missing, r_full) = (rms(&sub, &ident), rms(&clean, &exact), rms(&full, &ident));
    let r_noise = r_full; // all groups: the noise alone (3-D norm RMS ≈ √3 · 20 µm)
    let predicted = (r_missing * r_missing + r_noise * r_noise).sqrt();
    assert!(
        r_missing > 3.0 * r_noise,
        "the missing groups matter: {r_missing} vs noise {r_noise}"
    );
    assert!(
        (r_sub - predicted).abs() < 0.1 * predicted,
        "subset {r_sub} mm, predicted {predicted} mm"
    );
    eprintln!(
        "six_axis: kinematic-only residual {r_sub:.4} mm = √({r_missing:.4}² + {r_noise:.4}²) → {predicted:.4}; all groups {r_full:.4} mm"
    );
}

/// SCARA: gravity puts no torque on the vertical axes, so their elasticity and
/// backlash are unidentifiable; 6-axis with poses that vary the torques:
/// joint elasticity of joints 2 and 3 is identifiable.
#[test]
fn identifiability_across_groups() {
    let scara = robot("scara");
    let (t, pt) = truth(&scara, 40);
    let ident = measure(&t, &pt, &poses(&scara, 144, 41), 20e-6, 42);
    let cal = calibrate_code(&scara, &ident, "111111");
    let un = &cal.report.unidentifiable;
    for n in [
        "j1.compliance",
        "j2.compliance",
        "j4.compliance",
        "j1.backlash",
        "j2.backlash",
        "j4.backlash",
    ] {
        assert!(
            un.iter().any(|u| u == n),
            "SCARA: {n} reported unidentifiable: {un:?}"
        );
    }
    // The screw carries a constant load (the weight below it): its zero
    // offset, compliance and backlash all act as one constant offset along the
    // axis, so at most one of them is kept.
    let kept = ["j3.d", "j3.compliance", "j3.backlash"]
        .iter()
        .filter(|n| !un.iter().any(|u| u == *n))
        .count();
    assert!(
        kept <= 1,
        "SCARA: screw offset ambiguity not resolved: {un:?}"
    );
    eprintln!("scara unidentifiable: {un:?}");

    let six = robot("six_axis");
    let (t, pt) = truth(&six, 50);
    let ident = measure(&t, &pt, &poses(&six, 200, 51), 20e-6, 52);
    let cal = calibrate_code(&six, &ident, "00101");
    for n in ["j2.compliance", "j3.compliance"] {
        let p = cal.report.parameters.iter().find(|p| p.name == n).unwrap();
        assert!(p.identified, "{n} identifiable");
        assert!(
            p.std.unwrap() < 0.05 * p.value.abs(),
            "{n}: {} ± {}",
            p.value,
            p.std.unwrap()
        );
    }
    assert!(
        cal.report
            .unidentifiable
            .iter()
            .any(|u| u == "j1.compliance"),
        "a1 is vertical"
    );
    eprintln!(
        "six_axis 00101 unidentifiable: {:?}",
        cal.report.unidentifiable
    );
}
