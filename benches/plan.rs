//! Evaluation cost of a semantic-search-like plan: one `Controller::step` for a swarm of 40.
//!
//! Run with `cargo bench --bench plan`; divan reports the time per step and robots per
//! second (divide the step time by 40 for ns per robot per tick).

use divan::counter::ItemsCount;
use divan::{Bencher, black_box};
use fcmsim::compile::builder::semantic_search;
use fcmsim::compile::hmm_slot::KnowledgeBinding;
use fcmsim::compile::{PlanController, compile};
use fcmsim::rng;
use fcmsim::sim::frame::{ActuatorFrame, Controller, Odometry, PROXIMITY_COUNT, SensorFrame};

const ROBOTS: usize = 40;

fn main() {
    divan::main();
}

/// A frame where robots see varied obstacles, some stand on the target.
fn frame(robots: usize) -> SensorFrame {
    let mut proximity = vec![0.0; robots * PROXIMITY_COUNT];
    for (i, p) in proximity.iter_mut().enumerate() {
        *p = ((i * 37) % 101) as f32 / 100.0 * 0.6;
    }
    SensorFrame {
        robots,
        tick: 0,
        proximity,
        ground: vec![1.0; robots * 3],
        on_target: (0..robots).map(|r| r % 3 == 0).collect(),
        on_gateway: vec![false; robots],
        sighting_offsets: vec![0; robots + 1],
        sightings: Vec::new(),
        inbox_offsets: vec![0; robots + 1],
        inbox: Vec::new(),
        odometry: vec![Odometry::default(); robots],
    }
}

fn controller(knowledge: bool) -> PlanController {
    let plan = compile(&semantic_search(knowledge)).expect("compiles");
    PlanController::new(
        plan,
        KnowledgeBinding::none(),
        ROBOTS,
        rng::derive(1, &[0, 0, rng::stream::CONTROLLER]),
    )
}

#[divan::bench]
fn semantic_search_40_robots(bencher: Bencher) {
    let mut ctl = controller(false);
    let sensors = frame(ROBOTS);
    let mut out = ActuatorFrame::new(ROBOTS);
    bencher
        .counter(ItemsCount::new(ROBOTS))
        .bench_local(|| ctl.step(black_box(&sensors), black_box(&mut out)));
}
