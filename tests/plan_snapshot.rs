//! Snapshots of `render_plan` and `to_dot` for a semantic-search-like model.

use fcmsim::compile::builder::semantic_search;
use fcmsim::compile::compile;
use fcmsim::compile::display::render_plan;
use fcmsim::compile::dot::to_dot;

#[test]
fn render_plan_semantic_search() {
    let plan = compile(&semantic_search(false)).expect("compiles");
    insta::assert_snapshot!(render_plan(&plan));
}

#[test]
fn render_plan_semantic_search_with_knowledge() {
    let plan = compile(&semantic_search(true)).expect("compiles");
    insta::assert_snapshot!(render_plan(&plan));
}

#[test]
fn dot_semantic_search() {
    insta::assert_snapshot!(to_dot(&semantic_search(true)));
}
