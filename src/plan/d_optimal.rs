//! D-optimal pose selection (docs/DESIGN.md §3): greedy construction, then exchange
//! (Fedorov / DETMAX: swap a chosen pose for a candidate while
//! `det(J_sᵀ J_s)` grows), on the nominal model's scaled Jacobian of the
//! parameters to identify. Each pose contributes a `3k × m` block `J_p`
//! (k measured points); adding it multiplies the determinant by
//! `det(I + J_p M⁻¹ J_pᵀ)` (matrix determinant lemma), so candidates are
//! compared without refactorising `M`.

use crate::dot::dot;
use crate::error::{Error, Result};
use crate::identify::solve::gauss_newton::LeastSquares;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use nalgebra::DMatrix;

/// The scaled Jacobian block of every candidate for the parameters `cols`.
fn blocks(
    model: &KinematicModel,
    p: &[f64],
    candidates: &[Observation],
    cols: &[usize],
) -> Vec<DMatrix<f64>> {
    use rayon::prelude::*;
    candidates
        .par_iter()
        .map(|c| {
            let one = std::slice::from_ref(c);
            let pb = CalibrationProblem::new(model, one);
            let mut jac = faer::Mat::zeros(0, 0);
            let mut res = Vec::new();
            pb.jacobian(p, cols, &mut jac, &mut res);
            DMatrix::from_fn(jac.nrows(), jac.ncols(), |i, j| jac[(i, j)])
        })
        .collect()
}

/// Candidates per chunk of the stacked blocks: fixed, so every gain is
/// computed by the same arithmetic whatever the thread count.
const CHUNK: usize = 64;

/// Rank updates of `B = M⁻¹ Jᵀ` between two exact recomputations (from a
/// fresh inverse of the accumulated `M`), which bound the rounding the
/// updates accumulate.
const REFRESH: usize = 16;

/// A chunk of [`CHUNK`] candidates: their blocks stacked, `B = M⁻¹ J_chunkᵀ`
/// for the current information matrix `M`, and each candidate's
/// `J_c M⁻¹ J_cᵀ`.
struct Chunk {
    /// Index of the chunk's first candidate.
    first: usize,
    /// The chunk's blocks side by side, transposed (`m × rows`, so a
    /// block's row is a contiguous column).
    cols: DMatrix<f64>,
    /// Row offsets of the blocks (one more than the candidates).
    offsets: Vec<usize>,
    /// `M⁻¹ J_chunkᵀ` (`m × rows`).
    b: DMatrix<f64>,
    /// `J_c M⁻¹ J_cᵀ` of each candidate (`r × r`, row-major, both
    /// triangles), candidate `k` from `s_offsets[k]`.
    s: Vec<f64>,
    /// Offsets into `s` (one more than the candidates).
    s_offsets: Vec<usize>,
}

impl Chunk {
    fn new(first: usize, bs: &[DMatrix<f64>], m: usize) -> Chunk {
        let mut offsets = vec![0];
        let mut s_offsets = vec![0];
        for b in bs {
            offsets.push(offsets[offsets.len() - 1] + b.nrows());
            s_offsets.push(s_offsets[s_offsets.len() - 1] + b.nrows() * b.nrows());
        }
        let mut cols = DMatrix::zeros(m, offsets[bs.len()]);
        for (b, &o) in bs.iter().zip(&offsets) {
            cols.view_mut((0, o), (m, b.nrows()))
                .copy_from(&b.transpose());
        }
        Chunk {
            first,
            b: DMatrix::zeros(m, cols.ncols()),
            cols,
            s: vec![0.0; s_offsets[bs.len()]],
            s_offsets,
            offsets,
        }
    }

    /// Candidates in the chunk.
    fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Rows `lo..lo + r` of candidate `k` (local index).
    fn rows(&self, k: usize) -> (usize, usize) {
        (self.offsets[k], self.offsets[k + 1] - self.offsets[k])
    }

    /// `B = M⁻¹ Jᵀ` from the inverse itself.
    fn refresh(&mut self, minv: &DMatrix<f64>) {
        minv.mul_to(&self.cols, &mut self.b);
        self.update_s();
    }

