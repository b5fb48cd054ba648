//! The proof of CONTRIBUTING.md's recipes for a small node kind, a sensor and a stream: the
//! feature `extension-proof` adds the node kind `band` (`tests/fixtures/extension/band.rs`,
//! one line in `with_node_kinds!`), the sensor `light` (`tests/fixtures/extension/light.rs`,
//! its `mod` line and one line in `with_devices!`) and the stream `lamp`
//! (`tests/fixtures/extension/lamp.rs`, the same two lines), exactly as the recipes say and
//! with nothing else, and this module checks that a graph using all three parses, checks,
//! compiles, shows in `fcmsim plan` and runs in the simulator with the values one predicts. `./test` runs it
//! (`cargo test --features extension-proof --test it extension::`), so the recipes cannot
//! drift from the code.

use std::path::Path;

use fcmsim::compile::display::render_plan;
use fcmsim::diag::{FileId, Span};
use fcmsim::experiment::schema::{Condition, KnowledgeChoice, Stop};
use fcmsim::experiment::trial::prepare;
use fcmsim::math::Real;

const LO: Real = 0.012;
const HI: Real = 0.02;

#[test]
fn a_node_kind_a_sensor_and_a_stream_added_by_the_recipes_check_compile_and_run() {
    let checked = crate::support::checked(&[
        "tests/fixtures/extension/lamp.fcm",
        "worlds/four_rooms.world",
    ]);
    let model = checked
        .graph("lamp", &Default::default())
        .unwrap_or_else(|_| panic!("lamp checks"));
    let plan = fcmsim::compile::compile(&model).expect("lamp compiles");
    let text = render_plan(&plan);
    assert!(
        text.contains("  latch lit: band l in [0.012, 0.02]"),
        "{text}"
    );
    assert!(text.contains("sensor light"), "{text}");
    assert!(text.contains("sensor lamp"), "{text}");

    let span = Span::new(FileId(0), 0, 0);
    let condition = Condition {
        name: "lamp".into(),
        graph: "lamp".into(),
        world: "four_rooms".into(),
        layout: Some("one_to_one".into()),
        knowledge: KnowledgeChoice::None,
        robots: 10,
        start: None,
        stop: Stop::AllFound,
        max_ticks: 4000,
        overrides: Default::default(),
        span,
    };
    let prepared =
        prepare(&checked, &condition, span).unwrap_or_else(|_| panic!("the condition prepares"));
    let (mut sim, mut controller) = prepared.start(7).expect("placement");
    let plan = controller.plan();
    let (l, lit) = (plan.find("l").unwrap(), plan.find("lit").unwrap());
    let seen = plan.find("seen").unwrap();
    let robots = condition.robots as usize;
    // Each tick senses where the robots stand, then moves them: `light` is the lamp's
    // light there, and `band` rises above `HI` and falls below `LO`; `lamp` has one item
    // within 8 m of the lamp.
    let mut up = vec![false; robots];
    let (mut rises, mut falls) = (0, 0);
    let (mut near, mut far) = (0, 0);
    for tick in 0..3000 {
        let before = sim.positions().to_vec();
        sim.step(&mut controller);
        for (r, p) in before.iter().enumerate() {
            let d2 = p.x * p.x + p.y * p.y;
            let light = 1.0 / (1.0 + d2);
            let state = controller.state();
            assert_eq!(state.value(r, l), light, "tick {tick}, robot {r}: light");
            let items = (d2 < 8.0 * 8.0) as u8 as Real;
            assert_eq!(state.value(r, seen), items, "tick {tick}, robot {r}: lamp");
            near += (items == 1.0) as u32;
            far += (items == 0.0) as u32;
            let was = up[r];
            if light > HI {
                up[r] = true;
            } else if light < LO {
                up[r] = false;
            }
            rises += (!was && up[r]) as u32;
            falls += (was && !up[r]) as u32;
            let want = up[r] as u8 as Real;
            assert_eq!(state.value(r, lit), want, "tick {tick}, robot {r}: band");
        }
    }
    assert!(
        rises > 0 && falls > 0,
        "the band rose {rises} and fell {falls} times"
    );
    assert!(
        near > 0 && far > 0,
        "the lamp was seen {near} and not seen {far} times"
    );
}

#[test]
fn the_binder_checks_the_new_kinds_arguments() {
    // The kind's file asks for a concept and two numbers; the one binder checks them.
    let source = "graph g {\n    sensor l = light\n    latch a = band(l, lo = 1 m, hi = 2)\n    latch b = band(l, hi = 2)\n    latch c = bend(l)\n}\n";
    let mut loader = |_: &Path| Ok(source.to_string());
    let checked = fcmsim::check::check(&[Path::new("g.fcm").to_path_buf()], &mut loader);
    let messages: Vec<&str> = checked
        .diagnostics
        .iter()
        .map(|d| d.message.as_str())
        .collect();
    assert_eq!(
        messages,
        [
            "`lo` must be in dimensionless, not m",
            "`band` needs `lo`",
            "unknown latch function `bend`",
        ]
    );
}
