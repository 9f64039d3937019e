//! Tests of the simulated robot (`truth::sim`) on the bundled scenarios'
//! true robots: they load a scenario, so they live above `scenario`, not in
//! `truth` (docs/DESIGN.md §8).

use crate::truth::sim::SimRobot;
use nalgebra::Point3;

/// The capsules of the lines of sight run between the joint axis points,
/// also where a link is split by a compliant hinge.
#[test]
fn link_points_are_the_joint_axis_points() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/six_axis.toml");
    let sc = crate::scenario::load(&path).unwrap();
    let l = &sc.cell;
    let truth = crate::truth::sampler::sample(&l.nominal, &l.tolerances, &l.settings, 3, 0);
    let points: Vec<Point3<f64>> = truth.spec.joints.iter().map(|j| j.point).collect();
    let sim = SimRobot::new(truth.spec).unwrap();
    let lp = sim.link_points();
    assert_eq!(lp.len(), points.len());
    for (a, b) in lp.iter().zip(&points) {
        assert!((a - b).norm() < 1e-12, "{a} vs {b}");
    }
}

/// With elastic joints and compliant links (no friction, no backlash) the
/// settled state is a function of the motor values alone: the same
/// sequence of moves run twice gives the same TCP. (A spherical hinge,
/// whose spring coordinates rapier integrates from the angular velocity,
/// failed this by 0.1–0.4 mm.)
#[test]
fn compliant_links_have_no_memory() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/six_axis.toml");
    let mut sc = crate::scenario::load(&path).unwrap();
    let l = &mut sc.cell;
    l.tolerances.friction.clear();
    l.tolerances.backlash = 0.0;
    let truth = crate::truth::sampler::sample(&l.nominal, &l.tolerances, &l.settings, 7, 0);
    assert!(truth.spec.flex.iter().filter(|f| f.is_some()).count() == 2);
    let mut sim = SimRobot::new(truth.spec).unwrap();
    let poses: Vec<Vec<f64>> = (0..6)
        .map(|k| {
            (0..6)
                .map(|j| 0.9 * ((k * 6 + j) as f64 * 1.37).sin())
                .collect()
        })
        .collect();
    let mut pass = || {
        poses
            .iter()
            .map(|h| sim.move_and_settle(h, 0.5).unwrap().tools[0])
            .collect::<Vec<_>>()
    };
    let a = pass();
    let b = pass();
    for (k, (x, y)) in a.iter().zip(&b).enumerate().skip(1) {
        assert!(
            (x - y).norm() < 1e-8,
            "pose {k}: {:e} m apart",
            (x - y).norm()
        );
    }
}

/// The static settle of the bench's truth without stick-slip (elastic
/// joints, backlash, compliant links, eccentricity, true gear) right after
/// a move at dt = 10 ms lands within 1e-8 m of time stepping at
/// dt = 0.25 ms settled below 1e-11 rad/s (measured: ≤ 2e-12 m over 40
/// poses, `benches/programs/settle_check --no-friction --static 1e9 --ref-dt 0.00025`);
/// with stick-slip, the static settle right after the move gives the same
/// at both steps wherever the friction joint ends the move clearly
/// sliding (on the bench's planned poses 286 of 301 to the bit; the rest
/// end the move nearly at rest, and the side it stops on flips).
#[test]
fn static_settle_matches_a_fine_time_stepping_reference() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/six_axis.toml");
    let mut sc = crate::scenario::load(&path).unwrap();
    let l = &mut sc.cell;
    let sticky = l.tolerances.clone();
    assert!(!sticky.friction.is_empty());
    l.tolerances.friction.clear();
    let poses: Vec<Vec<f64>> = (0..3)
        .map(|k| {
            (0..6)
                .map(|j| 0.8 * ((k * 7 + j) as f64 * 1.37).sin())
                .collect()
        })
        .collect();
    let run = |tolerances: &crate::truth::sampler::Tolerances,
               dt: f64,
               settle_speed: f64,
               static_below: f64| {
        let mut settings = l.settings;
        settings.dt = dt;
        settings.settle_speed = settle_speed;
        settings.static_below = static_below;
        settings.max_steps = 400_000;
        let truth = crate::truth::sampler::sample(&l.nominal, tolerances, &settings, 11, 0);
        assert!(truth.spec.joints.iter().any(|j| j.backlash > 0.0));
        let mut sim = SimRobot::new(truth.spec).unwrap();
        poses
            .iter()
            .map(|h| sim.move_and_settle(h, 0.2).unwrap().tools[0])
            .collect::<Vec<_>>()
    };
    let fast = run(&l.tolerances, 0.01, 1e-9, 1e9);
    let reference = run(&l.tolerances, 2.5e-4, 1e-11, 0.0);
    for (k, (a, b)) in fast.iter().zip(&reference).enumerate() {
        let d = (a - b).norm();
        assert!(d < 1e-8, "pose {k}: {d:e} m from the reference");
    }
    // With the stick-slip of joint 2, settled by the static equilibrium
    // right after the move (the bench's six_axis setting): the move ends
    // with joint 2 sliding, it stops at its kinetic balance on that side,
    // the same as after the move stepped at dt = 0.25 ms (to rounding).
    let fast = run(&sticky, 0.01, 1e-9, 1e9);
    let reference = run(&sticky, 2.5e-4, 1e-9, 1e9);
    for (k, (a, b)) in fast.iter().zip(&reference).enumerate() {
        let d = (a - b).norm();
        assert!(
            d < 1e-10,
            "stick-slip, pose {k}: {d:e} m from the reference"
        );
    }
}
