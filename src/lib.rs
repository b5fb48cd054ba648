//! fcmsim: a declarative language and interpreter for Fuzzy Cognitive Map behaviour graphs,
//! with a built-in 2D e-puck swarm simulator and an experiment runner.
//!
//! # Bird's-eye view
//!
//! fcmsim has the shape of a small compiler feeding a deterministic simulator:
//!
//! ```text
//!  .fcm / .world text ──syntax──▶ AST (spans) ──check──▶ models + diagnostics
//!                                                        │
//!        GraphModel ──compile──▶ Plan ──▶ PlanController ─┤ (implements sim::Controller)
//!        WorldSpec ─────────────────────▶ sim::World ─────┤
//!        KnowledgeSpec ──────────────────▶ knowledge::Hmm ┘
//!                                                        ▼
//!  experiments/*.ron ──experiment──▶ trials (rayon) ──▶ trials.csv ──stats/report──▶ report.md, *.svg
//! ```
//!
//! A researcher writes controllers (`graphs/*.fcm`), arenas, object layouts and knowledge tables
//! (`worlds/*.world`) in one language (reference: `grammar/README.md`), and experiments in RON
//! (`experiments/*.ron`). `fcmsim check` lints them, `fcmsim sim` runs one trial, `fcmsim run`
//! runs hundreds and writes statistics and plots.
//!
//! # Code map
//!
//! - [`diag`]: source files (each with its line-start table, for every line and column),
//!   spans, diagnostics; rendering (miette) and JSON; the limits of source files (size,
//!   UTF-8). Every stage reports through it.
//! - [`syntax`]: the pest grammar (`grammar/fcm.pest`) to an AST whose nodes carry spans, and the
//!   canonical formatter. No pest type leaves this module. A file that does not parse is
//!   parsed item by item (`syntax/recover.rs`), so every broken item reports its error and
//!   the others still check.
//! - [`check`]: loads imports, resolves names, instantiates templates, checks units, runs every
//!   lint, and lowers what is clean to the models later stages consume
//!   ([`check::model::GraphModel`], [`sim::world_spec::WorldSpec`], [`knowledge::table::KnowledgeSpec`]).
//! - [`nodes`]: the node catalogue, the language's vocabulary in one place. The device table
//!   ([`nodes::device::DEVICES`]: every sensor and actuator, with its name, index count,
//!   range, unit, and how it is read from the sensor frame; built from the simulator's device
//!   files, [`sim::devices`], one file a device with its row, frame column, sense pass and
//!   reading, from their one list) and every node kind with a state
//!   of its own ([`nodes::Kind`]: `timer`, `random`, `latch`, `counter`, `hmm`, `landmarks`)
//!   with its [`nodes::Signature`] (call name, arguments with units, defaults and bounds,
//!   ports bound by device, outputs with ranges), its configuration types and the small
//!   nodes' concept in the model, slot, per-robot state and step ([`nodes::timer`] and the
//!   other kinds' files, each implementing [`nodes::slot::SmallNode`] and
//!   [`nodes::slot::SmallSlot`]). One list of kinds, `nodes::with_node_kinds!`, makes
//!   [`nodes::Kind`], the signatures, the model's [`nodes::SmallConcept`], the plan's
//!   [`compile::plan::SlotKind`], the evaluator's state buffers and every closed `match` over
//!   the small kinds (a knowledge kind's runtime is one file of [`knowledge`] and a line of
//!   its own list). `check` declares concepts from it and resolves every node's call
//!   through one binder over its signature; `compile` keeps one slot table in evaluation
//!   order ([`compile::plan::Plan::slots`]) and the evaluator dispatches on it with `match`.
//! - [`compile`]: a `GraphModel` to a flat evaluation plan (nodes in evaluation order, incoming
//!   edges in CSR form, all indexed by newtype ids; a gate program, tabulated, for selection
//!   links; slots for stateful concepts) and the evaluator, [`compile::PlanController`], that
//!   steps it for a whole swarm at once (one value buffer: node-major for feedforward plans, robot-major for iterative rules; a one-robot feedforward swarm goes node by node along its one row).
//! - [`knowledge`]: the swarm runtimes of the knowledge node kinds, in flat swarm buffers,
//!   one file each: the HMM Room Confidence node (forward filter, learning, learned-object
//!   relay, room-estimate sharing) and the landmark labelling node of the study's earlier
//!   method (odometry-based landmark memory, near/far labels, hop-count descriptions, heading
//!   rule). Each implements [`knowledge::SwarmRuntime`] (bound to the trial's model and world
//!   by [`knowledge::KnowledgeBinding`]; its step, value, outputs, its part of the actuator
//!   frame, its events), and one list, `knowledge::with_runtimes!`, makes the evaluator's
//!   buffers of their outputs, its runtimes and its closed `match`es over them.
//! - [`sim`]: the world, e-puck kinematics, sensors (proximity, ground, camera,
//!   range-and-bearing, odometry), collisions, metrics, spatial index.
//! - [`experiment`]: RON experiment files lowered to validated experiments (every setting
//!   checked where it is written, in the `.ron`, against the range its use allows; the
//!   format's reference, `experiment::schema::reference_markdown`, is what
//!   `experiments/README.md` embeds), the batch runner
//!   (jobs, shards, resume), trial results and their CSV (read back validated against the
//!   experiment, `experiment::csvio`), the measure table ([`experiment::measure::COLUMNS`]:
//!   every column of `trials.csv` as one row, with its label, unit, extractor and censoring
//!   rule, read by the CSV writer and reader, the report's samples and labels, and `fcmsim
//!   sim`), a run's provenance (`experiment::provenance`), and the
//!   trial recorder for traces and the viewer ([`experiment::trace`]: names, sensors, belief,
//!   concepts per robot per tick).
//! - [`stats`]: Mann-Whitney U, Vargha-Delaney A, t-tests, correlations, Latin hypercube,
//!   robustness and aleatory analyses.
//! - [`report`]: summaries, markdown reports and SVG plots; the world/paths SVG, the readable
//!   trace CSV and the self-contained replay page ([`report::viewer`], `assets/viewer.html`).
//! - [`ide`]: editor features as pure functions of a check session and byte offsets
//!   (hover, definition, references, rename, outline, semantic tokens, completion, code
//!   actions, experiment keys), read from the resolver's table of definitions and uses
//!   ([`check::uses`], built once while names resolve). It sits beside `report`, above
//!   `check` and `experiment`, and touches no file; the language server that serves it,
//!   `fcmsim lsp` (`cli/lsp/`), is in `cli` because it reads files and speaks over stdio.
//! - [`cli`]: the `fcmsim` command line, and the run folder's lock and crash-safe writes.
//!   Every command loads its sources through `cli/load.rs` (each file read and parsed once,
//!   one source map for every diagnostic); the files of `cli` import downwards only, with no
//!   circle (`tests/it/tidy.rs`).
//! - [`math`], [`rng`]: the scalar/vector types and the seedable generators.
//!
//! [`sim`], [`math`] and [`rng`] are the simulator floor, the crate `fcmsim-sim`
//! (`crates/sim/`, a member of this cargo workspace), re-exported here under their old
//! names: its tests build and run alone (`cargo test -p fcmsim-sim`), and its manifest's
//! dependencies (geometry, random numbers, `libm`) are all it can use.
//!
//! # Invariants
//!
//! - Only [`cli`] touches files, prints, or picks exit codes. Every other module is a pure
//!   function of its inputs; `sim` has no IO and no serde (its crate has no such dependency
//!   and cannot name this one, so breaking it is a compile error).
//! - `syntax` knows nothing of names or units; `check` knows nothing of evaluation order;
//!   `compile` never sees source text and reads only `check::model` of `check`; `sim`
//!   knows nothing of the language; `nodes` and `knowledge` know nothing of `check` or
//!   `compile` (the catalogue sits between `check` and `knowledge`/`sim`, so no import runs
//!   back up). Where a node kind's evaluation needs a plan type, the type lives in the
//!   catalogue and `compile` re-exports it: the plan's node id and operand are
//!   `nodes/slot.rs`'s, a small kind's slot is its file's. (The other way, a hook per kind
//!   registered beside `compile`, would split a kind between two folders again; the two
//!   types are plain data with no dependency, so moving them down costs nothing.)
//!   `tests/it/tidy.rs` enforces these rules by reading the `crate::` paths of
//!   `src/`. Within every folder too, the files import no circle: what two files share
//!   lives in a file below both (`compile/ids.rs` and `compile/error.rs` below the plan, the
//!   gate program and the order; `experiment/overrides.rs` below the experiment file's
//!   lowering and the trial; the CSV writer in `experiment/csvio.rs`, above the results'
//!   data), and no file takes its parent's names by `use super::*` outside a test module.
//! - Every diagnostic code anyone emits is a declared, documented lint that `fcmsim lints`
//!   lists ([`check::lints`]; `tests/it/tidy.rs` fails on a code written anywhere else).
//! - `check` never fails: it returns every diagnostic it finds; later stages only receive models
//!   of sources without errors.
//! - Bad input never panics: it becomes a [`diag::Diagnostic`] with file, line and span.
//!   Input past the documented limits (`grammar/README.md`, Limits) is a diagnostic too,
//!   never an unbounded allocation or a hang; `tests/it/fuzz.rs` mutates the shipped files
//!   through the parser, checker, formatter, RON loader and CSV readers to keep it so.
//!   Reporting is linear in the number of diagnostics.
//!   Counts that size memory or time (robots, trials, samples, iterations) have documented
//!   limits (`experiment::schema::MAX_*`, `check::resolve::MAX_ITERATIONS`), each a
//!   `resource-limit` error before anything is allocated for it.
//! - A world that checks clean is placeable: the world lints (`check::world`) judge the
//!   lowered spec with the simulator's placement rules, and report only certain failures.
//! - Nothing non-finite reaches a wheel, a pose or a belief: the evaluator's one clamp maps
//!   NaN to 0 (clamped into the node's range) and infinities to the range's ends, and the
//!   simulator's motion step stops a wheel whose command is not finite.
//! - Determinism: every random number comes from [`rng::Rng`] streams derived from (experiment
//!   seed, condition name, trial index, stream id). Results do not depend on thread count, shard
//!   split or machine load. `thread_rng` and `StdRng` are never used.
//! - Portable results: every transcendental function that reaches a result (`sin`, `cos`,
//!   `atan2`, `exp`, `tanh`) goes through [`math`]'s wrappers over the pure-Rust `libm` crate,
//!   never the platform's C library, so a trial is bit-identical on every platform that runs
//!   Rust. Two stored digests (`tests/it/sim_determinism.rs`) pin it.
//! - No result depends on how the simulator indexes space: the neighbour pass puts contact
//!   pairs and messages in canonical order whatever the robot grid's cells
//!   (`sim_determinism::robot_grid_cells_change_no_result`), and the static cell lists only
//!   narrow what exact distance tests then decide.
//! - A feedforward plan gives the same bits whichever pass evaluates it: the swarm pass (node
//!   by node, each node for every robot) and the one-robot row pass compute a robot's values
//!   with the same operations in the same order (`combine_swarm` and the row code's
//!   `combine_with` are kept alike operation for operation; a unit test in `compile::eval`
//!   compares the two passes tick by tick). Leaving out the nodes the tick does not read
//!   (`Plan::read_nodes`, for runs that keep results, not node values) changes no bit of
//!   what is read: stateful nodes always step, and a unit test compares both ways.
//! - The per-tick, per-robot loops allocate nothing: buffers live in the simulation and the
//!   plan state and are reused (counting-allocator tests pin this for `sim`, `compile` and
//!   `knowledge`).
//! - Every trial goes through [`experiment::trial::Prepared`]: `fcmsim sim`, `fcmsim bench` and
//!   `fcmsim run` cannot disagree about what a condition means. A traced trial is the same
//!   trial: the recorder only reads the simulator and controller between steps, and untraced
//!   runs never pay for it.
//! - `trials.csv` is the single source of truth of a run: summaries, reports and plots are
//!   rebuilt from it alone (with `meetings.csv`, the NEAR/FAR meetings that experiments with
//!   a landmark node record beside it, written before each trial's `trials.csv` rows).
//! - Controllers never see ground truth: the landmark node reports its meetings (robot
//!   indices) through the plan's one event drain ([`compile::PlanController::events`]) and
//!   the one trial loop ([`experiment::trial`]) adds the true distances to the target.
//!
//! # Extending the vocabulary
//!
//! `CONTRIBUTING.md` walks through adding a device, a node kind and a per-robot metric, with
//! the edit sites of each.

pub mod diag;
// The simulator floor is the crate `fcmsim-sim` (`crates/sim/`), named as before.
pub use fcmsim_sim::{math, rng, sim};

pub mod check;
pub mod cli;
pub mod compile;
pub mod experiment;
pub mod ide;
pub mod knowledge;
pub mod nodes;
pub mod report;
pub mod stats;
pub mod syntax;
