//! Every SBU recording in `fixtures/sbu` (Yun et al. 2012): reads, is
//! plausible, cleans, grounds, and shows the interactions it is labelled with.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::datasets::sbu;
use sag_skeleton::grounding::{GroundingConfig, ground};
use sag_skeleton::{Joint, Sequence};

fn all() -> Vec<Sequence> {
    sbu::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sbu")).unwrap()
}

fn p90(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) * 9 / 10]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn bones_are_plausible_and_constant() {
    let seqs = all();
    assert_eq!(seqs.len(), 28);
    assert_eq!(
        seqs.iter()
            .filter(|s| s.meta.category == "shake-hands")
            .count(),
        9
    );
    assert_eq!(
        seqs.iter()
            .filter(|s| s.meta.category == "hand-over")
            .count(),
        19
    );
    // (bone, corpus median range from the dataset README: upper arm about
    // 290 mm, shoulder width about 300 mm; per-recording range).
    let bones = [
        (
            "upper arm",
            [
                (Joint::ShoulderLeft, Joint::ElbowLeft),
                (Joint::ShoulderRight, Joint::ElbowRight),
            ],
            (0.26, 0.34),
        ),
        (
            "forearm",
            [
                (Joint::ElbowLeft, Joint::HandLeft),
                (Joint::ElbowRight, Joint::HandRight),
            ],
            (0.24, 0.34),
        ),
        (
            "shoulders",
            [
                (Joint::ShoulderLeft, Joint::ShoulderRight),
                (Joint::ShoulderLeft, Joint::ShoulderRight),
            ],
            (0.26, 0.34),
        ),
    ];
    for (name, pairs, (lo, hi)) in bones {
        let mut medians = Vec::new();
        let mut spreads = Vec::new();
        for s in &seqs {
            for frames in [&s.agent1, &s.agent2] {
                for (a, b) in pairs {
                    let mut lens: Vec<f64> = frames
                        .iter()
                        .map(|f| (f.get(a).unwrap() - f.get(b).unwrap()).length())
                        .collect();
                    lens.sort_by(f64::total_cmp);
                    let q = |p: f64| lens[((lens.len() - 1) as f64 * p).round() as usize];
                    medians.push(q(0.5));
                    spreads.push((q(0.75) - q(0.25)) / q(0.5));
                }
            }
            for frames in [&s.agent1, &s.agent2] {
                // Upright people on a levelled floor: heads 1.3 to 2.0 m up.
                let head = median(
                    frames
                        .iter()
                        .map(|f| f.get(Joint::Head).unwrap().z)
                        .collect(),
                );
                assert!(
                    (1.3..2.0).contains(&head),
                    "{}: head at {head:.2} m",
                    s.meta.name
                );
            }
        }
        let m = median(medians.clone());
        let inside = medians.iter().filter(|x| (0.2..0.4).contains(*x)).count();
        eprintln!(
            "{name}: corpus median {m:.3} m; {inside}/{} recordings within 0.20-0.40 m (extremes {:.3}, {:.3}); interquartile spread: median {:.0} %, 90th percentile {:.0} %",
            medians.len(),
            medians.iter().copied().fold(f64::INFINITY, f64::min),
            medians.iter().copied().fold(0.0, f64::max),
            100.0 * median(spreads.clone()),
            100.0 * p90(spreads.clone())
        );
        assert!((lo..hi).contains(&m), "{name}: corpus median {m:.3}");
        assert!(
            inside * 10 >= medians.len() * 9,
            "{name}: {inside}/{}",
            medians.len()
        );
        // Constant within Kinect v1 noise in nine recordings out of ten.
        assert!(
            p90(spreads.clone()) < 0.2,
            "{name}: spread {:.2}",
            p90(spreads)
        );
    }
}

#[test]
fn hands_meet_in_the_interactions() {
    let mut shake_close = 0;
    let mut shake = 0;
    let mut exchange_close = 0;
    let mut exchange = 0;
    let (mut facing, mut total) = (0, 0);
    for mut s in all() {
        clean(&mut s, &CleanConfig::default()).unwrap();
        let g = ground(&s, &GroundingConfig::default()).unwrap();
        let min = |l: usize, lp: usize| {
            g.relations
                .iter()
                .map(|r| r.d[l][lp].length())
                .fold(f64::INFINITY, f64::min)
        };
        let rr = min(1, 1);
        let any = (0..2)
            .flat_map(|l| (0..2).map(move |lp| (l, lp)))
            .map(|(l, lp)| min(l, lp))
            .fold(f64::INFINITY, f64::min);
        eprintln!(
            "{:<16} {:<18} min right-right {:.3} m, min any pair {:.3} m",
            s.meta.name, s.meta.category, rr, any
        );
        match s.meta.category.as_str() {
            "shake-hands" => {
                shake += 1;
                shake_close += usize::from(rr < 0.15);
            }
            _ => {
                exchange += 1;
                // The object sits between the hands: 25 cm.
                exchange_close += usize::from(any < 0.25);
            }
        }
        // When their hands are closest, the two face each other (|o| > 115 deg).
        let closest = (0..g.len())
            .min_by(|&a, &b| {
                let m = |f: usize| {
                    g.relations[f]
                        .d
                        .iter()
                        .flatten()
                        .map(|v| v.length())
                        .fold(f64::INFINITY, f64::min)
                };
                m(a).total_cmp(&m(b))
            })
            .unwrap();
        facing += usize::from(g.relations[closest].o.abs() > 2.0);
        total += 1;
    }
    eprintln!("face to face at the closest approach: {facing}/{total}");
    assert!(facing * 10 >= total * 9, "{facing}/{total}");
    eprintln!(
        "shaking hands: {shake_close}/{shake} with right hands under 15 cm; exchanging: {exchange_close}/{exchange} with a hand pair under 25 cm"
    );
    assert!(shake_close * 3 >= shake * 2, "{shake_close}/{shake}");
    assert!(
        exchange_close * 3 >= exchange * 2,
        "{exchange_close}/{exchange}"
    );
}
