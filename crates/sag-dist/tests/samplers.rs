//! Every sampler against its own density or CDF.
//!
//! Significance: each case is a Kolmogorov-Smirnov (or chi-square) test at
//! alpha = 0.001. The proptest runner has a fixed seed, so the suite is
//! deterministic; over the 64 cases of a property the chance that a correct
//! sampler fails at least one case is at most 64 x 0.001 = 6.4 %, which is
//! why the seed is fixed rather than fresh, and why a failure is a real signal.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::f64::consts::PI;

use common::{NumericCdf, chi_square_p_value, ks_test, rng, runner};
use proptest::prelude::*;
use sag_dist::{
    Categorical, Gaussian2, LogNormal, Spherical3, VonMises, VonMisesProduct, Weibull, angle_diff,
    to_spherical,
};

const ALPHA: f64 = 0.001;
const N: usize = 2000;

/// The first three draws of `VonMises(0.4, 7)` from `Xoshiro256PlusPlus::seed_from_u64(2017)`.
const PINNED: [f64; 3] = [
    0.640_275_774_506_414_5,
    -0.268_198_893_540_146_37,
    0.853_739_053_883_226_1,
];

/// log-uniform concentration from 0.01 to 500, plus the two ends exactly.
fn kappa() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.01),
        1 => Just(500.0),
        8 => (-2.0f64..2.7).prop_map(|e| 10f64.powf(e)),
    ]
}

fn von_mises_cdf(d: VonMises) -> NumericCdf {
    // CDF of the offset from the mean, on (-pi, pi].
    let k = d.kappa();
    let cells = if k > 100.0 { 40_000 } else { 4_000 };
    let centred = VonMises::new(0.0, k).unwrap();
    NumericCdf::new(move |x| centred.ln_pdf(x).exp(), -PI, PI, cells)
}

#[test]
fn von_mises_sampler_matches_its_density() {
    runner(64)
        .run(&(-PI..PI, kappa(), any::<u64>()), |(mu, kappa, seed)| {
            let d = VonMises::new(mu, kappa).unwrap();
            let mut r = rng(seed);
            let offsets: Vec<f64> = (0..N)
                .map(|_| angle_diff(d.sample(&mut r), d.mu()))
                .collect();
            prop_assert!(offsets.iter().all(|x| x.is_finite() && x.abs() <= PI));
            let cdf = von_mises_cdf(d);
            prop_assert!((cdf.total() - 1.0).abs() < 1e-9);
            let p = ks_test(offsets, |x| cdf.eval(x));
            prop_assert!(p > ALPHA, "mu {mu} kappa {kappa}: KS p = {p}");
            Ok(())
        })
        .unwrap();
}

#[test]
fn von_mises_samples_are_wrapped() {
    let d = VonMises::new(PI, 3.0).unwrap();
    let mut r = rng(1);
    for _ in 0..10_000 {
        let x = d.sample(&mut r);
        assert!(x > -PI && x <= PI);
    }
}

#[test]
fn von_mises_product_draws_each_factor() {
    runner(16)
        .run(
            &(proptest::array::uniform4((-PI..PI, kappa())), any::<u64>()),
            |(params, seed)| {
                let factors = params.map(|(m, k)| VonMises::new(m, k).unwrap());
                let d = VonMisesProduct::new(factors);
                let mut r = rng(seed);
                let draws: Vec<[f64; 4]> = (0..N).map(|_| d.sample(&mut r)).collect();
                for (i, f) in factors.iter().enumerate() {
                    let cdf = von_mises_cdf(*f);
                    let col: Vec<f64> = draws.iter().map(|x| angle_diff(x[i], f.mu())).collect();
                    let p = ks_test(col, |x| cdf.eval(x));
                    prop_assert!(p > ALPHA, "factor {i}: KS p = {p}");
                }
                Ok(())
            },
        )
        .unwrap();
}

/// The distribution of `u = ln max(x, FLOOR)` under a Weibull, by
/// quadrature of its own `exp(ln_pdf)` (density of `u`: `p(e^u) e^u`): a
/// reference that shares nothing with the sampler or the closed-form cdf.
/// `ln_pdf` reads values below [`Weibull::FLOOR`] as the floor, so the
/// quadrature runs from the floor up and the mass it leaves (what lies below
/// the floor) is an atom at `ln FLOOR`.
struct WeibullLogCdf {
    cdf: NumericCdf,
    atom: f64,
    lo: f64,
}

