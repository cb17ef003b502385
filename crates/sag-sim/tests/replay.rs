//! `replay` on the shipped SBU and synthetic samples: the run completes
//! within its limits, the recording reads back, the pictures decode, a
//! stall is held within the timeout.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use sag_kinematics::Baxter;
use sag_sim::record::{parse_recording, read_recording};
use sag_sim::render;
use sag_sim::replay::{ReplayOptions, replay};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
}

fn out(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn gif_frames(path: &Path) -> (u16, u16, usize) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (d.width(), d.height());
    let mut n = 0;
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!(f.buffer.len(), f.width as usize * f.height as usize * 4);
        n += 1;
    }
    (w, h, n)
}

fn check(rel: &str, name: &str) -> sag_sim::replay::Replay {
    let seq = sag_skeleton::read_any(&fixture(rel)).unwrap();
    let dir = out(name);
    let opts = ReplayOptions::default();
    let run = replay(&seq, &opts, &dir).unwrap();
    let s = &run.summary;
    let duration = seq.timestamps.last().unwrap() - seq.timestamps[0];
    assert_eq!(s.steps, (duration / opts.period).floor() as usize + 1);
    assert!(
        s.mean_joint_angle_difference
            .is_some_and(|d| d.is_finite() && d >= 0.0)
    );
    assert!(s.min_clearance.is_finite());
    // The recording reads back as written, bit for bit.
    let back = read_recording(&dir.join("recording.jsonl")).unwrap();
    assert_eq!(back, run.steps);
    assert!(!dir.join("recording.jsonl.partial").exists());
    // Every step names all 14 joints, measured and commanded.
    assert!(
        back.iter()
            .all(|s| s.robot.joints.len() == 14 && s.robot.commanded.len() == 14)
    );
    // The pictures.
    let b = Baxter::load().unwrap();
    let svg = render::still(&b, &run.steps).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    let gif = dir.join("run.gif");
    render::animation(&b, &run.steps, 2, 10.0, &gif).unwrap();
    let (w, h, n) = gif_frames(&gif);
    assert_eq!((w, h), (480, 220));
    assert_eq!(n, run.steps.len().div_ceil(2));
    run
}

#[test]
fn replay_of_a_shipped_sbu_recording_completes_and_reads_back() {
    let run = check("sbu/s01s02/05/001/skeleton_pos.txt", "sbu-shake");
    assert!(
        run.steps.iter().all(|s| !s.human.is_empty()),
        "the human is seen at every step"
    );
    assert!(
        run.steps.iter().all(|s| s.cup.is_none()),
        "SBU has no object track"
    );
}

#[test]
fn replay_of_a_synthetic_hand_over_records_the_cup() {
    let run = check("synth/hand-over-s1-000.sagseq", "synth-hand-over");
    assert!(run.steps.iter().all(|s| s.cup.is_some()));
}

#[test]
fn a_stall_during_replay_is_held_within_the_timeout() {
    let seq = sag_skeleton::read_any(&fixture("synth/wave-hands-s2-000.sagseq")).unwrap();
    let mut opts = ReplayOptions::default();
    opts.stalls.push((1.0, 0.8));
    let run = replay(&seq, &opts, &out("stall")).unwrap();
    let st = &run.summary.stalls_held[0];
    let held = st
        .held_after
        .expect("the robot must stand still during the stall");
    assert!(
        held <= opts.timeout + 1e-9,
        "held {held} s after the last frame"
    );
    assert!(
        run.summary.watchdog_interventions >= 2,
        "a hold and a resumption"
    );
    // While held, the measured joints do not move.
    let during: Vec<_> = run
        .steps
        .iter()
        .filter(|s| s.t >= 1.0 + opts.timeout + opts.period && s.t < 1.8)
        .collect();
    assert!(during.len() > 5);
    for w in during.windows(2) {
        assert_eq!(w[0].robot.joints, w[1].robot.joints, "moved at {}", w[1].t);
        assert_eq!(w[0].robot.base, w[1].robot.base);
    }
    // And after it, the robot moves again.
    let after: Vec<_> = run.steps.iter().filter(|s| s.t > 2.0).collect();
    assert!(
        after
            .windows(2)
            .any(|w| w[0].robot.joints != w[1].robot.joints)
    );
}

#[test]
fn a_damaged_recording_line_is_named_with_its_field() {
    let dir = out("damaged");
    let seq = sag_skeleton::read_any(&fixture("synth/wave-hands-s2-000.sagseq")).unwrap();
    let run = replay(&seq, &ReplayOptions::default(), &dir).unwrap();
    let text = std::fs::read_to_string(dir.join("recording.jsonl")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    lines[2] = lines[2].replacen("\"t\":", "\"t\":\"soon\",\"x\":", 1);
    let err = parse_recording(lines.join("\n").as_bytes(), "rec.jsonl")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("rec.jsonl:3:"), "{err}");
    assert!(err.contains("string \"soon\""), "{err}");
    assert!(run.steps.len() > 3);
}

#[test]
fn without_an_agent_2_the_robot_stands_by_and_the_difference_is_null() {
    let mut seq = sag_skeleton::read_any(&fixture("synth/wave-hands-s2-000.sagseq")).unwrap();
    for s in &mut seq.agent2 {
        for j in sag_skeleton::Joint::ALL {
            s.clear(j);
        }
    }
    let run = replay(&seq, &ReplayOptions::default(), &out("no-agent-2")).unwrap();
    assert_eq!(run.summary.mean_joint_angle_difference, None);
    let json = serde_json::to_value(&run.summary).unwrap();
    assert!(json["mean_joint_angle_difference"].is_null());
    // It stands still, facing agent 1, 1.2 m away.
    let first = &run.steps[0].robot.base;
    let last = &run.steps.last().unwrap().robot.base;
    assert!((first[0] - last[0]).abs() < 1e-9 && (first[1] - last[1]).abs() < 1e-9);
    let pelvis = seq.agent1[0].get(sag_skeleton::Joint::SpineBase).unwrap();
    let d = glam::DVec2::new(pelvis.x - first[0], pelvis.y - first[1]);
    assert!((d.length() - 1.2).abs() < 1e-9);
    assert!(
        sag_dist::angle_diff(d.y.atan2(d.x), first[2]).abs() < 1e-9,
        "faces agent 1"
    );
}

#[test]
fn an_unfinished_recording_leaves_nothing_behind() {
    let dir = out("unfinished");
    let path = dir.join("recording.jsonl");
    let partial = dir.join("recording.jsonl.partial");
    let mut r = sag_sim::record::Recorder::create(&path).unwrap();
    r.push(&sag_sim::record::Step::default()).unwrap();
    assert!(partial.exists());
    drop(r);
    assert!(!partial.exists() && !path.exists());
    let mut r = sag_sim::record::Recorder::create(&path).unwrap();
    r.push(&sag_sim::record::Step::default()).unwrap();
    r.finish().unwrap();
    assert!(path.exists() && !partial.exists());
    assert_eq!(read_recording(&path).unwrap().len(), 1);
}
