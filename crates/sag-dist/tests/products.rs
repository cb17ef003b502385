//! [`VonMises::times_shifted`]: the normalised product of two von Mises
//! densities, one shifted, is the von Mises it returns. Checked exactly: the
//! log ratio of the product to the returned density is the same at every
//! angle (it is the log of the normalising constant), to rounding.
#![allow(clippy::unwrap_used)]

use proptest::prelude::*;
use sag_dist::VonMises;

proptest! {
    #![proptest_config(sag_testkit::config(256, 0x766d_7072))]

    #[test]
    fn the_product_of_a_density_and_a_shifted_one_is_the_von_mises_returned(
        m1 in -4.0f64..4.0,
        k1 in 0.0f64..300.0,
        m2 in -4.0f64..4.0,
        k2 in 0.0f64..300.0,
        shift in -7.0f64..7.0,
    ) {
        let a = VonMises::new(m1, k1).unwrap();
        let b = VonMises::new(m2, k2).unwrap();
        let p = a.times_shifted(&b, shift).unwrap();
        let ratio = |x: f64| a.ln_pdf(x) + b.ln_pdf(x - shift) - p.ln_pdf(x);
        let r0 = ratio(0.0);
        for i in 1..32 {
            let x = -3.1 + 6.2 * f64::from(i) / 32.0;
            let r = ratio(x);
            // The terms are of size k1 + k2; rounding is relative to that.
            prop_assert!((r - r0).abs() < 1e-9 * (1.0 + k1 + k2), "at {x}: {r} against {r0}");
        }
    }
}

#[test]
fn a_non_finite_shift_is_refused() {
    let a = VonMises::new(0.0, 1.0).unwrap();
    assert!(a.times_shifted(&a, f64::NAN).is_err());
    assert!(a.times_shifted(&a, f64::INFINITY).is_err());
}
