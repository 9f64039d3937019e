//! HFTI: least squares with pseudo-rank determination by Householder QR with
//! column pivoting (Lawson & Hanson, *Solving Least Squares Problems*, 1974,
//! ch. 14, algorithm HFTI), on Householder reflections written for the
//! identification's tall, narrow matrices (faer holds the matrices).
//!
//! For `A x ≈ b` (`m × n`): `A P = Q R` with pivoting by largest remaining
//! column norm; the pseudo-rank `k` is the number of leading `|R_ii| > τ`. If
//! `k < n`, the `k × n` block `[R11 R12]` is reduced from the right by an
//! orthogonal `K` to `[W 0]`, and the minimum-norm solution is
//! `x = P K [W⁻¹ (Qᵀb)_{1..k}; 0]`. The pivoted-out columns `P e_{k+1..n}` are
//! the dependent (unidentifiable) columns.

// Triangular solves read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::dot::{dot, lanes_plus_tail};
use crate::error::{Error, Result};
use faer::{Mat, MatRef};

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
/// For tall matrices (`m ≥ 2n`) an unpivoted Householder QR `A = Q0 R0`
/// (`householder_qr`) comes first and the pivoted factorisation runs on
/// the `n × n` `R0` with `Q0ᵀ b`: column norms and their downdates are
/// invariant under `Q0`, so the pivot order, `R` and the solution are those
/// of the pivoted QR of `A` itself (tested), at a fraction of the cost.
///
/// Errors: mismatched sizes, non-finite input. Rank deficiency is not an
/// error: it is reported in [`Hfti::rank`].
pub fn hfti(a: MatRef<'_, f64>, b: &[f64], tau: f64) -> Result<Hfti> {
    hfti_taking_first(a, b, tau, &[])
}

/// [`hfti`] where the columns marked in `first` (by original column;
/// shorter or empty: the rest unmarked) win over unmarked ones among
/// *exactly* dependent columns. After the pivoted QR has fixed the
/// pseudo-rank `k`, a marked dependent column `d` whose residual against the
/// `k` independent columns is at rounding level (`‖r‖ ≤ 1e-8 ‖a_d‖`) is an
/// exact combination `a_d = Σ c_i a_i` of them (`c = R11⁻¹ R12 e_d`); it
/// takes the place of the unmarked independent column `u` of largest
/// `|c_u| ‖a_u‖` if that is at least `0.1 ‖a_d‖` (`u` then being an exact
/// combination of the new set, the span, the rank and the predictions are
/// unchanged), and the matrix is factored again in that column order (kept
/// only if its `k` leading `|R_ii|` still exceed `τ`). Near dependencies
/// are left to the pivoting. The identification marks the registration
/// (base frame, measured points): of a joint offset and the base rotation
/// about the same axis, or of the last joint's offset and the points'
/// rotation about its axis, the registration is identified and the joint
/// parameter reported, whatever the columns' norms (docs/guide/calibrate.md, "What `bench calibrate` does": exactly dependent parameters).
pub fn hfti_taking_first(a: MatRef<'_, f64>, b: &[f64], tau: f64, first: &[bool]) -> Result<Hfti> {
    let (m, n) = (a.nrows(), a.ncols());
    if b.len() == m && n > 0 && m >= 2 * n {
        check_finite(a, b)?;
        let (r0, c0, tail) = simd(
            #[inline(always)]
            || {
                let mut w = column_major(a);
                let taus = householder_qr(&mut w, m, n);
                let mut c = b.to_vec();
                apply_transpose(&w, m, &taus, &mut c);
                let r0 = Mat::<f64>::from_fn(n, n, |i, j| if i <= j { w[j * m + i] } else { 0.0 });
                let tail = norm2(&c[n..]);
                c.truncate(n);
                (r0, c, tail)
            },
        );
        let mut s = direct(r0.as_ref(), &c0, tau, first)?;
        s.residual_norm = s.residual_norm.hypot(tail);
        return Ok(s);
    }
    direct(a, b, tau, first)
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
    direct(a, b, tau, &[])
}

