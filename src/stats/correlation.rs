//! Pearson and Spearman correlation coefficients with two-sided p-values.

use super::rank::average_ranks;
use super::{StatsError, t_two_sided};

/// A correlation coefficient and its two-sided p-value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correlation {
    /// In `[-1, 1]`.
    pub r: f64,
    /// Two-sided p-value of "no correlation", from `t = r sqrt((n - 2) / (1 - r²))` with
    /// `n - 2` degrees of freedom (0 when `|r| = 1`).
    pub p: f64,
    pub n: usize,
}

fn check_pairs(x: &[f64], y: &[f64], allow_infinite: bool) -> Result<(), StatsError> {
    if x.len() != y.len() {
        return Err(StatsError::LengthMismatch);
    }
    if x.is_empty() {
        return Err(StatsError::Empty);
    }
    if x.len() < 3 {
        return Err(StatsError::TooFew { needed: 3 });
    }
    let bad = |v: &f64| {
        if allow_infinite {
            v.is_nan()
        } else {
            !v.is_finite()
        }
    };
    if x.iter().chain(y).any(bad) {
        return Err(StatsError::NonFinite);
    }
    Ok(())
}

/// Pearson's r of paired samples (scipy `pearsonr(x, y)`, whose beta-distribution p-value is
/// the same as the t form here).
///
/// Errors: lengths differ, fewer than 3 pairs, a non-finite value, a constant sample
/// (`ZeroVariance`).
pub fn pearson(x: &[f64], y: &[f64]) -> Result<Correlation, StatsError> {
    check_pairs(x, y, false)?;
    raw_pearson(x, y)
}

/// Pearson on values already checked (finite, same length >= 3).
pub(crate) fn raw_pearson(x: &[f64], y: &[f64]) -> Result<Correlation, StatsError> {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    let denom = (sxx * syy).sqrt();
    if !(denom > 0.0 && denom.is_finite()) {
        return Err(StatsError::ZeroVariance);
    }
    let r = (sxy / denom).clamp(-1.0, 1.0);
    Ok(Correlation {
        r,
        p: r_p_value(r, n - 2.0),
        n: x.len(),
    })
}

/// Two-sided p-value of a correlation `r` with `df` degrees of freedom.
pub(crate) fn r_p_value(r: f64, df: f64) -> f64 {
    if r.abs() >= 1.0 {
        return 0.0;
    }
    t_two_sided(r * (df / (1.0 - r * r)).sqrt(), df)
}

/// Spearman's rho: Pearson's r of the average ranks (scipy `spearmanr(x, y)`, same t-based
/// p-value). Infinite values are allowed (they rank as extremes).
///
/// Errors: as [`pearson`]; all values of one sample tied gives `ZeroVariance`.
pub fn spearman(x: &[f64], y: &[f64]) -> Result<Correlation, StatsError> {
    check_pairs(x, y, true)?;
    let (rx, _) = average_ranks(x);
    let (ry, _) = average_ranks(y);
    raw_pearson(&rx, &ry)
}
