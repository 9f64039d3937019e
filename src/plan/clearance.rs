//! Clearance of a plan's poses and of the moves between them, at a margin
//! (`bench plan`): a not yet calibrated arm is off its nominal by up to
//! millimetres, and it moves between the poses, where no pose check looks.
//!
//! A configuration is clear when the nominal link capsules, each grown by
//! the margin `m`, pass `plan::candidates::collision` (no two non-adjacent links overlap,
//! no link but the first below `floor_z`: the floor is kept at `m` too).
//! A joint-space move `q(s) = a + s (b − a)` is clear when its samples
//! are, taken by bisection until no capsule end moves more than `m`
//! between neighbouring samples: the swept capsule between two samples then
//! stays inside the grown capsules of the samples (the capsules move as
//! rigid bodies, each point less than its ends' largest move... to first
//! order; the margin covers the rest).

use crate::measure::Capsule;
use crate::model::KinematicModel;
use crate::plan::candidates::{Collision, collision, link_capsules};

/// Deepest bisection of one move (2^20 samples).
const MAX_DEPTH: u32 = 20;

/// The clearance rules of one robot.
pub struct Clearance<'a> {
    /// The nominal model.
    pub model: &'a KinematicModel,
    /// Capsule radius of a link without `body.radius` (m).
    pub link_radius: f64,
    /// Margin (m).
    pub margin: f64,
    /// Floor height (m).
    pub floor_z: f64,
}

impl Clearance<'_> {
    /// The grown capsules at joint values `q`.
    fn capsules(&self, q: &[f64]) -> Option<Vec<Capsule>> {
        let h = self.model.nominal_motor_values(q)?;
        let p = self.model.params.nominal();
        Some(
            link_capsules(self.model, &p, &h, self.link_radius)
                .into_iter()
                .map(|c| Capsule {
                    radius: c.radius + self.margin,
                    ..c
                })
                .collect(),
        )
    }

    /// `None` when the configuration `q` (joint values) clears the margin,
    /// else the collision.
    pub fn pose(&self, q: &[f64]) -> Option<Collision> {
        match self.capsules(q) {
            Some(c) => collision(&c, self.floor_z),
            None => Some(Collision::Floor(0)),
        }
    }

    /// `None` when the move from `a` to `b` clears the margin (module
    /// docs), else where (the fraction of the move) and what collides.
    pub fn segment(&self, a: &[f64], b: &[f64]) -> Option<(f64, Collision)> {
        if let Some(c) = self.pose(a) {
            return Some((0.0, c));
        }
        if let Some(c) = self.pose(b) {
            return Some((1.0, c));
        }
        self.between(a, b, 0.0, 1.0, 0)
    }

    fn between(
        &self,
        a: &[f64],
        b: &[f64],
        s0: f64,
        s1: f64,
        depth: u32,
    ) -> Option<(f64, Collision)> {
        let at = |s: f64| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect() };
        let (c0, c1) = (self.capsules(&at(s0))?, self.capsules(&at(s1))?);
        let moved = c0
            .iter()
            .zip(&c1)
            .map(|(u, v)| (u.a - v.a).norm().max((u.b - v.b).norm()))
            .fold(0.0, f64::max);
        if moved <= self.margin || depth >= MAX_DEPTH {
            return None;
        }
        let sm = 0.5 * (s0 + s1);
        if let Some(c) = self.pose(&at(sm)) {
            return Some((sm, c));
        }
        self.between(a, b, s0, sm, depth + 1)
            .or_else(|| self.between(a, b, sm, s1, depth + 1))
    }

    /// A detour for a move from `a` to `b` that does not clear the
    /// margin: intermediate configurations whose moves all do, tried in
    /// order — `home`; the move's middle drawn halfway to `home`; retract,
    /// turn, extend (`a` with every joint but the first at `home`, then `b`
    /// so); one joint at a time, the wrist first, then the base first — or
    /// `None`.
    pub fn detour(&self, a: &[f64], b: &[f64], home: &[f64]) -> Option<Vec<Vec<f64>>> {
        let mid: Vec<f64> = a
            .iter()
            .zip(b)
            .zip(home)
            .map(|((x, y), h)| 0.5 * (0.5 * (x + y) + h))
            .collect();
        let retract = |q: &[f64]| -> Vec<f64> {
            let mut r = home.to_vec();
            r[0] = q[0];
            r
        };
        // One joint at a time, the wrist first or the base first.
        let one_by_one = |joints: Vec<usize>| -> Vec<Vec<f64>> {
            let mut at = a.to_vec();
            let mut vias = Vec::new();
            for j in joints {
                if at[j] != b[j] {
                    at[j] = b[j];
                    vias.push(at.clone());
                }
            }
            vias.pop(); // the last is b itself
            vias
        };
        let n = a.len();
        let tries = [
            vec![home.to_vec()],
            vec![mid],
            vec![retract(a), retract(b)],
            one_by_one((0..n).rev().collect()),
            one_by_one((0..n).collect()),
        ];
        tries.into_iter().find(|vias| {
            let mut at = a;
            for w in vias {
                if self.segment(at, w).is_some() {
                    return false;
                }
                at = w;
            }
            self.segment(at, b).is_none()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot_toml::parse_toml;
    use crate::test_support::SIX_R;
    use rand::RngExt;

    fn brute_force(c: &Clearance, a: &[f64], b: &[f64], margin: f64) -> bool {
        let bare = Clearance { margin, ..*c };
        (0..=2000).any(|k| {
            let s = k as f64 / 2000.0;
            let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect();
            bare.pose(&q).is_some()
        })
    }

    /// Between clear poses, every move that collides at a dense sampling
    /// of the bare capsules is caught by the bisection at the margin (the
    /// margin bounds how far a capsule moves between samples); some moves
    /// are caught and routed through a detour whose two moves clear.
    #[test]
    fn moves_that_collide_are_caught_and_routed() {
        let model = KinematicModel::new(parse_toml(SIX_R, "t.toml").unwrap(), "t.toml").unwrap();
        let c = Clearance {
            model: &model,
            link_radius: 0.08,
            margin: 0.05,
            floor_z: 0.0,
        };
        let home = vec![0.0; 6];
        assert!(c.pose(&home).is_none(), "{:?}", c.pose(&home));
        let mut rng = crate::seeds::rng(3, 0, "test.clearance");
        let (mut caught, mut routed, mut pairs) = (0, 0, 0);
        while pairs < 150 {
            let q = |rng: &mut rand_chacha::ChaCha8Rng| -> Vec<f64> {
                (0..6).map(|_| rng.random_range(-2.5..2.5)).collect()
            };
            let (a, b) = (q(&mut rng), q(&mut rng));
            if c.pose(&a).is_some() || c.pose(&b).is_some() {
                continue;
            }
            pairs += 1;
            let found = c.segment(&a, &b);
            if brute_force(&c, &a, &b, 0.0) {
                assert!(
                    found.is_some(),
                    "missed a collision between {a:?} and {b:?}"
                );
            }
            if found.is_some() {
                caught += 1;
                if let Some(vias) = c.detour(&a, &b, &home) {
                    routed += 1;
                    let mut at = &a;
                    for w in vias.iter().chain(std::iter::once(&b)) {
                        assert!(!brute_force(&c, at, w, 0.0));
                        at = w;
                    }
                }
            }
        }
        // Random pairs over ±2.5 rad are hard to route by these detours (3 of
        // the 38 caught here); every detour found is clear at a dense sampling.
        assert!(
            caught >= 10 && routed >= 3,
            "{caught} caught, {routed} routed of {pairs}"
        );
    }
}
