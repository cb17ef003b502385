//! Fault injection: a [`SkeletonSource`] decorator for tests and
//! demonstrations.

use sag_hal::{HalError, HumanFrame, SkeletonSource};

/// One fault, in the consumer's time (seconds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// No frame arrives in `[at, at + duration)`; those frames are lost.
    Stall {
        /// Start.
        at: f64,
        /// Length.
        duration: f64,
    },
    /// Every `every`-th frame is lost (`every >= 2`).
    Drop {
        /// Period in frames.
        every: usize,
    },
    /// Frames arrive `by` seconds late (keeping their capture times).
    Delay {
        /// Lateness.
        by: f64,
    },
    /// Frames captured in `[at, at + duration)` carry NaN joints.
    NonFinite {
        /// Start.
        at: f64,
        /// Length.
        duration: f64,
    },
}

/// A source whose frames suffer `faults`.
#[derive(Debug, Clone)]
pub struct FaultySource<S> {
    /// The source wrapped.
    pub inner: S,
    faults: Vec<Fault>,
    count: usize,
}

impl<S: SkeletonSource> FaultySource<S> {
    /// Wraps `inner`.
    pub fn new(inner: S, faults: Vec<Fault>) -> Self {
        FaultySource {
            inner,
            faults,
            count: 0,
        }
    }

    fn delay(&self) -> f64 {
        self.faults
            .iter()
            .map(|f| match f {
                Fault::Delay { by } => by.max(0.0),
                _ => 0.0,
            })
            .sum()
    }

    fn lost(&self, t: f64, k: usize) -> bool {
        self.faults.iter().any(|f| match *f {
            Fault::Stall { at, duration } => t >= at && t < at + duration,
            Fault::Drop { every } => every >= 2 && k % every == every - 1,
            _ => false,
        })
    }

    fn corrupt(&self, f: &mut HumanFrame) {
        let hit = self.faults.iter().any(|x| match *x {
            Fault::NonFinite { at, duration } => f.t >= at && f.t < at + duration,
            _ => false,
        });
        if hit {
            for j in &mut f.skeleton.joints {
                if j.tracking.is_present() {
                    j.position = glam::DVec3::NAN;
                }
            }
        }
    }
}

impl<S: SkeletonSource> SkeletonSource for FaultySource<S> {
    fn poll(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError> {
        let delay = self.delay();
        // A frame the inner source releases at `now - delay` arrives now.
        while let Some(mut f) = self.inner.poll(now - delay)? {
            let k = self.count;
            self.count += 1;
            if self.lost(f.t + delay, k) {
                continue;
            }
            self.corrupt(&mut f);
            return Ok(Some(f));
        }
        Ok(None)
    }
    fn next_due(&self) -> Option<f64> {
        self.inner.next_due().map(|t| t + self.delay())
    }
    fn is_finished(&self) -> bool {
        self.inner.is_finished()
    }
}
