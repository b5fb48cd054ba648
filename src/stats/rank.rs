//! Ranks with ties and the Mann-Whitney U test (exact and normal approximation).

use statrs::distribution::{ContinuousCDF, Normal};

use super::StatsError;

/// Average ranks (1-based; tied values share the mean of their ranks, R's and scipy's
/// `rankdata` default) and the tie term `Σ (t³ - t)` over groups of `t` tied values.
///
/// NaN must have been rejected by the caller; infinities rank as the extremes.
pub fn average_ranks(x: &[f64]) -> (Vec<f64>, f64) {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&i, &j| x[i].total_cmp(&x[j]));
    let mut ranks = vec![0.0; x.len()];
    let mut ties = 0.0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        // `==` rather than total_cmp so that 0.0 and -0.0 tie.
        while j < order.len() && x[order[j]] == x[order[i]] {
            j += 1;
        }
        let r = (i + j + 1) as f64 / 2.0; // mean of ranks i+1 ..= j
        for &k in &order[i..j] {
            ranks[k] = r;
        }
        let t = (j - i) as f64;
        ties += t * t * t - t;
        i = j;
    }
    (ranks, ties)
}

/// The alternative hypothesis, named as in scipy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Alternative {
    /// The distributions differ.
    TwoSided,
    /// `a` tends to be smaller than `b`.
    Less,
    /// `a` tends to be larger than `b`.
    Greater,
}

impl Alternative {
    /// scipy's spelling: `two-sided`, `less`, `greater`.
    pub fn name(self) -> &'static str {
        match self {
            Alternative::TwoSided => "two-sided",
            Alternative::Less => "less",
            Alternative::Greater => "greater",
        }
    }
}

/// How the p-value of a Mann-Whitney test was (or is to be) obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MwMethod {
    /// Exact when there are no ties and both samples have at most [`EXACT_MAX`] values,
    /// asymptotic otherwise (what [`mann_whitney_u`] uses).
    Auto,
    /// The exact null distribution of U (no ties).
    Exact,
    /// Normal approximation with tie and continuity correction (scipy `asymptotic`).
    Asymptotic,
    /// Every value of both samples is equal: no evidence either way, `p = 1` (scipy: NaN).
    AllTied,
}

impl MwMethod {
    pub fn name(self) -> &'static str {
        match self {
            MwMethod::Auto => "auto",
            MwMethod::Exact => "exact",
            MwMethod::Asymptotic => "asymptotic",
            MwMethod::AllTied => "all tied",
        }
    }
}

/// Largest sample size (each sample) for which `Auto` uses the exact distribution.
///
/// NOTE: 30 keeps the exact count table (degree `n1 n2 <= 900`, `i128` coefficients) cheap
/// and exact; beyond it the normal approximation is accurate to about 3 decimals. scipy's own
/// `auto` switches at 8; pass `MwMethod::Exact` to force exactness (allowed up to
/// [`EXACT_LIMIT`] per sample).
pub const EXACT_MAX: usize = 30;

/// Largest sample size for which `Exact` is honoured (the counts still fit in `i128`:
/// `C(120, 60) < 2^127`). Larger requests fall back to `Asymptotic`.
pub const EXACT_LIMIT: usize = 60;

/// The outcome of a Mann-Whitney U test of `a` against `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MannWhitney {
    /// `U` of the first sample, as scipy reports it: `U_a = R_a - n_a (n_a + 1) / 2` with `R_a`
    /// the sum of `a`'s average ranks in the pooled sample; the number of pairs `(a_i, b_j)`
    /// with `a_i > b_j`, plus one half per tie. `U_b = n_a n_b - U_a`.
    pub u: f64,
    pub p: f64,
    pub alternative: Alternative,
    /// `Exact`, `Asymptotic` or `AllTied` (never `Auto`).
    pub method: MwMethod,
    /// The standardised statistic of the normal approximation (`None` for exact / all tied).
    pub z: Option<f64>,
}

/// Mann-Whitney U test with `MwMethod::Auto`: exact when there are no ties and both samples
/// have at most [`EXACT_MAX`] values, the normal approximation otherwise.
pub fn mann_whitney_u(
    a: &[f64],
    b: &[f64],
    alternative: Alternative,
) -> Result<MannWhitney, StatsError> {
    mann_whitney_u_with(a, b, alternative, MwMethod::Auto)
}

