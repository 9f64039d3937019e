//! Approach directions: the sign of every joint's last move before a pose,
//! the input of the approach-direction (lost-motion) terms `q_i += h_i d_i`
//! of the gear model ([`crate::model::gear`]).
//!
//! A joint with lost motion (backlash inside its dead band, stick-slip, a
//! position loop that settles short of its target) stops on the side it came
//! from, so its error depends on the direction of the move that reached the
//! pose, not on the pose. That direction is known to whoever commanded the
//! moves: for measured data, from the order of the file's rows (the order in
//! which the poses were visited) or from `dir_<joint>` columns; in the
//! simulated cell, from the commanded sequence.

/// Every joint's last move sign after moving from `prev` to `next`, given
/// its sign `prev_dir` before: `sign(next_i − prev_i)`, or `prev_dir_i` where
/// joint `i` did not move (its last move was earlier).
pub fn move_signs(prev: &[f64], next: &[f64], prev_dir: &[f64]) -> Vec<f64> {
    next.iter()
        .zip(prev)
        .enumerate()
        .map(|(i, (n, p))| {
            if n > p {
                1.0
            } else if n < p {
                -1.0
            } else {
                prev_dir.get(i).copied().unwrap_or(0.0)
            }
        })
        .collect()
}

/// The approach directions of a sequence of poses visited in order: 0 for
/// every joint at the first pose (its previous move is unknown), then
/// [`move_signs`] along the sequence.
pub fn sequence_signs<'a>(poses: impl IntoIterator<Item = &'a [f64]>) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    let mut prev: Option<&[f64]> = None;
    for q in poses {
        let d = match (prev, out.last()) {
            (Some(p), Some(d)) => move_signs(p, q, d),
            _ => vec![0.0; q.len()],
        };
        out.push(d);
        prev = Some(q);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_follow_the_last_move() {
        let seq: Vec<Vec<f64>> = vec![
            vec![0.0, 1.0],
            vec![0.5, 1.0], // joint 1 up, joint 2 still: unknown
            vec![0.5, 0.2], // joint 1 still: keeps up; joint 2 down
            vec![0.1, 0.2], // joint 1 down, joint 2 still: keeps down
        ];
        let s = sequence_signs(seq.iter().map(|v| v.as_slice()));
        assert_eq!(
            s,
            vec![
                vec![0.0, 0.0],
                vec![1.0, 0.0],
                vec![1.0, -1.0],
                vec![-1.0, -1.0]
            ]
        );
    }
}
