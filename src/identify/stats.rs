//! Error statistics over 3-D error norms (every measured point counts once).

use serde::Serialize;

/// Statistics of a set of error norms, in millimetres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ErrorStats {
    /// Number of poses.
    pub poses: usize,
    /// Number of error norms (measured points).
    pub points: usize,
    /// Root mean square of the norms (mm).
    pub rms_mm: f64,
    /// Mean norm (mm).
    pub mean_mm: f64,
    /// Standard deviation of the norms (mm, sample, n − 1).
    pub std_mm: f64,
    /// Largest norm (mm).
    pub max_mm: f64,
    /// 95th percentile (mm, linear interpolation between order statistics).
    pub p95_mm: f64,
}

/// Percentile `q` ∈ [0, 1] of sorted values, linear interpolation (type 7).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

impl ErrorStats {
    /// Statistics of error norms given in metres, over `poses` poses.
    pub fn from_norms_m(norms: &[f64], poses: usize) -> ErrorStats {
        let n = norms.len();
        if n == 0 {
            return ErrorStats {
                poses,
                ..Default::default()
            };
        }
        let mm: Vec<f64> = norms.iter().map(|v| v * 1e3).collect();
        let mean = mm.iter().sum::<f64>() / n as f64;
        let rms = (mm.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        let std = if n > 1 {
            (mm.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let mut s = mm.clone();
        s.sort_by(f64::total_cmp);
        ErrorStats {
            poses,
            points: n,
            rms_mm: rms,
            mean_mm: mean,
            std_mm: std,
            max_mm: s[n - 1],
            p95_mm: percentile(&s, 0.95),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_known_values() {
        let s = ErrorStats::from_norms_m(&[1e-3, 2e-3, 3e-3, 4e-3], 2);
        assert!((s.mean_mm - 2.5).abs() < 1e-12);
        assert!((s.rms_mm - (7.5f64).sqrt()).abs() < 1e-12);
        assert!((s.std_mm - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((s.max_mm - 4.0).abs() < 1e-12);
        assert!((s.p95_mm - 3.85).abs() < 1e-12);
        assert_eq!(s.points, 4);
        assert_eq!(s.poses, 2);
    }
}
