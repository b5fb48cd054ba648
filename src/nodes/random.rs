//! `random NAME = uniform(lo, hi) [per tick | per D]`: a uniform draw. Its signature row, its
//! concept in the model, its slot and its per-robot state and step.

use rand::RngExt;

use super::slot::{
    ConceptId, NodeArgs, NodeId, Operand, PlanOperand, SmallNode, SmallSlot, Strided, Vals,
    operand, operand_input, seconds_to_ticks, show_operand,
};
use super::{ArgSpec, ArgType, Kind, Signature, Unit, arg, output};
use crate::math::Real;
use crate::rng::Rng;

/// The signature row.
pub const SIGNATURE: Signature = Signature {
    kind: Kind::Random,
    keyword: "random",
    call: "uniform",
    args: &[
        ArgSpec {
            positional: true,
            required: true,
            ..arg("lo", ArgType::Operand, "lower bound, in the node's unit")
        },
        ArgSpec {
            positional: true,
            required: true,
            ..arg("hi", ArgType::Operand, "upper bound, in the same unit")
        },
    ],
    ports: &[],
    outputs: &[],
    value: output(
        "",
        (Real::NEG_INFINITY, Real::INFINITY),
        Unit::None,
        "the last draw; range and unit from the bounds",
    ),
    resample: true,
    doc: "a uniform draw in [lo, hi), every tick or `per every T`",
};

/// How often a random concept draws a new value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Resample {
    EveryTick,
    /// Every this many seconds (rounded to whole ticks, at least one).
    Every(Real),
}

/// A random concept in the checked model: its bounds (in its unit) and its draw period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RandomNode {
    pub lo: Operand,
    pub hi: Operand,
    pub resample: Resample,
}

impl Default for RandomNode {
    /// A draw in [0, 1) every tick.
    fn default() -> RandomNode {
        RandomNode {
            lo: Operand::Const(0.0),
            hi: Operand::Const(1.0),
            resample: Resample::EveryTick,
        }
    }
}

impl SmallNode for RandomNode {
    type Slot = RandomSlot;

    /// Its bounds (fixed numbers or concepts, in the node's unit) and its period (`per`);
    /// fixed bounds must be in order and span a finite width.
    fn bind(args: &mut dyn NodeArgs) -> Option<RandomNode> {
        // Both are required: the binder has reported them missing otherwise.
        let (Some(Some(lo)), Some(Some(hi))) = (args.operand("lo"), args.operand("hi")) else {
            return None;
        };
        let resample = match args.period()? {
            None => Resample::EveryTick,
            Some(seconds) => Resample::Every(seconds),
        };
        if let (Operand::Const(a), Operand::Const(b)) = (lo, hi) {
            if a > b {
                args.bad_value(
                    None,
                    "the lower bound is above the upper".to_string(),
                    "write `uniform(lo, hi)` with lo <= hi",
                    None,
                );
                return None;
            }
            // A draw is `lo + (hi - lo) * u`: the width must be a finite number too, or every
            // draw is infinite (`uniform(-3e38, 3e38)`: both ends fit, their difference not).
            if !(b - a).is_finite() {
                args.bad_value(
                    None,
                    format!(
                        "the range from {a:e} to {b:e} is {:e} wide, beyond the largest number a concept holds ({:e}): every draw would be infinite",
                        f64::from(b) - f64::from(a),
                        Real::MAX
                    ),
                    "this range",
                    Some("narrow the bounds so that `hi - lo` is below 3.4e38"),
                );
                return None;
            }
        }
        Some(RandomNode { lo, hi, resample })
    }

    fn inputs(&self, out: &mut Vec<ConceptId>) {
        self.lo.input(out);
        self.hi.input(out);
    }

    fn describe(&self) -> String {
        "random: a uniform sample between its bounds".to_string()
    }

