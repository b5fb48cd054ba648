//! The proof of CONTRIBUTING.md's recipes for a small node kind, a knowledge kind, a sensor
//! and a stream: the feature `extension-proof` adds the node kind `band`
//! (`tests/fixtures/extension/band.rs`, one line in `with_node_kinds!`), the knowledge kind
//! `tally` (`tests/fixtures/extension/tally.rs`, one line among the knowledge kinds of
//! `with_node_kinds!`, and its runtime `tests/fixtures/extension/tally_runtime.rs`, one line
//! in `with_runtimes!`), the sensor `light` (`tests/fixtures/extension/light.rs`, its `mod`
//! line and one line in `with_devices!`) and the stream `lamp`
//! (`tests/fixtures/extension/lamp.rs`, the same two lines), exactly as the recipes say and
//! with nothing else, and this module checks that a graph using all four parses, checks,
//! compiles, shows in `fcmsim plan` and runs in the simulator with the values one predicts.
//! `./test` runs it (`cargo test --features extension-proof --test it extension::`), so the
//! recipes cannot drift from the code.

use std::path::Path;

use fcmsim::compile::display::render_plan;
use fcmsim::diag::{FileId, Span};
use fcmsim::experiment::schema::{Condition, KnowledgeChoice, Stop};
use fcmsim::experiment::trial::{Prepared, prepare};
use fcmsim::knowledge::tally::SwarmTally;
use fcmsim::math::Real;

const LO: Real = 0.012;
const HI: Real = 0.02;
/// The graph's `tally(enough = ...)`.
const ENOUGH: u32 = 3;

/// The proof's graph in the four rooms with `robots` robots, prepared as an experiment's
/// condition.
fn lamp(robots: u32) -> Prepared {
    let checked = crate::support::checked(&[
        "tests/fixtures/extension/lamp.fcm",
        "worlds/four_rooms.world",
    ]);
    let span = Span::new(FileId(0), 0, 0);
    let condition = Condition {
        name: "lamp".into(),
        graph: "lamp".into(),
        world: "four_rooms".into(),
        layout: Some("one_to_one".into()),
        knowledge: KnowledgeChoice::None,
        robots,
        start: None,
        stop: Stop::AllFound,
        max_ticks: 4000,
        overrides: Default::default(),
        span,
    };
    prepare(&checked, &condition, span).unwrap_or_else(|_| panic!("the condition prepares"))
}

/// Each robot's tally as the test predicts it from the frames the controller read: blob
/// classes that came into view (in view now, not on the robot's previous tick), counted
/// since the robot last stood on a gateway.
struct Tallies {
    seen: Vec<Vec<u16>>,
    count: Vec<u32>,
    /// Objects counted, resets seen, ticks some robot knew (its tally reached `ENOUGH`).
    counted: u32,
    resets: u32,
    knew: u32,
}

impl Tallies {
    fn new(robots: usize) -> Tallies {
        Tallies {
            seen: vec![Vec::new(); robots],
            count: vec![0; robots],
            counted: 0,
            resets: 0,
            knew: 0,
        }
    }

    /// Asserts that the run saw what the predictions test: more than `counted` objects
    /// counted, a reset of a count, a robot that knew.
    fn saw_everything(&self, counted: u32) {
        let (c, resets, knew) = (self.counted, self.resets, self.knew);
        assert!(
            c > counted && resets > 0 && knew > 0,
            "the tallies counted {c} objects, were reset {resets} times, knew on {knew} robot-ticks"
        );
    }

