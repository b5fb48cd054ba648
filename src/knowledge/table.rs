//! Knowledge tables as the checker produces them: states, observations and matrices.

use nalgebra::DMatrix;

/// How the emission matrix is obtained.
#[derive(Clone, Debug, PartialEq)]
pub enum Emission {
    /// `emission[(state, observation)]`: how likely the object is in the state, as written
    /// (the study's tables are likelihoods, not row-normalised distributions).
    Table(DMatrix<f64>),
    /// Randomised knowledge: every entry drawn uniformly in `[lo, hi)` per trial, from the
    /// trial's knowledge stream, row-major.
    Uniform { lo: f64, hi: f64 },
}

/// The learning model of section 6.
#[derive(Clone, Debug, PartialEq)]
pub struct Learning {
    /// Value every emission entry starts at (study: 0.1).
    pub initial: f64,
    /// Value `B(target, o)` takes for an object seen in the labelled room (study: 0.7).
    pub learned: f64,
}

/// A checked knowledge table (`knowledge NAME ... { ... }`).
#[derive(Clone, Debug, PartialEq)]
pub struct KnowledgeSpec {
    pub name: String,
    /// Hidden states (rooms, or Target / NonTarget for the learning model).
    pub states: Vec<String>,
    /// Observation names (object classes, e.g. `O1`), the emission's columns. For a learning
    /// model, the objects of the world it runs in (filled in when bound to a world).
    pub observations: Vec<String>,
    /// `transition[(from, to)]`, as written (rows may sum to slightly more or less than 1; the
    /// filter renormalises).
    pub transition: DMatrix<f64>,
    pub emission: Emission,
    /// Initial belief over states (one-hot for `initial R1`).
    pub initial: Vec<f64>,
    /// Index of the target state.
    pub target: usize,
    pub learning: Option<Learning>,
}