/// [`hfti_direct`] with the marked columns of [`hfti_taking_first`].
fn direct(a: MatRef<'_, f64>, b: &[f64], tau: f64, first: &[bool]) -> Result<Hfti> {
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
    Ok(simd(
        #[inline(always)]
        || hfti_kernel(a, b, tau, first),
    ))
}

/// [`hfti_direct`] on checked input.
#[inline(always)]
fn hfti_kernel(a: MatRef<'_, f64>, b: &[f64], tau: f64, first: &[bool]) -> Hfti {
    let (m, n) = (a.nrows(), a.ncols());
    let size = m.min(n);
    let mut w = column_major(a);
    let mut perm: Vec<usize> = (0..n).collect();
    let mut taus = pivoted_qr(&mut w, m, n, &mut perm);
    let diag = |w: &[f64]| -> Vec<f64> { (0..size).map(|i| w[i * m + i].abs()).collect() };
    let mut r_diag = diag(&w);
    let rank = r_diag.iter().take_while(|d| **d > tau).count();
    let marked = |c: usize| first.get(c).copied().unwrap_or(false);
    if rank < n
        && (0..n).any(marked)
        && let Some(order) = exchanges(&w, m, n, rank, &perm, &marked)
    {
        let mut v = vec![0.0; m * n];
        for (j, &c) in order.iter().enumerate() {
            for i in 0..m {
                v[j * m + i] = a[(i, c)];
            }
        }
        let tv = householder_qr(&mut v, m, n);
        let dv = diag(&v);
        if dv[..rank].iter().all(|d| *d > tau) {
            (w, taus, perm, r_diag) = (v, tv, order, dv);
        }
    }
    let qr = |i: usize, j: usize| w[j * m + i];
    // c = Qᵀ b
    let mut c = b.to_vec();
    apply_transpose(&w, m, &taus, &mut c);
    let residual_norm = norm2(&c[rank..]);
    let mut y = vec![0.0; n];
    if rank == n {
        for i in (0..n).rev() {
            let mut s = c[i];
            for j in i + 1..n {
                s -= qr(i, j) * y[j];
            }
            y[i] = s / qr(i, i);
        }
    } else if rank > 0 {
        // T = [R11 R12]ᵀ (n × k) = Z [L; 0]  ⇒  [R11 R12] = [Lᵀ 0] Zᵀ.
        let mut t = vec![0.0; n * rank];
        for i in 0..rank {
            for j in i..n {
                t[i * n + j] = qr(i, j);
            }
        }
        let tz = householder_qr(&mut t, n, rank);
        // Solve Lᵀ y = c1 (Lᵀ lower triangular; L = upper part of t), then
        // y ← Z y.
        for i in 0..rank {
            let mut s = c[i];
            for j in 0..i {
                s -= t[i * n + j] * y[j];
            }
            y[i] = s / t[i * n + i];
        }
        for j in (0..rank).rev() {
            if tz[j] != 0.0 {
                reflect(&mut y[j..], &t[j * n + j + 1..(j + 1) * n], tz[j]);
            }
        }
    }
    let mut x = vec![0.0; n];
    for j in 0..n {
        x[perm[j]] = y[j];
    }
    let r11 = Mat::<f64>::from_fn(rank, rank, |i, j| if i <= j { qr(i, j) } else { 0.0 });
    Hfti {
        c1: c[..rank].to_vec(),
        rank,
        perm,
        r_diag,
        x,
        residual_norm,
        r11,
    }
}

