//! Readers and writers: exact round trips, errors that name file, line and
//! field, and no panic on any mutation of a valid file.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use glam::DVec3;
use proptest::prelude::*;
use sag_skeleton::datasets::{ntu, sbu};
use sag_skeleton::{
    Joint, JointState, Labels, Meta, Sequence, Skeleton, SkeletonError, Tracking, format,
};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

fn tracking() -> impl Strategy<Value = Tracking> {
    prop_oneof![
        Just(Tracking::Tracked),
        Just(Tracking::Inferred),
        Just(Tracking::Missing)
    ]
}

prop_compose! {
    fn skeleton(joints: Vec<Joint>)(states in proptest::collection::vec((proptest::array::uniform3(-5.0f64..5.0), tracking()), joints.len())) -> Skeleton {
        let mut s = Skeleton::default();
        for (j, (p, t)) in joints.iter().zip(states) {
            *s.joint_mut(*j) = JointState { position: DVec3::from_array(p), tracking: t };
        }
        s
    }
}

fn sequence() -> impl Strategy<Value = Sequence> {
    (
        1usize..12,
        proptest::sample::subsequence(Joint::ALL.to_vec(), 1..=25),
        any::<bool>(),
        any::<bool>(),
        1.0f64..120.0,
    )
        .prop_flat_map(|(n, joints, obj, lab, fps)| {
            (
                proptest::collection::vec(skeleton(joints.clone()), n),
                proptest::collection::vec(skeleton(joints), n),
                proptest::collection::vec(
                    proptest::option::of(proptest::array::uniform3(-3.0f64..3.0)),
                    n,
                ),
                proptest::collection::vec(("[a-z]{1,6}", "[a-z_0-9]{1,6}", "[A-Z]{1,3}"), n),
                proptest::collection::vec(0.0f64..0.2, n),
            )
                .prop_map(move |(a1, a2, o, l, dt)| {
                    let mut t = 0.0;
                    let timestamps = dt
                        .iter()
                        .map(|d| {
                            t += d;
                            t
                        })
                        .collect();
                    Sequence {
                        meta: Meta {
                            name: "a name with spaces".into(),
                            category: "shake-hands".into(),
                            source: "proptest".into(),
                        },
                        fps,
                        timestamps,
                        agent1: a1,
                        agent2: a2,
                        object: obj
                            .then(|| o.into_iter().map(|p| p.map(DVec3::from_array)).collect()),
                        labels: lab.then(|| Labels {
                            agent1: l.iter().map(|x| x.0.clone()).collect(),
                            agent2: l.iter().map(|x| x.1.clone()).collect(),
                            joint: l.iter().map(|x| x.2.clone()).collect(),
                        }),
                    }
                })
        })
}

/// Sequence equality after a file round trip: joints the file does not list
/// (never present) come back as default.
fn normalised(mut s: Sequence) -> Sequence {
    let present = s.joints_present();
    for sk in s.agent1.iter_mut().chain(s.agent2.iter_mut()) {
        for j in Joint::ALL {
            if !present.contains(&j) {
                sk.clear(j);
            }
        }
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(20170529), ..ProptestConfig::default() })]

    #[test]
    fn canonical_format_round_trips_exactly(seq in sequence()) {
        let text = format::to_string(&seq).unwrap();
        let back = format::from_str(&text, Path::new("<memory>")).unwrap();
        prop_assert_eq!(&back, &normalised(seq));
        prop_assert_eq!(format::to_string(&back).unwrap(), text);
    }

}

/// A reader's answer to a damaged file: a sequence that keeps the
/// invariants, or a parse error naming the file, a line within it (0: the
/// file as a whole) and a field.
fn check_reader(text: &str, got: Result<Sequence, SkeletonError>) -> Result<(), TestCaseError> {
    match got {
        Ok(seq) => prop_assert!(seq.validate().is_ok()),
        Err(SkeletonError::Parse {
            path, line, field, ..
        }) => {
            prop_assert_eq!(path, Path::new("<memory>"));
            prop_assert!(line <= text.lines().count() + 1, "line {line}");
            prop_assert!(!field.is_empty());
        }
        Err(other) => prop_assert!(false, "not a parse error: {other}"),
    }
    Ok(())
}

