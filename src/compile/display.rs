//! Readable text of a plan.
