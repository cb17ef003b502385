//! Collision geometry: exact capsule distances, Baxter's capsules and its
//! SRDF pairs, human capsules.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use proptest::prelude::*;
use sag_kinematics::Baxter;
use sag_kinematics::geometry::{
    Capsule, DisabledPairs, HumanPoints, closest_on_segments, self_collision_pairs,
};

fn cap(a: [f64; 3], b: [f64; 3], radius: f64) -> Capsule {
    Capsule {
        name: "c".into(),
        link: None,
        a: DVec3::from_array(a),
        b: DVec3::from_array(b),
        radius,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(20170529), ..ProptestConfig::default() })]

    /// The closest-point solution is never beaten by a dense sampling of the
    /// two segments, and sampling gets within its grid spacing of it.
    #[test]
    fn closest_points_beat_brute_force(p in proptest::array::uniform12(-1.0f64..1.0), degenerate in 0u8..4) {
        let mut v: Vec<DVec3> = p.chunks(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect();
        if degenerate == 1 { v[1] = v[0]; }
        if degenerate == 2 { v[3] = v[2]; }
        if degenerate == 3 { v[3] = v[2] + (v[1] - v[0]) * 0.5; } // parallel
        let (s, t) = closest_on_segments(v[0], v[1], v[2], v[3]);
        prop_assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t));
        let d = (v[0] + (v[1] - v[0]) * s - v[2] - (v[3] - v[2]) * t).length();
        let n = 200;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            let a = v[0] + (v[1] - v[0]) * (i as f64 / n as f64);
            for j in 0..=n {
                let b = v[2] + (v[3] - v[2]) * (j as f64 / n as f64);
                best = best.min((a - b).length());
            }
        }
        let spacing = ((v[1] - v[0]).length() + (v[3] - v[2]).length()) / n as f64;
        prop_assert!(d <= best + 1e-12, "closest {d} beaten by {best}");
        prop_assert!(best - d <= spacing, "closest {d}, sampled {best}");
    }
}

#[test]
fn capsule_distances_are_signed() {
    let a = cap([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.1);
    let b = cap([0.5, 0.5, 0.0], [0.5, 1.0, 0.0], 0.1);
    assert!((a.distance(&b).0 - 0.3).abs() < 1e-12);
    let c = cap([0.5, 0.15, 0.0], [0.5, 1.0, 0.0], 0.1);
    assert!(
        (a.distance(&c).0 + 0.05).abs() < 1e-12,
        "overlap is negative"
    );
}

#[test]
fn srdf_pairs_are_read_and_respected() {
    let d = DisabledPairs::baxter().unwrap();
    assert_eq!(d.len(), 398);
    assert!(
        d.contains("torso", "left_upper_shoulder") && d.contains("left_upper_shoulder", "torso")
    );
    assert!(!d.contains("left_upper_forearm", "right_upper_forearm"));
    let b = Baxter::load().unwrap();
    let caps = b.capsules(&[0.0; 7], &[0.0; 7]).unwrap();
    assert_eq!(caps.len(), 11);
    let pairs = self_collision_pairs(&caps, &d);
    let names: Vec<(&str, &str)> = pairs
        .iter()
        .map(|&(i, j)| (caps[i].name.as_str(), caps[j].name.as_str()))
        .collect();
    assert!(!names.contains(&("torso", "left_upper_shoulder")));
    assert!(names.contains(&("left_forearm", "right_forearm")));
    // At the zero pose, and in a typical rest pose, no checked pair touches.
    for (l, r) in [
        ([0.0; 7], [0.0; 7]),
        (
            [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0],
            [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0],
        ),
    ] {
        let caps = b.capsules(&l, &r).unwrap();
        for (i, j) in self_collision_pairs(&caps, &d) {
            let dist = caps[i].distance(&caps[j]).0;
            assert!(
                dist > 0.0,
                "{} and {} overlap by {:.3} m",
                caps[i].name,
                caps[j].name,
                -dist
            );
        }
    }
    // Folding the left forearm across the body brings it into the torso.
    let crossed = b
        .capsules(&[1.0, 0.0, 0.0, 2.5, 0.0, 0.0, 0.0], &[0.0; 7])
        .unwrap();
    let hand = crossed.iter().find(|c| c.name == "left_hand").unwrap();
    let torso = crossed.iter().find(|c| c.name == "torso").unwrap();
    assert!(hand.distance(torso).0 < 0.05, "{}", hand.distance(torso).0);
}

#[test]
fn human_capsules_follow_the_joints() {
    let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let h = HumanPoints {
        pelvis: p(1.0, 0.0, -0.0),
        chest: p(1.0, 0.0, 0.5),
        head: p(1.0, 0.0, 0.75),
        shoulders: [p(1.0, -0.18, 0.47), p(1.0, 0.18, 0.47)],
        elbows: [p(0.9, -0.2, 0.2), p(0.9, 0.2, 0.2)],
        wrists: [p(0.7, -0.2, 0.15), p(0.7, 0.2, 0.15)],
        hands: [p(0.62, -0.2, 0.15), p(0.62, 0.2, 0.15)],
    };
    let caps = h.capsules();
    assert_eq!(caps.len(), 8);
    assert!(
        caps.iter()
            .all(|c| c.link.is_none() && c.name.starts_with("human_"))
    );
    // A human a metre in front of Baxter is clear of its torso.
    let b = Baxter::load().unwrap();
    let robot = b.capsules(&[0.0; 7], &[0.0; 7]).unwrap();
    let torso = &robot[0];
    assert!(caps.iter().all(|c| c.distance(torso).0 > 0.2));
}

proptest! {
    /// `contains` (a binary search over the pairs in a canonical order)
    /// says what a scan of the listed pairs in either order says, for
    /// names drawn from a few so that listed, reversed, repeated and
    /// unlisted pairs all occur, some names prefixes of others.
    #[test]
    fn a_disabled_pair_is_found_in_either_order_and_no_other(
        listed in prop::collection::vec((0usize..6, 0usize..6), 0..24),
        asked in prop::collection::vec((0usize..6, 0usize..6), 1..24),
    ) {
        let names = ["a", "ab", "b", "torso", "left_hand", "left_hand_camera"];
        let pairs: Vec<(String, String)> = listed
            .iter()
            .map(|&(x, y)| (names[x].to_owned(), names[y].to_owned()))
            .collect();
        let d = DisabledPairs::new(pairs.clone());
        prop_assert_eq!(d.len(), pairs.len());
        for &(x, y) in &asked {
            let (a, b) = (names[x], names[y]);
            let scan = pairs.iter().any(|(p, q)| (p == a && q == b) || (p == b && q == a));
            prop_assert_eq!(d.contains(a, b), scan, "({}, {}) in {:?}", a, b, pairs);
        }
    }
}

#[test]
fn srdf_is_read_as_xml_with_errors_that_name_the_line() {
    // A commented-out pair is not a pair (string splitting counted it).
    let text = "<robot name=\"r\">\n<!-- <disable_collisions link1=\"a\" link2=\"b\"/> -->\n<disable_collisions link1=\"r/c\" link2=\"d\" reason=\"Adjacent\"/>\n</robot>\n";
    let d = DisabledPairs::from_srdf(text, "r.srdf").unwrap();
    assert_eq!(d.len(), 1);
    assert!(d.contains("c", "d") && !d.contains("a", "b"));
    // A pair without its second link, and broken XML: errors with the line.
    let missing = "<robot>\n\n<disable_collisions link1=\"a\"/>\n</robot>";
    let e = DisabledPairs::from_srdf(missing, "m.srdf")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("m.srdf:3:") && e.contains("link2"), "{e}");
    let broken = "<robot>\n<disable_collisions link1=\"a\" link2=\"b\">\n</wrong>";
    let e = DisabledPairs::from_srdf(broken, "b.srdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("b.srdf:") && e.contains("invalid SRDF"),
        "{e}"
    );
}