    /// `B ← B + sign · (W L) (Lᵀ Uᵀ B)` for the pose with `U = J_pᵀ`,
    /// `W = M⁻¹ U` and `L Lᵀ = (I − sign · J_p W)⁻¹`: the Woodbury identity
    /// for `M − sign · U Uᵀ` (`sign` +1 removes the pose from `M`, −1 adds
    /// it), applied to every candidate's block; each `J_c B_c` moves by
    /// `sign · Z_cᵀ Z_c` with `Z = Lᵀ Uᵀ B`.
    fn rank_update(&mut self, lut: &DMatrix<f64>, wl: &DMatrix<f64>, sign: f64) {
        let z = lut * &self.b;
        self.b.gemm(sign, wl, &z, 1.0);
        for k in 0..self.len() {
            let (lo, r) = self.rows(k);
            let s = &mut self.s[self.s_offsets[k]..self.s_offsets[k + 1]];
            add_gram(s, r, &z, lo, sign);
        }
    }

    /// `J_c B_c` of every candidate from the current `B`.
    fn update_s(&mut self) {
        let m = self.cols.nrows();
        let (bs, js) = (self.b.as_slice(), self.cols.as_slice());
        for k in 0..self.len() {
            let (lo, r) = self.rows(k);
            let s = &mut self.s[self.s_offsets[k]..self.s_offsets[k + 1]];
            for i in 0..r {
                let bi = &bs[(lo + i) * m..(lo + i + 1) * m];
                for j in 0..=i {
                    let v = dot(bi, &js[(lo + j) * m..(lo + j + 1) * m]);
                    s[i * r + j] = v;
                    s[j * r + i] = v;
                }
            }
        }
    }

    /// The best unused candidate of the chunk: the largest
    /// `ln det(I + J_c M'⁻¹ J_cᵀ)`, where `M'⁻¹ = M⁻¹ + W Sᵢ Wᵀ` (`out`
    /// given: `W = M⁻¹ J_outᵀ`, `Sᵢ = (I − J_out W)⁻¹`, the pose `out`
    /// removed from `M`) or `M'⁻¹ = M⁻¹` (`out` none).
    fn best(&self, used: &[bool], out: Option<&Removal>) -> Option<(usize, f64)> {
        let z = out.map(|o| &o.lut * &self.b);
        let mut best: Option<(usize, f64)> = None;
        let mut t = Vec::new();
        for k in 0..self.len() {
            let c = self.first + k;
            if used[c] {
                continue;
            }
            let (lo, r) = self.rows(k);
            t.clear();
            t.extend_from_slice(&self.s[self.s_offsets[k]..self.s_offsets[k + 1]]);
            for i in 0..r {
                t[i * r + i] += 1.0;
            }
            if let Some(z) = &z {
                add_gram(&mut t, r, z, lo, 1.0);
            }
            let g = log_det_small(&mut t, r);
            best = Some(best.map_or((c, g), |a| better(a, (c, g))));
        }
        best
    }
}

/// A pose taken out of `M` for an exchange: `Lᵀ J_out` (`r_o × m`), where
/// `L Lᵀ = (I − J_out M⁻¹ J_outᵀ)⁻¹`, so that the candidates' blocks against
/// `M − J_outᵀ J_out` are `J_c M⁻¹ J_cᵀ + Z_cᵀ Z_c` with `Z = Lᵀ J_out B`.
struct Removal {
    lut: DMatrix<f64>,
}

/// `C⁻¹ X` for the Cholesky factor `C` of `I − sign · s` (`s` the pose's
/// `J_p M⁻¹ J_pᵀ`, `r × r`), and `ln det(I − sign · s)`; `None` when that
/// matrix is not positive definite.
fn factor(s: &DMatrix<f64>, sign: f64, x: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
    let r = s.nrows();
    let d = DMatrix::identity(r, r) - s * sign;
    let c = d.cholesky()?.l();
    let ld = 2.0 * c.diagonal().iter().map(|v| v.ln()).sum::<f64>();
    c.solve_lower_triangular(x).map(|y| (y, ld))
}

/// `S += sign · Z_cᵀ Z_c` on the symmetric `r × r` matrix `s` (row-major,
/// both triangles), `Z_c` the columns `lo..lo + r` of `z`.
fn add_gram(s: &mut [f64], r: usize, z: &DMatrix<f64>, lo: usize, sign: f64) {
    let ro = z.nrows();
    let zs = z.as_slice();
    for i in 0..r {
        let zi = &zs[(lo + i) * ro..(lo + i + 1) * ro];
        for j in 0..=i {
            let zj = &zs[(lo + j) * ro..(lo + j + 1) * ro];
            let v: f64 = zi.iter().zip(zj).map(|(a, b)| a * b).sum();
            s[i * r + j] += sign * v;
            if j != i {
                s[j * r + i] += sign * v;
            }
        }
    }
}

/// The candidates' blocks in chunks, `B = M⁻¹ Jᵀ` kept up to date by rank
/// updates as poses enter and leave the selection (docs/DESIGN.md §3).
struct Stacked {
    chunks: Vec<Chunk>,
    /// Rank updates since the last exact recomputation.
    updates: usize,
}

