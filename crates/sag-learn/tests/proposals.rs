//! Joint sub-task proposals cut where a hand comes within, or leaves, the
//! near distance of the relation attributes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use sag_learn::{LearnConfig, interval_proposals};
use sag_skeleton::clean::clean;
use sag_skeleton::grounding::ground;
use sag_synth::{Category, SynthConfig, generate};

#[test]
fn contacts_begin_and_end_intervals() {
    let cfg = LearnConfig::default();
    for i in 0..6 {
        let mut s = generate(Category::ShakeHands, 1, i, 2017, &SynthConfig::default()).unwrap();
        clean(&mut s, &cfg.clean).unwrap();
        let g = ground(&s, &cfg.grounding).unwrap();
        let ivs = interval_proposals(&s, &g, None, &cfg).unwrap();
        let starts: Vec<usize> = ivs.iter().map(|r| r.start).collect();
        let d: Vec<f64> = g.relations.iter().map(|r| r.d[1][1].length()).collect();
        let enter = (1..d.len())
            .find(|&t| d[t] < cfg.near_distance && d[t - 1] >= cfg.near_distance)
            .unwrap();
        let leave = (enter..d.len())
            .find(|&t| d[t] >= cfg.near_distance && d[t - 1] < cfg.near_distance)
            .unwrap();
        assert!(
            starts.contains(&enter),
            "{}: no cut at contact {enter}: {starts:?}",
            s.meta.name
        );
        assert!(
            starts.contains(&leave),
            "{}: no cut at release {leave}: {starts:?}",
            s.meta.name
        );
        // Still a partition of the clip.
        assert_eq!(ivs.first().unwrap().start, 0);
        assert_eq!(ivs.last().unwrap().end, s.len());
        assert!(ivs.windows(2).all(|w| w[0].end == w[1].start));
    }
}
