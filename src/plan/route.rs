//! The order a real robot visits the measurement poses in (`bench plan`):
//! short in travel *time*, and every joint approaching its poses from both
//! sides in a balanced share (the approach-direction terms are identifiable
//! only so).
//!
//! - **Time.** A joint-space move from `a` to `b` takes
//!   `t(a, b) = max_j |b_j − a_j| / v_j` (the slowest joint decides; `v_j`
//!   the description's joint speed). The path is open: it starts at the
//!   start configuration and ends at its last pose.
//! - **Order.** Nearest neighbour in that time from the start (today's
//!   `plan::sets::visiting_order` uses the joint-space distance), then
//!   2-opt (reverse a stretch) and Or-opt (move a stretch of 1–3 poses,
//!   either way round) while either shortens the path (first improvement).
//! - **Balance.** Pose `k` is approached in joint `j` from the sign of its
//!   last move, `sign(q_k,j − q_{k−1},j)`. Where a joint has fewer than
//!   [`BALANCE`] of its poses from either side, a `via` row just before a
//!   pose sets its approach: `via = q_k − a ∘ d` (`d` the wanted signs, `a`
//!   [`VIA_REVOLUTE`] or [`VIA_PRISMATIC`]), greedily at the pose that fixes
//!   the most deficient joints at the least added time.

use crate::model::polygon::JointKind;

/// The share of a joint's poses each approach side should reach.
pub const BALANCE: f64 = 0.4;

/// The overshoot of a via row for a revolute joint (rad; 2°).
pub const VIA_REVOLUTE: f64 = 0.035;

/// The overshoot of a via row for a prismatic joint (m).
pub const VIA_PRISMATIC: f64 = 0.005;

/// Whether a via `v` may go between `from` and the pose `to`: `accept(from,
/// v, to)` (its two moves clear the margin).
pub type ViaCheck<'a> = &'a dyn Fn(&[f64], &[f64], &[f64]) -> bool;

/// A row of the plan: a pose to measure, or a via point moved through.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Joint values (rad, m).
    pub q: Vec<f64>,
    /// The measured pose's index in the plan's poses; `None` for a via.
    pub pose: Option<usize>,
}

/// Per joint, the time a move of the joint takes per unit.
pub fn segment_time(a: &[f64], b: &[f64], speeds: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(speeds)
        .map(|((x, y), v)| (y - x).abs() / v)
        .fold(0.0, f64::max)
}

/// The travel time of visiting `rows` in order from `start`.
pub fn travel_time(start: &[f64], rows: &[&[f64]], speeds: &[f64]) -> f64 {
    let mut at = start;
    let mut t = 0.0;
    for r in rows {
        t += segment_time(at, r, speeds);
        at = r;
    }
    t
}

/// Nearest neighbour in travel time from `start` over `poses`.
pub fn nearest_neighbour(start: &[f64], poses: &[Vec<f64>], speeds: &[f64]) -> Vec<usize> {
    let mut left: Vec<usize> = (0..poses.len()).collect();
    let mut order = Vec::with_capacity(poses.len());
    let mut at = start.to_vec();
    while !left.is_empty() {
        let (k, _) = left
            .iter()
            .enumerate()
            .map(|(k, &c)| (k, segment_time(&at, &poses[c], speeds)))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        let c = left.remove(k);
        at = poses[c].clone();
        order.push(c);
    }
    order
}

