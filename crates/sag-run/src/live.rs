//! Alg. 1 on a live robot: any [`RobotDriver`] and [`SkeletonSource`] (a
//! real Baxter and a Kinect over ROS, say), in real time on the wall clock,
//! behind the same safety decorators as the simulator.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_aog::Grammar;
use sag_hal::{
    ArmSide, Clock, DummyDriver, JointCommand, RobotDriver, RobotGeometry, SafetyStack, SimClock,
    SkeletonSource, Stepped, WallClock, Watchdog,
};
use sag_kinematics::Baxter;
use sag_sim::record::{Recorder, RobotRecord, Step, human_record};
use serde::{Deserialize, Serialize};

use crate::{RunError, RunOptions, percentile};

/// What a live run did (`summary.json` of `sag run --backend ros`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LiveSummary {
    /// The grammar's category.
    pub category: String,
    /// Seconds the loop ran.
    pub duration: f64,
    /// Control ticks.
    pub ticks: usize,
    /// Decisions of Alg. 1 (pairs executed).
    pub decisions: usize,
    /// Frames of the human received.
    pub frames: usize,
    /// Ticks at which the robot held, by reason.
    pub holds: BTreeMap<String, usize>,
    /// Ticks at which the watchdog held the robot (the skeleton stream or
    /// the commands stalled).
    pub watchdog_ticks: usize,
    /// Median and 99th percentile of a decision's time, seconds.
    pub step_time_median_s: f64,
    /// See `step_time_median_s`.
    pub step_time_p99_s: f64,
    /// Ticks that started later than their period (the loop fell behind).
    pub late_ticks: usize,
    /// The UNIX time, seconds, at which the run's clock read 0: the times
    /// of `recording.jsonl` (`t`, `human_t`) plus this are wall-clock
    /// times, comparable with other programs' on the same machine.
    pub clock_epoch_unix_s: f64,
}

/// Runs Alg. 1 under `grammar` for `duration` seconds of wall-clock time:
/// every control period, the human's newest frame from `source`, a tick of
/// the [`Runner`](sag_infer::Runner), commands through the
/// [`SafetyStack`](sag_hal::SafetyStack) around `driver` (Baxter's limits,
/// the collision guard, the watchdog that holds the robot when the
/// skeleton stream stalls: it triggers one control period before Baxter's
/// 0.2 s, since a streaming driver takes that period to reach the hold).
/// The robot is enabled first and held where it is at the end. Writes
/// `out/recording.jsonl` (as `sag run`'s) and `out/summary.json`, and
/// returns the summary. Unlike [`sag_infer::run`], each tick records the
/// robot as measured.
pub fn run_live<D: RobotDriver>(
    grammar: &Grammar,
    source: &mut dyn SkeletonSource,
    driver: D,
    opts: &RunOptions,
    duration: f64,
    out: &Path,
) -> Result<LiveSummary, RunError> {
    let period = opts.runner.inference.period;
    let clock = Arc::new(WallClock::new());
    let epoch = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
        - clock.now();
    let start = Instant::now();
    let mut next = start;
    drive(
        grammar,
        source,
        driver,
        clock,
        epoch,
        opts,
        // A driver that streams interpolates towards the watchdog's hold
        // over one control period: it triggers that much earlier, so that
        // the robot is held within Baxter's 0.2 s.
        Watchdog::<DummyDriver, WallClock>::DEFAULT_TIMEOUT - period,
        duration,
        out,
        |_| {
            next += Duration::from_secs_f64(period);
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
                Ok(false)
            } else {
                Ok(true)
            }
        },
    )
}