/// Mann-Whitney U test with a chosen method, matching scipy's `mannwhitneyu(a, b,
/// alternative=..., method=..., use_continuity=True)`.
///
/// - Exact: `greater`: `p = P(U >= U_a)`, `less`: `p = P(U <= U_a)`, two-sided: twice the
///   smaller of the two, at most 1. `Exact` with ties (or samples over [`EXACT_LIMIT`]) is
///   not defined and falls back to `Asymptotic`; `method` in the result says which was used.
/// - Asymptotic: `μ = n_a n_b / 2`, `σ² = n_a n_b / 12 ((n + 1) - Σ(t³ - t) / (n (n - 1)))`;
///   `greater` uses `U = U_a`, `less` `U = U_b`, two-sided `U = max(U_a, U_b)`;
///   `z = (U - μ - 1/2) / σ`, `p = P(Z >= z)`, doubled for two-sided, at most 1.
///
/// Errors: an empty sample, a NaN. Infinite values rank as extremes (a censored time may be
/// +inf).
pub fn mann_whitney_u_with(
    a: &[f64],
    b: &[f64],
    alternative: Alternative,
    method: MwMethod,
) -> Result<MannWhitney, StatsError> {
    if a.is_empty() || b.is_empty() {
        return Err(StatsError::Empty);
    }
    if a.iter().chain(b).any(|v| v.is_nan()) {
        return Err(StatsError::NonFinite);
    }
    let (n1, n2) = (a.len(), b.len());
    let pooled: Vec<f64> = a.iter().chain(b).copied().collect();
    let (ranks, ties) = average_ranks(&pooled);
    let r1: f64 = ranks[..n1].iter().sum();
    let u1 = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let nn = (n1 * n2) as f64;
    let u2 = nn - u1;
    let n = (n1 + n2) as f64;
    if pooled.iter().all(|&v| v == pooled[0]) {
        return Ok(MannWhitney {
            u: u1,
            p: 1.0,
            alternative,
            method: MwMethod::AllTied,
            z: None,
        });
    }
    let exact = ties == 0.0
        && match method {
            MwMethod::Auto => n1 <= EXACT_MAX && n2 <= EXACT_MAX,
            MwMethod::Exact => n1 <= EXACT_LIMIT && n2 <= EXACT_LIMIT,
            MwMethod::Asymptotic | MwMethod::AllTied => false,
        };
    if exact {
        let counts = u_counts(n1, n2);
        let total: f64 = counts.iter().map(|&c| c as f64).sum();
        // P(U >= k), summed in exact integers before the single division.
        let at_least = |k: usize| -> f64 {
            let s: i128 = counts[k.min(counts.len())..].iter().sum();
            s as f64 / total
        };
        let k = u1.round() as usize;
        let greater = at_least(k);
        // P(U <= k) = P(U >= n1 n2 - k) by symmetry.
        let less = at_least(n1 * n2 - k);
        let p = match alternative {
            Alternative::Greater => greater,
            Alternative::Less => less,
            Alternative::TwoSided => 2.0 * greater.min(less),
        };
        return Ok(MannWhitney {
            u: u1,
            p: p.clamp(0.0, 1.0),
            alternative,
            method: MwMethod::Exact,
            z: None,
        });
    }
    let mu = nn / 2.0;
    let sigma = (nn / 12.0 * ((n + 1.0) - ties / (n * (n - 1.0)))).sqrt();
    let u = match alternative {
        Alternative::Greater => u1,
        Alternative::Less => u2,
        Alternative::TwoSided => u1.max(u2),
    };
    // sigma > 0 here: not all values are tied, so n >= 2 and the tie term is below n^3 - n.
    let z = (u - mu - 0.5) / sigma;
    let mut p = Normal::standard().sf(z);
    if alternative == Alternative::TwoSided {
        p *= 2.0;
    }
    Ok(MannWhitney {
        u: u1,
        p: p.clamp(0.0, 1.0),
        alternative,
        method: MwMethod::Asymptotic,
        z: Some(z),
    })
}

/// `counts[u]`: the number of arrangements of `n1` and `n2` distinct values giving `U = u`,
/// the coefficients of the Gaussian binomial `[n1 + n2 choose n1]_q`, built as
/// `Π_{i=1..n1} (1 - q^(n2+i)) / (1 - q^i)`; each partial product is itself a Gaussian
/// binomial, so coefficients stay non-negative integers.
fn u_counts(n1: usize, n2: usize) -> Vec<i128> {
    let degree = n1 * n2;
    let mut c = vec![0i128; degree + 1];
    c[0] = 1;
    for i in 1..=n1 {
        // Multiply by (1 - q^(n2 + i)), from the top down.
        let shift = n2 + i;
        for d in (shift..=degree).rev() {
            c[d] -= c[d - shift];
        }
        // Divide by (1 - q^i): c[d] += c[d - i], from the bottom up.
        for d in i..=degree {
            c[d] += c[d - i];
        }
    }
    c
}
