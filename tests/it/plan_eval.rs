//! Evaluator tests with hand-computed values: activations, combine, update rules, delays,
//! selection, timers, randoms, latches and counters.

use fcmsim::check::model::{
    Activation, BehaviourExpr, Combine, GraphModel, Operand, Resample, SensorDevice, Side,
    UpdateRule,
};
use fcmsim::compile::KnowledgeBinding;
use fcmsim::compile::builder::{ModelBuilder, inst, otherwise, quiet_frame, semantic_search, when};
use fcmsim::compile::{CompileError, PlanController, compile};
use fcmsim::math::Real;
use fcmsim::rng;
use fcmsim::sim::frame::{ActuatorFrame, Controller, PROXIMITY_COUNT, SensorFrame};
use rand::RngExt;

const SEED: u64 = 7;

fn controller_rng() -> rng::Rng {
    rng::derive(SEED, &[0, 0, rng::stream::CONTROLLER])
}

/// A controller, its sensor frame and its actuator frame.
struct Run {
    ctl: PlanController,
    sensors: SensorFrame,
    out: ActuatorFrame,
}

impl Run {
    #[track_caller]
    fn new(model: &GraphModel, robots: usize) -> Run {
        let plan = compile(model).expect("model compiles");
        Run {
            ctl: PlanController::new(plan, KnowledgeBinding::none(), robots, controller_rng()),
            sensors: quiet_frame(robots),
            out: ActuatorFrame::new(robots),
        }
    }
    fn prox(&mut self, robot: usize, i: usize, v: Real) {
        self.sensors.proximity[robot * PROXIMITY_COUNT + i] = v;
    }
    fn step(&mut self) {
        self.ctl.step(&self.sensors, &mut self.out);
        self.sensors.tick += 1;
    }
    #[track_caller]
    fn value(&self, robot: usize, name: &str) -> Real {
        let node = self
            .ctl
            .plan()
            .find(name)
            .unwrap_or_else(|| panic!("no node `{name}`"));
        self.ctl.state().value(robot, node)
    }
}

#[track_caller]
fn assert_close(got: Real, want: Real) {
    assert!(
        (got - want).abs() <= 1e-5,
        "got {got}, want {want} (difference {})",
        (got - want).abs()
    );
}

// ---------------------------------------------------------------- activations

/// A concept with bias `x`, `activation` and `range` evaluates to `want`.
#[track_caller]
fn assert_activation(activation: Activation, x: Real, range: (Real, Real), want: Real) {
    let mut b = ModelBuilder::new("act", UpdateRule::FeedForward);
    let c = b.concept("c");
    let m = b.concept_mut(c);
    m.activation = activation;
    m.bias = x;
    m.range = range;
    let mut run = Run::new(&b.build(), 1);
    run.step();
    assert_close(run.value(0, "c"), want);
}

#[test]
fn activation_linear_clamps_to_range() {
    assert_activation(Activation::Linear, 0.3, (-1.0, 1.0), 0.3);
    assert_activation(Activation::Linear, 2.0, (-1.0, 1.0), 1.0);
    assert_activation(Activation::Linear, -2.0, (-0.5, 1.0), -0.5);
}

#[test]
fn activation_sigmoid() {
    // 1 / (1 + e^-(5 * 0.2)) = 1 / (1 + e^-1)
    assert_activation(Activation::Sigmoid(5.0), 0.2, (-1.0, 1.0), 0.731_058_6);
    assert_activation(Activation::Sigmoid(1.0), 0.0, (-1.0, 1.0), 0.5);
}

#[test]
fn activation_tanh() {
    // tanh(2 * 0.3) = tanh(0.6)
    assert_activation(Activation::Tanh(2.0), 0.3, (-1.0, 1.0), 0.537_049_6);
    assert_activation(Activation::Tanh(2.0), -0.3, (-1.0, 1.0), -0.537_049_6);
}

#[test]
fn activation_bivalent() {
    assert_activation(Activation::Bivalent, 0.0, (-1.0, 1.0), 0.0);
    assert_activation(Activation::Bivalent, 0.01, (-1.0, 1.0), 1.0);
    assert_activation(Activation::Bivalent, -0.5, (-1.0, 1.0), 0.0);
}

