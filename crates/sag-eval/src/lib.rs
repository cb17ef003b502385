//! # sag-eval: the paper's evaluation (Sec. VIII, Table II)
//!
//! Experiment 1 of the paper, rerunnable: every method is trained on the
//! training recordings of an interaction (both agents, no labels), then run
//! against agent 1 of each held-out recording in the simulated Baxter
//! behind the safety decorators, and scored the same way from what the
//! simulator recorded ([`metric`]): the mean joint-angle difference to the
//! recorded agent 2 over `(s0, s1, e0, e1)` of both arms (the paper's
//! measure), whether the interaction's purpose was reached (read off the
//! recorded agent 2: the hands it held or approached, the cup taken),
//! smoothness (mean squared joint jerk), the smallest clearance, the
//! limiters' interventions and the decision times. Methods sit behind one
//! trait, [`Method`], so that a user adds theirs: [`Sag`] (Alg. 1), [`B1`]
//! (the paper's first baseline: agent 2 synthesised from the limbs' end
//! positions), [`B2`] (the second: sag's base poses and hand positions, the
//! arms moved by inverse kinematics and RRT-connect, planned offline),
//! [`ProMp`] (Interaction ProMP: what a practitioner would
//! pick instead of a grammar), [`Replay`] (agent 2's own angles through the controller: the floor the
//! controller allows) and the trivial references of [`reference`](mod@reference)
//! ([`StaticMean`], [`MeanTrajectory`], [`CopyHuman`]). [`report`] turns the
//! scores into `results.json`, `results.csv` and a Markdown table in the
//! layout of Table II; [`plot`] draws them (plotters, SVG). [`recognition`]
//! measures which interaction the recogniser picks (`sag eval
//! --recognize`): accuracy against the fraction observed, confusion,
//! reliability.
//!
//! Depends on: `sag-run` (Alg. 1 in the simulator), `sag-infer` (its
//! decisions, which B2 plans from), `sag-sim` (the tracking loop the
//! references use, the recorder), `sag-learn` (the
//! grammar `sag` is trained with), `sag-synth` (Sec. VIII's split of the
//! synthetic corpus), `sag-skeleton`, `sag-kinematics` (the robot's hands,
//! for the purpose), `sag-control` (the modes), `sag-hal`, `sag-dist`,
//! `rayon` (recordings in parallel), `faer` (ProMP's linear algebra),
//! `rrt` (B2's RRT-connect), `rand` and `rand_xoshiro` (its seeded draws),
//! `plotters` (SVG only), `serde`.
//! Must never depend on: a middleware or a renderer of its own, nor the
//! command line (`sag eval` is `sag-cli`'s).

pub mod b1;
pub mod b2;
pub mod methods;
pub mod metric;
pub mod plot;
pub mod promp;
pub mod recognition;
pub mod reference;
pub mod report;

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use sag_run::percentile;
use sag_sim::replay::{agent2_grounding, frame_at};
use sag_skeleton::Sequence;
use serde::{Deserialize, Serialize};

pub use b1::B1;
pub use b2::B2;
pub use methods::{Method, Replay, Sag, Trial};
pub use metric::{Purpose, mean_joint_angle_difference, mean_squared_jerk, purpose, reached};
pub use promp::ProMp;
pub use reference::{CopyHuman, MeanTrajectory, StaticMean};
pub use report::{CategoryResults, MethodResults, Results, summarise};

