//! Clocks: wall time and simulated time.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Seconds since the clock's start.
pub trait Clock {
    /// The current time, seconds.
    fn now(&self) -> f64;
    /// Waits until `t` (returns at once if `t` has passed). A simulated
    /// clock jumps there.
    fn sleep_until(&self, t: f64);
}

/// The machine's monotonic clock, from its creation.
#[derive(Debug, Clone, Copy)]
pub struct WallClock {
    start: Instant,
}

impl WallClock {
    /// A clock reading 0 now.
    pub fn new() -> Self {
        WallClock {
            start: Instant::now(),
        }
    }
}

impl Default for WallClock {
    fn default() -> Self {
        WallClock::new()
    }
}

impl Clock for WallClock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
    fn sleep_until(&self, t: f64) {
        let dt = t - self.now();
        if dt > 0.0 && dt.is_finite() {
            std::thread::sleep(Duration::from_secs_f64(dt));
        }
    }
}

/// Simulated time: it moves only when told ([`SimClock::advance`],
/// [`SimClock::set`], or [`Clock::sleep_until`]), so runs are deterministic.
/// Shared by reference (`&SimClock` is `Sync`).
#[derive(Debug, Default)]
pub struct SimClock {
    bits: AtomicU64,
}

impl SimClock {
    /// A clock at `t` seconds.
    pub fn starting_at(t: f64) -> Self {
        SimClock {
            bits: AtomicU64::new(t.to_bits()),
        }
    }
    /// Moves the clock by `dt` seconds (ignored unless positive and finite).
    pub fn advance(&self, dt: f64) {
        if dt > 0.0 && dt.is_finite() {
            self.set(self.now() + dt);
        }
    }
    /// Sets the time; it never goes back.
    pub fn set(&self, t: f64) {
        if t.is_finite() && t > self.now() {
            self.bits.store(t.to_bits(), Ordering::SeqCst);
        }
    }
}

impl Clock for SimClock {
    fn now(&self) -> f64 {
        f64::from_bits(self.bits.load(Ordering::SeqCst))
    }
    fn sleep_until(&self, t: f64) {
        self.set(t);
    }
}

impl<C: Clock + ?Sized> Clock for &C {
    fn now(&self) -> f64 {
        (**self).now()
    }
    fn sleep_until(&self, t: f64) {
        (**self).sleep_until(t)
    }
}

impl<C: Clock + ?Sized> Clock for std::sync::Arc<C> {
    fn now(&self) -> f64 {
        (**self).now()
    }
    fn sleep_until(&self, t: f64) {
        (**self).sleep_until(t)
    }
}
