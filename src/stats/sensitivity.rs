//! Parameter analyses in the manner of the R package Spartan: Latin-hypercube designs,
//! partial rank correlation (PRCC), one-at-a-time robustness and aleatory analysis.

use nalgebra::{DMatrix, DVector};
use rand::RngExt;
use statrs::distribution::{ContinuousCDF, Normal};

use super::StatsError;
use super::correlation::{r_p_value, raw_pearson};
use super::describe::quantile_sorted;
use super::effect::{ATest, Thresholds, a12_with, scaled};
use super::rank::average_ranks;
use crate::rng::Rng;

/// A named parameter and the interval it is sampled from.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterRange {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    /// A whole-number parameter (a swarm size, a count): sampled from the integers `lo..=hi`,
    /// which must then be whole numbers themselves.
    pub whole: bool,
}

impl ParameterRange {
    /// A real parameter in `[lo, hi]`.
    pub fn real(name: impl Into<String>, lo: f64, hi: f64) -> ParameterRange {
        ParameterRange {
            name: name.into(),
            lo,
            hi,
            whole: false,
        }
    }
}

/// A sampling design: `points[i][j]` is parameter `j`'s value in sample `i`.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    pub names: Vec<String>,
    pub points: Vec<Vec<f64>>,
}

/// A Latin-hypercube design of `samples` points over `parameters` (Spartan's
/// `lhc_generate_lhc_sample` with the `normal` algorithm, i.e. R `lhs::randomLHS`).
///
/// Each parameter's range is cut into `samples` equal strata; every stratum is used exactly
/// once per parameter, stratum order is an independent random permutation per parameter, and
/// the point lies uniformly inside its stratum: `lo + (hi - lo) (stratum + u) / samples`.
///
/// Draw order (for reproducibility): parameter by parameter, first a Fisher-Yates shuffle of
/// the strata (`random_range(0..=i)` for `i = samples - 1` down to 1), then `samples` uniform
/// `u` in `[0, 1)`.
///
/// Errors: `samples == 0` (`Empty`); a range with non-finite bounds or `lo > hi`
/// (`OutOfRange`). `lo == hi` gives that constant.
pub fn latin_hypercube(
    parameters: &[ParameterRange],
    samples: usize,
    rng: &mut Rng,
) -> Result<Design, StatsError> {
    if samples == 0 {
        return Err(StatsError::Empty);
    }
    if parameters.iter().any(|p| {
        !(p.lo.is_finite() && p.hi.is_finite() && p.lo <= p.hi)
            || (p.whole && (p.lo.fract() != 0.0 || p.hi.fract() != 0.0))
    }) {
        return Err(StatsError::OutOfRange);
    }
    let mut points = vec![vec![0.0; parameters.len()]; samples];
    let mut strata: Vec<usize> = Vec::with_capacity(samples);
    for (j, p) in parameters.iter().enumerate() {
        strata.clear();
        strata.extend(0..samples);
        for i in (1..samples).rev() {
            let k = rng.random_range(0..=i);
            strata.swap(i, k);
        }
        for (point, &s) in points.iter_mut().zip(&strata) {
            let u: f64 = rng.random();
            let at = (s as f64 + u) / samples as f64;
            // NOTE: a whole-number parameter stratifies [lo, hi + 1) and takes the floor, so
            // every integer of lo..=hi is equally likely (rounding a draw in [lo, hi] would give
            // the two ends half the weight) and the design stays a Latin hypercube.
            let x = if p.whole {
                (p.lo + ((p.hi - p.lo + 1.0) * at).floor()).min(p.hi)
            } else {
                p.lo + (p.hi - p.lo) * at
            };
            point[j] = x.clamp(p.lo, p.hi);
        }
    }
    Ok(Design {
        names: parameters.iter().map(|p| p.name.clone()).collect(),
        points,
    })
}