#[test]
fn the_collision_file_describes_baxter_and_refuses_what_does_not_fit() {
    use sag_kinematics::CollisionModel;
    let b = Baxter::load().unwrap();
    let names: Vec<&str> = b.right_capsules.names().collect();
    assert_eq!(
        names,
        [
            "right_upper_shoulder",
            "right_upper_arm",
            "right_forearm",
            "right_hand"
        ]
    );
    // The hand capsule ends 12 cm past the hand frame, on its z axis.
    let q = [0.3, -0.4, 0.2, 1.1, -0.3, 0.8, 0.5];
    let mut poses = Vec::new();
    let arm = b.right_capsules.place(&b.right, &q, &mut poses).unwrap();
    let hand = b.right.forward(&q).unwrap()[7];
    let tip = arm.iter().find(|c| c.capsule.name == "right_hand").unwrap();
    assert!((tip.capsule.b - hand.apply(DVec3::new(0.0, 0.0, 0.12))).length() < 1e-12);
    assert_eq!(tip.moved_by, [Some(5), Some(6)]);
    // The whole robot at that configuration: the same arm capsules.
    let all = b.capsules(&[0.0; 7], &q).unwrap();
    assert_eq!(all.len(), 11);
    let same = all.iter().find(|c| c.name == "right_hand").unwrap();
    assert_eq!(same, &tip.capsule);
    // The shapes alone, for checks that only measure: the same ends and
    // radii in the same order, at another configuration too.
    for q in [q, [-0.2, 0.6, -1.0, 0.4, 0.9, -0.5, 0.0]] {
        let named = b.right_capsules.place(&b.right, &q, &mut poses).unwrap();
        let shapes = b
            .right_capsules
            .place_shapes(&b.right, &q, &mut poses)
            .unwrap();
        assert_eq!(shapes.len(), named.len());
        for (s, n) in shapes.iter().zip(&named) {
            assert_eq!(
                (s.a, s.b, s.radius),
                (n.capsule.a, n.capsule.b, n.capsule.radius)
            );
        }
    }
    // Broken files name themselves and what is wrong.
    let e = CollisionModel::from_json("{", "x.json")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("x.json: line 1"), "{e}");
    let text = sag_kinematics::collision::BAXTER_COLLISION;
    let e = CollisionModel::from_json(&text.replacen("0.09", "-0.09", 1), "r.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("right_upper_shoulder") || e.contains("left_upper_shoulder"),
        "{e}"
    );
    assert!(e.contains("radius"), "{e}");
    // A capsule joining the right arm to a link that chain does not have.
    let mut m = CollisionModel::baxter().unwrap();
    m.capsules[3].b.link = "right_hand_camera_missing".into();
    assert!(m.arm(&b.left).is_err());
    // A chain no capsule moves with is refused.
    let head = b.robot.chain("base", "torso").unwrap();
    assert!(b.collision.arm(&head).is_err());
}
