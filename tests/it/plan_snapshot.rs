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

#[test]
fn render_plan_iterative_marks_rounds() {
    let mut model = semantic_search(false);
    model.update = fcmsim::check::model::UpdateRule::Kosko {
        epsilon: 0.001,
        iterations: 20,
    };
    let text = render_plan(&compile(&model).expect("compiles"));
    assert!(
        text.starts_with("plan semantic_search (update kosko(epsilon = 0.001, iterations = 20))")
    );
    assert!(text.contains("nodes (updated together each round):"));
    assert!(!text.contains("-- gate program runs here --"));
}
