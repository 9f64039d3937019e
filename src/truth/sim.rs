//! `SimRobot`: one rapier3d-f64 multibody per robot (the only module that sees
//! rapier and glam types; everything else uses nalgebra).
//!
//! Gear compliance is a passive implicit joint spring (`MultibodyJoint::
//! set_spring`) whose rest position is the gear output, switched every step
//! between the two backlash flanks: with `|q − g| > b` the spring pulls toward
//! `g ± b`, inside the dead band the joint is free. Stick-slip is the
//! multibody's dry joint friction, switched every step between its static and
//! kinetic values. The robot settles until every joint speed is below a
//! threshold; a non-finite state, an exploding speed or the step cap is an
//! error for that pose.

use super::equilibrium;
use crate::error::{Error, Result};
use crate::model::polygon::JointKind;
use nalgebra::{Point3, Vector3};
use rapier3d_f64::prelude::*;

/// One joint of the simulated robot.
#[derive(Debug, Clone, PartialEq)]
pub struct SimJoint {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// A point on the true axis at the zero position (m, world frame).
    pub point: Point3<f64>,
    /// Unit direction of the true axis at the zero position.
    pub direction: Vector3<f64>,
    /// Gear stiffness (N·m/rad or N/m), > 0.
    pub stiffness: f64,
    /// Half width of the backlash dead band (rad or m), ≥ 0.
    pub backlash: f64,
    /// Static (breakaway) friction torque or force, ≥ 0.
    pub static_friction: f64,
    /// Kinetic friction torque or force, ≤ static.
    pub kinetic_friction: f64,
}

/// A rigid body's mass data (world frame at the zero position).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimBody {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of gravity (m).
    pub cog: Point3<f64>,
    /// Principal inertia about the centre of gravity (kg·m²), axes of the world frame.
    pub inertia: Vector3<f64>,
}

/// The true gear: motor encoder values `h` to the spring rest positions,
/// `g_i = Σ_j c_ij h_j + δ_i + e_ci cos a_i + e_si sin a_i
///        + Σ_{m≥2} (c_im cos m a_i + s_im sin m a_i)` (`q'_i = Σ_j c_ij h_j`,
/// `a_i = q'_i`, or `2π q'_i / lead` for a screw), `δ_i` the true zero
/// offset. The first harmonic is the eccentricity the full model has; the
/// higher ones (`harmonics`: the transmission error of the gear stages,
/// which no model code fits) are the truth's alone.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueGear {
    /// The true coefficient matrix `C` (row-major, n × n).
    pub c: Vec<Vec<f64>>,
    /// True zero offsets (rad or m).
    pub offset: Vec<f64>,
    /// True eccentricity `[e_c, e_s]` per joint.
    pub eccentricity: Vec<[f64; 2]>,
    /// Screw leads (prismatic joints), for the eccentricity argument.
    pub lead: Vec<Option<f64>>,
    /// Per joint, the coefficients `[c_m, s_m]` of harmonics `m = 2, 3, …`
    /// of the transmission error (empty: none).
    pub harmonics: Vec<Vec<[f64; 2]>>,
}

impl TrueGear {
    /// Identity gear for `n` joints.
    pub fn identity(n: usize) -> TrueGear {
        TrueGear {
            c: (0..n)
                .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
                .collect(),
            offset: vec![0.0; n],
            eccentricity: vec![[0.0; 2]; n],
            lead: vec![None; n],
            harmonics: vec![Vec::new(); n],
        }
    }

    /// Spring rest positions for encoder values `h`.
    pub fn output(&self, h: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let qt: f64 = self.c[i].iter().zip(h).map(|(c, h)| c * h).sum();
            let a = match self.lead[i] {
                Some(l) => std::f64::consts::TAU * qt / l,
                None => qt,
            };
            let [ec, es] = self.eccentricity[i];
            let higher: f64 = self.harmonics.get(i).map_or(0.0, |hs| {
                hs.iter()
                    .enumerate()
                    .map(|(m, [c, s])| {
                        let ma = (m + 2) as f64 * a;
                        c * ma.cos() + s * ma.sin()
                    })
                    .sum()
            });
            *o = qt
                + self.offset[i]
                + if ec != 0.0 || es != 0.0 {
                    ec * a.cos() + es * a.sin()
                } else {
                    0.0
                }
                + higher;
        }
    }
}

/// Lumped link compliance (docs/DESIGN.md §4): the link is split at `split` into two
/// bodies joined by three compliant revolute hinges in series at that point
/// (the two bending axes and the torsion axis, the beam direction). With the hinge at the
/// middle of a link of length `L` and bending stiffness `k_b = 3 EI / (4 L)`,
/// a force at the link's end deflects it by exactly `F L³ / (3 EI)`, the
/// cantilever's value; an end moment by `2 M L² / (3 EI)`, 33 % more than the
/// beam's `M L² / (2 EI)` (the lumping error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkFlex {
    /// Split point at the zero position (world frame).
    pub split: Point3<f64>,
    /// Unit beam direction at the zero position.
    pub axis: Vector3<f64>,
    /// Bending stiffness of the hinge (N·m/rad), both bending axes.
    pub bending: f64,
    /// Torsion stiffness of the hinge (N·m/rad).
    pub torsion: f64,
}

impl LinkFlex {
    /// The hinge of a uniform beam from `start` to `end` with bending rigidity
    /// `ei` and torsion rigidity `gj` (N·m²): middle split, `k_b = 3 EI/(4 L)`,
    /// `k_t = GJ / L`.
    pub fn beam(start: Point3<f64>, end: Point3<f64>, ei: f64, gj: f64) -> LinkFlex {
        let l = (end - start).norm();
        LinkFlex {
            split: Point3::from((start.coords + end.coords) / 2.0),
            axis: (end - start) / l,
            bending: 3.0 * ei / (4.0 * l),
            torsion: gj / l,
        }
    }
}

