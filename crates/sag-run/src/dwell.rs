//! How long a robot hand stayed on its target: in all, and the longest
//! unbroken stretch (what `contact` is judged by).

/// Time spent touching, counted tick by tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Dwell {
    total: f64,
    run: f64,
    longest: f64,
}

impl Dwell {
    /// One tick of `period` seconds, touching or not.
    pub(crate) fn tick(&mut self, touching: bool, period: f64) {
        if touching {
            self.total += period;
            self.run += period;
            self.longest = self.longest.max(self.run);
        } else {
            self.run = 0.0;
        }
    }

    /// Seconds touching in all.
    pub(crate) fn total(&self) -> f64 {
        self.total
    }

    /// The longest unbroken stretch, seconds.
    pub(crate) fn longest(&self) -> f64 {
        self.longest
    }

    /// Whether some stretch lasted `dwell` seconds (to rounding: a whole
    /// number of ticks that adds up to it counts).
    pub(crate) fn reached(&self, dwell: f64) -> bool {
        self.longest + 1e-9 >= dwell
    }
}

#[cfg(test)]
mod tests {
    use super::Dwell;

    #[test]
    fn the_longest_stretch_is_broken_by_a_tick_away() {
        let mut d = Dwell::default();
        for touching in [true, true, false, true, true, true, false, true] {
            d.tick(touching, 0.1);
        }
        assert!((d.total() - 0.6).abs() < 1e-12);
        assert!((d.longest() - 0.3).abs() < 1e-12);
        assert!(d.reached(0.3), "three ticks of 0.1 s make 0.3 s");
        assert!(!d.reached(0.4));
        // Exactly the dwell (ticks of a quarter second add up exactly).
        let mut e = Dwell::default();
        e.tick(true, 0.25);
        e.tick(true, 0.25);
        assert!(e.reached(0.5) && !e.reached(0.75));
        // Never touching: nothing.
        let mut n = Dwell::default();
        n.tick(false, 0.1);
        assert_eq!((n.total(), n.longest()), (0.0, 0.0));
        assert!(!n.reached(0.1));
    }
}
