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
//!
//! **With several pose plans** (`[monte_carlo] plans = K ≥ 2`, robots nested
//! in plans) the plans are the primary units of a two-stage sample
//! (Cochran 1977, §10.2, with-replacement primary units): with plan totals
//! `S_k` over `N_k` points, `SE² = K/(K−1) · Σ_k (S_k − m N_k)² / (Σ N_k)²`,
//! on `K − 1` degrees of freedom; it contains the scatter between plans and
//! between robots. Its components: the robots' part
//! `SE_r² = Σ_k n_k/(n_k−1) · Σ_{r∈k} (s_r − m_k n_r)² / (Σ N_k)²` (the
//! plans as strata, `m_k` plan `k`'s pooled mean) and the plans' part
//! `SE_p² = max(0, SE² − SE_r²)`; the plans' share of one robot's variance
//! is `K SE_p² / (K SE_p² + R SE_r²)` over `R` robots (the intra-class
//! correlation of a one-way random-effects layout). The interval of the mean
//! is then `m ± t_{K−1, 0.975} · SE` (few plans make a percentile bootstrap
//! short: it resamples `K` values as if they were the population), the
//! bootstrap of the other statistics resamples plans, then robots within
//! each drawn plan (Davison & Hinkley 1997, §3.8, strategy 2). With one plan
//! everything is the robot-level computation above, bit for bit.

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
    /// Degrees of freedom of `mean_se_mm`: plans − 1 with several plans,
    /// else robots − 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_se_df: Option<usize>,
    /// The between-robots part of `mean_se_mm` (mm; several plans, each
    /// with ≥ 2 robots).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_se_robots_mm: Option<f64>,
    /// The between-plans part of `mean_se_mm` (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_se_plans_mm: Option<f64>,
    /// The plans' share of the variance of one robot's mean (0–1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_variance_share: Option<f64>,
}

impl Uncertainty {
    fn none() -> Uncertainty {
        Uncertainty {
            mean_se_mm: None,
            mean_ci95_mm: None,
            p95_ci95_mm: None,
            std_ci95_mm: None,
            frac_below_1mm_ci95: None,
            ratio_ci95: None,
            mean_se_df: None,
            mean_se_robots_mm: None,
            mean_se_plans_mm: None,
            plan_variance_share: None,
        }
    }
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

/// The two-level standard error of the pooled mean of `robots` whose plans
/// are `plan_of` (see the module documentation), its degrees of freedom,
/// and its robots' and plans' parts (`None` where a plan has one robot).
pub fn nested_se(robots: &[&[f64]], plan_of: &[usize]) -> Option<NestedSe> {
    let groups = plan_groups(plan_of);
    let k = groups.len();
    let total: usize = robots.iter().map(|v| v.len()).sum();
    if k < 2 || total == 0 {
        return None;
    }
    let n2 = (total as f64).powi(2);
    let m = robots.iter().map(|v| v.iter().sum::<f64>()).sum::<f64>() / total as f64;
    let mut between = 0.0;
    let mut within = Some(0.0);
    for g in &groups {
        let members: Vec<&[f64]> = g.iter().map(|&r| robots[r]).collect();
        let (s, c) = members.iter().fold((0.0, 0usize), |a, v| {
            (a.0 + v.iter().sum::<f64>(), a.1 + v.len())
        });
        between += (s - m * c as f64).powi(2);
        let nk = members.len();
        within = match within {
            Some(w) if nk >= 2 && c > 0 => {
                let mk = s / c as f64;
                let ss: f64 = members
                    .iter()
                    .map(|v| (v.iter().sum::<f64>() - mk * v.len() as f64).powi(2))
                    .sum();
                Some(w + nk as f64 / (nk - 1) as f64 * ss)
            }
            _ => None,
        };
    }
    let se2 = k as f64 / (k - 1) as f64 * between / n2;
    let parts = within.map(|w| {
        let r2 = w / n2;
        let p2 = (se2 - r2).max(0.0);
        let (kp, rr) = (k as f64 * p2, robots.len() as f64 * r2);
        (
            r2.sqrt(),
            p2.sqrt(),
            if kp + rr > 0.0 { kp / (kp + rr) } else { 0.0 },
        )
    });
    Some(NestedSe {
        se: se2.sqrt(),
        df: k - 1,
        robots: parts.map(|p| p.0),
        plans: parts.map(|p| p.1),
        plan_share: parts.map(|p| p.2),
    })
}

/// The robots (indices) of every plan in `plan_of`, by plan.
fn plan_groups(plan_of: &[usize]) -> Vec<Vec<usize>> {
    let mut ids: Vec<usize> = plan_of.to_vec();
    ids.sort_unstable();
    ids.dedup();
    ids.iter()
        .map(|id| (0..plan_of.len()).filter(|&r| plan_of[r] == *id).collect())
        .collect()
}

/// [`nested_se`]'s result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NestedSe {
    /// Two-level standard error of the pooled mean (mm).
    pub se: f64,
    /// Its degrees of freedom (plans − 1).
    pub df: usize,
    /// Its robots' part (mm).
    pub robots: Option<f64>,
    /// Its plans' part (mm).
    pub plans: Option<f64>,
    /// The plans' share of one robot's variance.
    pub plan_share: Option<f64>,
}

