//! HFTI: least squares with pseudo-rank determination by Householder QR with
//! column pivoting (Lawson & Hanson, *Solving Least Squares Problems*, 1974,
//! ch. 14, algorithm HFTI), written on faer's pivoted-QR and Householder kernels.
//!
//! For `A x ≈ b` (`m × n`): `A P = Q R` with pivoting by largest remaining
//! column norm; the pseudo-rank `k` is the number of leading `|R_ii| > τ`. If
//! `k < n`, the `k × n` block `[R11 R12]` is reduced from the right by an
//! orthogonal `K` to `[W 0]`, and the minimum-norm solution is
//! `x = P K [W⁻¹ (Qᵀb)_{1..k}; 0]`. The pivoted-out columns `P e_{k+1..n}` are
//! the dependent (unidentifiable) columns.

// Triangular solves read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::error::{Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::householder;
use faer::linalg::qr::{col_pivoting, no_pivoting};
use faer::{Conj, Mat, MatRef, Par};

/// The result of an HFTI solve.
#[derive(Debug, Clone)]
pub struct Hfti {
    /// `(Qᵀ b)_{1..k}` for the basic solution.
    pub c1: Vec<f64>,
    /// Pseudo-rank `k`.
    pub rank: usize,
    /// `perm[j]` is the original column at pivot position `j`; the first `rank`
    /// are the independent columns, the rest the dependent ones.
    pub perm: Vec<usize>,
    /// `|R_jj|` in pivot order.
    pub r_diag: Vec<f64>,
    /// Minimum-norm least-squares solution (original column order).
    pub x: Vec<f64>,
    /// Norm of the residual `‖A x − b‖`.
    pub residual_norm: f64,
    /// The `k × k` upper-triangular `R11` (pivot order), for covariances.
    pub r11: Mat<f64>,
}

impl Hfti {
    /// Original indices of the dependent columns (pivoted out).
    pub fn dependent(&self) -> Vec<usize> {
        self.perm[self.rank..].to_vec()
    }

    /// The basic solution: least squares over the independent columns only,
    /// the dependent ones set to zero (`R11 y = (Qᵀb)_{1..k}`). Since the pivoted
    /// QR of `A` restricted to `perm[..k]` has the factor `R11`, this is the
    /// least-squares solution of the reduced problem. Original column order.
    pub fn basic_solution(&self) -> Vec<f64> {
        let k = self.rank;
        let mut y = vec![0.0; k];
        for i in (0..k).rev() {
            let mut s = self.c1[i];
            for j in i + 1..k {
                s -= self.r11[(i, j)] * y[j];
            }
            y[i] = s / self.r11[(i, i)];
        }
        let mut x = vec![0.0; self.perm.len()];
        for (j, v) in y.into_iter().enumerate() {
            x[self.perm[j]] = v;
        }
        x
    }

    /// `(A_kᵀ A_k)⁻¹` for the independent columns `A_k` (pivot order
    /// `perm[..rank]`), from `R11⁻¹ R11⁻ᵀ`.
    pub fn inverse_normal_matrix(&self) -> Mat<f64> {
        let k = self.rank;
        // Rinv = R11⁻¹ (upper triangular), by back substitution on columns of I.
        let mut rinv = Mat::<f64>::zeros(k, k);
        for c in 0..k {
            for i in (0..=c).rev() {
                let mut s = if i == c { 1.0 } else { 0.0 };
                for j in i + 1..=c {
                    s -= self.r11[(i, j)] * rinv[(j, c)];
                }
                rinv[(i, c)] = s / self.r11[(i, i)];
            }
        }
        &rinv * rinv.transpose()
    }
}

/// `(AᵀA)⁻¹` of a full-rank `A` in its own column order, from the pivoted
/// QR's `R11` (never forming `AᵀA`, whose condition number is the square of
/// `A`'s): the one covariance routine of the crate. An error when `A` has a
/// column dependent at tolerance `tau`.
pub fn inverse_normal(a: MatRef<'_, f64>, tau: f64) -> Result<Mat<f64>> {
    let n = a.ncols();
    let h = hfti(a, &vec![0.0; a.nrows()], tau)?;
    if h.rank < n {
        return Err(Error::Numerics(format!(
            "singular information matrix: rank {} of {n} columns",
            h.rank
        )));
    }
    let inv = h.inverse_normal_matrix();
    // Row/column k of `inv` belongs to column perm[k] of A.
    let mut at = vec![0; n];
    for (k, &c) in h.perm.iter().enumerate() {
        at[c] = k;
    }
    Ok(Mat::from_fn(n, n, |i, j| inv[(at[i], at[j])]))
}

