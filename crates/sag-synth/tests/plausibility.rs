//! Is the synthetic corpus physically plausible, and does each interaction
//! do what its name says?
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use sag_skeleton::{Joint, Sequence, Skeleton};
use sag_synth::{Category, SynthConfig, generate, table1};

const BONES: [(Joint, Joint); 12] = [
    (Joint::ShoulderLeft, Joint::ElbowLeft),
    (Joint::ShoulderRight, Joint::ElbowRight),
    (Joint::ElbowLeft, Joint::WristLeft),
    (Joint::ElbowRight, Joint::WristRight),
    (Joint::HipLeft, Joint::KneeLeft),
    (Joint::HipRight, Joint::KneeRight),
    (Joint::KneeLeft, Joint::AnkleLeft),
    (Joint::KneeRight, Joint::AnkleRight),
    (Joint::ShoulderLeft, Joint::ShoulderRight),
    (Joint::HipLeft, Joint::HipRight),
    (Joint::SpineBase, Joint::SpineShoulder),
    (Joint::WristRight, Joint::HandRight),
];

fn clean() -> SynthConfig {
    {
        let mut value = SynthConfig::default();
        value.kinect = None;
        value
    }
}

/// The whole corpus of Table I (224 sequences), without sensor noise.
fn cases() -> Vec<Sequence> {
    let mut out = Vec::new();
    for (c, s, n) in table1() {
        for i in 0..n {
            out.push(generate(c, s, i, 11, &clean()).unwrap());
        }
    }
    out
}

fn p(s: &Skeleton, j: Joint) -> DVec3 {
    s.get(j).unwrap()
}

