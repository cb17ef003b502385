//! `sag_kinematics::way`: a way the certification calls clear is clear
//! everywhere (to what a smooth distance can dip within the resolution),
//! and a way clear by a margin the budget can resolve is called clear.
//! Against distances with a known Lipschitz constant: sinusoids.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::convert::Infallible;

use proptest::prelude::*;
use sag_kinematics::way::{POINT_BUDGET, RESOLUTION, Way};

/// `c + A sin(w a + p)` per pair.
type Wave = (f64, f64, f64, f64);

fn at(waves: &[Wave], a: f64) -> Vec<f64> {
    waves
        .iter()
        .map(|(c, amp, w, p)| c + amp * (w * a + p).sin())
        .collect()
}

fn wave() -> impl Strategy<Value = Wave> {
    (
        0.0f64..0.2,
        0.0f64..0.1,
        0.0f64..20.0,
        0.0f64..std::f64::consts::TAU,
    )
}

proptest! {
    #![proptest_config(sag_testkit::config(512, 0x5741_5901))]

    #[test]
    fn a_way_called_clear_is_clear_and_a_clear_way_is_called_clear(
        waves in prop::collection::vec(wave(), 1..4),
    ) {
        let d0 = at(&waves, 0.0);
        let d1 = at(&waves, 1.0);
        let floors: Vec<f64> = d0.iter().map(|d| d.min(0.05)).collect();
        // The ends meet the floors (the caller's precondition).
        prop_assume!(d1.iter().zip(&floors).all(|(d, f)| d >= f));
        // The fastest any distance changes per unit of the way, and how
        // much a sinusoid can dip between two points a resolution apart.
        let lipschitz = waves.iter().map(|(_, amp, w, _)| amp * w).fold(1e-9, f64::max);
        let h = RESOLUTION / lipschitz;
        let dip = waves.iter().map(|(_, amp, w, _)| amp * w * w).fold(0.0, f64::max) * h * h / 8.0;
        let mut way = Way::new(|a: f64| -> Result<Vec<f64>, Infallible> { Ok(at(&waves, a)) }, &floors, lipschitz);
        let clear = way.clear_between(0.0, &d0, 1.0, &d1).unwrap();
        // The lowest margin over the way, finely.
        let margin = (0..=20_000)
            .map(|k| {
                let d = at(&waves, k as f64 / 20_000.0);
                d.iter().zip(&floors).map(|(x, f)| x - f).fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min);
        if clear {
            prop_assert!(margin >= -dip - 1e-9, "called clear, but a pair dips {} below its floor (allowed {dip})", -margin);
        }
        // Clear by more than the budget's stretches need (a stretch of
        // 1 / 128 of the way is certified at a margin of L / 256).
        if margin > lipschitz * 2.0 / POINT_BUDGET as f64 + 1e-9 {
            prop_assert!(clear, "clear by {margin} (Lipschitz {lipschitz}), called not clear");
        }
    }
}

proptest! {
    #![proptest_config(sag_testkit::config(512, 0x5741_5902))]

    /// With each pair's own sweep (`Way::per_pair`): sound for every pair
    /// at its own resolution, and a slow pair beside a fast one does not
    /// need the fast one's points.
    #[test]
    fn each_pair_judged_by_its_own_sweep_is_sound(
        waves in prop::collection::vec(wave(), 1..4),
    ) {
        let d0 = at(&waves, 0.0);
        let d1 = at(&waves, 1.0);
        let floors: Vec<f64> = d0.iter().map(|d| d.min(0.05)).collect();
        prop_assume!(d1.iter().zip(&floors).all(|(d, f)| d >= f));
        let sweeps: Vec<f64> = waves.iter().map(|(_, amp, w, _)| (amp * w).max(1e-9)).collect();
        let mut way = Way::per_pair(|a: f64| -> Result<Vec<f64>, Infallible> { Ok(at(&waves, a)) }, &floors, sweeps.clone());
        let clear = way.clear_between(0.0, &d0, 1.0, &d1).unwrap();
        if clear {
            for (i, (_, amp, w, _)) in waves.iter().enumerate() {
                let h = RESOLUTION / sweeps[i];
                let dip = amp * w * w * h * h / 8.0;
                let low = (0..=20_000)
                    .map(|k| at(&waves, k as f64 / 20_000.0)[i] - floors[i])
                    .fold(f64::INFINITY, f64::min);
                prop_assert!(low >= -dip - 1e-9, "pair {i} called clear, but dips {} below its floor (allowed {dip})", -low);
            }
        }
    }
}

/// A pair that does not move (sweep 0) settles at once; with the fast
/// pair's sweep for both, the same way takes more points.
#[test]
fn a_slow_pair_costs_no_points_of_a_fast_one() {
    let floors = [0.05, 0.05];
    // Pair 0 is still, 2 cm above its floor; pair 1 stays 10 cm above
    // its floor while its points move 0.5 m.
    let dists = |a: f64| vec![0.07, 0.15 + 0.001 * a];
    let count = |sweeps: Vec<f64>| {
        let mut points = 0;
        let mut way = Way::per_pair(
            |a: f64| -> Result<Vec<f64>, Infallible> {
                points += 1;
                Ok(dists(a))
            },
            &floors,
            sweeps,
        );
        assert!(
            way.clear_between(0.0, &dists(0.0), 1.0, &dists(1.0))
                .unwrap()
        );
        points
    };
    let own = count(vec![0.0, 0.5]);
    let shared = count(vec![0.5, 0.5]);
    assert!(own < shared, "own sweeps {own} points, shared {shared}");
}
