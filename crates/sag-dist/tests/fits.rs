//! Maximum-likelihood fits: recovery of true parameters, equivariance,
//! normalisation of every density, and agreement with SciPy.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::f64::consts::PI;

use common::{integrate, mu_and_kappa, rel, rng, runner};
use proptest::prelude::*;
use sag_dist::bessel::{bessel_ratio, bessel_ratio_derivative};
use sag_dist::{
    Categorical, Gaussian2, LogNormal, Spherical3, TransitionTable, VonMises, VonMisesProduct,
    Weibull, angle_diff, from_spherical, to_spherical,
};

/// Recovery tolerance, in standard errors. With the asymptotic (Fisher
/// information) standard error of each estimator, |error| > 4.5 SE has
/// two-sided probability 7e-6 per parameter.
const Z: f64 = 4.5;
const N: usize = 5000;

fn kappa() -> impl Strategy<Value = f64> {
    (-2.0f64..2.7).prop_map(|e| 10f64.powf(e))
}

#[test]
fn von_mises_fit_recovers_parameters() {
    runner(48)
        .run(&(-PI..PI, kappa(), any::<u64>()), |(mu, kappa, seed)| {
            let d = VonMises::new(mu, kappa).unwrap();
            let mut r = rng(seed);
            let xs: Vec<f64> = (0..N).map(|_| d.sample(&mut r)).collect();
            let f = VonMises::fit(&xs).unwrap();
            let n = N as f64;
            // Fisher information per observation: kappa A(kappa) for mu, A'(kappa) for kappa.
            let se_mu = 1.0 / (n * kappa * bessel_ratio(kappa)).sqrt();
            let se_kappa = 1.0 / (n * bessel_ratio_derivative(kappa)).sqrt();
            // The direction is only determined where its standard error is
            // small; everywhere, the fitted mean resultant vector A(k) e^(i mu)
            // must be within Z standard errors (each component's variance is
            // at most 1/n) of the true one.
            if Z * se_mu < PI / 2.0 {
                prop_assert!(
                    angle_diff(f.mu(), mu).abs() <= Z * se_mu,
                    "mu {mu} -> {} (se {se_mu})",
                    f.mu()
                );
            }
            let resultant = |m: f64, k: f64| {
                let a = bessel_ratio(k);
                (a * m.cos(), a * m.sin())
            };
            let (fx, fy) = resultant(f.mu(), f.kappa());
            let (tx, ty) = resultant(mu, kappa);
            prop_assert!(
                (fx - tx).hypot(fy - ty) <= Z * (2.0 / n).sqrt(),
                "resultant ({fx}, {fy}) vs ({tx}, {ty})"
            );
            prop_assert!(
                (f.kappa() - kappa).abs() <= Z * se_kappa,
                "kappa {kappa} -> {} (se {se_kappa})",
                f.kappa()
            );
            Ok(())
        })
        .unwrap();
}