proptest! {
    // Readers: 256 cases here; `cargo xtask fuzz` runs 100 000 each.
    #![proptest_config(sag_testkit::config(256, 20170529))]

    #[test]
    fn mutated_canonical_files_never_panic(seq in sequence(), muts in sag_testkit::mutations(" a-z0-9.|,\\n-")) {
        let text = sag_testkit::mutate(&format::to_string(&seq).unwrap(), &muts);
        check_reader(&text, format::from_str(&text, Path::new("<memory>")))?;
    }

    #[test]
    fn mutated_sbu_files_never_panic(muts in sag_testkit::mutations(" a-z0-9.,\\n-")) {
        let text = std::fs::read_to_string(fixtures().join("sbu/s01s02/05/001/skeleton_pos.txt")).unwrap();
        let text = sag_testkit::mutate(&text, &muts);
        check_reader(&text, sbu::from_str(&text, Path::new("<memory>"), Meta::default()))?;
    }

    #[test]
    fn mutated_ntu_files_never_panic(muts in sag_testkit::mutations(" a-z0-9.\\n-")) {
        let text = std::fs::read_to_string(fixtures().join("ntu/S001C001P001R001A058.skeleton")).unwrap();
        let text = sag_testkit::mutate(&text, &muts);
        check_reader(&text, ntu::from_str(&text, Path::new("<memory>"), Meta::default()))?;
    }
}

fn parse_err(e: SkeletonError) -> (usize, String, String) {
    match e {
        SkeletonError::Parse {
            line,
            field,
            message,
            ..
        } => (line, field, message),
        other => panic!("expected a parse error, got {other}"),
    }
}

#[test]
fn canonical_errors_name_line_and_field() {
    let seq = Sequence {
        meta: Meta {
            name: "n".into(),
            category: "c".into(),
            source: "s".into(),
        },
        fps: 30.0,
        timestamps: vec![0.0, 0.1],
        agent1: vec![Skeleton::default(); 2],
        agent2: vec![Skeleton::default(); 2],
        ..Sequence::default()
    };
    let mut seq = seq;
    for s in seq.agent1.iter_mut().chain(seq.agent2.iter_mut()) {
        s.set(Joint::HandLeft, DVec3::new(0.1, 0.2, 0.3));
        s.set(Joint::HandRight, DVec3::new(0.4, 0.5, 0.6));
    }
    let good = format::to_string(&seq).unwrap();
    let p = Path::new("x.sagseq");
    let lines: Vec<&str> = good.lines().collect();
    let with = |k: usize, new: &str| {
        let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        v[k] = new.to_owned();
        v.join("\n")
    };
    // NaN in agent 2's right hand, y, on the first frame line (line 10).
    let bad = with(9, &lines[9].replacen("0.5", "NaN", 1));
    let (line, field, msg) = parse_err(format::from_str(&bad, p).unwrap_err());
    assert_eq!((line, field.as_str()), (10, "agent1.hand_right.y"), "{msg}");
    let bad = with(9, &lines[9].replace(" | ", " "));
    assert_eq!(parse_err(format::from_str(&bad, p).unwrap_err()).1, "line");
    let bad = with(9, &lines[9].replacen("0.1", "abc", 1));
    assert!(
        parse_err(format::from_str(&bad, p).unwrap_err())
            .2
            .contains("not a number")
    );
    let (line, field, _) = parse_err(format::from_str(&with(0, "sag-sequence 7"), p).unwrap_err());
    assert_eq!((line, field.as_str()), (1, "version"));
    let truncated: String = lines[..10].join("\n");
    let (_, field, msg) = parse_err(format::from_str(&truncated, p).unwrap_err());
    assert_eq!(field, "frames", "{msg}");
    assert!(format::from_str("", p).is_err());
    let e = format::from_str(&with(5, "joints hand_left elbowz"), p)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("x.sagseq:6: joints:"), "{e}");
}

