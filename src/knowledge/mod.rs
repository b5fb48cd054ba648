//! Semantic knowledge: the HMM forward filter, learning and sharing.

pub mod spec;