/// The standard error and the bootstrap intervals of the pooled mean and
/// 95th percentile of `robots` (their plans `plan_of`, one entry per
/// robot), resampled with `rng`; with `reference` (one entry per robot),
/// also of the ratio of the pooled means. With one plan, the robot-level
/// computation; with several, the two-level one (module documentation).
pub fn of(
    robots: &[&[f64]],
    plan_of: &[usize],
    reference: Option<&[&[f64]]>,
    rng: &mut impl rand::Rng,
) -> Uncertainty {
    let n = robots.len();
    if n < 2 || robots.iter().all(|v| v.is_empty()) {
        return Uncertainty::none();
    }
    let nested = nested_se(robots, plan_of);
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
    // With several plans: the robots of every plan, resampled in two stages.
    let groups = match nested {
        Some(_) => plan_groups(plan_of),
        None => Vec::new(),
    };
    let mut draw = Vec::with_capacity(n);
    for _ in 0..RESAMPLES {
        pool.clear();
        draw.clear();
        if groups.is_empty() {
            draw.extend((0..n).map(|_| rng.random_range(0..n)));
        } else {
            for _ in 0..groups.len() {
                let g = &groups[rng.random_range(0..groups.len())];
                draw.extend((0..g.len()).map(|_| g[rng.random_range(0..g.len())]));
            }
        }
        let mut s = [0.0; 3];
        let mut r = (0.0, 0usize);
        for &k in &draw {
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
    let total: usize = robots.iter().map(|v| v.len()).sum();
    let m = robots.iter().map(|v| v.iter().sum::<f64>()).sum::<f64>() / total as f64;
    let mean_ci95_mm = match nested {
        Some(ns) => {
            let h = crate::student_t::quantile(0.975, ns.df as f64) * ns.se;
            Some([m - h, m + h])
        }
        None => interval(&mut means),
    };
    Uncertainty {
        mean_se_mm: nested.map(|ns| ns.se).or_else(|| mean_se(robots)),
        mean_ci95_mm,
        p95_ci95_mm: interval(&mut p95s),
        std_ci95_mm: interval(&mut stds),
        frac_below_1mm_ci95: interval(&mut fracs),
        ratio_ci95: refs.and(interval(&mut ratios)),
        mean_se_df: Some(nested.map_or(n - 1, |ns| ns.df)),
        mean_se_robots_mm: nested.and_then(|ns| ns.robots),
        mean_se_plans_mm: nested.and_then(|ns| ns.plans),
        plan_variance_share: nested.and_then(|ns| ns.plan_share),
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
            let u = of(&refs, &[0; 20], None, &mut g);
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

    /// Robots nested in plans (5 plans × 4 robots) with a plan effect twice
    /// the robot scatter: the t interval on the two-level SE covers the mean
    /// of plans and robots about 95 % of the time, the robot-level SE alone
    /// far less, and the plans' share is found.
    #[test]
    fn the_two_level_interval_covers_the_mean_over_plans() {
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let normal = |g: &mut rand_chacha::ChaCha8Rng| -> f64 {
            use rand_distr::Distribution;
            rand_distr::StandardNormal.sample(g)
        };
        let (mut covered, mut covered_robots) = (0, 0);
        let (mut plan_var, mut robot_var) = (0.0, 0.0);
        let runs = 400;
        for _ in 0..runs {
            let plan_effect: Vec<f64> = (0..5).map(|_| 0.1 * normal(&mut g)).collect();
            let plan_of: Vec<usize> = (0..20).map(|r| r % 5).collect();
            let robots: Vec<Vec<f64>> = plan_of
                .iter()
                .map(|&k| {
                    let m = 1.0 + plan_effect[k] + 0.05 * normal(&mut g);
                    (0..30).map(|_| m + 0.2 * normal(&mut g)).collect()
                })
                .collect();
            let refs: Vec<&[f64]> = robots.iter().map(|v| v.as_slice()).collect();
            let u = of(&refs, &plan_of, None, &mut g);
            let [lo, hi] = u.mean_ci95_mm.unwrap();
            covered += usize::from(lo <= 1.0 && 1.0 <= hi);
            assert_eq!(u.mean_se_df, Some(4));
            let se_r = mean_se(&refs).unwrap();
            let m = (lo + hi) / 2.0;
            covered_robots += usize::from((m - 1.0).abs() <= 1.96 * se_r);
            assert!((0.0..=1.0).contains(&u.plan_variance_share.unwrap()));
            // The parts add up (where the plans' part is not truncated at 0).
            let (r, p) = (u.mean_se_robots_mm.unwrap(), u.mean_se_plans_mm.unwrap());
            // K SE_p² estimates the plans' variance, R SE_r² a robot
            // mean's variance within a plan (unbiased but for the truncation).
            plan_var += 5.0 * p * p / runs as f64;
            robot_var += 20.0 * r * r / runs as f64;
            if p > 0.0 {
                assert!((r * r + p * p - u.mean_se_mm.unwrap().powi(2)).abs() < 1e-12);
            }
        }
        assert!((370..=392).contains(&covered), "{covered} of {runs}");
        // The robot-level SE over all 20 robots: about 0.56 of the true SE here
        // (≈ 73 % coverage at best).
        assert!(covered_robots < 300, "{covered_robots} of {runs}");
        // True: the plans' variance 0.1² = 0.01, a robot mean's
        // 0.05² + 0.2²/30 = 0.00383 (the share of plans 0.72).
        assert!((plan_var / 0.01 - 1.0).abs() < 0.15, "plans {plan_var}");
        assert!(
            (robot_var / 0.003833 - 1.0).abs() < 0.1,
            "robots {robot_var}"
        );
    }
}