/// Everything the simulation needs: the true robot.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSpec {
    /// Per joint, the compliance of the link it moves (`None`: rigid).
    pub flex: Vec<Option<LinkFlex>>,
    /// The true gear (motor encoder values to joint spring references).
    pub gear: TrueGear,
    /// Joints from base to tip.
    pub joints: Vec<SimJoint>,
    /// Per joint, the body it moves (the payload is merged into the last).
    pub bodies: Vec<SimBody>,
    /// Measured points at the zero position (m, world frame), on the last body.
    pub tools: Vec<Point3<f64>>,
    /// Gravity (m/s²).
    pub gravity: Vector3<f64>,
    /// Time step (s).
    pub dt: f64,
    /// Settled when every joint speed is below this (rad/s or m/s).
    pub settle_speed: f64,
    /// Step cap for one settle.
    pub max_steps: usize,
    /// Once every generalised speed is below this (rad/s or m/s), the settle
    /// switches from time stepping to the static equilibrium with the
    /// friction and backlash states of that moment (`equilibrium::solve`);
    /// 0 settles by time stepping alone.
    pub static_below: f64,
}

/// A settled state.
#[derive(Debug, Clone, PartialEq)]
pub struct Settled {
    /// Joint positions (rad or m) from the zero position.
    pub q: Vec<f64>,
    /// World positions of the measured points (m).
    pub tools: Vec<Point3<f64>>,
    /// Steps taken.
    pub steps: usize,
}

/// A simulation error with where it happened appended.
fn within(e: Error, at: &str) -> Error {
    match e {
        Error::Simulation(m) => Error::Simulation(format!("{m} ({at})")),
        other => other,
    }
}

fn v(x: &Vector3<f64>) -> Vector {
    Vector::new(x.x, x.y, x.z)
}

/// The simulated robot.
pub struct SimRobot {
    world: PhysicsWorld,
    spec: SimSpec,
    /// Per joint, the most distal body it moves (the far half of a compliant link).
    bodies: Vec<RigidBodyHandle>,
    /// Per joint, the body whose origin is its axis point (the near half of a
    /// compliant link).
    joint_bodies: Vec<RigidBodyHandle>,
    joint: MultibodyJointHandle,
    /// Multibody link id of every joint.
    joint_link: Vec<usize>,
    /// Hinges of the compliant links, one per bending or torsion axis:
    /// (multibody link id, stiffness, damping).
    hinges: Vec<(usize, f64, f64)>,
    /// Origins of `bodies` at the zero position (world): the joint axis
    /// points, the split point for a compliant link.
    origins: Vec<Point3<f64>>,
    /// Gear output (spring reference without backlash) per joint.
    gear: Vec<f64>,
    /// Motor encoder values (the bench's own state).
    motors: Vec<f64>,
    /// Joint positions and speeds after the last step.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Damping per joint (near critical for the joint's own mode).
    damping: Vec<f64>,
    /// Per multibody link (index = link id, 0 the fixed base): the axis of
    /// its degree of freedom at the zero position (world) and its kind.
    dof_axes: Vec<(Vector3<f64>, JointKind)>,
}

impl SimRobot {
    /// Builds the multibody: a fixed base, one dynamic body per joint with its
    /// frame at the joint's axis point (axes parallel to the world at the zero
    /// position), no colliders.
    pub fn new(spec: SimSpec) -> Result<SimRobot> {
        check_spec(&spec)?;
        let n = spec.joints.len();
        let mut world = new_world(&spec);
        let built = build_chain(&mut world, &spec)?;
        let joint = built
            .last_joint
            .ok_or_else(|| Error::Simulation("no joint".into()))?;
        let damping = joint_damping(&spec);
        let link_of =
            |h: MultibodyJointHandle| world.multibody_joints.get(h).map(|(_, l)| l).unwrap_or(0);
        let joint_handles = &built.joint_handles;
        let hinge_handles = &built.hinge_handles;
        let axes = &built.axes;
        let joint_link: Vec<usize> = joint_handles.iter().map(|&(h, _, _)| link_of(h)).collect();
        let n_links = 1 + joint_handles.len() + hinge_handles.len();
        let mut dof_axes = vec![(Vector3::zeros(), JointKind::Revolute); n_links];
        for &(h, a, kind) in joint_handles.iter().chain(axes) {
            if let Some(slot) = dof_axes.get_mut(link_of(h)) {
                *slot = (a, kind);
            }
        }
        let hinges: Vec<(usize, f64, f64)> = hinge_handles
            .iter()
            .map(|&(h, k, c)| (link_of(h), k, c))
            .collect();
        let mut gear = vec![0.0; n];
        spec.gear.output(&vec![0.0; n], &mut gear);
        let mut r = SimRobot {
            joint_link,
            hinges,
            world,
            gear,
            motors: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            damping,
            dof_axes,
            spec,
            bodies: built.bodies,
            joint_bodies: built.joint_bodies,
            joint,
            origins: built.origins,
        };
        if let Some((mb, _)) = r.world.multibody_joints.get_mut(r.joint) {
            for &(l, k, c) in &r.hinges {
                let Some(link) = mb.link_mut(l) else { continue };
                let id = link.assembly_id();
                link.joint.set_spring(3, k, 0.0);
                mb.damping_mut()[id] = c;
            }
        }
        r.read_state();
        r.apply_gear();
        Ok(r)
    }

