//! Shared test support: deterministic proptest runners, a portable RNG,
//! Gauss-Legendre quadrature, numerical CDFs, and the Kolmogorov-Smirnov and
//! chi-square tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, unreachable_pub)]

use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A proptest runner with a fixed seed, so that a statistical test either
/// always passes or always fails: no flaky CI. Each case still draws new
/// parameters; the seed only fixes which ones.
pub fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
}

/// A von Mises mean anywhere and a concentration from the uniform (0) to
/// the very concentrated (1e4), log-uniform between 1e-3 and 1e4.
pub fn mu_and_kappa() -> impl proptest::strategy::Strategy<Value = (f64, f64)> {
    use proptest::prelude::*;
    (
        -std::f64::consts::PI..std::f64::consts::PI,
        prop_oneof![
            Just(0.0),
            Just(1e4),
            (-3.0f64..4.0).prop_map(|e| 10f64.powf(e))
        ],
    )
}

/// The portable generator every fixture and test uses.
pub fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// Nodes and weights of the `n`-point Gauss-Legendre rule on [-1, 1]
/// (Newton's method on the Legendre recurrence).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            // p1 = P_n(z), p0 = P_{n-1}(z)
            let dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                let (mut q0, mut q1) = (1.0, z);
                for k in 2..=n {
                    let q2 = ((2 * k - 1) as f64 * z * q1 - (k - 1) as f64 * q0) / k as f64;
                    q0 = q1;
                    q1 = q2;
                }
                let dq = n as f64 * (z * q1 - q0) / (z * z - 1.0);
                x[i] = z;
                w[i] = 2.0 / ((1.0 - z * z) * dq * dq);
                break;
            }
        }
    }
    (x, w)
}

/// Composite 10-point Gauss-Legendre over `cells` equal cells of [a, b].
pub fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, cells: usize) -> f64 {
    let (x, w) = gauss_legendre(10);
    let h = (b - a) / cells as f64;
    let mut total = 0.0;
    for c in 0..cells {
        let lo = a + c as f64 * h;
        let mid = lo + 0.5 * h;
        for (xi, wi) in x.iter().zip(&w) {
            total += wi * f(mid + 0.5 * h * xi) * 0.5 * h;
        }
    }
    total
}

/// A CDF tabulated by quadrature of a density on [a, b].
pub struct NumericCdf {
    a: f64,
    h: f64,
    cum: Vec<f64>,
    density: Box<dyn Fn(f64) -> f64>,
}

impl NumericCdf {
    pub fn new(density: impl Fn(f64) -> f64 + 'static, a: f64, b: f64, cells: usize) -> Self {
        let h = (b - a) / cells as f64;
        let mut cum = Vec::with_capacity(cells + 1);
        cum.push(0.0);
        let mut acc = 0.0;
        for c in 0..cells {
            let lo = a + c as f64 * h;
            acc += integrate(&density, lo, lo + h, 1);
            cum.push(acc);
        }
        NumericCdf {
            a,
            h,
            cum,
            density: Box::new(density),
        }
    }

    pub fn total(&self) -> f64 {
        *self.cum.last().unwrap()
    }

    pub fn eval(&self, x: f64) -> f64 {
        let cells = self.cum.len() - 1;
        if x <= self.a {
            return 0.0;
        }
        let i = (((x - self.a) / self.h).floor() as usize).min(cells - 1);
        let lo = self.a + i as f64 * self.h;
        if x >= self.a + cells as f64 * self.h {
            return self.total();
        }
        self.cum[i] + integrate(&self.density, lo, x, 1)
    }
}

/// The Kolmogorov-Smirnov statistic of `samples` against `cdf`.
pub fn ks_statistic(samples: &mut [f64], cdf: impl Fn(f64) -> f64) -> f64 {
    samples.sort_by(f64::total_cmp);
    let n = samples.len() as f64;
    let mut d: f64 = 0.0;
    for (i, &x) in samples.iter().enumerate() {
        let f = cdf(x);
        d = d.max(f - i as f64 / n).max((i + 1) as f64 / n - f);
    }
    d
}

/// Asymptotic p-value of the KS statistic `d` for `n` samples, with
/// Stephens' (1970) small-sample correction.
pub fn ks_p_value(d: f64, n: usize) -> f64 {
    let sn = (n as f64).sqrt();
    let lambda = (sn + 0.12 + 0.11 / sn) * d;
    if lambda < 0.2 {
        return 1.0;
    }
    let mut p = 0.0;
    for k in 1..200 {
        let k = k as f64;
        let term = 2.0 * (-1.0_f64).powf(k - 1.0) * (-2.0 * k * k * lambda * lambda).exp();
        p += term;
        if term.abs() < 1e-16 {
            break;
        }
    }
    p.clamp(0.0, 1.0)
}

/// KS p-value of `samples` against `cdf`.
pub fn ks_test(mut samples: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    let n = samples.len();
    let d = ks_statistic(&mut samples, cdf);
    ks_p_value(d, n)
}

/// ln Gamma(x) for x > 0 (Lanczos, as in sag-dist's Weibull mean).
pub fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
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
    let x = x - 1.0;
    let t = x + 7.5;
    let mut a = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised upper incomplete gamma Q(a, x), by series or continued fraction.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let gln = ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut del, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        1.0 - sum * (-x + a * x.ln() - gln).exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (-x + a * x.ln() - gln).exp() * h
    }
}

/// Pearson chi-square p-value of observed counts against expected probabilities.
pub fn chi_square_p_value(counts: &[u64], probs: &[f64]) -> f64 {
    let n: u64 = counts.iter().sum();
    let mut stat = 0.0;
    let mut df = 0usize;
    for (&c, &p) in counts.iter().zip(probs) {
        if p > 0.0 {
            let e = p * n as f64;
            stat += (c as f64 - e).powi(2) / e;
            df += 1;
        } else {
            assert_eq!(c, 0, "a zero-probability category was drawn");
        }
    }
    gamma_q((df.saturating_sub(1)) as f64 / 2.0, stat / 2.0)
}

/// Relative difference, safe at zero.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn support_code_is_right() {
    // Gauss-Legendre integrates x^19 exactly and exp accurately.
    assert!((integrate(|x| x.powi(19) + 1.0, -1.0, 1.0, 1) - 2.0).abs() < 1e-14);
    assert!((integrate(f64::exp, 0.0, 1.0, 4) - (1f64.exp() - 1.0)).abs() < 1e-14);
    // chi-square with 2 df: Q(1, x/2) = exp(-x/2).
    assert!((gamma_q(1.0, 3.0) - (-3.0f64).exp()).abs() < 1e-14);
    assert!((gamma_q(2.5, 1.0) - 0.849_145_036_084_609_6).abs() < 1e-12);
    // The 0.1 % critical value of the Kolmogorov distribution is 1.9495.
    let p = ks_p_value(1.9495 / 1000.0, 1_000_000);
    assert!((p - 0.001).abs() < 5e-5, "{p}");
}
