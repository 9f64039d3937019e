//! The Monte-Carlo uncertainty of a table cell: the robots are the
//! independent units (the points of one robot share its truth), so the
//! standard error of a pooled mean is the cluster (ratio-estimator) one and
//! the intervals come from a bootstrap that resamples whole robots.
//!
//! Standard error of the pooled mean `m = Σ s_r / Σ n_r` over `N` robots
//! with `n_r` points summing to `s_r` (Cochran, *Sampling Techniques*, 3rd
//! ed. 1977, §6.3, ratio estimator):
//! `SE² = N/(N−1) · Σ_r (s_r − m n_r)² / (Σ_r n_r)²`; with equal `n_r` it is
//! the standard deviation of the robot means over `√N`. Bootstrap: `B`
//! resamples of `N` robots with replacement (Efron & Tibshirani 1993, ch. 13,
//! percentile interval), from a generator seeded by the scenario seed and the
//! cell, so the intervals are reproducible and the same for any thread count
//! or shard split.

use crate::identify::stats::percentile;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Bootstrap resamples per cell.
pub const RESAMPLES: usize = 1000;

/// The uncertainty of one row's mean and 95th percentile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// Standard error of the pooled mean over the robots (mm; `null` with
    /// fewer than two robots).
    pub mean_se_mm: Option<f64>,
    /// Bootstrap 95 % interval of the pooled mean (mm).
    pub mean_ci95_mm: Option<[f64; 2]>,
    /// Bootstrap 95 % interval of the pooled 95th percentile (mm).
    pub p95_ci95_mm: Option<[f64; 2]>,
    /// Bootstrap 95 % interval of the pooled standard deviation (mm).
    pub std_ci95_mm: Option<[f64; 2]>,
    /// Bootstrap 95 % interval of the fraction of values below 1 mm.
    pub frac_below_1mm_ci95: Option<[f64; 2]>,
    /// Bootstrap 95 % interval of the ratio of the pooled mean to the pooled
    /// mean of the same robots' reference values (the uncalibrated errors),
    /// both taken from each resample: the scatter of both is in it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ratio_ci95: Option<[f64; 2]>,
}

/// The standard error of the pooled mean of `robots` (each robot's values).
pub fn mean_se(robots: &[&[f64]]) -> Option<f64> {
    let n = robots.len();
    let total: usize = robots.iter().map(|v| v.len()).sum();
    if n < 2 || total == 0 {
        return None;
    }
    let m = robots.iter().map(|v| v.iter().sum::<f64>()).sum::<f64>() / total as f64;
    let ss: f64 = robots
        .iter()
        .map(|v| {
            let d = v.iter().sum::<f64>() - m * v.len() as f64;
            d * d
        })
        .sum();
    Some((n as f64 / (n - 1) as f64 * ss).sqrt() / total as f64)
}

/// The 95th percentile of `v` (type 7, as the tables), reordering `v`.
fn p95(v: &mut [f64]) -> f64 {
    let n = v.len();
    let h = (n - 1) as f64 * 0.95;
    let lo = h.floor() as usize;
    let (_, &mut a, rest) = v.select_nth_unstable_by(lo, f64::total_cmp);
    let b = rest.iter().copied().fold(f64::INFINITY, f64::min);
    if lo + 1 >= n {
        a
    } else {
        a + (h - lo as f64) * (b - a)
    }
}

