//! Per-robot state and step of the catalogue's small stateful nodes (`timer`, `random`,
//! `latch`, `counter`). The evaluator keeps one slot of each per robot and calls these steps
//! once per tick with the node's inputs already read, so they know no plan ids.

use crate::math::Real;
use crate::rng::Rng;
use rand::RngExt;

/// Per-robot state of a timer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TimerState {
    pub phase: u32,
    /// Ticks left in the phase including this one; 0 before the first tick.
    pub remaining: u32,
}

impl TimerState {
    /// One tick of a timer with `phases` phases (at least one); `ticks(p)` is phase `p`'s
    /// duration in ticks, read only when the phase starts.
    #[inline(always)]
    pub fn step(&mut self, phases: u32, ticks: impl Fn(u32) -> u32) {
        if self.remaining == 0 {
            // First tick: the first phase starts.
            self.phase = 0;
            self.remaining = ticks(0);
        } else {
            self.remaining -= 1;
            if self.remaining == 0 {
                self.phase = (self.phase + 1) % phases;
                self.remaining = ticks(self.phase);
            }
        }
    }
}

/// Per-robot state of a random concept.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RandomState {
    pub value: Real,
    /// Ticks until the next draw; 0 draws on the next update.
    pub remaining: u32,
}

impl RandomState {
    /// One tick: draws from `rng` in `bounds()` (read only when drawing) every `period`
    /// ticks (at least 1).
    #[inline(always)]
    pub fn step(&mut self, period: u32, bounds: impl FnOnce() -> (Real, Real), rng: &mut Rng) {
        if self.remaining == 0 {
            let (lo, hi) = bounds();
            let u: Real = rng.random();
            self.value = lo + (hi - lo) * u;
            self.remaining = period;
        }
        self.remaining -= 1;
    }
}

/// One tick of a latch: set while `set` holds, cleared while `reset` holds (set wins).
#[inline(always)]
pub fn step_latch(state: &mut bool, set: bool, reset: impl FnOnce() -> bool) {
    if set {
        *state = true;
    } else if reset() {
        *state = false;
    }
}

/// Per-robot state of a counter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CounterState {
    pub count: u32,
    /// Whether the input was above 0.5 on the previous tick.
    pub high: bool,
}

impl CounterState {
    /// One tick: counts a rising edge of `high`; a reset wins over a rising edge on the
    /// same tick (the edge is consumed).
    #[inline(always)]
    pub fn step(&mut self, high: bool, reset: bool) {
        if reset {
            self.count = 0;
        } else if high && !self.high {
            self.count = self.count.saturating_add(1);
        }
        self.high = high;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_timer_cycles_its_phases() {
        let mut t = TimerState::default();
        let mut seen = Vec::new();
        for _ in 0..7 {
            t.step(2, |p| if p == 0 { 2 } else { 1 });
            seen.push(t.phase);
        }
        assert_eq!(seen, [0, 0, 1, 0, 0, 1, 0]);
    }

    #[test]
    fn a_counter_counts_rising_edges_and_reset_wins() {
        let mut c = CounterState::default();
        for (h, r) in [
            (true, false),
            (true, false),
            (false, false),
            (true, false),
            (true, true),
        ] {
            c.step(h, r);
        }
        assert_eq!(c.count, 0);
        c.step(false, false);
        c.step(true, false);
        assert_eq!(c.count, 1);
    }

    #[test]
    fn a_latch_prefers_set() {
        let mut l = false;
        step_latch(&mut l, true, || true);
        assert!(l);
        step_latch(&mut l, false, || true);
        assert!(!l);
    }
}
