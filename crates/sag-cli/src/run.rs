//! `sag run`: Alg. 1 under a learned grammar against a recorded human, in
//! the simulated Baxter behind the safety decorators, or on a Baxter and a
//! Kinect over ROS 1 (`--backend ros`, with the `ros` feature).

use std::path::{Path, PathBuf};

use sag_aog::Grammar;
use sag_run::{RunOptions, run_in_sim, write_outputs};

/// Where the robot runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Backend {
    /// The simulated Baxter, against a recording.
    Sim,
    /// A Baxter and a Kinect over ROS 1.
    Ros,
}

/// How the robot's candidate actions are scored on the statuses drawn for
/// them (`sag_infer::RobotMotionScore`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum RobotMotion {
    /// The log-likelihood plus the action's entropy, so that concentrated
    /// actions (standing still) do not outbid broad ones (waving) whatever
    /// the person does.
    Typicality,
    /// The log-likelihood as it is: the paper's posterior.
    Likelihood,
}

impl From<RobotMotion> for sag_infer::RobotMotionScore {
    fn from(m: RobotMotion) -> Self {
        match m {
            RobotMotion::Typicality => sag_infer::RobotMotionScore::Typicality,
            RobotMotion::Likelihood => sag_infer::RobotMotionScore::Likelihood,
        }
    }
}

/// How a new robot action's final state is drawn
/// (`sag_infer::StatusConfig::from_start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum FinalState {
    /// Given where the arm is: from the action's final and change terms
    /// together.
    FromStart,
    /// From the action's final terms alone, as Sec. VII-B reads.
    Terms,
}

/// How the robot samples and scores its candidates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sampling {
    pub(crate) seed: u64,
    pub(crate) samples: usize,
    pub(crate) robot_motion: RobotMotion,
    pub(crate) final_state: FinalState,
}

/// The backend and what it needs.
pub(crate) struct Where {
    pub(crate) backend: Backend,
    pub(crate) human: Option<PathBuf>,
    pub(crate) master: Option<String>,
    pub(crate) duration: f64,
}

