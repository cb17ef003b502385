//! Segments the SBU Kinect Interaction recordings shipped in `fixtures/sbu`
//! into atomic-action interval proposals (Sec. VI-A), one person at a time,
//! and fits the potentials of two terms of the posterior on the result: the
//! log-normal duration prior of eq. 8 and the psi_3v hand-movement potential
//! of eq. 2, per interaction class.
//!
//! ```text
//! cargo run --release -p sag-examples --bin segment-sbu -- [DIR]
//! ```
#![allow(clippy::print_stdout)]

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use glam::DVec3;
use sag_dist::{LogNormal, Spherical3};
use sag_segment::{SegmentConfig, intervals};
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::datasets::sbu;
use sag_skeleton::{Agent, Joint};

#[derive(Parser)]
#[command(
    about = "Propose atomic-action intervals on SBU two-person recordings and fit duration and hand-movement potentials",
    long_about = "Reads every <set>/<class>/<seq>/skeleton_pos.txt below DIR (the SBU Kinect Interaction layout) \
                  into the z-up world frame, fills short tracking gaps, finds turning points of each person's \
                  elbow and hand trajectories with sag-segment, prints the intervals, and fits per class a \
                  log-normal to the interval durations and the psi_3v potential (Weibull length, von Mises \
                  angles) to the right-hand movement over each interval."
)]
struct Args {
    /// Dataset folder in the SBU layout.
    #[arg(default_value = "fixtures/sbu")]
    dir: PathBuf,
    /// Print only the per-class summary, not every sequence.
    #[arg(long)]
    quiet: bool,
}

/// The joints whose coordinates are segmented: elbows and hands.
const ARM_JOINTS: [Joint; 4] = [
    Joint::ElbowLeft,
    Joint::HandLeft,
    Joint::ElbowRight,
    Joint::HandRight,
];

#[derive(Default)]
struct ClassSummary {
    sequences: usize,
    durations: Vec<f64>,
    hand_moves: Vec<DVec3>,
}

fn run(args: &Args) -> Result<(), String> {
    let cfg = SegmentConfig::default();
    let mut seqs = sbu::read(&args.dir).map_err(|e| e.to_string())?;
    if seqs.is_empty() {
        return Err(format!(
            "{}: no skeleton_pos.txt files found",
            args.dir.display()
        ));
    }
    let mut classes: BTreeMap<String, ClassSummary> = BTreeMap::new();
    for seq in &mut seqs {
        clean(seq, &{
            let mut value = CleanConfig::default();
            value.sigma = 0.0;
            value
        })
        .map_err(|e| e.to_string())?;
        let summary = classes.entry(seq.meta.category.clone()).or_default();
        summary.sequences += 1;
        for agent in [Agent::One, Agent::Two] {
            let frames = seq.agent(agent);
            let coords = |j: Joint, axis: usize| -> Result<Vec<f64>, String> {
                frames
                    .iter()
                    .enumerate()
                    .map(|(f, s)| {
                        s.get(j).map(|p| p[axis]).ok_or_else(|| {
                            format!("{}: frame {f}: {} missing", seq.meta.name, j.name())
                        })
                    })
                    .collect()
            };
            let mut channels = Vec::new();
            for j in ARM_JOINTS {
                for axis in 0..3 {
                    channels.push(coords(j, axis)?);
                }
            }
            let refs: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
            let iv = intervals(&refs, &cfg).map_err(|e| format!("{}: {e}", seq.meta.name))?;
            for r in &iv {
                summary.durations.push(r.len() as f64 / seq.fps);
                let hand = |f: usize| frames[f].get(Joint::HandRight).unwrap_or_default();
                summary.hand_moves.push(hand(r.end - 1) - hand(r.start));
            }
            if !args.quiet {
                let shown: Vec<String> = iv
                    .iter()
                    .map(|r| format!("{}..{}", r.start, r.end))
                    .collect();
                println!(
                    "{:<16} {:<18} agent {}  {:>3} frames  {} intervals: {}",
                    seq.meta.name,
                    seq.meta.category,
                    agent.index() + 1,
                    seq.len(),
                    iv.len(),
                    shown.join(" ")
                );
            }
        }
    }
    println!();
    println!(
        "per class (durations in s; right-hand movement over an interval in m, polar angle from up):"
    );
    for (class, s) in &classes {
        let dur = LogNormal::fit(&s.durations).map_err(|e| format!("{class}: durations: {e}"))?;
        let mov =
            Spherical3::fit(&s.hand_moves).map_err(|e| format!("{class}: hand movement: {e}"))?;
        println!(
            "{class:<18} {:>2} sequences {:>3} intervals | duration log-normal: median {:.2} s, sigma {:.2} | \
             hand movement psi_3v: mean length {:.3} m (Weibull shape {:.2}), polar {:.0} deg (kappa {:.1}), azimuth {:.0} deg (kappa {:.1})",
            s.sequences,
            s.durations.len(),
            dur.median(),
            dur.sigma(),
            mov.mean_length(),
            mov.radial.shape(),
            mov.polar.mu().to_degrees(),
            mov.polar.kappa(),
            mov.azimuth.mu().to_degrees(),
            mov.azimuth.kappa(),
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("segment-sbu: {e}");
            ExitCode::FAILURE
        }
    }
}
