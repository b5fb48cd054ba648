//! Tests of the stats module against reference values from scipy 1.17.1 / numpy 2.4.6.
//!
//! Each reference says the call that produced it. A12 and PRCC references were computed in
//! numpy (the code is in the comments), other small cases by hand.

// The samples contain 3.14 as a measurement, not as an approximation of pi.
#![allow(clippy::approx_constant)]

use fcmsim::rng::derive;
use fcmsim::stats::effect::scaled;
use fcmsim::stats::rank::average_ranks;
use fcmsim::stats::sensitivity::{
    Design, ParameterRange, Perturbation, aleatory, latin_hypercube, prcc, robustness,
};
use fcmsim::stats::{
    Alternative, Magnitude, MwMethod, StatsError, VARGHA_DELANEY_2000, a12, box_stats,
    mann_whitney_u, mann_whitney_u_with, mean, median, pearson, quantile, spearman, student_t_test,
    variance, welch_t_test,
};

#[track_caller]
fn close(actual: f64, expected: f64, tol: f64) {
    assert!(
        (actual - expected).abs() <= tol * expected.abs().max(1e-300),
        "{actual} vs {expected}"
    );
}

// Shared samples. `A` and `B` have ties inside `B` (1.06, 1.29) and none across.
const A: [f64; 9] = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30];
const B: [f64; 9] = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29];
const C: [f64; 13] = [
    0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29, 0.95, 1.12, 0.73, 1.41,
];
const X: [f64; 7] = [12.5, 7.1, 30.2, 18.4, 9.9, 22.0, 15.3];
const Y: [f64; 8] = [25.1, 31.7, 19.6, 40.2, 28.8, 35.5, 17.2, 44.0];

#[track_caller]
fn mwu(a: &[f64], b: &[f64], alt: Alternative, method: MwMethod, u: f64, p: f64, used: MwMethod) {
    let r = mann_whitney_u_with(a, b, alt, method).unwrap();
    assert_eq!(r.method, used, "{alt:?}");
    assert_eq!(r.u, u, "{alt:?}");
    close(r.p, p, 1e-9);
}

#[test]
fn mann_whitney_exact_small() {
    // scipy.stats.mannwhitneyu(X, Y, alternative=alt, method="exact"), scipy 1.17.1:
    // two-sided U=7.0 p=0.013986013986013986; less 0.006993006993006993;
    // greater 0.9953379953379954.
    let e = MwMethod::Exact;
    mwu(
        &X,
        &Y,
        Alternative::TwoSided,
        e,
        7.0,
        0.013986013986013986,
        e,
    );
    mwu(&X, &Y, Alternative::Less, e, 7.0, 0.006993006993006993, e);
    mwu(&X, &Y, Alternative::Greater, e, 7.0, 0.9953379953379954, e);
    // Auto picks exact for small samples without ties.
    let r = mann_whitney_u(&X, &Y, Alternative::Less).unwrap();
    assert_eq!(r.method, MwMethod::Exact);
    assert_eq!(r.z, None);
}

const BIG_A: [f64; 25] = [
    11.0368, 12.4649, 10.9913, 6.0905, 12.7161, 11.3391, 8.3891, 11.7434, 11.0937, 10.8824,
    10.0853, 11.6401, 7.7906, 9.5113, 8.5536, 11.7965, 10.1192, 9.1226, 7.6543, 9.2284, 10.0244,
    9.1732, 13.8822, 13.0202, 1.8665,
];
const BIG_B: [f64; 30] = [
    5.833, 10.9757, 10.2334, 12.1409, 12.152, 17.8535, 8.1639, 10.3672, 17.6283, 13.4401, 13.4892,
    9.958, 6.5558, 12.0024, 11.827, 7.8179, 9.4503, 11.2839, 8.6657, 11.2052, 11.7864, 11.6068,
    9.9811, 13.2812, 14.1735, 12.4625, 9.0453, 13.695, 9.9957, 14.1375,
];

