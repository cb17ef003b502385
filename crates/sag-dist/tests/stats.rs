//! Sufficient statistics: add then remove restores the fit, incremental fits
//! equal batch fits, and degenerate input gets errors or finite fallbacks.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::f64::consts::PI;

use common::{rel, runner};
use glam::DVec3;
use proptest::prelude::*;
use sag_dist::{
    Categorical, CategoricalStats, DistError, Gaussian2, Gaussian2Stats, LogNormal, LogNormalStats,
    Spherical3, Spherical3Stats, SufficientStats, TransitionTable, VonMises, VonMisesProduct,
    VonMisesProductStats, VonMisesStats, Weibull, WeibullStats, angle_diff,
};

const TOL: f64 = 1e-12;

fn angles(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<f64>> {
    // Clustered angles, so that kappa is neither 0 nor capped.
    (
        -PI..PI,
        0.05f64..1.5,
        proptest::collection::vec(-1.0f64..1.0, n),
    )
        .prop_map(|(c, s, v)| v.into_iter().map(|u| c + s * u).collect())
}

fn positives(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(0.01f64..5.0, n)
}

#[test]
fn von_mises_add_remove_restores_the_fit() {
    runner(256)
        .run(&(angles(2..60), -PI..PI), |(xs, extra)| {
            let mut s = VonMisesStats::new();
            for x in &xs {
                s.add(x).unwrap();
            }
            let before = s.fit().unwrap();
            s.add(&extra).unwrap();
            s.remove(&extra).unwrap();
            let after = s.fit().unwrap();
            prop_assert!(angle_diff(before.mu(), after.mu()).abs() <= TOL);
            prop_assert!(
                rel(before.kappa(), after.kappa()) <= TOL,
                "{} vs {}",
                before.kappa(),
                after.kappa()
            );
            // Incremental equals batch, in both parameters.
            let batch = VonMises::fit(&xs).unwrap();
            prop_assert!(rel(batch.kappa(), before.kappa()) <= TOL);
            prop_assert!(angle_diff(batch.mu(), before.mu()).abs() <= TOL);
            Ok(())
        })
        .unwrap();
}

#[test]
fn product_add_remove_restores_the_fit() {
    runner(128)
        .run(
            &(
                proptest::collection::vec(proptest::array::uniform4(-3.0f64..3.0), 2..40),
                proptest::array::uniform4(-3.0f64..3.0),
            ),
            |(xs, extra)| {
                let mut s = VonMisesProductStats::<4>::new();
                for x in &xs {
                    s.add(x).unwrap();
                }
                let before = s.fit().unwrap();
                s.add(&extra).unwrap();
                s.remove(&extra).unwrap();
                let after = s.fit().unwrap();
                for (a, b) in before.factors().iter().zip(after.factors()) {
                    prop_assert!(angle_diff(a.mu(), b.mu()).abs() <= 1e-11);
                    prop_assert!(rel(a.kappa(), b.kappa()) <= 1e-11);
                }
                let batch = VonMisesProduct::fit(&xs).unwrap();
                for (a, b) in batch.factors().iter().zip(before.factors()) {
                    prop_assert!(rel(a.kappa(), b.kappa()) <= TOL);
                    prop_assert!(angle_diff(a.mu(), b.mu()).abs() <= TOL);
                }
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn log_normal_add_remove_restores_the_fit() {
    runner(256)
        .run(&(positives(2..60), 0.01f64..50.0), |(xs, extra)| {
            let mut s = LogNormalStats::new();
            for x in &xs {
                s.add(x).unwrap();
            }
            let before = s.fit().unwrap();
            s.add(&extra).unwrap();
            s.remove(&extra).unwrap();
            let after = s.fit().unwrap();
            prop_assert!((before.mu() - after.mu()).abs() <= TOL * (1.0 + before.mu().abs()));
            prop_assert!(rel(before.sigma(), after.sigma()) <= TOL);
            let batch = LogNormal::fit(&xs).unwrap();
            prop_assert!((batch.mu() - before.mu()).abs() <= TOL * (1.0 + batch.mu().abs()));
            // Batch by the two-pass formula, independent of Welford.
            let ls: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
            let m = ls.iter().sum::<f64>() / ls.len() as f64;
            let sd = (ls.iter().map(|l| (l - m).powi(2)).sum::<f64>() / ls.len() as f64).sqrt();
            prop_assert!(rel(sd.max(LogNormal::MIN_SIGMA), batch.sigma()) <= 1e-10);
            Ok(())
        })
        .unwrap();
}

#[test]
fn gaussian2_add_remove_restores_the_fit() {
    let pts = proptest::collection::vec(proptest::array::uniform2(-5.0f64..5.0), 2..60);
    runner(256)
        .run(
            &(pts, proptest::array::uniform2(-50.0f64..50.0)),
            |(xs, extra)| {
                let mut s = Gaussian2Stats::new();
                for x in &xs {
                    s.add(x).unwrap();
                }
                let before = s.fit().unwrap();
                s.add(&extra).unwrap();
                s.remove(&extra).unwrap();
                let after = s.fit().unwrap();
                for i in 0..2 {
                    prop_assert!((before.mean()[i] - after.mean()[i]).abs() <= TOL * 10.0);
                    for j in 0..2 {
                        prop_assert!(
                            (before.cov()[i][j] - after.cov()[i][j]).abs() <= TOL * 10.0,
                            "cov {} vs {}",
                            before.cov()[i][j],
                            after.cov()[i][j]
                        );
                    }
                }
                // Against the two-pass covariance.
                let n = xs.len() as f64;
                let m = [
                    xs.iter().map(|p| p[0]).sum::<f64>() / n,
                    xs.iter().map(|p| p[1]).sum::<f64>() / n,
                ];
                let cxy = xs
                    .iter()
                    .map(|p| (p[0] - m[0]) * (p[1] - m[1]))
                    .sum::<f64>()
                    / n;
                prop_assert!((before.cov()[0][1] - cxy).abs() <= 1e-10);
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn weibull_and_spherical_add_remove_restore_the_fit() {
    runner(128)
        .run(
            &(
                positives(2..40),
                0.01f64..5.0,
                proptest::array::uniform3(-1.0f64..1.0),
            ),
            |(xs, extra, v)| {
                let mut s = WeibullStats::new();
                for x in &xs {
                    s.add(x).unwrap();
                }
                let before = s.fit().unwrap();
                s.add(&extra).unwrap();
                s.remove(&extra).unwrap();
                let after = s.fit().unwrap();
                prop_assert!(rel(before.shape(), after.shape()) <= TOL);
                prop_assert!(rel(before.scale(), after.scale()) <= TOL);
                let batch = Weibull::fit(&xs).unwrap();
                prop_assert!(rel(batch.shape(), before.shape()) <= TOL);
                prop_assert!(rel(batch.scale(), before.scale()) <= TOL);

                let vs: Vec<DVec3> = xs
                    .chunks(3)
                    .filter(|c| c.len() == 3)
                    .map(|c| DVec3::new(c[0] - 1.0, c[1] - 2.0, c[2]))
                    .collect();
                prop_assume!(vs.len() >= 2);
                let mut s = Spherical3Stats::new();
                for x in &vs {
                    s.add(x).unwrap();
                }
                let before = s.fit().unwrap();
                let e = DVec3::from_array(v);
                s.add(&e).unwrap();
                s.remove(&e).unwrap();
                let after = s.fit().unwrap();
                prop_assert!(rel(before.radial.shape(), after.radial.shape()) <= TOL);
                prop_assert!(rel(before.polar.kappa(), after.polar.kappa()) <= 1e-11);
                prop_assert!(rel(before.azimuth.kappa(), after.azimuth.kappa()) <= 1e-11);
                let batch = Spherical3::fit(&vs).unwrap();
                prop_assert!(rel(batch.radial.scale(), before.radial.scale()) <= TOL);
                prop_assert!(rel(batch.radial.shape(), before.radial.shape()) <= TOL);
                for (a, b) in [(batch.polar, before.polar), (batch.azimuth, before.azimuth)] {
                    prop_assert!(rel(a.kappa(), b.kappa()) <= TOL);
                    prop_assert!(angle_diff(a.mu(), b.mu()).abs() <= TOL);
                }
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn categorical_counts_are_exact() {
    runner(256)
        .run(
            &(
                proptest::collection::vec(0usize..6, 0..80),
                0usize..6,
                0.0f64..2.0,
            ),
            |(xs, extra, alpha)| {
                let mut s = CategoricalStats::new(6, alpha).unwrap();
                let mut t = TransitionTable::new(6, alpha, true).unwrap();
                for x in &xs {
                    s.add(x).unwrap();
                }
                for w in xs.windows(2) {
                    t.add(w[0], w[1]).unwrap();
                }
                let (sc, tc) = (s.clone(), t.clone());
                s.add(&extra).unwrap();
                s.remove(&extra).unwrap();
                t.add(extra, 0).unwrap();
                t.remove(extra, 0).unwrap();
                prop_assert_eq!(&s, &sc);
                prop_assert_eq!(&t, &tc);
                // O(1) ln_prob equals the fitted distribution.
                if alpha > 0.0 || !xs.is_empty() {
                    let d = s.fit().unwrap();
                    for k in 0..6 {
                        prop_assert!(
                            (d.ln_prob(k) - s.ln_prob(k)).abs() <= 1e-12
                                || (d.ln_prob(k) == s.ln_prob(k))
                        );
                    }
                }
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn degenerate_input_gets_errors_or_finite_fallbacks() {
    // Empty.
    assert_eq!(VonMises::fit(&[]), Err(DistError::Empty));
    assert_eq!(Weibull::fit(&[]), Err(DistError::Empty));
    assert_eq!(LogNormal::fit(&[]), Err(DistError::Empty));
    assert_eq!(Gaussian2::fit(&[]), Err(DistError::Empty));
    assert_eq!(Spherical3::fit(&[]), Err(DistError::Empty));
    assert_eq!(VonMisesProduct::<4>::fit(&[]), Err(DistError::Empty));
    // Non-finite values are named by index.
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let data = [0.1, 0.2, bad];
        assert!(matches!(
            VonMises::fit(&data),
            Err(DistError::NonFinite { index: 2, .. })
        ));
        assert!(matches!(
            Weibull::fit(&data),
            Err(DistError::NonFinite { index: 2, .. })
        ));
        assert!(matches!(
            LogNormal::fit(&data),
            Err(DistError::NonFinite { index: 2, .. })
        ));
        assert!(matches!(
            Gaussian2::fit(&[[0.0, 0.0], [bad, 1.0]]),
            Err(DistError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            Spherical3::fit(&[DVec3::X, DVec3::new(0.0, bad, 0.0)]),
            Err(DistError::NonFinite { index: 1, .. })
        ));
    }
    // Out of support.
    assert!(matches!(
        Weibull::fit(&[1.0, -0.5]),
        Err(DistError::OutOfSupport { index: 1, .. })
    ));
    assert!(matches!(
        LogNormal::fit(&[1.0, 0.0]),
        Err(DistError::OutOfSupport { index: 1, .. })
    ));
    // One sample and all-equal samples: finite fallbacks, finite densities.
    for data in [vec![0.7], vec![0.7; 20]] {
        let v = VonMises::fit(&data).unwrap();
        assert_eq!(v.kappa(), VonMises::MAX_KAPPA);
        assert!(v.ln_pdf(0.7).is_finite() && v.ln_pdf(-2.0).is_finite());
        let w = Weibull::fit(&data).unwrap();
        assert_eq!(w.shape(), Weibull::MAX_SHAPE);
        assert!((w.scale() - 0.7).abs() < 1e-3 && w.ln_pdf(0.7).is_finite());
        let l = LogNormal::fit(&data).unwrap();
        assert_eq!(l.sigma(), LogNormal::MIN_SIGMA);
        assert!(l.ln_pdf(0.7).is_finite() && l.ln_pdf(0.8).is_finite());
        let pts: Vec<[f64; 2]> = data.iter().map(|&x| [x, 2.0 * x]).collect();
        let g = Gaussian2::fit(&pts).unwrap();
        assert!(g.ln_pdf([0.7, 1.4]).is_finite() && g.ln_pdf([0.0, 0.0]).is_finite());
    }
    // Collinear points: the ridge keeps the covariance positive definite.
    let line: Vec<[f64; 2]> = (0..10).map(|i| [i as f64, 3.0 * i as f64]).collect();
    assert!(
        Gaussian2::fit(&line)
            .unwrap()
            .ln_pdf([1.0, 0.0])
            .is_finite()
    );
    // Zero vectors (a hand that did not move) are finite under psi_3v.
    let s = Spherical3::fit(&[DVec3::ZERO, DVec3::ZERO, DVec3::new(0.01, 0.0, 0.0)]).unwrap();
    assert!(s.ln_pdf(DVec3::ZERO).is_finite());
    // Non-finite points score -inf, never NaN.
    let v = VonMises::new(0.0, 1.0).unwrap();
    assert_eq!(v.ln_pdf(f64::NAN), f64::NEG_INFINITY);
    assert_eq!(
        Weibull::new(2.0, 1.0).unwrap().ln_pdf(f64::NAN),
        f64::NEG_INFINITY
    );
    // Bad parameters.
    assert!(VonMises::new(0.0, -1.0).is_err());
    assert!(VonMises::new(f64::NAN, 1.0).is_err());
    assert!(Weibull::new(0.0, 1.0).is_err());
    assert!(LogNormal::new(0.0, 0.0).is_err());
    assert_eq!(
        Gaussian2::new([0.0; 2], [[1.0, 2.0], [2.0, 1.0]]),
        Err(DistError::NotPositiveDefinite)
    );
    assert!(Categorical::new(&[]).is_err() && Categorical::new(&[0.0, 0.0]).is_err());
    assert!(Categorical::new(&[1.0, f64::NAN]).is_err());
    // Removing what was never added.
    assert_eq!(
        VonMisesStats::new().remove(&0.1),
        Err(DistError::NotPresent)
    );
    assert_eq!(WeibullStats::new().remove(&0.1), Err(DistError::NotPresent));
    assert_eq!(
        LogNormalStats::new().remove(&0.1),
        Err(DistError::NotPresent)
    );
    assert_eq!(
        Gaussian2Stats::new().remove(&[0.1, 0.0]),
        Err(DistError::NotPresent)
    );
    let mut c = CategoricalStats::new(3, 1.0).unwrap();
    assert_eq!(c.remove(&1), Err(DistError::NotPresent));
    assert_eq!(
        c.add(&3),
        Err(DistError::CategoryOutOfRange { index: 3, len: 3 })
    );
    let mut t = TransitionTable::new(3, 0.0, false).unwrap();
    assert!(t.add(1, 1).is_err());
    assert_eq!(t.ln_prob(0, 1), -(2f64.ln()));
    // A failed add leaves nothing half-written.
    let mut s = Spherical3Stats::new();
    assert!(s.add(&DVec3::new(f64::NAN, 0.0, 0.0)).is_err());
    assert_eq!(s.count(), 0);
}

#[test]
fn kappa_stays_finite_up_to_the_cap() {
    for k in [1e3, 1e4, 5e4, VonMises::MAX_KAPPA] {
        let d = VonMises::new(0.0, k).unwrap();
        assert!(
            d.ln_pdf(0.0).is_finite() && d.ln_pdf(PI).is_finite(),
            "kappa {k}"
        );
        // Peak height of a concentrated von Mises: sqrt(kappa / 2 pi) to O(1/kappa).
        let peak = d.ln_pdf(0.0).exp();
        assert!(rel(peak, (k / (2.0 * PI)).sqrt()) < 1.0 / k);
    }
    // A fit on tightly clustered data recovers a kappa of order 1e4.
    let xs: Vec<f64> = (0..400).map(|i| 0.01 * ((i as f64) * 0.7).sin()).collect();
    let f = VonMises::fit(&xs).unwrap();
    assert!(
        f.kappa() > 1e4 && f.kappa() < VonMises::MAX_KAPPA,
        "{}",
        f.kappa()
    );
}

#[test]
fn serde_round_trips_exactly() {
    let v = VonMises::new(0.3, 12.5).unwrap();
    let w = Weibull::new(1.7, 0.2).unwrap();
    let l = LogNormal::new(1.1, 0.4).unwrap();
    let g = Gaussian2::new([0.1, -0.2], [[0.5, 0.1], [0.1, 0.3]]).unwrap();
    let p = VonMisesProduct::new([v, v, VonMises::uniform(), v]);
    let s = Spherical3 {
        radial: w,
        polar: v,
        azimuth: v,
    };
    let c = Categorical::new(&[1.0, 2.0, 3.0]).unwrap();
    macro_rules! round_trip {
        ($x:expr, $t:ty) => {{
            let text = serde_json::to_string(&$x).unwrap();
            let back: $t = serde_json::from_str(&text).unwrap();
            assert_eq!(back, $x, "{text}");
        }};
    }
    round_trip!(v, VonMises);
    round_trip!(w, Weibull);
    round_trip!(l, LogNormal);
    round_trip!(g, Gaussian2);
    round_trip!(p, VonMisesProduct<4>);
    round_trip!(s, Spherical3);
    round_trip!(c, Categorical);
    // Invalid parameters in a file are refused, not smuggled in.
    assert!(serde_json::from_str::<VonMises>(r#"{"mu":0.0,"kappa":-1.0}"#).is_err());
    assert!(serde_json::from_str::<Weibull>(r#"{"shape":0.0,"scale":1.0}"#).is_err());
    assert!(serde_json::from_str::<VonMisesProduct<4>>(r#"[{"mu":0.0,"kappa":1.0}]"#).is_err());
    assert!(serde_json::from_str::<Gaussian2>(r#"{"mean":[0,0],"cov":[[1,2],[2,1]]}"#).is_err());
}

/// One step of a random walk over a multiset: add a value, or remove the
/// held value at a position (modulo the count).
#[derive(Debug, Clone)]
enum Op {
    Add(f64),
    Remove(usize),
}

/// `fit_from` (the warm start, and for the Weibull the anchored moments)
/// against a cold `fit` after every change of a long random walk: the
/// sampler's refits must be the maximum-likelihood fits.
#[test]
fn warm_fits_equal_cold_fits() {
    let ops = proptest::collection::vec(
        prop_oneof![
            3 => (0.0f64..1.0).prop_map(Op::Add),
            2 => (0usize..1000).prop_map(Op::Remove),
        ],
        1..300,
    );
    runner(64)
        .run(
            &(
                0.4f64..25.0,
                0.05f64..3.0,
                positives(3..60),
                ops,
                0.0f64..0.1,
            ),
            |(shape, scale, seed_xs, ops, zero_rate)| {
                // Values from a Weibull of the given shape (by inversion of
                // the uniforms), some of them exact zeros.
                let draw = |u: f64| {
                    if u < zero_rate {
                        0.0
                    } else {
                        scale * (-(1.0 - u).ln()).powf(1.0 / shape)
                    }
                };
                let mut held: Vec<f64> = seed_xs.iter().map(|x| draw(x / 5.0)).collect();
                let mut w = WeibullStats::new();
                let mut sph = Spherical3Stats::new();
                let mut vm = VonMisesStats::new();
                let vec_of = |x: f64| DVec3::new(x, 0.3 * x + 0.1, 1.0 - x);
                for &x in &held {
                    w.add(&x).unwrap();
                    sph.add(&vec_of(x)).unwrap();
                    vm.add(&x).unwrap();
                }
                let mut wm = w.fit().unwrap();
                let mut sm = sph.fit().unwrap();
                let mut vmm = vm.fit().unwrap();
                for op in ops {
                    match op {
                        Op::Add(u) => {
                            let x = draw(u);
                            held.push(x);
                            w.add(&x).unwrap();
                            sph.add(&vec_of(x)).unwrap();
                            vm.add(&x).unwrap();
                        }
                        Op::Remove(i) => {
                            if held.len() <= 2 {
                                continue;
                            }
                            let x = held.swap_remove(i % held.len());
                            w.remove(&x).unwrap();
                            sph.remove(&vec_of(x)).unwrap();
                            vm.remove(&x).unwrap();
                        }
                    }
                    wm = w.fit_from(&wm).unwrap();
                    let cold = w.fit().unwrap();
                    prop_assert!(
                        rel(wm.shape(), cold.shape()) <= 1e-10
                            && rel(wm.scale(), cold.scale()) <= 1e-10,
                        "weibull warm {wm:?} cold {cold:?}"
                    );
                    sm = sph.fit_from(&sm).unwrap();
                    let cold = sph.fit().unwrap();
                    prop_assert!(rel(sm.radial.shape(), cold.radial.shape()) <= 1e-10);
                    prop_assert!(rel(sm.polar.kappa(), cold.polar.kappa()) <= 1e-10);
                    vmm = vm.fit_from(&vmm).unwrap();
                    let cold = vm.fit().unwrap();
                    prop_assert!(
                        rel(vmm.kappa(), cold.kappa()) <= 1e-10,
                        "vm warm {} cold {} rbar {}",
                        vmm.kappa(),
                        cold.kappa(),
                        vm.mean_resultant_length()
                    );
                    // The density's normaliser, carried over from the solve,
                    // equals the one computed afresh (to the rounding of
                    // ln I0(kappa), which is about kappa itself).
                    let fresh = VonMises::new(vmm.mu(), vmm.kappa()).unwrap();
                    let x = vmm.mu() + 0.01;
                    prop_assert!(
                        (vmm.ln_pdf(x) - fresh.ln_pdf(x)).abs() <= 1e-13 * vmm.kappa().max(10.0),
                        "kappa {}: {} vs {}",
                        vmm.kappa(),
                        vmm.ln_pdf(x),
                        fresh.ln_pdf(x)
                    );
                }
                Ok(())
            },
        )
        .unwrap();
}

/// The prepared forms (`UnitAngle`, `SphericalPoint`, logs) score and count
/// like the plain values.
#[test]
fn prepared_observations_score_and_count_like_plain_ones() {
    runner(256)
        .run(
            &(
                -PI..PI,
                0.0f64..300.0,
                -10.0f64..10.0,
                proptest::array::uniform3(-2.0f64..2.0),
                (0.3f64..30.0, 0.01f64..3.0),
                (-3.0f64..3.0, 0.05f64..2.0, 0.001f64..50.0),
            ),
            |(mu, kappa, x, v, (shape, scale), (m, sigma, y))| {
                let vm = VonMises::new(mu, kappa).unwrap();
                let u = sag_dist::UnitAngle::new(x);
                let tol = 1e-12 * (1.0 + kappa);
                prop_assert!((vm.ln_pdf_unit(&u) - vm.ln_pdf(x)).abs() <= tol);
                let v = DVec3::from_array(v);
                let s = Spherical3 {
                    radial: Weibull::new(shape, scale).unwrap(),
                    polar: vm,
                    azimuth: VonMises::new(-mu, kappa * 0.5).unwrap(),
                };
                let p = sag_dist::SphericalPoint::new(v);
                let plain = s.ln_pdf(v);
                let (r, t, ph) = sag_dist::to_spherical(v);
                let by_parts = s.radial.ln_pdf(r) + s.polar.ln_pdf(t) + s.azimuth.ln_pdf(ph);
                prop_assert!((s.ln_pdf_point(&p) - plain).abs() <= tol * (1.0 + plain.abs()));
                prop_assert!((plain - by_parts).abs() <= tol * (1.0 + plain.abs()));
                let ln = LogNormal::new(m, sigma).unwrap();
                prop_assert!((ln.ln_pdf_log(y.ln()) - ln.ln_pdf(y)).abs() <= 1e-12);
                // Counting: prepared adds, plain removes restore the sums:
                // what is left fits exactly as if only it had been added.
                let w = v * 0.5 + DVec3::new(0.1, -0.2, 0.3);
                let w2 = w * 1.5 + DVec3::new(-0.05, 0.0, 0.1);
                let mut st = Spherical3Stats::new();
                st.add_point(&p).unwrap();
                st.add(&w).unwrap();
                st.add(&w2).unwrap();
                st.remove(&v).unwrap();
                prop_assert_eq!(st.count(), 2);
                let mut only = Spherical3Stats::new();
                only.add(&w).unwrap();
                only.add(&w2).unwrap();
                let (a, b) = (st.fit().unwrap(), only.fit().unwrap());
                prop_assert!(rel(a.radial.shape(), b.radial.shape()) <= 1e-9);
                prop_assert!(rel(a.radial.scale(), b.radial.scale()) <= 1e-9);
                for (fa, fb) in [(a.polar, b.polar), (a.azimuth, b.azimuth)] {
                    prop_assert!(angle_diff(fa.mu(), fb.mu()).abs() <= 1e-9);
                    prop_assert!(rel(fa.kappa(), fb.kappa()) <= 1e-9);
                }
                let mut vs = VonMisesStats::new();
                vs.add_unit(&u).unwrap();
                vs.add(&(x + 0.3)).unwrap();
                vs.add(&(x - 0.7)).unwrap();
                vs.remove(&x).unwrap();
                prop_assert_eq!(vs.count(), 2);
                let (a, b) = (
                    vs.fit().unwrap(),
                    VonMises::fit(&[x + 0.3, x - 0.7]).unwrap(),
                );
                prop_assert!(angle_diff(a.mu(), b.mu()).abs() <= 1e-9);
                prop_assert!(rel(a.kappa(), b.kappa()) <= 1e-9);
                Ok(())
            },
        )
        .unwrap();
}
