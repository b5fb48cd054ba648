//! Tests of the knowledge module: forward filter, tie rule, learning, messages, sharing.
//!
//! Expected values are computed by hand from the study's tables (section 5); each test says
//! how.

use fcmsim::check::model::{Exchange, GatewayRule};
use fcmsim::knowledge::hmm::{Hmm, estimate};
use fcmsim::knowledge::message::{self, MAX_LEARNED_OBJECTS, Message};
use fcmsim::knowledge::table::Emission;
use fcmsim::knowledge::{KnowledgeConfig, KnowledgeInputs, KnowledgeOutputs, SwarmKnowledge};
use fcmsim::rng::derive;
use fcmsim::sim::frame::{Payload, Received, Sighting};
use nalgebra::DMatrix;
use rand::RngExt;

use crate::support::knowledge::{
    hmm, learning_spec, msg, one_to_one, rng, sight, swarm, swarm_with_gateway,
};

/// One step of `robot` with the given sightings and flags, no messages.
#[track_caller]
fn step(
    k: &mut SwarmKnowledge,
    robot: usize,
    sightings: &[Sighting],
    inbox: &[Received],
    on_target: bool,
    on_gateway: bool,
) -> KnowledgeOutputs {
    let input = KnowledgeInputs {
        sightings,
        inbox,
        on_target,
        on_gateway,
    };
    k.step(robot, &input, &mut rng())
}

#[track_caller]
fn assert_close(actual: &[f64], expected: &[f64], tol: f64) {
    assert_eq!(actual.len(), expected.len(), "{actual:?} vs {expected:?}");
    for (a, e) in actual.iter().zip(expected) {
        assert!((a - e).abs() <= tol, "{actual:?} vs {expected:?}");
    }
}

#[test]
fn forward_update_matches_hand_computation() {
    // From R1 (one-hot), the prediction is A's R1 row: [0.7, 0.15, 0.01, 0.15]. Seeing O2
    // (0.1, 0.7, 0.1, 0.1) gives [0.07, 0.105, 0.001, 0.015], sum 0.191.
    let h = hmm(&one_to_one());
    let mut belief = vec![1.0, 0.0, 0.0, 0.0];
    let mut scratch = vec![0.0; 4];
    h.update(&mut belief, &mut scratch, 1);
    assert_close(
        &belief,
        &[70.0 / 191.0, 105.0 / 191.0, 1.0 / 191.0, 15.0 / 191.0],
        1e-12,
    );
    // A second update from there, seeing O3 (R3's object). Prediction:
    // p(R1) = .7*70 + .15*105 + .01*1 + .15*15 = 67.01 (/191), p(R2) = .15*70 + .7*105
    // + .15*1 + .01*15 = 84.3, p(R3) = .01*70 + .15*105 + .7*1 + .15*15 = 19.4,
    // p(R4) = .15*70 + .01*105 + .15*1 + .7*15 = 22.2; times (0.1, 0.1, 0.7, 0.1):
    // 6.701, 8.43, 13.58, 2.22, sum 30.931.
    h.update(&mut belief, &mut scratch, 2);
    let s = 30.931;
    assert_close(&belief, &[6.701 / s, 8.43 / s, 13.58 / s, 2.22 / s], 1e-12);
}

#[test]
fn hundred_thousand_updates_stay_normalised() {
    // Tiny emission entries would underflow an unnormalised filter within a few hundred
    // updates; the normalised one stays a distribution.
    let mut spec = one_to_one();
    spec.emission = Emission::Table(DMatrix::from_fn(
        4,
        4,
        |r, c| if r == c { 1e-3 } else { 1e-300 },
    ));
    let h = hmm(&spec);
    let mut belief = h.initial().to_vec();
    let mut scratch = vec![0.0; 4];
    let mut r = rng();
    for _ in 0..100_000 {
        let o = r.random_range(0..4);
        h.update(&mut belief, &mut scratch, o);
        let sum: f64 = belief.iter().sum();
        assert!(
            belief
                .iter()
                .all(|b| b.is_finite() && (0.0..=1.0).contains(b))
        );
        assert!((sum - 1.0).abs() < 1e-9, "sum {sum}");
    }
}

