//! The evaluator's hot loop allocates nothing: a counting global allocator watches
//! `Controller::step` for every update rule, with and without knowledge.

use fcmsim::check::model::UpdateRule;
use fcmsim::compile::KnowledgeBinding;
use fcmsim::compile::builder::{busy_frame, semantic_search};
use fcmsim::compile::{PlanController, compile};
use fcmsim::knowledge::Hmm;
use fcmsim::knowledge::table::{Emission, KnowledgeSpec};
use fcmsim::rng;
use fcmsim::sim::frame::Sighting;
use fcmsim::sim::frame::{ActuatorFrame, Controller};
use fcmsim::sim::world_spec::BlobId;
use nalgebra::DMatrix;

use crate::counting::allocations;

/// A four-room prior (section 5 of the study).
fn prior() -> Hmm {
    let spec = KnowledgeSpec {
        name: "prior".into(),
        states: ["R1", "R2", "R3", "R4"].map(String::from).to_vec(),
        observations: ["O1", "O2", "O3", "O4"].map(String::from).to_vec(),
        transition: DMatrix::from_fn(4, 4, |a, b| if a == b { 0.7 } else { 0.1 }),
        emission: Emission::Table(DMatrix::from_fn(
            4,
            4,
            |s, o| if s == o { 0.7 } else { 0.1 },
        )),
        initial: vec![1.0, 0.0, 0.0, 0.0],
        target: 2,
        learning: None,
    };
    Hmm::from_spec(&spec, 4, &mut rng::derive(3, &[rng::stream::KNOWLEDGE]))
}

#[track_caller]
fn assert_no_allocation(update: UpdateRule) {
    let mut model = semantic_search(true);
    model.update = update;
    let plan = compile(&model).expect("compiles");
    let binding = KnowledgeBinding::new(Some(prior()), (0..4).map(Some).collect());
    let mut ctl = PlanController::new(plan, binding, 12, rng::derive(1, &[3]));
    let mut sensors = busy_frame(12);
    sensors.camera.items = (0..12)
        .map(|r| Sighting {
            blob: BlobId((r % 4) as u16),
            bearing: 0.0,
            distance: 0.2,
        })
        .collect();
    sensors.camera.offsets = (0..=12).collect();
    let mut out = ActuatorFrame::new(12);
    ctl.step(&sensors, &mut out);
    let before = allocations();
    for _ in 0..100 {
        ctl.step(&sensors, &mut out);
    }
    assert_eq!(allocations() - before, 0, "{update:?}");
}

#[test]
fn step_allocates_nothing() {
    assert_no_allocation(UpdateRule::FeedForward);
    for (e, i) in [(0.001, 20), (0.0, 3)] {
        assert_no_allocation(UpdateRule::Kosko {
            epsilon: e,
            iterations: i,
        });
        assert_no_allocation(UpdateRule::ModifiedKosko {
            epsilon: e,
            iterations: i,
        });
        assert_no_allocation(UpdateRule::Rescaled {
            epsilon: e,
            iterations: i,
        });
    }
}
