//! Alg. 1 in the simulator without a given interaction (`sag run
//! --grammars`): the robot in a neutral pose until the recogniser is sure,
//! then the chosen grammar's loop, behind one safety stack.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_aog::Grammar;
use sag_control::ClarabelSqp;
use sag_hal::{ArmSide, Clock, Pace, RobotDriver, RobotGeometry, SequenceSource, SimClock};
use sag_infer::{Chooser, ChooserConfig, Inference, InteractionRecognizer, Runner};
use sag_kinematics::Baxter;
use sag_sim::record::{Recorder, RobotRecord, Step, human_record};
use sag_sim::replay::{agent2_grounding, start_arms};
use sag_sim::{NEUTRAL, SimBaxter, SimConfig};
use sag_skeleton::Sequence;
use serde::{Deserialize, Serialize};

use crate::{RunError, RunOptions, choice_record, planning_settings, runner_and_stack, start_pose};

/// What `sag run --grammars` did (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChoosingSummary {
    /// The recording.
    pub source: String,
    /// Its own interaction label.
    pub truth: String,
    /// The threshold an interaction's probability had to reach.
    pub threshold: f64,
    /// When the robot started acting, seconds (`null`: never).
    pub first_acting_at: Option<f64>,
    /// The interaction acted on at the end (`null`: neutral).
    pub final_acting: Option<String>,
    /// Every change of what the robot acted on: `[t, interaction or null,
    /// the probability of the recogniser's best option then]`.
    pub changes: Vec<(f64, Option<String>, f64)>,
    /// Decisions of Alg. 1 (pairs executed).
    pub decisions: usize,
    /// The largest change of any arm joint from one control tick to the
    /// next, radians (the arms never jump: the velocity limiter allows
    /// `v_max x period`).
    pub max_joint_step: f64,
    /// Control ticks.
    pub steps: usize,
}

/// Runs the chooser over `recognizer`'s interactions, each acted on with
/// its grammar of `grammars` (by category), against agent 1 of `seq` in
/// the simulator, the robot starting where agent 2 does (or in front of
/// agent 1), its arms in the neutral pose. Writes `out/recording.jsonl` and
/// `out/summary.json`.
pub fn run_choosing(
    recognizer: InteractionRecognizer,
    grammars: &[Grammar],
    seq: &Sequence,
    opts: &RunOptions,
    threshold: f64,
    out: &Path,
) -> Result<ChoosingSummary, RunError> {
    if seq.is_empty() {
        return Err(RunError::Input(format!("{}: no frames", seq.meta.name)));
    }
    let period = opts.runner.inference.period;
    let b = Baxter::load().map_err(sag_sim::SimError::from)?;
    let geometry = RobotGeometry::baxter(&b)?;
    let planning = planning_settings(opts)?;
    let clock = Arc::new(SimClock::starting_at(0.0));
    let g = agent2_grounding(seq).ok().flatten();
    let start = start_pose(g.as_ref(), seq)?;
    let mut sim = SimBaxter::new(&b, start, clock.clone(), SimConfig::default());
    let arms = start_arms(None, &geometry, planning.d_safe + 0.01)?;
    for side in ArmSide::BOTH {
        sim.set_arm(side, &arms[side.index()]);
    }
    // One loop per interaction, in the recogniser's order, sharing the
    // first one's human and heartbeat with the safety stack.
    let by_name: BTreeMap<&str, &Grammar> =
        grammars.iter().map(|g| (g.category.as_str(), g)).collect();
    let order: Vec<&Grammar> = recognizer
        .names()
        .iter()
        .filter(|n| n.as_str() != sag_infer::NONE)
        .map(|n| {
            by_name
                .get(n.as_str())
                .copied()
                .ok_or_else(|| RunError::Input(format!("no grammar of {n}")))
        })
        .collect::<Result<_, _>>()?;
    let Some(first) = order.first() else {
        return Err(RunError::Input("no interaction to choose from".into()));
    };
    let (runner0, mut robot) = runner_and_stack(
        first,
        &b,
        &geometry,
        sim,
        clock.clone(),
        opts,
        sag_hal::Watchdog::<sag_hal::DummyDriver, SimClock>::DEFAULT_TIMEOUT,
    )?;
    let (human, heartbeat) = (runner0.human(), runner0.heartbeat());
    let mut runners = vec![runner0];
    for gr in &order[1..] {
        let inference = Inference::new(
            (*gr).clone(),
            geometry.clone(),
            ClarabelSqp::new(planning),
            opts.runner.inference,
        )?;
        runners.push(Runner::sharing(
            inference,
            opts.runner.clone(),
            human.clone(),
            heartbeat.clone(),
        )?);
    }
    let neutral = [&b.left, &b.right].map(|c| {
        let mut q = NEUTRAL.to_vec();
        q.resize(c.dof(), 0.0);
        c.clamp(&mut q);
        q
    });
    let mut chooser = Chooser::new(recognizer, runners, ChooserConfig::new(threshold, neutral))?;
    let mut source = SequenceSource::new(seq.clone(), Pace::RealTime, 0.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed);
    let mut recorder = Recorder::create(&out.join("recording.jsonl"))?;
    let n_steps = (source.duration() / period).floor() as usize + 1;
    let mut summary = ChoosingSummary {
        source: seq.meta.name.clone(),
        truth: seq.meta.category.clone(),
        threshold,
        first_acting_at: None,
        final_acting: None,
        changes: Vec::new(),
        decisions: 0,
        max_joint_step: 0.0,
        steps: 0,
    };
    let mut before: Option<Vec<f64>> = None;
    for _ in 0..n_steps {
        let t = clock.now();
        let state = robot.state()?;
        let q: Vec<f64> = state
            .arms
            .iter()
            .flat_map(|a| a.position.iter().copied())
            .collect();
        if let Some(p) = &before {
            for (a, b) in p.iter().zip(&q) {
                summary.max_joint_step = summary.max_joint_step.max((a - b).abs());
            }
        }
        before = Some(q);
        let ct = chooser.tick(t, &mut source, &mut robot, &mut rng)?;
        if ct.acting != summary.final_acting {
            let best = ct.probabilities.iter().map(|p| p.1).fold(0.0, f64::max);
            summary.changes.push((t, ct.acting.clone(), best));
        }
        if ct.acting.is_some() && summary.first_acting_at.is_none() {
            summary.first_acting_at = Some(t);
        }
        summary.final_acting = ct.acting.clone();
        if ct.tick.choice.is_some() {
            summary.decisions += 1;
        }
        recorder.push(&Step {
            t,
            robot: RobotRecord::of(&state, robot.driver()),
            human: human_record(ct.tick.human.as_ref()),
            human_t: ct.tick.human.as_ref().map(|h| h.t),
            cup: None,
            interventions: ct.tick.interventions.clone(),
            choice: choice_record(&ct.tick),
        })?;
        summary.steps += 1;
        robot.driver_mut().advance(period);
    }
    recorder.finish()?;
    crate::write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}
