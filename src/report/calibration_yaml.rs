//! `calibration.yaml`: the per-joint corrections a robot driver or a
//! controller's mastering tool reads — joint zero offsets, transmission
//! ratios and couplings, compliances, eccentricity, backlash, approach-direction offset — with the
//! registered base frame and the measured points. Written by hand (flat
//! YAML 1.2, every value a number or a list of numbers).

use crate::model::KinematicModel;
use crate::model::polygon::JointKind;
use std::fmt::Write;

/// The YAML text for `model` at `p` under table code `code`.
pub fn calibration_yaml(model: &KinematicModel, p: &[f64], code: &str) -> String {
    let val = |name: &str| {
        model
            .params
            .index_of(name)
            .map(|i| (p[i], model.params.params[i].nominal))
    };
    let num = |v: f64| format!("{v:e}");
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# calbench {} calibration of '{}' (code {code}); SI units (m, rad, N·m).\n# offset: add to the joint's zero (commanded = desired + offset is NOT needed with\n# calibrated.urdf, which already holds the offsets in its joint origins).\n# ratio: joint units per encoder unit; compliance: rad/(N·m) or m/N.",
        env!("CARGO_PKG_VERSION"),
        model.polygon.name
    );
    let _ = writeln!(s, "robot: \"{}\"", model.polygon.name);
    let _ = writeln!(s, "code: \"{code}\"");
    let rf = model.robot_frame(p);
    let o = rf.origin;
    let r = rf.rpy();
    let _ = writeln!(
        s,
        "base_frame:  # robot frame in the measuring frame\n  xyz: [{}, {}, {}]\n  rpy: [{}, {}, {}]",
        num(o.x),
        num(o.y),
        num(o.z),
        num(r[0]),
        num(r[1]),
        num(r[2])
    );
    let _ = writeln!(s, "joints:");
    for (i, (j, g)) in model
        .chain
        .joints
        .iter()
        .zip(&model.gear.joints)
        .enumerate()
    {
        let n = i + 1;
        let offset_name = match j.kind {
            JointKind::Revolute => format!("j{n}.theta"),
            JointKind::Prismatic => format!("j{n}.d"),
        };
        let offset = val(&offset_name).map_or(0.0, |(v, nom)| v - nom);
        let _ = writeln!(s, "  - name: \"{}\"", j.name);
        let _ = writeln!(s, "    offset: {}", num(offset));
        let _ = writeln!(s, "    ratio: {}", num(p[g.ratio]));
        if !g.couplings.is_empty() {
            let _ = writeln!(s, "    couplings:");
            for &(m, k) in &g.couplings {
                let _ = writeln!(
                    s,
                    "      - {{motor: \"{}\", value: {}}}",
                    model.chain.joints[m].name,
                    num(p[k])
                );
            }
        }
        let _ = writeln!(s, "    compliance: {}", num(p[g.compliance]));
        if let Some([c, si]) = g.eccentricity {
            let _ = writeln!(s, "    eccentricity: [{}, {}]", num(p[c]), num(p[si]));
        }
        let _ = writeln!(s, "    backlash: {}", num(p[g.backlash]));
        let _ = writeln!(s, "    approach: {}", num(p[g.approach]));
    }
    let _ = writeln!(
        s,
        "tools:  # measured points in the last joint's frame at q = 0 (robot frame)"
    );
    for t in &model.to_polygon(p).tools {
        let _ = writeln!(
            s,
            "  - name: \"{}\"\n    xyz: [{}, {}, {}]",
            t.name,
            num(t.point.x),
            num(t.point.y),
            num(t.point.z)
        );
    }
    s
}
