//! Exponentially scaled modified Bessel functions of the first kind, orders 0 and 1.
//!
//! The von Mises normaliser is `2 pi I0(kappa)`, and its maximum-likelihood
//! equation is `I1(kappa) / I0(kappa) = R`. `I0` overflows f64 near
//! `kappa = 713`, so everything here works with the scaled forms
//! `i0e(x) = exp(-x) I0(x)` and `i1e(x) = exp(-x) I1(x)`, which stay in
//! `(0, 1]` for all `x >= 0`.
//!
//! Two evaluations, each accurate to a few ulps in its range:
//! - `x <= 25`: the ascending power series (Abramowitz and Stegun 9.6.10),
//!   whose terms are all positive, so no cancellation;
//! - `x > 25`: the asymptotic expansion (A&S 9.7.1), whose truncation error
//!   at `x = 25` is below `1e-19` once the terms stop shrinking.

/// Where the power series hands over to the asymptotic expansion.
const SERIES_MAX: f64 = 25.0;

/// `(exp(-x) I0(x), exp(-x) I1(x))` for `x >= 0`; negative `x` is taken by
/// symmetry (`I0` even, `I1` odd). NaN in gives NaN out.
pub fn i0e_i1e(x: f64) -> (f64, f64) {
    let ax = x.abs();
    let (a, b) = if ax <= SERIES_MAX {
        series(ax)
    } else {
        (asymptotic(ax, 0.0), asymptotic(ax, 1.0))
    };
    (a, if x < 0.0 { -b } else { b })
}

/// `exp(-x) I0(x)`.
pub fn i0e(x: f64) -> f64 {
    i0e_i1e(x).0
}

/// `exp(-x) I1(x)`.
pub fn i1e(x: f64) -> f64 {
    i0e_i1e(x).1
}

/// `ln I0(x)`, finite for every finite `x` (at `x = 1e300` it is about `1e300`).
pub fn ln_i0(x: f64) -> f64 {
    i0e(x).ln() + x.abs()
}

/// The mean resultant length of a von Mises distribution, `A(k) = I1(k) / I0(k)`.
pub fn bessel_ratio(kappa: f64) -> f64 {
    let (a, b) = i0e_i1e(kappa);
    b / a
}

/// Derivative of [`bessel_ratio`]: `A'(k) = 1 - A(k) / k - A(k)^2`, with its
/// limit `1/2` at `k = 0`.
pub fn bessel_ratio_derivative(kappa: f64) -> f64 {
    if kappa.abs() < 1e-6 {
        // A(k) = k/2 - k^3/16 + ...; A' = 1/2 - 3 k^2 / 16 + ...
        return 0.5 - 3.0 * kappa * kappa / 16.0;
    }
    let a = bessel_ratio(kappa);
    1.0 - a / kappa - a * a
}

fn series(x: f64) -> (f64, f64) {
    let q = 0.25 * x * x;
    // I0 = sum q^m / (m!)^2 ; I1 = (x/2) sum q^m / (m! (m+1)!)
    let mut t0 = 1.0_f64;
    let mut t1 = 1.0_f64;
    let mut s0 = 1.0_f64;
    let mut s1 = 1.0_f64;
    let mut m = 1.0_f64;
    while m < 500.0 {
        t0 *= q / (m * m);
        t1 *= q / (m * (m + 1.0));
        s0 += t0;
        s1 += t1;
        if t0 <= 1e-17 * s0 && t1 <= 1e-17 * s1 {
            break;
        }
        m += 1.0;
    }
    let e = (-x).exp();
    (s0 * e, 0.5 * x * s1 * e)
}

fn asymptotic(x: f64, nu: f64) -> f64 {
    let mu = 4.0 * nu * nu;
    let mut term = 1.0_f64;
    let mut sum = 1.0_f64;
    let mut k = 1.0_f64;
    while k < 200.0 {
        let odd = 2.0 * k - 1.0;
        let next = term * -(mu - odd * odd) / (k * 8.0 * x);
        if next.abs() >= term.abs() {
            break; // the expansion has started to diverge: stop at the smallest term
        }
        term = next;
        sum += term;
        if term.abs() <= 1e-17 * sum.abs() {
            break;
        }
        k += 1.0;
    }
    sum / (2.0 * std::f64::consts::PI * x).sqrt()
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // reference digits as mpmath printed them
mod tests {
    use super::*;

    // Reference values computed with mpmath 1.3 at 40 digits:
    // besseli(0, x) * exp(-x), besseli(1, x) * exp(-x).
    const TABLE: &[(f64, f64, f64)] = &[
        (0.0, 1.0, 0.0),
        (0.5, 0.645_035_270_449_150_07, 0.156_420_803_184_871_7),
        (1.0, 0.465_759_607_593_640_44, 0.207_910_415_349_708_45),
        (10.0, 0.127_833_337_163_428_6, 0.121_262_681_384_455_52),
        (25.0, 0.080_196_773_547_436_71, 0.078_576_113_319_292_77),
        (25.5, 0.079_398_524_547_970_62, 0.077_825_789_091_938_58),
        (100.0, 0.039_944_379_299_096_68, 0.039_744_153_025_130_25),
        (1e4, 0.003_989_472_674_604_732, 0.003_989_273_195_983_662),
    ];

    #[test]
    fn matches_reference_values() {
        for &(x, a, b) in TABLE {
            let (ga, gb) = i0e_i1e(x);
            assert!(
                (ga - a).abs() <= 1e-14 * a.max(1e-300),
                "i0e({x}) = {ga}, want {a}"
            );
            if b > 0.0 {
                assert!((gb - b).abs() <= 1e-14 * b, "i1e({x}) = {gb}, want {b}");
            } else {
                assert_eq!(gb, 0.0);
            }
        }
    }

    #[test]
    fn continuous_at_the_hand_over() {
        let below = i0e_i1e(SERIES_MAX);
        let above = i0e_i1e(SERIES_MAX * (1.0 + f64::EPSILON));
        assert!((below.0 - above.0).abs() < 1e-14);
        assert!((below.1 - above.1).abs() < 1e-14);
    }

    #[test]
    fn ln_i0_is_finite_far_out() {
        for k in [1e4, 1e6, 1e12, 1e300] {
            assert!(ln_i0(k).is_finite());
        }
        assert!((ln_i0(1e4) - (1e4 + 0.003_989_472_674_604_732_f64.ln())).abs() < 1e-10);
    }

    #[test]
    fn ratio_derivative_matches_finite_differences() {
        for k in [0.0, 1e-7, 0.3, 2.0, 24.9, 25.1, 300.0, 5e3] {
            let h = 1e-5 * (1.0 + k);
            let fd =
                (bessel_ratio(k + h) - bessel_ratio((k - h).max(0.0))) / (k + h - (k - h).max(0.0));
            assert!(
                (bessel_ratio_derivative(k) - fd).abs() < 1e-6,
                "A'({k}) = {}, fd {fd}",
                bessel_ratio_derivative(k)
            );
        }
    }
}
