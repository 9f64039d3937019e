//! Fixtures shared by the unit tests: robot descriptions written once.

/// A 6R arm with a parallel pair (j2, j3), a prismatic joint after a rotary
/// one and a rotary one after a prismatic one are covered by the robots below.
pub const SIX_R: &str = r#"
name = "six"
[[joints]]
name = "j1"
type = "revolute"
point = [0, 0, 0.75]
direction = [0, 0, 1]
[[joints]]
name = "j2"
type = "revolute"
point = [0.35, 0, 0.75]
direction = [0, 1, 0]
[[joints]]
name = "j3"
type = "revolute"
point = [0.35, 0, 2.0]
direction = [0, 1, 0]
[[joints]]
name = "j4"
type = "revolute"
point = [1.0, 0, 2.055]
direction = [1, 0, 0]
[[joints]]
name = "j5"
type = "revolute"
point = [1.45, 0, 2.055]
direction = [0, 1, 0]
[[joints]]
name = "j6"
type = "revolute"
point = [1.68, 0, 2.055]
direction = [1, 0, 0]
[[tool]]
name = "tcp"
point = [1.93, 0.05, 2.1]
[[tool]]
name = "r2"
point = [1.8, -0.1, 2.2]
"#;

pub const MIXED: &str = r#"
name = "mixed"
[[joints]]
name = "lift"
type = "prismatic"
point = [0.1, 0.0, 0.3]
direction = [0.05, 0, 1]
[[joints]]
name = "r1"
type = "revolute"
point = [0.2, 0.1, 0.6]
direction = [0, 0, 1]
[[joints]]
name = "slide"
type = "prismatic"
point = [0.6, 0.1, 0.6]
direction = [0.02, 0.01, 1]
[[joints]]
name = "r2"
type = "revolute"
point = [0.6, 0.1, 0.4]
direction = [0, 1, 0.1]
[[joints]]
name = "r3"
type = "revolute"
point = [0.7, 0.1, 0.4]
direction = [1, 0, 0]
[[tool]]
name = "tcp"
point = [0.9, 0.15, 0.35]
"#;

/// A SCARA-like RRPR whose last but one joint is prismatic, and an RRP
/// ending with a prismatic joint.
pub const SCARA: &str = r#"
name = "scara"
[[joints]]
name = "j1"
type = "revolute"
point = [0, 0, 0.4]
direction = [0, 0, 1]
[[joints]]
name = "j2"
type = "revolute"
point = [0.45, 0, 0.4]
direction = [0, 0, 1]
[[joints]]
name = "j3"
type = "prismatic"
point = [0.8, 0, 0.4]
direction = [0, 0, -1]
[[joints]]
name = "j4"
type = "revolute"
point = [0.8, 0, 0.4]
direction = [0, 0, -1]
[[tool]]
name = "tcp"
point = [0.85, 0.02, 0.2]
"#;

pub const RRP: &str = r#"
name = "rrp"
[[joints]]
name = "j1"
type = "revolute"
point = [0, 0, 0.3]
direction = [0, 0, 1]
[[joints]]
name = "j2"
type = "revolute"
point = [0, 0, 0.5]
direction = [0, 1, 0]
[[joints]]
name = "j3"
type = "prismatic"
point = [0.2, 0, 0.5]
direction = [1, 0, 0]
[[tool]]
name = "tcp"
point = [0.6, 0.05, 0.5]
"#;

/// The 6R arm with masses, payload, a wrist coupling and stiffness.
pub fn six_r_masses() -> String {
    let mut s = SIX_R.replacen(
        "[[tool]]",
        r#"[payload]
mass = 60.0
cog = [2.0, 0.0, 2.05]

[[coupling]]
joint = "j5"
motor = "j4"
value = 0.0125

[[coupling]]
joint = "j6"
motor = "j4"
value = -0.004

[[tool]]"#,
        1,
    );
    let bodies = [
        ("j1", 300.0, [0.1, 0.0, 0.6]),
        ("j2", 200.0, [0.35, -0.1, 1.4]),
        ("j3", 150.0, [0.7, 0.0, 2.05]),
        ("j4", 40.0, [1.3, 0.0, 2.055]),
        ("j5", 20.0, [1.5, 0.0, 2.055]),
        ("j6", 5.0, [1.7, 0.0, 2.055]),
    ];
    for (name, m, c) in bodies {
        let key = format!("name = \"{name}\"\ntype = \"revolute\"\n");
        s = s.replace(
            &key,
            &format!(
                "{key}stiffness = 2e6\nbody = {{ mass = {m}, cog = [{}, {}, {}] }}\n",
                c[0], c[1], c[2]
            ),
        );
    }
    s
}

/// The SCARA with masses, a screw lead and the spline coupling j3 ← motor 4.
pub fn scara_masses() -> String {
    SCARA
        .replace(
            "name = \"j1\"\ntype = \"revolute\"\n",
            "name = \"j1\"\ntype = \"revolute\"\nbody = { mass = 12.0, cog = [0.2, 0.0, 0.45] }\n",
        )
        .replace(
            "name = \"j2\"\ntype = \"revolute\"\n",
            "name = \"j2\"\ntype = \"revolute\"\nbody = { mass = 8.0, cog = [0.65, 0.0, 0.45] }\n",
        )
        .replace(
            "name = \"j3\"\ntype = \"prismatic\"\n",
            "name = \"j3\"\ntype = \"prismatic\"\nlead = 0.02\nstiffness = 1e7\nbody = { mass = 2.0, cog = [0.8, 0.0, 0.3] }\n",
        )
        .replace(
            "[[tool]]",
            "[payload]\nmass = 5.0\ncog = [0.82, 0.0, 0.2]\n\n[[coupling]]\njoint = \"j3\"\nmotor = \"j4\"\nvalue = 0.0032\n\n[[tool]]",
        )
}

/// A 2R arm (vertical then horizontal axis), one measured point.
pub const RR: &str = r#"
name = "rr"
[[joints]]
name = "a"
type = "revolute"
point = [0, 0, 0]
direction = [0, 0, 1]
[[joints]]
name = "b"
type = "revolute"
point = [0, 0, 0.5]
direction = [0, 1, 0]
[[tool]]
name = "tcp"
point = [1, 0, 0.5]
"#;

/// The 2R arm with a prismatic second joint along x.
pub fn rp() -> String {
    RR.replace("name = \"rr\"", "name = \"rp\"").replacen(
        "type = \"revolute\"\npoint = [0, 0, 0.5]\ndirection = [0, 1, 0]",
        "type = \"prismatic\"\npoint = [0, 0, 0.5]\ndirection = [1, 0, 0]",
        1,
    )
}
