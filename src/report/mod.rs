//! Reports: markdown tables and SVG plots from results.
