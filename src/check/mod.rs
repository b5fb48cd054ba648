//! Checking: name resolution, units, lints; never fails, collects every diagnostic.

pub mod model;
