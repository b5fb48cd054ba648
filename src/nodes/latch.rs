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
        // NOTE: `step_latch` without its branches (set, else reset clears, else kept:
        // `set | (old & !reset)`), so that the pass vectorises; every column cut to `robots`
        // and the loops over `0..robots`, so no index is checked in them.
        let node_col = |n: NodeId| &column(values, n.0 as usize, robots)[..robots];
        let (states, out, set) = (
            &mut states[..robots],
            &mut out[..robots],
            node_col(self.set),
        );
        match self.reset.map(node_col) {
            Some(reset) => {
                for r in 0..robots {
                    let (on, off) = (set[r] > 0.5, reset[r] > 0.5);
                    states[r] = on | (states[r] & !off);
                    out[r] = states[r] as u8 as Real;
                }
            }
            None => {
                for r in 0..robots {
                    states[r] |= set[r] > 0.5;
                    out[r] = states[r] as u8 as Real;
                }
            }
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

    /// The column pass ([`SmallSlot::step_column`], without branches) and the per-robot step
    /// give the same states and values, with and without a reset, for inputs above, at and
    /// below 0.5 and NaN.
    #[test]
    fn the_column_pass_is_the_per_robot_step() {
        use super::super::slot::Strided;
        let robots = 13;
        let inputs = [0.0, 0.5, 0.51, 1.0, -1.0, Real::NAN];
        for reset in [None, Some(NodeId(1))] {
            let slot = LatchSlot {
                set: NodeId(0),
                reset,
            };
            let (mut a, mut b) = (vec![false; robots], vec![false; robots]);
            let mut rng = crate::rng::derive(4, &[1]);
            let mut values = vec![0.0; 2 * robots];
            let mut out = vec![0.0; robots];
            let mut flips = 0;
            for tick in 0..200usize {
                for r in 0..robots {
                    values[r] = inputs[(tick * 3 + r) % 17 % inputs.len()];
                    values[robots + r] = inputs[(tick + 2 * r) % 5 % inputs.len()];
                }
                let before = a.clone();
                slot.step_column(&mut a, &values, robots, &mut out, &mut rng);
                for (r, st) in b.iter_mut().enumerate() {
                    slot.step(
                        st,
                        &Strided {
                            values: &values,
                            robots,
                            r,
                        },
                        &mut rng,
                    );
                    assert_eq!(
                        out[r].to_bits(),
                        (*st as u8 as Real).to_bits(),
                        "tick {tick}"
                    );
                }
                assert_eq!(a, b, "states, tick {tick}");
                flips += a.iter().zip(&before).filter(|(x, y)| x != y).count();
            }
            assert!(flips > 10, "{flips} flips");
        }
    }
}
