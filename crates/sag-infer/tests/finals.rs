//! The final state of a new robot action drawn given where the arm is
//! ([`sag_infer::draw_finals_from`]): each angle against the distribution
//! it must follow, the product of the action's final-angle and
//! angle-change von Mises (a von Mises again); the hand, resampled among
//! draws of the final-hand term by its change, against where the arm is.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::DVec3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_aog::{ActionModel, LimbModel, Motion};
use sag_dist::{LogNormal, Spherical3, VonMises, VonMisesProduct, Weibull, bessel::bessel_ratio};
use sag_infer::draw_finals_from;
use sag_skeleton::grounding::{AgentFrame, BaseFrame, FacingSource};

fn product(mu: [f64; 4], kappa: f64) -> VonMisesProduct<4> {
    VonMisesProduct::new(mu.map(|m| VonMises::new(m, kappa).unwrap()))
}

fn hand_term(kappa: f64) -> Spherical3 {
    Spherical3 {
        radial: Weibull::new(2.0, 0.3).unwrap(),
        polar: VonMises::new(1.2, kappa).unwrap(),
        azimuth: VonMises::new(0.5, kappa).unwrap(),
    }
}

/// One limb with final angles `final_mu` (concentration `kf`) and angle
/// changes `change_mu` (concentration `kc`); both limbs alike.
fn action(final_mu: [f64; 4], kf: f64, change_mu: [f64; 4], kc: f64) -> ActionModel {
    let limb = LimbModel {
        angle_change: product(change_mu, kc),
        final_angles: product(final_mu, kf),
        hand_move: hand_term(2.0),
        final_hand: hand_term(1.0),
    };
    ActionModel {
        limbs: [limb, limb],
        duration: LogNormal::new(2.8, 0.5).unwrap(),
        count: 10,
        motion: [Motion::Moving, Motion::Moving],
    }
}

fn start(angles: [f64; 4]) -> AgentFrame {
    AgentFrame {
        angles: [angles, angles],
        hands: [DVec3::new(0.3, 0.2, 0.4), DVec3::new(0.3, -0.2, 0.4)],
        base: BaseFrame {
            origin: DVec3::ZERO,
            yaw: 0.0,
        },
        facing: FacingSource::Robot,
    }
}

/// The draws' mean of cos and sin of `x - mu`, over `n` calls.
fn moments(
    a: &ActionModel,
    from: &AgentFrame,
    proposals: usize,
    n: usize,
    seed: u64,
) -> Vec<[(f64, f64); 4]> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let [(left, _), _] = draw_finals_from(a, from, proposals, &mut rng).unwrap();
            std::array::from_fn(|k| (left[k].cos(), left[k].sin()))
        })
        .collect()
}

/// The product `vM(x; mf, kf) vM(x - s; mc, kc)` is `vM(x; mu, r)` with
/// `r e^{i mu} = kf e^{i mf} + kc e^{i (s + mc)}`.
fn target(mf: f64, kf: f64, s: f64, mc: f64, kc: f64) -> (f64, f64) {
    let x = kf * mf.cos() + kc * (s + mc).cos();
    let y = kf * mf.sin() + kc * (s + mc).sin();
    (y.atan2(x), x.hypot(y))
}

