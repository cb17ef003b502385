//! Cleaning and grounding sequences from anywhere: a real recording with
//! its lengths, timestamps, joints and frame rate damaged. A typed error or
//! a grounding without NaN, never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::sync::OnceLock;

use glam::DVec3;
use proptest::prelude::*;
use sag_skeleton::clean::{CleanConfig, LongGaps, clean};
use sag_skeleton::grounding::{GroundingConfig, ground};
use sag_skeleton::{Joint, Sequence, Tracking, datasets::sbu};

fn recording() -> &'static Sequence {
    static S: OnceLock<Sequence> = OnceLock::new();
    S.get_or_init(|| {
        sbu::read_file(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../fixtures/sbu/s01s02/05/001/skeleton_pos.txt"),
        )
        .unwrap()
    })
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -5.0f64..5.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
        1 => Just(0.0),
    ]
}

#[derive(Debug, Clone)]
enum Damage {
    Truncate(u8, prop::sample::Index),
    Joint(bool, prop::sample::Index, prop::sample::Index, [f64; 3]),
    Missing(bool, prop::sample::Index, prop::sample::Index),
    Time(prop::sample::Index, f64),
    Fps(f64),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (0u8..4, any::<prop::sample::Index>()).prop_map(|(w, i)| Damage::Truncate(w, i)),
        (
            any::<bool>(),
            any::<prop::sample::Index>(),
            any::<prop::sample::Index>(),
            proptest::array::uniform3(any_f64())
        )
            .prop_map(|(a, f, j, p)| Damage::Joint(a, f, j, p)),
        (
            any::<bool>(),
            any::<prop::sample::Index>(),
            any::<prop::sample::Index>()
        )
            .prop_map(|(a, f, j)| Damage::Missing(a, f, j)),
        (any::<prop::sample::Index>(), any_f64()).prop_map(|(f, t)| Damage::Time(f, t)),
        any_f64().prop_map(Damage::Fps),
    ]
}

fn apply(seq: &mut Sequence, d: &Damage) {
    let n = seq.len().max(1);
    match d {
        Damage::Truncate(which, i) => {
            let k = i.index(n + 1);
            match which {
                0 => seq.timestamps.truncate(k),
                1 => seq.agent1.truncate(k),
                2 => seq.agent2.truncate(k),
                _ => {
                    seq.timestamps.truncate(k);
                    seq.agent1.truncate(k);
                    seq.agent2.truncate(k);
                }
            }
        }
        Damage::Joint(a, f, j, p) => {
            let frames = if *a { &mut seq.agent1 } else { &mut seq.agent2 };
            if !frames.is_empty() {
                let k = f.index(frames.len());
                let joint = Joint::ALL[j.index(Joint::ALL.len())];
                frames[k].joint_mut(joint).position = DVec3::from_array(*p);
                frames[k].joint_mut(joint).tracking = Tracking::Tracked;
            }
        }
        Damage::Missing(a, f, j) => {
            let frames = if *a { &mut seq.agent1 } else { &mut seq.agent2 };
            let joint = Joint::ALL[j.index(Joint::ALL.len())];
            let start = if frames.is_empty() {
                0
            } else {
                f.index(frames.len())
            };
            for s in frames.iter_mut().skip(start) {
                s.joint_mut(joint).tracking = Tracking::Missing;
            }
        }
        Damage::Time(f, t) => {
            if !seq.timestamps.is_empty() {
                let k = f.index(seq.timestamps.len());
                seq.timestamps[k] = *t;
            }
        }
        Damage::Fps(x) => seq.fps = *x,
    }
}

proptest! {
    #![proptest_config(sag_testkit::config(256, 20170607))]

    #[test]
    fn arbitrary_damage_is_cleaned_and_grounded_or_refused(
        damages in proptest::collection::vec(damage(), 0..4),
        sigma in any_f64(),
        max_gap in 0usize..50,
        mask in any::<bool>(),
    ) {
        let mut seq = recording().clone();
        for d in &damages {
            apply(&mut seq, d);
        }
        let mut cfg = CleanConfig::default();
        cfg.sigma = sigma;
        cfg.max_gap = max_gap;
        cfg.long_gaps = if mask { LongGaps::Mask } else { LongGaps::Error };
        // Compared as text: a damaged sequence may hold NaN, which is not
        // equal to itself.
        let before = format!("{seq:?}");
        match clean(&mut seq, &cfg) {
            Ok(_) => prop_assert!(seq.validate().is_ok()),
            Err(_) => prop_assert!(format!("{seq:?}") == before, "the sequence changed on error"),
        }
        if let Ok(g) = ground(&seq, &GroundingConfig::default()) {
            prop_assert_eq!(g.len(), seq.len());
            for f in g.agent1.iter().chain(&g.agent2) {
                prop_assert!(f.angles.iter().flatten().all(|a| !a.is_nan()), "{:?}", f.angles);
            }
        }
    }
}