/// Runs `f` compiled for the widest vector instructions this CPU has
/// (pulp's runtime dispatch). The arithmetic and its order are those of the
/// scalar code — the eight partial sums of `dot` are independent lanes,
/// and nothing is fused — so the results do not depend on the CPU.
fn simd<R>(f: impl FnOnce() -> R) -> R {
    struct Op<F>(F);
    impl<R, F: FnOnce() -> R> pulp::WithSimd for Op<F> {
        type Output = R;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> R {
            (self.0)()
        }
    }
    pulp::Arch::new().dispatch(Op(f))
}

/// `A` copied into a column-major vector (`A[(i, j)]` at `j m + i`).
#[inline(always)]
fn column_major(a: MatRef<'_, f64>) -> Vec<f64> {
    let m = a.nrows();
    let mut w = vec![0.0; m * a.ncols()];
    for (j, col) in w.chunks_exact_mut(m.max(1)).enumerate() {
        for (i, v) in col.iter_mut().enumerate() {
            *v = a[(i, j)];
        }
    }
    w
}

/// Unpivoted Householder QR in place of the column-major `m × n` `w`: `R`
/// in and above the diagonal, the reflectors' tails `v_{j+1..m}` below it;
/// returns the `τ_j` (reflector `j`: `H_j = I − τ_j v vᵀ` on rows `j..m`,
/// `v_j = 1`), `min(m, n)` of them.
///
/// Left-looking in blocks of `NB` columns: each block receives the
/// reflectors of the columns before it while it stays in the L1 cache,
/// then is factored in place. Every column sees the same reflectors in the
/// same order as in the textbook right-looking loop (Golub & Van Loan,
/// alg. 5.2.1), so the result is the same to the bit; only the memory
/// traffic differs. Written for the identification's shapes (a few hundred
/// rows, a few dozen columns), where faer's blocked QR spends most of its
/// time in the scaled norm of every column tail (`results/PERFORMANCE.md`,
/// issue 14).
#[inline(always)]
fn householder_qr(w: &mut [f64], m: usize, n: usize) -> Vec<f64> {
    const NB: usize = 4; // the width of `reflect4`
    let steps = m.min(n);
    let mut taus = vec![0.0; steps];
    let mut k0 = 0;
    while k0 < n {
        let k1 = (k0 + NB).min(n);
        let (done, block) = w.split_at_mut(k0 * m);
        let block = &mut block[..(k1 - k0) * m];
        for (j, &t) in taus.iter().enumerate().take(k0) {
            if t != 0.0 {
                let v = &done[j * m + j + 1..(j + 1) * m];
                if block.len() == 4 * m {
                    let (a, rest) = block.split_at_mut(m);
                    let (b, rest) = rest.split_at_mut(m);
                    let (c, d) = rest.split_at_mut(m);
                    reflect4([&mut a[j..], &mut b[j..], &mut c[j..], &mut d[j..]], v, t);
                } else {
                    for col in block.chunks_exact_mut(m) {
                        reflect(&mut col[j..], v, t);
                    }
                }
            }
        }
        for k in k0..k1.min(steps) {
            let (left, right) = block.split_at_mut((k - k0 + 1) * m);
            let x = &mut left[(k - k0) * m + k..];
            let t = make_reflector(x);
            taus[k] = t;
            if t != 0.0 {
                let v = &x[1..];
                for col in right.chunks_exact_mut(m) {
                    reflect(&mut col[k..], v, t);
                }
            }
        }
        k0 = k1;
    }
    taus
}

/// Residual of a dependent column against the independent ones, relative to
/// its norm, below which it is an exact combination of them
/// ([`hfti_taking_first`]): rounding is ~1e-15…1e-13, a real (near)
/// dependency far above.
const EXACT: f64 = 1e-8;