impl WeibullLogCdf {
    fn new(d: Weibull) -> Self {
        let (k, c) = (d.shape(), d.scale().ln());
        let lo = (c - 30.0 / k).max(Weibull::FLOOR.ln());
        let cdf = NumericCdf::new(
            move |u| (d.ln_pdf(u.exp()) + u).exp(),
            lo,
            c + 4.0 / k,
            4_000,
        );
        let atom = 1.0 - cdf.total();
        WeibullLogCdf { cdf, atom, lo }
    }

    fn eval(&self, u: f64) -> f64 {
        if u < self.lo {
            0.0
        } else {
            self.atom + self.cdf.eval(u)
        }
    }

    /// `ln` of a sample, floored as `ln_pdf` floors it.
    fn key(x: f64) -> f64 {
        x.max(Weibull::FLOOR).ln()
    }
}

#[test]
fn weibull_sampler_matches_its_density() {
    runner(64)
        .run(
            &(0.3f64..20.0, 0.01f64..10.0, any::<u64>()),
            |(shape, scale, seed)| {
                let d = Weibull::new(shape, scale).unwrap();
                let mut r = rng(seed);
                let xs: Vec<f64> = (0..N).map(|_| d.sample(&mut r)).collect();
                prop_assert!(xs.iter().all(|x| x.is_finite() && *x >= 0.0));
                let cdf = WeibullLogCdf::new(d);
                // Normalised: where the floor holds no mass, the quadrature
                // alone integrates to 1.
                prop_assert!(cdf.atom > -1e-8, "density integrates to {}", 1.0 - cdf.atom);
                if (Weibull::FLOOR / scale).powf(shape) < 1e-12 {
                    prop_assert!(
                        cdf.atom.abs() < 1e-8,
                        "density integrates to {}",
                        1.0 - cdf.atom
                    );
                }
                let us: Vec<f64> = xs.iter().map(|&x| WeibullLogCdf::key(x)).collect();
                let p = ks_test(us, |u| cdf.eval(u));
                prop_assert!(p > ALPHA, "shape {shape} scale {scale}: KS p = {p}");
                // The closed-form cdf agrees with the quadrature above the floor.
                for q in [0.01, 0.3, 0.5, 0.9, 0.999] {
                    let x = scale * (-(1.0f64 - q).ln()).powf(1.0 / shape);
                    if x > Weibull::FLOOR {
                        prop_assert!(
                            (d.cdf(x) - cdf.eval(x.ln())).abs() < 1e-7,
                            "cdf at {x}: {} vs {}",
                            d.cdf(x),
                            cdf.eval(x.ln())
                        );
                    }
                }
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn log_normal_sampler_matches_its_density() {
    runner(64)
        .run(
            &(-3.0f64..3.0, 0.05f64..2.0, any::<u64>()),
            |(mu, sigma, seed)| {
                let d = LogNormal::new(mu, sigma).unwrap();
                let mut r = rng(seed);
                // Work in u = ln x: the density of u is p(e^u) e^u, from our ln_pdf.
                let us: Vec<f64> = (0..N).map(|_| d.sample(&mut r).ln()).collect();
                let cdf = NumericCdf::new(
                    move |u| (d.ln_pdf(u.exp()) + u).exp(),
                    mu - 12.0 * sigma,
                    mu + 12.0 * sigma,
                    4_000,
                );
                prop_assert!((cdf.total() - 1.0).abs() < 1e-9);
                let p = ks_test(us, |u| cdf.eval(u));
                prop_assert!(p > ALPHA, "mu {mu} sigma {sigma}: KS p = {p}");
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn log_normal_survival_is_one_minus_its_integrated_density() {
    // ln S(x) against 1 - the numerically integrated density, where the
    // survival is not tiny; and the fraction of draws at least x against
    // S(x) (binomial, 5 standard errors).
    runner(64)
        .run(
            &(-3.0f64..3.0, 0.05f64..2.0, -2.5f64..2.5, any::<u64>()),
            |(mu, sigma, z, seed)| {
                let d = LogNormal::new(mu, sigma).unwrap();
                let cdf = NumericCdf::new(
                    move |u| (d.ln_pdf(u.exp()) + u).exp(),
                    mu - 12.0 * sigma,
                    mu + 12.0 * sigma,
                    4_000,
                );
                let x = (mu + z * sigma).exp();
                let s = d.ln_survival(x).exp();
                prop_assert!((s - (1.0 - cdf.eval(x.ln()))).abs() < 1e-6, "{s}");
                let mut r = rng(seed);
                let above = (0..N).filter(|_| d.sample(&mut r) >= x).count() as f64 / N as f64;
                let se = (s * (1.0 - s) / N as f64).sqrt().max(1e-3);
                prop_assert!((above - s).abs() < 5.0 * se, "{above} vs {s}");
                Ok(())
            },
        )
        .unwrap();
    let d = LogNormal::new(0.0, 1.0).unwrap();
    assert_eq!(d.ln_survival(0.0), 0.0);
    // Far in the tail, where erfc underflows (z above about 37.5), Mills'
    // ratio: against the asymptotic series ln S = ln phi(z) - ln z +
    // ln(1 - 1/z^2 + 3/z^4 - 15/z^6), whose error is below 105/z^8, the
    // leading term is within 1/z^2 (and erfc, below, exact).
    for z in [30.0, 37.0, 40.0, 60.0, 200.0f64] {
        let series = -0.5 * z * z - (2.0 * std::f64::consts::PI).sqrt().ln() - z.ln()
            + (1.0 - 1.0 / z.powi(2) + 3.0 / z.powi(4) - 15.0 / z.powi(6)).ln();
        let got = d.ln_survival(z.exp());
        assert!(
            (got - series).abs() < 1.5 / (z * z),
            "z = {z}: {got} against {series}"
        );
    }
    assert!(d.ln_survival(2.0) > d.ln_survival(3.0));
}

fn covariance() -> impl Strategy<Value = ([f64; 2], [[f64; 2]; 2])> {
    (
        -5.0f64..5.0,
        -5.0f64..5.0,
        0.01f64..2.0,
        0.01f64..2.0,
        -0.95f64..0.95,
    )
        .prop_map(|(mx, my, sx, sy, rho)| {
            let c = rho * sx * sy;
            ([mx, my], [[sx * sx, c], [c, sy * sy]])
        })
}

#[test]
fn gaussian2_sampler_matches_its_density() {
    runner(64)
        .run(&(covariance(), any::<u64>()), |((mean, cov), seed)| {
            let d = Gaussian2::new(mean, cov).unwrap();
            let mut r = rng(seed);
            // The squared Mahalanobis distance is chi-square with 2 degrees of
            // freedom, CDF 1 - exp(-m/2); read it off ln_pdf so that the test
            // also ties the sampler to the density.
            let peak = d.ln_pdf(mean);
            let m: Vec<f64> = (0..N)
                .map(|_| 2.0 * (peak - d.ln_pdf(d.sample(&mut r))))
                .collect();
            let p = ks_test(m, |m| -(-0.5 * m).exp_m1());
            prop_assert!(p > ALPHA, "Mahalanobis KS p = {p}");
            // And each marginal against its normal CDF (numerically).
            for i in 0..2 {
                let s = cov[i][i].sqrt();
                let mu = mean[i];
                let mut r = rng(seed ^ 0xa5a5);
                let xs: Vec<f64> = (0..N).map(|_| d.sample(&mut r)[i]).collect();
                let cdf = NumericCdf::new(
                    move |x| (-0.5 * ((x - mu) / s).powi(2)).exp() / (s * (2.0 * PI).sqrt()),
                    mu - 12.0 * s,
                    mu + 12.0 * s,
                    2_000,
                );
                let p = ks_test(xs, |x| cdf.eval(x));
                prop_assert!(p > ALPHA, "marginal {i} KS p = {p}");
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn spherical3_sampler_draws_its_factors() {
    runner(32)
        .run(
            &(
                0.5f64..10.0,
                0.01f64..2.0,
                0.0f64..PI,
                kappa(),
                -PI..PI,
                kappa(),
                any::<u64>(),
            ),
            |(shape, scale, mt, kt, mp, kp, seed)| {
                let d = Spherical3 {
                    radial: Weibull::new(shape, scale).unwrap(),
                    polar: VonMises::new(mt, kt).unwrap(),
                    azimuth: VonMises::new(mp, kp).unwrap(),
                };
                let mut r = rng(seed);
                let coords: Vec<(f64, f64, f64)> =
                    (0..N).map(|_| d.sample_coords(&mut r)).collect();
                let radial = WeibullLogCdf::new(d.radial);
                let p = ks_test(
                    coords.iter().map(|c| WeibullLogCdf::key(c.0)).collect(),
                    |u| radial.eval(u),
                );
                prop_assert!(p > ALPHA, "radius KS p = {p}");
                for (f, col) in [(d.polar, 1), (d.azimuth, 2)] {
                    let cdf = von_mises_cdf(f);
                    let xs: Vec<f64> = coords
                        .iter()
                        .map(|c| angle_diff(if col == 1 { c.1 } else { c.2 }, f.mu()))
                        .collect();
                    let p = ks_test(xs, |x| cdf.eval(x));
                    prop_assert!(p > ALPHA, "angle {col} KS p = {p}");
                }
                // The vector drawn has exactly the drawn length.
                let mut r = rng(seed);
                let (rad, _, _) = d.sample_coords(&mut r);
                let mut r = rng(seed);
                let v = d.sample(&mut r);
                prop_assert!((to_spherical(v).0 - rad).abs() <= 1e-12 * rad.max(1.0));
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn categorical_sampler_matches_its_probabilities() {
    let weights = proptest::collection::vec(prop_oneof![1 => Just(0.0), 6 => 0.01f64..1.0], 1..12);
    runner(64)
        .run(&(weights, any::<u64>()), |(w, seed)| {
            prop_assume!(w.iter().any(|x| *x > 0.0));
            let d = Categorical::new(&w).unwrap();
            let mut r = rng(seed);
            let mut counts = vec![0u64; w.len()];
            for _ in 0..20_000 {
                counts[d.sample(&mut r)] += 1;
            }
            let p = chi_square_p_value(&counts, d.probs());
            prop_assert!(p > ALPHA, "chi-square p = {p} for {:?}", d.probs());
            Ok(())
        })
        .unwrap();
}

#[test]
fn seeded_sampling_is_reproducible() {
    let d = VonMises::new(0.4, 7.0).unwrap();
    let a: Vec<u64> = (0..100)
        .scan(rng(9), |r, _| Some(d.sample(r).to_bits()))
        .collect();
    let b: Vec<u64> = (0..100)
        .scan(rng(9), |r, _| Some(d.sample(r).to_bits()))
        .collect();
    assert_eq!(a, b);
    // And the stream is pinned across platforms and releases: a change of
    // sampling algorithm must be deliberate (update the value with a note).
    let pinned: Vec<f64> = (0..3).scan(rng(2017), |r, _| Some(d.sample(r))).collect();
    assert_eq!(pinned, PINNED);
}

#[test]
fn the_test_rejects_a_wrong_sampler() {
    // Power check of the machinery above. At n = 20 000 the KS critical
    // distance at alpha = 0.001 is 1.9495 / sqrt(n) = 0.0138; a von Mises
    // with kappa 2.4 judged against kappa 2, and a Weibull of shape 2.2
    // judged against 2.0, differ from the claimed CDF by 0.026 at most, twice
    // that, so both must be rejected.
    const POWER_N: usize = 20_000;
    let wrong = VonMises::new(0.0, 2.4).unwrap();
    let claimed = VonMises::new(0.0, 2.0).unwrap();
    let mut r = rng(3);
    let xs: Vec<f64> = (0..POWER_N).map(|_| wrong.sample(&mut r)).collect();
    let cdf = von_mises_cdf(claimed);
    assert!(ks_test(xs, |x| cdf.eval(x)) < ALPHA);
    let w = Weibull::new(2.2, 1.0).unwrap();
    let xs: Vec<f64> = (0..POWER_N).map(|_| w.sample(&mut r)).collect();
    let claimed = Weibull::new(2.0, 1.0).unwrap();
    assert!(ks_test(xs, |x| claimed.cdf(x)) < ALPHA);
}
