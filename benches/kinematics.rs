//! Hot paths of the calibration core on the kr150 dataset (200 poses):
//! forward kinematics + scaled Jacobian, HFTI, one identification, one full
//! calibration. Needs `../shared/data/kr150_synthetic`; skips otherwise.

use calbench::identify::options::CalibrateOptions;
use calbench::identify::pipeline::calibrate;
use calbench::identify::solve::gauss_newton::{GnOptions, LeastSquares, identify};
use calbench::identify::solve::hfti::hfti;
use calbench::identify::solve::problem::{CalibrationProblem, Observation};
use calbench::identify::solve::registration::register;
use calbench::io::measurements::{Split, Units, read_csv};
use calbench::model::KinematicModel;
use calbench::model::params::GroupSet;
use calbench::model::robot_toml::load_robot;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;

fn load() -> Option<(KinematicModel, Vec<Observation>, Vec<Observation>)> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/kr150_synthetic");
    if !d.is_dir() {
        eprintln!("SKIPPED: {} is absent", d.display());
        return None;
    }
    let poly = load_robot(&d.join("kr150_like.urdf"), None, None).ok()?;
    let m = read_csv(&d.join("six_axis_200.csv"), &poly, Units::default()).ok()?;
    Some((
        KinematicModel::from_polygon(poly),
        m.of(Split::Ident),
        m.of(Split::Verif),
    ))
}

fn benches(c: &mut Criterion) {
    let Some((nominal, ident, verif)) = load() else {
        return;
    };
    let mut model = nominal.clone();
    let mut p = model.params.nominal();
    register(&mut model, &mut p, &ident).expect("registration");
    let free = model.params.selected(GroupSet::KINEMATIC);
    let pb = CalibrationProblem::new(&model, &ident);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    c.bench_function("fk_jacobian_kr150_200poses_30params", |b| {
        b.iter(|| {
            pb.jacobian(black_box(&p), &free, &mut jac, &mut res);
            black_box(jac[(0, 0)])
        })
    });
    c.bench_function("fk_residuals_kr150_200poses", |b| {
        b.iter(|| {
            pb.residuals(black_box(&p), &mut res);
            black_box(res[0])
        })
    });
    pb.jacobian(&p, &free, &mut jac, &mut res);
    c.bench_function("hfti_600x30", |b| {
        b.iter(|| black_box(hfti(jac.as_ref(), black_box(&res), 1e-3).unwrap().rank))
    });
    let opts = GnOptions::default();
    c.bench_function("identify_kr150_27of30params_200poses", |b| {
        b.iter(|| black_box(identify(&pb, black_box(&p), &free, &opts).unwrap().rank))
    });
    // One identification as `timing.identify_ms` measures it (registration +
    // identification with the significance rule), and the CV selection on top.
    let sig = calbench::identify::model_choice::significance::Significance::default();
    c.bench_function("fit_kr150_register_identify_significance", |b| {
        b.iter(|| {
            black_box(
                calbench::identify::solve::fit::fit(
                    &nominal,
                    &ident,
                    GroupSet::KINEMATIC,
                    &opts,
                    &sig,
                )
                .unwrap()
                .supported
                .gn
                .rank,
            )
        })
    });
    let cv = calbench::identify::model_choice::cross_validation::CvOptions {
        folds: 5,
        seed: 0,
        groups: vec![GroupSet::KINEMATIC],
        k_grid: calbench::identify::model_choice::cross_validation::DEFAULT_K_GRID.to_vec(),
    };
    c.bench_function("select_cv_kr150_5folds_6k", |b| {
        b.iter(|| {
            black_box(
                calbench::identify::model_choice::cross_validation::cross_validate(
                    &nominal, &ident, &opts, &sig, &cv,
                )
                .unwrap()
                .0
                .k,
            )
        })
    });
    let copts = CalibrateOptions::default();
    c.bench_function("calibrate_kr150_full_pipeline", |b| {
        b.iter(|| {
            black_box(
                calibrate(nominal.clone(), &ident, &verif, &copts)
                    .unwrap()
                    .report
                    .rank,
            )
        })
    });
}