/// One parameter's partial rank correlation with the response.
#[derive(Clone, Debug, PartialEq)]
pub struct Prcc {
    pub parameter: String,
    /// The coefficient and its p-value, or why it is undefined (`ZeroVariance` for a
    /// parameter that is constant or a linear function of the others' ranks).
    pub result: Result<PrccValue, StatsError>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrccValue {
    /// In `[-1, 1]`.
    pub coefficient: f64,
    /// Two-sided p-value from `t = r sqrt(df / (1 - r²))`, `df = n - 2 - (k - 1)` for `k`
    /// parameters (a partial correlation controlling for `k - 1` variables).
    pub p: f64,
    /// The p-value Spartan reports: its `pcor.test` (after S. Kim) takes the same statistic
    /// `t` but the standard normal tail, `2 P(Z >= |t|)`, which is smaller than the t tail for
    /// few design points. Kept to compare with Spartan's published tables.
    pub p_spartan: f64,
}

/// Partial rank correlation coefficients of `response` (one value per design point, e.g. the
/// median of a measure over the point's replicate runs, as Spartan does) with each parameter.
///
/// Computation: every parameter column and the response are replaced by their average ranks.
/// For parameter `j`, the ranks of `j` and of the response are each regressed by least
/// squares (with an intercept) on the ranks of all other parameters; the PRCC is Pearson's r
/// of the two residual vectors. Least squares uses nalgebra's SVD (robust to collinear
/// columns).
///
/// Errors (whole call): `points` and `response` differ in length (`LengthMismatch`); a point
/// with the wrong number of values (`LengthMismatch`); a NaN (`NonFinite`); fewer than
/// `k + 2` points (`TooFew`), so that `df >= 1`.
pub fn prcc(design: &Design, response: &[f64]) -> Result<Vec<Prcc>, StatsError> {
    let n = design.points.len();
    let k = design.names.len();
    if n != response.len() || design.points.iter().any(|p| p.len() != k) {
        return Err(StatsError::LengthMismatch);
    }
    if response
        .iter()
        .chain(design.points.iter().flatten())
        .any(|v| v.is_nan())
    {
        return Err(StatsError::NonFinite);
    }
    if n < k + 2 {
        return Err(StatsError::TooFew { needed: k + 2 });
    }
    let columns: Vec<Vec<f64>> = (0..k)
        .map(|j| {
            let col: Vec<f64> = design.points.iter().map(|p| p[j]).collect();
            average_ranks(&col).0
        })
        .collect();
    let ry = DVector::from_vec(average_ranks(response).0);
    let df = (n - 2 - (k - 1)) as f64;
    let mut out = Vec::with_capacity(k);
    for j in 0..k {
        // Design matrix: intercept and the other parameters' ranks.
        let others = DMatrix::from_fn(n, k, |i, c| match c {
            0 => 1.0,
            c => columns[if c - 1 < j { c - 1 } else { c }][i],
        });
        let xj = DVector::from_column_slice(&columns[j]);
        let result = residuals(&others, &xj)
            .zip(residuals(&others, &ry))
            .ok_or(StatsError::ZeroVariance)
            .and_then(|(ex, ey)| raw_pearson(ex.as_slice(), ey.as_slice()))
            .map(|c| PrccValue {
                coefficient: c.r,
                p: r_p_value(c.r, df),
                p_spartan: normal_p_value(c.r, df),
            });
        out.push(Prcc {
            parameter: design.names[j].clone(),
            result,
        });
    }
    Ok(out)
}

/// `2 P(Z >= |r sqrt(df / (1 - r²))|)`, 0 when `|r| = 1`.
fn normal_p_value(r: f64, df: f64) -> f64 {
    if r.abs() >= 1.0 {
        return 0.0;
    }
    let t = r * (df / (1.0 - r * r)).sqrt();
    (2.0 * Normal::standard().sf(t.abs())).clamp(0.0, 1.0)
}

/// `y - X β` for the least-squares `β`.
fn residuals(x: &DMatrix<f64>, y: &DVector<f64>) -> Option<DVector<f64>> {
    let svd = x.clone().svd(true, true);
    let beta = svd.solve(y, 1e-10).ok()?;
    let mut e = y - x * beta;
    // Residuals at rounding level are zero: a parameter that the others determine has no
    // partial correlation to speak of.
    let scale = y.norm().max(1.0);
    e.iter_mut().for_each(|v| {
        if v.abs() < 1e-9 * scale {
            *v = 0.0
        }
    });
    Some(e)
}

/// The runs of one perturbed parameter value, for [`robustness`].
#[derive(Clone, Copy, Debug)]
pub struct Perturbation<'a> {
    pub parameter: &'a str,
    pub value: f64,
    /// The response of every run at this value.
    pub samples: &'a [f64],
}

/// One row of a robustness analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustnessRow {
    pub parameter: String,
    pub value: f64,
    /// `A12(perturbed, baseline)` and its class, or why it is undefined.
    pub a: Result<ATest, StatsError>,
}

/// One-at-a-time robustness (Spartan's `oat_analyseAllParams`): for every perturbed value,
/// the A-test of its runs against the baseline's, `A12(perturbed, baseline)`: above 0.5 the
/// perturbation raises the response. The class uses the scaled A, so the direction does not
/// change it; a behaviour is called robust to a value whose effect is negligible.
pub fn robustness(
    baseline: &[f64],
    perturbations: &[Perturbation],
    thresholds: &Thresholds,
) -> Vec<RobustnessRow> {
    perturbations
        .iter()
        .map(|p| RobustnessRow {
            parameter: p.parameter.to_string(),
            value: p.value,
            a: a12_with(p.samples, baseline, thresholds),
        })
        .collect()
}