#[test]
fn mann_whitney_exact_at_25_by_30() {
    // BIG_A = np.round(rng.normal(10, 3, 25), 4), BIG_B = np.round(rng.normal(11.5, 3, 30), 4)
    // with rng = np.random.default_rng(1); no ties.
    // scipy.stats.mannwhitneyu(BIG_A, BIG_B, alternative=alt, method="exact"):
    // U=275.0; two-sided 0.09275667524528056, less 0.04637833762264028,
    // greater 0.9552654357786361.
    let (e, auto) = (MwMethod::Exact, MwMethod::Auto);
    mwu(
        &BIG_A,
        &BIG_B,
        Alternative::TwoSided,
        auto,
        275.0,
        0.09275667524528056,
        e,
    );
    mwu(
        &BIG_A,
        &BIG_B,
        Alternative::Less,
        e,
        275.0,
        0.04637833762264028,
        e,
    );
    mwu(
        &BIG_A,
        &BIG_B,
        Alternative::Greater,
        e,
        275.0,
        0.9552654357786361,
        e,
    );
}

const MID_A: [f64; 40] = [
    0.00123, 0.29875, -0.27414, -0.89059, -0.45467, -0.99165, 0.06014, 1.34022, -0.49221, -0.62047,
    0.48984, 0.35689, 0.10541, -0.93047, -0.02925, 0.6953, -1.34421, -0.45762, -1.90122, -1.28954,
    -1.84174, -0.23509, -1.26745, 0.27126, 0.15675, -0.18693, -2.51676, -0.53869, -0.0485, 0.11331,
    -1.53014, -0.47775, -0.97852, -0.80884, 1.0609, -0.80753, -0.03252, 0.88439, -0.5836, -0.1117,
];
const MID_B: [f64; 45] = [
    0.51046, 0.46378, -0.82506, 0.47614, 1.75882, -1.14714, 1.25938, 0.51935, -0.24147, 2.40042,
    1.16226, -0.79929, 0.47452, 0.97669, 0.21122, 1.08291, 0.33348, 1.06725, 1.83852, -0.27566,
    0.60314, -0.06331, 0.52727, -0.78719, -0.1793, 0.2038, 1.29876, 1.54522, -0.92353, -0.39464,
    1.0469, -1.59242, -0.06317, 0.30271, 1.65701, 1.0894, 0.07279, 0.03142, 0.1498, 1.92353,
    -0.02802, 0.09632, 0.75259, 0.27923, 0.20272,
];

#[test]
fn mann_whitney_beyond_the_exact_default() {
    // MID_A = np.round(rng.normal(0, 1, 40), 5), MID_B = np.round(rng.normal(0.4, 1, 45), 5),
    // rng = np.random.default_rng(7); no ties. scipy.stats.mannwhitneyu(MID_A, MID_B,
    // alternative=alt, method=m): U=434.0;
    // exact: two-sided 2.5254244129864435e-05, less 1.2627122064932218e-05,
    // greater 0.9999879052213733;
    // asymptotic: two-sided 4.158380902807799e-05, less 2.0791904514038994e-05,
    // greater 0.9999799847440316.
    let (e, s, auto) = (MwMethod::Exact, MwMethod::Asymptotic, MwMethod::Auto);
    mwu(
        &MID_A,
        &MID_B,
        Alternative::TwoSided,
        e,
        434.0,
        2.5254244129864435e-05,
        e,
    );
    mwu(
        &MID_A,
        &MID_B,
        Alternative::Less,
        e,
        434.0,
        1.2627122064932218e-05,
        e,
    );
    mwu(
        &MID_A,
        &MID_B,
        Alternative::Greater,
        e,
        434.0,
        0.9999879052213733,
        e,
    );
    // Auto: over EXACT_MAX, so the approximation.
    mwu(
        &MID_A,
        &MID_B,
        Alternative::TwoSided,
        auto,
        434.0,
        4.158380902807799e-05,
        s,
    );
    mwu(
        &MID_A,
        &MID_B,
        Alternative::Less,
        s,
        434.0,
        2.0791904514038994e-05,
        s,
    );
    mwu(
        &MID_A,
        &MID_B,
        Alternative::Greater,
        s,
        434.0,
        0.9999799847440316,
        s,
    );
}