/// Forward kinematics + scaled Jacobian of the bundled 6-axis robot, 200
/// poses, kinematic only and with every group (beams active).
fn non_geometric(c: &mut Criterion) {
    use calbench::model::params::Group;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/six_axis.toml");
    let poly = load_robot(&path, None, None).expect("bundled robot");
    let model = KinematicModel::new(poly, "six_axis.toml").expect("model");
    let mut p = model.params.nominal();
    for (v, q) in p.iter_mut().zip(&model.params.params) {
        if q.group == Group::LinkElasticity {
            *v = 100.0 * q.scale;
        }
    }
    let obs: Vec<Observation> = (0..200)
        .map(|i| Observation {
            q: (0..6)
                .map(|j| ((i * 7 + j * 3) as f64 * 0.37).sin() * 1.5)
                .collect(),
            points: vec![Some(nalgebra::Point3::new(1.0, 0.0, 1.0)); model.chain.tools.len()],
            line: 0,
            approach: Vec::new(),
        })
        .collect();
    let pb = CalibrationProblem::new(&model, &obs);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    let kin = model.params.selected(GroupSet::KINEMATIC);
    let all = model.params.selected(GroupSet(0b111111));
    c.bench_function("fk_jacobian_six_axis_200poses_kinematic", |b| {
        b.iter(|| {
            pb.jacobian(black_box(&p), &kin, &mut jac, &mut res);
            black_box(jac[(0, 0)])
        })
    });
    c.bench_function("fk_jacobian_six_axis_200poses_all_groups", |b| {
        b.iter(|| {
            pb.jacobian(black_box(&p), &all, &mut jac, &mut res);
            black_box(jac[(0, 0)])
        })
    });
}

/// Benchmarks one settled pose (move from the previous pose + settle) of the
/// true robot `truth`, cycling through `targets`.
fn settled_pose(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    truth: calbench::truth::sampler::TrueRobot,
    targets: &[Vec<f64>],
    move_time: f64,
) {
    let mut sim = calbench::truth::sim::SimRobot::new(truth.spec).expect("sim");
    let mut k = 0;
    group.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) % targets.len();
            black_box(
                sim.move_and_settle(&targets[k], move_time)
                    .expect("settled")
                    .steps,
            )
        })
    });
}

