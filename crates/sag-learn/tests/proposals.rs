//! Joint sub-task proposals cut at contact onset and release: where a
//! hand pair's distance, inside a run within the near distance of the
//! relation attributes, passes half way between that distance and the
//! run's closest approach.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use sag_learn::{LearnConfig, interval_proposals};
use sag_skeleton::clean::clean;
use sag_skeleton::grounding::ground;
use sag_synth::{Category, SynthConfig, generate};

#[test]
fn contact_onset_and_release_begin_intervals() {
    let cfg = LearnConfig::default();
    for c in [Category::ShakeHands, Category::HighFive] {
        for i in 0..6 {
            let mut s = generate(c, 1, i, 2017, &SynthConfig::default()).unwrap();
            clean(&mut s, &cfg.clean).unwrap();
            let g = ground(&s, &cfg.grounding).unwrap();
            let ivs = interval_proposals(&s, &g, None, &cfg).unwrap();
            let starts: Vec<usize> = ivs.iter().map(|r| r.start).collect();
            let d: Vec<f64> = g.relations.iter().map(|r| r.d[1][1].length()).collect();
            // The longest run within the near distance.
            let mut best = (0, 0);
            let mut t = 0;
            while t < d.len() {
                if d[t] < cfg.near_distance {
                    let a = t;
                    while t < d.len() && d[t] < cfg.near_distance {
                        t += 1;
                    }
                    if t - a > best.1 - best.0 {
                        best = (a, t);
                    }
                } else {
                    t += 1;
                }
            }
            let run = &d[best.0..best.1];
            let low = run.iter().copied().fold(f64::INFINITY, f64::min);
            let level = 0.5 * (low + cfg.near_distance);
            let onset = best.0 + run.iter().position(|x| *x <= level).unwrap();
            let release = best.0 + run.iter().rposition(|x| *x <= level).unwrap() + 1;
            assert!(
                starts.contains(&onset),
                "{}: no cut at contact onset {onset}: {starts:?}",
                s.meta.name
            );
            assert!(
                starts.contains(&release),
                "{}: no cut at release {release}: {starts:?}",
                s.meta.name
            );
            // The interval that ends at the onset is the reach: it ends
            // inside the near distance, not on it.
            let reach = ivs.iter().find(|r| r.end == onset).unwrap();
            assert!(
                d[reach.end - 1] < cfg.near_distance - 0.02,
                "{}",
                s.meta.name
            );
            // Still a partition of the clip.
            assert_eq!(ivs.first().unwrap().start, 0);
            assert_eq!(ivs.last().unwrap().end, s.len());
            assert!(ivs.windows(2).all(|w| w[0].end == w[1].start));
        }
    }
}