#[test]
fn mann_whitney_asymptotic_with_ties() {
    // scipy.stats.mannwhitneyu(A, B, alternative=alt, method="asymptotic") (continuity
    // correction on, tie correction applied): U=58.0; two-sided 0.13291945818531892,
    // less 0.9442044002897128, greater 0.06645972909265946.
    let s = MwMethod::Asymptotic;
    mwu(
        &A,
        &B,
        Alternative::TwoSided,
        s,
        58.0,
        0.13291945818531892,
        s,
    );
    mwu(&A, &B, Alternative::Less, s, 58.0, 0.9442044002897128, s);
    mwu(
        &A,
        &B,
        Alternative::Greater,
        s,
        58.0,
        0.06645972909265946,
        s,
    );
    // Auto and Exact fall back to the approximation when there are ties.
    mwu(
        &A,
        &B,
        Alternative::Greater,
        MwMethod::Auto,
        58.0,
        0.06645972909265946,
        s,
    );
    mwu(
        &A,
        &B,
        Alternative::Greater,
        MwMethod::Exact,
        58.0,
        0.06645972909265946,
        s,
    );
}

const T_A: [f64; 40] = [
    82., 178., 150., 179., 176., 181., 96., 120., 142., 91., 187., 51., 175., 146., 88., 157.,
    111., 175., 199., 92., 120., 82., 153., 145., 176., 170., 196., 194., 184., 72., 56., 122.,
    101., 184., 169., 113., 136., 138., 183., 53.,
];
const T_B: [f64; 35] = [
    163., 197., 156., 244., 250., 227., 158., 238., 83., 195., 120., 116., 199., 216., 238., 110.,
    235., 227., 129., 81., 216., 226., 157., 101., 97., 141., 213., 130., 75., 201., 211., 103.,
    176., 145., 165.,
];

#[test]
fn mann_whitney_asymptotic_large_integer_times() {
    // T_A = rng.integers(50, 200, 40), T_B = rng.integers(70, 260, 35) (same rng, after
    // BIG_A/BIG_B). scipy.stats.mannwhitneyu(T_A, T_B, alternative=alt,
    // method="asymptotic"): U=463.0; two-sided 0.012007481611717481,
    // less 0.0060037408058587404, greater 0.9941745582125797.
    let (s, auto) = (MwMethod::Asymptotic, MwMethod::Auto);
    mwu(
        &T_A,
        &T_B,
        Alternative::TwoSided,
        auto,
        463.0,
        0.012007481611717481,
        s,
    );
    mwu(
        &T_A,
        &T_B,
        Alternative::Less,
        auto,
        463.0,
        0.0060037408058587404,
        s,
    );
    mwu(
        &T_A,
        &T_B,
        Alternative::Greater,
        auto,
        463.0,
        0.9941745582125797,
        s,
    );
}

#[test]
fn mann_whitney_edge_cases() {
    assert_eq!(
        mann_whitney_u(&[], &[1.0], Alternative::Less),
        Err(StatsError::Empty)
    );
    assert_eq!(
        mann_whitney_u(&[f64::NAN], &[1.0], Alternative::Less),
        Err(StatsError::NonFinite)
    );
    // All values tied (e.g. every trial censored at the cap): p = 1, U = n1 n2 / 2.
    let r = mann_whitney_u(&[5.0; 4], &[5.0; 3], Alternative::TwoSided).unwrap();
    assert_eq!((r.u, r.p, r.method), (6.0, 1.0, MwMethod::AllTied));
    // One value each: exact distribution over two outcomes.
    let r = mann_whitney_u(&[1.0], &[2.0], Alternative::Less).unwrap();
    assert_eq!((r.u, r.p), (0.0, 0.5));
    // Infinite (censored) values rank as the largest.
    let r = mann_whitney_u(&[f64::INFINITY, 3.0], &[1.0, 2.0], Alternative::Greater).unwrap();
    assert_eq!(r.u, 4.0);
    close(r.p, 1.0 / 6.0, 1e-12);
}

#[test]
fn average_ranks_share_ties() {
    // Hand: sorted 1, 2, 2, 3, 3, 3 -> ranks 1, 2.5, 2.5, 5, 5, 5; tie term (8-2)+(27-3).
    let (r, t) = average_ranks(&[3.0, 2.0, 1.0, 3.0, 2.0, 3.0]);
    assert_eq!(r, [5.0, 2.5, 1.0, 5.0, 2.5, 5.0]);
    assert_eq!(t, 30.0);
}