/// Which grammar the robot runs.
pub(crate) enum Which<'a> {
    /// This one.
    One(&'a Path),
    /// The one the recogniser over this folder's grammars picks, once its
    /// probability reaches the threshold.
    Choose(&'a Path, f64),
    /// None given.
    None,
}

pub(crate) fn run(
    which: Which<'_>,
    place: &Where,
    out: &Path,
    [rate, control_rate]: [f64; 2],
    sampling: Sampling,
) -> Result<(), String> {
    let Sampling {
        seed,
        samples,
        robot_motion,
        final_state,
    } = sampling;
    if !(control_rate > 0.0) || !control_rate.is_finite() || control_rate > 1000.0 {
        return Err("--control-rate must be a number of ticks per second in (0, 1000]".into());
    }
    if !(rate > 0.0) || !rate.is_finite() || rate > control_rate {
        return Err(format!(
            "--rate must be a positive number of decisions per second, at most --control-rate ({control_rate})"
        ));
    }
    if samples == 0 {
        return Err("--samples must be at least 1".into());
    }
    let mut opts = RunOptions::default();
    opts.seed = seed;
    opts.runner.rate = rate;
    opts.runner.inference.period = 1.0 / control_rate;
    opts.runner.inference.samples = samples;
    opts.runner.inference.robot_motion = robot_motion.into();
    opts.runner.inference.status.from_start = final_state == FinalState::FromStart;
    let grammar = match which {
        Which::One(g) => g,
        Which::Choose(dir, threshold) => return choose(dir, threshold, place, &opts, out),
        Which::None => return Err("--grammar or --grammars is needed".into()),
    };
    let g = Grammar::read_file(grammar).map_err(|e| e.to_string())?;
    let human = match (place.backend, &place.human) {
        (Backend::Ros, _) => {
            if !(place.duration > 0.0) || !place.duration.is_finite() {
                return Err("--duration must be a positive number of seconds".into());
            }
            std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
            return on_ros(&g, place, &opts, out);
        }
        (Backend::Sim, Some(h)) => h,
        (Backend::Sim, None) => return Err("--human is needed with --backend sim".into()),
    };
    let seq = sag_skeleton::read_any(human).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let r = run_in_sim(&g, &seq, &opts, out).map_err(|e| e.to_string())?;
    write_outputs(&r.steps, opts.runner.inference.period, &r.summary, out)
        .map_err(|e| e.to_string())?;
    let s = &r.summary;
    say!(
        "{} under the {} grammar: {} decisions at {} per second over {:.2} s",
        human.display(),
        s.category,
        s.decisions,
        s.rate,
        s.duration
    );
    for line in s.outcome() {
        say!("{line}");
    }
    say!(
        "wrote {}/recording.jsonl, summary.json, run.svg, run.gif",
        out.display()
    );
    Ok(())
}

/// `sag run --grammars DIR --human FILE`: the chooser in the simulator.
fn choose(
    dir: &Path,
    threshold: f64,
    place: &Where,
    opts: &RunOptions,
    out: &Path,
) -> Result<(), String> {
    if !matches!(place.backend, Backend::Sim) {
        return Err("--grammars runs in the simulator only (--backend sim)".into());
    }
    if !(threshold > 0.0 && threshold <= 1.0) {
        return Err(format!("--threshold must be in (0, 1], got {threshold}"));
    }
    let Some(human) = &place.human else {
        return Err("--human is needed with --backend sim".into());
    };
    let (rec, _) = crate::recognize::load(dir)?;
    let grammars: Vec<Grammar> = (0..rec.names().len())
        .filter_map(|i| rec.grammar(i).cloned())
        .filter(|g| g.category != sag_infer::NONE)
        .collect();
    let seq = sag_skeleton::read_any(human).map_err(|e| e.to_string())?;
    let seq = sag_eval::recognition::prepared(&seq, &sag_learn::LearnConfig::default())
        .map_err(|e| e.to_string())?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let s = sag_run::run_choosing(rec, &grammars, &seq, opts, threshold, out)
        .map_err(|e| e.to_string())?;
    match &s.first_acting_at {
        Some(t) => say!(
            "{}: acted from {t:.2} s on; at the end on {} (the recording is labelled {})",
            human.display(),
            s.final_acting
                .as_deref()
                .unwrap_or("nothing (back to neutral)"),
            s.truth
        ),
        None => say!(
            "{}: no interaction reached {threshold}; the robot held its neutral pose (the recording is labelled {})",
            human.display(),
            s.truth
        ),
    }
    for (t, what, p) in &s.changes {
        say!(
            "  {t:.2} s: {} (p = {p:.2})",
            what.as_deref().unwrap_or("neutral")
        );
    }
    say!("wrote {}/recording.jsonl, summary.json", out.display());
    Ok(())
}

#[cfg(feature = "ros")]
fn on_ros(g: &Grammar, place: &Where, opts: &RunOptions, out: &Path) -> Result<(), String> {
    let mut settings = sag_ros::RosSettings::default();
    if let Some(m) = &place.master {
        settings.master_uri = m.clone();
    }
    let b = sag_kinematics::Baxter::load().map_err(|e| e.to_string())?;
    let names = [
        b.left.joint_names().to_vec(),
        b.right.joint_names().to_vec(),
    ];
    let driver =
        sag_ros::BaxterDriver::connect(settings.clone(), names).map_err(|e| e.to_string())?;
    let mut source = sag_ros::KinectSource::connect(settings, driver.base_handle())
        .map_err(|e| e.to_string())?;
    say!(
        "connected to {}: running the {} grammar for {} s",
        driver.settings().master_uri,
        g.category,
        place.duration
    );
    let s = sag_run::run_live(g, &mut source, driver, opts, place.duration, out)
        .map_err(|e| e.to_string())?;
    say!(
        "{} decisions over {:.1} s from {} frames of the human; the watchdog held the robot for {} ticks",
        s.decisions,
        s.duration,
        s.frames,
        s.watchdog_ticks
    );
    say!("wrote {}/recording.jsonl, summary.json", out.display());
    Ok(())
}

#[cfg(not(feature = "ros"))]
fn on_ros(_: &Grammar, place: &Where, _: &RunOptions, _: &Path) -> Result<(), String> {
    Err(format!(
        "this sag was built without ROS, so it cannot reach {}: build it with `--features ros` (cargo install --path crates/sag-cli --features ros)",
        place.master.as_deref().unwrap_or("a ROS master")
    ))
}