#[test]
fn impossible_observation_falls_back_to_the_prediction() {
    // An object no state can emit (all-zero column): the update is the prediction step.
    let mut spec = one_to_one();
    spec.emission = Emission::Table(DMatrix::from_fn(4, 5, |r, c| {
        if c == 4 {
            0.0
        } else if r == c {
            0.7
        } else {
            0.1
        }
    }));
    let h = Hmm::from_spec(&spec, 5, &mut rng());
    let mut belief = vec![1.0, 0.0, 0.0, 0.0];
    let mut scratch = vec![0.0; 4];
    h.update(&mut belief, &mut scratch, 4);
    assert_close(
        &belief,
        &[0.7 / 1.01, 0.15 / 1.01, 0.01 / 1.01, 0.15 / 1.01],
        1e-12,
    );
}

#[test]
fn columns_beyond_the_table_are_neutral() {
    let h = Hmm::from_spec(&one_to_one(), 6, &mut rng());
    assert_eq!(h.observations(), 6);
    assert_eq!(
        (0..4).map(|s| h.emission(s, 5)).collect::<Vec<_>>(),
        [1.0; 4]
    );
    assert_eq!(h.emission(2, 2), 0.7);
}

#[test]
fn tie_keeps_the_previous_estimate() {
    let mut r = rng();
    assert_eq!(estimate(&[0.5, 0.5, 0.0, 0.0], 1, &mut r), (1, 0.5));
    assert_eq!(estimate(&[0.25; 4], 3, &mut r), (3, 0.25));
    // A single maximum wins over the previous estimate.
    assert_eq!(estimate(&[0.1, 0.2, 0.6, 0.1], 1, &mut r), (2, 0.6));
}

#[test]
fn tie_without_the_previous_picks_at_random_among_the_maxima() {
    let belief = [0.0, 0.5, 0.5, 0.0];
    // With a fixed seed the pick is the generator's `random_range(0..2)` over [R2, R3].
    let mut a = derive(9, &[1]);
    let mut b = derive(9, &[1]);
    let expected = [1, 2][b.random_range(0..2usize)];
    assert_eq!(estimate(&belief, 0, &mut a), (expected, 0.5));
    // Over seeds both maxima occur and nothing else does.
    let mut picked = [0usize; 4];
    for seed in 0..200 {
        picked[estimate(&belief, 0, &mut derive(seed, &[1])).0] += 1;
    }
    assert_eq!((picked[0], picked[3]), (0, 0));
    assert!(picked[1] > 50 && picked[2] > 50, "{picked:?}");
}

#[test]
fn adjacent_room_object_moves_the_estimate() {
    // Belief certain of room j, object of an adjacent room i: B*pred = 0.105 for i versus
    // 0.07 for j, so the estimate becomes i (for every room and both neighbours).
    for j in 0..4 {
        for i in [(j + 1) % 4, (j + 3) % 4] {
            let mut k = swarm(&one_to_one(), Exchange::None, false, 1);
            let mut start = [0.0; 4];
            start[j] = 1.0;
            k.set_belief(0, &start);
            let out = step(&mut k, 0, &[sight(i as u16)], &[], false, false);
            assert_eq!(out.state as usize, i, "room {j}, object {i}");
            assert!((f64::from(out.confidence) - 0.105 / 0.191).abs() < 1e-6);
        }
    }
}

#[test]
fn diagonal_room_object_does_not_move_the_estimate_in_one_update() {
    // From R1, O3 gives 0.7*0.1 = 0.07 for R1 versus 0.01*0.7 = 0.007 for R3.
    let mut k = swarm(&one_to_one(), Exchange::None, false, 1);
    let out = step(&mut k, 0, &[sight(2)], &[], false, false);
    assert_eq!(out.state, 0);
    assert!(!out.in_target);
    assert!(out.knows, "prior knowledge is knowledge");
    assert!((f64::from(out.confidence) - 0.07 / 0.107).abs() < 1e-6);
}

#[test]
fn an_object_counts_once_when_it_comes_into_view() {
    let mut k = swarm(&one_to_one(), Exchange::None, false, 1);
    step(&mut k, 0, &[sight(1)], &[], false, false);
    let once = k.belief(0).to_vec();
    // Still in view, twice in the list: no update.
    step(&mut k, 0, &[sight(1), sight(1)], &[], false, false);
    assert_eq!(k.belief(0), &once[..]);
    // Out of view, then back: a second recognition.
    step(&mut k, 0, &[], &[], false, false);
    assert_eq!(k.belief(0), &once[..]);
    step(&mut k, 0, &[sight(1)], &[], false, false);
    assert_ne!(k.belief(0), &once[..]);
}