/// Solves `A x ≈ b` by HFTI with absolute pseudo-rank tolerance `tau`.
///
/// For tall matrices (`m ≥ 2n`) an unpivoted blocked QR `A = Q0 R0` comes
/// first and the pivoted factorisation runs on the `n × n` `R0` with
/// `Q0ᵀ b`: column norms and their downdates are invariant under `Q0`, so the
/// pivot order, `R` and the solution are those of the pivoted QR of `A`
/// itself (tested), at a fraction of the cost.
///
/// Errors: mismatched sizes, non-finite input. Rank deficiency is not an
/// error: it is reported in [`Hfti::rank`].
pub fn hfti(a: MatRef<'_, f64>, b: &[f64], tau: f64) -> Result<Hfti> {
    let (m, n) = (a.nrows(), a.ncols());
    if b.len() == m && n > 0 && m >= 2 * n {
        check_finite(a, b)?;
        let bs = no_pivoting::factor::recommended_block_size::<f64>(m, n).max(1);
        let par = Par::Seq;
        let req = StackReq::any_of(&[
            no_pivoting::factor::qr_in_place_scratch::<f64>(m, n, bs, par, Default::default()),
            householder::apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<
                f64,
            >(m, bs, 1),
        ]);
        let mut buf = MemBuffer::new(req);
        let stack = MemStack::new(&mut buf);
        let mut qr = a.to_owned();
        let mut h = Mat::<f64>::zeros(bs, n);
        no_pivoting::factor::qr_in_place(qr.as_mut(), h.as_mut(), par, stack, Default::default());
        let mut c = Mat::<f64>::from_fn(m, 1, |i, _| b[i]);
        householder::apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
            qr.as_ref(),
            h.as_ref(),
            Conj::No,
            c.as_mut(),
            par,
            stack,
        );
        let r0 = Mat::<f64>::from_fn(n, n, |i, j| if i <= j { qr[(i, j)] } else { 0.0 });
        let c0: Vec<f64> = (0..n).map(|i| c[(i, 0)]).collect();
        let tail: f64 = (n..m).map(|i| c[(i, 0)] * c[(i, 0)]).sum();
        let mut s = hfti_direct(r0.as_ref(), &c0, tau)?;
        s.residual_norm = (s.residual_norm * s.residual_norm + tail).sqrt();
        return Ok(s);
    }
    hfti_direct(a, b, tau)
}

fn check_finite(a: MatRef<'_, f64>, b: &[f64]) -> Result<()> {
    let finite = (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].is_finite()))
        && b.iter().all(|v| v.is_finite());
    if finite {
        Ok(())
    } else {
        Err(Error::Numerics(
            "HFTI: matrix or right-hand side is not finite".into(),
        ))
    }
}

