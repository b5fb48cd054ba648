//! Two-sample t-tests: Student (pooled variance) and Welch (unequal variances).

use super::describe::{mean, variance};
use super::{StatsError, t_two_sided};

/// A two-sample t-test result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TTest {
    /// `(mean(a) - mean(b)) / se`.
    pub t: f64,
    /// Degrees of freedom (Welch: the Welch-Satterthwaite value, not rounded).
    pub df: f64,
    /// Two-sided p-value, `P(|T| >= |t|)`.
    pub p: f64,
    /// `mean(a) - mean(b)`.
    pub mean_difference: f64,
}

fn moments(a: &[f64], b: &[f64]) -> Result<(f64, f64, f64, f64), StatsError> {
    if a.is_empty() || b.is_empty() {
        return Err(StatsError::Empty);
    }
    if a.len() < 2 || b.len() < 2 {
        return Err(StatsError::TooFew { needed: 2 });
    }
    Ok((mean(a)?, mean(b)?, variance(a)?, variance(b)?))
}

/// Student's t-test with pooled variance (scipy `ttest_ind(a, b)`):
/// `s² = ((n_a - 1) s_a² + (n_b - 1) s_b²) / (n_a + n_b - 2)`,
/// `t = (m_a - m_b) / (s sqrt(1/n_a + 1/n_b))`, `df = n_a + n_b - 2`.
///
/// Errors: a sample with fewer than 2 values, a non-finite value, both samples constant
/// (`ZeroVariance`).
pub fn student_t_test(a: &[f64], b: &[f64]) -> Result<TTest, StatsError> {
    let (ma, mb, va, vb) = moments(a, b)?;
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let df = na + nb - 2.0;
    let pooled = ((na - 1.0) * va + (nb - 1.0) * vb) / df;
    let se = (pooled * (1.0 / na + 1.0 / nb)).sqrt();
    finish(ma - mb, se, df)
}

/// Welch's t-test (scipy `ttest_ind(a, b, equal_var=False)`):
/// `t = (m_a - m_b) / sqrt(s_a²/n_a + s_b²/n_b)`,
/// `df = (s_a²/n_a + s_b²/n_b)² / ((s_a²/n_a)² / (n_a - 1) + (s_b²/n_b)² / (n_b - 1))`.
///
/// Errors: as [`student_t_test`].
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Result<TTest, StatsError> {
    let (ma, mb, va, vb) = moments(a, b)?;
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (qa, qb) = (va / na, vb / nb);
    let se = (qa + qb).sqrt();
    let df = (qa + qb).powi(2) / (qa * qa / (na - 1.0) + qb * qb / (nb - 1.0));
    finish(ma - mb, se, df)
}

fn finish(diff: f64, se: f64, df: f64) -> Result<TTest, StatsError> {
    if !(se > 0.0 && se.is_finite() && df > 0.0 && df.is_finite()) {
        return Err(StatsError::ZeroVariance);
    }
    let t = diff / se;
    Ok(TTest {
        t,
        df,
        p: t_two_sided(t, df),
        mean_difference: diff,
    })
}