    /// Largest generalised speed of the multibody (joints and link hinges).
    fn max_speed(&self) -> f64 {
        self.world
            .multibody_joints
            .get(self.joint)
            .map_or(f64::NAN, |(mb, _)| {
                mb.generalized_velocity()
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()))
            })
    }

    fn dof_axis(kind: JointKind) -> usize {
        match kind {
            JointKind::Revolute => 3,
            JointKind::Prismatic => 0,
        }
    }

    /// Joint positions and speeds from the multibody.
    /// Reads the joint positions and speeds into `self.q`, `self.qd` (no allocation).
    fn read_state(&mut self) {
        let Some((mb, _)) = self.world.multibody_joints.get(self.joint) else {
            self.q.fill(f64::NAN);
            self.qd.fill(f64::NAN);
            return;
        };
        let vel = mb.generalized_velocity();
        for (i, j) in self.spec.joints.iter().enumerate() {
            let link = mb.link(self.joint_link[i]).expect("link");
            self.q[i] = link.joint.coords()[Self::dof_axis(j.kind)];
            self.qd[i] = vel[link.assembly_id()];
        }
    }

    /// Whether the last read state is non-finite or exploding.
    fn diverged(&self) -> bool {
        self.q.iter().chain(&self.qd).any(|x| !x.is_finite())
            || self.qd.iter().any(|x| x.abs() > 1e3)
    }

    /// Sets every joint's spring from its gear output, backlash flank and the
    /// current position; friction from the current speed.
    fn apply_gear(&mut self) {
        let (q, qd) = (&self.q, &self.qd);
        let n = self.spec.joints.len();
        let Some((mb, _)) = self.world.multibody_joints.get_mut(self.joint) else {
            return;
        };
        for i in 0..n {
            let j = &self.spec.joints[i];
            let a = Self::dof_axis(j.kind);
            let e = q[i] - self.gear[i];
            let (k, rest, c) = if e > j.backlash {
                (j.stiffness, self.gear[i] + j.backlash, self.damping[i])
            } else if e < -j.backlash {
                (j.stiffness, self.gear[i] - j.backlash, self.damping[i])
            } else {
                (0.0, self.gear[i], 0.0)
            };
            let link = mb.link_mut(self.joint_link[i]).expect("link");
            let id = link.assembly_id();
            link.joint.set_spring(a, k, rest);
            mb.damping_mut()[id] = c;
            let stuck = qd[i].abs() < 1e-6;
            mb.frictions_mut()[id] = if stuck {
                j.static_friction
            } else {
                j.kinetic_friction
            };
        }
    }

    /// Ends the settle at the static equilibrium from the current state
    /// (`equilibrium::solve`: the friction states — held or sliding — and
    /// the backlash flanks of this moment, gravity from the multibody's own
    /// forward kinematics and mass data), then sets the multibody there at
    /// rest and returns true. Returns false, the state untouched, when a
    /// sliding joint with friction has already passed its balance (where it
    /// stops then depends on the energy it has left: the caller steps on).
    fn static_settle(&mut self) -> Result<bool> {
        let g = Vector3::new(
            self.world.gravity.x,
            self.world.gravity.y,
            self.world.gravity.z,
        );
        let Some((mb, _)) = self.world.multibody_joints.get_mut(self.joint) else {
            return Err(Error::Simulation("the multibody is gone".into()));
        };
        let nl = mb.num_links();
        let n = nl - 1;
        let coordinate =
            |l: &MultibodyLink, kind: JointKind| l.joint.coords()[Self::dof_axis(kind)];
        // A chain of 1-DOF links in assembly order (as built).
        let mut q0 = vec![0.0; n];
        for id in 1..nl {
            let link = mb.link(id).expect("link");
            if link.parent_id() != Some(id - 1) || link.assembly_id() != id - 1 {
                return Err(Error::Simulation(
                    "static equilibrium: the multibody is not a chain in assembly order".into(),
                ));
            }
            q0[id - 1] = coordinate(link, self.dof_axes[id].1);
        }
        let qd0: Vec<f64> = mb.generalized_velocity().iter().copied().collect();
        let mut passive = vec![
            equilibrium::Passive {
                stiffness: 0.0,
                rest: 0.0,
                backlash: 0.0,
                static_friction: 0.0,
                kinetic_friction: 0.0,
            };
            n
        ];
        for (i, j) in self.spec.joints.iter().enumerate() {
            passive[self.joint_link[i] - 1] = equilibrium::Passive {
                stiffness: j.stiffness,
                rest: self.gear[i],
                backlash: j.backlash,
                static_friction: j.static_friction,
                kinetic_friction: j.kinetic_friction,
            };
        }
        for &(l, k, _) in &self.hinges {
            passive[l - 1].stiffness = k;
        }
        let bodies = &self.world.bodies;
        let axes = &self.dof_axes;
        let mut current = q0.clone();
        let mut disp = vec![0.0; n];
        let mut dofs = vec![
            equilibrium::Dof {
                prismatic: false,
                axis: Vector3::zeros(),
                point: Point3::origin(),
                mass: 0.0,
                com: Point3::origin(),
            };
            n
        ];
        let mut set = |mb: &mut Multibody, q: &[f64]| {
            for i in 0..n {
                disp[i] = q[i] - current[i];
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(bodies, false);
            for id in 1..nl {
                let link = mb.link(id).expect("link");
                current[id - 1] = coordinate(link, axes[id].1);
            }
        };
        let solved = equilibrium::solve(&q0, &qd0, &passive, |q, gq, h| {
            set(mb, q);
            for id in 1..nl {
                let link = mb.link(id).expect("link");
                let pose = link.local_to_world();
                let rb = &bodies[link.rigid_body_handle()];
                let a = pose.rotation * v(&axes[id].0);
                let p = pose.translation;
                let c = pose.transform_point(rb.local_center_of_mass());
                dofs[id - 1] = equilibrium::Dof {
                    prismatic: axes[id].1 == JointKind::Prismatic,
                    axis: Vector3::new(a.x, a.y, a.z),
                    point: Point3::new(p.x, p.y, p.z),
                    mass: rb.mass(),
                    com: Point3::new(c.x, c.y, c.z),
                };
            }
            equilibrium::gravity(&dofs, &g, gq, h);
        });
        let q = match solved {
            Ok(e) if !e.overshoot => e.q,
            other => {
                // Back to the state of the step (the solve moved the links).
                set(mb, &q0);
                mb.update_rigid_bodies(&mut self.world.bodies, true);
                return other.map(|_| false);
            }
        };
        set(mb, &q);
        mb.generalized_velocity_mut().fill(0.0);
        let handles: Vec<RigidBodyHandle> = mb.links().map(|l| l.rigid_body_handle()).collect();
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        for h in handles {
            if let Some(rb) = self.world.bodies.get_mut(h) {
                rb.set_linvel(Vector::ZERO, false);
                rb.set_angvel(Vector::ZERO, false);
            }
        }
        self.read_state();
        self.apply_gear();
        Ok(true)
    }

    /// The current motor encoder values.
    pub fn motors(&self) -> &[f64] {
        &self.motors
    }

    /// Moves the motors from their current encoder values to `target` along a
    /// smooth (cosine) motor-space trajectory of `duration` seconds, the
    /// springs following the true gear output, then settles: the approach
    /// direction and the dynamic history matter.
    pub fn move_and_settle(&mut self, target: &[f64], duration: f64) -> Result<Settled> {
        self.move_to(target, duration)?;
        self.settle()
    }

    /// The move of [`SimRobot::move_and_settle`] without the settle: at its end
    /// the motors stand at `target` and the robot is still moving.
    pub fn move_to(&mut self, target: &[f64], duration: f64) -> Result<()> {
        if target.len() != self.motors.len() || target.iter().any(|v| !v.is_finite()) {
            return Err(Error::Simulation(
                "motor targets: wrong count or not finite".into(),
            ));
        }
        let start = self.motors.clone();
        let steps = (duration / self.spec.dt).ceil().max(1.0) as usize;
        for s in 1..=steps {
            let u = 0.5 - 0.5 * (std::f64::consts::PI * s as f64 / steps as f64).cos();
            for i in 0..self.motors.len() {
                self.motors[i] = start[i] + (target[i] - start[i]) * u;
            }
            self.spec.gear.output(&self.motors, &mut self.gear);
            self.step()
                .map_err(|e| within(e, &format!("during the move, at step {s}")))?;
        }
        self.motors.copy_from_slice(target);
        self.spec.gear.output(&self.motors, &mut self.gear);
        Ok(())
    }

    /// One time step with the motors where they stand: the gear model
    /// (flanks, friction state) applied, the world stepped, the state read;
    /// an error if the state is not finite or a speed explodes.
    pub fn step(&mut self) -> Result<()> {
        self.apply_gear();
        self.world.step();
        self.read_state();
        if self.diverged() {
            return Err(Error::Simulation(
                "the simulation diverged (non-finite state or joint speed above 1e3)".into(),
            ));
        }
        Ok(())
    }

    /// The generalised speeds of the multibody: every joint and link hinge
    /// (rad/s, m/s), in the multibody's order.
    pub fn speeds(&self) -> Vec<f64> {
        self.world
            .multibody_joints
            .get(self.joint)
            .map_or_else(Vec::new, |(mb, _)| {
                mb.generalized_velocity().iter().copied().collect()
            })
    }

    /// Steps until settled (every joint speed below the threshold), applying
    /// the gear model before each step.
    pub fn settle(&mut self) -> Result<Settled> {
        // Below the threshold for this many consecutive steps: a joint
        // swinging through a turning point (or floating in its dead band
        // under a tiny load, starting to drift) is not settled.
        const CONSECUTIVE: usize = 5;
        let mut calm = 0;
        for step in 1..=self.spec.max_steps {
            self.step()
                .map_err(|e| within(e, &format!("settling, at step {step}")))?;
            // The largest generalised speed covers the joints and the hinges.
            let speed = self.max_speed();
            if speed < self.spec.settle_speed {
                calm += 1;
            } else {
                calm = 0;
            }
            if self.spec.static_below > 0.0
                && step > 1
                && speed < self.spec.static_below
                && self
                    .static_settle()
                    .map_err(|e| within(e, &format!("settling, after step {step}")))?
            {
                return Ok(Settled {
                    q: self.q.clone(),
                    tools: self.tool_positions(),
                    steps: step,
                });
            }
            if step > 10 && calm >= CONSECUTIVE {
                return Ok(Settled {
                    q: self.q.clone(),
                    tools: self.tool_positions(),
                    steps: step,
                });
            }
        }
        Err(Error::Simulation(format!(
            "the robot did not settle within {} steps (raise simulation.max_steps, or set simulation.static_below above the speeds still left to end the settle at the static equilibrium)",
            self.spec.max_steps
        )))
    }

    /// World positions of the joint axis points, base to tip (the ends of the
    /// links' capsules for lines of sight).
    pub fn link_points(&self) -> Vec<Point3<f64>> {
        self.joint_bodies
            .iter()
            .map(|h| {
                let t = self.world.bodies[*h].position().translation;
                Point3::new(t.x, t.y, t.z)
            })
            .collect()
    }

    /// World positions of the measured points on the last body.
    pub fn tool_positions(&self) -> Vec<Point3<f64>> {
        let n = self.bodies.len();
        let b = &self.world.bodies[self.bodies[n - 1]];
        let pose = b.position();
        self.spec
            .tools
            .iter()
            .map(|t| {
                let local = v(&(t - self.origins[n - 1]));
                let w = pose.transform_point(local);
                Point3::new(w.x, w.y, w.z)
            })
            .collect()
    }
}

