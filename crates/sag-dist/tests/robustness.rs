//! Every public entry point that takes data, on data from anywhere (empty,
//! NaN, infinities, huge and tiny values): a typed error or a valid model,
//! never a panic, never a NaN log density.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use proptest::prelude::*;
use sag_dist::{
    Categorical, CategoricalStats, Gaussian2, Gaussian2Stats, LogNormal, LogNormalStats,
    Spherical3, Spherical3Stats, SufficientStats, TransitionTable, VonMises, VonMisesProduct,
    VonMisesStats, Weibull, WeibullStats,
};

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -10.0f64..10.0,
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(1e-300), Just(f64::MIN_POSITIVE / 4.0)],
        2 => any::<f64>(),
    ]
}

fn data() -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(any_f64(), 0..40)
}

/// A log density at some points: never NaN.
fn no_nan(f: impl Fn(f64) -> f64) -> Result<(), TestCaseError> {
    for x in [
        -1.0,
        0.0,
        1e-12,
        0.5,
        1.0,
        3.0,
        1e9,
        f64::NAN,
        f64::INFINITY,
    ] {
        prop_assert!(!f(x).is_nan(), "NaN at {x}");
    }
    Ok(())
}

proptest! {
    #![proptest_config(sag_testkit::config(512, 20170605))]

    #[test]
    fn arbitrary_data_fits_or_is_refused(xs in data(), a in any_f64(), b in any_f64()) {
        if let Ok(d) = VonMises::fit(&xs) { no_nan(|x| d.ln_pdf(x))?; }
        if let Ok(d) = Weibull::fit(&xs) { no_nan(|x| d.ln_pdf(x))?; prop_assert!(!d.mean().is_nan()); }
        if let Ok(d) = LogNormal::fit(&xs) { no_nan(|x| d.ln_pdf(x))?; }
        let pairs: Vec<[f64; 2]> = xs.chunks(2).filter(|c| c.len() == 2).map(|c| [c[0], c[1]]).collect();
        if let Ok(d) = Gaussian2::fit(&pairs) { no_nan(|x| d.ln_pdf([x, -x]))?; }
        let vs: Vec<DVec3> = xs.chunks(3).filter(|c| c.len() == 3).map(|c| DVec3::new(c[0], c[1], c[2])).collect();
        if let Ok(d) = Spherical3::fit(&vs) { no_nan(|x| d.ln_pdf(DVec3::splat(x)))?; }
        let quads: Vec<[f64; 4]> = xs.chunks(4).filter(|c| c.len() == 4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        if let Ok(d) = VonMisesProduct::<4>::fit(&quads) { no_nan(|x| d.ln_pdf(&[x; 4]))?; }
        // Constructors refuse what is not a valid parameter.
        if let Ok(d) = VonMises::new(a, b) { prop_assert!(b >= 0.0 && b.is_finite()); no_nan(|x| d.ln_pdf(x))?; }
        if let Ok(d) = Weibull::new(a, b) { prop_assert!(a > 0.0 && b > 0.0); no_nan(|x| d.ln_pdf(x))?; }
        if let Ok(d) = LogNormal::new(a, b) { prop_assert!(b > 0.0); no_nan(|x| d.ln_pdf(x))?; }
        if let Ok(d) = Gaussian2::new([a, b], [[a.abs(), 0.0], [0.0, b.abs()]]) { no_nan(|x| d.ln_pdf([x, x]))?; }
        if let Ok(d) = Categorical::new(&xs) {
            prop_assert!((d.probs().iter().sum::<f64>() - 1.0).abs() < 1e-9);
            prop_assert!(!d.ln_prob(xs.len() + 3).is_nan());
        }
    }

    #[test]
    fn arbitrary_observations_leave_statistics_unchanged_when_refused(xs in data(), extra in any_f64()) {
        // Add what is accepted, then try the extra value: a refused add or
        // remove changes nothing.
        let mut vm = VonMisesStats::new();
        let mut wb = WeibullStats::new();
        let mut ln = LogNormalStats::new();
        for x in &xs {
            let _ = vm.add(x);
            let _ = wb.add(x);
            let _ = ln.add(x);
        }
        for (before, after) in [
            (vm.count(), { let _ = vm.add(&extra); let _ = vm.remove(&extra); vm.count() }),
            (wb.count(), { let _ = wb.add(&extra); let _ = wb.remove(&extra); wb.count() }),
            (ln.count(), { let _ = ln.add(&extra); let _ = ln.remove(&extra); ln.count() }),
        ] {
            prop_assert_eq!(before, after);
        }
        let _ = (vm.fit(), wb.fit(), ln.fit());
        let mut g = Gaussian2Stats::new();
        let _ = g.add(&[extra, 0.0]);
        let _ = g.remove(&[0.0, extra]);
        let mut s = Spherical3Stats::new();
        let _ = s.add(&DVec3::new(extra, 1.0, 0.0));
        let _ = s.fit();
    }

    #[test]
    fn arbitrary_counts_and_labels_are_refused_not_indexed(len in 0usize..6, alpha in any_f64(), from in 0usize..9, to in 0usize..9, self_ok in any::<bool>()) {
        if let Ok(mut t) = TransitionTable::new(len, alpha, self_ok) {
            let ok = from < len && to < len && (self_ok || from != to);
            prop_assert_eq!(t.add(from, to).is_ok(), ok);
            prop_assert_eq!(t.remove(from, to).is_ok(), ok);
            prop_assert!(!t.ln_prob(from, to).is_nan());
        }
        if let Ok(mut s) = CategoricalStats::new(len, alpha) {
            prop_assert_eq!(s.add(&from).is_ok(), from < len);
            prop_assert!(!s.ln_prob(to).is_nan());
        }
        let _ = Categorical::fit(&[from, to], len, alpha);
        let _ = Categorical::from_counts(&vec![3; len], alpha);
    }
}
