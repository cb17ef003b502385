//! Skeleton sources and clocks: what a consumer polls, waits for and gets.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use sag_hal::{Clock, DummySource, Pace, SequenceSource, SimClock, SkeletonSource, WallClock};
use sag_skeleton::{Joint, Sequence, Skeleton};

fn sequence(n: usize, fps: f64) -> Sequence {
    let mut s = Sequence {
        fps,
        ..Sequence::default()
    };
    for k in 0..n {
        let mut sk = Skeleton::default();
        sk.set(Joint::Head, DVec3::new(1.0, 0.0, 1.0 + k as f64));
        s.timestamps.push(5.0 + k as f64 / fps);
        s.agent1.push(sk);
        s.agent2.push(Skeleton::default());
    }
    s.object = Some(
        (0..n)
            .map(|k| (k % 2 == 0).then_some(DVec3::X * k as f64))
            .collect(),
    );
    s
}

#[test]
fn a_replay_releases_each_frame_once_in_order_from_its_start() {
    let mut src = SequenceSource::new(sequence(10, 10.0), Pace::RealTime, 2.0);
    assert_eq!(src.next_due(), Some(2.0));
    assert!(src.poll(1.99).unwrap().is_none());
    let f = src.poll(2.0).unwrap().unwrap();
    assert_eq!(f.t, 2.0);
    assert_eq!(f.object, Some(DVec3::ZERO));
    // Fallen behind by 0.45 s: the oldest first, or the newest at once.
    let g = src.poll(2.45).unwrap().unwrap();
    assert!((g.t - 2.1).abs() < 1e-12 && g.object.is_none());
    let latest = src.poll_latest(2.45).unwrap().unwrap();
    assert!((latest.t - 2.4).abs() < 1e-12);
    assert_eq!(latest.skeleton.get(Joint::Head).unwrap().z, 5.0);
    assert!(src.poll(2.45).unwrap().is_none());
    assert!(!src.is_finished());
    while src.poll(100.0).unwrap().is_some() {}
    assert!(src.is_finished());
    assert_eq!(src.next_due(), None);
}

#[test]
fn waiting_returns_at_the_deadline_when_no_frame_comes() {
    let clock = SimClock::starting_at(0.0);
    let mut src = SequenceSource::new(sequence(3, 10.0), Pace::RealTime, 1.0);
    assert!(src.wait(&clock, 0.5).unwrap().is_none());
    assert_eq!(clock.now(), 0.5, "a simulated wait jumps to the deadline");
    let f = src.wait(&clock, 5.0).unwrap().unwrap();
    assert_eq!(
        (f.t, clock.now()),
        (1.0, 1.0),
        "and to the frame when it is due first"
    );
    // A dummy source says when its next frame is due, and stops.
    let mut d = DummySource::new(Skeleton::default(), 0.25, 2);
    assert_eq!(d.wait(&clock, 10.0).unwrap().map(|f| f.t), Some(0.0));
    assert_eq!(d.wait(&clock, 10.0).unwrap().map(|f| f.t), Some(0.25));
    assert!(d.wait(&clock, 10.0).unwrap().is_none());
    assert!(
        clock.now() < 10.0,
        "a finished source does not wait out the deadline"
    );
}

#[test]
fn clocks_move_forward_only() {
    let c = SimClock::starting_at(3.0);
    c.set(2.0);
    c.advance(-1.0);
    c.advance(f64::NAN);
    assert_eq!(c.now(), 3.0);
    c.sleep_until(3.5);
    assert_eq!(c.now(), 3.5);
    let w = WallClock::new();
    let t0 = w.now();
    w.sleep_until(t0 + 0.01);
    assert!(w.now() >= t0 + 0.01);
}