#[test]
fn writing_is_atomic_and_refuses_bad_sequences() {
    let dir = std::env::temp_dir().join(format!("sag-skeleton-write-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("a.sagseq");
    let mut seq = Sequence {
        meta: Meta {
            name: "n".into(),
            category: "c".into(),
            source: "s".into(),
        },
        fps: 30.0,
        timestamps: vec![0.0],
        agent1: vec![Skeleton::default()],
        agent2: vec![Skeleton::default()],
        ..Sequence::default()
    };
    format::write_file(&path, &seq).unwrap();
    assert_eq!(format::read_file(&path).unwrap(), seq);
    seq.labels = Some(Labels {
        agent1: vec!["two words".into()],
        agent2: vec!["a".into()],
        joint: vec!["b".into()],
    });
    assert!(format::write_file(&path, &seq).is_err());
    seq.labels = None;
    seq.timestamps.push(1.0); // now the lengths disagree
    assert!(format::write_file(&path, &seq).is_err());
    // The earlier file is intact and no temporary file is left.
    assert_eq!(format::read_file(&path).unwrap().len(), 1);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sbu_errors_name_line_and_field() {
    let text =
        std::fs::read_to_string(fixtures().join("sbu/s01s02/05/001/skeleton_pos.txt")).unwrap();
    let p = Path::new("skeleton_pos.txt");
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let fields: Vec<&str> = lines[3].split(',').collect();
    let mut f: Vec<String> = fields.iter().map(|s| s.to_string()).collect();
    f[50] = "nan".into();
    lines[3] = f.join(",");
    let (line, field, _) =
        parse_err(sbu::from_str(&lines.join("\n"), p, Meta::default()).unwrap_err());
    assert_eq!(line, 4);
    assert!(field.starts_with("field 51 (B."), "{field}");
    lines[3] = "1,2,3".into();
    assert!(
        parse_err(sbu::from_str(&lines.join("\n"), p, Meta::default()).unwrap_err())
            .2
            .contains("expected 91")
    );
    assert!(sbu::from_str("", p, Meta::default()).is_err());
    assert!(matches!(
        sbu::read_file(Path::new("/nonexistent/skeleton_pos.txt")),
        Err(SkeletonError::Io { .. })
    ));
}

#[test]
fn ntu_reader_keeps_the_two_people_and_their_tracking() {
    let path = fixtures().join("ntu/S001C001P001R001A058.skeleton");
    let seq = ntu::read_file(&path).unwrap();
    assert_eq!(seq.len(), 4);
    assert_eq!(seq.meta.category, "shake-hands");
    assert_eq!(seq.fps, 30.0);
    // The passer-by of frame 3 is dropped; agent 2 is absent in frame 4.
    assert!(
        seq.agent2[3]
            .joints
            .iter()
            .all(|j| j.tracking == Tracking::Missing)
    );
    assert_eq!(
        seq.agent1[1].joint(Joint::FootLeft).tracking,
        Tracking::Inferred
    );
    assert_eq!(
        seq.agent1[0].joint(Joint::ThumbRight).tracking,
        Tracking::Missing
    );
    assert_eq!(
        seq.agent1[0].joint(Joint::HandRight).tracking,
        Tracking::Tracked
    );
    // Camera (x left, y up, z forward) to world (x forward, y left, z up),
    // levelled so the feet are on the floor.
    let head = seq.agent1[0].get(Joint::Head).unwrap();
    assert!(
        (head - DVec3::new(2.8, 0.7, 1.65)).length() < 1e-9,
        "{head}"
    );
    assert!(seq.agent1[0].get(Joint::FootLeft).unwrap().z.abs() < 1e-9);
    // Truncated and malformed files are refused with a line and field.
    let text = std::fs::read_to_string(&path).unwrap();
    let short: String = text.lines().take(40).collect::<Vec<_>>().join("\n");
    let (line, field, msg) = parse_err(ntu::from_str(&short, &path, Meta::default()).unwrap_err());
    assert!(
        line == 40 && msg.contains("truncated"),
        "{line} {field} {msg}"
    );
    let bad = text.replacen(" 1 0 0 0 2", " 1 0 0 0 7", 1);
    assert!(
        parse_err(ntu::from_str(&bad, &path, Meta::default()).unwrap_err())
            .1
            .ends_with("trackingState")
    );
    assert!(ntu::from_str("", &path, Meta::default()).is_err());
    assert_eq!(
        ntu::action_of(Path::new("S017C003P020R002A056.skeleton")),
        Some(56)
    );
}
