//! `sag_kinematics::way` and `area`: a way (an area) the certification
//! calls clear is clear everywhere (to what a smooth distance can dip
//! within the resolution), and one clear by a margin the budget can
//! resolve is called clear.
//! Against distances with a known Lipschitz constant: sinusoids.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::convert::Infallible;

use proptest::prelude::*;
use sag_kinematics::area::Area;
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

/// `c + A sin(w_s s + p) + B sin(w_u u + q)` per pair: along `s` it moves
/// at most `A w_s` per unit, along `u` at most `B w_u`.
type Ripple = (f64, Wave, Wave);

fn at2(ripples: &[Ripple], s: f64, u: f64) -> Vec<f64> {
    ripples
        .iter()
        .map(|(c, (_, a, ws, p), (_, b, wu, q))| {
            c + a * (ws * s + p).sin() + b * (wu * u + q).sin()
        })
        .collect()
}

fn ripple() -> impl Strategy<Value = Ripple> {
    (0.0f64..0.2, wave(), wave())
}

proptest! {
    #![proptest_config(sag_testkit::config(256, 0x5741_5903))]

    /// Two ways at once (`Area`): an area called clear is clear at every
    /// point of a fine grid (to what a sinusoid can dip within the
    /// resolution), and one clear by a margin the budget resolves is
    /// called clear: with the halving balancing the two sides, a margin
    /// `m` is settled by rectangles moving `2 m`, of which the budget
    /// affords `B / 2` (two points a rectangle).
    #[test]
    fn an_area_called_clear_is_clear_and_a_clear_area_is_called_clear(
        ripples in prop::collection::vec(ripple(), 1..4),
    ) {
        let d00 = at2(&ripples, 0.0, 0.0);
        let floors: Vec<f64> = d00.iter().map(|d| d.min(0.05)).collect();
        let along_s: Vec<f64> = ripples.iter().map(|(_, (_, a, w, _), _)| (a * w).max(1e-9)).collect();
        let along_u: Vec<f64> = ripples.iter().map(|(_, _, (_, b, w, _))| (b * w).max(1e-9)).collect();
        let mut area = Area::per_pair(
            |s: f64, u: f64| -> Result<Vec<f64>, Infallible> { Ok(at2(&ripples, s, u)) },
            &floors,
            along_s.clone(),
            along_u.clone(),
        );
        let clear = area.clear().unwrap();
        let n = 300;
        let mut margin = f64::INFINITY;
        let mut worst_dip = 0.0_f64;
        for (k, (_, (_, a, ws, _), (_, b, wu, _))) in ripples.iter().enumerate() {
            // What pair k can dip between corners of a rectangle moving
            // the resolution (its curvature along each side).
            let (hs, hu) = (RESOLUTION / along_s[k], RESOLUTION / along_u[k]);
            let dip = (a * ws * ws * hs.min(1.0).powi(2) + b * wu * wu * hu.min(1.0).powi(2)) / 8.0;
            worst_dip = worst_dip.max(dip);
            for i in 0..=n {
                for j in 0..=n {
                    let d = at2(&ripples[k..=k], i as f64 / n as f64, j as f64 / n as f64)[0];
                    margin = margin.min(d - floors[k]);
                    if clear {
                        prop_assert!(d >= floors[k] - dip - 1e-9,
                            "called clear, but pair {k} dips {} below its floor at ({i}, {j}) (allowed {dip})",
                            floors[k] - d);
                    }
                }
            }
        }
        let (ss, su) = (
            along_s.iter().fold(0.0, |x: f64, y| x.max(*y)),
            along_u.iter().fold(0.0, |x: f64, y| x.max(*y)),
        );
        let b = POINT_BUDGET as f64;
        let resolvable = 2.0 * ((2.0 * ss * su / b).sqrt() + 2.0 * (ss + su) / b);
        if margin > resolvable + worst_dip + 1e-9 {
            prop_assert!(clear, "clear by {margin} (sweeps {ss}, {su}), called not clear");
        }
    }
}

/// A notch far below the floor, narrower than the rectangles around it,
/// found in either direction: the halving lands on it and refuses the
/// area (not for want of points).
#[test]
fn a_notch_between_the_corners_is_found_along_either_side() {
    let notch = |t: f64| 0.1 - 0.2 * (1.0 - (t - 0.5).abs() / 0.01).max(0.0);
    let floors = [0.05];
    for along_s in [true, false] {
        let mut area = Area::new(
            |s: f64, u: f64| -> Result<Vec<f64>, Infallible> {
                Ok(vec![notch(if along_s { s } else { u })])
            },
            &floors,
            if along_s { 20.0 } else { 0.0 },
            if along_s { 0.0 } else { 20.0 },
        );
        assert!(
            !area.clear().unwrap(),
            "the notch along {}",
            if along_s { "s" } else { "u" }
        );
        // Found, not given up on: the budget is not what refused it.
        assert!(!area.exhausted());
    }
}
