//! Static equilibrium of a serial chain of 1-DOF joints under gravity, with
//! the true robot's passive elements per degree of freedom: a spring with a
//! backlash dead band and dry friction that holds a joint at rest or opposes
//! its sliding. Pure numerics on nalgebra types: the multibody (its forward
//! kinematics and mass data) lives in `sim.rs` and is passed in as a closure.
//!
//! Generalised gravity force of DOF `i` (the bodies `l ≥ i` are the ones it
//! moves; `u_i`, `p_i` its world axis and a point on it; `c_l`, `m_l` the
//! bodies' centres of mass and masses):
//!
//! `Q_i = u_i · ((S_i − M_i p_i) × g)` (revolute), `Q_i = u_i · (M_i g)`
//! (prismatic), with `M_i = Σ_{l≥i} m_l`, `S_i = Σ_{l≥i} m_l c_l`,
//!
//! which is `−∂V/∂q_i` of the potential `V = −Σ m_l g·c_l`. Its derivative
//! (`H = ∂Q/∂q = −∇²V`, symmetric) for `j ≥ i`: a revolute `q_j` moves
//! `c_l` by `u_j × (c_l − p_j)`, a prismatic one by `u_j`, so
//!
//! `H_ij = u_i · ((u_j × (S_j − M_j p_j)) × g)` (both revolute),
//! `H_ij = u_i · ((M_j u_j) × g)` (`i` revolute, `j` prismatic),
//! `H_ij = 0` (`i` prismatic: `Q_i` does not depend on the positions), and
//! `H_ji = H_ij`.
//!
//! The equilibrium `Q(q) + S(q) = 0`, `S_i` the spring force
//! `−k_i (q_i − r_i ∓ b_i)` on a flank (zero inside the band) and the kinetic
//! friction `−s_i f_k` of a sliding joint, is solved by Newton's method on
//! the active pieces (flank, band, held by static friction, sliding), the
//! pieces updated after each step until they and the state stop changing.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector, Point3, Vector3};

/// One degree of freedom at the current configuration (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dof {
    /// Prismatic (else revolute).
    pub prismatic: bool,
    /// Unit axis.
    pub axis: Vector3<f64>,
    /// A point on the axis.
    pub point: Point3<f64>,
    /// Mass (kg) of the body this DOF attaches (the next body of the chain).
    pub mass: f64,
    /// Centre of mass of that body.
    pub com: Point3<f64>,
}

/// The generalised gravity force `Q` and its derivative `H = ∂Q/∂q` of a
/// chain (module docs), written into `q` and `h`.
pub fn gravity(dofs: &[Dof], g: &Vector3<f64>, q: &mut DVector<f64>, h: &mut DMatrix<f64>) {
    let n = dofs.len();
    // Suffix sums M_i, S_i.
    let mut m = vec![0.0; n + 1];
    let mut s = vec![Vector3::zeros(); n + 1];
    for i in (0..n).rev() {
        m[i] = m[i + 1] + dofs[i].mass;
        s[i] = s[i + 1] + dofs[i].com.coords * dofs[i].mass;
    }
    // Per DOF the moment arm vector (S_i − M_i p_i) or the force direction.
    let lever: Vec<Vector3<f64>> = (0..n).map(|i| s[i] - dofs[i].point.coords * m[i]).collect();
    for i in 0..n {
        let d = &dofs[i];
        q[i] = if d.prismatic {
            d.axis.dot(&(g * m[i]))
        } else {
            d.axis.dot(&lever[i].cross(g))
        };
        for j in i..n {
            let e = &dofs[j];
            let hij = if d.prismatic {
                0.0
            } else if e.prismatic {
                d.axis.dot(&(e.axis * m[j]).cross(g))
            } else {
                d.axis.dot(&e.axis.cross(&lever[j]).cross(g))
            };
            h[(i, j)] = hij;
            h[(j, i)] = hij;
        }
    }
}