/// The standard error and the bootstrap intervals of the pooled mean and
/// 95th percentile of `robots`, resampled with `rng`; with `reference` (one
/// entry per robot), also of the ratio of the pooled means.
pub fn of(
    robots: &[&[f64]],
    reference: Option<&[&[f64]]>,
    rng: &mut impl rand::Rng,
) -> Uncertainty {
    let n = robots.len();
    if n < 2 || robots.iter().all(|v| v.is_empty()) {
        return Uncertainty {
            mean_se_mm: None,
            mean_ci95_mm: None,
            p95_ci95_mm: None,
            std_ci95_mm: None,
            frac_below_1mm_ci95: None,
            ratio_ci95: None,
        };
    }
    let refs: Option<Vec<(f64, usize)>> =
        reference.map(|r| r.iter().map(|v| (v.iter().sum(), v.len())).collect());
    let mut ratios = Vec::new();
    // Per robot: Σx, Σx², count below 1 mm.
    let sums: Vec<[f64; 3]> = robots
        .iter()
        .map(|v| {
            v.iter().fold([0.0; 3], |a, &x| {
                [a[0] + x, a[1] + x * x, a[2] + f64::from(u8::from(x < 1.0))]
            })
        })
        .collect();
    let mut means = Vec::with_capacity(RESAMPLES);
    let mut p95s = Vec::with_capacity(RESAMPLES);
    let mut stds = Vec::with_capacity(RESAMPLES);
    let mut fracs = Vec::with_capacity(RESAMPLES);
    let mut pool = Vec::new();
    for _ in 0..RESAMPLES {
        pool.clear();
        let mut s = [0.0; 3];
        let mut r = (0.0, 0usize);
        for _ in 0..n {
            let k = rng.random_range(0..n);
            for (a, b) in s.iter_mut().zip(sums[k]) {
                *a += b;
            }
            if let Some(refs) = &refs {
                r.0 += refs[k].0;
                r.1 += refs[k].1;
            }
            pool.extend_from_slice(robots[k]);
        }
        if pool.is_empty() {
            continue;
        }
        let m = pool.len() as f64;
        let mean = s[0] / m;
        means.push(mean);
        if pool.len() > 1 {
            stds.push(((s[1] - m * mean * mean).max(0.0) / (m - 1.0)).sqrt());
        }
        fracs.push(s[2] / m);
        if r.1 > 0 {
            ratios.push(mean / (r.0 / r.1 as f64));
        }
        p95s.push(p95(&mut pool));
    }
    let interval = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (!v.is_empty()).then(|| [percentile(v, 0.025), percentile(v, 0.975)])
    };
    Uncertainty {
        mean_se_mm: mean_se(robots),
        mean_ci95_mm: interval(&mut means),
        p95_ci95_mm: interval(&mut p95s),
        std_ci95_mm: interval(&mut stds),
        frac_below_1mm_ci95: interval(&mut fracs),
        ratio_ci95: refs.and(interval(&mut ratios)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn equal_counts_give_the_standard_error_of_the_robot_means() {
        let r: Vec<Vec<f64>> = vec![vec![1.0, 3.0], vec![2.0, 2.0], vec![5.0, 7.0]];
        let refs: Vec<&[f64]> = r.iter().map(|v| v.as_slice()).collect();
        // Robot means 2, 2, 6: sample std 2.3094, over √3.
        let want = (16.0f64 / 3.0).sqrt() / 3f64.sqrt();
        assert!((mean_se(&refs).unwrap() - want).abs() < 1e-12);
        assert_eq!(mean_se(&refs[..1]), None);
    }

    #[test]
    fn p95_matches_the_tables_percentile() {
        let mut v: Vec<f64> = (0..37).map(|i| ((i * 7919) % 37) as f64 * 0.1).collect();
        let mut s = v.clone();
        s.sort_by(f64::total_cmp);
        assert_eq!(p95(&mut v), percentile(&s, 0.95));
    }

    /// The interval covers the true mean of the robots' distribution about
    /// 95 % of the time (checked on 200 synthetic runs of 20 robots whose
    /// means scatter with σ 0.1 around 1).
    #[test]
    fn the_bootstrap_interval_covers_the_mean() {
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut covered = 0;
        for _ in 0..200 {
            let robots: Vec<Vec<f64>> = (0..20)
                .map(|_| {
                    let m = 1.0 + 0.1 * (g.random::<f64>() - 0.5) * 12f64.sqrt();
                    (0..50)
                        .map(|_| m + 0.3 * (g.random::<f64>() - 0.5))
                        .collect()
                })
                .collect();
            let refs: Vec<&[f64]> = robots.iter().map(|v| v.as_slice()).collect();
            let u = of(&refs, None, &mut g);
            let [lo, hi] = u.mean_ci95_mm.unwrap();
            if lo <= 1.0 && 1.0 <= hi {
                covered += 1;
            }
            // The SE and the interval agree (half width ≈ 1.96 SE).
            let se = u.mean_se_mm.unwrap();
            assert!(((hi - lo) / (2.0 * 1.96 * se) - 1.0).abs() < 0.35);
        }
        // Percentile intervals of 20 clusters run a little short of 95 %.
        assert!((175..=199).contains(&covered), "{covered} of 200");
    }
}
