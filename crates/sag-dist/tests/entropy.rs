//! Differential entropies: each closed form against `-integral p ln p` by
//! quadrature of the textbook density, against known values, and (for the
//! products) against the mean of `-ln p` over the sampler's own draws.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::f64::consts::PI;

use common::{integrate, mu_and_kappa, rng, runner};
use proptest::prelude::*;
use sag_dist::{Spherical3, VonMises, VonMisesProduct, Weibull};

#[test]
fn von_mises_entropy_is_minus_the_integral_of_p_ln_p() {
    runner(64)
        .run(&mu_and_kappa(), |(mu, kappa)| {
            let d = VonMises::new(mu, kappa).unwrap();
            // The textbook density, not the crate's: exp(kappa cos(x -
            // mu)) / (2 pi I0(kappa)), with I0 scaled by e^-kappa.
            let ln_norm = (2.0 * PI).ln() + kappa + sag_dist::bessel::i0e(kappa).ln();
            let ln_p = |x: f64| kappa * (x - mu).cos() - ln_norm;
            let h = integrate(|x| -ln_p(x).exp() * ln_p(x), mu - PI, mu + PI, 20_000);
            prop_assert!(
                (d.entropy() - h).abs() < 1e-8,
                "kappa {kappa}: {} against {h}",
                d.entropy()
            );
            Ok(())
        })
        .unwrap();
}

#[test]
fn von_mises_entropy_has_its_known_limits() {
    // Uniform on the circle: ln 2 pi, exactly.
    assert_eq!(VonMises::uniform().entropy(), (2.0 * PI).ln());
    // Concentrated: the wrapped normal of variance 1 / kappa,
    // 1/2 ln(2 pi e / kappa), to O(1 / kappa).
    for kappa in [1e3, 1e4, 1e5] {
        let d = VonMises::new(0.3, kappa).unwrap();
        let normal = 0.5 * (2.0 * PI * std::f64::consts::E / kappa).ln();
        assert!(
            (d.entropy() - normal).abs() < 1.0 / kappa,
            "kappa {kappa}: {} against {normal}",
            d.entropy()
        );
    }
    // More concentrated, less entropy.
    let h: Vec<f64> = [0.0, 0.5, 2.0, 10.0, 100.0]
        .iter()
        .map(|&k| VonMises::new(0.0, k).unwrap().entropy())
        .collect();
    assert!(h.windows(2).all(|w| w[1] < w[0]), "{h:?}");
}

#[test]
fn weibull_entropy_is_minus_the_integral_of_p_ln_p() {
    runner(64)
        .run(&(0.3f64..30.0, 0.01f64..10.0), |(shape, scale)| {
            let d = Weibull::new(shape, scale).unwrap();
            // The textbook density of x, integrated over u = ln x (dx = e^u
            // du) from where the mass below is 1e-20 to where the tail is
            // e^-60.
            let ln_p = |x: f64| {
                shape.ln() - scale.ln() + (shape - 1.0) * (x / scale).ln() - (x / scale).powf(shape)
            };
            let lo = scale.ln() + (1e-20f64).ln() / shape;
            let hi = scale.ln() + 60f64.ln() / shape;
            let h = integrate(
                |u| {
                    let x = u.exp();
                    let lp = ln_p(x);
                    -(lp + u).exp() * lp
                },
                lo,
                hi,
                40_000,
            );
            prop_assert!(
                (d.entropy() - h).abs() < 1e-7,
                "shape {shape} scale {scale}: {} against {h}",
                d.entropy()
            );
            Ok(())
        })
        .unwrap();
}

#[test]
fn weibull_entropy_of_the_exponential() {
    // Shape 1 is the exponential of mean lambda: 1 + ln lambda.
    for scale in [0.01, 1.0, 7.5] {
        let d = Weibull::new(1.0, scale).unwrap();
        assert!((d.entropy() - (1.0 + scale.ln())).abs() < 1e-14);
    }
}

/// `-mean ln p` of `n` draws is within `Z` standard errors of the entropy
/// (two-sided probability 7e-6 per case under the central limit theorem).
fn matches_draws(entropy: f64, minus_ln_p: &[f64]) -> Result<(), String> {
    const Z: f64 = 4.5;
    let n = minus_ln_p.len() as f64;
    let mean = minus_ln_p.iter().sum::<f64>() / n;
    let var = minus_ln_p.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let se = (var / n).sqrt();
    if (mean - entropy).abs() <= Z * se + 1e-12 {
        Ok(())
    } else {
        Err(format!("entropy {entropy}, draws {mean} +- {se}"))
    }
}

#[test]
fn product_entropies_are_the_mean_of_minus_ln_p_over_their_draws() {
    let kappa = || (-1.0f64..3.0).prop_map(|e| 10f64.powf(e));
    runner(32)
        .run(
            &(
                prop::array::uniform4(kappa()),
                (0.5f64..20.0, 0.05f64..3.0),
                kappa(),
                kappa(),
                any::<u64>(),
            ),
            |(kappas, (shape, scale), k_polar, k_azimuth, seed)| {
                let mut r = rng(seed);
                let p = VonMisesProduct::new(kappas.map(|k| VonMises::new(0.4, k).unwrap()));
                let s = Spherical3 {
                    radial: Weibull::new(shape, scale).unwrap(),
                    polar: VonMises::new(1.2, k_polar).unwrap(),
                    azimuth: VonMises::new(-2.0, k_azimuth).unwrap(),
                };
                let n = 20_000;
                let angles: Vec<f64> = (0..n).map(|_| -p.ln_pdf(&p.sample(&mut r))).collect();
                matches_draws(p.entropy(), &angles).map_err(TestCaseError::fail)?;
                // The potential on its own coordinates, as the factors draw
                // them (a vector's polar angle is folded into [0, pi]).
                let coords: Vec<f64> = (0..n)
                    .map(|_| {
                        let (rad, t, ph) = s.sample_coords(&mut r);
                        -(s.radial.ln_pdf(rad) + s.polar.ln_pdf(t) + s.azimuth.ln_pdf(ph))
                    })
                    .collect();
                matches_draws(s.entropy(), &coords).map_err(TestCaseError::fail)?;
                Ok(())
            },
        )
        .unwrap();
}