#[test]
fn weibull_fit_recovers_parameters() {
    runner(48)
        .run(
            &(0.3f64..20.0, 0.01f64..10.0, any::<u64>()),
            |(shape, scale, seed)| {
                let d = Weibull::new(shape, scale).unwrap();
                let mut r = rng(seed);
                let xs: Vec<f64> = (0..N).map(|_| d.sample(&mut r)).collect();
                let f = Weibull::fit(&xs).unwrap();
                let n = N as f64;
                // Inverse Fisher information: var(k) = 0.6079 k^2 / n,
                // var(lambda) = 1.1087 lambda^2 / (k^2 n).
                let se_k = (0.6079 * shape * shape / n).sqrt();
                let se_l = (1.1087 * scale * scale / (shape * shape * n)).sqrt();
                prop_assert!(
                    (f.shape() - shape).abs() <= Z * se_k,
                    "shape {shape} -> {}",
                    f.shape()
                );
                prop_assert!(
                    (f.scale() - scale).abs() <= Z * se_l,
                    "scale {scale} -> {}",
                    f.scale()
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn log_normal_fit_recovers_parameters() {
    runner(48)
        .run(
            &(-3.0f64..3.0, 0.05f64..2.0, any::<u64>()),
            |(mu, sigma, seed)| {
                let d = LogNormal::new(mu, sigma).unwrap();
                let mut r = rng(seed);
                let xs: Vec<f64> = (0..N).map(|_| d.sample(&mut r)).collect();
                let f = LogNormal::fit(&xs).unwrap();
                let n = N as f64;
                prop_assert!((f.mu() - mu).abs() <= Z * sigma / n.sqrt());
                prop_assert!((f.sigma() - sigma).abs() <= Z * sigma / (2.0 * n).sqrt());
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn gaussian2_fit_recovers_parameters() {
    let params = (
        -5.0f64..5.0,
        -5.0f64..5.0,
        0.01f64..2.0,
        0.01f64..2.0,
        -0.95f64..0.95,
        any::<u64>(),
    );
    runner(48)
        .run(&params, |(mx, my, sx, sy, rho, seed)| {
            let c = rho * sx * sy;
            let cov = [[sx * sx, c], [c, sy * sy]];
            let d = Gaussian2::new([mx, my], cov).unwrap();
            let mut r = rng(seed);
            let xs: Vec<[f64; 2]> = (0..N).map(|_| d.sample(&mut r)).collect();
            let f = Gaussian2::fit(&xs).unwrap();
            let n = N as f64;
            for i in 0..2 {
                let se = (cov[i][i] / n).sqrt();
                prop_assert!((f.mean()[i] - [mx, my][i]).abs() <= Z * se);
                for j in 0..2 {
                    let se = ((cov[i][i] * cov[j][j] + cov[i][j] * cov[i][j]) / n).sqrt();
                    let err =
                        f.cov()[i][j] - cov[i][j] - if i == j { Gaussian2::RIDGE } else { 0.0 };
                    prop_assert!(err.abs() <= Z * se, "cov[{i}][{j}] off by {err} (se {se})");
                }
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn spherical3_fit_recovers_its_factors() {
    runner(24)
        .run(
            &(
                0.5f64..10.0,
                0.01f64..2.0,
                0.3f64..2.8,
                5.0f64..200.0,
                -PI..PI,
                kappa(),
                any::<u64>(),
            ),
            |(shape, scale, mt, kt, mp, kp, seed)| {
                // A concentrated polar factor away from the poles, so that the
                // vectors' polar angles are the drawn ones (no folding at 0 or pi).
                let d = Spherical3 {
                    radial: Weibull::new(shape, scale).unwrap(),
                    polar: VonMises::new(mt, kt).unwrap(),
                    azimuth: VonMises::new(mp, kp).unwrap(),
                };
                let mut r = rng(seed);
                let coords: Vec<(f64, f64, f64)> =
                    (0..N).map(|_| d.sample_coords(&mut r)).collect();
                prop_assume!(coords.iter().all(|c| c.1 > 0.0 && c.1 < PI));
                let vs: Vec<_> = coords
                    .iter()
                    .map(|&(r, t, p)| from_spherical(r, t, p))
                    .collect();
                let f = Spherical3::fit(&vs).unwrap();
                // The fit on the vectors equals the fits on the coordinates.
                let rs: Vec<f64> = coords.iter().map(|c| c.0).collect();
                let ts: Vec<f64> = coords.iter().map(|c| c.1).collect();
                let ps: Vec<f64> = coords.iter().map(|c| c.2).collect();
                let (wr, wt, wp) = (
                    Weibull::fit(&rs).unwrap(),
                    VonMises::fit(&ts).unwrap(),
                    VonMises::fit(&ps).unwrap(),
                );
                prop_assert!(
                    rel(f.radial.shape(), wr.shape()) < 1e-8
                        && rel(f.radial.scale(), wr.scale()) < 1e-8
                );
                prop_assert!(
                    rel(f.polar.kappa(), wt.kappa()) < 1e-8
                        && angle_diff(f.polar.mu(), wt.mu()).abs() < 1e-8
                );
                prop_assert!(
                    rel(f.azimuth.kappa(), wp.kappa()) < 1e-8
                        && angle_diff(f.azimuth.mu(), wp.mu()).abs() < 1e-8
                );
                prop_assert!(
                    (f.radial.shape() - shape).abs()
                        <= Z * (0.6079 * shape * shape / N as f64).sqrt()
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn von_mises_fit_is_rotation_equivariant() {
    runner(64)
        .run(
            &(-PI..PI, kappa(), -10.0f64..10.0, 2usize..300, any::<u64>()),
            |(mu, kappa, delta, n, seed)| {
                let d = VonMises::new(mu, kappa).unwrap();
                let mut r = rng(seed);
                let xs: Vec<f64> = (0..n).map(|_| d.sample(&mut r)).collect();
                let ys: Vec<f64> = xs.iter().map(|x| x + delta).collect();
                let (a, b) = (VonMises::fit(&xs).unwrap(), VonMises::fit(&ys).unwrap());
                prop_assert!(angle_diff(b.mu(), a.mu() + delta).abs() < 1e-9);
                prop_assert!(
                    rel(a.kappa(), b.kappa()) < 1e-8,
                    "{} vs {}",
                    a.kappa(),
                    b.kappa()
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn weibull_and_log_normal_fits_are_scale_equivariant() {
    runner(64)
        .run(
            &(
                0.3f64..20.0,
                0.01f64..10.0,
                1e-3f64..1e3,
                2usize..300,
                any::<u64>(),
            ),
            |(shape, scale, c, n, seed)| {
                let d = Weibull::new(shape, scale).unwrap();
                let mut r = rng(seed);
                let xs: Vec<f64> = (0..n).map(|_| d.sample(&mut r)).collect();
                prop_assume!(xs.iter().all(|x| x * c.min(1.0) > 1e3 * Weibull::FLOOR));
                let ys: Vec<f64> = xs.iter().map(|x| x * c).collect();
                let (a, b) = (Weibull::fit(&xs).unwrap(), Weibull::fit(&ys).unwrap());
                prop_assert!(
                    rel(a.shape(), b.shape()) < 1e-9,
                    "{} vs {}",
                    a.shape(),
                    b.shape()
                );
                prop_assert!(rel(a.scale() * c, b.scale()) < 1e-9);
                let (a, b) = (LogNormal::fit(&xs).unwrap(), LogNormal::fit(&ys).unwrap());
                prop_assert!((a.mu() + c.ln() - b.mu()).abs() < 1e-9);
                prop_assert!(rel(a.sigma(), b.sigma()) < 1e-8);
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn gaussian2_fit_is_translation_equivariant() {
    runner(64)
        .run(
            &(
                proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 1..50),
                -100.0f64..100.0,
                -100.0f64..100.0,
            ),
            |(pts, tx, ty)| {
                let xs: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
                let ys: Vec<[f64; 2]> = xs.iter().map(|p| [p[0] + tx, p[1] + ty]).collect();
                let (a, b) = (Gaussian2::fit(&xs).unwrap(), Gaussian2::fit(&ys).unwrap());
                prop_assert!((a.mean()[0] + tx - b.mean()[0]).abs() < 1e-9);
                prop_assert!((a.mean()[1] + ty - b.mean()[1]).abs() < 1e-9);
                for i in 0..2 {
                    for j in 0..2 {
                        prop_assert!((a.cov()[i][j] - b.cov()[i][j]).abs() < 1e-9);
                    }
                }
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn von_mises_integrates_to_one() {
    runner(64)
        .run(&mu_and_kappa(), |(mu, kappa)| {
            let d = VonMises::new(mu, kappa).unwrap();
            let total = integrate(|x| d.ln_pdf(x).exp(), mu - PI, mu + PI, 20_000);
            prop_assert!((total - 1.0).abs() < 1e-9, "kappa {kappa}: {total}");
            Ok(())
        })
        .unwrap();
}

#[test]
fn weibull_integrates_to_one() {
    runner(64)
        .run(&(0.3f64..20.0, 0.01f64..10.0), |(shape, scale)| {
            let d = Weibull::new(shape, scale).unwrap();
            // Below FLOOR the density is held at its value at FLOOR; above it,
            // integrate p(e^u) e^u over u = ln x up to where the tail is e^-60.
            let lo = Weibull::FLOOR.ln();
            let hi = scale.ln() + 60f64.ln() / shape;
            let above = integrate(|u| (d.ln_pdf(u.exp()) + u).exp(), lo, hi, 20_000);
            let total = above + d.cdf(Weibull::FLOOR);
            prop_assert!(
                (total - 1.0).abs() < 1e-8,
                "shape {shape} scale {scale}: {total}"
            );
            Ok(())
        })
        .unwrap();
}

#[test]
fn log_normal_integrates_to_one() {
    runner(64)
        .run(&(-3.0f64..3.0, 0.001f64..3.0), |(mu, sigma)| {
            let d = LogNormal::new(mu, sigma).unwrap();
            let total = integrate(
                |u| (d.ln_pdf(u.exp()) + u).exp(),
                mu - 40.0 * sigma,
                mu + 40.0 * sigma,
                4_000,
            );
            prop_assert!((total - 1.0).abs() < 1e-9, "{total}");
            Ok(())
        })
        .unwrap();
}

#[test]
fn gaussian2_integrates_to_one() {
    runner(16)
        .run(
            &(
                -5.0f64..5.0,
                -5.0f64..5.0,
                0.01f64..2.0,
                0.01f64..2.0,
                -0.95f64..0.95,
            ),
            |(mx, my, sx, sy, rho)| {
                let c = rho * sx * sy;
                let d = Gaussian2::new([mx, my], [[sx * sx, c], [c, sy * sy]]).unwrap();
                let total = integrate(
                    |x| {
                        integrate(
                            |y| d.ln_pdf([x, y]).exp(),
                            my - 12.0 * sy,
                            my + 12.0 * sy,
                            200,
                        )
                    },
                    mx - 12.0 * sx,
                    mx + 12.0 * sx,
                    200,
                );
                prop_assert!((total - 1.0).abs() < 1e-8, "{total}");
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn categorical_and_transitions_sum_to_one() {
    runner(64)
        .run(
            &(
                proptest::collection::vec(0u64..50, 1..10),
                0.0f64..2.0,
                any::<bool>(),
            ),
            |(counts, alpha, allow_self)| {
                prop_assume!(alpha > 0.0 || counts.iter().any(|c| *c > 0));
                let d = Categorical::from_counts(&counts, alpha).unwrap();
                prop_assert!((d.probs().iter().sum::<f64>() - 1.0).abs() < 1e-12);
                let k = counts.len();
                prop_assume!(allow_self || k >= 2);
                let mut t = TransitionTable::new(k, alpha, allow_self).unwrap();
                for (i, &c) in counts.iter().enumerate() {
                    for _ in 0..c {
                        let to = (i + 1) % k;
                        if allow_self || to != i {
                            t.add(i, to).unwrap();
                        }
                    }
                }
                for from in 0..k {
                    let s: f64 = (0..k).map(|to| t.prob(from, to)).sum();
                    prop_assert!((s - 1.0).abs() < 1e-12, "row {from} sums to {s}");
                    if !allow_self {
                        prop_assert_eq!(t.ln_prob(from, from), f64::NEG_INFINITY);
                    }
                }
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn spherical_coordinates_round_trip() {
    runner(256)
        .run(&(-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0), |(x, y, z)| {
            let v = glam::DVec3::new(x, y, z);
            prop_assume!(v.length() > 1e-9);
            let (r, t, p) = to_spherical(v);
            prop_assert!((0.0..=PI).contains(&t) && p > -PI && p <= PI);
            prop_assert!((from_spherical(r, t, p) - v).length() < 1e-12 * (1.0 + r));
            Ok(())
        })
        .unwrap();
}

#[test]
fn product_is_the_sum_of_its_factors() {
    let f = [
        VonMises::new(0.1, 2.0).unwrap(),
        VonMises::new(-1.0, 20.0).unwrap(),
        VonMises::new(3.0, 0.5).unwrap(),
        VonMises::new(0.0, 0.0).unwrap(),
    ];
    let d = VonMisesProduct::new(f);
    let x = [0.3, -1.2, 2.0, 1.0];
    let sum: f64 = f.iter().zip(&x).map(|(f, x)| f.ln_pdf(*x)).sum();
    assert_eq!(d.ln_pdf(&x), sum);
}

mod scipy {
    //! `fixtures/scipy/reference.json` holds data and the fits of SciPy 1.17
    //! (`vonmises.fit(fscale=1)`, `weibull_min.fit(floc=0)`,
    //! `lognorm.fit(floc=0)`), made by `fixtures/scipy/make_reference.py`.
    use super::*;
    use serde::Deserialize;

    #[derive(Deserialize)]
    struct Reference {
        scipy: String,
        cases: Vec<Case>,
    }

    #[derive(Deserialize)]
    struct Case {
        family: String,
        data: Vec<f64>,
        #[serde(default)]
        mu: f64,
        #[serde(default)]
        kappa: f64,
        #[serde(default)]
        shape: f64,
        #[serde(default)]
        scale: f64,
        #[serde(default)]
        sigma: f64,
        #[serde(default)]
        default_shape: f64,
        #[serde(default)]
        default_scale: f64,
    }

    #[test]
    fn fits_agree_with_scipy() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scipy/reference.json"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let reference: Reference = serde_json::from_str(&text).unwrap();
        assert!(reference.scipy.starts_with("1."));
        let mut seen = std::collections::BTreeMap::new();
        for c in &reference.cases {
            *seen.entry(c.family.as_str()).or_insert(0) += 1;
            match c.family.as_str() {
                "vonmises" => {
                    let f = VonMises::fit(&c.data).unwrap();
                    assert!(
                        angle_diff(f.mu(), c.mu).abs() < 1e-6,
                        "mu {} vs {}",
                        f.mu(),
                        c.mu
                    );
                    assert!(
                        rel(f.kappa(), c.kappa) < 1e-6,
                        "kappa {} vs {}",
                        f.kappa(),
                        c.kappa
                    );
                }
                "weibull" => {
                    let f = Weibull::fit(&c.data).unwrap();
                    assert!(
                        rel(f.shape(), c.shape) < 1e-6,
                        "shape {} vs {}",
                        f.shape(),
                        c.shape
                    );
                    assert!(
                        rel(f.scale(), c.scale) < 1e-6,
                        "scale {} vs {}",
                        f.scale(),
                        c.scale
                    );
                    // SciPy's default optimiser stops short; ours is at least as likely.
                    let ll = |d: Weibull| c.data.iter().map(|x| d.ln_pdf(*x)).sum::<f64>();
                    let default = Weibull::new(c.default_shape, c.default_scale).unwrap();
                    assert!(ll(f) >= ll(default), "{} < {}", ll(f), ll(default));
                }
                "lognorm" => {
                    let f = LogNormal::fit(&c.data).unwrap();
                    assert!(rel(f.mu(), c.mu) < 1e-6, "mu {} vs {}", f.mu(), c.mu);
                    assert!(
                        rel(f.sigma(), c.sigma) < 1e-6,
                        "sigma {} vs {}",
                        f.sigma(),
                        c.sigma
                    );
                }
                other => panic!("unknown family {other}"),
            }
        }
        assert_eq!(seen.len(), 3);
    }
}
