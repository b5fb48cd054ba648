//! The hidden Markov model of section 5 and its normalised forward filter.

use rand::RngExt;

use crate::knowledge::table::{Emission, KnowledgeSpec, Learning};
use crate::rng::Rng;

/// A knowledge table ready for filtering: dense row-major `f64` matrices, sanitised.
///
/// Built once per trial by [`Hmm::from_spec`]; shared read-only by every robot of the trial.
#[derive(Clone, Debug, PartialEq)]
pub struct Hmm {
    states: usize,
    observations: usize,
    /// `transition[from * states + to]`.
    transition: Vec<f64>,
    /// `emission[state * observations + observation]`.
    emission: Vec<f64>,
    /// Initial belief, normalised.
    initial: Vec<f64>,
    target: usize,
    learning: Option<Learning>,
}

/// A matrix entry made safe for the filter: negative or non-finite entries count as 0.
fn sane(x: f64) -> f64 {
    if x.is_finite() && x > 0.0 { x } else { 0.0 }
}

impl Hmm {
    /// Builds the filter's tables from a checked spec.
    ///
    /// `observations` is the number of emission columns the trial needs (the objects of the
    /// world the knowledge is bound to; normally `spec.observations.len()`).
    ///
    /// - `Emission::Table`: entries are copied as written; columns beyond `observations` are
    ///   dropped. Columns the table lacks (when `observations` exceeds its width) are
    ///   *neutral*: 1 in every state, so recognising such an object is a pure prediction step.
    /// - `Emission::Uniform { lo, hi }`: every entry drawn uniformly in `[lo, hi)` from `rng`,
    ///   row-major (state by state); an empty or invalid interval gives the constant `lo`.
    /// - A learning spec (`learning: Some(..)`) ignores the emission and starts every entry at
    ///   `learning.initial` (section 6: "B starts at 0.1 for every object in both states").
    ///
    /// The spec is assumed checked, but nothing here panics on a malformed one: entries
    /// outside the matrices read as 0, negative or non-finite entries become 0, an initial
    /// belief that does not sum to a positive finite number becomes uniform, and an
    /// out-of-range target becomes state 0.
    pub fn from_spec(spec: &KnowledgeSpec, observations: usize, rng: &mut Rng) -> Hmm {
        let states = spec.states.len();
        let mut transition = vec![0.0; states * states];
        for from in 0..states.min(spec.transition.nrows()) {
            for to in 0..states.min(spec.transition.ncols()) {
                transition[from * states + to] = sane(spec.transition[(from, to)]);
            }
        }
        let mut emission = vec![1.0; states * observations];
        match (&spec.learning, &spec.emission) {
            (Some(learning), _) => emission.fill(sane(learning.initial)),
            (None, Emission::Table(table)) => {
                for s in 0..states {
                    for o in 0..observations {
                        if s < table.nrows() && o < table.ncols() {
                            emission[s * observations + o] = sane(table[(s, o)]);
                        } else if o < table.ncols() {
                            // A state row missing from the table: the state cannot emit it.
                            emission[s * observations + o] = 0.0;
                        }
                    }
                }
            }
            (None, Emission::Uniform { lo, hi }) => {
                let (lo, hi) = (*lo, *hi);
                for e in emission.iter_mut() {
                    *e = if lo.is_finite() && hi.is_finite() && lo < hi {
                        sane(rng.random_range(lo..hi))
                    } else {
                        sane(lo)
                    };
                }
            }
        }
        let mut initial: Vec<f64> = (0..states)
            .map(|s| sane(spec.initial.get(s).copied().unwrap_or(0.0)))
            .collect();
        normalise_or_uniform(&mut initial);
        let target = if spec.target < states { spec.target } else { 0 };
        Hmm {
            states,
            observations,
            transition,
            emission,
            initial,
            target,
            learning: spec.learning.clone(),
        }
    }

