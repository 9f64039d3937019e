//! Warnings before any work (issue "Your robot on the bench", item 3): what
//! in a scenario will make the bench slow, empty or silently rigid, found on
//! a small sample of random configurations of the nominal model — a measured
//! point inside a link's capsule (no line of sight reaches it), a truth
//! without masses (the elasticity rows cannot differ from the kinematic
//! ones) or without stiffness (the sampler's rigid fallback), and an
//! instrument that measures a point in under half of the collision-free
//! configurations. The sample has its own stream (`plan.preflight`): the
//! pools and plans do not depend on it.

use crate::measure::{Capsule, segment_distance};
use crate::model::KinematicModel;
use crate::model::chain::PoseFrames;
use crate::model::configuration::random_configuration;
use crate::plan::candidates::{Rejections, collision, link_capsules, never_loaded};
use crate::plan::spec::PlanSpec;
use crate::seeds;
use nalgebra::Point3;

/// Configurations the preflight samples.
pub const SAMPLE: usize = 400;

/// Below this share of the collision-free configurations with a point
/// measured, the instrument is said to see too little.
pub const MIN_SEEN_SHARE: f64 = 0.5;

/// The stiffness (N·m/rad, N/m) the truth sampler gives a joint whose
/// description has none (`truth/sampler.rs`): effectively rigid.
pub const RIGID_STIFFNESS: f64 = 1e8;

/// The name of link capsule `i` (the link joint `i` moves): the description's
/// link name, else `the link of <joint>`.
pub fn link_name(model: &KinematicModel, i: usize) -> String {
    let poly = &model.polygon;
    match poly.links.get(i + 1) {
        Some(l) if !l.is_empty() => l.clone(),
        _ => poly.joints.get(i).map_or_else(
            || format!("link {}", i + 1),
            |j| format!("the link of {}", j.name),
        ),
    }
}

/// Every capsule's link name.
pub fn link_names(model: &KinematicModel) -> Vec<String> {
    (0..model.polygon.joints.len())
        .map(|i| link_name(model, i))
        .collect()
}

/// Distance of `x` from a capsule's axis segment.
fn axis_distance(x: &Point3<f64>, c: &Capsule) -> f64 {
    segment_distance(x, x, &c.a, &c.b)
}

/// The measured points that lie inside another link's capsule in at least
/// 90 % of `configs` (motor values): `(point index, link index, radius)`.
fn hidden_points(
    model: &KinematicModel,
    p: &[f64],
    configs: &[Vec<f64>],
    radius: f64,
) -> Vec<(usize, usize, f64)> {
    let npt = model.chain.tools.len();
    let ncap = model.polygon.joints.len();
    let mut inside = vec![vec![0usize; ncap]; npt];
    let mut pf = PoseFrames::default();
    for h in configs {
        let caps = link_capsules(model, p, h, radius);
        let q = model.nominal_joint_values(h);
        model.chain.frames_into(p, &q, &mut pf);
        for (k, row) in inside.iter_mut().enumerate() {
            let x = model.chain.tool_position(&pf, p, k);
            // The point's own link does not hide it (as the candidates).
            for (j, c) in caps.iter().enumerate().take(caps.len().saturating_sub(1)) {
                if axis_distance(&x, c) < c.radius {
                    row[j] += 1;
                }
            }
        }
    }
    let mut out = Vec::new();
    for (k, row) in inside.iter().enumerate() {
        if let Some((j, _)) = row
            .iter()
            .enumerate()
            .filter(|(_, n)| **n * 10 >= configs.len() * 9 && !configs.is_empty())
            .max_by_key(|(_, n)| **n)
        {
            let r = link_capsules(model, p, &configs[0], radius)[j].radius;
            out.push((k, j, r));
        }
    }
    out
}

