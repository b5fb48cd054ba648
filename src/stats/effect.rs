//! The Vargha-Delaney A12 effect size and its qualitative magnitude.

use super::StatsError;
use super::rank::average_ranks;

/// Qualitative size of an effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Magnitude {
    Negligible,
    Small,
    Medium,
    Large,
}

impl Magnitude {
    pub fn name(self) -> &'static str {
        match self {
            Magnitude::Negligible => "negligible",
            Magnitude::Small => "small",
            Magnitude::Medium => "medium",
            Magnitude::Large => "large",
        }
    }
}

/// Thresholds on the *scaled* A (`max(A, 1 - A)`, so that `A` and `1 - A` are the same size)
/// at and above which an effect is small, medium, large.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// Name to print with results.
    pub name: &'static str,
    pub small: f64,
    pub medium: f64,
    pub large: f64,
}

/// Vargha and Delaney (2000), "A critique and improvement of the CL common language effect
/// size statistics of McGraw and Wong": 0.56 small, 0.64 medium, 0.71 large (the study's and
/// Spartan's preset).
pub const VARGHA_DELANEY_2000: Thresholds = Thresholds {
    name: "Vargha-Delaney 2000",
    small: 0.56,
    medium: 0.64,
    large: 0.71,
};

/// The thresholds of Spartan's aleatory-analysis tutorial scripts (0.56 / 0.66 / 0.73), for
/// comparison with analyses made with Spartan's defaults; not the study's preset.
pub const SPARTAN_TUTORIAL: Thresholds = Thresholds {
    name: "Spartan tutorial",
    small: 0.56,
    medium: 0.66,
    large: 0.73,
};

impl Thresholds {
    /// The class of `a`: by `max(a, 1 - a)`, `>= large` large, `>= medium` medium,
    /// `>= small` small, otherwise negligible (a value on a threshold belongs to the larger
    /// class).
    pub fn classify(&self, a: f64) -> Magnitude {
        let s = scaled(a);
        if s >= self.large {
            Magnitude::Large
        } else if s >= self.medium {
            Magnitude::Medium
        } else if s >= self.small {
            Magnitude::Small
        } else {
            Magnitude::Negligible
        }
    }
}

/// `max(a, 1 - a)`: the distance from "no effect" folded above 0.5.
pub fn scaled(a: f64) -> f64 {
    a.max(1.0 - a)
}

/// An A-test result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ATest {
    /// `A12(a, b)`: probability that a value drawn from `a` is larger than one drawn from `b`,
    /// ties counting one half. 0.5 = no effect; above 0.5 `a` tends to be larger.
    pub a: f64,
    /// `max(a, 1 - a)`.
    pub scaled: f64,
    pub magnitude: Magnitude,
    /// Name of the thresholds preset used.
    pub preset: &'static str,
}

/// `A12(a, b)` with [`VARGHA_DELANEY_2000`].
pub fn a12(a: &[f64], b: &[f64]) -> Result<ATest, StatsError> {
    a12_with(a, b, &VARGHA_DELANEY_2000)
}

/// `A12(a, b) = (R_a / n_a - (n_a + 1) / 2) / n_b` with `R_a` the sum of `a`'s average ranks
/// in the pooled sample (Vargha and Delaney's formula, as in Spartan's `atest`); equal to
/// `U_a / (n_a n_b)` of the Mann-Whitney test. All values tied give exactly 0.5.
///
/// Errors: an empty sample, a NaN (infinite values rank as extremes).
pub fn a12_with(a: &[f64], b: &[f64], thresholds: &Thresholds) -> Result<ATest, StatsError> {
    if a.is_empty() || b.is_empty() {
        return Err(StatsError::Empty);
    }
    if a.iter().chain(b).any(|v| v.is_nan()) {
        return Err(StatsError::NonFinite);
    }
    let pooled: Vec<f64> = a.iter().chain(b).copied().collect();
    let (ranks, _) = average_ranks(&pooled);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let ra: f64 = ranks[..a.len()].iter().sum();
    let value = ((ra / na - (na + 1.0) / 2.0) / nb).clamp(0.0, 1.0);
    Ok(ATest {
        a: value,
        scaled: scaled(value),
        magnitude: thresholds.classify(value),
        preset: thresholds.name,
    })
}
