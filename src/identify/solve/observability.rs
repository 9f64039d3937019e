//! Observability indices of a pose set (docs/DESIGN.md §3), from the singular values
//! `σ_1 ≥ … ≥ σ_L` of the scaled Jacobian over `P` poses:
//! `O1 = (σ_1 ⋯ σ_L)^{1/L} / √P` (Borm & Menq), `O2 = σ_L / σ_1` (Driels &
//! Pathre), `O3 = σ_L` (Nahvi), `O4 = σ_L² / σ_1` (Nahvi & Hollerbach).

use crate::error::{Error, Result};
use faer::MatRef;
use serde::Serialize;

/// The four indices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Observability {
    /// Geometric mean of the singular values over √P.
    pub o1: f64,
    /// Inverse condition number.
    pub o2: f64,
    /// Smallest singular value.
    pub o3: f64,
    /// Noise amplification index.
    pub o4: f64,
}

impl Observability {
    /// From singular values (any order) and the pose count.
    pub fn from_singular_values(sv: &[f64], poses: usize) -> Observability {
        let l = sv.len().max(1) as f64;
        let max = sv.iter().cloned().fold(0.0, f64::max);
        let min = sv.iter().cloned().fold(f64::INFINITY, f64::min);
        let log_mean = sv.iter().map(|s| s.max(1e-300).ln()).sum::<f64>() / l;
        Observability {
            o1: log_mean.exp() / (poses.max(1) as f64).sqrt(),
            o2: if max > 0.0 { min / max } else { 0.0 },
            o3: min,
            o4: if max > 0.0 { min * min / max } else { 0.0 },
        }
    }

    /// Of a scaled Jacobian over `poses` poses.
    pub fn of(jac: MatRef<'_, f64>, poses: usize) -> Result<Observability> {
        let sv = jac
            .to_owned()
            .singular_values()
            .map_err(|e| Error::Numerics(format!("SVD of the scaled Jacobian: {e:?}")))?;
        Ok(Observability::from_singular_values(&sv, poses))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_of_known_singular_values() {
        // diag(4, 2, 1) over 4 poses (12 rows in practice; the indices only see σ).
        let jac =
            faer::Mat::<f64>::from_fn(3, 3, |i, j| if i == j { [4.0, 2.0, 1.0][i] } else { 0.0 });
        let o = Observability::of(jac.as_ref(), 4).unwrap();
        assert!((o.o1 - 2.0 / 2.0).abs() < 1e-12, "{o:?}");
        assert!((o.o2 - 0.25).abs() < 1e-12);
        assert!((o.o3 - 1.0).abs() < 1e-12);
        assert!((o.o4 - 0.25).abs() < 1e-12);
    }
}