#[test]
fn a12_values_and_classes() {
    // Hand: a = [1, 2, 3], b = [2, 4]: pairs a > b: (3, 2); ties: (2, 2) -> 1.5 / 6.
    let r = a12(&[1.0, 2.0, 3.0], &[2.0, 4.0]).unwrap();
    assert_eq!(r.a, 0.25);
    assert_eq!((r.scaled, r.magnitude), (0.75, Magnitude::Large));
    assert_eq!(r.preset, "Vargha-Delaney 2000");
    // numpy: ((x[:, None] > y).sum() + 0.5 * (x[:, None] == y).sum()) / (x.size * y.size)
    // gives A12(A, C) = 0.7606837606837606, A12(T_A, T_B) = 0.33071428571428574.
    let r = a12(&A, &C).unwrap();
    close(r.a, 0.7606837606837606, 1e-12);
    assert_eq!(r.magnitude, Magnitude::Large);
    let r = a12(&T_A, &T_B).unwrap();
    close(r.a, 0.33071428571428574, 1e-12);
    assert_eq!(r.magnitude, Magnitude::Medium);
    close(a12(&T_B, &T_A).unwrap().a, 0.6692857142857143, 1e-12);
    // Edge cases: all tied is exactly no effect; empty is an error.
    assert_eq!(a12(&[2.0; 3], &[2.0; 5]).unwrap().a, 0.5);
    assert_eq!(a12(&[], &[1.0]), Err(StatsError::Empty));
}

#[test]
fn magnitude_thresholds_are_symmetric() {
    let t = VARGHA_DELANEY_2000;
    let class = |a: f64| t.classify(a);
    assert_eq!(class(0.5), Magnitude::Negligible);
    assert_eq!(class(0.5599), Magnitude::Negligible);
    assert_eq!(class(0.56), Magnitude::Small);
    assert_eq!(class(0.6399), Magnitude::Small);
    assert_eq!(class(0.64), Magnitude::Medium);
    assert_eq!(class(0.71), Magnitude::Large);
    assert_eq!(class(0.48), Magnitude::Negligible);
    assert_eq!(class(0.40), Magnitude::Small);
    assert_eq!(class(0.30), Magnitude::Medium);
    assert_eq!(class(0.25), Magnitude::Large);
    assert_eq!(scaled(0.3), 0.7);
}

#[test]
fn t_tests_match_scipy() {
    // scipy.stats.ttest_ind(A, C, equal_var=False): t=1.7018833494446575,
    // p=0.10716982411593821, df=16.8350324660199.
    let w = welch_t_test(&A, &C).unwrap();
    close(w.t, 1.7018833494446575, 1e-12);
    close(w.df, 16.8350324660199, 1e-12);
    close(w.p, 0.10716982411593821, 1e-9);
    // scipy.stats.ttest_ind(A, C): t=1.7165219723578298, p=0.10151578049568372, df=20.
    let s = student_t_test(&A, &C).unwrap();
    close(s.t, 1.7165219723578298, 1e-12);
    assert_eq!(s.df, 20.0);
    close(s.p, 0.10151578049568372, 1e-9);
    // Difference of means, by hand: mean(A) = 15.9 / 9, mean(C) = 16.223 / 13.
    close(s.mean_difference, 15.9 / 9.0 - 16.223 / 13.0, 1e-12);
    assert_eq!(w.mean_difference, s.mean_difference);
    // scipy.stats.ttest_ind(A, B) (equal sizes): t=1.2051727991066508, Student
    // p=0.2456594393504466 (df 16), Welch p=0.24588283853317094 (df 15.795035582541257).
    close(student_t_test(&A, &B).unwrap().p, 0.2456594393504466, 1e-9);
    let w = welch_t_test(&A, &B).unwrap();
    close(w.p, 0.24588283853317094, 1e-9);
    close(w.df, 15.795035582541257, 1e-12);
}