impl Stacked {
    fn new(blocks: &[DMatrix<f64>], m: usize) -> Stacked {
        let chunks = blocks
            .chunks(CHUNK)
            .enumerate()
            .map(|(k, bs)| Chunk::new(k * CHUNK, bs, m))
            .collect();
        Stacked { chunks, updates: 0 }
    }

    /// `B` recomputed from a fresh inverse of `info`.
    fn refresh(&mut self, info: &DMatrix<f64>) -> Result<()> {
        use rayon::prelude::*;
        let minv = info
            .clone()
            .try_inverse()
            .ok_or_else(|| Error::Numerics("pose selection: singular information matrix".into()))?;
        self.chunks.par_iter_mut().for_each(|ch| ch.refresh(&minv));
        self.updates = 0;
        Ok(())
    }

    /// `U = J_pᵀ` (`m × r`) and `W = M⁻¹ U` of candidate `p`, and
    /// `J_p M⁻¹ J_pᵀ`.
    fn pose(&self, p: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let ch = &self.chunks[p / CHUNK];
        let k = p % CHUNK;
        let (lo, r) = ch.rows(k);
        let m = ch.cols.nrows();
        let u = ch.cols.view((0, lo), (m, r)).into_owned();
        let w = ch.b.view((0, lo), (m, r)).into_owned();
        let s = DMatrix::from_row_slice(r, r, &ch.s[ch.s_offsets[k]..ch.s_offsets[k + 1]]);
        (u, w, s)
    }

    /// The removal of pose `p` from `M`, or `None` when `M` would lose its
    /// positive definiteness (`I − J_p M⁻¹ J_pᵀ` not positive definite);
    /// with `ln det(I − J_p M⁻¹ J_pᵀ)`, the change of `ln det M`.
    fn removal(&self, p: usize) -> Option<(Removal, f64)> {
        let (u, _, s) = self.pose(p);
        let (lut, ld) = factor(&s, 1.0, &u.transpose())?;
        Some((Removal { lut }, ld))
    }

    /// Adds (`sign` −1) or removes (`sign` +1) pose `p` in every `B`; an
    /// exact recomputation from `info` (already changed) after
    /// [`REFRESH`] updates.
    fn apply(&mut self, p: usize, sign: f64, info: &DMatrix<f64>) -> Result<()> {
        use rayon::prelude::*;
        let (u, w, s) = self.pose(p);
        let failed = || Error::Numerics("pose selection: update not positive definite".into());
        let (lut, _) = factor(&s, sign, &u.transpose()).ok_or_else(failed)?;
        let (lwt, _) = factor(&s, sign, &w.transpose()).ok_or_else(failed)?;
        let wl = lwt.transpose();
        self.chunks
            .par_iter_mut()
            .for_each(|ch| ch.rank_update(&lut, &wl, sign));
        self.updates += 1;
        if self.updates >= REFRESH {
            self.refresh(info)?;
        }
        Ok(())
    }

    /// The unused candidate with the largest gain (ties: the smallest
    /// index), its chunks scanned in parallel; the reduction is order
    /// independent, so the choice does not depend on the thread count.
    fn best(&self, used: &[bool], out: Option<&Removal>) -> Option<(usize, f64)> {
        use rayon::prelude::*;
        self.chunks
            .par_iter()
            .filter_map(|ch| ch.best(used, out))
            .reduce_with(better)
    }
}

/// `ln det(S)` of the symmetric `r × r` matrix `s` (row-major, lower
/// triangle read) by Cholesky, as `2 ln Π L_jj` (one logarithm; the product
/// is folded into a sum of logarithms only if it grows past 1e150); −∞ if
/// it is not positive definite.
fn log_det_small(s: &mut [f64], r: usize) -> f64 {
    let (mut prod, mut logs) = (1.0f64, 0.0f64);
    for j in 0..r {
        let mut d = s[j * r + j];
        for k in 0..j {
            d -= s[j * r + k] * s[j * r + k];
        }
        if d.is_nan() || d <= 0.0 {
            return f64::NEG_INFINITY;
        }
        let l = d.sqrt();
        s[j * r + j] = l;
        prod *= l;
        if prod > 1e150 {
            logs += prod.ln();
            prod = 1.0;
        }
        for i in j + 1..r {
            let mut v = s[i * r + j];
            for k in 0..j {
                v -= s[i * r + k] * s[j * r + k];
            }
            s[i * r + j] = v / l;
        }
    }
    2.0 * (logs + prod.ln())
}