/// `order` improved by 2-opt and Or-opt moves (module docs) until neither
/// shortens the open path from `start`; at most `passes` sweeps.
pub fn improve(
    start: &[f64],
    poses: &[Vec<f64>],
    mut order: Vec<usize>,
    speeds: &[f64],
    passes: usize,
) -> Vec<usize> {
    let n = order.len();
    let d = |a: Option<usize>, b: Option<usize>, order: &[usize]| -> f64 {
        let q = |i: Option<usize>| i.map_or(start, |i| &poses[order[i]][..]);
        match b {
            Some(_) => segment_time(q(a), q(b), speeds),
            None => 0.0,
        }
    };
    let prev = |i: usize| i.checked_sub(1);
    let next = |i: usize| (i + 1 < n).then_some(i + 1);
    for _ in 0..passes {
        let mut improved = false;
        // 2-opt: reverse order[i..=j].
        for i in 0..n {
            for j in i + 1..n {
                let before = d(prev(i), Some(i), &order) + d(Some(j), next(j), &order);
                let after = {
                    let q = |k: Option<usize>| k.map_or(start, |k| &poses[order[k]][..]);
                    segment_time(q(prev(i)), q(Some(j)), speeds)
                        + next(j).map_or(0.0, |nj| segment_time(q(Some(i)), q(Some(nj)), speeds))
                };
                if after < before - 1e-12 {
                    order[i..=j].reverse();
                    improved = true;
                }
            }
        }
        // Or-opt: move order[i..i+len] between positions, either way round
        // (the change in time from the few segments that change).
        let t = |a: Option<usize>, b: Option<usize>| -> f64 {
            match (a, b) {
                (_, None) => 0.0,
                (a, Some(b)) => segment_time(a.map_or(start, |a| &poses[a][..]), &poses[b], speeds),
            }
        };
        for len in 1..=3usize.min(n.saturating_sub(1)) {
            let mut i = 0;
            while i + len <= n {
                let seg: Vec<usize> = order[i..i + len].to_vec();
                let before = i.checked_sub(1).map(|k| order[k]);
                let after = order.get(i + len).copied();
                let removed =
                    t(before, Some(seg[0])) + t(Some(seg[len - 1]), after) - t(before, after);
                let mut rest: Vec<usize> = order[..i].to_vec();
                rest.extend_from_slice(&order[i + len..]);
                let mut best: Option<(f64, usize, bool)> = None;
                for at in 0..=rest.len() {
                    if at == i {
                        continue;
                    }
                    let a = at.checked_sub(1).map(|k| rest[k]);
                    let b = rest.get(at).copied();
                    for rev in [false, true] {
                        let (first, last) = if rev {
                            (seg[len - 1], seg[0])
                        } else {
                            (seg[0], seg[len - 1])
                        };
                        // Reversed, the segment's inner moves run backwards.
                        let inner = if rev {
                            (0..len - 1)
                                .map(|k| t(Some(seg[k + 1]), Some(seg[k])))
                                .sum::<f64>()
                                - (0..len - 1)
                                    .map(|k| t(Some(seg[k]), Some(seg[k + 1])))
                                    .sum::<f64>()
                        } else {
                            0.0
                        };
                        let added = t(a, Some(first)) + t(Some(last), b) - t(a, b) + inner;
                        let gain = removed - added;
                        if gain > 1e-12 && best.is_none_or(|x| gain > x.0) {
                            best = Some((gain, at, rev));
                        }
                    }
                }
                if let Some((_, at, rev)) = best {
                    let mut s2 = seg;
                    if rev {
                        s2.reverse();
                    }
                    let mut cand = rest[..at].to_vec();
                    cand.extend_from_slice(&s2);
                    cand.extend_from_slice(&rest[at..]);
                    order = cand;
                    improved = true;
                }
                i += 1;
            }
        }
        if !improved {
            break;
        }
    }
    order
}

/// The open path's time through `order` of `poses` from `start`.
pub fn path_time(start: &[f64], poses: &[Vec<f64>], order: &[usize], speeds: &[f64]) -> f64 {
    let rows: Vec<&[f64]> = order.iter().map(|&i| &poses[i][..]).collect();
    travel_time(start, &rows, speeds)
}

/// Per row, per joint, the sign of the last move into it (−1, 0, +1).
pub fn approach_signs(start: &[f64], rows: &[Row]) -> Vec<Vec<f64>> {
    let mut at = start;
    rows.iter()
        .map(|r| {
            let s =
                r.q.iter()
                    .zip(at)
                    .map(|(b, a)| {
                        if b > a {
                            1.0
                        } else if b < a {
                            -1.0
                        } else {
                            0.0
                        }
                    })
                    .collect();
            at = &r.q;
            s
        })
        .collect()
}

/// Per joint, how many measured rows are approached from above (+) and
/// from below (−).
pub fn approach_counts(start: &[f64], rows: &[Row]) -> Vec<(usize, usize)> {
    let n = start.len();
    let signs = approach_signs(start, rows);
    let mut c = vec![(0, 0); n];
    for (r, s) in rows.iter().zip(&signs) {
        if r.pose.is_none() {
            continue;
        }
        for j in 0..n {
            if s[j] > 0.0 {
                c[j].0 += 1;
            } else if s[j] < 0.0 {
                c[j].1 += 1;
            }
        }
    }
    c
}

