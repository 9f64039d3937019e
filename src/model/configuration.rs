//! Random joint configurations within a robot's limits (the pose pools of
//! the planning and the random poses of a simulated data set).

use rand::{Rng, RngExt};

/// A joint configuration drawn uniformly within the limits (±π where a
/// joint has none).
pub fn random_configuration(
    limits: impl Iterator<Item = Option<[f64; 2]>>,
    rng: &mut impl Rng,
) -> Vec<f64> {
    limits
        .map(|l| {
            let [lo, hi] = l.unwrap_or([-std::f64::consts::PI, std::f64::consts::PI]);
            rng.random_range(lo..hi)
        })
        .collect()
}