/// The better of two (candidate, gain) pairs: the larger gain, ties to the
/// smaller index (an order-independent reduction).
fn better(a: (usize, f64), b: (usize, f64)) -> (usize, f64) {
    if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
        b
    } else {
        a
    }
}

/// `ln det` of a symmetric positive definite matrix.
fn log_det(m: &DMatrix<f64>) -> f64 {
    m.clone().cholesky().map_or(f64::NEG_INFINITY, |c| {
        2.0 * c.l().diagonal().iter().map(|v| v.ln()).sum::<f64>()
    })
}

/// Chooses `count` of the `candidates` (their measured points only mark which
/// points would be seen) maximising `det(J_sᵀ J_s)` for the parameters `cols`
/// at parameters `p`. Returns candidate indices, in selection order.
///
/// Each step scores every candidate by the determinant lemma from
/// `B = M⁻¹ Jᵀ`, which rank updates keep current (Woodbury: adding pose
/// `p` gives `B ← B − W S⁻¹ (J_p B)`, `W = M⁻¹ J_pᵀ`, `S = I + J_p W`); an
/// exchange scores the candidates against `M` without the pose `out` from
/// `J_c (M⁻¹ + W Sᵢ Wᵀ) J_cᵀ` without forming that inverse, so a step costs
/// `O(r m)` per candidate row instead of `O(m²)`.
pub fn select_d_optimal(
    model: &KinematicModel,
    p: &[f64],
    candidates: &[Observation],
    cols: &[usize],
    count: usize,
) -> Result<Vec<usize>> {
    if count > candidates.len() {
        return Err(Error::Identification(format!(
            "pose selection: {count} poses wanted from {} candidates",
            candidates.len()
        )));
    }
    let m = cols.len();
    let blocks = blocks(model, p, candidates, cols);
    let mut stacked = Stacked::new(&blocks, m);
    // A tiny ridge makes the first greedy steps well defined (M starts singular).
    let ridge = 1e-6;
    let mut info = DMatrix::identity(m, m) * ridge;
    stacked.refresh(&info)?;
    let mut chosen: Vec<usize> = Vec::with_capacity(count);
    let mut used = vec![false; candidates.len()];
    for _ in 0..count {
        let (best, _) = stacked
            .best(&used, None)
            .ok_or_else(|| Error::Identification("pose selection: no candidate left".into()))?;
        info += blocks[best].transpose() * &blocks[best];
        stacked.apply(best, -1.0, &info)?;
        used[best] = true;
        chosen.push(best);
    }
    // Exchange: swap a chosen pose for an unused candidate while ln det grows.
    for _round in 0..20 {
        stacked.refresh(&info)?;
        let mut current = log_det(&info);
        let mut improved = false;
        for slot in chosen.iter_mut() {
            let out = *slot;
            let Some((removal, change)) = stacked.removal(out) else {
                continue;
            };
            let base = current + change;
            let Some((cand, gain)) = stacked.best(&used, Some(&removal)) else {
                continue;
            };
            if base + gain > current + 1e-9 {
                info -= blocks[out].transpose() * &blocks[out];
                stacked.apply(out, 1.0, &info)?;
                info += blocks[cand].transpose() * &blocks[cand];
                stacked.apply(cand, -1.0, &info)?;
                used[out] = false;
                used[cand] = true;
                *slot = cand;
                current = base + gain;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    Ok(chosen)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::solve::observability::Observability;
    use crate::model::params::GroupSet;
    use crate::model::robot_toml::load_robot;
    use nalgebra::Point3;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn obs(model: &KinematicModel, n: usize, seed: u64) -> Vec<Observation> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| Observation {
                q: model
                    .chain
                    .joints
                    .iter()
                    .map(|j| {
                        let [lo, hi] = j.limits.unwrap_or([-3.0, 3.0]);
                        rng.random_range(lo.max(-3.0)..hi.min(3.0))
                    })
                    .collect(),
                points: vec![Some(Point3::origin()); model.chain.tools.len()],
                line: 0,
                approach: Vec::new(),
            })
            .collect()
    }

    /// The kinematic six-axis model, its nominal parameters, `n` random
    /// candidates and the kinematic parameters identifiable on them (rank
    /// analysis over all candidates).
    fn kinematic_candidates(
        n: usize,
        seed: u64,
    ) -> (KinematicModel, Vec<f64>, Vec<Observation>, Vec<usize>) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/robots/six_axis_kinematic.toml");
        let model = KinematicModel::new(load_robot(&path, None, None).unwrap(), "k").unwrap();
        let p = model.params.nominal();
        let cand = obs(&model, n, seed);
        let all = model.params.selected(GroupSet::KINEMATIC);
        let pb = CalibrationProblem::new(&model, &cand);
        let mut jac = faer::Mat::zeros(0, 0);
        let mut res = Vec::new();
        pb.jacobian(&p, &all, &mut jac, &mut res);
        let h = crate::identify::solve::hfti::hfti(jac.as_ref(), &res, 1e-3).unwrap();
        let cols = h.perm[..h.rank].iter().map(|&j| all[j]).collect();
        (model, p, cand, cols)
    }

    /// The selected poses observe the parameters better (O1 and det) than
    /// random sets of the same size drawn from the same candidates.
    #[test]
    fn d_optimal_beats_random() {
        let (model, p, cand, cols) = kinematic_candidates(300, 1);
        let n = 30;
        let sel = select_d_optimal(&model, &p, &cand, &cols, n).unwrap();
        assert_eq!(sel.len(), n);
        let o1 = |idx: &[usize]| {
            let set: Vec<Observation> = idx.iter().map(|&i| cand[i].clone()).collect();
            let pb = CalibrationProblem::new(&model, &set);
            let mut jac = faer::Mat::zeros(0, 0);
            let mut res = Vec::new();
            pb.jacobian(&p, &cols, &mut jac, &mut res);
            Observability::of(jac.as_ref(), set.len()).unwrap().o1
        };
        let best = o1(&sel);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..10 {
            let mut idx: Vec<usize> = (0..cand.len()).collect();
            for i in 0..n {
                let j = rng.random_range(i..cand.len());
                idx.swap(i, j);
            }
            let r = o1(&idx[..n]);
            assert!(best > r, "selected O1 {best} vs random {r}");
            eprintln!("O1: D-optimal {best:.4}, random {r:.4}");
        }
    }

    /// The rank-updated selection chooses exactly what the textbook
    /// algorithm chooses (a fresh `ln det` of every trial information
    /// matrix), greedy and exchange, on 120 candidates of the kinematic
    /// six-axis model.
    #[test]
    fn rank_updates_choose_what_direct_determinants_choose() {
        let (model, p, cand, cols) = kinematic_candidates(120, 3);
        let n = 25;
        let fast = select_d_optimal(&model, &p, &cand, &cols, n).unwrap();
        // The reference: every gain from a fresh Cholesky of the trial matrix.
        let bl = blocks(&model, &p, &cand, &cols);
        let m = cols.len();
        let gram = |k: usize| bl[k].transpose() * &bl[k];
        let mut info = DMatrix::identity(m, m) * 1e-6;
        let mut used = vec![false; cand.len()];
        let mut chosen = Vec::new();
        let argmax = |info: &DMatrix<f64>, used: &[bool]| {
            (0..cand.len())
                .filter(|&c| !used[c])
                .map(|c| (c, log_det(&(info + gram(c)))))
                .fold(None, |a: Option<(usize, f64)>, b| {
                    Some(a.map_or(b, |a| better(a, b)))
                })
                .unwrap()
        };
        for _ in 0..n {
            let (c, _) = argmax(&info, &used);
            info += gram(c);
            used[c] = true;
            chosen.push(c);
        }
        let mut swaps = 0;
        loop {
            let mut improved = false;
            for slot in chosen.iter_mut() {
                let out = *slot;
                let without = &info - gram(out);
                let (c, ld) = argmax(&without, &used);
                if ld > log_det(&info) + 1e-9 {
                    info = without + gram(c);
                    used[out] = false;
                    used[c] = true;
                    *slot = c;
                    improved = true;
                    swaps += 1;
                }
            }
            if !improved {
                break;
            }
        }
        assert!(swaps > 0, "the exchange must be exercised");
        assert_eq!(fast, chosen, "{swaps} swaps in the reference");
    }

    /// `log_det_small` against nalgebra's Cholesky, also where the product
    /// of the pivots would overflow, and −∞ for an indefinite matrix.
    #[test]
    fn small_log_determinants() {
        for (r, scale) in [(3, 1.0), (6, 1e80), (12, 1e60)] {
            let a = DMatrix::from_fn(r, r, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
            let spd = (&a * a.transpose() + DMatrix::identity(r, r)) * scale;
            let mut flat: Vec<f64> = (0..r * r).map(|k| spd[(k / r, k % r)]).collect();
            let got = log_det_small(&mut flat, r);
            let want = log_det(&spd);
            assert!(
                got.is_finite() && (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "r {r}: {got} vs {want}"
            );
        }
        let mut indefinite = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(log_det_small(&mut indefinite, 2), f64::NEG_INFINITY);
    }
}
