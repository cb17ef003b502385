//! Where the human comes from: [`SkeletonSource`] and its replay and dummy
//! implementations.

use glam::DVec3;
use sag_skeleton::{Agent, Sequence, Skeleton};

use crate::{Clock, HalError};

/// One frame of the human, in the world frame of `docs/conventions.md`.
#[derive(Debug, Clone, PartialEq)]
pub struct HumanFrame {
    /// When it was captured, seconds on the consumer's clock.
    pub t: f64,
    /// Agent 1, the human the robot interacts with.
    pub skeleton: Skeleton,
    /// The object's centre, if one is tracked and seen.
    pub object: Option<DVec3>,
}

/// A stream of [`HumanFrame`]s as they arrive.
pub trait SkeletonSource {
    /// The oldest frame that has arrived by `now` and was not yet delivered;
    /// `None` if there is none (yet). Never blocks.
    fn poll(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError>;

    /// When the next frame is expected, if the source knows (a replay
    /// does; a sensor may not). Used by [`SkeletonSource::wait`].
    fn next_due(&self) -> Option<f64> {
        None
    }

    /// Whether no frame will ever come again.
    fn is_finished(&self) -> bool {
        false
    }

    /// The newest frame that has arrived by `now`, dropping older
    /// undelivered ones: what a real-time consumer that fell behind wants.
    fn poll_latest(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError> {
        let mut last = None;
        while let Some(f) = self.poll(now)? {
            last = Some(f);
        }
        Ok(last)
    }

    /// Blocks on `clock` until a frame arrives or `deadline` passes
    /// (`Ok(None)`), sleeping until the next frame is due when the source
    /// knows, else in steps of a millisecond.
    fn wait(&mut self, clock: &dyn Clock, deadline: f64) -> Result<Option<HumanFrame>, HalError> {
        loop {
            let now = clock.now();
            if let Some(f) = self.poll(now)? {
                return Ok(Some(f));
            }
            if now >= deadline || self.is_finished() {
                return Ok(None);
            }
            let next = self.next_due().unwrap_or(now + 1e-3).max(now + 1e-6);
            clock.sleep_until(next.min(deadline));
        }
    }
}

impl<S: SkeletonSource + ?Sized> SkeletonSource for Box<S> {
    fn poll(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError> {
        (**self).poll(now)
    }
    fn next_due(&self) -> Option<f64> {
        (**self).next_due()
    }
    fn is_finished(&self) -> bool {
        (**self).is_finished()
    }
}

/// How a replay releases its frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// Each frame arrives at the start time plus its own timestamp (minus
    /// the first one's).
    RealTime,
    /// Every poll delivers the next frame, whatever the time: the consumer
    /// sets the pace (fast evaluation). Frames keep their own timestamps.
    AsFastAsAsked,
}

/// Agent 1 of a recorded [`Sequence`], replayed at its own timestamps.
#[derive(Debug, Clone)]
pub struct SequenceSource {
    seq: Sequence,
    pace: Pace,
    start: f64,
    next: usize,
}

impl SequenceSource {
    /// Replays `seq` from time `start` on the consumer's clock.
    pub fn new(seq: Sequence, pace: Pace, start: f64) -> Self {
        SequenceSource {
            seq,
            pace,
            start,
            next: 0,
        }
    }

    /// The sequence replayed.
    pub fn sequence(&self) -> &Sequence {
        &self.seq
    }

    /// When frame `k` arrives on the consumer's clock.
    pub fn arrival(&self, k: usize) -> Option<f64> {
        let t0 = *self.seq.timestamps.first()?;
        Some(self.start + self.seq.timestamps.get(k)? - t0)
    }

    /// How long the replay lasts, seconds (0 for one frame or none).
    pub fn duration(&self) -> f64 {
        match (self.seq.timestamps.first(), self.seq.timestamps.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }
}

impl SkeletonSource for SequenceSource {
    fn poll(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError> {
        let k = self.next;
        let Some(t) = self.arrival(k) else {
            return Ok(None);
        };
        if self.pace == Pace::RealTime && t > now {
            return Ok(None);
        }
        let Some(skeleton) = self.seq.agent(Agent::One).get(k) else {
            return Ok(None);
        };
        let object = self
            .seq
            .object
            .as_ref()
            .and_then(|o| o.get(k).copied().flatten());
        self.next += 1;
        Ok(Some(HumanFrame {
            t,
            skeleton: *skeleton,
            object,
        }))
    }
    fn next_due(&self) -> Option<f64> {
        self.arrival(self.next)
    }
    fn is_finished(&self) -> bool {
        self.next >= self.seq.len()
    }
}

/// The same skeleton every `period` seconds from time 0, for `frames`
/// frames (unbounded with `usize::MAX`).
#[derive(Debug, Clone)]
pub struct DummySource {
    /// The skeleton delivered.
    pub skeleton: Skeleton,
    /// The object delivered.
    pub object: Option<DVec3>,
    /// Seconds between frames.
    pub period: f64,
    /// Frames to deliver.
    pub frames: usize,
    sent: usize,
}

impl DummySource {
    /// A source of `frames` copies of `skeleton`, one every `period` seconds.
    pub fn new(skeleton: Skeleton, period: f64, frames: usize) -> Self {
        DummySource {
            skeleton,
            object: None,
            period,
            frames,
            sent: 0,
        }
    }
}

impl SkeletonSource for DummySource {
    fn poll(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError> {
        let t = self.sent as f64 * self.period;
        if self.sent >= self.frames || t > now {
            return Ok(None);
        }
        self.sent += 1;
        Ok(Some(HumanFrame {
            t,
            skeleton: self.skeleton,
            object: self.object,
        }))
    }
    fn next_due(&self) -> Option<f64> {
        (self.sent < self.frames).then_some(self.sent as f64 * self.period)
    }
    fn is_finished(&self) -> bool {
        self.sent >= self.frames
    }
}