/// Runs Alg. 1 as [`run_live`] does, but on the robot's time: after each
/// tick the robot is advanced by one control period ([`Stepped`]) and the
/// loop's clock is set to the time the robot then reports. A seeded run is
/// the same however long each step took, on any [`Stepped`] driver: the
/// simulator itself, or the simulator served over ROS and driven by
/// `sag-ros` in lock step, which is how the ROS backend is checked
/// against the simulator command for command. `duration` is in the
/// robot's seconds; the watchdog has Baxter's 0.2 s (nothing streams);
/// `clock_epoch_unix_s` is 0.
pub fn run_stepped<D: Stepped>(
    grammar: &Grammar,
    source: &mut dyn SkeletonSource,
    mut driver: D,
    opts: &RunOptions,
    duration: f64,
    out: &Path,
) -> Result<LiveSummary, RunError> {
    let period = opts.runner.inference.period;
    let clock = Arc::new(SimClock::starting_at(driver.state()?.t));
    let c = clock.clone();
    drive(
        grammar,
        source,
        driver,
        clock,
        0.0,
        opts,
        Watchdog::<DummyDriver, SimClock>::DEFAULT_TIMEOUT,
        duration,
        out,
        move |robot| {
            robot.driver_mut().advance(period)?;
            c.set(robot.driver_mut().state()?.t);
            Ok(false)
        },
    )
}

/// The loop both share: ticks until `clock` has run `duration`, calling
/// `pace` after each (true: the tick was late).
#[allow(clippy::too_many_arguments)]
fn drive<D: RobotDriver, C: Clock + Send + Sync + 'static>(
    grammar: &Grammar,
    source: &mut dyn SkeletonSource,
    driver: D,
    clock: Arc<C>,
    clock_epoch_unix_s: f64,
    opts: &RunOptions,
    watchdog_timeout: f64,
    duration: f64,
    out: &Path,
    mut pace: impl FnMut(&mut SafetyStack<D, Arc<C>>) -> Result<bool, RunError>,
) -> Result<LiveSummary, RunError> {
    if !(duration > 0.0) || !duration.is_finite() {
        return Err(RunError::Input("the duration must be positive".into()));
    }
    let b = Baxter::load().map_err(sag_sim::SimError::from)?;
    let geometry = RobotGeometry::baxter(&b)?;
    let (mut runner, mut robot) = crate::runner_and_stack(
        grammar,
        &b,
        &geometry,
        driver,
        clock.clone(),
        opts,
        watchdog_timeout,
    )?;
    robot.enable()?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed);
    let mut recorder = Recorder::create(&out.join("recording.jsonl"))?;
    let mut summary = LiveSummary {
        category: grammar.category.clone(),
        duration: 0.0,
        ticks: 0,
        decisions: 0,
        frames: 0,
        holds: BTreeMap::new(),
        watchdog_ticks: 0,
        step_time_median_s: 0.0,
        step_time_p99_s: 0.0,
        late_ticks: 0,
        clock_epoch_unix_s,
    };
    let mut times = Vec::new();
    let mut last_frame = None;
    let t0 = clock.now();
    while clock.now() - t0 < duration {
        let t = clock.now();
        let state = robot.state()?;
        let tick = runner.tick(t, source, &mut robot, &mut rng)?;
        summary.ticks += 1;
        if robot.is_holding() {
            summary.watchdog_ticks += 1;
        }
        if let Some(s) = tick.step_seconds {
            times.push(s);
        }
        if tick.choice.is_some() {
            summary.decisions += 1;
        }
        if let Some(why) = &tick.hold {
            *summary.holds.entry(why.clone()).or_default() += 1;
        }
        let frame_t = tick.human.as_ref().map(|h| h.t.to_bits());
        if frame_t.is_some() && frame_t != last_frame {
            summary.frames += 1;
            last_frame = frame_t;
        }
        recorder.push(&Step {
            t,
            robot: RobotRecord::measured(&state),
            human: human_record(tick.human.as_ref()),
            human_t: tick.human.as_ref().map(|h| h.t),
            cup: None,
            interventions: tick.interventions.clone(),
            choice: crate::choice_record(&tick),
        })?;
        if pace(&mut robot)? {
            summary.late_ticks += 1;
        }
    }
    // Hold where the arms are.
    if let Ok(state) = robot.state() {
        for side in ArmSide::BOTH {
            let _ = robot.command_joints(&JointCommand::hold(side, state.arm(side)));
        }
    }
    recorder.finish()?;
    summary.duration = clock.now() - t0;
    times.sort_by(f64::total_cmp);
    summary.step_time_median_s = percentile(&times, 0.5).unwrap_or(0.0);
    summary.step_time_p99_s = percentile(&times, 0.99).unwrap_or(0.0);
    crate::write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}