proptest! {
    #![proptest_config(sag_testkit::config(32, 0x6669_6e61))]

    /// The kept angles' first trigonometric moment, `E[e^{i(x - mu)}] =
    /// A(r)` for the product von Mises, is met within five standard errors
    /// of 3000 draws (each statistic's variance is at most 1/2 / 3000; a
    /// false alarm has probability below 1e-6 per statistic, so below
    /// 3e-4 over the 32 cases' 8 statistics each). Drawn from the final
    /// terms alone, or with the change's shift turned round, the moment is
    /// another's, which the cases with the change away from the final
    /// term's mean tell apart.
    #[test]
    fn the_kept_angles_follow_the_product_of_final_and_change_terms(
        mf in proptest::array::uniform4(-3.0f64..3.0),
        mc in proptest::array::uniform4(-1.5f64..1.5),
        s in proptest::array::uniform4(-3.0f64..3.0),
        kf in 0.5f64..30.0,
        kc in 0.5f64..30.0,
        seed in 0u64..1000,
    ) {
        let a = action(mf, kf, mc, kc);
        let from = start(s);
        let n = 3000;
        let draws = moments(&a, &from, 4, n, seed);
        let bound = 5.0 * (0.5 / n as f64).sqrt();
        for k in 0..4 {
            let (mu, r) = target(mf[k], kf, s[k], mc[k], kc);
            let (c, sn) = draws.iter().fold((0.0, 0.0), |acc, d| {
                let (cos, sin) = d[k];
                // cos and sin of x - mu.
                (acc.0 + cos * mu.cos() + sin * mu.sin(), acc.1 + sin * mu.cos() - cos * mu.sin())
            });
            let (c, sn) = (c / n as f64, sn / n as f64);
            let want = bessel_ratio(r);
            prop_assert!((c - want).abs() < bound, "joint {k}: E cos {c:.4}, product's {want:.4} (mu {mu:.3}, r {r:.3})");
            prop_assert!(sn.abs() < bound, "joint {k}: E sin {sn:.4}, product's 0 (mu {mu:.3}, r {r:.3})");
        }
    }
}

/// A static action (changes concentrated at zero) keeps the arm's angles
/// where they are, whatever its final terms' spread.
#[test]
fn a_static_action_begun_here_keeps_its_angles_here() {
    let here = [0.3, 0.9, 0.2, 0.8];
    let a = action([0.0, 0.5, 0.0, 1.0], 1.0, [0.0; 4], 100.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let worst: f64 = (0..500)
        .map(|_| {
            let [(l, _), _] = draw_finals_from(&a, &start(here), 16, &mut rng).unwrap();
            (0..4)
                .map(|k| sag_dist::angle_diff(l[k], here[k]).abs())
                .fold(0.0, f64::max)
        })
        .sum::<f64>()
        / 500.0;
    // kappa 101 at the start: the largest of four |x - here| is about
    // 0.15 rad on average; the final terms alone (kappa 1) put it past 1.
    assert!(worst < 0.25, "mean largest angle change {worst}");
}

/// The hand is resampled by its change: with a hand-movement term that
/// keeps it within centimetres, the kept hand is much nearer where it is
/// than a draw of the broad final-hand term, and nearer the more proposals.
#[test]
fn the_kept_hand_is_drawn_towards_where_the_hand_is() {
    let mut a = action([0.0; 4], 1.0, [0.0; 4], 1.0);
    for limb in &mut a.limbs {
        limb.hand_move.radial = Weibull::new(2.0, 0.03).unwrap();
        limb.final_hand = Spherical3 {
            radial: Weibull::new(3.0, 0.6).unwrap(),
            polar: VonMises::new(1.5, 0.5).unwrap(),
            azimuth: VonMises::new(0.0, 0.5).unwrap(),
        };
    }
    let from = start([0.0; 4]);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut mean = |proposals: usize| {
        (0..1000)
            .map(|_| {
                let [(_, h), _] = draw_finals_from(&a, &from, proposals, &mut rng).unwrap();
                (h - from.hands[0]).length()
            })
            .sum::<f64>()
            / 1000.0
    };
    let (one, sixteen, many) = (mean(1), mean(16), mean(256));
    assert!(
        sixteen < 0.6 * one,
        "1 proposal {one:.3} m, 16 {sixteen:.3} m"
    );
    assert!(
        many < sixteen,
        "16 proposals {sixteen:.3} m, 256 {many:.3} m"
    );
}

#[test]
fn a_non_finite_start_is_refused() {
    let a = action([0.0; 4], 1.0, [0.0; 4], 1.0);
    let mut bad = start([0.0; 4]);
    bad.angles[1][2] = f64::NAN;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    assert!(draw_finals_from(&a, &bad, 4, &mut rng).is_err());
}
