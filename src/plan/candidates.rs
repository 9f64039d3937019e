//! Candidate poses for pose selection (docs/DESIGN.md §3): random joint configurations
//! within the limits, kept if the robot (its links as capsules from the
//! nominal model) is free of self-collision and of the floor, if every
//! measured point is seen by the measuring system, and — where backlash is to
//! be identified — if every loaded joint's load is away from zero.

use crate::identify::solve::problem::Observation;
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

/// Why a configuration is not collision free.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Collision {
    /// Link (0-based, the capsule from joint `i`'s point) reaches below the floor.
    Floor(usize),
    /// Two non-adjacent links overlap.
    Links(usize, usize),
}

/// Whether two non-adjacent links overlap, or a link other than the first
/// reaches below the floor, and which (the floor first, then the link pairs
/// in order). Links two apart meet through a (possibly short) link, an elbow
/// offset or a wrist: near that link they always touch as capsules, so each
/// is shortened there by the link between them and both radii before the
/// test; so are links further apart whose links between are together shorter
/// than the two radii (the zero-length links of a spherical wrist).
pub fn collision(capsules: &[Capsule], floor_z: f64) -> Option<Collision> {
    // The first link stands on the base: only the others must clear the floor.
    if let Some(i) = capsules
        .iter()
        .skip(1)
        .position(|c| c.a.z.min(c.b.z) - c.radius < floor_z)
    {
        return Some(Collision::Floor(i + 1));
    }
    for i in 0..capsules.len() {
        for j in i + 2..capsules.len() {
            let (a, b) = (&capsules[i], &capsules[j]);
            let (a0, mut a1, mut b0, b1) = (a.a, a.b, b.a, b.b);
            // The links between, together: through a short chain (a
            // spherical wrist's zero-length links) i and j meet as closely
            // as neighbours two apart.
            let between: f64 = capsules[i + 1..j].iter().map(|m| (m.b - m.a).norm()).sum();
            if j == i + 2 || between < a.radius + b.radius {
                let trim = between + a.radius + b.radius;
                let la = (a1 - a0).norm();
                let lb = (b1 - b0).norm();
                if la <= trim || lb <= trim {
                    continue;
                }
                a1 = a0 + (a1 - a0) * ((la - trim) / la);
                b0 = b1 + (b0 - b1) * ((lb - trim) / lb);
            }
            if segment_distance(&a0, &a1, &b0, &b1) < a.radius + b.radius {
                return Some(Collision::Links(i, j));
            }
        }
    }
    None
}

/// Whether joint `i` stays parallel to gravity in every pose (it and every
/// joint before it along gravity at the zero position): it is never loaded.
pub(crate) fn never_loaded(model: &KinematicModel, p: &[f64], i: usize) -> bool {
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

/// Why a random configuration is not a candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// No motor values reach it (the inverse gear model).
    NoMotorValues,
    /// A collision (floor or a link pair).
    Collision(Collision),
    /// A loaded joint's load is too near zero (backlash identification).
    Unloaded,
    /// The instrument measures none of the points.
    Unseen,
}

/// How many random configurations each check rejected: what a user needs to
/// know when too few candidates are left.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rejections {
    /// Configurations drawn.
    pub tried: usize,
    /// Kept.
    pub kept: usize,
    /// No motor values.
    pub no_motor_values: usize,
    /// Below the floor, per link.
    pub floor: std::collections::BTreeMap<usize, usize>,
    /// Self-collision, per link pair.
    pub links: std::collections::BTreeMap<(usize, usize), usize>,
    /// A loaded joint unloaded.
    pub unloaded: usize,
    /// No point seen by the instrument.
    pub unseen: usize,
}

impl Rejections {
    /// Counts one configuration's outcome.
    pub fn add(&mut self, r: Option<Rejection>) {
        self.tried += 1;
        match r {
            None => self.kept += 1,
            Some(Rejection::NoMotorValues) => self.no_motor_values += 1,
            Some(Rejection::Collision(Collision::Floor(i))) => {
                *self.floor.entry(i).or_default() += 1
            }
            Some(Rejection::Collision(Collision::Links(i, j))) => {
                *self.links.entry((i, j)).or_default() += 1
            }
            Some(Rejection::Unloaded) => self.unloaded += 1,
            Some(Rejection::Unseen) => self.unseen += 1,
        }
    }

