//! Candidate poses for pose selection (docs/DESIGN.md §3): random joint configurations
//! within the limits, kept if the robot (its links as capsules from the
//! nominal model) is free of self-collision and of the floor, if every
//! measured point is seen by the measuring system, and — where backlash is to
//! be identified — if every loaded joint's load is away from zero.

use crate::identify::problem::Observation;
use crate::measure::Capsule;
use crate::measure::segment_distance;
use crate::model::KinematicModel;
use crate::model::chain::PoseFrames;
use crate::model::configuration::random_configuration;
use nalgebra::Point3;
use rand::Rng;

/// Whether point `k` at a position is measured with the given link obstacles.
pub type Visibility<'a> = &'a (dyn Fn(usize, &Point3<f64>, &[Capsule]) -> bool + Sync);

/// What a candidate must satisfy.
pub struct CandidateRules<'a> {
    /// Link capsule radius where the description gives none (m).
    pub link_radius: f64,
    /// Height of the floor in the model's frame (m); links stay above it.
    pub floor_z: f64,
    /// Whether point `k` at `x` is measured with the links `obstacles`.
    pub visible: Visibility<'a>,
    /// Require `|F_i| ≥ threshold · typical load` on every joint that carries a
    /// load (for backlash identification).
    pub loaded: bool,
}

/// The link capsules of the nominal model at motor values `h` (link `i` from
/// joint `i`'s axis point to the next one's, the last to the first point).
pub fn link_capsules(
    model: &KinematicModel,
    p: &[f64],
    h: &[f64],
    default_radius: f64,
) -> Vec<Capsule> {
    let q = model.nominal_joint_values(h);
    let mut pf = PoseFrames::default();
    model.chain.frames_into(p, &q, &mut pf);
    let mut pts: Vec<Point3<f64>> = pf.joint_frames.iter().map(|f| f.origin).collect();
    if !model.chain.tools.is_empty() {
        pts.push(model.chain.tool_position(&pf, p, 0));
    }
    pts.windows(2)
        .enumerate()
        .map(|(i, w)| Capsule {
            a: w[0],
            b: w[1],
            radius: model.polygon.joints[i]
                .body
                .and_then(|b| b.radius)
                .unwrap_or(default_radius),
        })
        .collect()
}

/// Whether two non-adjacent links overlap, or a link other than the first
/// reaches below the floor. Links two apart meet through a (possibly short)
/// link, an elbow offset or a wrist: near that link they always touch as
/// capsules, so each is shortened there by the link between them and both
/// radii before the test.
pub fn collides(capsules: &[Capsule], floor_z: f64) -> bool {
    // The first link stands on the base: only the others must clear the floor.
    if capsules
        .iter()
        .skip(1)
        .any(|c| c.a.z.min(c.b.z) - c.radius < floor_z)
    {
        return true;
    }
    for i in 0..capsules.len() {
        for j in i + 2..capsules.len() {
            let (a, b) = (&capsules[i], &capsules[j]);
            let (a0, mut a1, mut b0, b1) = (a.a, a.b, b.a, b.b);
            if j == i + 2 {
                let m = &capsules[i + 1];
                let trim = (m.b - m.a).norm() + a.radius + b.radius;
                let la = (a1 - a0).norm();
                let lb = (b1 - b0).norm();
                if la <= trim || lb <= trim {
                    continue;
                }
                a1 = a0 + (a1 - a0) * ((la - trim) / la);
                b0 = b1 + (b0 - b1) * ((lb - trim) / lb);
            }
            if segment_distance(&a0, &a1, &b0, &b1) < a.radius + b.radius {
                return true;
            }
        }
    }
    false
}

/// Whether joint `i` stays parallel to gravity in every pose (it and every
/// joint before it along gravity at the zero position): it is never loaded.
fn never_loaded(model: &KinematicModel, p: &[f64], i: usize) -> bool {
    let mut pf = PoseFrames::default();
    model
        .chain
        .frames_into(p, &vec![0.0; model.chain.dof()], &mut pf);
    let g = model.statics.gravity.normalize();
    (0..=i).all(|k| {
        1.0 - pf.joint_frames[k]
            .axis(crate::model::transform::Axis::Z)
            .dot(&g)
            .abs()
            < 1e-9
    })
}

