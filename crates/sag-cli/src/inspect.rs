//! `sag inspect`: a summary of each recording.

use std::path::{Path, PathBuf};

use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::grounding::{GroundingConfig, ground};
use sag_skeleton::{Joint, Sequence, Tracking, read_any};
use serde::Serialize;

/// Every readable recording below `dir`, sorted.
pub(crate) fn find(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).map_err(|e| format!("{}: {e}", d.display()))?;
        for e in entries {
            let p = e.map_err(|e| format!("{}: {e}", d.display()))?.path();
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if p.is_dir() {
                stack.push(p);
            } else if name == "skeleton_pos.txt"
                || name.ends_with(".skeleton")
                || name.ends_with(".sagseq")
            {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

#[derive(Serialize)]
struct Bone {
    bone: String,
    median_m: f64,
    /// Interquartile range over the median.
    spread: f64,
}

#[derive(Serialize)]
struct AngleRange {
    agent: u8,
    angle: String,
    min_deg: f64,
    max_deg: f64,
}

#[derive(Serialize)]
struct HandPair {
    pair: String,
    min_distance_m: f64,
    at_frame: usize,
}

#[derive(Serialize)]
struct Grounding {
    angles: Vec<AngleRange>,
    hands: Vec<HandPair>,
    base_distance_first_m: f64,
    base_distance_last_m: f64,
    facing_first_deg: f64,
    facing_last_deg: f64,
}

#[derive(Serialize)]
struct Summary {
    file: String,
    name: String,
    category: String,
    source: String,
    frames: usize,
    fps: f64,
    duration_s: f64,
    joints: Vec<&'static str>,
    untracked_share: f64,
    has_object: bool,
    has_labels: bool,
    bones: Vec<Bone>,
    grounding: Result<Grounding, String>,
}

const BONES: [(&str, Joint, Joint); 6] = [
    ("upper arm left", Joint::ShoulderLeft, Joint::ElbowLeft),
    ("upper arm right", Joint::ShoulderRight, Joint::ElbowRight),
    ("forearm left", Joint::ElbowLeft, Joint::HandLeft),
    ("forearm right", Joint::ElbowRight, Joint::HandRight),
    ("shoulders", Joint::ShoulderLeft, Joint::ShoulderRight),
    ("hips", Joint::HipLeft, Joint::HipRight),
];

fn summarise(path: &Path, seq: &Sequence) -> Summary {
    let joints = seq.joints_present();
    let (mut untracked, mut total) = (0usize, 0usize);
    for s in seq.agent1.iter().chain(&seq.agent2) {
        for &j in &joints {
            total += 1;
            untracked += usize::from(s.joint(j).tracking != Tracking::Tracked);
        }
    }
    let mut bones = Vec::new();
    for (name, a, b) in BONES {
        let mut lens: Vec<f64> = seq
            .agent1
            .iter()
            .chain(&seq.agent2)
            .filter_map(|s| Some((s.get(a)? - s.get(b)?).length()))
            .collect();
        if lens.is_empty() {
            continue;
        }
        lens.sort_by(f64::total_cmp);
        let q = |p: f64| lens[((lens.len() - 1) as f64 * p).round() as usize];
        bones.push(Bone {
            bone: name.to_owned(),
            median_m: q(0.5),
            spread: (q(0.75) - q(0.25)) / q(0.5),
        });
    }
    Summary {
        file: path.display().to_string(),
        name: seq.meta.name.clone(),
        category: seq.meta.category.clone(),
        source: seq.meta.source.clone(),
        frames: seq.len(),
        fps: seq.fps,
        duration_s: seq.timestamps.last().copied().unwrap_or(0.0)
            - seq.timestamps.first().copied().unwrap_or(0.0),
        joints: joints.iter().map(|j| j.name()).collect(),
        untracked_share: if total > 0 {
            untracked as f64 / total as f64
        } else {
            0.0
        },
        has_object: seq.object.is_some(),
        has_labels: seq.labels.is_some(),
        bones,
        grounding: grounding(seq),
    }
}

fn grounding(seq: &Sequence) -> Result<Grounding, String> {
    let mut s = seq.clone();
    clean(&mut s, &CleanConfig::default()).map_err(|e| e.to_string())?;
    let g = ground(&s, &GroundingConfig::default()).map_err(|e| e.to_string())?;
    if g.is_empty() {
        return Err("no frames".into());
    }
    let mut angles = Vec::new();
    for (agent, frames) in [(1u8, &g.agent1), (2, &g.agent2)] {
        for (arm, side) in ["left", "right"].iter().enumerate() {
            for (k, name) in ["s0", "s1", "e0", "e1"].iter().enumerate() {
                let v = frames.iter().map(|f| f.angles[arm][k].to_degrees());
                let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                    (l.min(x), h.max(x))
                });
                angles.push(AngleRange {
                    agent,
                    angle: format!("{side} {name}"),
                    min_deg: lo,
                    max_deg: hi,
                });
            }
        }
    }
    let mut hands = Vec::new();
    for (l, ln) in ["left", "right"].iter().enumerate() {
        for (lp, lpn) in ["left", "right"].iter().enumerate() {
            let (at, d) = g
                .relations
                .iter()
                .enumerate()
                .map(|(f, r)| (f, r.d[l][lp].length()))
                .fold(
                    (0, f64::INFINITY),
                    |best, x| if x.1 < best.1 { x } else { best },
                );
            hands.push(HandPair {
                pair: format!("agent 1 {ln} - agent 2 {lpn}"),
                min_distance_m: d,
                at_frame: at,
            });
        }
    }
    let (first, last) = (&g.relations[0], &g.relations[g.len() - 1]);
    Ok(Grounding {
        angles,
        hands,
        base_distance_first_m: first.x.length(),
        base_distance_last_m: last.x.length(),
        facing_first_deg: first.o.to_degrees(),
        facing_last_deg: last.o.to_degrees(),
    })
}