/// The column order of [`hfti_taking_first`]'s exchanges on the pivoted QR
/// `w` (pseudo-rank `k`, pivot order `perm`), or `None` when no marked
/// dependent column is exactly dependent with an unmarked independent one
/// in its combination.
fn exchanges(
    w: &[f64],
    m: usize,
    n: usize,
    k: usize,
    perm: &[usize],
    marked: &dyn Fn(usize) -> bool,
) -> Option<Vec<usize>> {
    // ‖a_c‖ of every pivot position (the QR keeps column norms).
    let norms: Vec<f64> = (0..n)
        .map(|j| norm2(&w[j * m..j * m + (j + 1).min(m)]))
        .collect();
    let mut order = perm.to_vec();
    let mut taken = vec![false; k];
    for d in k..n {
        if !marked(perm[d]) {
            continue;
        }
        let col = &w[d * m..(d + 1) * m];
        let top = (d + 1).min(m);
        if norm2(&col[k.min(top)..top]) > EXACT * norms[d] {
            continue;
        }
        // c = R11⁻¹ (R e_d)_{1..k}.
        let mut c = col[..k].to_vec();
        for i in (0..k).rev() {
            for j in i + 1..k {
                c[i] -= w[j * m + i] * c[j];
            }
            c[i] /= w[i * m + i];
        }
        let best = (0..k)
            .filter(|&u| !marked(perm[u]) && !taken[u])
            .map(|u| (u, c[u].abs() * norms[u]))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((u, part)) = best
            && part >= 0.1 * norms[d]
        {
            order.swap(u, d);
            taken[u] = true;
        }
    }
    (order != perm).then_some(order)
}

/// Relative difference below which two partial column norms count as equal
/// in [`pivoted_qr`]'s choice of pivot (well above the rounding of the
/// downdated norms, ~1e-15…1e-13; far below any difference that matters for
/// revealing the rank).
const TIE: f64 = 1e-10;

/// Householder QR with column pivoting (Businger & Golub 1965; LAPACK
/// `dlaqp2`) in place of the column-major `m × n` `w`, layout as
/// [`householder_qr`]: at step `j` the remaining column of largest partial
/// norm (of those equal to it within [`TIE`], the first in the original
/// order) is swapped to position `j` (`perm`
/// follows), the partial norms are downdated, and recomputed where the
/// downdate has cancelled (`1 − (r_jk/ν_k)² · (ν_k/ν_k⁰)² ≤ √ε`).
#[inline(always)]
fn pivoted_qr(w: &mut [f64], m: usize, n: usize, perm: &mut [usize]) -> Vec<f64> {
    let steps = m.min(n);
    if steps == 0 {
        return Vec::new();
    }
    let mut taus = vec![0.0; steps];
    let mut vn1: Vec<f64> = w.chunks_exact(m).map(norm2).collect();
    let mut vn2 = vn1.clone();
    let tol = f64::EPSILON.sqrt();
    for j in 0..steps {
        let mut p = j;
        for k in j + 1..n {
            if vn1[k] > vn1[p] {
                p = k;
            }
        }
        // Among columns whose partial norms tie to rounding (exactly
        // dependent parameters: a joint offset and the base rotation about
        // the same axis), the first in the caller's order is taken, so which
        // of them is identified does not depend on rounding.
        let tie = vn1[p] * (1.0 - TIE);
        for k in j..n {
            if vn1[k] >= tie && perm[k] < perm[p] {
                p = k;
            }
        }
        if p != j {
            let (lo, hi) = w.split_at_mut(p * m);
            lo[j * m..(j + 1) * m].swap_with_slice(&mut hi[..m]);
            perm.swap(j, p);
            vn1[p] = vn1[j];
            vn2[p] = vn2[j];
        }
        let (left, right) = w.split_at_mut((j + 1) * m);
        let x = &mut left[j * m + j..];
        let t = make_reflector(x);
        taus[j] = t;
        let v = &x[1..];
        for (k, col) in right.chunks_exact_mut(m).enumerate() {
            let k = j + 1 + k;
            if t != 0.0 {
                reflect(&mut col[j..], v, t);
            }
            if vn1[k] != 0.0 {
                let r = col[j].abs() / vn1[k];
                let temp = (1.0 - r * r).max(0.0);
                let ratio = vn1[k] / vn2[k];
                if temp * ratio * ratio <= tol {
                    vn1[k] = norm2(&col[j + 1..]);
                    vn2[k] = vn1[k];
                } else {
                    vn1[k] *= temp.sqrt();
                }
            }
        }
    }
    taus
}