/// What can go wrong in an evaluation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A recording, or something read from one, that cannot be used.
    #[error("{what}: {why}")]
    Input {
        /// The recording or model.
        what: String,
        /// Why.
        why: String,
    },
    /// A method run before it was trained.
    #[error("method {0} was run before it was trained")]
    Untrained(&'static str),
    /// A training recording is also a test recording.
    #[error("recording {0} is in both the training and the test set")]
    Overlap(String),
    /// Writing results failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// The score of one method on one test recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// The interaction.
    pub category: String,
    /// The test recording.
    pub recording: String,
    /// The method.
    pub method: String,
    /// Mean absolute wrapped difference, radians, between the robot's
    /// measured `(s0, s1, e0, e1)` of both arms and agent 2's grounded
    /// angles at every control step (`None` without an agent 2).
    pub mean_joint_angle_difference: Option<f64>,
    /// Whether the run reached the recording's purpose (`None` when agent
    /// 2's recorded motion has none a distance can tell).
    pub success: Option<bool>,
    /// Mean squared joint jerk of the measured angles, rad^2 / s^6.
    pub mean_squared_jerk: Option<f64>,
    /// Smallest clearance seen, metres (`None` for a failed run).
    pub min_clearance: Option<f64>,
    /// Interventions of the position and velocity limiters (must be 0).
    pub limit_interventions: usize,
    /// Control steps at which the robot's own motion brought it within
    /// `d_safe` of the person, closer than it was
    /// ([`metric::robot_clearance`]; a person walking into a still robot
    /// does not count).
    pub robot_clearance_violations: usize,
    /// The deepest, metres, one control step of the robot's own motion
    /// took it into `d_safe` of the person (0 without a violation).
    pub robot_intrusion: f64,
    /// Median decision time, seconds (`None` for methods that decide
    /// nothing online).
    pub step_time_median_s: Option<f64>,
    /// Its 99th percentile.
    pub step_time_p99_s: Option<f64>,
    /// Offline planning time before the run, seconds.
    pub planning_seconds: f64,
    /// The mean joint-angle difference in each of [`plot::PLOT_BINS`] bins
    /// of the run's normalised time (`None` where a bin has no step to
    /// compare, or without an agent 2).
    #[serde(default)]
    pub difference_over_time: Vec<Option<f64>>,
    /// Why the run failed, when it did (the figures are then empty); the
    /// evaluation goes on with the other runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl Score {
    /// The score of a run that failed.
    pub fn failed(category: &str, recording: &str, method: &str, error: String) -> Score {
        Score {
            category: category.to_owned(),
            recording: recording.to_owned(),
            method: method.to_owned(),
            mean_joint_angle_difference: None,
            success: None,
            mean_squared_jerk: None,
            min_clearance: None,
            limit_interventions: 0,
            robot_clearance_violations: 0,
            robot_intrusion: 0.0,
            step_time_median_s: None,
            step_time_p99_s: None,
            planning_seconds: 0.0,
            difference_over_time: Vec::new(),
            error: Some(error),
        }
    }
}

/// Scores a trial of `method` against `seq` (its category `category`).
/// A recording whose agent 2 cannot be grounded whole (a joint lost for
/// longer than cleaning fills) has no joint-angle difference.
pub fn score(
    category: &str,
    method: &str,
    seq: &Sequence,
    trial: &Trial,
) -> Result<Score, EvalError> {
    let baxter = sag_kinematics::Baxter::load().map_err(|e| EvalError::Input {
        what: "the Baxter model".into(),
        why: e.to_string(),
    })?;
    let geometry = &sag_hal::RobotGeometry::baxter(&baxter).map_err(|e| EvalError::Input {
        what: "the Baxter model".into(),
        why: e.to_string(),
    })?;
    let g = agent2_grounding(seq).ok().flatten();
    let robot: Vec<metric::ArmAngles> = trial
        .steps
        .iter()
        .map(|s| {
            metric::robot_angles(s).ok_or_else(|| EvalError::Input {
                what: seq.meta.name.clone(),
                why: format!("the robot's arm joints are missing at t = {}", s.t),
            })
        })
        .collect::<Result<_, _>>()?;
    let reference: Option<Vec<metric::ArmAngles>> = g.as_ref().map(|g| {
        trial
            .steps
            .iter()
            .map(|s| g.agent2[frame_at(seq, s.t)].angles)
            .collect()
    });
    let mjad = reference
        .as_ref()
        .and_then(|r| mean_joint_angle_difference(&robot, r));
    let mut bins = vec![(0.0, 0usize); plot::PLOT_BINS];
    if let (Some(r), Some(first), Some(last)) =
        (&reference, trial.steps.first(), trial.steps.last())
    {
        let span = (last.t - first.t).max(1e-9);
        for ((s, a), b) in trial.steps.iter().zip(&robot).zip(r) {
            let k = reference::time_bin((s.t - first.t) / span, plot::PLOT_BINS);
            if let Some(d) = mean_joint_angle_difference(&[*a], &[*b]) {
                bins[k].0 += d;
                bins[k].1 += 1;
            }
        }
    }
    let difference_over_time = if reference.is_some() {
        bins.iter()
            .map(|&(sum, n)| (n > 0).then(|| sum / n as f64))
            .collect()
    } else {
        Vec::new()
    };
    let own = metric::robot_clearance(
        &trial.steps,
        seq,
        geometry,
        sag_control::Settings::default().d_safe,
    )?;
    let p = purpose(seq)?;
    let mut times = trial.decision_seconds.clone();
    times.sort_by(f64::total_cmp);
    Ok(Score {
        category: category.to_owned(),
        recording: seq.meta.name.clone(),
        method: method.to_owned(),
        mean_joint_angle_difference: mjad,
        success: metric::reached_by(&baxter, &p, &trial.steps, trial.cup_taken)?,
        mean_squared_jerk: mean_squared_jerk(&robot, trial.period),
        min_clearance: Some(trial.min_clearance),
        limit_interventions: trial
            .steps
            .iter()
            .flat_map(|s| &s.interventions)
            .filter(|i| i.by == "position_limit" || i.by == "velocity_limit")
            .count(),
        robot_clearance_violations: own.violations,
        robot_intrusion: own.intrusion,
        step_time_median_s: percentile(&times, 0.5),
        step_time_p99_s: percentile(&times, 0.99),
        planning_seconds: trial.planning_seconds,
        difference_over_time,
        error: None,
    })
}

