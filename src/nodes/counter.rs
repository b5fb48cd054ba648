//! `counter NAME = count(a, reset = b)`: counts rising edges. Its signature row, its concept
//! in the model, its slot and its per-robot state and step.

use super::slot::{ConceptId, NodeArgs, NodeId, SmallNode, SmallSlot, Vals, column};
use super::{ArgSpec, ArgType, COUNT, Kind, Signature, Unit, arg, output};
use crate::math::Real;
use crate::rng::Rng;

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

/// A counter in the checked model: the concept whose rising edges it counts and its reset.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CounterNode {
    pub input: ConceptId,
    pub reset: Option<ConceptId>,
}

impl SmallNode for CounterNode {
    type Slot = CounterSlot;

    fn bind(args: &mut dyn NodeArgs) -> Option<CounterNode> {
        let input = args.concept("input")??;
        let reset = args.concept("reset")?;
        Some(CounterNode { input, reset })
    }

    fn inputs(&self, out: &mut Vec<ConceptId>) {
        out.push(self.input);
        out.extend(self.reset);
    }

    fn describe(&self) -> String {
        "counter: counts its input's rising edges".to_string()
    }

    fn lower(&self, node: &dyn Fn(ConceptId) -> NodeId) -> CounterSlot {
        CounterSlot {
            input: node(self.input),
            reset: self.reset.map(node),
        }
    }
}

/// A counter's slot in the plan: the node whose rising edges it counts and its reset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CounterSlot {
    pub input: NodeId,
    pub reset: Option<NodeId>,
}

impl SmallSlot for CounterSlot {
    type State = CounterState;

    #[inline(always)]
    fn step<V: Vals + ?Sized>(&self, state: &mut CounterState, vals: &V, _: &mut Rng) {
        state.step(
            vals.at(self.input) > 0.5,
            self.reset.is_some_and(|x| vals.at(x) > 0.5),
        );
    }

    #[inline(always)]
    fn value(state: &CounterState) -> Real {
        state.count as Real
    }

    fn inputs(&self, mark: &mut dyn FnMut(NodeId)) {
        mark(self.input);
        self.reset.into_iter().for_each(mark);
    }

    fn show(&self, name: &dyn Fn(NodeId) -> String) -> String {
        let reset = self.reset.map_or("-".into(), name);
        format!("count {}, reset {reset}", name(self.input))
    }

    #[inline(always)]
    fn step_column(
        &self,
        states: &mut [CounterState],
        values: &[Real],
        robots: usize,
        out: &mut [Real],
        _: &mut Rng,
    ) {
        let node_col = |n: NodeId| column(values, n.0 as usize, robots);
        let (input, reset) = (node_col(self.input), self.reset.map(node_col));
        for (r, (o, st)) in out.iter_mut().zip(states).enumerate() {
            st.step(input[r] > 0.5, reset.is_some_and(|x| x[r] > 0.5));
            *o = st.count as Real;
        }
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