/// One settled pose of the bundled 6-axis robot from the previous pose, for
/// several truths and settle settings (results/PERFORMANCE.md).
fn simulated_pose(c: &mut Criterion) {
    use calbench::truth::sampler::sample;
    let targets: Vec<Vec<f64>> = (0..8)
        .map(|k| {
            (0..6)
                .map(|j| 0.8 * ((k * 6 + j) as f64 * 1.7).sin())
                .collect()
        })
        .collect();
    let mut group = c.benchmark_group("sim");
    group.sample_size(20);
    // The six-axis scenario's robot stepped in time only (dt = 1 ms, 1 s
    // move, no static settle), with light stick-slip on joint 2 (kinetic
    // friction 0.3 % of its typical gravity load, static 2×): the settings
    // of the former scenarios/simulate_six_axis.toml.
    let sc = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/six_axis.toml");
    let time_stepped = || {
        let mut l = calbench::scenario::load_cell(&sc).expect("scenario").cell;
        l.settings.dt = 1e-3;
        l.settings.settle_speed = 1e-10;
        l.settings.max_steps = 100_000;
        l.settings.static_below = 0.0;
        l.move_time = 1.0;
        l.tolerances.friction[1] = 0.003;
        l.tolerances.static_ratio = 2.0;
        l
    };
    let l = time_stepped();
    let truth = sample(&l.nominal, &l.tolerances, &l.settings, l.seed, 0);
    settled_pose(
        &mut group,
        "sim_pose_six_axis_move_1s_and_settle",
        truth,
        &targets,
        l.move_time,
    );
    // Elastic joints only (no backlash, stick-slip or link compliance), time
    // stepping with the large step and early exit that this truth allows:
    // dt = 10 ms, 0.1 s move, settled below 1e-6 rad/s (18 nm from a
    // dt = 0.25 ms run, see results/PERFORMANCE.md).
    let mut fast = time_stepped();
    fast.tolerances.backlash = 0.0;
    fast.tolerances.friction.clear();
    fast.tolerances.link_ei.clear();
    fast.settings.dt = 0.01;
    fast.settings.settle_speed = 1e-6;
    let truth = sample(
        &fast.nominal,
        &fast.tolerances,
        &fast.settings,
        fast.seed,
        0,
    );
    settled_pose(
        &mut group,
        "sim_pose_six_axis_elastic_dt10ms",
        truth,
        &targets,
        0.1,
    );
    // Like for like with the MuJoCo peer of issue 14: an elastic 6R (joint
    // springs 5e6, 2e6, 2e6, 1e5, 1e5, 1e5 N·m/rad; no friction, no backlash,
    // rigid links), time stepping at dt = 5 ms, a 1 s move, settled below
    // 1e-10 rad/s (5 consecutive steps).
    let mut peer = time_stepped();
    peer.tolerances.backlash = 0.0;
    peer.tolerances.friction.clear();
    peer.tolerances.link_ei.clear();
    peer.settings.dt = 5e-3;
    peer.settings.settle_speed = 1e-10;
    let mut truth = sample(
        &peer.nominal,
        &peer.tolerances,
        &peer.settings,
        peer.seed,
        0,
    );
    for (j, k) in truth
        .spec
        .joints
        .iter_mut()
        .zip([5e6, 2e6, 2e6, 1e5, 1e5, 1e5])
    {
        j.stiffness = k;
    }
    settled_pose(
        &mut group,
        "sim_pose_elastic_6r_like_mujoco_peer",
        truth,
        &targets,
        1.0,
    );
    // The bench scenario's truth and settings (stick-slip joint 2, backlash,
    // compliant links; dt = 10 ms, 0.2 s move, static equilibrium right after
    // the move).
    let bench_sc = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/six_axis.toml");
    let s6 = calbench::scenario::load(&bench_sc).expect("scenario");
    let l6 = &s6.cell;
    let truth = sample(&l6.nominal, &l6.tolerances, &l6.settings, l6.seed, 0);
    settled_pose(
        &mut group,
        "sim_pose_six_axis_bench_scenario",
        truth,
        &targets,
        l6.move_time,
    );
    // The same truth stepped through the ringing after the move down to
    // 1 mrad/s, then the static equilibrium (simulation.static_below = 1e-3).
    let mut ringing = l6.settings;
    ringing.static_below = 1e-3;
    let truth = sample(&l6.nominal, &l6.tolerances, &ringing, l6.seed, 0);
    settled_pose(
        &mut group,
        "sim_pose_six_axis_static_below_1mrad_s",
        truth,
        &targets,
        l6.move_time,
    );
    // The bench truth without stick-slip (elastic joints, backlash, compliant
    // links, eccentricity, true gear), static equilibrium right after the
    // move: within 2e-12 m of time stepping at dt = 0.25 ms (the unit test
    // static_settle_matches_a_fine_time_stepping_reference; settle_check).
    let mut tol = l6.tolerances.clone();
    tol.friction.clear();
    let truth = sample(&l6.nominal, &tol, &l6.settings, l6.seed, 0);
    settled_pose(
        &mut group,
        "sim_pose_six_axis_no_stick_slip_static_after_move",
        truth,
        &targets,
        l6.move_time,
    );
    group.finish();
}

/// The planning of the default six_axis run, and one Monte-Carlo robot of
/// it: truth, 300 simulated and measured poses, the 8 codes identified, 100
/// compensated targets simulated (the poses planned once, outside the loop).
fn monte_carlo_robot(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/six_axis.toml");
    let sc = calbench::scenario::load(&path).expect("scenario");
    let poses = calbench::plan::sets::plan(&sc).expect("plan");
    let mut group = c.benchmark_group("bench");
    group.sample_size(10);
    // The planning of the default run (both pools, the D-optimal selection
    // of 200 poses, O1), the plan cache off (the library's default).
    group.bench_function("plan_six_axis", |b| {
        b.iter(|| {
            black_box(
                calbench::plan::sets::plan(&sc)
                    .expect("plan")
                    .identification
                    .len(),
            )
        })
    });
    group.bench_function("monte_carlo_robot_six_axis", |b| {
        b.iter(|| {
            black_box(
                calbench::bench::robot::run_robot(&sc, &poses, 0)
                    .expect("robot")
                    .simulated_poses,
            )
        })
    });
    group.finish();
}

criterion_group!(
    core,
    benches,
    non_geometric,
    simulated_pose,
    monte_carlo_robot
);
criterion_main!(core);
