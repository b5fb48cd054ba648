//! Parsing: source text to an AST with spans (pest).
