//! Lints about knowledge tables (HMM transition and emission matrices).
//!
//! NOTE: the study's tables are not normalised (section 5): transition rows sum to 1.01 and
//! emission rows give, per object, likelihoods across rooms, so a room's row may sum to 2.
//! The filter renormalises after every update, so only ratios matter. Per matrix kind:
//!
//! | matrix | fine | warning | error |
//! |---|---|---|---|
//! | transition row sum | within 1 ± 0.02 | otherwise (help: the normalised row) | 0 |
//! | transition entry | in [0, 1] | | negative, > 1, NaN or infinite |
//! | emission entry | in [0, 1] | > 1 | negative, NaN or infinite |
//! | emission row sum | any | | |
//! | emission column | any non-zero | | all zero (observing it empties the belief) |
//! | `uniform(lo, hi)` | 0 <= lo < hi <= 1 | hi > 1 | lo < 0, lo >= hi |

use super::declare_lint;

declare_lint! {
    /// ## What it does
    /// Checks that each row of a transition matrix sums to 1. Sums within 1 ± 0.02 are fine
    /// (the study's rows sum to 1.01); other sums are a warning, with the normalised row as
    /// help; a row summing to 0 is an error. Emission rows are not checked: an emission
    /// table gives, per object, how likely it is in each room, and only ratios between rooms
    /// matter to the filter.
    ///
    /// ## Why is this bad?
    /// The forward filter renormalises, so a row summing to 1.3 works, but it usually means
    /// a typo. A row of zeros makes the belief vanish after one step.
    ///
    /// ## Example
    /// ```text
    /// transition
    ///         R1   R2
    ///     R1  0.9  0.4      # sums to 1.3
    ///     R2  0.3  0.7
    /// ```
    pub PROBABILITY_ROW_SUM, "probability-row-sum", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports a probability that cannot be one: negative, NaN or infinite (error), a
    /// transition entry above 1 (error), an emission entry above 1 (warning: emission
    /// entries are likelihoods and only their ratios matter), an emission column that is 0 in
    /// every state (error), or bad `uniform(lo, hi)` bounds.
    ///
    /// ## Why is this bad?
    /// Negative probabilities make the belief negative; an all-zero column makes the belief
    /// zero everywhere when that object is seen.
    ///
    /// ## Example
    /// ```text
    /// emission
    ///         O1    O2
    ///     R1  0.7  -0.1
    /// ```
    pub BAD_PROBABILITY, "bad-probability", Error
}

declare_lint! {
    /// ## What it does
    /// Checks the shape of knowledge matrices: every row has one entry per column label,
    /// row labels are the states (the world's rooms, in the same order as the columns of the
    /// transition matrix), no label repeats.
    ///
    /// ## Why is this bad?
    /// A missing entry shifts every following value into the wrong column.
    ///
    /// ## Example
    /// ```text
    /// transition
    ///         R1   R2   R3
    ///     R1  0.7  0.3          # two entries for three columns
    /// ```
    pub MATRIX_DIMENSION, "matrix-dimension", Error
}

declare_lint! {
    /// ## What it does
    /// Reports an emission column for an object that no layout of the world contains (when
    /// at least one layout of the world is loaded).
    ///
    /// ## Why is this bad?
    /// The robot never sees the object, so the column has no effect; usually the name is
    /// misspelt or the layout lacks the object.
    ///
    /// ## Example
    /// ```text
    /// emission
    ///         O1   O2   Q3      # no layout of four_rooms has Q3
    /// ```
    pub UNKNOWN_OBSERVATION, "unknown-observation", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports an `initial` or `target` that is not a state of the knowledge table.
    ///
    /// ## Why is this bad?
    /// The filter cannot start, or can never say the robot is in the target room.
    ///
    /// ## Example
    /// ```text
    /// knowledge prior for four_rooms {
    ///     target R5          # four_rooms has R1..R4
    /// ```
    pub BAD_TARGET, "bad-target", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a knowledge table written `for` one world that an experiment condition (or
    /// `fcmsim sim --knowledge`) runs in another, unless the two agree by name: the table's
    /// states are exactly the other world's rooms, and each of its object columns is an object
    /// class of some layout of that world.
    ///
    /// ## Why is this bad?
    /// The HMM's states and observations are matched to the world by name. Rooms the table does
    /// not know, and objects it has no column for, are silently ignored: the filter runs, but
    /// its belief means nothing.
    ///
    /// ## Example
    /// ```text
    /// (name: "prior", world: "two_rooms", knowledge: Prior("one_to_one"))
    /// // `one_to_one` is written for four_rooms: states R1..R4, two_rooms has A and B
    /// ```
    pub KNOWLEDGE_WORLD_MISMATCH, "knowledge-world-mismatch", Error
}