/// Rejects a spec the multibody cannot be built from.
fn check_spec(spec: &SimSpec) -> Result<()> {
    let n = spec.joints.len();
    if n == 0 || spec.bodies.len() != n || spec.gear.c.len() != n {
        return Err(Error::Simulation(
            "a joint, a body and a gear row per joint are needed".into(),
        ));
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let joints_ok = spec.joints.iter().all(|j| {
        finite(j.point.coords.as_slice())
            && finite(j.direction.as_slice())
            && j.stiffness > 0.0
            && j.stiffness.is_finite()
            && j.backlash >= 0.0
            && j.static_friction >= 0.0
            && j.kinetic_friction >= 0.0
    });
    let bodies_ok = spec.bodies.iter().all(|b| {
        b.mass > 0.0
            && b.mass.is_finite()
            && finite(b.cog.coords.as_slice())
            && finite(b.inertia.as_slice())
    });
    let ok = spec.dt > 0.0
        && spec.dt.is_finite()
        && finite(spec.gravity.as_slice())
        && joints_ok
        && bodies_ok
        && spec.gear.c.iter().all(|r| finite(r))
        && finite(&spec.gear.offset);
    if !ok {
        return Err(Error::Simulation(
                "the true robot has non-finite or non-physical values (masses and stiffness must be positive)".into(),
            ));
    }
    Ok(())
}

/// The physics world of a spec: gravity, step, solver iterations.
fn new_world(spec: &SimSpec) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = v(&spec.gravity);
    world.integration_parameters.dt = spec.dt;
    // One solver iteration (substep) per step: the implicit springs need no
    // more (the settled state is exact, tested), and each substep rebuilds
    // the multibody mass matrix, the dominant cost (4 by default).
    world.integration_parameters.num_solver_iterations = 1;
    // 100 PGS iterations where there is friction: with 20, a joint held by
    // static friction while another joint's friction constraint couples
    // to it keeps creeping at ~3e-8 rad/s and never settles (measured).
    // Without friction there are no constraints to iterate on.
    let any_friction = spec
        .joints
        .iter()
        .any(|j| j.static_friction > 0.0 || j.kinetic_friction > 0.0);
    world.integration_parameters.num_internal_pgs_iterations = if any_friction { 100 } else { 20 };
    world
}