/// The warnings of a scenario's cell and planning, before any work (each a
/// line without the `warning: ` prefix). Deterministic: a function of the
/// scenario only.
pub fn warnings<'a>(spec: impl Into<PlanSpec<'a>>) -> Vec<String> {
    let sc = &spec.into();
    let model = sc.model;
    let p = model.params.nominal();
    let radius = sc.cell.measurement.link_radius;
    let mut out = Vec::new();
    let mut rng = seeds::rng(sc.poses.seed, 0, "plan.preflight");
    let drawn: Vec<Vec<f64>> = (0..SAMPLE)
        .filter_map(|_| {
            let q = random_configuration(model.chain.joints.iter().map(|j| j.limits), &mut rng);
            model.nominal_motor_values(&q)
        })
        .collect();
    // 1. Points inside a link's capsule.
    for (k, j, r) in hidden_points(model, &p, &drawn, radius) {
        let given = model.polygon.joints[j]
            .body
            .and_then(|b| b.radius)
            .is_some();
        out.push(format!(
            "{} lies inside {}'s capsule (radius {r} m{}): no line of sight reaches it — move the tool point or set the link's body.radius",
            point_name(model, k),
            link_name(model, j),
            if given {
                ", its body.radius"
            } else {
                ", measurement.link_radius"
            }
        ));
    }
    // 2. Masses and stiffness of the truth.
    let poly = &model.polygon;
    let massless = poly.joints.iter().all(|j| j.body.is_none()) && poly.payload.is_none();
    if massless {
        out.push(
            "the robot description gives no link masses: the true robots carry no gravity load, so joint and link elasticity change nothing and their rows cannot differ from the kinematic ones — give each joint a body = { mass, cog } (bench init estimates them)".into(),
        );
    } else {
        let rigid: Vec<&str> = poly
            .joints
            .iter()
            .enumerate()
            .filter(|(i, j)| {
                j.gear.compliance <= 0.0
                    && sc
                        .cell
                        .tolerances
                        .joint_stiffness
                        .get(*i)
                        .is_none_or(|k| *k <= 0.0)
                    && !never_loaded(model, &p, *i)
                    && model.statics.typical_load.get(*i).is_some_and(|t| *t > 0.0)
            })
            .map(|(_, j)| j.name.as_str())
            .collect();
        if !rigid.is_empty() {
            out.push(format!(
                "joint{} {} carr{} a gravity load but {} no stiffness in the description: the truth uses {RIGID_STIFFNESS:e} N·m/rad (N/m), effectively rigid (truth/sampler.rs) — give joint stiffness (bench init derives it by robot class)",
                if rigid.len() == 1 { "" } else { "s" },
                rigid.join(", "),
                if rigid.len() == 1 { "ies" } else { "y" },
                if rigid.len() == 1 { "has" } else { "have" },
            ));
        }
    }
    // 3. What the instrument sees, of the collision-free configurations.
    let campaign = sc.cell.measuring_setup(0);
    let mut counts = Rejections::default();
    let mut pf = PoseFrames::default();
    for h in &drawn {
        let caps = link_capsules(model, &p, h, radius);
        if let Some(c) = collision(&caps, sc.poses.floor_z) {
            counts.add(Some(crate::plan::candidates::Rejection::Collision(c)));
            continue;
        }
        let q = model.nominal_joint_values(h);
        model.chain.frames_into(&p, &q, &mut pf);
        let seen = (0..model.chain.tools.len()).any(|k| {
            let x = model.chain.tool_position(&pf, &p, k);
            campaign.visible(&x, &caps[..caps.len().saturating_sub(1)])
        });
        counts.add(if seen {
            None
        } else {
            Some(crate::plan::candidates::Rejection::Unseen)
        });
    }
    let free = counts.kept + counts.unseen;
    if free > 0 && (counts.kept as f64) < MIN_SEEN_SHARE * free as f64 {
        out.push(format!(
            "the instrument measures a point in only {:.0} % of {free} collision-free random configurations ({}): move it so it sees more of the workspace, or expect to draw {:.0}× the candidates",
            100.0 * counts.kept as f64 / free as f64,
            counts.describe(&link_names(model)),
            free as f64 / counts.kept.max(1) as f64
        ));
    }
    out
}

/// Measured point `k`'s name, as the model has it.
fn point_name(model: &KinematicModel, k: usize) -> String {
    model
        .polygon
        .tools
        .get(k)
        .map_or_else(|| format!("point{}", k + 1), |t| t.name.clone())
}

#[cfg(test)]
mod tests {
    use super::warnings;
    use crate::scenario::{Scenario, load_text};

    /// A scenario of a bundled robot with two stations 2.5 m in front of it.
    fn scenario(robot: &str, extra: &str) -> Scenario {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let text = format!(
            "robot = \"robots/{robot}\"\nseed = 1\n[measurement]\nsigma_arcsec = 1.0\n{extra}\n\
             [[measurement.stations]]\nposition = [2.5, -1.0, 1.0]\n\
             [[measurement.stations]]\nposition = [2.5, 1.0, 1.0]\n\
             [poses]\nidentification = 60\nverification = 20\n\
             [identify]\ncodes = [\"00001\"]\n"
        );
        load_text(&dir.join("preflight_test.toml"), &text).unwrap()
    }

    /// The IRB 120 TOML's point sits at the flange centre, the end of the
    /// wrist link's capsule: the warning names the point, the link and the
    /// radius, and the instrument then sees nothing; its joints carry loads
    /// and have no stiffness.
    #[test]
    fn a_point_inside_a_capsule_and_a_rigid_truth_are_named() {
        let w = warnings(&scenario("abb_irb120.toml", "link_radius = 0.03"));
        let all = w.join("\n");
        assert!(
            all.contains("tool0 lies inside link5's capsule (radius 0.03 m, measurement.link_radius): no line of sight reaches it"),
            "{all}"
        );
        assert!(
            all.contains("the instrument measures a point in only 0 %"),
            "{all}"
        );
        assert!(
            all.contains("joints joint2, joint3, joint4, joint5, joint6 carry a gravity load but have no stiffness in the description: the truth uses 1e8 N·m/rad"),
            "{all}"
        );
        assert!(!all.contains("no link masses"), "{all}");
    }

    /// A description without masses: the elasticity rows cannot differ.
    #[test]
    fn a_truth_without_masses_is_named() {
        let w = warnings(&scenario("six_axis_kinematic.toml", "link_radius = 0.1"));
        assert!(
            w.iter().any(|m| m.contains("gives no link masses")),
            "{w:?}"
        );
    }

    /// The bundled six-axis scenario warns of nothing.
    #[test]
    fn the_bundled_scenarios_warn_of_nothing() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for f in ["scenarios/six_axis.toml", "scenarios/scara.toml"] {
            let sc = crate::scenario::load(&root.join(f)).unwrap();
            assert_eq!(warnings(&sc), Vec::<String>::new(), "{f}");
        }
    }
}