fn print_text(s: &Summary) {
    say!("{} ({}): {}", s.name, s.category, s.file);
    say!("  source: {}", s.source);
    say!(
        "  {} frames at {} fps, {:.2} s; object: {}; labels: {}",
        s.frames,
        s.fps,
        s.duration_s,
        if s.has_object { "yes" } else { "no" },
        if s.has_labels { "yes" } else { "no" }
    );
    say!("  {} joints: {}", s.joints.len(), s.joints.join(" "));
    say!(
        "  untracked (inferred or missing) joint-frames: {:.1} %",
        100.0 * s.untracked_share
    );
    let bones: Vec<String> = s
        .bones
        .iter()
        .map(|b| {
            format!(
                "{} {:.3} m (+-{:.0} %)",
                b.bone,
                b.median_m,
                50.0 * b.spread
            )
        })
        .collect();
    say!(
        "  bones (median, half interquartile spread): {}",
        bones.join(", ")
    );
    match &s.grounding {
        Ok(g) => {
            for agent in [1u8, 2] {
                let row: Vec<String> = g
                    .angles
                    .iter()
                    .filter(|a| a.agent == agent)
                    .map(|a| format!("{} {:.0}..{:.0}", a.angle, a.min_deg, a.max_deg))
                    .collect();
                say!("  agent {agent} arm angles (deg): {}", row.join(", "));
            }
            let row: Vec<String> = g
                .hands
                .iter()
                .map(|h| {
                    format!(
                        "{} {:.3} m (frame {})",
                        h.pair, h.min_distance_m, h.at_frame
                    )
                })
                .collect();
            say!("  closest hands: {}", row.join("; "));
            say!(
                "  base distance {:.2} m -> {:.2} m; facing (agent 2 relative to agent 1) {:.0} deg -> {:.0} deg",
                g.base_distance_first_m,
                g.base_distance_last_m,
                g.facing_first_deg,
                g.facing_last_deg
            );
        }
        Err(e) => say!("  grounding unavailable: {e}"),
    }
}

pub(crate) fn run(paths: &[PathBuf], json: bool) -> Result<(), String> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let found = find(p)?;
            if found.is_empty() {
                return Err(format!("{}: no recordings found", p.display()));
            }
            files.extend(found);
        } else {
            files.push(p.clone());
        }
    }
    for f in &files {
        let seq = read_any(f).map_err(|e| e.to_string())?;
        let s = summarise(f, &seq);
        if json {
            say!("{}", serde_json::to_string(&s).map_err(|e| e.to_string())?);
        } else {
            print_text(&s);
        }
    }
    Ok(())
}