#[test]
fn without_a_model_nothing_is_known() {
    let mut k = SwarmKnowledge::new(
        KnowledgeConfig {
            learn: true,
            exchange: Exchange::Learned,
            gateway: None,
        },
        None,
        vec![Some(0), Some(1)],
        2,
    );
    let out = step(&mut k, 1, &[sight(0)], &[], true, false);
    assert_eq!(out, KnowledgeOutputs::NONE);
    assert_eq!(
        (out.in_target, out.knows, out.confidence),
        (false, false, 0.0)
    );
    // An unknown robot index does not panic either.
    assert_eq!(
        step(&mut k, 7, &[], &[], false, false),
        KnowledgeOutputs::NONE
    );
}

#[test]
fn uniform_emission_is_drawn_from_the_generator() {
    let mut spec = one_to_one();
    spec.emission = Emission::Uniform { lo: 0.0, hi: 1.0 };
    let a = Hmm::from_spec(&spec, 4, &mut derive(5, &[4]));
    let b = Hmm::from_spec(&spec, 4, &mut derive(5, &[4]));
    let c = Hmm::from_spec(&spec, 4, &mut derive(6, &[4]));
    assert_eq!(a, b);
    assert_ne!(a, c);
    // Row-major draws: entry (s, o) is the (4s + o)-th number of the stream.
    let mut r = derive(5, &[4]);
    for s in 0..4 {
        for o in 0..4 {
            let x: f64 = r.random_range(0.0..1.0);
            assert_eq!(a.emission(s, o), x);
        }
    }
}

#[test]
fn learning_labels_target_room_objects_until_a_gateway() {
    let mut k = swarm(&learning_spec(4), Exchange::None, true, 1);
    let out = step(&mut k, 0, &[sight(0)], &[], false, false);
    assert!(!out.knows && !out.in_target && out.broadcast.is_none());
    assert_eq!(k.emission(0, 0, 0), 0.1);

    // Finds the target with O1 (recognised last tick) still in view: O1 is labelled, so the
    // robot knows, and it is certain of the target state.
    let out = step(&mut k, 0, &[sight(0)], &[], true, false);
    assert!(out.knows && out.in_target);
    assert!(k.labelling(0));
    assert_eq!(k.learned(0).collect::<Vec<_>>(), [0]);
    assert_eq!(k.emission(0, 0, 0), 0.7);
    assert_eq!(k.emission(0, 1, 0), 0.1, "B(NonTarget, .) stays 0.1");
    assert_close(k.belief(0), &[1.0, 0.0], 0.0);

    // Recognises O2 in the room: labelled, then filtered with the learned entry:
    // prediction [0.7, 0.3] times [0.7, 0.1] = [0.49, 0.03] -> 49/52.
    let out = step(&mut k, 0, &[sight(0), sight(1)], &[], false, false);
    assert_eq!(k.learned(0).collect::<Vec<_>>(), [0, 1]);
    assert_close(k.belief(0), &[49.0 / 52.0, 3.0 / 52.0], 1e-12);
    assert!(out.in_target);

    // Crosses a gateway: labelling ends; O3 seen afterwards keeps 0.1.
    step(&mut k, 0, &[], &[], false, true);
    assert!(!k.labelling(0));
    step(&mut k, 0, &[sight(2)], &[], false, false);
    assert_eq!(k.emission(0, 0, 2), 0.1);
    assert_eq!(k.learned(0).collect::<Vec<_>>(), [0, 1]);
    // Finding the target again does not restart labelling ("first on_target").
    step(&mut k, 0, &[sight(3)], &[], true, false);
    assert!(!k.labelling(0));
    assert_eq!(k.emission(0, 0, 3), 0.1);
}

#[test]
fn learning_time_starts_with_the_first_learned_object_not_the_find() {
    // Thesis 5.2.2.1: the first finder "may escape from the Target Room before recognizing an
    // object", so finding the target alone is not knowing.
    let mut k = swarm(&learning_spec(4), Exchange::Learned, true, 1);
    let out = step(&mut k, 0, &[], &[], true, false);
    assert!(!out.knows, "nothing learned yet");
    assert!(out.in_target, "labelling runs detailed search");
    assert!(out.broadcast.is_none());
    let out = step(&mut k, 0, &[sight(2)], &[], false, false);
    assert!(out.knows && out.in_target);
    assert_eq!(k.learned(0).collect::<Vec<_>>(), [2]);
    assert!(out.broadcast.is_some());

    // A finder that leaves through a gateway before seeing any object never knows.
    let mut k = swarm(&learning_spec(4), Exchange::Learned, true, 1);
    step(&mut k, 0, &[], &[], true, false);
    let out = step(&mut k, 0, &[], &[], false, true);
    assert!(!out.knows && !out.in_target);
    let out = step(&mut k, 0, &[sight(2)], &[], false, false);
    assert!(!out.knows && !out.in_target && k.learned(0).next().is_none());
}

