//! The recorder: one JSON object per simulation step (`recording.jsonl`,
//! see `docs/formats.md`), written as the run goes and read back.

use std::collections::BTreeMap;
use std::io::{BufRead, BufWriter, Write};
use std::path::{Path, PathBuf};

use sag_hal::{ArmSide, HumanFrame, Intervention, RobotState};
use sag_skeleton::Joint;
use serde::{Deserialize, Serialize};

use crate::SimError;

/// The robot at one step.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RobotRecord {
    /// Measured positions by URDF joint name, radians.
    pub joints: BTreeMap<String, f64>,
    /// The targets the robot last received (after the decorators), by name.
    pub commanded: BTreeMap<String, f64>,
    /// `[x, y, yaw]` of the base in the world.
    pub base: [f64; 3],
}

impl RobotRecord {
    /// The record of `state` as measured, with no targets (a robot that
    /// does not say what it was told).
    pub fn measured(state: &RobotState) -> Self {
        RobotRecord {
            joints: state
                .arms
                .iter()
                .flat_map(|a| a.names.iter().cloned().zip(a.position.iter().copied()))
                .collect(),
            commanded: BTreeMap::new(),
            base: [state.base.x, state.base.y, state.base.yaw],
        }
    }

    /// The record of `state`, with the targets `sim` last received.
    pub fn of(state: &RobotState, sim: &crate::SimBaxter) -> Self {
        let mut r = RobotRecord::measured(state);
        for side in ArmSide::BOTH {
            let (names, targets) = sim.commanded(side);
            for (n, v) in names.iter().zip(targets) {
                r.commanded.insert(n.clone(), *v);
            }
        }
        r
    }
}

/// The human's joints by name, world frame, from the latest frame (empty
/// while none is seen): [`Step::human`].
pub fn human_record(frame: Option<&HumanFrame>) -> BTreeMap<String, [f64; 3]> {
    frame
        .map(|f| {
            Joint::ALL
                .iter()
                .filter_map(|&j| {
                    f.skeleton
                        .get(j)
                        .filter(|p| p.is_finite())
                        .map(|p| (j.name().to_owned(), p.to_array()))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// One step of a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Step {
    /// Time, seconds.
    pub t: f64,
    /// The robot.
    pub robot: RobotRecord,
    /// The human's joints by name, world frame (empty while none is seen).
    pub human: BTreeMap<String, [f64; 3]>,
    /// When the human's frame above arrived, on the run's clock (absent
    /// while none is seen): `t - human_t` is how old it was at this step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub human_t: Option<f64>,
    /// The cup's centre, if there is a cup.
    pub cup: Option<[f64; 3]>,
    /// What the safety decorators changed at this step.
    pub interventions: Vec<Intervention>,
    /// What the controller that drove the run decided at this step, as it
    /// reports it (`sag run` writes Alg. 1's choice: `j`, `s1`, `s2`,
    /// `mode`, `log_posterior`, ..., or `hold` with the reason). Absent in
    /// replays and between decisions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choice: Option<serde_json::Value>,
}

/// Writes steps to a JSON-lines file. The file appears under its name only
/// when [`Recorder::finish`] succeeds: until then it is `NAME.partial`, and a
/// recorder dropped unfinished (a run that failed) removes it, so nothing
/// half-written is left.
#[derive(Debug)]
pub struct Recorder {
    out: BufWriter<std::fs::File>,
    partial: PathBuf,
    path: PathBuf,
    finished: bool,
}

impl Recorder {
    /// Starts a recording at `path`.
    pub fn create(path: &Path) -> Result<Recorder, SimError> {
        let partial = path.with_extension("jsonl.partial");
        let file = std::fs::File::create(&partial).map_err(|e| io(&partial, e))?;
        Ok(Recorder {
            out: BufWriter::new(file),
            partial,
            path: path.to_owned(),
            finished: false,
        })
    }

    /// Appends a step.
    pub fn push(&mut self, step: &Step) -> Result<(), SimError> {
        serde_json::to_writer(&mut self.out, step).map_err(|e| SimError::Io {
            path: self.partial.display().to_string(),
            message: e.to_string(),
        })?;
        self.out.write_all(b"\n").map_err(|e| io(&self.partial, e))
    }

    /// Flushes and moves the file to its name.
    pub fn finish(mut self) -> Result<(), SimError> {
        self.out.flush().map_err(|e| io(&self.partial, e))?;
        std::fs::rename(&self.partial, &self.path).map_err(|e| io(&self.path, e))?;
        self.finished = true;
        Ok(())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if !self.finished {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

fn io(p: &Path, e: std::io::Error) -> SimError {
    SimError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    }
}

/// Reads a recording back; an error names the file, the line and serde's
/// account of the field.
pub fn read_recording(path: &Path) -> Result<Vec<Step>, SimError> {
    let f = std::fs::File::open(path).map_err(|e| io(path, e))?;
    parse_recording(std::io::BufReader::new(f), &path.display().to_string())
}

/// [`read_recording`] from any reader; `origin` names it in errors.
pub fn parse_recording<R: BufRead>(r: R, origin: &str) -> Result<Vec<Step>, SimError> {
    let mut steps = Vec::new();
    for (i, line) in r.lines().enumerate() {
        let line = line.map_err(|e| SimError::Io {
            path: origin.to_owned(),
            message: e.to_string(),
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let step: Step = serde_json::from_str(&line).map_err(|e| SimError::Parse {
            path: origin.to_owned(),
            line: i + 1,
            message: e.to_string(),
        })?;
        steps.push(step);
    }
    Ok(steps)
}
