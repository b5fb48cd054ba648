//! `counter NAME = count(a, reset = b)`: counts rising edges. Its signature row and its
//! per-robot state and step.

use super::{ArgSpec, Kind, ArgType, COUNT, Signature, Unit, arg, output};

/// The signature row.
pub const SIGNATURE: Signature = Signature {
    kind: Kind::Counter,
    keyword: "counter",
    call: "count",
    args: &[
        ArgSpec {
            positional: true,
            required: true,
            ..arg(
                "input",
                ArgType::Concept,
                "counts its rising edges through 0.5",
            )
        },
        arg(
            "reset",
            ArgType::Concept,
            "sets the count to 0 while above 0.5 (wins over an edge)",
        ),
    ],
    ports: &[],
    outputs: &[],
    value: output("", COUNT, Unit::None, "the count"),
    resample: false,
    doc: "counts rising edges",
};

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
}
