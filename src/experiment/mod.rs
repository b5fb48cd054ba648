//! Experiments: RON specs, the batch runner and trial results.
