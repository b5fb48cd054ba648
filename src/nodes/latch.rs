//! `latch NAME = latch(set = a, reset = b)`: remembers that a condition held. Its signature
//! row, its concept in the model, its slot and its per-robot step (the state is one `bool`).

use super::slot::{ConceptId, NodeArgs, NodeId, SmallNode, SmallSlot, Vals, column};
use super::{ArgSpec, ArgType, FLAG, Kind, Signature, Unit, arg, output};
use crate::math::Real;
use crate::rng::Rng;

/// The signature row.
pub const SIGNATURE: Signature = Signature {
    kind: Kind::Latch,
    keyword: "latch",
    call: "latch",
    args: &[
        ArgSpec {
            positional: true,
            required: true,
            ..arg("set", ArgType::Concept, "sets the latch while above 0.5")
        },
        arg(
            "reset",
            ArgType::Concept,
            "clears it while above 0.5 (set wins)",
        ),
    ],
    ports: &[],
    outputs: &[],
    value: output("", FLAG, Unit::None, "1 once set, until reset"),
    resample: false,
    doc: "remembers that a condition held",
};

/// One tick of a latch: set while `set` holds, cleared while `reset` holds (set wins).
#[inline(always)]
pub fn step_latch(state: &mut bool, set: bool, reset: impl FnOnce() -> bool) {
    if set {
        *state = true;
    } else if reset() {
        *state = false;
    }
}

/// A latch in the checked model: the concepts that set and reset it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LatchNode {
    pub set: ConceptId,
    pub reset: Option<ConceptId>,
}

impl SmallNode for LatchNode {
    type Slot = LatchSlot;

    fn bind(args: &mut dyn NodeArgs) -> Option<LatchNode> {
        let set = args.concept("set")??;
        let reset = args.concept("reset")?;
        Some(LatchNode { set, reset })
    }

    fn inputs(&self, out: &mut Vec<ConceptId>) {
        out.push(self.set);
        out.extend(self.reset);
    }

    fn describe(&self) -> String {
        "latch: 1 from its set input until its reset".to_string()
    }

    fn lower(&self, node: &dyn Fn(ConceptId) -> NodeId) -> LatchSlot {
        LatchSlot {
            set: node(self.set),
            reset: self.reset.map(node),
        }
    }
}

/// A latch's slot in the plan: the nodes that set and reset it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatchSlot {
    pub set: NodeId,
    pub reset: Option<NodeId>,
}

impl SmallSlot for LatchSlot {
    type State = bool;

    #[inline(always)]
    fn step<V: Vals + ?Sized>(&self, state: &mut bool, vals: &V, _: &mut Rng) {
        step_latch(state, vals.at(self.set) > 0.5, || {
            self.reset.is_some_and(|x| vals.at(x) > 0.5)
        });
    }

    #[inline(always)]
    fn value(state: &bool) -> Real {
        *state as u8 as Real
    }

    fn inputs(&self, mark: &mut dyn FnMut(NodeId)) {
        mark(self.set);
        self.reset.into_iter().for_each(mark);
    }

    fn show(&self, name: &dyn Fn(NodeId) -> String) -> String {
        let reset = self.reset.map_or("-".into(), name);
        format!("set {}, reset {reset}", name(self.set))
    }

    #[inline(always)]
    fn step_column(
        &self,
        states: &mut [bool],
        values: &[Real],
        robots: usize,
        out: &mut [Real],
        _: &mut Rng,
    ) {
        let node_col = |n: NodeId| column(values, n.0 as usize, robots);
        let (set, reset) = (node_col(self.set), self.reset.map(node_col));
        for (r, (o, st)) in out.iter_mut().zip(states).enumerate() {
            step_latch(st, set[r] > 0.5, || reset.is_some_and(|x| x[r] > 0.5));
            *o = *st as u8 as Real;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_latch_prefers_set() {
        let mut l = false;
        step_latch(&mut l, true, || true);
        assert!(l);
        step_latch(&mut l, false, || true);
        assert!(!l);
    }
}