#[test]
fn activation_trivalent() {
    assert_activation(Activation::Trivalent, 0.2, (-1.0, 1.0), 1.0);
    assert_activation(Activation::Trivalent, 0.0, (-1.0, 1.0), 0.0);
    assert_activation(Activation::Trivalent, -0.2, (-1.0, 1.0), -1.0);
}

#[test]
fn activation_threshold_is_inclusive() {
    assert_activation(Activation::Threshold(0.3), 0.3, (-1.0, 1.0), 1.0);
    assert_activation(Activation::Threshold(0.3), 0.29, (-1.0, 1.0), 0.0);
}

// ---------------------------------------------------------------- combine

/// Proximity sensors with `readings` feed `x` through `weights` with `combine`.
#[track_caller]
fn assert_combine(combine: Combine, readings: &[(Real, Real)], bias: Real, want: Real) {
    let mut b = ModelBuilder::new("combine", UpdateRule::FeedForward);
    let x = b.concept_with("x", Activation::Linear, combine);
    b.concept_mut(x).bias = bias;
    for (i, &(_, w)) in readings.iter().enumerate() {
        let s = b.sensor(&format!("ps{i}"), SensorDevice::Proximity(i as u8));
        b.edge(s, x, w);
    }
    let mut run = Run::new(&b.build(), 1);
    for (i, &(r, _)) in readings.iter().enumerate() {
        run.prox(0, i, r);
    }
    run.step();
    assert_close(run.value(0, "x"), want);
}

#[test]
fn combine_sum_max_min() {
    assert_combine(
        Combine::Sum,
        &[(0.2, 1.0), (0.7, 0.5)],
        0.1,
        0.2 + 0.35 + 0.1,
    );
    assert_combine(Combine::Max, &[(0.2, 1.0), (0.7, 1.0)], 0.0, 0.7);
    assert_combine(Combine::Min, &[(0.2, 1.0), (0.7, 1.0)], 0.0, 0.2);
    // Max over weighted terms: max(-0.5 * 0.2, -0.5 * 0.7) = -0.1, plus bias 0.05.
    assert_combine(Combine::Max, &[(0.2, -0.5), (0.7, -0.5)], 0.05, -0.05);
    // No incoming edge: activation(bias).
    assert_combine(Combine::Min, &[], 0.25, 0.25);
}

#[test]
fn cornered_is_min_of_maxes_through_threshold() {
    let model = semantic_search(false);
    let mut run = Run::new(&model, 2);
    // Robot 0: left front 0.7 (ps1), right front 0.4 (ps7): min 0.4 >= 0.3.
    run.prox(0, 1, 0.7);
    run.prox(0, 7, 0.4);
    // Robot 1: left 0.9, right 0.2: min 0.2 < 0.3.
    run.prox(1, 0, 0.9);
    run.prox(1, 6, 0.2);
    run.step();
    assert_close(run.value(0, "left_front"), 0.7);
    assert_close(run.value(0, "right_front"), 0.4);
    assert_close(run.value(0, "cornered"), 1.0);
    assert_close(run.value(1, "cornered"), 0.0);
}

// ---------------------------------------------------------------- feedforward and delays

#[test]
fn feedforward_reaches_the_wheel_in_the_same_tick() {
    let mut b = ModelBuilder::new("ff", UpdateRule::FeedForward);
    // The wheel and the intermediate are declared before the sensor: order comes from edges.
    let rw = b.wheel("right_wheel", Side::Right);
    let mid = b.concept("mid");
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    b.edge(mid, rw, -0.5);
    b.edge(ps0, mid, 1.0);
    b.concept_mut(rw).bias = 0.2;
    let mut run = Run::new(&b.build(), 1);
    run.prox(0, 0, 0.3);
    run.step();
    // 0.2 - 0.5 * 0.3
    assert_close(run.out.right[0], 0.05);
    assert_close(run.out.left[0], 0.0);
}