/// Near-critical damping per joint from its own spring and the inertia it
/// moves at the zero position (distal masses about the axis).
fn joint_damping(spec: &SimSpec) -> Vec<f64> {
    let n = spec.joints.len();
    (0..n)
        .map(|i| {
            let j = &spec.joints[i];
            let inertia: f64 = spec.bodies[i..]
                .iter()
                .map(|b| match j.kind {
                    JointKind::Revolute => {
                        let r = b.cog - j.point;
                        let perp = r - j.direction * r.dot(&j.direction);
                        b.mass * perp.norm_squared() + b.inertia.max()
                    }
                    JointKind::Prismatic => b.mass,
                })
                .sum();
            2.0 * (j.stiffness * inertia.max(1e-9)).sqrt()
        })
        .collect()
}

/// A dynamic body at `o` with its mass at `cog`.
fn insert_body(
    world: &mut PhysicsWorld,
    o: Point3<f64>,
    mass: f64,
    cog: Point3<f64>,
    inertia: Vector3<f64>,
) -> RigidBodyHandle {
    let mp = MassProperties::new(v(&(cog - o)), mass, v(&inertia));
    world.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(v(&o.coords))
            .additional_mass_properties(mp)
            .can_sleep(false),
    )
}

/// The bodies and joints of a built chain.
struct Built {
    bodies: Vec<RigidBodyHandle>,
    joint_bodies: Vec<RigidBodyHandle>,
    origins: Vec<Point3<f64>>,
    joint_handles: Vec<(MultibodyJointHandle, Vector3<f64>, JointKind)>,
    hinge_handles: Vec<(MultibodyJointHandle, f64, f64)>,
    axes: Vec<(MultibodyJointHandle, Vector3<f64>, JointKind)>,
    last_joint: Option<MultibodyJointHandle>,
}

