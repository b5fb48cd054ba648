//! `timer NAME = alternate(p1 = D1, p2 = D2, ...)`: cycles through named phases. Its
//! signature row and its per-robot state and step (the evaluator keeps one state per robot
//! and calls the step once per tick with the phase durations already read).

use super::slot::{
    ConceptId, NodeArgs, NodeId, Operand, PlanOperand, SmallNode, SmallSlot, Strided, Vals,
    operand, operand_input, seconds_to_ticks,
};
use super::{ArgSpec, ArgType, COUNT, Kind, Signature, Unit, arg, output};
use crate::math::Real;
use crate::rng::Rng;

/// The signature row.
pub const SIGNATURE: Signature = Signature {
    kind: Kind::Timer,
    keyword: "timer",
    call: "alternate",
    args: &[ArgSpec {
        required: true,
        ..arg(
            "<phase>",
            ArgType::Phases,
            "named phases, each a positive duration in s (or a concept read in s)",
        )
    }],
    ports: &[],
    outputs: &[],
    value: output(
        "",
        COUNT,
        Unit::None,
        "index of the current phase; `x.phase` is 1 while in it",
    ),
    resample: false,
    doc: "cycles through its phases",
};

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

/// A timer in the checked model: its phases' names and durations in seconds. Its phases'
/// output concepts (`NAME.PHASE`, 1 while in it) are the model's `Output` concepts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimerNode {
    pub phases: Vec<(String, Operand)>,
}

impl SmallNode for TimerNode {
    type Slot = TimerSlot;

    fn bind(args: &mut dyn NodeArgs) -> Option<TimerNode> {
        Some(TimerNode {
            phases: args.phases()?,
        })
    }

    fn inputs(&self, out: &mut Vec<ConceptId>) {
        self.phases.iter().for_each(|(_, d)| d.input(out));
    }

    fn outputs(&self) -> usize {
        self.phases.len()
    }

    fn describe(&self) -> String {
        format!("timer of {} phases", self.phases.len())
    }

    fn lower(&self, node: &dyn Fn(ConceptId) -> NodeId) -> TimerSlot {
        TimerSlot {
            phases: self
                .phases
                .iter()
                .map(|(p, d)| (p.clone(), d.lower(node)))
                .collect(),
        }
    }
}

/// A timer's slot in the plan: phase names and durations in seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct TimerSlot {
    pub phases: Vec<(String, PlanOperand)>,
}

impl SmallSlot for TimerSlot {
    type State = TimerState;

    #[inline(always)]
    fn step<V: Vals + ?Sized>(&self, state: &mut TimerState, vals: &V, _: &mut Rng) {
        state.step(self.phases.len() as u32, |phase| {
            seconds_to_ticks(operand(self.phases[phase as usize].1, vals))
        });
    }

    #[inline(always)]
    fn value(state: &TimerState) -> Real {
        state.phase as Real
    }

    #[inline(always)]
    fn output(state: &TimerState, phase: u32) -> Real {
        (state.phase == phase) as u8 as Real
    }

    fn inputs(&self, mark: &mut dyn FnMut(NodeId)) {
        self.phases.iter().for_each(|p| operand_input(p.1, mark));
    }

    fn show(&self, name: &dyn Fn(NodeId) -> String) -> String {
        let phases: Vec<String> = self
            .phases
            .iter()
            .map(|(p, d)| format!("{p} = {} s", super::slot::show_operand(*d, name)))
            .collect();
        format!("alternate({})", phases.join(", "))
    }

    #[inline(always)]
    fn step_column(
        &self,
        states: &mut [TimerState],
        values: &[Real],
        robots: usize,
        out: &mut [Real],
        _: &mut Rng,
    ) {
        // NOTE: robots started together change phase together (fixed durations keep their
        // countdowns equal), so on most ticks no robot's phase ends or starts: then the step
        // is a decrement and the phase kept, for every robot in one pass without a branch,
        // which also tests (an `|` over every robot, not `any`'s early exit, so the pass
        // vectorises) whether that held; if not, the countdowns go back up by one and the
        // robots step one by one.
        let mut ends = false;
        for (o, st) in out.iter_mut().zip(&mut *states) {
            ends |= st.remaining <= 1;
            st.remaining = st.remaining.wrapping_sub(1);
            *o = st.phase as Real;
        }
        if !ends {
            return;
        }
        for st in &mut *states {
            st.remaining = st.remaining.wrapping_add(1);
        }
        let phases = self.phases.len() as u32;
        for (r, (o, st)) in out.iter_mut().zip(states).enumerate() {
            let vals = Strided { values, robots, r };
            st.step(phases, |phase| {
                seconds_to_ticks(operand(self.phases[phase as usize].1, &vals))
            });
            *o = st.phase as Real;
        }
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

    /// The column pass ([`SmallSlot::step_column`], with its pass for the ticks on which no
    /// phase ends) and the per-robot step give the same states and values, tick after tick:
    /// robots in step (as a trial starts them) and out of step, fixed durations and durations
    /// read from a node.
    #[test]
    fn the_column_pass_is_the_per_robot_step() {
        let robots = 9;
        let slots = [
            TimerSlot {
                phases: vec![
                    ("walk".into(), PlanOperand::Const(0.4)),
                    ("turn".into(), PlanOperand::Const(0.1)),
                ],
            },
            TimerSlot {
                phases: vec![
                    ("a".into(), PlanOperand::Node(NodeId(0))),
                    ("b".into(), PlanOperand::Const(0.3)),
                    ("c".into(), PlanOperand::Const(0.1)),
                ],
            },
        ];
        for slot in &slots {
            for staggered in [false, true] {
                let mut a = vec![TimerState::default(); robots];
                if staggered {
                    for (r, st) in a.iter_mut().enumerate() {
                        st.remaining = (r as u32 * 5) % 4;
                    }
                }
                let mut b = a.clone();
                let mut rng = crate::rng::derive(4, &[1]);
                let mut values = vec![0.0; robots];
                let mut out = vec![0.0; robots];
                let mut changes = 0;
                for tick in 0..300usize {
                    for (r, v) in values.iter_mut().enumerate() {
                        *v = ((tick / 7 + r) % 4) as Real / 10.0 + 0.1;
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
                            (st.phase as Real).to_bits(),
                            "tick {tick}"
                        );
                    }
                    assert_eq!(a, b, "states, tick {tick}");
                    changes += (a != before) as usize;
                }
                assert!(changes > 100);
            }
        }
    }
}