#[test]
fn delayed_edge_reads_the_previous_tick() {
    let mut b = ModelBuilder::new("delay", UpdateRule::FeedForward);
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let memory = b.concept("memory");
    b.delayed(ps0, memory, 1.0);
    // An integrator: acc = acc(t - 1) + 0.1, a cycle broken by the delay.
    let acc = b.concept("acc");
    b.delayed(acc, acc, 1.0);
    b.concept_mut(acc).bias = 0.1;
    let mut run = Run::new(&b.build(), 1);
    let readings = [0.4, 0.8, 0.1];
    let mut got = Vec::new();
    for r in readings {
        run.prox(0, 0, r);
        run.step();
        got.push((run.value(0, "memory"), run.value(0, "acc")));
    }
    let want = [(0.0, 0.1), (0.4, 0.2), (0.8, 0.3)];
    for (g, w) in got.iter().zip(want) {
        assert_close(g.0, w.0);
        assert_close(g.1, w.1);
    }
}

#[track_caller]
fn assert_cycle(model: &GraphModel, want: &[&str]) {
    match compile(model) {
        Err(CompileError::FeedForwardCycle { concepts }) => assert_eq!(concepts, want),
        other => panic!("expected a feedforward cycle, got {other:?}"),
    }
}

#[test]
fn cycle_without_delay_is_a_compile_error_with_names() {
    let mut b = ModelBuilder::new("cycle", UpdateRule::FeedForward);
    let x = b.concept("x");
    let a = b.concept("a");
    let c = b.concept("b");
    b.edge(x, a, 1.0);
    b.edge(a, c, 1.0);
    b.edge(c, a, 1.0);
    assert_cycle(&b.build(), &["a", "b", "a"]);
}

#[test]
fn condition_fed_by_its_own_actuator_is_a_cycle_through_select() {
    let mut b = ModelBuilder::new("cycle", UpdateRule::FeedForward);
    let lw = b.wheel("left_wheel", Side::Left);
    let fast = b.concept("fast");
    b.edge(lw, fast, 10.0);
    let walk = b.instance("walk", "straight_walk", None);
    b.owned_bias(walk, lw, 0.2);
    b.driver(BehaviourExpr::Select(vec![when(
        "walk",
        inst(walk),
        fast,
        true,
    )]));
    assert_cycle(
        &b.build(),
        &["left_wheel", "fast", "<select>", "left_wheel"],
    );
}

#[test]
fn iterative_rules_accept_cycles() {
    let mut b = ModelBuilder::new(
        "cycle",
        UpdateRule::Kosko {
            epsilon: 0.001,
            iterations: 5,
        },
    );
    let a = b.concept("a");
    let c = b.concept("b");
    b.edge(a, c, 1.0);
    b.edge(c, a, 1.0);
    assert!(compile(&b.build()).is_ok());
}

#[test]
fn malformed_ids_are_errors_not_panics() {
    let mut b = ModelBuilder::new("bad", UpdateRule::FeedForward);
    let a = b.concept("a");
    b.edge(a, fcmsim::check::model::ConceptId(99), 1.0);
    assert!(matches!(
        compile(&b.build()),
        Err(CompileError::BadId { id: 99, .. })
    ));
    let mut b = ModelBuilder::new("bad", UpdateRule::FeedForward);
    b.sensor("ps9", SensorDevice::Proximity(9));
    assert!(matches!(
        compile(&b.build()),
        Err(CompileError::BadDevice { .. })
    ));
    let mut b = ModelBuilder::new("bad", UpdateRule::FeedForward);
    let s = b.sensor("ps0", SensorDevice::Proximity(0));
    let t = b.sensor("ps1", SensorDevice::Proximity(1));
    b.edge(s, t, 1.0);
    assert!(matches!(
        compile(&b.build()),
        Err(CompileError::EdgeIntoSource { .. })
    ));
}

// ---------------------------------------------------------------- iterative update rules

/// Runs `ticks` ticks of `model` on one robot with `ps0 = reading` and checks `name` after
/// each tick.
#[track_caller]
fn assert_trajectory(model: &GraphModel, reading: Real, name: &str, want: &[Real]) {
    let mut run = Run::new(model, 1);
    run.prox(0, 0, reading);
    for (t, &w) in want.iter().enumerate() {
        run.step();
        let got = run.value(0, name);
        assert!(
            (got - w).abs() <= 1e-5,
            "tick {t}: `{name}` is {got}, want {w}"
        );
    }
}

