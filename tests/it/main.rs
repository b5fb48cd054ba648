//! The integration tests, one binary: each module is one area (the command line, experiments
//! and run folders, the language, the plan, the simulator, statistics, the study's scenes,
//! the tidy rules); `support` holds what they share. The allocation tests, which install a
//! counting global allocator, are the separate binary `tests/alloc/`.

mod support;

mod bad_input;
mod binder;
mod cli;
mod compare;
mod data;
mod experiments;
#[cfg(feature = "extension-proof")]
mod extension;
mod extreme_weights;
mod fuzz;
mod knowledge;
mod landmarks;
mod lints;
mod lsp;
mod plan_compile_errors;
mod plan_eval;
mod plan_knowledge;
mod plan_snapshot;
mod replay;
mod run_folders;
mod sim_determinism;
mod sim_motion;
mod sim_physics;
mod sim_props;
mod sim_reads;
mod slurm_cli;
mod stats;
mod study;
mod syntax;
mod tidy;