/// `c ← Qᵀ c = H_{k−1} ⋯ H_0 c` for the reflectors of [`householder_qr`] or
/// [`pivoted_qr`] in the column-major `w` with `m` rows.
#[inline(always)]
fn apply_transpose(w: &[f64], m: usize, taus: &[f64], c: &mut [f64]) {
    for (j, &t) in taus.iter().enumerate() {
        if t != 0.0 {
            reflect(&mut c[j..], &w[j * m + j + 1..(j + 1) * m], t);
        }
    }
}

/// Turns `x` into `(β, v_tail)` with `(I − τ v vᵀ) x = β e₁`,
/// `v = (1, v_tail)`, `β = −sign(x₁) ‖x‖` (LAPACK `dlarfg`), and returns `τ`
/// (0, `x` untouched, when `x` is already a multiple of `e₁`).
#[inline(always)]
fn make_reflector(x: &mut [f64]) -> f64 {
    let alpha = x[0];
    let sigma = norm2(&x[1..]);
    if sigma == 0.0 {
        return 0.0;
    }
    let norm = alpha.hypot(sigma);
    let beta = -norm.copysign(alpha);
    let inv = 1.0 / (alpha - beta);
    for v in x[1..].iter_mut() {
        *v *= inv;
    }
    x[0] = beta;
    (beta - alpha) / beta
}

/// `y ← (I − τ v vᵀ) y` with `v = (1, v_tail)`.
#[inline(always)]
fn reflect(y: &mut [f64], v_tail: &[f64], tau: f64) {
    let s = tau * (y[0] + dot(v_tail, &y[1..]));
    y[0] -= s;
    axpy(&mut y[1..], -s, v_tail);
}

/// [`reflect`] on four vectors at once: the four dot products share the
/// loads of `v` and run as independent chains (the same sums, in the same
/// order, as four calls of [`reflect`]).
#[inline(always)]
fn reflect4(y: [&mut [f64]; 4], v_tail: &[f64], tau: f64) {
    let mut acc = [[0.0; 8]; 4];
    let full = v_tail.len() / 8 * 8;
    for k in (0..full).step_by(8) {
        let v = &v_tail[k..k + 8];
        for (a, yc) in acc.iter_mut().zip(&y) {
            let yy = &yc[1 + k..9 + k];
            for l in 0..8 {
                a[l] += v[l] * yy[l];
            }
        }
    }
    for (a, yc) in acc.iter().zip(y) {
        let s = tau * (yc[0] + lanes_plus_tail(a, &v_tail[full..], &yc[1 + full..]));
        yc[0] -= s;
        axpy(&mut yc[1..], -s, v_tail);
    }
}

/// `‖x‖₂`, rescaled by `max |xᵢ|` when the plain sum of squares would
/// over- or underflow.
#[inline(always)]
fn norm2(x: &[f64]) -> f64 {
    let s = dot(x, x);
    if s.is_finite() && s > f64::MIN_POSITIVE / f64::EPSILON {
        return s.sqrt();
    }
    let big = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if big == 0.0 {
        return 0.0;
    }
    let t: f64 = x.iter().map(|v| (v / big) * (v / big)).sum();
    big * t.sqrt()
}