/// x = 0.5 x + 0.5 under `rule`: converges to 1 geometrically.
fn halving(rule: UpdateRule) -> GraphModel {
    let mut b = ModelBuilder::new("halving", rule);
    let x = b.concept("x");
    b.edge(x, x, 0.5);
    b.concept_mut(x).bias = 0.5;
    b.build()
}

#[test]
fn kosko_stops_when_changes_fall_below_epsilon() {
    // Rounds give 0.5, 0.75, ..., 1 - 0.5^k; the change 0.5^k first is <= 0.01 at k = 7.
    let rule = UpdateRule::Kosko {
        epsilon: 0.01,
        iterations: 20,
    };
    // The next tick starts from 0.9921875: 0.99609375 changes by 0.0039 and stops.
    assert_trajectory(&halving(rule), 0.0, "x", &[0.992_187_5, 0.996_093_75]);
}

#[test]
fn kosko_stops_at_the_iteration_cap() {
    let rule = UpdateRule::Kosko {
        epsilon: 0.01,
        iterations: 3,
    };
    // Three rounds per tick: 0.875, then from there 0.9375, 0.96875, 0.984375.
    assert_trajectory(&halving(rule), 0.0, "x", &[0.875, 0.984_375]);
}

#[test]
fn kosko_oscillation_is_cut_by_the_cap() {
    // x = trivalent(0.5 - x): 0 -> 1 -> -1 -> 1 ...; 3 rounds end on 1, the next tick
    // starts from 1 and ends on -1.
    let mut b = ModelBuilder::new(
        "osc",
        UpdateRule::Kosko {
            epsilon: 0.001,
            iterations: 3,
        },
    );
    let x = b.concept_with("x", Activation::Trivalent, Combine::Sum);
    b.edge(x, x, -1.0);
    b.concept_mut(x).bias = 0.5;
    assert_trajectory(&b.build(), 0.0, "x", &[1.0, -1.0, 1.0]);
}

#[test]
fn modified_kosko_adds_the_previous_value() {
    // y(k+1) = y(k) + 0.5 * ps0, ps0 = 0.4 held: 0.2 per round, 3 rounds per tick.
    let mut b = ModelBuilder::new(
        "mk",
        UpdateRule::ModifiedKosko {
            epsilon: 0.001,
            iterations: 3,
        },
    );
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let y = b.concept("y");
    b.edge(ps0, y, 0.5);
    // Second tick: 0.8, then 1.0 (clamped), then 1.0 again.
    assert_trajectory(&b.build(), 0.4, "y", &[0.6, 1.0]);
}

#[test]
fn rescaled_maps_values_to_plus_minus_one() {
    // y(k+1) = sigmoid((2y - 1) + (2 * 0.75 - 1)); from 0: 0.377541, 0.563427, 0.651776.
    let mut b = ModelBuilder::new(
        "rs",
        UpdateRule::Rescaled {
            epsilon: 1e-6,
            iterations: 3,
        },
    );
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let y = b.concept_with("y", Activation::Sigmoid(1.0), Combine::Sum);
    b.edge(ps0, y, 1.0);
    assert_trajectory(&b.build(), 0.75, "y", &[0.651_775_7]);
    let mut b2 = ModelBuilder::new(
        "rs",
        UpdateRule::Rescaled {
            epsilon: 1e-6,
            iterations: 1,
        },
    );
    let ps0 = b2.sensor("ps0", SensorDevice::Proximity(0));
    let y = b2.concept_with("y", Activation::Sigmoid(1.0), Combine::Sum);
    b2.edge(ps0, y, 1.0);
    assert_trajectory(&b2.build(), 0.75, "y", &[0.377_540_7, 0.563_426_8]);
}

#[test]
fn iterative_rules_hold_sensors_and_gate_each_round() {
    // Kosko with a select: `fast` drives the left wheel only while ps0 > 0.5.
    let mut b = ModelBuilder::new(
        "gated",
        UpdateRule::Kosko {
            epsilon: 0.0001,
            iterations: 10,
        },
    );
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let lw = b.wheel("left_wheel", Side::Left);
    let fast = b.instance("fast", "t", None);
    b.owned_bias(fast, lw, 0.15);
    b.driver(BehaviourExpr::Select(vec![when(
        "fast",
        inst(fast),
        ps0,
        false,
    )]));
    let model = b.build();
    let mut run = Run::new(&model, 1);
    run.prox(0, 0, 0.9);
    run.step();
    assert_close(run.out.left[0], 0.15);
    assert_eq!(run.out.behaviour[0], 0);
    run.prox(0, 0, 0.1);
    run.step();
    assert_close(run.out.left[0], 0.0);
    assert_eq!(run.out.behaviour[0], u16::MAX);
}

