//! Whether the identification residuals are one noise population: their
//! RMS against a robust scale, `σ_MAD = 1.4826 · median |r_i|` (the median
//! absolute deviation about zero, consistent for Gaussian noise; Hampel
//! 1974). For Gaussian residuals the ratio `RMS / σ_MAD` is 1 (its sampling
//! spread about `1/√(2n)`·a few: ±0.1 for `n ≥ 100` coordinates); gross
//! errors, a part of the data measured in another frame or with another
//! tool, or a mix of two scatters raise it. Measured on the bundled data:
//! kr150 0.97, the IRB 120 1.04–1.18, TIAGo 1.03–1.15, simulated six_axis
//! (kinematic code, unmodelled elasticity) 1.21; half of kr150's
//! identification rows moved by 20 mm: 2.85–2.97.

/// Above this ratio the residuals are reported as not one population.
pub const MIXED_RATIO: f64 = 2.0;

/// Fewer residual coordinates than this give no verdict.
pub const MIN_COORDINATES: usize = 30;

/// RMS, robust scale and their ratio of residual coordinates `r`
/// (`None` with fewer than [`MIN_COORDINATES`] or a zero robust scale).
pub fn scale_ratio(r: &[f64]) -> Option<(f64, f64, f64)> {
    if r.len() < MIN_COORDINATES {
        return None;
    }
    let rms = (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt();
    let mut a: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    a.sort_by(f64::total_cmp);
    let n = a.len();
    let med = if n % 2 == 1 {
        a[n / 2]
    } else {
        0.5 * (a[n / 2 - 1] + a[n / 2])
    };
    let robust = 1.4826 * med;
    (robust > 0.0).then_some((rms, robust, rms / robust))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn gaussian_residuals_are_one_population_and_a_mix_is_not() {
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let n = Normal::new(0.0, 0.02).unwrap();
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let r: Vec<f64> = (0..111).map(|_| n.sample(&mut g)).collect();
            worst = worst.max(scale_ratio(&r).unwrap().2);
        }
        // 200 Gaussian samples of TIAGo's size: all far below the threshold.
        assert!(worst < 1.4, "{worst}");
        // Half the points moved by 500 σ along one axis (x of each x, y, z).
        let r: Vec<f64> = (0..600)
            .map(|i| n.sample(&mut g) + if i % 3 == 0 && i % 2 == 0 { 10.0 } else { 0.0 })
            .collect();
        assert!(scale_ratio(&r).unwrap().2 > MIXED_RATIO);
        assert!(scale_ratio(&r[..20]).is_none());
    }
}
