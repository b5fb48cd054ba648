//! Descriptive statistics: mean, sample variance, median and quantiles.

use super::StatsError;

fn finite(x: &[f64]) -> Result<(), StatsError> {
    if x.is_empty() {
        Err(StatsError::Empty)
    } else if x.iter().any(|v| !v.is_finite()) {
        Err(StatsError::NonFinite)
    } else {
        Ok(())
    }
}

/// Arithmetic mean.
pub fn mean(x: &[f64]) -> Result<f64, StatsError> {
    finite(x)?;
    Ok(x.iter().sum::<f64>() / x.len() as f64)
}

/// Sample variance with `n - 1` in the denominator (R `var`, numpy `var(ddof=1)`); needs two
/// values.
pub fn variance(x: &[f64]) -> Result<f64, StatsError> {
    finite(x)?;
    if x.len() < 2 {
        return Err(StatsError::TooFew { needed: 2 });
    }
    let m = mean(x)?;
    Ok(x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64)
}

/// The `p`-quantile, `0 <= p <= 1`, by **R's type 7** definition (also numpy's default
/// `method="linear"` and Excel's `PERCENTILE.INC`): with the values sorted ascending,
/// `x_(0) <= ... <= x_(n-1)`, and `h = (n - 1) p`, the quantile is
/// `x_(floor h) + (h - floor h) (x_(floor h + 1) - x_(floor h))`.
///
/// Infinite values are allowed (a censored time may be recorded as +inf); NaN is not. When
/// interpolation involves an infinite value the result is that infinity (numpy would give NaN
/// for `-inf` on the left), never NaN.
pub fn quantile(x: &[f64], p: f64) -> Result<f64, StatsError> {
    if x.is_empty() {
        return Err(StatsError::Empty);
    }
    if x.iter().any(|v| v.is_nan()) {
        return Err(StatsError::NonFinite);
    }
    if !(0.0..=1.0).contains(&p) {
        return Err(StatsError::OutOfRange);
    }
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    Ok(quantile_sorted(&sorted, p))
}

/// [`quantile`] on values already sorted ascending (no checks).
pub(crate) fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let frac = h - lo as f64;
    if frac == 0.0 || lo + 1 >= sorted.len() {
        return sorted[lo];
    }
    let (a, b) = (sorted[lo], sorted[lo + 1]);
    if a == b || a.is_infinite() {
        a
    } else if b.is_infinite() {
        b
    } else {
        a + frac * (b - a)
    }
}

/// The median: [`quantile`] at 0.5 (the middle value, or the mean of the two middle ones).
pub fn median(x: &[f64]) -> Result<f64, StatsError> {
    quantile(x, 0.5)
}

/// The numbers a box plot draws (Tukey's convention, as R `boxplot` and matplotlib), with
/// quartiles by [`quantile`] (type 7; R's `boxplot` uses hinges, which can differ slightly
/// for small samples).
#[derive(Clone, Debug, PartialEq)]
pub struct BoxStats {
    pub n: usize,
    pub min: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub max: f64,
    /// Smallest value at or above `q1 - 1.5 IQR`.
    pub whisker_lo: f64,
    /// Largest value at or below `q3 + 1.5 IQR`.
    pub whisker_hi: f64,
    /// Values outside the whiskers, ascending.
    pub outliers: Vec<f64>,
}

/// [`BoxStats`] of `x`. Errors: empty, or a non-finite value (a log-scale plot of censored
/// times must drop or cap them first).
pub fn box_stats(x: &[f64]) -> Result<BoxStats, StatsError> {
    finite(x)?;
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    let q1 = quantile_sorted(&sorted, 0.25);
    let q3 = quantile_sorted(&sorted, 0.75);
    let iqr = q3 - q1;
    let (lo_fence, hi_fence) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let inside = || {
        sorted
            .iter()
            .copied()
            .filter(|&v| v >= lo_fence && v <= hi_fence)
    };
    // The quartiles lie inside the fences, so `inside` is never empty.
    let whisker_lo = inside().next().unwrap_or(q1);
    let whisker_hi = inside().next_back().unwrap_or(q3);
    Ok(BoxStats {
        n: sorted.len(),
        min: sorted[0],
        q1,
        median: quantile_sorted(&sorted, 0.5),
        q3,
        max: sorted[sorted.len() - 1],
        whisker_lo,
        whisker_hi,
        outliers: sorted
            .iter()
            .copied()
            .filter(|&v| v < lo_fence || v > hi_fence)
            .collect(),
    })
}
