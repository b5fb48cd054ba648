//! Graphviz DOT of a model.
