//! The allocation tests, one binary apart from `tests/it/`: it installs a counting global
//! allocator (`counting`), and each module pins that a hot loop allocates nothing per tick.

mod counting;

#[path = "../it/support/knowledge.rs"]
mod knowledge_support;

mod knowledge;
mod landmarks;
mod plan;
mod sim;