/// Inserts the fixed base, one body and multibody joint per joint, and the
/// link hinges of the compliant links.
fn build_chain(world: &mut PhysicsWorld, spec: &SimSpec) -> Result<Built> {
    let n = spec.joints.len();
    let base = world.insert_body(RigidBodyBuilder::fixed());
    let mut out = Built {
        bodies: Vec::with_capacity(n),
        joint_bodies: Vec::with_capacity(n),
        origins: Vec::with_capacity(n),
        joint_handles: Vec::with_capacity(n),
        hinge_handles: Vec::new(),
        axes: Vec::new(),
        last_joint: None,
    };
    let mut prev = base;
    let mut prev_origin = Point3::origin();
    for (i, (j, b)) in spec.joints.iter().zip(&spec.bodies).enumerate() {
        let o = j.point;
        let flex = spec.flex.get(i).copied().flatten();
        // A split body: half of the mass on each side of the hinge, the
        // first moment (the centre of gravity) kept.
        let (m_a, c_a, m_b, c_b) = match flex {
            Some(f) => {
                let ca = Point3::from((o.coords + f.split.coords) / 2.0);
                let cb = Point3::from(b.cog.coords * 2.0 - ca.coords);
                (0.5 * b.mass, ca, 0.5 * b.mass, cb)
            }
            None => (b.mass, b.cog, 0.0, b.cog),
        };
        let inertia = if flex.is_some() {
            b.inertia * 0.5
        } else {
            b.inertia
        };
        let h = insert_body(world, o, m_a, c_a, inertia);
        out.joint_bodies.push(h);
        let axis = v(&j.direction);
        let anchor1 = v(&(o - prev_origin));
        let mut data: GenericJoint = match j.kind {
            JointKind::Revolute => RevoluteJointBuilder::new(axis)
                .local_anchor1(anchor1)
                .local_anchor2(Vector::ZERO)
                .build()
                .into(),
            JointKind::Prismatic => PrismaticJointBuilder::new(axis)
                .local_anchor1(anchor1)
                .local_anchor2(Vector::ZERO)
                .build()
                .into(),
        };
        // A stiff constraint regularisation (the default 1 MHz leaves a
        // CFM that lets joints held by static friction creep at ~1e-8 rad/s).
        let _ = data.set_softness(SpringCoefficients::new(1e9, 1.0));
        out.last_joint = world.multibody_joints.insert(prev, h, data, true);
        let Some(jh) = out.last_joint else {
            return Err(Error::Simulation("rapier refused a multibody joint".into()));
        };
        out.joint_handles.push((jh, j.direction, j.kind));
        prev = h;
        prev_origin = o;
        if let Some(f) = flex {
            let hb = add_hinges(world, spec, i, (h, o), &f, (m_b, c_b, inertia), &mut out)?;
            prev = hb;
            prev_origin = f.split;
            out.bodies.push(hb);
            out.origins.push(f.split);
        } else {
            out.bodies.push(h);
            out.origins.push(o);
        }
    }
    Ok(out)
}