/// The rows of `order` with via rows added where a joint is approached
/// from one side in fewer than [`BALANCE`] of the measured poses (module
/// docs); `limits` keep the vias inside the joints' ranges, `kinds` give
/// each joint's overshoot. `accept(via, pose)` says whether a via may go
/// before that pose (its moves clear the margin).
pub fn balanced(
    start: &[f64],
    poses: &[Vec<f64>],
    order: &[usize],
    kinds: &[JointKind],
    limits: &[Option<[f64; 2]>],
    speeds: &[f64],
    accept: ViaCheck<'_>,
) -> Vec<Row> {
    let n = start.len();
    let mut rows: Vec<Row> = order
        .iter()
        .map(|&i| Row {
            q: poses[i].clone(),
            pose: Some(i),
        })
        .collect();
    let want = (BALANCE * order.len() as f64).ceil() as usize;
    let over = |j: usize| match kinds[j] {
        JointKind::Revolute => VIA_REVOLUTE,
        JointKind::Prismatic => VIA_PRISMATIC,
    };
    // At most one via per pose.
    for _ in 0..order.len() {
        let counts = approach_counts(start, &rows);
        // Per joint, the side it lacks (+1 or −1), if any.
        let lack: Vec<Option<f64>> = counts
            .iter()
            .map(|&(up, down)| {
                if up < want && up <= down {
                    Some(1.0)
                } else if down < want {
                    Some(-1.0)
                } else {
                    None
                }
            })
            .collect();
        if lack.iter().all(Option::is_none) {
            break;
        }
        let signs = approach_signs(start, &rows);
        let mut best: Option<(usize, f64, Vec<f64>, usize)> = None;
        for k in 0..rows.len() {
            if rows[k].pose.is_none() || (k > 0 && rows[k - 1].pose.is_none()) {
                continue;
            }
            // The wanted signs: the lacking side where lacking, else as now
            // (a joint that does not move keeps coming from below).
            let d: Vec<f64> = (0..n)
                .map(|j| lack[j].unwrap_or(if signs[k][j] != 0.0 { signs[k][j] } else { 1.0 }))
                .collect();
            let gain = (0..n)
                .filter(|&j| lack[j].is_some_and(|s| signs[k][j] != s))
                .count();
            if gain == 0 {
                continue;
            }
            let q = &rows[k].q;
            let via: Vec<f64> = (0..n)
                .map(|j| {
                    let v = q[j] - over(j) * d[j];
                    match limits[j] {
                        Some([lo, hi]) => v.clamp(lo, hi),
                        None => v,
                    }
                })
                .collect();
            // A clamped joint cannot come from that side here.
            if (0..n).any(|j| lack[j].is_some() && (via[j] - q[j]).abs() < 0.5 * over(j)) {
                continue;
            }
            let from = if k == 0 { start } else { &rows[k - 1].q[..] };
            if !accept(from, &via, q) {
                continue;
            }
            let added = segment_time(from, &via, speeds) + segment_time(&via, q, speeds)
                - segment_time(from, q, speeds);
            if best
                .as_ref()
                .is_none_or(|b| gain > b.3 || (gain == b.3 && added < b.1))
            {
                best = Some((k, added, via, gain));
            }
        }
        let Some((k, _, via, _)) = best else { break };
        rows.insert(k, Row { q: via, pose: None });
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn random_poses(n: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = crate::seeds::rng(seed, 0, "test.route");
        (0..n)
            .map(|_| (0..6).map(|_| rng.random_range(-2.5..2.5)).collect())
            .collect()
    }

    /// On 200 uniform random 6-joint poses: nearest neighbour and the
    /// improvement each shorten the given order's travel time, the
    /// improvement by at least 5 % over nearest neighbour.
    #[test]
    fn the_order_is_shorter_than_nearest_neighbour() {
        let poses = random_poses(200, 1);
        let start = vec![0.0; 6];
        let speeds = vec![1.0, 1.0, 1.2, 2.0, 2.0, 3.0];
        let t = |o: &[usize]| path_time(&start, &poses, o, &speeds);
        let given: Vec<usize> = (0..200).collect();
        let nn = nearest_neighbour(&start, &poses, &speeds);
        let better = improve(&start, &poses, nn.clone(), &speeds, 20);
        let mut sorted = better.clone();
        sorted.sort();
        assert_eq!(sorted, given, "a permutation");
        let (tg, tn, tb) = (t(&given), t(&nn), t(&better));
        eprintln!(
            "given {tg:.1}, nearest neighbour {tn:.1} ({:.1} %), improved {tb:.1} ({:.1} %)",
            100.0 * tn / tg,
            100.0 * tb / tg
        );
        assert!(tn < 0.6 * tg, "nearest neighbour {tn} of {tg}");
        assert!(tb <= 0.95 * tn, "improved {tb} against {tn}");
    }

    /// Vias make every joint come from each side in at least the balance
    /// share, where the order alone does not.
    #[test]
    fn vias_balance_the_approach_directions() {
        let poses = random_poses(60, 2);
        let start = vec![0.0; 6];
        let speeds = vec![1.0; 6];
        let order = improve(
            &start,
            &poses,
            nearest_neighbour(&start, &poses, &speeds),
            &speeds,
            20,
        );
        let kinds = vec![JointKind::Revolute; 6];
        let limits = vec![Some([-3.0, 3.0]); 6];
        let rows = balanced(
            &start,
            &poses,
            &order,
            &kinds,
            &limits,
            &speeds,
            &|_, _, _| true,
        );
        let want = (BALANCE * 60.0).ceil() as usize;
        for (j, (up, down)) in approach_counts(&start, &rows).into_iter().enumerate() {
            assert!(
                up >= want && down >= want,
                "joint {j}: {up} up, {down} down"
            );
        }
        assert_eq!(rows.iter().filter(|r| r.pose.is_some()).count(), 60);
        // A via sits right before its pose, within 2° of it.
        for w in rows.windows(2) {
            if w[0].pose.is_none() {
                assert!(w[1].pose.is_some());
                let gap = segment_time(&w[0].q, &w[1].q, &[1.0; 6]);
                assert!(gap <= VIA_REVOLUTE + 1e-12, "{gap}");
            }
        }
    }
}
