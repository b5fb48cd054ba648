//! `latch NAME = latch(set = a, reset = b)`: remembers that a condition held. Its signature
//! row and its per-robot step (the state is one `bool`).

use super::{ArgSpec, Kind, ArgType, FLAG, Signature, Unit, arg, output};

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
