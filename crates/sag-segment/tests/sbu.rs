//! Turning points on the real two-person Kinect recordings in `fixtures/sbu`
//! (SBU Kinect Interaction, Yun et al. 2012; see fixtures/sbu/README.md).
//!
//! Channels: the x, y, z of both elbows and both hands of one person, raw
//! normalised coordinates (the dataset's conversion to millimetres is affine
//! per axis, and the segmentation is invariant to affine changes of a
//! channel, so the result is the same in millimetres).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use sag_segment::{SegmentConfig, intervals};

fn sequences() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sbu");
    let mut out = Vec::new();
    for set in std::fs::read_dir(&root).unwrap() {
        let set = set.unwrap().path();
        if !set.is_dir() {
            continue;
        }
        for class in std::fs::read_dir(&set).unwrap() {
            for seq in std::fs::read_dir(class.unwrap().path()).unwrap() {
                out.push(seq.unwrap().path().join("skeleton_pos.txt"));
            }
        }
    }
    out.sort();
    out
}

/// Rows of 91 numbers: frame, then 15 joints x 3 for person A, then for B.
fn read(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let row: Vec<f64> = l.split(',').map(|v| v.trim().parse().unwrap()).collect();
            assert_eq!(row.len(), 91, "{}", path.display());
            row
        })
        .collect()
}

/// Elbows and hands (OpenNI joints 5, 6, 8, 9) of person `p` (0 = A, 1 = B), in mm.
fn arm_channels(rows: &[Vec<f64>], p: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for joint in [5usize, 6, 8, 9] {
        for axis in 0..3 {
            let col = 1 + p * 45 + (joint - 1) * 3 + axis;
            out.push(
                rows.iter()
                    .map(|r| match axis {
                        0 => 1280.0 - 2560.0 * r[col],
                        1 => 960.0 - 1920.0 * r[col],
                        _ => r[col] * 10000.0 / 7.8125,
                    })
                    .collect(),
            );
        }
    }
    out
}

/// Path length of the hands, mm.
fn hand_travel(ch: &[Vec<f64>]) -> f64 {
    let mut total = 0.0;
    for hand in [1usize, 3] {
        let (x, y, z) = (&ch[hand * 3], &ch[hand * 3 + 1], &ch[hand * 3 + 2]);
        for t in 1..x.len() {
            total +=
                ((x[t] - x[t - 1]).powi(2) + (y[t] - y[t - 1]).powi(2) + (z[t] - z[t - 1]).powi(2))
                    .sqrt();
        }
    }
    total
}

#[test]
fn proposes_sensible_intervals_on_real_recordings() {
    let cfg = SegmentConfig::default();
    let files = sequences();
    assert_eq!(files.len(), 28, "the fixture holds 28 sequences");
    let mut moving = 0;
    let mut with_points = 0;
    let mut total_intervals = 0;
    for f in &files {
        let rows = read(f);
        for p in 0..2 {
            let ch = arm_channels(&rows, p);
            let refs: Vec<&[f64]> = ch.iter().map(|c| c.as_slice()).collect();
            let iv = intervals(&refs, &cfg).unwrap();
            let len = rows.len();
            assert_eq!(iv.first().unwrap().start, 0);
            assert_eq!(iv.last().unwrap().end, len);
            assert!(
                iv.iter().all(|r| r.len() >= cfg.min_interval),
                "{}: {iv:?}",
                f.display()
            );
            let travel = hand_travel(&ch);
            if travel > 300.0 {
                moving += 1;
                if iv.len() > 1 {
                    with_points += 1;
                }
            }
            total_intervals += iv.len();
            eprintln!(
                "{} person {} ({} frames, hands travel {:.0} mm): {:?}",
                f.strip_prefix(f.ancestors().nth(4).unwrap())
                    .unwrap()
                    .display(),
                ["A", "B"][p],
                len,
                travel,
                iv
            );
        }
    }
    eprintln!(
        "{moving} moving person-sequences, {with_points} with at least one turning point; {total_intervals} intervals in all"
    );
    // Every person whose hands travel more than 30 cm gets at least one turning point.
    assert!(moving > 20);
    assert_eq!(with_points, moving);
}