#[test]
fn t_test_edge_cases() {
    assert_eq!(
        welch_t_test(&[1.0], &[1.0, 2.0]),
        Err(StatsError::TooFew { needed: 2 })
    );
    assert_eq!(
        student_t_test(&[1.0, 1.0], &[1.0, 1.0, 1.0]),
        Err(StatsError::ZeroVariance)
    );
    assert_eq!(
        welch_t_test(&[1.0, f64::INFINITY], &[1.0, 2.0]),
        Err(StatsError::NonFinite)
    );
    assert_eq!(welch_t_test(&[], &[1.0, 2.0]), Err(StatsError::Empty));
    // One constant sample is fine for Welch: t by hand = (1 - 2.5) / sqrt(0 + 0.5 / 2).
    let w = welch_t_test(&[1.0, 1.0], &[2.0, 3.0]).unwrap();
    close(w.t, -1.5 / 0.5, 1e-12);
    assert_eq!(w.df, 1.0);
}

#[test]
fn correlations_match_scipy() {
    // scipy.stats.pearsonr(A, B): r=0.8478765191153643, p=0.0038831303761205035.
    let p = pearson(&A, &B).unwrap();
    close(p.r, 0.8478765191153643, 1e-12);
    close(p.p, 0.0038831303761205035, 1e-8);
    // scipy.stats.pearsonr(X, Y[:7]): r=-0.16865123923384953, p=0.7177431419532182.
    let p = pearson(&X, &Y[..7]).unwrap();
    close(p.r, -0.16865123923384953, 1e-12);
    close(p.p, 0.7177431419532182, 1e-9);
    // scipy.stats.spearmanr(A, B) (ties in B): rho=0.6470816712483338,
    // p=0.05959221388500858.
    let s = spearman(&A, &B).unwrap();
    close(s.r, 0.6470816712483338, 1e-12);
    close(s.p, 0.05959221388500858, 1e-9);
}

#[test]
fn correlation_edge_cases() {
    assert_eq!(
        pearson(&[1.0, 2.0], &[1.0]),
        Err(StatsError::LengthMismatch)
    );
    assert_eq!(
        pearson(&[1.0, 2.0], &[1.0, 3.0]),
        Err(StatsError::TooFew { needed: 3 })
    );
    assert_eq!(
        pearson(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]),
        Err(StatsError::ZeroVariance)
    );
    assert_eq!(
        spearman(&[4.0, 4.0, 4.0], &[1.0, 2.0, 3.0]),
        Err(StatsError::ZeroVariance)
    );
    // Perfect correlation: r = 1, p = 0 (not NaN).
    let p = pearson(&[1.0, 2.0, 3.0, 4.0], &[2.0, 4.0, 6.0, 8.0]).unwrap();
    assert_eq!((p.r, p.p), (1.0, 0.0));
    let s = spearman(&[1.0, 2.0, f64::INFINITY], &[3.0, 2.0, 1.0]).unwrap();
    assert_eq!((s.r, s.p), (-1.0, 0.0));
}

#[test]
fn quantiles_are_r_type_7() {
    // numpy.quantile(B, q) (default method "linear" = R type 7):
    // 0 -> 0.598, 0.1 -> 0.6372, 0.25 -> 0.878, 0.5 -> 1.06, 0.75 -> 1.29,
    // 0.9 -> 2.2680000000000002, 1 -> 3.14.
    let cases = [
        (0.0, 0.598),
        (0.1, 0.6372),
        (0.25, 0.878),
        (0.5, 1.06),
        (0.75, 1.29),
        (0.9, 2.2680000000000002),
        (1.0, 3.14),
    ];
    for (q, v) in cases {
        close(quantile(&B, q).unwrap(), v, 1e-12);
    }
    // numpy.median(A) = 1.68; even count by hand: mean of the middle two.
    assert_eq!(median(&A).unwrap(), 1.68);
    assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]).unwrap(), 2.5);
    assert_eq!(quantile(&[], 0.5), Err(StatsError::Empty));
    assert_eq!(quantile(&[1.0], 1.5), Err(StatsError::OutOfRange));
    assert_eq!(quantile(&[1.0, f64::NAN], 0.5), Err(StatsError::NonFinite));
    // Censored values as +inf: the median of [1, 2, inf, inf] interpolates into inf.
    assert_eq!(
        median(&[1.0, f64::INFINITY, 2.0, f64::INFINITY]).unwrap(),
        f64::INFINITY
    );
    assert_eq!(median(&[1.0, 2.0, f64::INFINITY]).unwrap(), 2.0);
    // Hand: mean 2.5, variance ((1.5^2 + 0.5^2) * 2) / 3.
    assert_eq!(mean(&[1.0, 2.0, 3.0, 4.0]).unwrap(), 2.5);
    close(variance(&[1.0, 2.0, 3.0, 4.0]).unwrap(), 5.0 / 3.0, 1e-15);
}

