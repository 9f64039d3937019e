//! D-optimal pose selection (DESIGN §3): greedy construction, then exchange
//! (Fedorov / DETMAX: swap a chosen pose for a candidate while
//! `det(J_sᵀ J_s)` grows), on the nominal model's scaled Jacobian of the
//! parameters to identify. Each pose contributes a `3k × m` block `J_p`
//! (k measured points); adding it multiplies the determinant by
//! `det(I + J_p M⁻¹ J_pᵀ)` (matrix determinant lemma), so candidates are
//! compared without refactorising `M`.

use crate::error::{Error, Result};
use crate::identify::gauss_newton::LeastSquares;
use crate::identify::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use nalgebra::DMatrix;

/// The scaled Jacobian block of every candidate for the parameters `cols`.
fn blocks(
    model: &KinematicModel,
    p: &[f64],
    candidates: &[Observation],
    cols: &[usize],
) -> Vec<DMatrix<f64>> {
    candidates
        .iter()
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

/// The candidates' blocks stacked row-wise in chunks of [`CHUNK`]
/// candidates, so that one scan multiplies every chunk by `M⁻¹` in one
/// matrix product instead of one small product per candidate.
struct Stacked {
    chunks: Vec<Chunk>,
}

struct Chunk {
    /// Index of the chunk's first candidate.
    first: usize,
    /// The chunk's blocks side by side, transposed (`m × rows`, so a
    /// block's row is a contiguous column).
    cols: DMatrix<f64>,
    /// Row offsets of the blocks (one more than the candidates).
    offsets: Vec<usize>,
    /// `M⁻¹ J_chunkᵀ` of the current scan (one scan at a time uses it).
    product: std::sync::Mutex<DMatrix<f64>>,
}

impl Stacked {
    fn new(blocks: &[DMatrix<f64>], m: usize) -> Stacked {
        let chunks = blocks
            .chunks(CHUNK)
            .enumerate()
            .map(|(k, bs)| {
                let mut offsets = vec![0];
                for b in bs {
                    offsets.push(offsets[offsets.len() - 1] + b.nrows());
                }
                let mut cols = DMatrix::zeros(m, offsets[bs.len()]);
                for (b, &o) in bs.iter().zip(&offsets) {
                    cols.view_mut((0, o), (m, b.nrows()))
                        .copy_from(&b.transpose());
                }
                Chunk {
                    first: k * CHUNK,
                    product: std::sync::Mutex::new(DMatrix::zeros(m, cols.ncols())),
                    cols,
                    offsets,
                }
            })
            .collect();
        Stacked { chunks }
    }
}

/// `ln det(S)` of the symmetric `r × r` matrix `s` (row-major, lower
/// triangle read) by Cholesky; −∞ if it is not positive definite.
fn log_det_small(s: &mut [f64], r: usize) -> f64 {
    let mut sum = 0.0;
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
        sum += l.ln();
        for i in j + 1..r {
            let mut v = s[i * r + j];
            for k in 0..j {
                v -= s[i * r + k] * s[j * r + k];
            }
            s[i * r + j] = v / l;
        }
    }
    2.0 * sum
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

/// `Σ a_i b_i` in eight independent partial sums (no dependency chain, so
/// the compiler vectorises it), added in a fixed order.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7])) + tail
}

/// The best unused candidate of one chunk: `ln det(I + J_c M⁻¹ J_cᵀ)` of
/// each from `Bᵀ = M⁻¹ J_chunkᵀ` (`M⁻¹` is symmetric).
fn best_in_chunk(ch: &Chunk, used: &[bool], minv: &DMatrix<f64>) -> Option<(usize, f64)> {
    let n = ch.offsets.len() - 1;
    if (0..n).all(|k| used[ch.first + k]) {
        return None;
    }
    let mut guard = ch.product.lock().unwrap_or_else(|e| e.into_inner());
    let bt = &mut *guard;
    minv.mul_to(&ch.cols, bt);
    let m = minv.ncols();
    let (bs, js) = (bt.as_slice(), ch.cols.as_slice());
    let mut best: Option<(usize, f64)> = None;
    let mut s = Vec::new();
    for k in 0..n {
        let c = ch.first + k;
        if used[c] {
            continue;
        }
        let (lo, r) = (ch.offsets[k], ch.offsets[k + 1] - ch.offsets[k]);
        s.clear();
        s.resize(r * r, 0.0);
        for i in 0..r {
            let bi = &bs[(lo + i) * m..(lo + i + 1) * m];
            for j in 0..=i {
                let jj = &js[(lo + j) * m..(lo + j + 1) * m];
                let v = dot(bi, jj);
                s[i * r + j] = v + if i == j { 1.0 } else { 0.0 };
            }
        }
        let g = log_det_small(&mut s, r);
        best = Some(best.map_or((c, g), |a| better(a, (c, g))));
    }
    best
}