/// The passive elements of one degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passive {
    /// Spring stiffness (N·m/rad or N/m), > 0.
    pub stiffness: f64,
    /// Spring rest position (the gear output; 0 for a link hinge).
    pub rest: f64,
    /// Half width of the dead band around `rest`, ≥ 0.
    pub backlash: f64,
    /// Static (breakaway) friction, ≥ 0.
    pub static_friction: f64,
    /// Kinetic friction, ≥ 0.
    pub kinetic_friction: f64,
}

/// The result of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// Equilibrium positions per DOF.
    pub q: Vec<f64>,
    /// A sliding joint with friction had its balance behind it (or was
    /// decelerating inside its dead band) and was stopped where it was: its
    /// real stop depends on the energy it still has, so the caller should
    /// step the dynamics on unless that joint is (nearly) at rest.
    pub overshoot: bool,
}

impl Passive {
    /// The spring force at position `q`: `−k (q − r ∓ b)` on a flank, zero
    /// inside the dead band `|q − r| ≤ b`.
    pub fn spring(&self, q: f64) -> f64 {
        let e = q - self.rest;
        if e > self.backlash {
            -self.stiffness * (e - self.backlash)
        } else if e < -self.backlash {
            -self.stiffness * (e + self.backlash)
        } else {
            0.0
        }
    }
}

/// Speed below which a joint with friction counts as stuck (the simulated
/// robot's switch between static and kinetic friction).
pub const STICK_SPEED: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Friction {
    None,
    Held(f64),
    Sliding(f64),
}