fn ranges() -> Vec<ParameterRange> {
    vec![
        ParameterRange::real("gain", -1.0, 1.0),
        ParameterRange::real("walk", 2.0, 10.0),
        ParameterRange::real("fixed", 3.0, 3.0),
    ]
}

#[test]
fn latin_hypercube_is_stratified_and_deterministic() {
    let n = 50;
    let d = latin_hypercube(&ranges(), n, &mut derive(3, &[9])).unwrap();
    assert_eq!(d.names, ["gain", "walk", "fixed"]);
    assert_eq!(d.points.len(), n);
    for (j, p) in ranges().iter().enumerate() {
        let mut strata = vec![0; n];
        for point in &d.points {
            let x = point[j];
            assert!(x >= p.lo && x <= p.hi);
            if p.hi > p.lo {
                let s = (((x - p.lo) / (p.hi - p.lo)) * n as f64).floor() as usize;
                strata[s.min(n - 1)] += 1;
            }
        }
        if p.hi > p.lo {
            assert!(strata.iter().all(|&c| c == 1), "{}: {strata:?}", p.name);
        } else {
            assert!(d.points.iter().all(|pt| pt[j] == 3.0));
        }
    }
    assert_eq!(
        d,
        latin_hypercube(&ranges(), n, &mut derive(3, &[9])).unwrap()
    );
    assert_ne!(
        d,
        latin_hypercube(&ranges(), n, &mut derive(4, &[9])).unwrap()
    );
    assert_eq!(
        latin_hypercube(&ranges(), 0, &mut derive(3, &[9])),
        Err(StatsError::Empty)
    );
    let bad = [ParameterRange::real("x", 2.0, 1.0)];
    assert_eq!(
        latin_hypercube(&bad, 5, &mut derive(3, &[9])),
        Err(StatsError::OutOfRange)
    );
}

#[test]
fn prcc_matches_numpy() {
    // numpy / scipy reference, the same algorithm written independently:
    //   R = column_stack([rankdata(X[:, j]) for j]); ry = rankdata(y)
    //   others = column_stack([ones(n)] + [R[:, i] for i != j])
    //   ex = R[:, j] - others @ lstsq(others, R[:, j])[0]; ey likewise for ry
    //   r = corrcoef(ex, ey)[0, 1]; df = n - 2 - (k - 1); p = 2 * stats.t.sf(|t|, df)
    // gives (0.9688243131126703, 3.980167751695262e-06), (-0.30929452555591574,
    // 0.38451174012598954), (0.7391483160698297, 0.014578855529209605); Spartan's normal
    // tail 2 * stats.norm.sf(|t|) gives 1.947990224584565e-28, 0.3576123076547969,
    // 0.0019097065595444125.
    let points = [
        [0.12, 3.4, 10.0],
        [0.55, 1.2, 14.0],
        [0.31, 2.8, 11.5],
        [0.87, 0.6, 19.0],
        [0.44, 2.1, 12.2],
        [0.66, 3.9, 17.3],
        [0.05, 1.7, 15.1],
        [0.93, 2.5, 10.9],
        [0.27, 0.9, 18.4],
        [0.71, 3.1, 13.6],
        [0.38, 1.4, 16.7],
        [0.59, 0.3, 11.1],
    ];
    let y = [5.1, 7.9, 5.8, 12.4, 6.9, 9.8, 6.0, 9.9, 7.1, 9.2, 7.3, 8.0];
    let design = Design {
        names: vec!["a".into(), "b".into(), "c".into()],
        points: points.iter().map(|p| p.to_vec()).collect(),
    };
    let out = prcc(&design, &y).unwrap();
    let expected = [
        (
            0.9688243131126703,
            3.980167751695262e-06,
            1.947990224584565e-28,
        ),
        (
            -0.30929452555591574,
            0.38451174012598954,
            0.3576123076547969,
        ),
        (
            0.7391483160698297,
            0.014578855529209605,
            0.0019097065595444125,
        ),
    ];
    for (row, (r, p, p_spartan)) in out.iter().zip(expected) {
        let v = row.result.unwrap();
        close(v.coefficient, r, 1e-9);
        close(v.p, p, 1e-6);
        close(v.p_spartan, p_spartan, 1e-6);
    }
    assert_eq!(out[1].parameter, "b");
}

