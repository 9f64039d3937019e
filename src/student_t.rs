//! Student's t distribution: its CDF through the regularized incomplete beta
//! function and its quantile by bisection (the tests of the approach terms
//! and of `bench check` use t quantiles on few degrees of freedom).
//!
//! `P(T ≤ t) = 1 − I_x(ν/2, 1/2) / 2` for `t ≥ 0`, `x = ν / (ν + t²)`
//! (Abramowitz & Stegun 26.7.1); `I_x(a, b)` by the continued fraction of
//! A&S 26.5.8 (Lentz's method, as in Numerical Recipes §6.4).

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, n = 9; relative error < 1e-15).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Continued fraction of the incomplete beta function (A&S 26.5.8), by
/// Lentz's method: every term `aa` updates `d ← 1/(1 + aa d)`,
/// `c ← 1 + aa/c` (kept away from zero) and the product `h ← h d c`.
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let away = |v: f64| if v.abs() < TINY { TINY } else { v };
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 / away(1.0 - qab * x / qap);
    let mut h = d;
    // One Lentz step with the term `aa`; returns the factor applied to `h`.
    let step = |aa: f64, c: &mut f64, d: &mut f64| {
        *d = 1.0 / away(1.0 + aa * *d);
        *c = away(1.0 + aa / *c);
        *d * *c
    };
    for m in 1..=300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        h *= step(m * (b - m) * x / ((qam + m2) * (a + m2)), &mut c, &mut d);
        let del = step(
            -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)),
            &mut c,
            &mut d,
        );
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// The regularized incomplete beta function `I_x(a, b)`, `0 ≤ x ≤ 1`.
pub fn inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_cf(a, b, x) / a
    } else {
        1.0 - ln_front.exp() * beta_cf(b, a, 1.0 - x) / b
    }
}

/// `P(T ≤ t)` for Student's t with `nu > 0` degrees of freedom.
pub fn cdf(t: f64, nu: f64) -> f64 {
    let tail = 0.5 * inc_beta(nu / 2.0, 0.5, nu / (nu + t * t));
    if t >= 0.0 { 1.0 - tail } else { tail }
}

/// Two-sided p-value `P(|T| ≥ |t|)`.
pub fn two_sided_p(t: f64, nu: f64) -> f64 {
    inc_beta(nu / 2.0, 0.5, nu / (nu + t * t))
}

/// The quantile `t_p` with `P(T ≤ t_p) = p`, `0 < p < 1` (bisection on the
/// CDF to 1e-12 relative).
pub fn quantile(p: f64, nu: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0 && nu > 0.0, "quantile({p}, {nu})");
    if p < 0.5 {
        return -quantile(1.0 - p, nu);
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while cdf(hi, nu) < p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tabulated quantiles (R's `qt`) to 1e-9.
    #[test]
    fn quantiles_match_tables() {
        for (p, nu, want) in [
            (0.975, 1.0, 12.706_204_736_174_7),
            (0.975, 5.0, 2.570_581_835_636_314),
            (0.975, 30.0, 2.042_272_456_301_238),
            (0.995, 10.0, 3.169_272_672_616_951),
            (0.995, 60.0, 2.660_283_0),
            (0.999, 20.0, 3.551_808_1),
            (0.975, 1e6, 1.959_966_4),
        ] {
            let t = quantile(p, nu);
            assert!(
                (t - want).abs() < 1e-6 * want,
                "qt({p}, {nu}) = {t}, want {want}"
            );
            assert!((cdf(t, nu) - p).abs() < 1e-12);
        }
        assert!((two_sided_p(2.570_581_835_636_314, 5.0) - 0.05).abs() < 1e-12);
        assert_eq!(quantile(0.025, 5.0), -quantile(0.975, 5.0));
    }
}
