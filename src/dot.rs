//! The dot product of the numerical kernels (pose selection, HFTI).

/// `Σ a_i b_i` in eight independent partial sums (no dependency chain, so
/// the compiler vectorises it), added in a fixed order: lane sums
/// `((s₀ + s₁) + (s₂ + s₃)) + ((s₄ + s₅) + (s₆ + s₇))`, then the remainder
/// of the last `len mod 8` products summed from zero. The result does not
/// depend on the vector width the caller is compiled for.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    lanes_plus_tail(&acc, ra, rb)
}

/// The final reduction of [`dot`]: its eight partial sums `acc`, then the
/// remainder products `ra · rb`. Shared by kernels that keep the partial
/// sums of several dot products at once.
#[inline(always)]
pub(crate) fn lanes_plus_tail(acc: &[f64; 8], ra: &[f64], rb: &[f64]) -> f64 {
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7])) + tail
}