/// HFTI with the pivoted QR applied to `A` directly.
pub fn hfti_direct(a: MatRef<'_, f64>, b: &[f64], tau: f64) -> Result<Hfti> {
    let (m, n) = (a.nrows(), a.ncols());
    if b.len() != m {
        return Err(Error::Numerics(format!(
            "HFTI: right-hand side has {} rows, matrix {m}",
            b.len()
        )));
    }
    if n == 0 {
        return Ok(Hfti {
            c1: vec![],
            rank: 0,
            perm: vec![],
            r_diag: vec![],
            x: vec![],
            residual_norm: b.iter().map(|v| v * v).sum::<f64>().sqrt(),
            r11: Mat::zeros(0, 0),
        });
    }
    check_finite(a, b)?;
    let size = m.min(n);
    let bs = no_pivoting::factor::recommended_block_size::<f64>(m, n).max(1);
    let par = Par::Seq;
    let req = StackReq::any_of(&[
        col_pivoting::factor::qr_in_place_scratch::<usize, f64>(m, n, bs, par, Default::default()),
        householder::apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<f64>(
            m, bs, 1,
        ),
        no_pivoting::factor::qr_in_place_scratch::<f64>(n, size, bs, par, Default::default()),
        householder::apply_block_householder_sequence_on_the_left_in_place_scratch::<f64>(n, bs, 1),
    ]);
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);

    let mut qr = a.to_owned();
    let mut h = Mat::<f64>::zeros(bs, size);
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    col_pivoting::factor::qr_in_place(
        qr.as_mut(),
        h.as_mut(),
        &mut perm,
        &mut perm_inv,
        par,
        stack,
        Default::default(),
    );
    // c = Qᵀ b
    let mut c = Mat::<f64>::zeros(m, 1);
    for i in 0..m {
        c[(i, 0)] = b[i];
    }
    householder::apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
        qr.as_ref(),
        h.as_ref(),
        Conj::No,
        c.as_mut(),
        par,
        stack,
    );
    let r_diag: Vec<f64> = (0..size).map(|i| qr[(i, i)].abs()).collect();
    let rank = r_diag.iter().take_while(|d| **d > tau).count();
    let residual_norm = (rank..m).map(|i| c[(i, 0)] * c[(i, 0)]).sum::<f64>().sqrt();
    let mut y = vec![0.0; n];
    if rank == n {
        for i in (0..n).rev() {
            let mut s = c[(i, 0)];
            for j in i + 1..n {
                s -= qr[(i, j)] * y[j];
            }
            y[i] = s / qr[(i, i)];
        }
    } else if rank > 0 {
        // T = [R11 R12]ᵀ (n × k) = Z [L; 0]  ⇒  [R11 R12] = [Lᵀ 0] Zᵀ.
        let mut t = Mat::<f64>::zeros(n, rank);
        for i in 0..rank {
            for j in i..n {
                t[(j, i)] = qr[(i, j)];
            }
        }
        let bs2 = no_pivoting::factor::recommended_block_size::<f64>(n, rank).max(1);
        let mut h2 = Mat::<f64>::zeros(bs2, rank);
        no_pivoting::factor::qr_in_place(t.as_mut(), h2.as_mut(), par, stack, Default::default());
        // Solve Lᵀ w = c1 (Lᵀ lower triangular; L = upper part of t).
        let mut w = Mat::<f64>::zeros(n, 1);
        for i in 0..rank {
            let mut s = c[(i, 0)];
            for j in 0..i {
                s -= t[(j, i)] * w[(j, 0)];
            }
            w[(i, 0)] = s / t[(i, i)];
        }
        householder::apply_block_householder_sequence_on_the_left_in_place_with_conj(
            t.as_ref(),
            h2.as_ref(),
            Conj::No,
            w.as_mut(),
            par,
            stack,
        );
        for (j, yj) in y.iter_mut().enumerate() {
            *yj = w[(j, 0)];
        }
    }
    let mut x = vec![0.0; n];
    for j in 0..n {
        x[perm[j]] = y[j];
    }
    let mut r11 = Mat::<f64>::zeros(rank, rank);
    for i in 0..rank {
        for j in i..rank {
            r11[(i, j)] = qr[(i, j)];
        }
    }
    Ok(Hfti {
        c1: (0..rank).map(|i| c[(i, 0)]).collect(),
        rank,
        perm,
        r_diag,
        x,
        residual_norm,
        r11,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(m: usize, n: usize, seed: u64) -> Mat<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        Mat::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0))
    }

    #[test]
    fn full_rank_matches_normal_equations() {
        let a = random(40, 6, 1);
        let x0: Vec<f64> = (0..6).map(|i| i as f64 - 2.5).collect();
        let b: Vec<f64> = (0..40)
            .map(|i| {
                (0..6).map(|j| a[(i, j)] * x0[j]).sum::<f64>() + 1e-3 * ((i * 7 % 5) as f64 - 2.0)
            })
            .collect();
        let s = hfti(a.as_ref(), &b, 1e-10).unwrap();
        assert_eq!(s.rank, 6);
        // Residual orthogonal to the columns: Aᵀ (A x − b) = 0.
        for j in 0..6 {
            let g: f64 = (0..40)
                .map(|i| a[(i, j)] * ((0..6).map(|k| a[(i, k)] * s.x[k]).sum::<f64>() - b[i]))
                .sum();
            assert!(g.abs() < 1e-12, "gradient {g}");
        }
        // Covariance: (AᵀA)⁻¹ (pivot order) times AᵀA (pivot order) = I.
        let inv = s.inverse_normal_matrix();
        for r in 0..6 {
            for c in 0..6 {
                let v: f64 = (0..6)
                    .map(|k| {
                        inv[(r, k)]
                            * (0..40)
                                .map(|i| a[(i, s.perm[k])] * a[(i, s.perm[c])])
                                .sum::<f64>()
                    })
                    .sum();
                assert!((v - if r == c { 1.0 } else { 0.0 }).abs() < 1e-10);
            }
        }
    }

    #[test]
    fn rank_deficient_gives_minimum_norm_solution_and_dependent_columns() {
        // Column 3 = column 0 + column 1; column 5 = 2 × column 2.
        let mut a = random(30, 6, 2);
        for i in 0..30 {
            a[(i, 3)] = a[(i, 0)] + a[(i, 1)];
            a[(i, 5)] = 2.0 * a[(i, 2)];
        }
        let b: Vec<f64> = (0..30).map(|i| a[(i, 3)] + a[(i, 4)]).collect();
        let s = hfti(a.as_ref(), &b, 1e-9).unwrap();
        assert_eq!(s.rank, 4);
        let dep = s.dependent();
        assert_eq!(dep.len(), 2);
        // The solution fits exactly …
        assert!(s.residual_norm < 1e-12);
        for i in 0..30 {
            let r: f64 = (0..6).map(|j| a[(i, j)] * s.x[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-12);
        }
        // … and is the minimum-norm one: orthogonal to the null space
        // n1 = e0 + e1 − e3, n2 = 2 e2 − e5.
        let n1 = s.x[0] + s.x[1] - s.x[3];
        let n2 = 2.0 * s.x[2] - s.x[5];
        assert!(n1.abs() < 1e-12 && n2.abs() < 1e-12, "{n1} {n2}");
        // The basic solution keeps the dependent columns at zero and fits as well.
        let xb = s.basic_solution();
        for d in &dep {
            assert_eq!(xb[*d], 0.0);
        }
        for i in 0..30 {
            let r: f64 = (0..6).map(|j| a[(i, j)] * xb[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-12);
        }
    }

    #[test]
    fn tall_path_equals_direct_pivoted_qr() {
        let mut a = random(90, 8, 5);
        for i in 0..90 {
            a[(i, 6)] = a[(i, 1)] - 0.5 * a[(i, 4)];
        }
        let b: Vec<f64> = (0..90).map(|i| (i as f64 * 0.3).sin()).collect();
        let s = hfti(a.as_ref(), &b, 1e-9).unwrap();
        let d = hfti_direct(a.as_ref(), &b, 1e-9).unwrap();
        assert_eq!(s.rank, 7);
        assert_eq!(s.rank, d.rank);
        assert_eq!(s.perm, d.perm);
        for (x, y) in s.r_diag.iter().zip(&d.r_diag).take(s.rank) {
            assert!((x - y).abs() < 1e-12 * x.max(1.0));
        }
        for (x, y) in s.x.iter().zip(&d.x) {
            assert!((x - y).abs() < 1e-10, "{x} {y}");
        }
        assert!((s.residual_norm - d.residual_norm).abs() < 1e-12);
        let (xb, yb) = (s.basic_solution(), d.basic_solution());
        for (x, y) in xb.iter().zip(&yb) {
            assert!((x - y).abs() < 1e-10);
        }
    }

    #[test]
    fn zero_matrix_has_rank_zero_and_non_finite_is_an_error() {
        let a = Mat::<f64>::zeros(5, 3);
        let s = hfti(a.as_ref(), &[1.0; 5], 1e-12).unwrap();
        assert_eq!(s.rank, 0);
        assert!(s.x.iter().all(|v| *v == 0.0));
        let mut a = random(5, 3, 3);
        a[(2, 1)] = f64::NAN;
        assert!(hfti(a.as_ref(), &[1.0; 5], 1e-12).is_err());
    }

    /// `inverse_normal` is `(AᵀA)⁻¹` in A's column order (against an LU
    /// inverse of a well-conditioned `AᵀA`), and a dependent column is an error.
    #[test]
    fn inverse_normal_matches_the_normal_equations() {
        let a = random(40, 5, 11);
        let inv = inverse_normal(a.as_ref(), 1e-12).unwrap();
        let n = nalgebra::DMatrix::from_fn(40, 5, |i, j| a[(i, j)]);
        let direct = (n.transpose() * &n).try_inverse().unwrap();
        for i in 0..5 {
            for j in 0..5 {
                assert!((inv[(i, j)] - direct[(i, j)]).abs() < 1e-10 * direct[(i, i)].abs());
            }
        }
        let mut d = a.clone();
        for r in 0..40 {
            d[(r, 3)] = 2.0 * d[(r, 1)];
        }
        assert!(inverse_normal(d.as_ref(), 1e-9).is_err());
    }
}