/// `y += a x`.
#[inline(always)]
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (u, v) in y.iter_mut().zip(x) {
        *u += a * v;
    }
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

    /// `Q` (m × m) of reflectors in the layout of `householder_qr`.
    fn q_of(w: &[f64], m: usize, taus: &[f64]) -> Mat<f64> {
        let mut q = Mat::<f64>::identity(m, m);
        for c in 0..m {
            let mut col: Vec<f64> = (0..m).map(|i| q[(i, c)]).collect();
            for j in (0..taus.len()).rev() {
                if taus[j] != 0.0 {
                    reflect(&mut col[j..], &w[j * m + j + 1..(j + 1) * m], taus[j]);
                }
            }
            for i in 0..m {
                q[(i, c)] = col[i];
            }
        }
        q
    }

    #[test]
    fn householder_qr_factors_and_matches_the_right_looking_loop_to_the_bit() {
        for (m, n) in [(37, 9), (12, 12), (5, 8), (1, 3)] {
            let a = random(m, n, (m * n) as u64);
            let mut w = column_major(a.as_ref());
            let taus = householder_qr(&mut w, m, n);
            // A = Q R.
            let q = q_of(&w, m, &taus);
            let r = Mat::<f64>::from_fn(m, n, |i, j| if i <= j { w[j * m + i] } else { 0.0 });
            let err = (&q * &r - &a).norm_max();
            assert!(err < 1e-14, "{m}×{n}: ‖QR − A‖ = {err:e}");
            // The textbook right-looking loop gives the same bits.
            let mut v = column_major(a.as_ref());
            for j in 0..m.min(n) {
                let (left, right) = v.split_at_mut((j + 1) * m);
                let x = &mut left[j * m + j..];
                let t = make_reflector(x);
                assert_eq!(t.to_bits(), taus[j].to_bits());
                for col in right.chunks_exact_mut(m) {
                    if t != 0.0 {
                        reflect(&mut col[j..], &x[1..], t);
                    }
                }
            }
            assert!(v.iter().zip(&w).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
    }

    #[test]
    fn pivoted_qr_factors_with_non_increasing_diagonal() {
        let (m, n) = (40, 10);
        let mut a = random(m, n, 11);
        for i in 0..m {
            // A dependent column and a tiny one: the pivots put them last.
            a[(i, 2)] = a[(i, 7)] + 2.0 * a[(i, 0)];
            a[(i, 5)] *= 1e-9;
        }
        let mut w = column_major(a.as_ref());
        let mut perm: Vec<usize> = (0..n).collect();
        let taus = pivoted_qr(&mut w, m, n, &mut perm);
        let q = q_of(&w, m, &taus);
        let r = Mat::<f64>::from_fn(m, n, |i, j| if i <= j { w[j * m + i] } else { 0.0 });
        let ap = Mat::<f64>::from_fn(m, n, |i, j| a[(i, perm[j])]);
        assert!((&q * &r - &ap).norm_max() < 1e-13);
        let d: Vec<f64> = (0..n).map(|j| w[j * m + j].abs()).collect();
        assert!(d.windows(2).all(|p| p[1] <= p[0] * (1.0 + 1e-12)), "{d:?}");
        assert!(d[n - 1] < 1e-12, "{d:?}");
        assert!(perm[n - 2] == 5 || perm[n - 1] == 5, "{perm:?}");
    }

    /// Of two exactly dependent columns whose norms differ only by rounding,
    /// the first is identified and the second reported dependent, whichever
    /// of them rounding makes larger (tall and direct paths).
    #[test]
    fn rounding_ties_keep_the_first_of_dependent_columns() {
        for bump in [1.0 + 1e-14, 1.0 - 1e-14] {
            for m in [12, 40] {
                let mut a = random(m, 6, 21);
                for i in 0..m {
                    a[(i, 4)] = a[(i, 1)] * bump;
                }
                let b: Vec<f64> = (0..m).map(|i| (i as f64 * 0.7).sin()).collect();
                let h = hfti(a.as_ref(), &b, 1e-9).unwrap();
                assert_eq!(h.rank, 5);
                assert_eq!(h.dependent(), vec![4], "bump {bump}, {m} rows");
            }
        }
    }

    /// A marked column of an exactly dependent set is identified and an
    /// unmarked one reported, even when plain pivoting drops the marked one;
    /// the predictions equal plain HFTI's; without marks the result is plain
    /// HFTI's to the bit; a marked zero column and a marked column only
    /// nearly dependent (1e-6 relative) are left to the pivoting (tall and
    /// direct paths).
    #[test]
    fn marked_columns_win_among_exactly_dependent_ones() {
        for m in [12, 40] {
            let mut a = random(m, 6, 33);
            // Column 4 = 3 × column 0 + column 2: the set {0, 2, 4}.
            for i in 0..m {
                a[(i, 4)] = 3.0 * a[(i, 0)] + a[(i, 2)];
            }
            let b: Vec<f64> = (0..m).map(|i| (i as f64 * 0.3).cos()).collect();
            let plain = hfti(a.as_ref(), &b, 1e-9).unwrap();
            assert_eq!(plain.rank, 5);
            // Plain pivoting keeps the largest, column 4, and drops 0 or 2.
            let dropped = plain.dependent()[0];
            assert!(dropped == 0 || dropped == 2, "{:?}", plain.dependent());
            let mut marked = [false; 6];
            marked[dropped] = true;
            let h = hfti_taking_first(a.as_ref(), &b, 1e-9, &marked).unwrap();
            assert_eq!(h.rank, 5);
            let now = h.dependent()[0];
            assert!(
                now != dropped && [0, 2, 4].contains(&now),
                "{m} rows: {:?}",
                h.dependent()
            );
            let (x, y) = (h.basic_solution(), plain.basic_solution());
            for i in 0..m {
                let pred = |x: &[f64]| (0..6).map(|j| a[(i, j)] * x[j]).sum::<f64>();
                assert!((pred(&x) - pred(&y)).abs() < 1e-10, "{m} rows, row {i}");
            }
            assert!((h.residual_norm - plain.residual_norm).abs() < 1e-12);
            let none = hfti_taking_first(a.as_ref(), &b, 1e-9, &[]).unwrap();
            assert_eq!(none.perm, plain.perm);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&none.x), bits(&plain.x));
            // A marked zero column stays dependent.
            let mut z = a.clone();
            for i in 0..m {
                z[(i, 1)] = 0.0;
            }
            let hz = hfti_taking_first(z.as_ref(), &b, 1e-9, &[false, true]).unwrap();
            assert_eq!(hz.rank, 4);
            assert!(hz.dependent().contains(&1));
            // Nearly dependent (above rounding): the pivoting decides.
            let mut near = a.clone();
            for i in 0..m {
                near[(i, 4)] += 1e-6 * ((i * 5 % 7) as f64 - 3.0);
            }
            assert_eq!(
                hfti(near.as_ref(), &b, 1e-4).unwrap().dependent()[0],
                dropped
            );
            let pn = hfti(near.as_ref(), &b, 1e-4).unwrap();
            let hn = hfti_taking_first(near.as_ref(), &b, 1e-4, &marked).unwrap();
            assert_eq!(pn.rank, 5);
            assert_eq!(hn.perm, pn.perm);
        }
    }

    #[test]
    fn extreme_scales_neither_overflow_nor_underflow() {
        let a = random(30, 4, 3);
        let b: Vec<f64> = (0..30).map(|i| (i as f64).cos()).collect();
        let h = hfti(a.as_ref(), &b, 1e-9).unwrap();
        for s in [1e-200, 1e200] {
            let a_s = Mat::<f64>::from_fn(30, 4, |i, j| a[(i, j)] * s);
            let hs = hfti(a_s.as_ref(), &b, 1e-9 * s).unwrap();
            assert_eq!(hs.rank, 4);
            assert_eq!(hs.perm, h.perm);
            for (x, y) in hs.x.iter().zip(&h.x) {
                assert!(
                    (x * s - y).abs() < 1e-12 * y.abs().max(1.0),
                    "{s:e}: {x} {y}"
                );
            }
        }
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