/// `ln det` of a symmetric positive definite matrix.
fn log_det(m: &DMatrix<f64>) -> f64 {
    m.clone().cholesky().map_or(f64::NEG_INFINITY, |c| {
        2.0 * c.l().diagonal().iter().map(|v| v.ln()).sum::<f64>()
    })
}

/// The unused candidate with the largest gain `ln det(I + J M⁻¹ Jᵀ)`
/// (ties: the smallest index), its chunks scanned in parallel; the
/// reduction is order independent, so the choice does not depend on the
/// thread count.
fn best_candidate(st: &Stacked, used: &[bool], minv: &DMatrix<f64>) -> Option<(usize, f64)> {
    use rayon::prelude::*;
    st.chunks
        .par_iter()
        .filter_map(|ch| best_in_chunk(ch, used, minv))
        .reduce_with(better)
}

/// Chooses `count` of the `candidates` (their measured points only mark which
/// points would be seen) maximising `det(J_sᵀ J_s)` for the parameters `cols`
/// at parameters `p`. Returns candidate indices, in selection order.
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
    let stacked = Stacked::new(&blocks, m);
    // A tiny ridge makes the first greedy steps well defined (M starts singular).
    let ridge = 1e-6;
    let mut info = DMatrix::identity(m, m) * ridge;
    let mut chosen: Vec<usize> = Vec::with_capacity(count);
    let mut used = vec![false; candidates.len()];
    for _ in 0..count {
        let minv = info
            .clone()
            .try_inverse()
            .ok_or_else(|| Error::Numerics("pose selection: singular information matrix".into()))?;
        let (best, _) = best_candidate(&stacked, &used, &minv)
            .ok_or_else(|| Error::Identification("pose selection: no candidate left".into()))?;
        info += blocks[best].transpose() * &blocks[best];
        used[best] = true;
        chosen.push(best);
    }
    // Exchange: swap a chosen pose for an unused candidate while ln det grows.
    let mut current = log_det(&info);
    for _round in 0..20 {
        let mut improved = false;
        for slot in chosen.iter_mut() {
            let out = *slot;
            let without = &info - blocks[out].transpose() * &blocks[out];
            let Some(minv) = without.clone().try_inverse() else {
                continue;
            };
            let base = log_det(&without);
            let Some((cand, gain)) = best_candidate(&stacked, &used, &minv) else {
                continue;
            };
            if base + gain > current + 1e-9 {
                info = without + blocks[cand].transpose() * &blocks[cand];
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
    use crate::identify::observability::Observability;
    use crate::model::describe::load_robot;
    use crate::model::params::GroupSet;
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
            })
            .collect()
    }

    /// The selected poses observe the parameters better (O1 and det) than
    /// random sets of the same size drawn from the same candidates.
    #[test]
    fn d_optimal_beats_random() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/robots/six_axis_kinematic.toml");
        let model = KinematicModel::new(load_robot(&path, None, None).unwrap(), "k").unwrap();
        let p = model.params.nominal();
        let cand = obs(&model, 300, 1);
        // Identifiable kinematic parameters (rank analysis over all candidates).
        let all = model.params.selected(GroupSet::KINEMATIC);
        let pb = CalibrationProblem::new(&model, &cand);
        let mut jac = faer::Mat::zeros(0, 0);
        let mut res = Vec::new();
        pb.jacobian(&p, &all, &mut jac, &mut res);
        let h = crate::identify::hfti::hfti(jac.as_ref(), &res, 1e-3).unwrap();
        let cols: Vec<usize> = h.perm[..h.rank].iter().map(|&j| all[j]).collect();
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
}