#[test]
fn prcc_edge_cases() {
    // A constant parameter has no partial correlation; the others still get one.
    let d = latin_hypercube(&ranges(), 20, &mut derive(1, &[2])).unwrap();
    let y: Vec<f64> = d.points.iter().map(|p| 2.0 * p[0] - p[1]).collect();
    let out = prcc(&d, &y).unwrap();
    assert_eq!(out[2].result, Err(StatsError::ZeroVariance));
    assert!(out[0].result.unwrap().coefficient > 0.9);
    assert!(out[1].result.unwrap().coefficient < -0.9);
    assert_eq!(prcc(&d, &y[..5]), Err(StatsError::LengthMismatch));
    let small = Design {
        names: d.names.clone(),
        points: d.points[..4].to_vec(),
    };
    assert_eq!(prcc(&small, &y[..4]), Err(StatsError::TooFew { needed: 5 }));
}

#[test]
fn robustness_tests_each_value_against_the_baseline() {
    let baseline = [1.0, 2.0, 3.0, 4.0];
    let same = [1.0, 2.0, 3.0, 4.0];
    let higher = [3.5, 4.5, 5.0, 6.0];
    let rows = robustness(
        &baseline,
        &[
            Perturbation {
                parameter: "gain",
                value: 0.5,
                samples: &same,
            },
            Perturbation {
                parameter: "gain",
                value: 0.9,
                samples: &higher,
            },
            Perturbation {
                parameter: "walk",
                value: 3.0,
                samples: &[],
            },
        ],
        &VARGHA_DELANEY_2000,
    );
    assert_eq!(rows.len(), 3);
    let a0 = rows[0].a.unwrap();
    assert_eq!((a0.a, a0.magnitude), (0.5, Magnitude::Negligible));
    // Hand: higher vs baseline: 3.5 beats 3 of 4, 4.5, 5, 6 beat all 4: 15 / 16.
    let a1 = rows[1].a.unwrap();
    assert_eq!((a1.a, a1.magnitude), (15.0 / 16.0, Magnitude::Large));
    assert_eq!((rows[1].parameter.as_str(), rows[1].value), ("gain", 0.9));
    assert_eq!(rows[2].a, Err(StatsError::Empty));
}

#[test]
fn aleatory_recommends_the_smallest_stable_size() {
    let t = VARGHA_DELANEY_2000;
    // Constant runs: every A is exactly 0.5, so the smallest size is enough.
    let runs = [7.0; 100];
    let r = aleatory(&runs, &[1, 5, 10], 20, &t, &mut derive(1, &[0])).unwrap();
    assert_eq!(r.recommended, Some(1));
    assert!(
        r.rows
            .iter()
            .all(|row| row.max_a == 0.5 && row.scaled_a.len() == 19)
    );
    assert_eq!(r.threshold, 0.56);

    // Distinct runs, one run per subset: every comparison is A = 0 or 1, so max A = 1 and
    // n = 1 is never enough.
    let mut g = derive(2, &[0]);
    let runs: Vec<f64> = (0..2000)
        .map(|_| rand::RngExt::random::<f64>(&mut g))
        .collect();
    let r = aleatory(&runs, &[1, 50], 20, &t, &mut derive(1, &[0])).unwrap();
    assert_eq!(r.rows[0].max_a, 1.0);
    assert_eq!(r.rows[0].median_a, 1.0);
    assert!(r.recommended != Some(1));
    // max A decreases with n for identically distributed runs (large sample) and every
    // scaled A is at least 0.5.
    assert!(r.rows[1].max_a < 1.0);
    assert!(
        r.rows
            .iter()
            .flat_map(|row| &row.scaled_a)
            .all(|&a| a >= 0.5)
    );
    // Deterministic given the generator; overlapping subsets (n * 20 > runs) still work.
    let again = aleatory(&runs, &[1, 50], 20, &t, &mut derive(1, &[0])).unwrap();
    assert_eq!(r, again);
    let overlap = aleatory(&runs[..100], &[10, 80], 20, &t, &mut derive(1, &[0])).unwrap();
    assert_eq!(overlap.rows.len(), 2);

    assert_eq!(
        aleatory(&runs, &[0], 20, &t, &mut derive(1, &[0])),
        Err(StatsError::OutOfRange)
    );
    assert_eq!(
        aleatory(&runs, &[5], 1, &t, &mut derive(1, &[0])),
        Err(StatsError::TooFew { needed: 2 })
    );
    assert_eq!(
        aleatory(&[], &[5], 20, &t, &mut derive(1, &[0])),
        Err(StatsError::Empty)
    );
}