fn seg_dist(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

/// Bone lengths are exact in the generator; the output is rounded to 1 mm
/// per coordinate, which moves each end of a bone by at most sqrt(3)/2 mm,
/// so a length may spread over 2 x sqrt(3) mm = 3.5 mm at most.
#[test]
fn bone_lengths_are_constant() {
    for seq in cases() {
        for frames in [&seq.agent1, &seq.agent2] {
            for (a, b) in BONES {
                let lens: Vec<f64> = frames
                    .iter()
                    .map(|s| (p(s, a) - p(s, b)).length())
                    .collect();
                let (lo, hi) = lens
                    .iter()
                    .fold((f64::MAX, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
                assert!(
                    hi - lo <= 2.0 * 3f64.sqrt() * 1e-3 + 1e-12,
                    "{}: {}-{} varies {lo:.4}..{hi:.4}",
                    seq.meta.name,
                    a.name(),
                    b.name()
                );
            }
        }
    }
}

#[test]
fn hands_move_slower_than_3_m_per_s() {
    let mut fastest: f64 = 0.0;
    for seq in cases() {
        for frames in [&seq.agent1, &seq.agent2] {
            for j in [Joint::HandLeft, Joint::HandRight] {
                for f in 1..frames.len() {
                    let v = (p(&frames[f], j) - p(&frames[f - 1], j)).length() * seq.fps;
                    fastest = fastest.max(v);
                    assert!(
                        v < 3.0,
                        "{} frame {f}: {} at {v:.2} m/s",
                        seq.meta.name,
                        j.name()
                    );
                }
            }
        }
    }
    eprintln!("fastest hand: {fastest:.2} m/s");
}

/// A joint of one body inside the other's trunk (a capsule of radius 0.12 m
/// around the spine line: an adult chest's half-depth) or head (a sphere of
/// 0.12 m) would be an interpenetration.
#[test]
fn bodies_never_interpenetrate() {
    let mut closest = f64::MAX;
    for seq in cases() {
        for f in 0..seq.len() {
            for (me, other) in [
                (&seq.agent1[f], &seq.agent2[f]),
                (&seq.agent2[f], &seq.agent1[f]),
            ] {
                let (a, b) = (p(other, Joint::SpineBase), p(other, Joint::SpineShoulder));
                let head = p(other, Joint::Head);
                for j in Joint::ALL {
                    let q = p(me, j);
                    let d = seg_dist(q, a, b).min((q - head).length());
                    closest = closest.min(d);
                    assert!(
                        d > 0.12,
                        "{} frame {f}: {} within {d:.3} m of the other's trunk or head",
                        seq.meta.name,
                        j.name()
                    );
                }
            }
        }
    }
    eprintln!("closest approach of a joint to the other's trunk or head: {closest:.3} m");
}

#[test]
fn hands_meet_during_contact() {
    for seq in cases() {
        let contact = match seq.meta.category.as_str() {
            "shake-hands" => "shake",
            "high-five" => "contact",
            _ => continue,
        };
        let labels = seq.labels.as_ref().unwrap();
        let frames: Vec<usize> = (0..seq.len())
            .filter(|&f| labels.joint[f] == contact)
            .collect();
        assert!(
            frames.len() >= 3,
            "{}: {} contact frames",
            seq.meta.name,
            frames.len()
        );
        for f in frames {
            let d = (p(&seq.agent1[f], Joint::HandRight) - p(&seq.agent2[f], Joint::HandRight))
                .length();
            assert!(
                d < 0.10,
                "{} frame {f}: right hands {d:.3} m apart",
                seq.meta.name
            );
        }
    }
}

#[test]
fn the_cup_changes_hands() {
    for seq in cases()
        .into_iter()
        .filter(|s| s.meta.category == "hand-over")
    {
        let cup = seq.object.as_ref().unwrap();
        let near = |f: usize, s: &Skeleton| (cup[f].unwrap() - p(s, Joint::HandRight)).length();
        assert!(
            near(0, &seq.agent1[0]) < 0.1,
            "{}: starts with agent 1",
            seq.meta.name
        );
        let last = seq.len() - 1;
        assert!(
            near(last, &seq.agent2[last]) < 0.1,
            "{}: ends with agent 2",
            seq.meta.name
        );
        assert!(
            near(last, &seq.agent1[last]) > 0.3,
            "{}: agent 1 let go",
            seq.meta.name
        );
    }
}

#[test]
fn scenarios_sit_stand_and_approach_as_table1_says() {
    for seq in cases() {
        let scenario: u8 = seq.meta.name.split("-s").nth(1).unwrap()[..1]
            .parse()
            .unwrap();
        let pull = seq.meta.category == "pull-up";
        let sits = if pull { true } else { scenario >= 3 };
        let approaches = if pull {
            scenario == 3
        } else {
            scenario == 2 || scenario == 4
        };
        let pelvis0 = p(&seq.agent1[0], Joint::SpineBase).z;
        assert_eq!(
            pelvis0 < 0.7,
            sits,
            "{}: agent 1 pelvis at {pelvis0:.2} m",
            seq.meta.name
        );
        let a2: Vec<DVec3> = seq.agent2.iter().map(|s| p(s, Joint::SpineBase)).collect();
        let moved = (a2[0] - a2[a2.len() - 1]).truncate().length();
        assert_eq!(
            moved > 1.5,
            approaches,
            "{}: agent 2 moved {moved:.2} m",
            seq.meta.name
        );
        if pull {
            let end = p(&seq.agent1[seq.len() - 1], Joint::SpineBase).z;
            assert!(
                end > 0.75,
                "{}: agent 1 pulled up to {end:.2} m",
                seq.meta.name
            );
        }
        // Everyone keeps their feet on or above the floor.
        for s in seq.agent1.iter().chain(&seq.agent2) {
            assert!(
                s.joints.iter().all(|j| j.position.z > -0.02),
                "{}: below the floor",
                seq.meta.name
            );
        }
    }
}

#[test]
fn kinect_noise_is_centimetres_and_drops_joints() {
    let (mut sq, mut n, mut missing, mut inferred, mut total) =
        (0.0, 0usize, 0usize, 0usize, 0usize);
    for (c, s, _) in table1() {
        let clean = generate(c, s, 0, 5, &clean()).unwrap();
        let noisy = generate(c, s, 0, 5, &SynthConfig::default()).unwrap();
        for (a, b) in clean
            .agent1
            .iter()
            .chain(&clean.agent2)
            .zip(noisy.agent1.iter().chain(&noisy.agent2))
        {
            for (ja, jb) in a.joints.iter().zip(&b.joints) {
                total += 1;
                match jb.tracking {
                    sag_skeleton::Tracking::Missing => missing += 1,
                    sag_skeleton::Tracking::Inferred => inferred += 1,
                    sag_skeleton::Tracking::Tracked => {
                        sq += (ja.position - jb.position).length_squared() / 3.0;
                        n += 1;
                    }
                }
            }
        }
    }
    let sd = (sq / n as f64).sqrt();
    eprintln!(
        "noise sd per axis {:.1} mm; {missing} missing and {inferred} inferred of {total} joint-frames",
        sd * 1000.0
    );
    assert!((0.01..0.03).contains(&sd), "{sd}");
    assert!(missing > 0 && (missing as f64) < 0.05 * total as f64);
    assert!(inferred > 0 && (inferred as f64) < 0.1 * total as f64);
}

#[test]
fn labels_cover_every_frame_with_the_scripted_phases() {
    for seq in cases() {
        let l = seq.labels.as_ref().unwrap();
        assert_eq!(l.joint.len(), seq.len());
        let mut phases: Vec<&str> = Vec::new();
        for x in &l.joint {
            if phases.last() != Some(&x.as_str()) {
                phases.push(x);
            }
        }
        assert!(phases.len() >= 4, "{}: {phases:?}", seq.meta.name);
        assert!(
            phases.contains(&"reach") && phases.contains(&"release"),
            "{}: {phases:?}",
            seq.meta.name
        );
    }
}

#[test]
fn generation_is_deterministic_and_seed_dependent() {
    let a = generate(Category::HandOver, 2, 3, 99, &SynthConfig::default()).unwrap();
    let b = generate(Category::HandOver, 2, 3, 99, &SynthConfig::default()).unwrap();
    assert_eq!(a, b);
    let c = generate(Category::HandOver, 2, 3, 100, &SynthConfig::default()).unwrap();
    assert_ne!(a.agent1[0], c.agent1[0]);
    assert!(generate(Category::PullUp, 4, 0, 1, &SynthConfig::default()).is_err());
    assert!(generate(Category::WaveHands, 0, 0, 1, &SynthConfig::default()).is_err());
}

#[test]
fn pull_up_hands_hold_while_pulling() {
    let mut worst: f64 = 0.0;
    for seq in cases().into_iter().filter(|s| s.meta.category == "pull-up") {
        let l = seq.labels.as_ref().unwrap();
        for f in (0..seq.len()).filter(|&f| l.joint[f] == "grasp" || l.joint[f] == "pull") {
            // Agent 1's left hand holds agent 2's right, and the other pair.
            for (a, b) in [
                (Joint::HandLeft, Joint::HandRight),
                (Joint::HandRight, Joint::HandLeft),
            ] {
                let d = (p(&seq.agent1[f], a) - p(&seq.agent2[f], b)).length();
                worst = worst.max(d);
                assert!(
                    d < 0.15,
                    "{} frame {f}: {} and {} {d:.3} m apart",
                    seq.meta.name,
                    a.name(),
                    b.name()
                );
            }
        }
    }
    eprintln!("widest held hand pair while pulling: {worst:.3} m");
}
