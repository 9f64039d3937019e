//! The gear model (docs/DESIGN.md §2.2): motor encoder values `h` to joint values `q`,
//!
//! ```text
//! q'_i = Σ_j c_ij h_j                                   transmission and coupling
//! q_i  = q'_i + e_ci cos(a_i) + e_si sin(a_i)           first-order eccentricity
//!             + k_i F_i + b_i s_i                       joint elasticity, backlash
//!             + h_i d_i                                 approach direction (lost motion)
//! ```
//!
//! with `a_i = q'_i` (rotary) or `2π q'_i / λ_i` (prismatic, screw lead `λ`),
//! `F_i` the static load on the joint (torque or force, [`crate::model::statics`])
//! and `s_i = sign(F_i)`, or 0 where `|F_i|` is below the backlash threshold.
//! `d_i ∈ {−1, 0, +1}` is the sign of joint `i`'s last move before the pose
//! (0 where unknown: the first pose of a sequence); `h_i` is half the lost
//! motion (a joint that stops `h` short of its target on the way up and `h`
//! past it on the way down has `h_i = −h`).
//! The zero offsets `f_i0` are the kinematic parameters `θ_i`/`d_i`.

use crate::model::polygon::JointKind;

/// Parameter indices of one joint's gear model.
#[derive(Debug, Clone, PartialEq)]
pub struct GearJoint {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Screw lead (prismatic), for the eccentricity argument.
    pub lead: Option<f64>,
    /// Diagonal transmission coefficient `c_ii`.
    pub ratio: usize,
    /// Coupling coefficients `c_ij`: (motor index j, parameter).
    pub couplings: Vec<(usize, usize)>,
    /// Eccentricity `[e_c, e_s]`, if modelled for this joint.
    pub eccentricity: Option<[usize; 2]>,
    /// Compliance `k_i` (rad/(N·m) or m/N).
    pub compliance: usize,
    /// Backlash `b_i`.
    pub backlash: usize,
    /// Approach-direction (lost-motion) offset `h_i`.
    pub approach: usize,
}

/// The gear model of all joints.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Gear {
    /// One entry per joint.
    pub joints: Vec<GearJoint>,
}

impl GearJoint {
    /// `q'_i` at parameters `p` and encoder values `h`.
    #[inline]
    pub fn transmitted(&self, i: usize, p: &[f64], h: &[f64]) -> f64 {
        let mut v = p[self.ratio] * h[i];
        for &(m, c) in &self.couplings {
            v += p[c] * h[m];
        }
        v
    }

    /// Eccentricity argument and its derivative with respect to `q'`.
    #[inline]
    fn argument(&self, qt: f64) -> (f64, f64) {
        match (self.kind, self.lead) {
            (JointKind::Prismatic, Some(l)) => {
                let f = std::f64::consts::TAU / l;
                (qt * f, f)
            }
            _ => (qt, 1.0),
        }
    }
}

impl Gear {
    /// Whether `pred` holds for any gear parameter (ratio, coupling,
    /// eccentricity, compliance, backlash, approach) of any joint.
    pub fn any_parameter(&self, pred: impl Fn(usize) -> bool) -> bool {
        self.joints.iter().any(|g| {
            [g.ratio, g.compliance, g.backlash, g.approach]
                .into_iter()
                .any(&pred)
                || g.couplings.iter().any(|c| pred(c.1))
                || g.eccentricity.is_some_and(|e| e.into_iter().any(&pred))
        })
    }

    /// Joint values `q` from encoder values `h`, loads `load`, backlash
    /// signs `sign` and approach directions `dir` (empty: all unknown, 0);
    /// if `deriv` is given, it receives per joint the pairs
    /// (parameter, ∂q_i/∂parameter) of every gear parameter.
    #[allow(clippy::too_many_arguments)]
    pub fn joint_values(
        &self,
        p: &[f64],
        h: &[f64],
        load: &[f64],
        sign: &[f64],
        dir: &[f64],
        q: &mut [f64],
        mut deriv: Option<&mut Vec<Vec<(usize, f64)>>>,
    ) {
        if let Some(d) = deriv.as_deref_mut() {
            d.resize(self.joints.len(), Vec::new());
        }
        for (i, g) in self.joints.iter().enumerate() {
            let qt = g.transmitted(i, p, h);
            let di_sign = dir.get(i).copied().unwrap_or(0.0);
            let mut v = qt + p[g.compliance] * load[i] + p[g.backlash] * sign[i];
            if di_sign != 0.0 {
                v += p[g.approach] * di_sign;
            }
            let mut dq_dqt = 1.0;
            let mut ecc = None;
            if let Some([ec, es]) = g.eccentricity
                && (deriv.is_some() || p[ec] != 0.0 || p[es] != 0.0)
            {
                let (a, da) = g.argument(qt);
                let (s, c) = a.sin_cos();
                v += p[ec] * c + p[es] * s;
                dq_dqt += (-p[ec] * s + p[es] * c) * da;
                ecc = Some((ec, es, c, s));
            }
            q[i] = v;
            if let Some(d) = deriv.as_deref_mut() {
                let di = &mut d[i];
                di.clear();
                di.push((g.ratio, h[i] * dq_dqt));
                for &(m, c) in &g.couplings {
                    di.push((c, h[m] * dq_dqt));
                }
                if let Some((ec, es, c, s)) = ecc {
                    di.push((ec, c));
                    di.push((es, s));
                }
                di.push((g.compliance, load[i]));
                di.push((g.backlash, sign[i]));
                di.push((g.approach, di_sign));
            }
        }
    }
}