/// Issue 15, trap 2: with `A = [[0.7, 0.3], [0.3, 0.7]]` and `B = 0.1` in both states for
/// every unlearned object, `P(Target)` never falls below 0.5 once above it, so a learner that
/// believed "Target" in the wrong room kept detailed search there to the trial's end.
#[test]
fn learner_belief_in_the_wrong_room_ends_on_the_next_gateway() {
    let mut k = swarm(&learning_spec(4), Exchange::Learned, false, 1);
    // Receives O1 and O2 as target-room objects, then sees O1: believes Target.
    let (payload, _) = message::encode_learned([0, 1]);
    step(&mut k, 0, &[], &[msg(3, payload)], false, false);
    let out = step(&mut k, 0, &[sight(0)], &[], false, false);
    assert!(out.knows && out.in_target);
    // Unlearned objects (this room's, in truth) cannot move the belief below 0.5.
    for o in [2u16, 3, 2, 3, 2, 3] {
        step(&mut k, 0, &[], &[], false, false);
        let out = step(&mut k, 0, &[sight(o)], &[], false, false);
        assert!(out.in_target, "the trap the reset breaks");
    }
    // The next gateway ends the belief: no estimate, go-to-next-room.
    let out = step(&mut k, 0, &[], &[], false, true);
    assert!(!out.in_target);
    assert_eq!(out.state, u16::MAX);
    assert_close(k.belief(0), &[0.5, 0.5], 0.0);
    // Unlearned objects leave it without an estimate; a learned one brings Target back.
    let out = step(&mut k, 0, &[sight(2)], &[], false, false);
    assert!(!out.in_target && out.state == u16::MAX);
    let out = step(&mut k, 0, &[sight(1)], &[], false, false);
    assert!(out.in_target);
}

#[test]
fn learned_message_round_trip() {
    let (p, dropped) =
        message::encode_learned([9, 0, 3, 3, MAX_LEARNED_OBJECTS - 1, MAX_LEARNED_OBJECTS]);
    assert_eq!(dropped, 1);
    assert_eq!(p.len as usize, 16);
    assert_eq!(p.as_slice()[..3], [b'L', 0b0000_1001, 0b0000_0010]);
    let Some(Message::Learned(set)) = message::decode(&p) else {
        panic!("not decoded: {p:?}");
    };
    assert_eq!(
        set.iter().collect::<Vec<_>>(),
        [0, 3, 9, MAX_LEARNED_OBJECTS - 1]
    );
    // The study's 16 objects fit in three bytes.
    let (p, _) = message::encode_learned([0, 15]);
    assert_eq!(p.as_slice(), [b'L', 1, 0x80]);
}

#[test]
fn estimate_message_round_trip_and_rejects() {
    let p = message::encode_estimate(2, 0.75);
    assert_eq!(p.len, 7);
    assert_eq!(
        message::decode(&p),
        Some(Message::Estimate {
            state: 2,
            confidence: 0.75
        })
    );
    let nan = message::encode_estimate(1, f32::NAN);
    assert_eq!(message::decode(&nan), None);
    assert_eq!(message::decode(&Payload::EMPTY), None);
    assert_eq!(message::decode(&Payload::from_slice(b"X12").unwrap()), None);
    assert_eq!(message::decode(&Payload::from_slice(b"E12").unwrap()), None);
}

