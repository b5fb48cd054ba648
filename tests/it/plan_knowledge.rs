//! The knowledge concept inside a plan: the Room Confidence node drives selection, traces
//! and broadcasts through the evaluator.

use fcmsim::check::model::{ConceptKind, Exchange, StreamDevice};
use fcmsim::compile::KnowledgeBinding;
use fcmsim::compile::builder::{ModelBuilder, four_rooms_prior, quiet_frame, semantic_search};
use fcmsim::compile::{PlanController, compile};
use fcmsim::knowledge::{Hmm, SwarmKnowledge};
use fcmsim::math::Real;
use fcmsim::rng;
use fcmsim::sim::frame::{
    ActuatorFrame, Controller, Payload, Received, RobotId, SensorFrame, Sighting,
};
use fcmsim::sim::world_spec::BlobId;

/// Robot 0 sees blob `blob` (or nothing); robot 1 never sees anything.
fn sees(f: &mut SensorFrame, blob: Option<u16>) {
    f.camera.items.clear();
    if let Some(b) = blob {
        f.camera.items.push(Sighting {
            blob: BlobId(b),
            bearing: 0.0,
            distance: 0.2,
        });
    }
    let n = f.camera.items.len() as u32;
    f.camera.offsets = vec![0, n, n];
}

/// The study's four-room prior as a filter.
fn four_rooms() -> Hmm {
    Hmm::from_spec(
        &four_rooms_prior(),
        4,
        &mut rng::derive(3, &[rng::stream::KNOWLEDGE]),
    )
}

fn controller(model: &fcmsim::check::model::GraphModel) -> PlanController {
    let plan = compile(model).expect("compiles");
    let obs: Vec<Option<u16>> = (0..4).map(Some).collect();
    PlanController::new(
        plan,
        KnowledgeBinding::new(Some(four_rooms()), obs),
        2,
        rng::derive(5, &[rng::stream::CONTROLLER]),
    )
}

#[track_caller]
fn value(ctl: &PlanController, robot: usize, name: &str) -> Real {
    let node = ctl.plan().find(name).expect("node exists");
    ctl.state().value(robot, node)
}

#[track_caller]
fn assert_room(
    ctl: &PlanController,
    out: &ActuatorFrame,
    robot: usize,
    state: u16,
    behaviour: &str,
) {
    assert_eq!(out.estimate[robot], state, "estimated state");
    assert!(out.knows[robot], "prior knowledge is held from the start");
    assert_eq!(value(ctl, robot, "room.state"), state as Real);
    assert_eq!(
        value(ctl, robot, "room.in_target"),
        (state == 2) as u8 as Real
    );
    assert_eq!(
        ctl.plan().behaviours[out.behaviour[robot] as usize],
        behaviour,
        "selected behaviour"
    );
}

#[test]
fn room_confidence_selects_detailed_search_in_the_target_room() {
    let model = semantic_search(true);
    let mut ctl = controller(&model);
    let mut f = quiet_frame(2);
    let mut out = ActuatorFrame::new(2);
    sees(&mut f, None);
    ctl.step(&f, &mut out);
    assert_room(&ctl, &out, 0, 0, "go_to_next_room");
    assert_eq!(value(&ctl, 0, "room.confidence"), 1.0);
    // O3 comes into view every other tick: each appearance is one recognition.
    for t in 0..40 {
        sees(&mut f, if t % 2 == 0 { Some(2) } else { None });
        ctl.step(&f, &mut out);
    }
    assert_room(&ctl, &out, 0, 2, "detailed_search");
    assert_room(&ctl, &out, 1, 0, "go_to_next_room");
    // The node's confidence is the knowledge module's belief in the estimate.
    let belief = ctl
        .runtimes::<SwarmKnowledge>()
        .first()
        .expect("one node")
        .belief(0)[2];
    assert!((value(&ctl, 0, "room.confidence") - belief as Real).abs() < 1e-6);
    // Tick 40 is the first tick of the turn phase: random turn (+ avoid, nothing in front).
    assert_eq!(out.left[0], value(&ctl, 0, "turn.spin_left"));
    assert_eq!(out.right[0], value(&ctl, 0, "turn.spin_right"));
    // Robot 1 goes to the next room: walk + avoid.
    assert_eq!((out.left[1], out.right[1]), (0.2, 0.2));
}

#[test]
fn unbound_knowledge_reports_nothing() {
    let plan = compile(&semantic_search(true)).expect("compiles");
    let mut ctl = PlanController::new(plan, KnowledgeBinding::none(), 1, rng::derive(5, &[3]));
    let f = quiet_frame(1);
    let mut out = ActuatorFrame::new(1);
    ctl.step(&f, &mut out);
    assert!(!out.knows[0]);
    assert_eq!(out.estimate[0], u16::MAX);
    assert_eq!(value(&ctl, 0, "room.in_target"), 0.0);
}

#[test]
fn estimate_exchange_broadcasts_through_the_radio() {
    // Add a broadcast actuator as the node's radio, with estimate exchange.
    let mut b = ModelBuilder::extend(semantic_search(true));
    let radio = b.broadcast("radio");
    let messages = b.stream("messages", StreamDevice::Messages);
    let mut model = b.build();
    for c in &mut model.concepts {
        if let ConceptKind::Knowledge(fcmsim::check::model::KnowledgeConcept::Hmm(h)) = &mut c.kind
        {
            h.exchange = Exchange::Estimate;
            h.radio = Some(radio);
            h.messages = Some(messages);
        }
    }
    let mut ctl = controller(&model);
    let mut f = quiet_frame(2);
    let mut out = ActuatorFrame::new(2);
    sees(&mut f, None);
    ctl.step(&f, &mut out);
    let sent: Payload = out.broadcast[0].expect("robot 0 broadcasts its estimate");
    assert!(out.broadcast[1].is_some());
    // Robot 1 hears robot 0's message next tick: the inbox reaches the node.
    f.messages.items = vec![Received {
        sender: RobotId(0),
        range: 0.2,
        bearing: 0.0,
        payload: sent,
    }];
    f.messages.offsets = vec![0, 0, 1];
    ctl.step(&f, &mut out);
    assert_eq!(value(&ctl, 1, "messages"), 1.0);
    assert_eq!(out.estimate[1], 0);
}