// ---------------------------------------------------------------- selection

/// `high` drives only the left wheel; `low` drives both. Select { high when c; low otherwise }.
fn priority_model() -> GraphModel {
    let mut b = ModelBuilder::new("priority", UpdateRule::FeedForward);
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let lw = b.wheel("left_wheel", Side::Left);
    let rw = b.wheel("right_wheel", Side::Right);
    let high = b.instance("high", "left_only", None);
    b.owned_bias(high, lw, 0.1);
    let low = b.instance("low", "both", None);
    b.owned_bias(low, lw, 0.05);
    b.owned_bias(low, rw, 0.15);
    b.driver(BehaviourExpr::Select(vec![
        when("high", inst(high), ps0, false),
        otherwise("low", inst(low)),
    ]));
    b.build()
}

/// With ps0 = `reading`, the wheels are `(left, right)` and the traced behaviour `behaviour`.
#[track_caller]
fn assert_selection(model: &GraphModel, reading: Real, left: Real, right: Real, behaviour: u16) {
    let mut run = Run::new(model, 1);
    run.prox(0, 0, reading);
    run.step();
    assert_close(run.out.left[0], left);
    assert_close(run.out.right[0], right);
    assert_eq!(run.out.behaviour[0], behaviour, "traced behaviour");
}

#[test]
fn selection_priority_and_per_actuator_inhibition() {
    let model = priority_model();
    // `high` wins the left wheel; the right wheel goes to `low`.
    assert_selection(&model, 0.9, 0.1, 0.15, 0);
    // `high` does not hold: `low` drives both.
    assert_selection(&model, 0.2, 0.05, 0.15, 1);
    // The condition is strictly above 0.5.
    assert_selection(&model, 0.5, 0.05, 0.15, 1);
}

#[test]
fn negated_condition_and_ungated_graph_edges() {
    let mut b = ModelBuilder::new("neg", UpdateRule::FeedForward);
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let lw = b.wheel("left_wheel", Side::Left);
    let rw = b.wheel("right_wheel", Side::Right);
    // A graph-body edge always drives.
    b.edge(ps0, rw, 0.1);
    let go = b.instance("go", "t", None);
    b.owned_bias(go, lw, 0.2);
    b.owned_bias(go, rw, 0.05);
    b.driver(BehaviourExpr::Select(vec![when("go", inst(go), ps0, true)]));
    let model = b.build();
    assert_selection(&model, 0.0, 0.2, 0.05, 0);
    assert_selection(&model, 1.0, 0.0, 0.1, u16::MAX);
}

#[test]
fn unselected_instance_drives_nothing_but_still_evaluates() {
    let mut b = ModelBuilder::new("idle", UpdateRule::FeedForward);
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let lw = b.wheel("left_wheel", Side::Left);
    let idle = b.instance("idle", "t", None);
    let inner = b.concept("idle.inner");
    b.concept_mut(inner).owner = Some(idle);
    b.owned_edge(idle, ps0, inner, 1.0);
    b.owned_edge(idle, inner, lw, 0.2);
    let mut run = Run::new(&b.build(), 1);
    run.prox(0, 0, 0.5);
    run.step();
    assert_close(run.value(0, "idle.inner"), 0.5);
    assert_close(run.out.left[0], 0.0);
}

#[test]
fn inner_instance_drives_only_through_its_template_select() {
    // `outer` uses `inner`; the checker expands a selected `outer` to
    // `outer + select { inner otherwise }` when the template has its own select.
    let build = |expanded: bool| {
        let mut b = ModelBuilder::new("nested", UpdateRule::FeedForward);
        let lw = b.wheel("left_wheel", Side::Left);
        let rw = b.wheel("right_wheel", Side::Right);
        let outer = b.instance("outer", "o", None);
        b.owned_bias(outer, rw, 0.05);
        let inner = b.instance("outer.inner", "i", Some(outer));
        b.owned_bias(inner, lw, 0.12);
        let expr = if expanded {
            BehaviourExpr::Sum(vec![
                inst(outer),
                BehaviourExpr::Select(vec![otherwise("inner", inst(inner))]),
            ])
        } else {
            inst(outer)
        };
        b.driver(BehaviourExpr::Select(vec![otherwise("outer", expr)]));
        b.build()
    };
    assert_selection(&build(true), 0.0, 0.12, 0.05, 0);
    // Not selected by any select: the inner instance drives nothing.
    assert_selection(&build(false), 0.0, 0.0, 0.05, 0);
}

