//! The HMM knowledge node allocates nothing per step, learning or sharing estimates.

use fcmsim::check::model::Exchange;
use fcmsim::knowledge::KnowledgeInputs;
use fcmsim::knowledge::message;

use crate::counting::allocations;
use crate::knowledge_support::{learning_spec, msg, one_to_one, rng, sight, swarm};

#[test]
fn step_allocates_nothing() {
    for (spec, exchange) in [
        (learning_spec(16), Exchange::Learned),
        (one_to_one(), Exchange::Estimate),
    ] {
        let mut k = swarm(&spec, exchange, true, 4);
        let mut r = rng();
        let sightings = [sight(0), sight(1), sight(2)];
        let (learned, _) = message::encode_learned([1, 5, 9]);
        let inbox = [msg(1, learned), msg(2, message::encode_estimate(2, 0.9))];
        let before = allocations();
        for tick in 0..1000usize {
            for robot in 0..4 {
                let n = (tick + robot) % 4;
                let input = KnowledgeInputs {
                    sightings: &sightings[..n.min(3)],
                    inbox: &inbox[..n % 3],
                    on_target: tick % 97 == 3,
                    on_gateway: tick % 50 < 2,
                };
                k.step(robot, &input, &mut r);
            }
        }
        assert_eq!(allocations(), before, "{exchange:?}");
    }
}