#[test]
fn receiver_takes_the_learned_entries_and_relays_them() {
    let mut k = swarm(&learning_spec(4), Exchange::Learned, true, 3);
    // Robot 0 finds the target with O1 in view, then recognises O3.
    let out = step(&mut k, 0, &[sight(0)], &[], true, false);
    assert!(out.broadcast.is_some());
    let out = step(&mut k, 0, &[sight(0), sight(2)], &[], false, false);
    let sent = out.broadcast.expect("a robot that knows broadcasts");
    assert_eq!(sent.as_slice(), [b'L', 0b101]);

    // Robot 1 hears it: same entries, knows, relays.
    let before = step(&mut k, 1, &[], &[], false, false);
    assert!(!before.knows && before.broadcast.is_none());
    let out = step(&mut k, 1, &[], &[msg(0, sent)], false, false);
    assert!(out.knows);
    assert_eq!(k.learned(1).collect::<Vec<_>>(), [0, 2]);
    assert_eq!((k.emission(1, 0, 0), k.emission(1, 0, 1)), (0.7, 0.1));
    let relayed = out.broadcast.expect("a receiver relays");
    assert_eq!(relayed, sent);
    // A robot that learned from a message uses it: O3 comes into view, prediction from
    // NonTarget-ish belief. Robot 1's belief after 2 steps without recognitions is still
    // [0, 1]; O3: prediction [0.3, 0.7] times [0.7, 0.1] = [0.21, 0.07] -> Target, 0.75.
    let out = step(&mut k, 1, &[sight(2)], &[], false, false);
    assert!(out.in_target);
    assert!((out.confidence - 0.75).abs() < 1e-6);

    // Robot 2 relays robot 1's message and merges a second one.
    let (other, _) = message::encode_learned([3]);
    let out = step(
        &mut k,
        2,
        &[],
        &[msg(1, relayed), msg(0, other)],
        false,
        false,
    );
    assert_eq!(k.learned(2).collect::<Vec<_>>(), [0, 2, 3]);
    assert_eq!(out.broadcast.unwrap().as_slice(), [b'L', 0b1101]);
}

#[test]
fn empty_or_foreign_messages_do_not_teach() {
    let mut k = swarm(&learning_spec(4), Exchange::Learned, true, 1);
    let (empty, _) = message::encode_learned([]);
    let est = message::encode_estimate(0, 0.9);
    let out = step(&mut k, 0, &[], &[msg(1, empty), msg(2, est)], false, false);
    assert!(!out.knows);
    assert_eq!(k.learned(0).count(), 0);
}

#[test]
fn estimate_sharing_adopts_the_most_confident() {
    let mut k = swarm(&one_to_one(), Exchange::Estimate, false, 2);
    k.set_belief(0, &[0.1, 0.1, 0.7, 0.1]);
    let out = step(&mut k, 0, &[], &[], false, false);
    let sent = out.broadcast.expect("every robot broadcasts its estimate");
    assert_eq!(
        message::decode(&sent),
        Some(Message::Estimate {
            state: 2,
            confidence: 0.7
        })
    );

    // Robot 1 is less confident (0.4 on R1): adopts R3 at 0.7, the rest 0.1 each.
    k.set_belief(1, &[0.4, 0.3, 0.2, 0.1]);
    let out = step(&mut k, 1, &[], &[msg(0, sent)], false, false);
    assert_eq!(out.state, 2);
    assert!(out.in_target);
    assert_close(k.belief(1), &[0.1, 0.1, 0.7, 0.1], 1e-6);

    // With several messages the highest wins; a lower one than the robot's own is ignored.
    k.set_belief(1, &[0.5, 0.2, 0.2, 0.1]);
    let inbox = [
        msg(0, message::encode_estimate(1, 0.6)),
        msg(2, message::encode_estimate(3, 0.8)),
        msg(3, message::encode_estimate(2, 0.7)),
    ];
    let out = step(&mut k, 1, &[], &inbox, false, false);
    assert_eq!(out.state, 3);
    assert_close(k.belief(1), &[0.2 / 3.0, 0.2 / 3.0, 0.2 / 3.0, 0.8], 1e-6);
    k.set_belief(1, &[0.9, 0.05, 0.03, 0.02]);
    let out = step(&mut k, 1, &[], &inbox, false, false);
    assert_eq!(out.state, 0);
    assert_close(k.belief(1), &[0.9, 0.05, 0.03, 0.02], 1e-12);
}