/// Semantic search without knowledge: wheels of robot 0 after `ticks` ticks, given the
/// proximity readings and whether it has been on the target.
#[track_caller]
fn assert_search(
    ticks: usize,
    prox: &[(usize, Real)],
    found: bool,
    want: (Real, Real),
    behaviour: &str,
) -> Run {
    let model = semantic_search(false);
    let mut run = Run::new(&model, 1);
    if found {
        run.sensors.on_target[0] = true;
    }
    for &(i, v) in prox {
        run.prox(0, i, v);
    }
    for _ in 0..ticks {
        run.step();
    }
    assert_close(run.out.left[0], want.0);
    assert_close(run.out.right[0], want.1);
    let b = run.out.behaviour[0] as usize;
    assert_eq!(run.ctl.plan().behaviours[b], behaviour);
    run
}

#[test]
fn nested_select_detailed_search() {
    // Not found: go to next room = walk + avoid. ps1 = 0.2 slows the right wheel by 0.1.
    assert_search(1, &[(1, 0.2)], false, (0.2, 0.1), "go_to_next_room");
    // Found, walk phase (ticks 0..39): detailed search's nested select picks walk, + avoid.
    assert_search(40, &[(6, 0.2)], true, (0.1, 0.2), "detailed_search");
    // Found, tick 40 is the first turn tick: random turn + avoid, the randoms in range.
    let run = assert_search_turn();
    let l = run.value(0, "turn.spin_left");
    let r = run.value(0, "turn.spin_right");
    assert_close(run.out.left[0], l);
    assert_close(run.out.right[0], r);
    // Cornered: escape inhibits everything: left 0, right full speed.
    assert_search(45, &[(0, 0.5), (7, 0.5)], true, (0.0, 0.2), "escape");
}

fn assert_search_turn() -> Run {
    let model = semantic_search(false);
    let mut run = Run::new(&model, 1);
    run.sensors.on_target[0] = true;
    for _ in 0..41 {
        run.step();
    }
    assert_close(run.value(0, "pace.turn"), 1.0);
    assert_eq!(
        run.ctl.plan().behaviours[run.out.behaviour[0] as usize],
        "detailed_search"
    );
    run
}

// ---------------------------------------------------------------- timers

/// The phase index of timer `t` on each of the first ticks, as a string of phase letters.
#[track_caller]
fn assert_phases(model: &GraphModel, readings: &[(usize, Real)], want: &str) {
    let mut run = Run::new(model, 1);
    let mut got = String::new();
    for t in 0..want.len() {
        for &(tick, v) in readings {
            if tick == t {
                run.prox(0, 0, v);
            }
        }
        run.step();
        let phase = run.value(0, "t") as u8;
        got.push((b'a' + phase) as char);
        // The phase outputs agree with the index.
        assert_close(run.value(0, "t.a"), (phase == 0) as u8 as Real);
    }
    assert_eq!(got, want);
}

#[test]
fn timer_alternates_with_exact_tick_counts() {
    let mut b = ModelBuilder::new("timer", UpdateRule::FeedForward);
    b.timer(
        "t",
        &[("a", Operand::Const(0.3)), ("b", Operand::Const(0.2))],
    );
    assert_phases(&b.build(), &[], "aaabbaaabbaaa");
}

#[test]
fn timer_reads_a_concept_duration_when_the_phase_starts() {
    let mut b = ModelBuilder::new("timer", UpdateRule::FeedForward);
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    b.timer(
        "t",
        &[("a", Operand::Concept(ps0)), ("b", Operand::Const(0.1))],
    );
    // ps0 = 0.4 s at tick 0: phase a lasts 4 ticks even though ps0 drops to 0.2 at tick 2;
    // the next phase a starts at tick 5 and lasts 2 ticks.
    assert_phases(&b.build(), &[(0, 0.4), (2, 0.2)], "aaaabaabaab");
}

