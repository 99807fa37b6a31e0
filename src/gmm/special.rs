//! Special functions for the variational updates: ln Γ, the digamma function ψ and the
//! multivariate ln Γ_d. Positive arguments only (all the fit needs: the smallest argument
//! is (ν_k + 1 − d)/2 ≥ 1/2, or γ0 > 0). Accuracy about 1e-14 absolute.

/// `ln Γ(x)` for `x > 0`: recurrence `ln Γ(x) = ln Γ(x + n) − ln(x (x+1) ⋯ (x+n−1))` up to
/// `x ≥ 10`, then Stirling's series with terms up to `x⁻¹³`. Returns NaN for `x ≤ 0`.
pub(crate) fn ln_gamma(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    if x.is_infinite() {
        return f64::INFINITY;
    }
    let mut x = x;
    let mut shift = 0.0;
    if x < 10.0 {
        let mut prod = 1.0;
        while x < 10.0 {
            prod *= x;
            x += 1.0;
        }
        shift = prod.ln();
    }
    let z = 1.0 / x;
    let z2 = z * z;
    // Σ B_2n / (2n (2n−1) x^(2n−1)), n = 1..7
    let series = z
        * (1.0 / 12.0
            - z2 * (1.0 / 360.0
                - z2 * (1.0 / 1260.0
                    - z2 * (1.0 / 1680.0
                        - z2 * (1.0 / 1188.0 - z2 * (691.0 / 360_360.0 - z2 / 156.0))))));
    (x - 0.5) * x.ln() - x + 0.5 * super::LN_2PI + series - shift
}

/// Digamma `ψ(x) = d/dx ln Γ(x)` for `x > 0`: recurrence `ψ(x) = ψ(x + 1) − 1/x` up to
/// `x ≥ 10`, then the asymptotic series with terms up to `x⁻¹²`. Returns NaN for `x ≤ 0`.
pub(crate) fn digamma(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    if x.is_infinite() {
        return f64::INFINITY;
    }
    let mut x = x;
    let mut acc = 0.0;
    while x < 10.0 {
        acc -= 1.0 / x;
        x += 1.0;
    }
    let z2 = 1.0 / (x * x);
    // ln x − 1/(2x) − Σ B_2n / (2n x^(2n)), n = 1..6
    let series = z2
        * (1.0 / 12.0
            - z2 * (1.0 / 120.0
                - z2 * (1.0 / 252.0
                    - z2 * (1.0 / 240.0 - z2 * (1.0 / 132.0 - z2 * 691.0 / 32760.0)))));
    acc + x.ln() - 0.5 / x - series
}

/// Multivariate `ln Γ_d(x) = d(d−1)/4 ln π + Σ_{i=1..d} ln Γ(x + (1 − i)/2)`.
pub(crate) fn ln_multigamma(x: f64, d: usize) -> f64 {
    let df = d as f64;
    let mut s = df * (df - 1.0) / 4.0 * std::f64::consts::PI.ln();
    for i in 1..=d {
        s += ln_gamma(x + (1.0 - i as f64) / 2.0);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol * (1.0 + b.abs()), "{a} vs {b}");
    }

    #[test]
    fn ln_gamma_known_values() {
        // Reference values from standard tables (Abramowitz & Stegun; mpmath).
        close(ln_gamma(1.0), 0.0, 1e-14); // absolute: ln Γ(10) − ln 9! cancels
        close(ln_gamma(2.0), 0.0, 1e-14);
        close(ln_gamma(0.5), 0.572_364_942_924_700_1, 1e-14); // ln √π
        close(ln_gamma(0.1), 2.252_712_651_734_206, 1e-14);
        close(ln_gamma(1.5), -0.120_782_237_635_245_2, 1e-14);
        close(ln_gamma(10.0), 12.801_827_480_081_469, 1e-14); // ln 9!
        close(ln_gamma(100.0), 359.134_205_369_575_4, 1e-14);
        close(ln_gamma(1e-3), 6.907_178_885_383_853, 1e-13);
        close(ln_gamma(3.7), 1.428_072_326_665_388_3, 1e-14);
        assert!(ln_gamma(0.0).is_nan() && ln_gamma(-1.0).is_nan());
    }

    #[test]
    fn digamma_known_values() {
        close(digamma(1.0), -0.577_215_664_901_532_9, 1e-14); // −γ (Euler)
        close(digamma(0.5), -1.963_510_026_021_423_5, 1e-14); // −γ − 2 ln 2
        close(digamma(2.0), 0.422_784_335_098_467_1, 1e-14);
        close(digamma(10.0), 2.251_752_589_066_721, 1e-14);
        close(digamma(0.1), -10.423_754_940_411_076, 1e-14);
        close(digamma(100.0), 4.600_161_852_738_087, 1e-14);
        close(digamma(3.7), 1.167_153_539_361_511_4, 1e-14);
        assert!(digamma(0.0).is_nan());
    }

    #[test]
    fn recurrences_hold() {
        for &x in &[0.3, 1.7, 4.2, 9.99, 10.01, 25.0] {
            close(digamma(x + 1.0), digamma(x) + 1.0 / x, 1e-13);
            close(ln_gamma(x + 1.0), ln_gamma(x) + x.ln(), 1e-13);
        }
    }

    #[test]
    fn multigamma_reduces_to_gamma() {
        close(ln_multigamma(2.5, 1), ln_gamma(2.5), 1e-15);
        // Γ_2(x) = √π Γ(x) Γ(x − 1/2)
        let x = 3.2;
        close(
            ln_multigamma(x, 2),
            0.5 * std::f64::consts::PI.ln() + ln_gamma(x) + ln_gamma(x - 0.5),
            1e-14,
        );
    }
}