/// One interaction's protocol: its training and test recordings.
#[derive(Debug, Clone)]
pub struct Split {
    /// The interaction (a grammar's category name).
    pub category: String,
    /// Recordings to train on.
    pub train: Vec<Sequence>,
    /// Recordings to test on.
    pub test: Vec<Sequence>,
}

impl Split {
    /// Checks that no test recording is a training one (by name, and by
    /// content).
    pub fn check(&self) -> Result<(), EvalError> {
        for t in &self.test {
            if self
                .train
                .iter()
                .any(|s| s.meta.name == t.meta.name || s == t)
            {
                return Err(EvalError::Overlap(t.meta.name.clone()));
            }
        }
        Ok(())
    }
}

/// Sec. VIII's split of the synthetic corpus for `category` at `seed`
/// (`sag_synth::protocol_split`): 3/4 of scenario 1 (scenario 2 for Wave
/// Hands) to train, every other recording to test; `limit` keeps that many
/// test recordings spread evenly over the list (every one when `None`).
pub fn synthetic_split(
    category: sag_synth::Category,
    seed: u64,
    limit: Option<usize>,
) -> Result<Split, EvalError> {
    let (train, test) = sag_synth::protocol_split(category);
    let picks: Vec<_> = match limit {
        Some(n) if n < test.len() => (0..n).map(|k| test[k * test.len() / n]).collect(),
        _ => test,
    };
    let make = |ids: &[sag_synth::RecordingId]| -> Result<Vec<Sequence>, EvalError> {
        ids.iter()
            .map(|&(c, s, i)| {
                sag_synth::generate(c, s, i, seed, &sag_synth::SynthConfig::default()).map_err(
                    |e| EvalError::Input {
                        what: format!("{}-s{s}-{i:03}", c.name()),
                        why: e.to_string(),
                    },
                )
            })
            .collect()
    };
    let split = Split {
        category: category.name().to_owned(),
        train: make(&train)?,
        test: make(&picks)?,
    };
    split.check()?;
    Ok(split)
}

/// Trains every method of `methods` on `split.train` and runs each against
/// every test recording (recordings in parallel), the runs' files under
/// `dir/RECORDING/METHOD/`. Scores in test order, then method order. A
/// run that fails is scored as failed ([`Score::error`]) and the others go
/// on. `progress` is told each finished run.
pub fn evaluate(
    split: &Split,
    methods: &mut [Box<dyn Method>],
    seed: u64,
    dir: &Path,
    progress: &(dyn Fn(&Score) + Sync),
) -> Result<Vec<Score>, EvalError> {
    split.check()?;
    for m in methods.iter_mut() {
        m.train(&split.category, &split.train, seed)?;
    }
    let methods: &[Box<dyn Method>] = methods;
    let per_recording: Vec<Result<Vec<Score>, EvalError>> = split
        .test
        .par_iter()
        .map(|seq| {
            methods
                .iter()
                .map(|m| {
                    let out = dir.join(&seq.meta.name).join(m.name());
                    std::fs::create_dir_all(&out).map_err(|source| EvalError::Io {
                        path: out.clone(),
                        source,
                    })?;
                    let s = m
                        .run(seq, &out, seed)
                        .and_then(|trial| score(&split.category, m.name(), seq, &trial))
                        .unwrap_or_else(|e| {
                            Score::failed(&split.category, &seq.meta.name, m.name(), e.to_string())
                        });
                    progress(&s);
                    Ok(s)
                })
                .collect()
        })
        .collect();
    let mut out = Vec::new();
    for r in per_recording {
        out.extend(r?);
    }
    Ok(out)
}

/// The methods of the evaluation, in the order of the results: `sag`,
/// `b1`, `promp`, `replay`, `static-mean`, `mean-trajectory`, `copy-human`.
pub fn default_methods() -> Vec<Box<dyn Method>> {
    vec![
        Box::new(Sag::default()),
        Box::new(B1::default()),
        Box::new(B2::default()),
        Box::new(ProMp::default()),
        Box::new(Replay::default()),
        Box::new(StaticMean::default()),
        Box::new(MeanTrajectory::default()),
        Box::new(CopyHuman::default()),
    ]
}
