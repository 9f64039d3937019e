//! Deterministic random streams: every draw comes from a ChaCha8 generator
//! seeded by (scenario seed, robot index, purpose), so results do not depend
//! on thread count, order or sharding.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a hash of a purpose name (stable across platforms and versions).
fn hash(purpose: &str) -> u64 {
    purpose.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The generator for `purpose` of robot `robot` in a run with seed `seed`.
pub fn rng(seed: u64, robot: u64, purpose: &str) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(mix(mix(seed)
        ^ mix(robot.wrapping_add(0x5851_F42D_4C95_7F2D))
        ^ hash(purpose)))
}

/// The planning seed of pose plan `plan` of a run planned with seed `seed`
/// (`[monte_carlo] plans`): plan 0 is `seed` itself, so a run of one plan is
/// the run of before; plan `k > 0` takes the first word of the stream
/// (`seed`, `k`, `"plan.seed"`).
pub fn plan_seed(seed: u64, plan: usize) -> u64 {
    if plan == 0 {
        return seed;
    }
    use rand::Rng;
    rng(seed, plan as u64, "plan.seed").next_u64()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn plan_zero_keeps_the_planning_seed() {
        assert_eq!(plan_seed(1991, 0), 1991);
        assert_eq!(plan_seed(1991, 3), plan_seed(1991, 3));
        assert!(plan_seed(1991, 1) != plan_seed(1991, 2));
        assert!(plan_seed(1991, 1) != 1991);
    }

    #[test]
    fn streams_are_stable_and_distinct() {
        let a: f64 = rng(1, 2, "geometry").random();
        let b: f64 = rng(1, 2, "geometry").random();
        let c: f64 = rng(1, 3, "geometry").random();
        let d: f64 = rng(1, 2, "noise").random();
        assert_eq!(a, b);
        assert!(a != c && a != d && c != d);
    }
}