/// One sample size of an aleatory analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct AleatoryRow {
    /// Runs per subset.
    pub n: usize,
    /// Scaled A (`max(A, 1 - A)`) of subset 1 against each of subsets 2.., in order.
    pub scaled_a: Vec<f64>,
    pub max_a: f64,
    /// Median (type 7) of `scaled_a`.
    pub median_a: f64,
}

/// The outcome of an aleatory analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct Aleatory {
    pub rows: Vec<AleatoryRow>,
    /// The threshold `max_a` is compared with (the preset's small-effect threshold).
    pub threshold: f64,
    /// The smallest `n` whose `max_a` is below `threshold`; `None` if none is.
    pub recommended: Option<usize>,
}

/// Aleatory uncertainty analysis (Spartan's `aa_sampleSizeSummary` / `aa_getATestResults`):
/// how many runs it takes for the stochasticity of the simulation to stop mattering.
///
/// `runs` holds one response per independent run (Spartan: the median of a measure within a
/// run). For each `n` in `sizes`, `subsets` subsets of `n` runs are formed; the A-test of
/// subset 1 against each other subset is taken, scaled to `max(A, 1 - A)`; the row reports
/// the maximum and median. `recommended` is the smallest `n` whose maximum is below
/// `thresholds.small` (0.56 for Vargha-Delaney: less than a small effect).
///
/// Subsets are disjoint when `runs` holds at least `subsets * n` values (consecutive chunks
/// of one random permutation of the runs, per `n`), as Spartan's fresh runs are; otherwise
/// each subset is drawn without replacement independently (subsets then overlap, which makes
/// them look more alike: say so when reporting). Randomness: per `n`, one Fisher-Yates
/// shuffle of the run indices (`random_range(0..=i)`, `i` from the last index down), plus one
/// more shuffle per subset when subsets overlap.
///
/// Errors: fewer than 2 subsets or an empty `sizes` (`TooFew`), an `n` of 0 or larger than
/// `runs` (`OutOfRange`), a NaN (`NonFinite`), an empty `runs` (`Empty`).
pub fn aleatory(
    runs: &[f64],
    sizes: &[usize],
    subsets: usize,
    thresholds: &Thresholds,
    rng: &mut Rng,
) -> Result<Aleatory, StatsError> {
    if runs.is_empty() {
        return Err(StatsError::Empty);
    }
    if runs.iter().any(|v| v.is_nan()) {
        return Err(StatsError::NonFinite);
    }
    if subsets < 2 || sizes.is_empty() {
        return Err(StatsError::TooFew { needed: 2 });
    }
    if sizes.iter().any(|&n| n == 0 || n > runs.len()) {
        return Err(StatsError::OutOfRange);
    }
    let mut order: Vec<usize> = (0..runs.len()).collect();
    let shuffle = |order: &mut Vec<usize>, rng: &mut Rng| {
        for i in (1..order.len()).rev() {
            let k = rng.random_range(0..=i);
            order.swap(i, k);
        }
    };
    let mut rows = Vec::with_capacity(sizes.len());
    for &n in sizes {
        let disjoint = runs.len() >= subsets * n;
        let mut groups: Vec<Vec<f64>> = Vec::with_capacity(subsets);
        shuffle(&mut order, rng);
        for g in 0..subsets {
            if disjoint {
                groups.push(order[g * n..(g + 1) * n].iter().map(|&i| runs[i]).collect());
            } else {
                if g > 0 {
                    shuffle(&mut order, rng);
                }
                groups.push(order[..n].iter().map(|&i| runs[i]).collect());
            }
        }
        let mut scaled_a = Vec::with_capacity(subsets - 1);
        for g in &groups[1..] {
            scaled_a.push(scaled(a12_with(&groups[0], g, thresholds)?.a));
        }
        let mut sorted = scaled_a.clone();
        sorted.sort_by(f64::total_cmp);
        rows.push(AleatoryRow {
            n,
            max_a: *sorted.last().unwrap_or(&0.5),
            median_a: quantile_sorted(&sorted, 0.5),
            scaled_a,
        });
    }
    let recommended = rows
        .iter()
        .filter(|r| r.max_a < thresholds.small)
        .map(|r| r.n)
        .min();
    Ok(Aleatory {
        rows,
        threshold: thresholds.small,
        recommended,
    })
}
