//! Statistics: rank tests, effect sizes, t-tests, correlations, sampling.
//!
//! Everything the study's analyses need (section 9), with the conventions of the tools the
//! study's numbers come from: scipy for the tests and correlations, R / numpy for quantiles,
//! the R package Spartan for the A-test, Latin-hypercube, PRCC, robustness and aleatory
//! analyses.
//!
//! - [`describe`]: mean, variance, median, quantiles (R type 7 / numpy `linear`), box-plot
//!   numbers.
//! - [`rank`]: average ranks, Mann-Whitney U (exact or normal approximation).
//! - [`effect`]: Vargha-Delaney A12 and its magnitude class.
//! - [`ttest`]: Student and Welch two-sample t-tests.
//! - [`correlation`]: Pearson and Spearman coefficients with p-values.
//! - [`sensitivity`]: Latin-hypercube designs, PRCC, one-at-a-time robustness, aleatory
//!   analysis.
//!
//! NOTE: no function here panics or returns NaN. Inputs on which a statistic is undefined
//! (empty samples, too few values, zero variance, NaN) give a [`StatsError`] that says which;
//! the few degenerate cases with a natural answer (all values tied in a rank test) return it
//! and say so in the result.

pub mod correlation;
pub mod describe;
pub mod effect;
pub mod rank;
pub mod sensitivity;
pub mod ttest;

pub use correlation::{Correlation, pearson, spearman};
pub use describe::{BoxStats, box_stats, mean, median, quantile, variance};
pub use effect::{
    ATest, Magnitude, SPARTAN_TUTORIAL, Thresholds, VARGHA_DELANEY_2000, a12, a12_with,
};
pub use rank::{Alternative, MannWhitney, MwMethod, mann_whitney_u, mann_whitney_u_with};
pub use ttest::{TTest, student_t_test, welch_t_test};

/// Why a statistic could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum StatsError {
    /// A sample has no values.
    #[error("empty sample")]
    Empty,
    /// Fewer values than the statistic needs (`needed` per sample, or in total).
    #[error("too few values: at least {needed} needed")]
    TooFew { needed: usize },
    /// A NaN (or, for moment-based statistics, an infinite value) in the input.
    #[error("non-finite value in the input")]
    NonFinite,
    /// Paired inputs of different lengths.
    #[error("paired samples differ in length")]
    LengthMismatch,
    /// A variance the statistic divides by is zero (constant sample, all values tied).
    #[error("zero variance")]
    ZeroVariance,
    /// A probability or range argument outside its domain (quantile outside [0, 1], an
    /// empty parameter range, ...).
    #[error("argument out of range")]
    OutOfRange,
}

/// Regularised incomplete beta `I_x(a, b)` for the p-values of t statistics; the arguments
/// are valid by construction at every call site, and anything else reads as 1 (no evidence).
pub(crate) fn beta_reg(a: f64, b: f64, x: f64) -> f64 {
    statrs::function::beta::checked_beta_reg(a, b, x.clamp(0.0, 1.0)).unwrap_or(1.0)
}

/// Two-sided p-value of a Student t statistic with `df` degrees of freedom:
/// `P(|T| >= |t|) = I_{df / (df + t^2)}(df / 2, 1 / 2)`, accurate far into the tails.
pub(crate) fn t_two_sided(t: f64, df: f64) -> f64 {
    if t.is_infinite() {
        return 0.0;
    }
    beta_reg(df / 2.0, 0.5, df / (df + t * t)).clamp(0.0, 1.0)
}