/// Three 1-DOF hinges in series at the split point of link `i` (bending
/// about two perpendicular axes, then torsion), joined by two
/// massless-in-effect bodies, from body `h` (at joint point `o`); the distal
/// half of the link `(mass, cog, inertia)` is the last body, returned. Not
/// one spherical joint: rapier integrates a spherical joint's spring
/// coordinates from the angular velocity, which is path dependent (a
/// 0.1–0.4 mm TCP drift over a few hundred moves, measured); a revolute
/// joint's angle is exact.
fn add_hinges(
    world: &mut PhysicsWorld,
    spec: &SimSpec,
    i: usize,
    (h, o): (RigidBodyHandle, Point3<f64>),
    f: &LinkFlex,
    (m_b, c_b, inertia): (f64, Point3<f64>, Vector3<f64>),
    out: &mut Built,
) -> Result<RigidBodyHandle> {
    let t_axis = f.axis;
    let u = if t_axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let b1 = t_axis.cross(&u).normalize();
    let b2 = t_axis.cross(&b1);
    let distal: Vec<(f64, Point3<f64>, f64)> = std::iter::once((m_b, c_b, inertia.max()))
        .chain(
            spec.bodies[i + 1..]
                .iter()
                .map(|b| (b.mass, b.cog, b.inertia.max())),
        )
        .collect();
    // Near-critical damping from the distal inertia about each hinge axis.
    let inertia_about = |a: &Vector3<f64>| -> f64 {
        distal
            .iter()
            .map(|(m, c, i)| {
                let r = c - f.split;
                m * (r - a * r.dot(a)).norm_squared() + i
            })
            .sum::<f64>()
            .max(1e-9)
    };
    let stages = [(b1, f.bending), (b2, f.bending), (t_axis, f.torsion)];
    let mut parent = h;
    let mut anchor = f.split - o;
    let mut hb = h;
    for (k, (a, stiff)) in stages.iter().enumerate() {
        hb = if k == 2 {
            insert_body(world, f.split, m_b, c_b, inertia)
        } else {
            insert_body(world, f.split, 1e-6, f.split, Vector3::repeat(1e-9))
        };
        let mut hinge: GenericJoint = RevoluteJointBuilder::new(v(a))
            .local_anchor1(v(&anchor))
            .local_anchor2(Vector::ZERO)
            .build()
            .into();
        let _ = hinge.set_softness(SpringCoefficients::new(1e9, 1.0));
        out.last_joint = world.multibody_joints.insert(parent, hb, hinge, true);
        let Some(hh) = out.last_joint else {
            return Err(Error::Simulation("rapier refused a link hinge".into()));
        };
        out.hinge_handles
            .push((hh, *stiff, 2.0 * (stiff * inertia_about(a)).sqrt()));
        out.axes.push((hh, *a, JointKind::Revolute));
        parent = hb;
        anchor = Vector3::zeros();
    }
    Ok(hb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::KinematicModel;
    use crate::model::robot_toml::parse_toml;

    /// The two ways to settle every physics test runs: time stepping alone,
    /// and the static equilibrium right after the move.
    const SETTLES: [f64; 2] = [0.0, 1e9];

    /// A 2R arm in the vertical plane: horizontal axes (y), links along x.
    const ARM: &str = r#"
name = "arm2"
[[joints]]
name = "a"
type = "revolute"
point = [0, 0, 0.5]
direction = [0, 1, 0]
stiffness = 2e4
body = { mass = 20.0, cog = [0.4, 0.0, 0.5] }
[[joints]]
name = "b"
type = "revolute"
point = [0.8, 0, 0.5]
direction = [0, 1, 0]
stiffness = 1e4
body = { mass = 10.0, cog = [1.2, 0.0, 0.5] }
[[tool]]
name = "tcp"
point = [1.6, 0.0, 0.5]
"#;

    fn spec(backlash: f64, fs: f64, fk: f64) -> (SimSpec, KinematicModel) {
        let poly = parse_toml(ARM, "arm.toml").unwrap();
        let model = KinematicModel::new(poly.clone(), "arm.toml").unwrap();
        let joints = poly
            .joints
            .iter()
            .map(|j| SimJoint {
                kind: j.kind,
                point: j.point,
                direction: j.direction,
                stiffness: 1.0 / j.gear.compliance,
                backlash,
                static_friction: fs,
                kinetic_friction: fk,
            })
            .collect();
        let bodies = poly
            .joints
            .iter()
            .map(|j| {
                let b = j.body.unwrap();
                SimBody {
                    mass: b.mass,
                    cog: b.cog,
                    inertia: Vector3::new(0.1, 0.1, 0.1),
                }
            })
            .collect();
        (
            SimSpec {
                flex: vec![None; 2],
                gear: TrueGear::identity(2),
                joints,
                bodies,
                tools: poly.tools.iter().map(|t| t.point).collect(),
                gravity: poly.gravity,
                dt: 1e-3,
                settle_speed: 1e-10,
                max_steps: 200_000,
                static_below: 0.0,
            },
            model,
        )
    }

    /// Static equilibrium `k (q − g) = τ(q)` by fixed-point iteration on the
    /// calibration model's statics (an independent code path).
    fn equilibrium(model: &KinematicModel, g: &[f64], offset: &[f64]) -> Vec<f64> {
        let k: Vec<f64> = model
            .polygon
            .joints
            .iter()
            .map(|j| 1.0 / j.gear.compliance)
            .collect();
        let mut q = g.to_vec();
        for _ in 0..200 {
            let tau = model.loads(&q).joint;
            for i in 0..q.len() {
                q[i] = g[i] + offset[i] + tau[i] / k[i];
            }
        }
        q
    }

    /// With backlash `b`, the settled joint sits on the flank that carries the
    /// load: `q = g + sign(τ) b + τ/k`.
    #[test]
    fn backlash_follows_the_sign_of_the_load() {
        let b = (1.0f64 / 60.0).to_radians();
        for static_below in SETTLES {
            let (mut s, model) = spec(b, 0.0, 0.0);
            s.static_below = static_below;
            let mut sim = SimRobot::new(s).unwrap();
            for g in [[0.3, -0.5], [-1.2, 2.0]] {
                let st = sim.move_and_settle(&g, 0.5).unwrap();
                let tau = model.loads(&st.q).joint;
                let off: Vec<f64> = tau.iter().map(|t| t.signum() * b).collect();
                let want = equilibrium(&model, &g, &off);
                for i in 0..2 {
                    let err = (st.q[i] - want[i]).abs();
                    assert!(
                        err <= 1e-6 * (want[i] - g[i]).abs(),
                        "joint {i} (static below {static_below}): sim {} want {} (τ {})",
                        st.q[i],
                        want[i],
                        tau[i]
                    );
                }
            }
        }
    }

    /// Stick-slip: with no load (gravity off), a joint approached from below
    /// stops at `g − f_k/k`, from above at `g + f_k/k` (static friction holds it).
    #[test]
    fn stick_slip_depends_on_the_approach_direction() {
        for static_below in [0.0, 1e-3, 1e9] {
            let (mut s, _) = spec(0.0, 3.0, 2.0);
            s.gravity = Vector3::zeros();
            s.static_below = static_below;
            let k: Vec<f64> = s.joints.iter().map(|j| j.stiffness).collect();
            let mut sim = SimRobot::new(s).unwrap();
            // One joint moves at a time: a moving joint drags the stuck ones.
            let g = [0.2, 0.4];
            sim.move_and_settle(&g, 0.5).unwrap();
            for i in 0..2 {
                let mut t = g;
                t[i] = g[i] - 0.1;
                sim.move_and_settle(&t, 0.5).unwrap();
                let below = sim.move_and_settle(&g, 2.0).unwrap();
                t[i] = g[i] + 0.1;
                sim.move_and_settle(&t, 0.5).unwrap();
                let above = sim.move_and_settle(&g, 2.0).unwrap();
                let lag = 2.0 / k[i];
                let (eb, ea) = (below.q[i] - g[i], above.q[i] - g[i]);
                assert!(
                    (eb + lag).abs() < 0.01 * lag,
                    "joint {i} from below (static below {static_below}): {eb:e}, want {:e}",
                    -lag
                );
                assert!(
                    (ea - lag).abs() < 0.01 * lag,
                    "joint {i} from above (static below {static_below}): {ea:e}, want {lag:e}"
                );
                eprintln!(
                    "stick-slip joint {i} (static below {static_below}): from below {eb:e}, from above {ea:e}, ±f_k/k = {lag:e}"
                );
            }
        }
    }

    /// A vertical prismatic joint under load: it settles `m g / k` below its
    /// gear reference (the axis points down, so the load is along +axis).
    #[test]
    fn prismatic_joint_under_load() {
        let spec = SimSpec {
            flex: vec![None],
            gear: TrueGear::identity(1),
            joints: vec![SimJoint {
                kind: JointKind::Prismatic,
                point: Point3::new(0.5, 0.0, 1.0),
                direction: Vector3::new(0.0, 0.0, -1.0),
                stiffness: 2e6,
                backlash: 0.0,
                static_friction: 0.0,
                kinetic_friction: 0.0,
            }],
            bodies: vec![SimBody {
                mass: 12.0,
                cog: Point3::new(0.5, 0.0, 0.8),
                inertia: Vector3::repeat(0.01),
            }],
            tools: vec![Point3::new(0.5, 0.0, 0.7)],
            gravity: Vector3::new(0.0, 0.0, -9.81),
            dt: 1e-3,
            settle_speed: 1e-10,
            max_steps: 100_000,
            static_below: 0.0,
        };
        for static_below in SETTLES {
            let mut spec = spec.clone();
            spec.static_below = static_below;
            let mut sim = SimRobot::new(spec).unwrap();
            let st = sim.move_and_settle(&[0.05], 0.3).unwrap();
            let want = 0.05 + 12.0 * 9.81 / 2e6;
            assert!(
                (st.q[0] - want).abs() <= 1e-6 * (want - 0.05),
                "{} vs {want}",
                st.q[0]
            );
            let tcp_z = 0.7 - st.q[0];
            assert!(
                (st.tools[0].z - tcp_z).abs() < 1e-9,
                "{} vs {tcp_z}",
                st.tools[0].z
            );
        }
    }

    /// A compliant link (lumped hinge, `k_b = 3 EI / (4 L)`) under a tip load
    /// deflects by the cantilever's `F L³ / (3 EI)`; the lumping error is zero
    /// for this load by construction, what remains is the nearly massless
    /// link's own weight and second-order geometry (< 1e-4 relative).
    #[test]
    fn link_compliance_matches_the_beam_formula() {
        let (l, ei, m, g) = (1.0, 1e5, 10.0, 9.81);
        let rigid = 1e12;
        let joint = |p: Point3<f64>| SimJoint {
            kind: JointKind::Revolute,
            point: p,
            direction: Vector3::y(),
            stiffness: rigid,
            backlash: 0.0,
            static_friction: 0.0,
            kinetic_friction: 0.0,
        };
        let root = Point3::new(0.0, 0.0, 1.0);
        let tip = Point3::new(l, 0.0, 1.0);
        let spec = SimSpec {
            flex: vec![Some(LinkFlex::beam(root, tip, ei, ei / 1.3)), None],
            gear: TrueGear::identity(2),
            joints: vec![joint(root), joint(tip)],
            bodies: vec![
                SimBody {
                    mass: 1e-4,
                    cog: Point3::new(0.5 * l, 0.0, 1.0),
                    inertia: Vector3::repeat(1e-8),
                },
                SimBody {
                    mass: m,
                    cog: tip,
                    inertia: Vector3::repeat(1e-4),
                },
            ],
            tools: vec![tip],
            gravity: Vector3::new(0.0, 0.0, -g),
            dt: 1e-3,
            settle_speed: 1e-10,
            max_steps: 200_000,
            static_below: 0.0,
        };
        for static_below in SETTLES {
            let mut spec = spec.clone();
            spec.static_below = static_below;
            let mut sim = SimRobot::new(spec).unwrap();
            let st = sim.move_and_settle(&[0.0, 0.0], 0.1).unwrap();
            let beam = m * g * l.powi(3) / (3.0 * ei);
            let joint_part = m * g * l / rigid * l;
            let sag = 1.0 - st.tools[0].z;
            assert!(
                (sag - beam - joint_part).abs() < 1e-4 * beam,
                "sag {sag:e} m, beam formula {beam:e} m ({} steps)",
                st.steps
            );
            eprintln!(
                "link compliance (static below {static_below}): sag {sag:e} m vs F L³/(3 EI) = {beam:e} m"
            );
        }
    }

    /// A pose that does not settle within the step cap is an error, not a
    /// measurement; non-finite input is refused. (The implicit springs do not
    /// diverge even at 1e12 N·m/rad with dt = 10 ms: tried.)
    #[test]
    fn failures_are_reported() {
        let (mut s, _) = spec(0.0, 0.0, 0.0);
        s.max_steps = 20;
        let mut sim = SimRobot::new(s).unwrap();
        let e = sim
            .move_and_settle(&[1.0, -1.0], 0.01)
            .unwrap_err()
            .to_string();
        assert!(e.contains("did not settle within 20 steps"), "{e}");
        let (mut s, _) = spec(0.0, 0.0, 0.0);
        s.gravity.z = f64::NAN;
        assert!(SimRobot::new(s).is_err());
        let (s, _) = spec(0.0, 0.0, 0.0);
        let mut sim = SimRobot::new(s).unwrap();
        assert!(sim.move_and_settle(&[f64::INFINITY, 0.0], 0.1).is_err());
    }

    /// Same input, same output, bit for bit.
    #[test]
    fn simulation_is_deterministic() {
        let run = || {
            let (s, _) = spec(1e-4, 1.0, 0.5);
            let mut sim = SimRobot::new(s).unwrap();
            sim.move_and_settle(&[0.3, -0.5], 0.3).unwrap();
            sim.move_and_settle(&[-0.2, 0.7], 0.3).unwrap()
        };
        let (a, b) = (run(), run());
        assert_eq!(a, b);
    }

    #[test]
    fn settled_deflection_is_gravity_torque_over_stiffness() {
        for static_below in SETTLES {
            let (mut s, model) = spec(0.0, 0.0, 0.0);
            s.static_below = static_below;
            let mut sim = SimRobot::new(s).unwrap();
            let g = [0.3, -0.5];
            let st = sim.move_and_settle(&g, 0.3).unwrap();
            let want = equilibrium(&model, &g, &[0.0, 0.0]);
            for i in 0..2 {
                let defl = want[i] - g[i];
                let err = (st.q[i] - want[i]).abs();
                assert!(
                    err <= 1e-6 * defl.abs(),
                    "joint {i}: sim {} want {} (deflection {defl:e}), {} steps",
                    st.q[i],
                    want[i],
                    st.steps
                );
            }
            eprintln!(
                "deflection (static below {static_below}): {:?} vs {:?} after {} steps",
                st.q, want, st.steps
            );
        }
    }
}