#[test]
fn estimate_sharing_lowers_the_confidence_on_a_gateway_and_keeps_the_estimate() {
    // The default with `share = estimate` is `gateway = lower` (docs/fidelity.md section 4).
    let mut k = swarm(&one_to_one(), Exchange::Estimate, false, 2);
    assert_eq!(k.gateway(), GatewayRule::Lower);
    k.set_belief(0, &[0.1, 0.1, 0.7, 0.1]);
    assert_eq!(step(&mut k, 0, &[], &[], false, false).state, 2); // estimate R3, 0.7
    let out = step(&mut k, 0, &[], &[], false, true);
    // "the confidence of being in each room is set to an equal and low value" (6.1.1); the
    // estimated room follows the tie rule: "outputs its last estimated state" (4.2.1).
    assert_close(k.belief(0), &[0.25; 4], 0.0);
    assert_eq!((out.state, out.confidence), (2, 0.25));
    assert!(out.in_target, "the robot keeps its behaviour");
    let sent = out
        .broadcast
        .expect("it still sends its estimate, at the low confidence");
    assert_eq!(
        message::decode(&sent),
        Some(Message::Estimate {
            state: 2,
            confidence: 0.25
        })
    );
    // Its low confidence no longer competes: a neighbour sure of R2 is not moved by it ...
    k.set_belief(1, &[0.1, 0.7, 0.1, 0.1]);
    let other = step(&mut k, 1, &[], &[msg(0, sent)], false, false);
    assert_eq!(other.state, 1);
    assert_close(k.belief(1), &[0.1, 0.7, 0.1, 0.1], 1e-12);
    // ... and replaces its estimate.
    let heard = other.broadcast.expect("the neighbour sends its estimate");
    let out = step(&mut k, 0, &[], &[msg(1, heard)], false, true);
    assert_eq!(out.state, 1);
    assert!(!out.in_target);
    // Still on the gateway nothing resets again; a recognition sticks.
    let out = step(&mut k, 0, &[sight(3)], &[], false, true);
    assert_eq!(out.state, 3);
    // A robot that never held an estimate (a uniform initial belief) holds none after the
    // reset either.
    let mut spec = one_to_one();
    spec.initial = vec![0.25; 4];
    let mut fresh = swarm(&spec, Exchange::Estimate, false, 1);
    let out = step(&mut fresh, 0, &[], &[], false, true);
    assert_eq!(out.state, u16::MAX);
    assert!(out.broadcast.is_none());
}

#[test]
fn estimate_sharing_with_gateway_end_clears_the_estimate() {
    let mut k = swarm_with_gateway(
        &one_to_one(),
        Exchange::Estimate,
        false,
        Some(GatewayRule::End),
        1,
    );
    step(&mut k, 0, &[sight(1)], &[], false, false); // estimate R2
    let out = step(&mut k, 0, &[], &[], false, true);
    assert_close(k.belief(0), &[0.25; 4], 0.0);
    // The robot holds no estimate until evidence separates the rooms, so it neither claims
    // the room it left nor shouts a room to its neighbours.
    assert_eq!(out.state, u16::MAX, "no estimate after the reset");
    assert!(!out.in_target && out.broadcast.is_none());
    assert_eq!(out.confidence, 0.25);
    // Only the rising edge resets: still on the gateway, a recognition sticks.
    step(&mut k, 0, &[sight(3)], &[], false, true);
    assert!(k.belief(0)[3] > 0.25);
    step(&mut k, 0, &[], &[], false, true);
    assert!(k.belief(0)[3] > 0.25);
    // A robot without estimate sharing does not reset.
    let mut k = swarm(&one_to_one(), Exchange::None, false, 1);
    assert_eq!(k.gateway(), GatewayRule::Keep);
    step(&mut k, 0, &[], &[], false, true);
    assert_close(k.belief(0), &[1.0, 0.0, 0.0, 0.0], 0.0);
    // Unless it is told to (`hmm(prior, gateway = lower)`): the belief drops, the estimate
    // stays.
    let mut k = swarm_with_gateway(
        &one_to_one(),
        Exchange::None,
        false,
        Some(GatewayRule::Lower),
        1,
    );
    let out = step(&mut k, 0, &[], &[], false, true);
    assert_close(k.belief(0), &[0.25; 4], 0.0);
    assert_eq!((out.state, out.broadcast), (0, None));
    // And a sharer told to keep its belief keeps it.
    let mut k = swarm_with_gateway(
        &one_to_one(),
        Exchange::Estimate,
        false,
        Some(GatewayRule::Keep),
        1,
    );
    let out = step(&mut k, 0, &[], &[], false, true);
    assert_close(k.belief(0), &[1.0, 0.0, 0.0, 0.0], 0.0);
    assert_eq!((out.state, out.confidence), (0, 1.0));
}