#[test]
fn timer_durations_round_to_ticks_and_last_at_least_one() {
    let mut b = ModelBuilder::new("timer", UpdateRule::FeedForward);
    b.timer(
        "t",
        &[
            ("a", Operand::Const(0.0)),
            ("b", Operand::Const(0.26)),
            ("c", Operand::Const(0.14)),
        ],
    );
    assert_phases(&b.build(), &[], "abbbcabbbc");
}

// ---------------------------------------------------------------- randoms

fn random_model(resample: Resample) -> GraphModel {
    let mut b = ModelBuilder::new("random", UpdateRule::FeedForward);
    let r = b.random("r", Operand::Const(-0.2), Operand::Const(0.2), resample);
    let s = b.random(
        "s",
        Operand::Const(0.0),
        Operand::Const(1.0),
        Resample::EveryTick,
    );
    let lw = b.wheel("left_wheel", Side::Left);
    b.edge(r, lw, 1.0);
    let _ = s;
    b.build()
}

/// Values of `name` per tick per robot.
fn random_values(model: &GraphModel, robots: usize, ticks: usize, name: &str) -> Vec<Vec<Real>> {
    let mut run = Run::new(model, robots);
    (0..ticks)
        .map(|_| {
            run.step();
            (0..robots).map(|r| run.value(r, name)).collect()
        })
        .collect()
}

#[track_caller]
fn assert_random(resample: Resample, period: usize) {
    let model = random_model(resample);
    let v = random_values(&model, 3, 4 * period, "r");
    for (t, tick) in v.iter().enumerate() {
        for &x in tick {
            assert!((-0.2..0.2).contains(&x), "tick {t}: {x} out of [-0.2, 0.2)");
        }
        let same_period = t % period != 0;
        if t > 0 {
            for (r, (now, before)) in tick.iter().zip(&v[t - 1]).enumerate() {
                assert_eq!(now == before, same_period, "tick {t} robot {r}");
            }
        }
    }
    assert_ne!(v[0][0], v[0][1], "robots draw different values");
    assert_eq!(
        v,
        random_values(&model, 3, 4 * period, "r"),
        "same seed, same values"
    );
}

#[test]
fn random_resamples_every_tick() {
    assert_random(Resample::EveryTick, 1);
}

#[test]
fn random_resamples_every_period() {
    // 0.3 s = 3 ticks.
    assert_random(Resample::Every(0.3), 3);
}

#[test]
fn random_draws_per_concept_in_robot_order() {
    // Feedforward: concepts in evaluation order (`r` then `s`), each for robots 0, 1.
    let model = random_model(Resample::EveryTick);
    let v = random_values(&model, 2, 1, "r");
    let s = random_values(&model, 2, 1, "s");
    let mut g = controller_rng();
    let mut draw = || g.random::<Real>();
    let (r0, r1, s0, s1) = (draw(), draw(), draw(), draw());
    assert_close(v[0][0], -0.2 + 0.4 * r0);
    assert_close(s[0][0], s0);
    assert_close(v[0][1], -0.2 + 0.4 * r1);
    assert_close(s[0][1], s1);
}

// ---------------------------------------------------------------- latch and counter

/// Drives `set`/`input` from ps0 and `reset` from ps1 per tick; checks the value per tick.
#[track_caller]
fn assert_stateful(counter: bool, script: &[(Real, Real, Real)]) {
    let mut b = ModelBuilder::new("state", UpdateRule::FeedForward);
    let a = b.sensor("ps0", SensorDevice::Proximity(0));
    let r = b.sensor("ps1", SensorDevice::Proximity(1));
    if counter {
        b.counter("x", a, Some(r));
    } else {
        b.latch("x", a, Some(r));
    }
    let mut run = Run::new(&b.build(), 1);
    for (t, &(set, reset, want)) in script.iter().enumerate() {
        run.prox(0, 0, set);
        run.prox(0, 1, reset);
        run.step();
        let got = run.value(0, "x");
        assert!((got - want).abs() < 1e-6, "tick {t}: {got}, want {want}");
    }
}