    /// One tick: checks robot `r`'s node value, its two outputs and the actuator frame's
    /// `knows` against the prediction from the frame `sim` sensed.
    fn check(
        &mut self,
        sim: &fcmsim::sim::Sim,
        controller: &fcmsim::compile::PlanController,
        tick: usize,
    ) {
        let plan = controller.plan();
        let node = |name: &str| plan.find(name).unwrap_or_else(|| panic!("node {name}"));
        let (objects, new, enough) = (node("objects"), node("objects.new"), node("objects.enough"));
        let state = controller.state();
        for r in 0..self.count.len() {
            let mut now: Vec<u16> = sim
                .sensors()
                .sightings(r)
                .iter()
                .map(|s| s.blob.0)
                .collect();
            now.sort_unstable();
            now.dedup();
            let fresh = now.iter().filter(|b| !self.seen[r].contains(b)).count() as u32;
            self.seen[r] = now;
            if sim.sensors().on_gateway[r] {
                self.resets += (self.count[r] > 0) as u32;
                self.count[r] = 0;
            } else {
                self.count[r] += fresh;
                self.counted += fresh;
            }
            let count = self.count[r];
            let knows = count >= ENOUGH;
            self.knew += knows as u32;
            let at = |n| state.value(r, n);
            assert_eq!(at(objects), count as Real, "tick {tick}, robot {r}: tally");
            assert_eq!(at(new), fresh as Real, "tick {tick}, robot {r}: tally.new");
            assert_eq!(
                at(enough),
                knows as u8 as Real,
                "tick {tick}, robot {r}: tally.enough"
            );
            assert_eq!(
                sim.actuators().knows[r],
                knows,
                "tick {tick}, robot {r}: knows"
            );
        }
    }
}

#[test]
fn a_node_kind_a_knowledge_kind_a_sensor_and_a_stream_added_by_the_recipes_check_compile_and_run() {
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
    assert!(
        text.contains("  knowledge objects: tally cam, enough 3, reset gw"),
        "{text}"
    );

    let robots = 10;
    let prepared = lamp(robots as u32);
    let (mut sim, mut controller) = prepared.start(7).expect("placement");
    assert_eq!(controller.runtimes::<SwarmTally>().len(), 1);
    let plan = controller.plan();
    let (l, lit) = (plan.find("l").unwrap(), plan.find("lit").unwrap());
    let seen = plan.find("seen").unwrap();
    let mut tallies = Tallies::new(robots);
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
        tallies.check(&sim, &controller, tick);
    }
    assert!(
        rises > 0 && falls > 0,
        "the band rose {rises} and fell {falls} times"
    );
    assert!(
        near > 0 && far > 0,
        "the lamp was seen {near} and not seen {far} times"
    );
    tallies.saw_everything(10);
}

#[test]
fn the_knowledge_kinds_runtime_steps_one_robot_the_same_way() {
    // One robot takes the evaluator's row pass (`Slots::update` and `value`, robot by robot)
    // instead of the column pass (`SwarmRuntime::step_column`): the same predictions hold.
    let prepared = lamp(1);
    // Seed 4: the robot counts six objects, stands on a gateway once after that and knows
    // (its tally reached `ENOUGH`) on 1314 of its ticks.
    let (mut sim, mut controller) = prepared.start(4).expect("placement");
    let mut tallies = Tallies::new(1);
    for tick in 0..3000 {
        sim.step(&mut controller);
        tallies.check(&sim, &controller, tick);
    }
    tallies.saw_everything(0);
}

#[test]
fn the_binder_checks_the_new_kinds_arguments_and_ports() {
    // The small kind's file asks for a concept and two numbers; the one binder checks them.
    // The knowledge kind's file asks for a camera port, a whole number and a concept, and
    // refuses a radio; the one binder checks the ports and arguments against its signature.
    let source = "graph g {\n    sensor l = light\n    sensor cam = camera\n    actuator radio = broadcast\n    latch a = band(l, lo = 1 m, hi = 2)\n    latch b = band(l, hi = 2)\n    latch c = bend(l)\n    knowledge t = tally(enough = 0) <- cam\n    knowledge u = tally(reset = nothing) <- cam\n    knowledge v = tally() <- l\n    knowledge w = tally()\n    knowledge x = tally() <- cam -> radio\n}\n";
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
            "`enough` is a whole number from 1 to 10000",
            "unknown concept `nothing`",
            "`l` cannot feed a `tally` node",
            "tally `w` needs a camera input",
            "a tally sends nothing",
        ]
    );
}
