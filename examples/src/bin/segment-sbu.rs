//! Segments the SBU Kinect Interaction recordings shipped in `fixtures/sbu`
//! into atomic-action interval proposals (Sec. VI-A), one person at a time,
//! and fits the potentials of two terms of the posterior on the result: the
//! log-normal duration prior of eq. 8 and the psi_3v hand-movement potential
//! of eq. 2, per interaction class.
//!
//! ```text
//! cargo run --release -p sag-examples --bin segment-sbu -- [DIR]
//! ```
//!
//! Reading SBU files here is deliberately minimal (raw coordinates, no
//! cleaning); the full reader belongs to `sag-skeleton`.
#![allow(clippy::print_stdout)]

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use glam::DVec3;
use sag_dist::{LogNormal, Spherical3};
use sag_segment::{SegmentConfig, intervals};

/// Frames per second of the SBU recordings.
const FPS: f64 = 15.0;

#[derive(Parser)]
#[command(
    about = "Propose atomic-action intervals on SBU two-person recordings and fit duration and hand-movement potentials",
    long_about = "Reads every <set>/<class>/<seq>/skeleton_pos.txt below DIR (the SBU Kinect Interaction layout), \
                  finds turning points of each person's elbow and hand trajectories with sag-segment, prints the \
                  intervals, and fits per class a log-normal to the interval durations and the psi_3v potential \
                  (Weibull length, von Mises angles) to the right-hand movement over each interval."
)]
struct Args {
    /// Dataset folder in the SBU layout.
    #[arg(default_value = "fixtures/sbu")]
    dir: PathBuf,
    /// Print only the per-class summary, not every sequence.
    #[arg(long)]
    quiet: bool,
}

#[derive(Debug)]
struct Error(String);

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

fn class_name(code: &str) -> &str {
    match code {
        "01" => "approaching",
        "02" => "departing",
        "03" => "kicking",
        "04" => "pushing",
        "05" => "shaking hands",
        "06" => "hugging",
        "07" => "exchanging an object",
        "08" => "punching",
        _ => "unknown class",
    }
}

/// One recording: 15 joints per person per frame, millimetres in the sensor frame.
struct Recording {
    path: PathBuf,
    class: String,
    frames: Vec<[[DVec3; 15]; 2]>,
}

fn find_files(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).map_err(|e| Error(format!("{}: {e}", d.display())))?;
        for entry in entries {
            let path = entry
                .map_err(|e| Error(format!("{}: {e}", d.display())))?
                .path();
            if path.is_dir() {
                stack.push(path);
            } else if path.file_name().is_some_and(|n| n == "skeleton_pos.txt") {
                out.push(path);
            }
        }
    }
    out.sort();
    Ok(out)
}

fn read(path: &Path) -> Result<Recording, Error> {
    let text =
        std::fs::read_to_string(path).map_err(|e| Error(format!("{}: {e}", path.display())))?;
    let class = path
        .parent()
        .and_then(Path::parent)
        .and_then(Path::file_name)
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut frames = Vec::new();
    for (i, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != 91 {
            return Err(Error(format!(
                "{}:{}: expected 91 fields, found {}",
                path.display(),
                i + 1,
                fields.len()
            )));
        }
        let mut v = [0.0; 91];
        for (k, f) in fields.iter().enumerate() {
            v[k] = f
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    Error(format!(
                        "{}:{}: field {} ({f:?}) is not a finite number",
                        path.display(),
                        i + 1,
                        k + 1
                    ))
                })?;
        }
        let mut frame = [[DVec3::ZERO; 15]; 2];
        for (p, person) in frame.iter_mut().enumerate() {
            for (j, joint) in person.iter_mut().enumerate() {
                let c = 1 + p * 45 + j * 3;
                // The dataset's own conversion to millimetres.
                *joint = DVec3::new(
                    1280.0 - 2560.0 * v[c],
                    960.0 - 1920.0 * v[c + 1],
                    v[c + 2] * 10000.0 / 7.8125,
                );
            }
        }
        frames.push(frame);
    }
    if frames.is_empty() {
        return Err(Error(format!("{}: no frames", path.display())));
    }
    Ok(Recording {
        path: path.to_path_buf(),
        class,
        frames,
    })
}

/// OpenNI joints (0-based): 4 left elbow, 5 left hand, 7 right elbow, 8 right hand.
const ARM_JOINTS: [usize; 4] = [4, 5, 7, 8];
const RIGHT_HAND: usize = 8;

#[derive(Default)]
struct ClassSummary {
    sequences: usize,
    durations: Vec<f64>,
    hand_moves: Vec<DVec3>,
}

fn run(args: &Args) -> Result<(), Error> {
    let cfg = SegmentConfig::default();
    let files = find_files(&args.dir)?;
    if files.is_empty() {
        return Err(Error(format!(
            "{}: no skeleton_pos.txt files found",
            args.dir.display()
        )));
    }
    let mut classes: BTreeMap<String, ClassSummary> = BTreeMap::new();
    for f in &files {
        let rec = read(f)?;
        let summary = classes.entry(rec.class.clone()).or_default();
        summary.sequences += 1;
        for p in 0..2 {
            let channels: Vec<Vec<f64>> = ARM_JOINTS
                .iter()
                .flat_map(|&j| (0..3).map(move |a| (j, a)))
                .map(|(j, a)| rec.frames.iter().map(|fr| fr[p][j][a]).collect())
                .collect();
            let refs: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
            let iv = intervals(&refs, &cfg)
                .map_err(|e| Error(format!("{}: {e}", rec.path.display())))?;
            for r in &iv {
                summary.durations.push(r.len() as f64 / FPS);
                let start = rec.frames[r.start][p][RIGHT_HAND];
                let end = rec.frames[r.end - 1][p][RIGHT_HAND];
                summary.hand_moves.push((end - start) / 1000.0);
            }
            if !args.quiet {
                let shown: Vec<String> = iv
                    .iter()
                    .map(|r| format!("{}..{}", r.start, r.end))
                    .collect();
                println!(
                    "{:<40} person {}  {:>3} frames  {} intervals: {}",
                    rec.path
                        .strip_prefix(&args.dir)
                        .unwrap_or(&rec.path)
                        .display(),
                    ["A", "B"][p],
                    rec.frames.len(),
                    iv.len(),
                    shown.join(" ")
                );
            }
        }
    }
    println!();
    println!("per class (durations in s, hand movement of the right hand over an interval in m):");
    for (code, s) in &classes {
        let dur = LogNormal::fit(&s.durations)
            .map_err(|e| Error(format!("class {code}: durations: {e}")))?;
        let mov = Spherical3::fit(&s.hand_moves)
            .map_err(|e| Error(format!("class {code}: hand movement: {e}")))?;
        println!(
            "{code} {:<22} {:>2} sequences {:>3} intervals | duration log-normal: median {:.2} s, sigma {:.2} | \
             hand movement psi_3v: mean length {:.3} m (Weibull shape {:.2}), polar {:.0} deg (kappa {:.1}), azimuth {:.0} deg (kappa {:.1})",
            class_name(code),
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