#[test]
fn latch_sets_holds_resets_and_set_wins() {
    assert_stateful(
        false,
        &[
            (0.0, 0.0, 0.0),
            (0.6, 0.0, 1.0),
            (0.0, 0.0, 1.0),
            (0.0, 0.9, 0.0),
            (0.0, 0.0, 0.0),
            (0.9, 0.9, 1.0), // set wins when both hold
            (0.5, 0.0, 1.0), // 0.5 is not above 0.5: still held
        ],
    );
}

#[test]
fn counter_counts_rising_edges_since_reset() {
    assert_stateful(
        true,
        &[
            (1.0, 0.0, 1.0), // high on the first tick is a rising edge
            (1.0, 0.0, 1.0),
            (0.0, 0.0, 1.0),
            (0.8, 0.0, 2.0),
            (0.0, 0.0, 2.0),
            (1.0, 1.0, 0.0), // reset wins and consumes the edge
            (1.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 1.0),
        ],
    );
}

#[test]
fn stateful_concepts_in_kosko_read_the_previous_tick() {
    // Under an iterative rule a latch set by a computed concept sees it one tick late.
    let mut b = ModelBuilder::new(
        "late",
        UpdateRule::Kosko {
            epsilon: 0.001,
            iterations: 5,
        },
    );
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let near = b.concept("near");
    b.edge(ps0, near, 1.0);
    let direct = b.latch("direct", ps0, None);
    let late = b.latch("late", near, None);
    let _ = (direct, late);
    let mut run = Run::new(&b.build(), 1);
    run.prox(0, 0, 0.9);
    run.step();
    assert_close(run.value(0, "direct"), 1.0); // sensors are fresh
    assert_close(run.value(0, "late"), 0.0); // `near` was 0 last tick
    run.step();
    assert_close(run.value(0, "late"), 1.0);
}

/// A select over `count` entries `e_k when c_k`, each driving the left wheel at `0.01 * k`;
/// only condition `on` holds.
fn select_chain(count: usize, on: usize) -> GraphModel {
    let mut b = ModelBuilder::new("chain", UpdateRule::FeedForward);
    let lw = b.wheel("left_wheel", Side::Left);
    let mut entries = Vec::new();
    for k in 0..count {
        let c = b.concept(&format!("c{k}"));
        b.concept_mut(c).bias = if k == on { 1.0 } else { 0.0 };
        let i = b.instance(&format!("e{k}"), "t", None);
        b.owned_bias(i, lw, 0.01 * k as Real);
        entries.push(when(&format!("e{k}"), inst(i), c, false));
    }
    b.driver(BehaviourExpr::Select(entries));
    b.build()
}

#[track_caller]
fn assert_chain(count: usize, on: usize, tabulated: bool) {
    let model = select_chain(count, on);
    let plan = compile(&model).expect("compiles");
    assert_eq!(plan.gate_table.is_some(), tabulated, "gate table");
    assert_selection(&model, 0.0, 0.01 * on as Real, 0.0, on as u16);
}

#[test]
fn gate_program_runs_when_too_many_conditions_to_tabulate() {
    assert_chain(3, 2, true);
    assert_chain(10, 7, true);
    assert_chain(11, 9, false);
    assert_chain(12, 0, false);
}

/// Wheel commands of the semantic search model over `ticks` ticks for 5 robots, all found.
fn wheel_trace(seed: u64, ticks: usize) -> Vec<(Real, Real, u16)> {
    let plan = compile(&semantic_search(false)).expect("compiles");
    let mut ctl = PlanController::new(
        plan,
        KnowledgeBinding::none(),
        5,
        rng::derive(seed, &[rng::stream::CONTROLLER]),
    );
    let mut sensors = quiet_frame(5);
    sensors.on_target.fill(true);
    let mut out = ActuatorFrame::new(5);
    let mut trace = Vec::new();
    for _ in 0..ticks {
        ctl.step(&sensors, &mut out);
        trace.extend((0..5).map(|r| (out.left[r], out.right[r], out.behaviour[r])));
    }
    trace
}

#[test]
fn same_seed_same_trace_other_seed_other_trace() {
    let a = wheel_trace(11, 120);
    assert_eq!(a, wheel_trace(11, 120));
    assert_ne!(a, wheel_trace(12, 120));
}