#[test]
fn a_learning_model_always_ends_its_belief_at_a_gateway() {
    // Whatever the configuration says: a uniform two-state belief would keep Target.
    for gateway in [None, Some(GatewayRule::Lower), Some(GatewayRule::Keep)] {
        let mut k = swarm_with_gateway(&learning_spec(4), Exchange::Learned, true, gateway, 1);
        assert_eq!(k.gateway(), GatewayRule::End);
        let out = step(&mut k, 0, &[sight(0)], &[], true, false);
        assert!(out.in_target);
        let out = step(&mut k, 0, &[], &[], false, true);
        assert!(!out.in_target && !k.labelling(0));
        assert_eq!(out.state, u16::MAX);
    }
}

/// `hmm(..., gateway = ...)` as the checker reads it: the rule reaches the plan, a learning
/// node refuses any rule but `end`, and a rule that resets needs an `on_gateway` input.
#[test]
fn the_gateway_rule_is_checked_and_compiled() {
    use fcmsim::check::model::ConceptKind;
    use std::path::{Path, PathBuf};
    let graph = |node: &str| {
        format!(
            "graph g {{\n    sensor cam = camera\n    sensor inbox = messages\n    sensor crossing = on_gateway\n    sensor found = on_target\n    actuator radio = broadcast\n    actuator left_wheel = wheel(left)\n    {node}\n    room.in_target -> left_wheel : 0.1 m/s\n}}\n"
        )
    };
    let check = |node: &str| {
        let text = graph(node);
        let mut loader = |_: &Path| Ok(text.clone());
        fcmsim::check::check(&[PathBuf::from("g.fcm")], &mut loader)
    };
    let rule = |node: &str| {
        let c = check(node);
        let model = c.graph("g", &Default::default()).unwrap_or_else(|d| {
            panic!(
                "{node}: {:?}",
                d.iter().map(|d| &d.message).collect::<Vec<_>>()
            )
        });
        model
            .concepts
            .iter()
            .find_map(|k| match &k.kind {
                ConceptKind::Knowledge(fcmsim::check::model::KnowledgeConcept::Hmm(h)) => {
                    Some((h.exchange, h.gateway))
                }
                _ => None,
            })
            .expect("a knowledge concept")
    };
    assert_eq!(
        rule("knowledge room = hmm(prior, share = estimate) <- cam, inbox, crossing -> radio"),
        (Exchange::Estimate, None)
    );
    assert_eq!(
        rule(
            "knowledge room = hmm(prior, share = estimate, gateway = end) <- cam, inbox, crossing -> radio"
        ),
        (Exchange::Estimate, Some(GatewayRule::End))
    );
    assert_eq!(
        rule("knowledge room = hmm(prior, gateway = lower) <- cam, crossing"),
        (Exchange::None, Some(GatewayRule::Lower))
    );
    assert_eq!(
        rule("knowledge room = hmm(prior, gateway = keep) <- cam"),
        (Exchange::None, Some(GatewayRule::Keep))
    );
    let plan = fcmsim::compile::compile(
        &check("knowledge room = hmm(prior, gateway = lower) <- cam, crossing")
            .graph("g", &Default::default())
            .unwrap(),
    )
    .unwrap();
    let (_, slot) = plan.knowledge().next().expect("a knowledge slot");
    assert_eq!(slot.gateway, Some(GatewayRule::Lower));

    let messages = |node: &str| -> Vec<String> {
        let c = check(node);
        let mut m: Vec<String> = c.diagnostics.iter().map(|d| d.message.clone()).collect();
        if let Err(d) = c.graph("g", &Default::default()) {
            m.extend(d.iter().map(|d| d.message.clone()));
        }
        m
    };
    for written in ["lower", "keep"] {
        let m = messages(&format!(
            "knowledge room = hmm(learning, gateway = {written}) <- cam, inbox, found, crossing -> radio"
        ));
        let want = format!("a learning node cannot take `gateway = {written}`");
        assert!(m.iter().any(|m| m == &want), "{m:?}");
    }
    assert!(
        messages(
            "knowledge room = hmm(learning, gateway = end) <- cam, inbox, found, crossing -> radio"
        )
        .is_empty()
    );
    let m = messages("knowledge room = hmm(prior, gateway = lower) <- cam");
    assert!(
        m.iter().any(|m| m.contains("needs inputs on_gateway")),
        "{m:?}"
    );
    let m = messages("knowledge room = hmm(prior, gateway = sideways) <- cam, crossing");
    assert!(m.iter().any(|m| m.contains("sideways")), "{m:?}");
}