/// The equilibrium reached from position `q0` with speeds `qd0` (the state
/// at the switch from the dynamic settle): a joint with friction that is at
/// rest stays where it is while its static friction can hold it; a sliding
/// one comes to rest where the forces balance its kinetic friction, unless
/// that lies behind it (then it is stopped where it is and
/// `Equilibrium::overshoot` is set); a joint inside its dead band moves to
/// the flank its load pushes it to, or hangs inside it where its load
/// vanishes there. `eval(q, Q, H)` writes the
/// generalised gravity force and its derivative at `q`. Returns the
/// equilibrium, or an error if Newton's method does not converge.
pub fn solve(
    q0: &[f64],
    qd0: &[f64],
    passive: &[Passive],
    mut eval: impl FnMut(&[f64], &mut DVector<f64>, &mut DMatrix<f64>),
) -> Result<Equilibrium> {
    let n = q0.len();
    let mut fric: Vec<Friction> = (0..n)
        .map(|i| {
            let p = &passive[i];
            if p.static_friction == 0.0 && p.kinetic_friction == 0.0 {
                Friction::None
            } else if qd0[i].abs() < STICK_SPEED {
                Friction::Held(q0[i])
            } else {
                Friction::Sliding(qd0[i].signum())
            }
        })
        .collect();
    let mut q = q0.to_vec();
    let mut gq = DVector::zeros(n);
    let mut h = DMatrix::zeros(n, n);
    let mut a = DMatrix::zeros(n, n);
    let mut rhs = DVector::zeros(n);
    // Flank (−1, 0, +1) per DOF in this and the previous iteration, and the
    // last step, for the error report.
    let mut flanks = vec![0.0; n];
    let mut previous = vec![0.0; n];
    let mut step = f64::NAN;
    let mut overshoot = false;
    for _ in 0..60 {
        eval(&q, &mut gq, &mut h);
        a.copy_from(&h);
        previous.copy_from_slice(&flanks);
        let mut changed = false;
        for i in 0..n {
            let p = &passive[i];
            let e = q[i] - p.rest;
            let scale = p.stiffness * p.backlash.max(1e-9);
            // The flank the joint is on or is pushed to.
            let flank = if e > p.backlash {
                1.0
            } else if e < -p.backlash {
                -1.0
            } else {
                let push = gq[i]
                    - match fric[i] {
                        Friction::Sliding(s) => s * p.kinetic_friction,
                        _ => 0.0,
                    };
                match fric[i] {
                    Friction::Held(_) => 0.0,
                    Friction::Sliding(s) if push * s <= 0.0 => {
                        // Decelerating inside the band: it stops there.
                        fric[i] = Friction::Held(q[i]);
                        overshoot = true;
                        changed = true;
                        0.0
                    }
                    _ if push.abs() <= 1e-12 * scale => 0.0,
                    // A pendulum whose load vanishes inside the band hangs
                    // there (stable: ∂Q_i/∂q_i < 0), free of its spring.
                    _ if h[(i, i)] < 0.0 && (e - push / h[(i, i)]).abs() <= p.backlash => 0.0,
                    _ => push.signum(),
                }
            };
            flanks[i] = flank;
            let (k, r) = if flank != 0.0 {
                (p.stiffness, p.rest + flank * p.backlash)
            } else {
                (0.0, q[i])
            };
            let spring = -k * (q[i] - r);
            match fric[i] {
                Friction::Held(x) => {
                    a.row_mut(i).fill(0.0);
                    a[(i, i)] = 1.0;
                    rhs[i] = x - q[i];
                }
                _ => {
                    let f = match fric[i] {
                        Friction::Sliding(s) => -s * p.kinetic_friction,
                        _ => 0.0,
                    };
                    if k == 0.0 && h[(i, i)].abs() <= 1e-12 * scale.max(1.0) {
                        // Unloaded and free: stays where it is.
                        a.row_mut(i).fill(0.0);
                        a[(i, i)] = 1.0;
                        rhs[i] = 0.0;
                    } else {
                        a[(i, i)] -= k;
                        rhs[i] = -(gq[i] + spring + f);
                    }
                }
            }
        }
        let Some(delta) = a.clone().lu().solve(&rhs) else {
            return Err(Error::Simulation(
                "static equilibrium: singular stiffness matrix".into(),
            ));
        };
        if delta.iter().any(|x| !x.is_finite()) {
            return Err(Error::Simulation(
                "static equilibrium: non-finite Newton step".into(),
            ));
        }
        for i in 0..n {
            q[i] += delta[i];
        }
        step = delta.amax();
        // Consistency of the friction states at the new point.
        if step < 1e-9 {
            eval(&q, &mut gq, &mut h);
            for i in 0..n {
                let p = &passive[i];
                let spring = p.spring(q[i]);
                match fric[i] {
                    Friction::Held(_) => {
                        let carried = gq[i] + spring;
                        if carried.abs() > p.static_friction {
                            fric[i] = Friction::Sliding(carried.signum());
                            changed = true;
                        }
                    }
                    Friction::Sliding(s) if (q[i] - q0[i]) * s < 0.0 => {
                        // Its balance lies behind it: it stops where it was.
                        fric[i] = Friction::Held(q0[i]);
                        overshoot = true;
                        changed = true;
                    }
                    _ => {}
                }
            }
        }
        if !changed && step < 1e-13 {
            return Ok(Equilibrium { q, overshoot });
        }
    }
    let switching: Vec<usize> = (0..n).filter(|&i| flanks[i] != previous[i]).collect();
    Err(Error::Simulation(format!(
        "static equilibrium: Newton's method did not converge in 60 iterations (last step {step:.1e}; degrees of freedom switching flank: {switching:?})"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3-DOF chain: revolute (y), prismatic (x), revolute (y), bodies off
    /// the axes, at some configuration given by explicit geometry.
    fn chain(q: &[f64]) -> Vec<Dof> {
        // Planar in x–z, rotations about y; explicit forward kinematics.
        let rot = |a: f64, v: Vector3<f64>| {
            nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), a) * v
        };
        let p0 = Point3::new(0.0, 0.0, 0.5);
        let c0 = p0 + rot(q[0], Vector3::new(0.4, 0.1, 0.0));
        // Prismatic along the rotated x axis from p0 + rot(0.8 x).
        let u1 = rot(q[0], Vector3::x());
        let p1 = p0 + rot(q[0], Vector3::new(0.8, 0.0, 0.0)) + u1 * q[1];
        let c1 = p1 + rot(q[0], Vector3::new(0.1, 0.0, 0.05));
        let p2 = p1 + rot(q[0], Vector3::new(0.3, 0.0, 0.0));
        let c2 = p2 + rot(q[0] + q[2], Vector3::new(0.5, 0.0, 0.1));
        vec![
            Dof {
                prismatic: false,
                axis: Vector3::y(),
                point: p0,
                mass: 20.0,
                com: c0,
            },
            Dof {
                prismatic: true,
                axis: u1,
                point: p1,
                mass: 5.0,
                com: c1,
            },
            Dof {
                prismatic: false,
                axis: Vector3::y(),
                point: p2,
                mass: 8.0,
                com: c2,
            },
        ]
    }

    fn potential(q: &[f64], g: &Vector3<f64>) -> f64 {
        chain(q)
            .iter()
            .map(|d| -d.mass * g.dot(&d.com.coords))
            .sum()
    }

    /// `Q = −∂V/∂q` and `H = ∂Q/∂q` against central differences.
    #[test]
    fn gravity_force_and_stiffness_match_finite_differences() {
        let g = Vector3::new(0.3, 0.0, -9.81);
        let q = [0.4, 0.05, -0.7];
        let mut gq = DVector::zeros(3);
        let mut h = DMatrix::zeros(3, 3);
        gravity(&chain(&q), &g, &mut gq, &mut h);
        let eps = 1e-6;
        for j in 0..3 {
            let mut a = q;
            let mut b = q;
            a[j] += eps;
            b[j] -= eps;
            let fd = -(potential(&a, &g) - potential(&b, &g)) / (2.0 * eps);
            assert!(
                (fd - gq[j]).abs() < 1e-6 * (1.0 + gq[j].abs()),
                "Q[{j}] {} vs {fd}",
                gq[j]
            );
            let (mut qa, mut qb) = (DVector::zeros(3), DVector::zeros(3));
            let mut tmp = DMatrix::zeros(3, 3);
            gravity(&chain(&a), &g, &mut qa, &mut tmp);
            gravity(&chain(&b), &g, &mut qb, &mut tmp);
            for i in 0..3 {
                let fd = (qa[i] - qb[i]) / (2.0 * eps);
                assert!(
                    (fd - h[(i, j)]).abs() < 1e-6 * (1.0 + h[(i, j)].abs()),
                    "H[{i},{j}] {} vs {fd}",
                    h[(i, j)]
                );
            }
        }
    }

    fn passive(k: f64, b: f64, fs: f64, fk: f64) -> Vec<Passive> {
        vec![
            Passive {
                stiffness: k,
                rest: 0.2,
                backlash: b,
                static_friction: fs,
                kinetic_friction: fk
            };
            3
        ]
    }

    fn residual(q: &[f64], p: &[Passive], g: &Vector3<f64>) -> Vec<f64> {
        let mut gq = DVector::zeros(3);
        let mut h = DMatrix::zeros(3, 3);
        gravity(&chain(q), g, &mut gq, &mut h);
        (0..3).map(|i| gq[i] + p[i].spring(q[i])).collect()
    }

    fn eval(g: Vector3<f64>) -> impl FnMut(&[f64], &mut DVector<f64>, &mut DMatrix<f64>) {
        move |q, gq, h| gravity(&chain(q), &g, gq, h)
    }

    /// Springs only: the residual vanishes; with backlash each joint sits on
    /// the flank its load pushes it to, from inside the band.
    #[test]
    fn springs_and_backlash_balance_gravity() {
        let g = Vector3::new(0.0, 0.0, -9.81);
        for b in [0.0, 1e-3] {
            let p = passive(2e4, b, 0.0, 0.0);
            let q = solve(&[0.2, 0.2, 0.2], &[0.0; 3], &p, eval(g)).unwrap().q;
            let r = residual(&q, &p, &g);
            for i in 0..3 {
                assert!(r[i].abs() < 1e-9, "b {b}: residual {i} = {}", r[i]);
                // On a flank, not inside the band.
                assert!(
                    (q[i] - 0.2).abs() >= b - 1e-15,
                    "b {b}: joint {i} in the band"
                );
            }
        }
    }

    /// A pendulum whose hanging position lies inside the dead band hangs
    /// there, free of its spring; outside it, it rests on the near flank.
    #[test]
    fn a_pendulum_hangs_inside_its_dead_band() {
        let (m, r, g) = (3.0, 0.4, 9.81);
        let eval = |q: &[f64], gq: &mut DVector<f64>, h: &mut DMatrix<f64>| {
            let dofs = [Dof {
                prismatic: false,
                axis: Vector3::y(),
                point: Point3::origin(),
                mass: m,
                com: Point3::new(-r * q[0].sin(), 0.0, -r * q[0].cos()),
            }];
            gravity(&dofs, &Vector3::new(0.0, 0.0, -g), gq, h);
        };
        let band = |rest: f64| Passive {
            stiffness: 50.0,
            rest,
            backlash: 0.1,
            static_friction: 0.0,
            kinetic_friction: 0.0,
        };
        let q = solve(&[0.05], &[0.0], &[band(0.02)], eval).unwrap().q;
        assert!(q[0].abs() < 1e-15, "{}", q[0]);
        // Hanging point below the band [0.15, 0.35]: on the lower flank,
        // k (θ − 0.15) = −m g r sin θ.
        let q = solve(&[0.3], &[0.0], &[band(0.25)], eval).unwrap().q;
        let res = -m * g * r * q[0].sin() - 50.0 * (q[0] - 0.15);
        assert!(
            res.abs() < 1e-12 && q[0] < 0.15,
            "θ {} residual {res}",
            q[0]
        );
    }

    /// Friction: a joint at rest whose load its static friction can carry
    /// stays; a sliding one stops where the load balances its kinetic
    /// friction; one the static friction cannot hold slides.
    #[test]
    fn friction_holds_or_balances_kinetic_friction() {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let free = passive(2e4, 0.0, 0.0, 0.0);
        let qf = solve(&[0.2; 3], &[0.0; 3], &free, eval(g)).unwrap().q;
        // Held: start 1e-3 off the frictionless equilibrium on joint 0, static
        // friction above the spring force that takes.
        let mut p = free.clone();
        p[0].static_friction = 2e4 * 2e-3;
        p[0].kinetic_friction = 2e4 * 0.5e-3;
        let mut start = qf.clone();
        start[0] += 1e-3;
        let q = solve(&start, &[0.0; 3], &p, eval(g)).unwrap().q;
        assert_eq!(q[0], start[0]);
        // Sliding toward the equilibrium: stops where the spring's pull
        // (the residual without friction) equals f_k, short of it.
        let q = solve(&start, &[-0.1, 0.0, 0.0], &p, eval(g)).unwrap().q;
        let r = residual(&q, &p, &g);
        assert!((r[0] + p[0].kinetic_friction).abs() < 1e-9, "{}", r[0]);
        assert!(q[0] > qf[0] && q[0] < start[0]);
        // Sliding away from it: its balance lies behind, it is stopped where
        // it is and the caller told (it still has energy to spend).
        let e = solve(&start, &[0.1, 0.0, 0.0], &p, eval(g)).unwrap();
        assert_eq!(e.q[0], start[0]);
        assert!(e.overshoot);
        // Static friction too weak to hold 1e-3 of spring wind-up: slides.
        p[0].static_friction = 2e4 * 0.5e-3;
        p[0].kinetic_friction = 2e4 * 0.4e-3;
        let q = solve(&start, &[0.0; 3], &p, eval(g)).unwrap().q;
        let r = residual(&q, &p, &g);
        assert!((r[0] + p[0].kinetic_friction).abs() < 1e-9, "{}", r[0]);
        assert!(q[0] < start[0]);
    }
}
