//! The landmark controller allocates nothing per tick: a counting global allocator watches
//! whole simulator steps of the shipped `graphs/landmarks.fcm` in its arena, with labels and
//! messages flowing.

use std::path::{Path, PathBuf};

use fcmsim::check::{self, Overrides};
use fcmsim::compile::{KnowledgeBinding, PlanController, compile};
use fcmsim::rng;
use fcmsim::sim::SimParams;
use fcmsim::sim::testing::trial;

use crate::counting::allocations;

#[test]
fn landmark_controller_steps_allocate_nothing() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut read = |p: &Path| std::fs::read_to_string(p);
    let c = check::check(
        &[
            root.join("graphs/landmarks.fcm"),
            root.join("worlds/landmarks.world"),
        ],
        &mut read,
    );
    let plan = compile(&c.graph("landmarks", &Overrides::new()).unwrap()).unwrap();
    let spec = c
        .world("open", Some("centre_4"), &seven_metres())
        .unwrap()
        .spec;
    let robots = 30;
    let params = SimParams {
        odometry_error: 0.05,
        ..SimParams::default()
    };
    let mut sim = trial(&spec, robots, params, 11).unwrap();
    let mut ctl = PlanController::new(
        plan,
        KnowledgeBinding::none().with_world(&spec.blobs),
        robots,
        rng::derive(11, &[rng::stream::CONTROLLER]),
    );
    // Warm up until someone knows something, so that messages are flowing.
    let mut ticks = 0;
    while !sim.actuators().knows.iter().any(|&k| k) && ticks < 50_000 {
        sim.step(&mut ctl);
        ticks += 1;
    }
    assert!(sim.actuators().knows.iter().any(|&k| k), "labels were made");
    for _ in 0..20 {
        sim.step(&mut ctl);
    }
    let before = allocations();
    for _ in 0..1000 {
        sim.step(&mut ctl);
    }
    assert_eq!(allocations() - before, 0);
}

/// The 7 m arena: `worlds/landmarks.world` with its side overridden.
fn seven_metres() -> Overrides {
    let mut o = Overrides::new();
    o.insert(
        "arena_side".into(),
        fcmsim::check::Quantity::parse("7 m").unwrap(),
    );
    o
}