/// Draws up to `tries` random configurations and keeps those that satisfy
/// `rules`; the observations carry the motor values and mark which points
/// would be measured (`Some(predicted position)`). The configurations are
/// drawn first, in order (the draws do not depend on the checks), then
/// checked in parallel; the kept ones stay in draw order, so the pool does
/// not depend on the thread count.
pub fn candidates(
    model: &KinematicModel,
    p: &[f64],
    rules: &CandidateRules<'_>,
    tries: usize,
    rng: &mut impl Rng,
) -> Vec<Observation> {
    use rayon::prelude::*;
    let n = model.chain.dof();
    let exempt: Vec<bool> = (0..n)
        .map(|i| !model.statics.masses.is_empty() && never_loaded(model, p, i))
        .collect();
    let drawn: Vec<Vec<f64>> = (0..tries)
        .map(|_| random_configuration(model.chain.joints.iter().map(|j| j.limits), rng))
        .collect();
    drawn
        .par_iter()
        .map(|q| candidate(model, p, rules, &exempt, q))
        .collect::<Vec<_>>()
        .into_iter()
        .flatten()
        .collect()
}

/// Configuration `q` as a candidate, if it satisfies `rules` (`exempt`:
/// the joints that never carry a load).
fn candidate(
    model: &KinematicModel,
    p: &[f64],
    rules: &CandidateRules<'_>,
    exempt: &[bool],
    q: &[f64],
) -> Option<Observation> {
    let n = model.chain.dof();
    let h = model.nominal_motor_values(q)?;
    let caps = link_capsules(model, p, &h, rules.link_radius);
    if collides(&caps, rules.floor_z) {
        return None;
    }
    if rules.loaded && !model.statics.masses.is_empty() {
        let loads = model.loads(&h);
        let ok = (0..n).all(|i| {
            let t = model.statics.typical_load[i];
            // Joints that never carry a load (vertical axes) are not required to.
            exempt[i] || loads.joint[i].abs() >= model.statics.backlash_threshold * t
        });
        if !ok {
            return None;
        }
    }
    let mut pf = PoseFrames::default();
    model.chain.frames_into(p, q, &mut pf);
    let points: Vec<Option<Point3<f64>>> = (0..model.chain.tools.len())
        .map(|k| {
            let x = model.chain.tool_position(&pf, p, k);
            // The point's own link does not hide it.
            (rules.visible)(k, &x, &caps[..caps.len().saturating_sub(1)]).then_some(x)
        })
        .collect();
    if points.iter().all(|x| x.is_none()) {
        return None;
    }
    Some(Observation {
        q: h,
        points,
        line: 0,
        approach: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot_toml::load_robot;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn six() -> KinematicModel {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/six_axis.toml");
        KinematicModel::new(load_robot(&path, None, None).unwrap(), "six").unwrap()
    }

    #[test]
    fn zero_pose_is_free_and_folded_poses_collide() {
        let m = six();
        let p = m.params.nominal();
        let caps = link_capsules(&m, &p, &[0.0; 6], 0.1);
        assert!(!collides(&caps, 0.0), "zero position is collision free");
        // Forearm folded down onto the upper arm (a3 = +90° turns it from +x to −z).
        let h = m
            .nominal_motor_values(&[0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
            .unwrap();
        assert!(collides(&link_capsules(&m, &p, &h, 0.1), 0.0));
        // Arm pitched down into the floor.
        let h = m
            .nominal_motor_values(&[0.0, -2.2, 0.5, 0.0, 0.0, 0.0])
            .unwrap();
        assert!(collides(&link_capsules(&m, &p, &h, 0.1), 0.0));
    }

    #[test]
    fn candidates_satisfy_the_rules() {
        let m = six();
        let p = m.params.nominal();
        let visible = |_k: usize, x: &Point3<f64>, _o: &[Capsule]| x.x > 0.0; // a station on +x
        let rules = CandidateRules {
            link_radius: 0.1,
            floor_z: 0.0,
            visible: &visible,
            loaded: true,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let c = candidates(&m, &p, &rules, 400, &mut rng);
        assert!(c.len() > 20 && c.len() < 400, "{} of 400 kept", c.len());
        for o in &c {
            assert!(!collides(&link_capsules(&m, &p, &o.q, 0.1), 0.0));
            assert!(o.points.iter().flatten().all(|x| x.x > 0.0));
            let l = m.loads(&o.q);
            for i in 1..6 {
                assert!(
                    l.joint[i].abs() >= m.statics.backlash_threshold * m.statics.typical_load[i]
                );
            }
        }
        // The same pool, in the same order, on one thread as on four.
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            pool.install(|| candidates(&m, &p, &rules, 400, &mut rng))
        };
        let (one, four) = (on(1), on(4));
        assert_eq!(one.len(), c.len());
        for (a, b) in one.iter().zip(&four).chain(one.iter().zip(&c)) {
            assert_eq!((&a.q, &a.points), (&b.q, &b.points));
        }
    }
}