    fn lower(&self, node: &dyn Fn(ConceptId) -> NodeId) -> RandomSlot {
        RandomSlot {
            lo: self.lo.lower(node),
            hi: self.hi.lower(node),
            period: match self.resample {
                Resample::EveryTick => 1,
                Resample::Every(s) => seconds_to_ticks(s),
            },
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

/// [`RandomState::step`] for robots none of which draws: every countdown down by one, the
/// value kept and written to `out`, in one pass without a branch; `false` if some robot's
/// countdown was at 0 (it draws this tick), and then `states` are as they were (the
/// countdowns back up by one) and `out` is to be written again.
///
/// NOTE: robots started together draw together (a constant period keeps their countdowns
/// equal), so with `per 1 s` nine ticks in ten draw for nobody. The test is an `|` over
/// every robot in the same pass (not `any`'s early exit), so the pass vectorises.
#[inline(always)]
fn countdown(states: &mut [RandomState], out: &mut [Real]) -> bool {
    let mut draws = false;
    for (o, st) in out.iter_mut().zip(&mut *states) {
        draws |= st.remaining == 0;
        st.remaining = st.remaining.wrapping_sub(1);
        *o = st.value;
    }
    if draws {
        for st in states {
            st.remaining = st.remaining.wrapping_add(1);
        }
    }
    !draws
}

/// A random concept's slot in the plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RandomSlot {
    pub lo: PlanOperand,
    pub hi: PlanOperand,
    /// Ticks between draws, at least 1.
    pub period: u32,
}

impl SmallSlot for RandomSlot {
    type State = RandomState;

    /// A new draw in `[lo, hi)` (read from `vals`) once the last one has lasted its period.
    #[inline(always)]
    fn step<V: Vals + ?Sized>(&self, state: &mut RandomState, vals: &V, rng: &mut Rng) {
        state.step(
            self.period,
            || (operand(self.lo, vals), operand(self.hi, vals)),
            rng,
        );
    }

    #[inline(always)]
    fn value(state: &RandomState) -> Real {
        state.value
    }

    fn inputs(&self, mark: &mut dyn FnMut(NodeId)) {
        operand_input(self.lo, mark);
        operand_input(self.hi, mark);
    }

    fn show(&self, name: &dyn Fn(NodeId) -> String) -> String {
        format!(
            "uniform({}, {}) every {} tick{}",
            show_operand(self.lo, name),
            show_operand(self.hi, name),
            self.period,
            if self.period == 1 { "" } else { "s" }
        )
    }

    #[inline(always)]
    fn step_column(
        &self,
        states: &mut [RandomState],
        values: &[Real],
        robots: usize,
        out: &mut [Real],
        rng: &mut Rng,
    ) {
        // NOTE: the generator's state in a local for the loop, written back after it (the
        // same draws): kept behind the `&mut`, it is stored and reloaded every draw, a
        // store-to-load forward in the chain of multiplications from one draw to the next.
        let mut local = rng.clone();
        if self.period == 1 {
            // A draw every tick: `RandomState::step` with its countdown always at 0 before
            // and after, so only the draw is left.
            let mut draw = |lo: Real, hi: Real, o: &mut Real, st: &mut RandomState| {
                let u: Real = local.random();
                st.value = lo + (hi - lo) * u;
                st.remaining = 0;
                *o = st.value;
            };
            if let (PlanOperand::Const(lo), PlanOperand::Const(hi)) = (self.lo, self.hi) {
                // Constant bounds (the study's): read once, not per robot.
                for (o, st) in out.iter_mut().zip(states) {
                    draw(lo, hi, o, st);
                }
            } else {
                for (r, (o, st)) in out.iter_mut().zip(states).enumerate() {
                    let vals = Strided { values, robots, r };
                    draw(operand(self.lo, &vals), operand(self.hi, &vals), o, st);
                }
            }
        } else if countdown(states, out) {
            // A draw every `period` ticks and no robot drew this tick: `RandomState::step`
            // with its countdown above 0, a decrement and the value kept.
        } else if let (PlanOperand::Const(lo), PlanOperand::Const(hi)) = (self.lo, self.hi) {
            // Constant bounds (the study's), a draw every `period` ticks: `RandomState::step`
            // with the bounds read once, not per robot.
            for (o, st) in out.iter_mut().zip(states) {
                st.step(self.period, || (lo, hi), &mut local);
                *o = st.value;
            }
        } else {
            for (r, (o, st)) in out.iter_mut().zip(states).enumerate() {
                self.step(st, &Strided { values, robots, r }, &mut local);
                *o = st.value;
            }
        }
        *rng = local;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The column pass ([`SmallSlot::step_column`], with its pass for the ticks on which no
    /// robot draws) and the per-robot step give the same states, values and draws, bit for
    /// bit, tick after tick: robots in step (as a trial starts them) and out of step, fixed
    /// bounds and bounds read from a node, every tick and every few ticks.
    #[test]
    fn the_column_pass_is_the_per_robot_step() {
        let robots = 11;
        let bounds = [
            (PlanOperand::Const(-0.2), PlanOperand::Const(0.2)),
            (PlanOperand::Node(NodeId(0)), PlanOperand::Node(NodeId(1))),
        ];
        for (lo, hi) in bounds {
            for period in [1, 3, 10] {
                for staggered in [false, true] {
                    let slot = RandomSlot { lo, hi, period };
                    let mut a = vec![RandomState::default(); robots];
                    if staggered {
                        for (r, st) in a.iter_mut().enumerate() {
                            st.remaining = (r as u32 * 7) % period;
                        }
                    }
                    let mut b = a.clone();
                    let (mut ra, mut rb) =
                        (crate::rng::derive(4, &[1]), crate::rng::derive(4, &[1]));
                    let mut values = vec![0.0; 2 * robots];
                    let mut out = vec![0.0; robots];
                    for tick in 0..200usize {
                        for r in 0..robots {
                            values[r] = -(((tick + r) % 5) as Real) / 10.0;
                            values[robots + r] = ((tick * 3 + r) % 7) as Real / 10.0;
                        }
                        slot.step_column(&mut a, &values, robots, &mut out, &mut ra);
                        for (r, st) in b.iter_mut().enumerate() {
                            slot.step(
                                st,
                                &Strided {
                                    values: &values,
                                    robots,
                                    r,
                                },
                                &mut rb,
                            );
                            assert_eq!(
                                out[r].to_bits(),
                                st.value.to_bits(),
                                "tick {tick} robot {r}"
                            );
                        }
                        assert_eq!(a, b, "states, tick {tick}");
                    }
                    let (x, y): (u64, u64) = (ra.random(), rb.random());
                    assert_eq!(x, y, "the generators drew as often");
                }
            }
        }
    }
}
