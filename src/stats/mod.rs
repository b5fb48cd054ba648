//! Statistics: rank tests, effect sizes, t-tests, correlations, sampling.