    /// Configurations that self-collide.
    pub fn self_collisions(&self) -> usize {
        self.links.values().sum()
    }

    /// Configurations below the floor.
    pub fn below_floor(&self) -> usize {
        self.floor.values().sum()
    }

    /// One sentence: how many failed which check, with the link pair most
    /// often at fault (`link_names[i]` names capsule `i`), e.g. `of 5000
    /// random configurations 812 are kept; 3901 self-collide (most often
    /// link2 with link4: 2210), 287 reach below the floor (most often link3),
    /// 0 are seen by no instrument`.
    pub fn describe(&self, link_names: &[String]) -> String {
        let name = |i: usize| {
            link_names
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("link {}", i + 1))
        };
        let mut parts = vec![format!(
            "of {} random configurations {} {} kept",
            self.tried,
            self.kept,
            if self.kept == 1 { "is" } else { "are" }
        )];
        let sc = self.self_collisions();
        if sc > 0 {
            let ((i, j), n) = self
                .links
                .iter()
                .max_by_key(|(k, n)| (**n, std::cmp::Reverse(**k)))
                .map(|(k, n)| (*k, *n))
                .unwrap_or(((0, 0), 0));
            parts.push(format!(
                "{sc} self-collide as capsules (most often {} with {}: {n})",
                name(i),
                name(j)
            ));
        }
        let fl = self.below_floor();
        if fl > 0 {
            let (i, _) = self
                .floor
                .iter()
                .max_by_key(|(k, n)| (**n, std::cmp::Reverse(**k)))
                .map(|(k, n)| (*k, *n))
                .unwrap_or((0, 0));
            parts.push(format!(
                "{fl} reach below the floor (most often {})",
                name(i)
            ));
        }
        if self.no_motor_values > 0 {
            parts.push(format!("{} have no motor values", self.no_motor_values));
        }
        if self.unloaded > 0 {
            parts.push(format!(
                "{} leave a loaded joint unloaded (backlash identification)",
                self.unloaded
            ));
        }
        parts.push(format!(
            "{} collision free but no point seen by the instrument",
            self.unseen
        ));
        parts.join(", ")
    }
}

/// Draws up to `tries` random configurations and keeps those that satisfy
/// `rules`, with how many configurations each check rejected; the
/// observations carry the motor values and mark which points would be
/// measured (`Some(predicted position)`). The configurations are drawn
/// first, in order (the draws do not depend on the checks), then checked in
/// parallel; the kept ones stay in draw order, so the pool does not depend
/// on the thread count.
pub fn candidates_counted(
    model: &KinematicModel,
    p: &[f64],
    rules: &CandidateRules<'_>,
    tries: usize,
    rng: &mut impl Rng,
) -> (Vec<Observation>, Rejections) {
    use rayon::prelude::*;
    let n = model.chain.dof();
    let exempt: Vec<bool> = (0..n)
        .map(|i| !model.statics.masses.is_empty() && never_loaded(model, p, i))
        .collect();
    let drawn: Vec<Vec<f64>> = (0..tries)
        .map(|_| random_configuration(model.chain.joints.iter().map(|j| j.limits), rng))
        .collect();
    let checked: Vec<std::result::Result<Observation, Rejection>> = drawn
        .par_iter()
        .map(|q| candidate(model, p, rules, &exempt, q))
        .collect();
    let mut counts = Rejections::default();
    let mut kept = Vec::new();
    for c in checked {
        match c {
            Ok(o) => {
                counts.add(None);
                kept.push(o);
            }
            Err(r) => counts.add(Some(r)),
        }
    }
    (kept, counts)
}

