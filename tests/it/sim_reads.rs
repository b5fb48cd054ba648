//! The simulator's lazy sensor parts ([`fcmsim::sim::Reads`]): a trial started for its results
//! (`Prepared::start_for_results`, as `fcmsim run` and `fcmsim bench` start them) skips the
//! odometry and bearings the plan never reads, and is still bit for bit the trial that
//! computes everything.

use fcmsim::diag::{FileId, Span};
use fcmsim::experiment::schema::{Condition, KnowledgeChoice, Stop};
use fcmsim::experiment::trial::{Prepared, prepare};
use fcmsim::sim::Reads;

fn prepared(
    graph: &str,
    (world, layout): (&str, &str),
    files: &[&str],
    knowledge: KnowledgeChoice,
    robots: u32,
) -> Prepared {
    let checked = crate::support::checked(files);
    let span = Span::new(FileId(0), 0, 0);
    let condition = Condition {
        name: "reads".into(),
        graph: graph.into(),
        world: world.into(),
        layout: Some(layout.into()),
        knowledge,
        robots,
        start: None,
        stop: Stop::AllFound,
        max_ticks: 4000,
        overrides: [("sim.proximity_noise".to_string(), "0.05".to_string())].into(),
        span,
    };
    prepare(&checked, &condition, span).unwrap_or_else(|_| panic!("the condition prepares"))
}

/// Runs a trial with everything computed and one started for its results, side by side, and
/// compares every pose, metric and controller output of every tick.
fn same_trial(p: &Prepared, seed: u64, ticks: u64) -> u64 {
    let (mut full, mut cf) = p.start(seed).expect("placement");
    let (mut lazy, mut cl) = p.start_for_results(seed).expect("placement");
    assert_eq!(full.reads(), Reads::ALL);
    let mut messages = 0;
    while full.tick() < ticks {
        full.step(&mut cf);
        lazy.step(&mut cl);
        let t = full.tick();
        assert_eq!(full.positions(), lazy.positions(), "tick {t}: positions");
        assert_eq!(full.directions(), lazy.directions(), "tick {t}: headings");
        let (a, b) = (full.actuators(), lazy.actuators());
        assert_eq!(a.left, b.left, "tick {t}: wheels");
        assert_eq!(a.broadcast, b.broadcast, "tick {t}: messages");
        assert_eq!(a.estimate, b.estimate, "tick {t}: estimates");
        assert_eq!(full.sensors().proximity, lazy.sensors().proximity);
        messages += full.sensors().messages.items.len() as u64;
    }
    assert_eq!(full.metrics(), lazy.metrics(), "metrics");
    messages
}

#[test]
fn learning_swarm_results_do_not_depend_on_unread_parts() {
    let p = prepared(
        "learning_search",
        ("four_rooms", "one_to_one"),
        &[
            "graphs/learning_search.fcm",
            "worlds/four_rooms.world",
            "worlds/learning.world",
        ],
        KnowledgeChoice::Learned("learned".into()),
        40,
    );
    assert_eq!(
        p.reads(),
        Reads {
            odometry: false,
            bearings: false
        },
        "no landmark node: neither odometry nor bearings is read"
    );
    // Long enough for a robot to find the target, learn and relay.
    let messages = same_trial(&p, 3, 12000);
    assert!(messages > 0, "the robots relayed: the radio was exercised");
}

#[test]
fn prior_search_results_do_not_depend_on_unread_parts() {
    let p = prepared(
        "semantic_search",
        ("four_rooms", "one_to_one"),
        &["graphs/semantic_search.fcm", "worlds/four_rooms.world"],
        KnowledgeChoice::Prior("one_to_one".into()),
        10,
    );
    same_trial(&p, 5, 3000);
}

#[test]
fn landmark_plans_read_odometry_and_bearings() {
    let p = prepared(
        "landmarks",
        ("open", "centre_4"),
        &["graphs/landmarks.fcm", "worlds/landmarks.world"],
        KnowledgeChoice::None,
        5,
    );
    assert_eq!(p.reads(), Reads::ALL);
    let (sim, _) = p.start_for_results(1).expect("placement");
    assert_eq!(sim.reads(), Reads::ALL);
}