#[test]
fn box_stats_follow_tukey() {
    // numpy.quantile(x, [0.25, 0.5, 0.75]) = 3.15, 3.95, 5.0; fences 3.15 - 1.5 * 1.85 =
    // 0.375 and 5.0 + 1.5 * 1.85 = 7.775 (by hand): whiskers 2.7 and 6.1, outliers 0.2, 45.
    let x = [3.1, 2.7, 45.0, 4.4, 3.9, 5.2, 0.2, 4.0, 3.3, 6.1];
    let b = box_stats(&x).unwrap();
    close(b.q1, 3.15, 1e-12);
    close(b.median, 3.95, 1e-12);
    close(b.q3, 5.0, 1e-12);
    assert_eq!((b.min, b.max, b.n), (0.2, 45.0, 10));
    assert_eq!((b.whisker_lo, b.whisker_hi), (2.7, 6.1));
    assert_eq!(b.outliers, [0.2, 45.0]);
    // A constant sample: everything collapses, no outliers.
    let c = box_stats(&[2.0; 5]).unwrap();
    assert_eq!(
        (c.q1, c.q3, c.whisker_lo, c.whisker_hi),
        (2.0, 2.0, 2.0, 2.0)
    );
    assert!(c.outliers.is_empty());
    assert_eq!(box_stats(&[]), Err(StatsError::Empty));
    assert_eq!(box_stats(&[1.0, f64::INFINITY]), Err(StatsError::NonFinite));
}

#[test]
fn whole_number_parameters_sample_every_integer_evenly() {
    let whole = |name: &str, lo: f64, hi: f64| ParameterRange {
        whole: true,
        ..ParameterRange::real(name, lo, hi)
    };
    // 31 samples over the 31 integers 10..=40: a Latin hypercube hits each exactly once.
    let d = latin_hypercube(
        &[
            whole("robots", 10.0, 40.0),
            ParameterRange::real("side", 7.0, 20.0),
        ],
        31,
        &mut derive(5, &[1]),
    )
    .unwrap();
    let mut robots: Vec<f64> = d.points.iter().map(|p| p[0]).collect();
    robots.sort_by(f64::total_cmp);
    assert_eq!(robots, (10..=40).map(f64::from).collect::<Vec<_>>());
    assert!(d.points.iter().any(|p| p[1].fract() != 0.0));
    // Fewer samples than integers: still whole numbers in range, one per stratum.
    let d = latin_hypercube(&[whole("n", 0.0, 32.0)], 11, &mut derive(5, &[2])).unwrap();
    for (i, p) in {
        let mut v: Vec<f64> = d.points.iter().map(|p| p[0]).collect();
        v.sort_by(f64::total_cmp);
        v
    }
    .iter()
    .enumerate()
    {
        assert_eq!(p.fract(), 0.0);
        assert!((0.0..=32.0).contains(p));
        // Stratum i of 11 covers [3i, 3i + 3) of the 33 integers 0..=32.
        assert!(
            *p >= 3.0 * i as f64 && *p < 3.0 * i as f64 + 3.0,
            "{i}: {p}"
        );
    }
    assert_eq!(
        latin_hypercube(&[whole("n", 0.5, 3.0)], 4, &mut derive(5, &[2])),
        Err(StatsError::OutOfRange)
    );
}