/// Configuration `q` as a candidate, if it satisfies `rules` (`exempt`:
/// the joints that never carry a load), else the first check it fails.
fn candidate(
    model: &KinematicModel,
    p: &[f64],
    rules: &CandidateRules<'_>,
    exempt: &[bool],
    q: &[f64],
) -> std::result::Result<Observation, Rejection> {
    let n = model.chain.dof();
    let h = model
        .nominal_motor_values(q)
        .ok_or(Rejection::NoMotorValues)?;
    let caps = link_capsules(model, p, &h, rules.link_radius);
    if let Some(c) = collision(&caps, rules.floor_z) {
        return Err(Rejection::Collision(c));
    }
    if rules.loaded && !model.statics.masses.is_empty() {
        let loads = model.loads(&h);
        let ok = (0..n).all(|i| {
            let t = model.statics.typical_load[i];
            // Joints that never carry a load (vertical axes) are not required to.
            exempt[i] || loads.joint[i].abs() >= model.statics.backlash_threshold * t
        });
        if !ok {
            return Err(Rejection::Unloaded);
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
        return Err(Rejection::Unseen);
    }
    Ok(Observation {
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
        assert!(
            collision(&caps, 0.0).is_none(),
            "zero position is collision free"
        );
        // Forearm folded down onto the upper arm (a3 = +90° turns it from +x to −z).
        let h = m
            .nominal_motor_values(&[0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
            .unwrap();
        assert!(collision(&link_capsules(&m, &p, &h, 0.1), 0.0).is_some());
        // Arm pitched down into the floor.
        let h = m
            .nominal_motor_values(&[0.0, -2.2, 0.5, 0.0, 0.0, 0.0])
            .unwrap();
        assert!(collision(&link_capsules(&m, &p, &h, 0.1), 0.0).is_some());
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
        let c = candidates_counted(&m, &p, &rules, 400, &mut rng).0;
        assert!(c.len() > 20 && c.len() < 400, "{} of 400 kept", c.len());
        for o in &c {
            assert!(collision(&link_capsules(&m, &p, &o.q, 0.1), 0.0).is_none());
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
            pool.install(|| candidates_counted(&m, &p, &rules, 400, &mut rng).0)
        };
        let (one, four) = (on(1), on(4));
        assert_eq!(one.len(), c.len());
        for (a, b) in one.iter().zip(&four).chain(one.iter().zip(&c)) {
            assert_eq!((&a.q, &a.points), (&b.q, &b.points));
        }
    }

    /// The breakdown names each check's count and the pair most at fault.
    #[test]
    fn rejections_say_which_check_failed() {
        let mut r = Rejections::default();
        for _ in 0..3 {
            r.add(Some(Rejection::Collision(Collision::Links(2, 5))));
        }
        r.add(Some(Rejection::Collision(Collision::Links(0, 3))));
        r.add(Some(Rejection::Collision(Collision::Floor(2))));
        r.add(Some(Rejection::Unseen));
        r.add(None);
        let names: Vec<String> = (1..=6).map(|i| format!("link{i}")).collect();
        assert_eq!(
            r.describe(&names),
            "of 7 random configurations 1 is kept, 4 self-collide as capsules (most often link3 with link6: 3), 1 reach below the floor (most often link3), 1 collision free but no point seen by the instrument"
        );
    }

    /// A spherical wrist: links three apart meeting through zero-length
    /// links touch as capsules there, as links two apart do; they are not a
    /// self-collision (the IRB 120 URDF's forearm and flange link collided
    /// in 368 of 400 configurations at radius 0.04 m).
    #[test]
    fn links_meeting_through_a_spherical_wrist_do_not_collide() {
        let c = |a: [f64; 3], b: [f64; 3]| Capsule {
            a: Point3::from(a),
            b: Point3::from(b),
            radius: 0.04,
        };
        let caps = vec![
            c([0.0, 0.0, 0.3], [0.0, 0.0, 0.6]),
            c([0.0, 0.0, 0.6], [0.3, 0.0, 0.6]),
            c([0.3, 0.0, 0.6], [0.3, 0.0, 0.6]),
            c([0.3, 0.0, 0.6], [0.37, 0.0, 0.6]),
        ];
        assert_eq!(collision(&caps, 0.0), None);
        // Folded back onto the first link, the flange link does collide.
        let mut folded = caps.clone();
        folded[3] = c([0.3, 0.0, 0.6], [0.02, 0.0, 0.45]);
        assert_eq!(collision(&folded, 0.0), Some(Collision::Links(0, 3)));
    }
}