    /// Number of hidden states.
    pub fn states(&self) -> usize {
        self.states
    }
    /// Number of observation columns.
    pub fn observations(&self) -> usize {
        self.observations
    }
    /// Index of the target state.
    pub fn target(&self) -> usize {
        self.target
    }
    /// The learning model, if this is one.
    pub fn learning(&self) -> Option<&Learning> {
        self.learning.as_ref()
    }
    /// The normalised initial belief.
    pub fn initial(&self) -> &[f64] {
        &self.initial
    }
    /// `A(from, to)` as sanitised.
    pub fn transition(&self, from: usize, to: usize) -> f64 {
        self.transition[from * self.states + to]
    }
    /// The shared `B(state, observation)` (for a learning model: before any robot learned).
    pub fn emission(&self, state: usize, observation: usize) -> f64 {
        self.emission[state * self.observations + observation]
    }

    /// One forward-filter update with the shared emission table:
    /// `belief'(x) ∝ B(x, o) Σ_x' A(x', x) belief(x')`. See [`Hmm::update_with`].
    pub fn update(&self, belief: &mut [f64], scratch: &mut [f64], observation: usize) {
        self.update_with(belief, scratch, |s| self.emission(s, observation));
    }

    /// One forward-filter update with an emission column given by `emit(state)`.
    ///
    /// `belief` and `scratch` have length [`Hmm::states`]; the result is normalised to sum 1.
    ///
    /// NOTE: renormalising every update keeps the belief in `[0, 1]` forever (no underflow
    /// however long the trial). When the update leaves nothing (the object is impossible in
    /// every state the prediction allows, so the sum is 0) or the sum is not finite, the
    /// observation is treated as uninformative and the belief becomes the normalised
    /// *prediction*; if even the prediction sums to 0 (a transition table with zero columns
    /// where the belief sits), the belief becomes uniform.
    pub fn update_with(
        &self,
        belief: &mut [f64],
        scratch: &mut [f64],
        emit: impl Fn(usize) -> f64,
    ) {
        let n = self.states;
        debug_assert!(belief.len() == n && scratch.len() == n);
        for (to, p) in scratch.iter_mut().enumerate() {
            *p = (0..n)
                .map(|from| self.transition[from * n + to] * belief[from])
                .sum();
        }
        let mut total = 0.0;
        for (x, (b, p)) in belief.iter_mut().zip(scratch.iter()).enumerate() {
            *b = emit(x) * p;
            total += *b;
        }
        if total.is_finite() && total > 0.0 {
            belief.iter_mut().for_each(|b| *b /= total);
        } else {
            belief.copy_from_slice(scratch);
            normalise_or_uniform(belief);
        }
    }
}

/// Scales `v` to sum 1; a vector whose sum is 0 or not finite becomes uniform.
pub(crate) fn normalise_or_uniform(v: &mut [f64]) {
    let total: f64 = v.iter().sum();
    if total.is_finite() && total > 0.0 {
        v.iter_mut().for_each(|x| *x /= total);
    } else if !v.is_empty() {
        let u = 1.0 / v.len() as f64;
        v.iter_mut().for_each(|x| *x = u);
    }
}

/// The estimate rule of section 5: the argmax of `belief`, keeping `previous` when it is among
/// the maxima, otherwise a uniformly random one of the maxima (one draw from `rng`, only when
/// there is more than one). Returns `(estimate, confidence)`.
///
/// Ties are exact equality of `f64` values: symmetric situations (a uniform belief after a
/// reset, a general object shared by two equally likely rooms) produce exactly equal values.
pub fn estimate(belief: &[f64], previous: usize, rng: &mut Rng) -> (usize, f64) {
    // A comparison loop, not `fold(f64::max)`: the same maximum (NaN entries are skipped by
    // both) without the NaN fix-ups `max` compiles to.
    let mut max = f64::NEG_INFINITY;
    for &b in belief {
        if b > max {
            max = b;
        }
    }
    if belief.get(previous) == Some(&max) {
        return (previous, max);
    }
    let count = belief.iter().filter(|&&b| b == max).count();
    let pick = if count > 1 {
        rng.random_range(0..count)
    } else {
        0
    };
    let state = belief
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == max)
        .nth(pick)
        .map_or(0, |(i, _)| i);
    (state, max.max(0.0))
}
