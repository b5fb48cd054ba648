//! The semantic landmark labelling method: odometry-frame landmark memory in the simulator,
//! labelling, hop-counted relays, the target override, abandoning, the heading rule, and the
//! controller through checker, compiler and simulator.

use std::path::{Path, PathBuf};

use fcmsim::check::model::{ConceptKind, Dominate, Review};
use fcmsim::check::{self, Overrides};
use fcmsim::compile::{KnowledgeBinding, PlanController, compile};
use fcmsim::knowledge::landmarks::{
    LandmarkConfig, LandmarkInputs, LandmarkOutputs, MAX_SHARED_LANDMARKS, Mark, Meeting,
    MeetingKind, SwarmLandmarks, decode, encode, landmark_of_blob, wrap,
};
use fcmsim::math::{Real, Vec2};
use fcmsim::rng::{self, Rng};
use fcmsim::sim::controllers::Scripted;
use fcmsim::sim::frame::{MAX_PAYLOAD, Odometry, Payload, Received, RobotId, Sighting};
use fcmsim::sim::testing::Scene;
use fcmsim::sim::world_spec::BlobId;
use fcmsim::sim::{Sim, SimParams, StopRule};
use rand::RngExt;

use crate::support::kinematics::arc;

const HOPS: u8 = 5;

fn config() -> LandmarkConfig {
    LandmarkConfig {
        threshold: 2.0,
        belief: 2.0,
        dominate: Dominate::Near,
        review: Review::Each,
        record: true,
        hops: HOPS,
        near_step: 2.0,
        far_step: 8.0,
        unclear_step: 4.0,
        share: true,
    }
}

/// Blob `i` is landmark `i`.
fn swarm(config: LandmarkConfig, robots: usize, landmarks: u16) -> SwarmLandmarks {
    SwarmLandmarks::new(config, (0..landmarks).map(Some).collect(), robots)
}

fn pose(x: Real, y: Real, heading: Real) -> Odometry {
    Odometry { x, y, heading }
}

fn sighting(blob: u16, bearing: Real, distance: Real) -> Sighting {
    Sighting {
        blob: BlobId(blob),
        bearing,
        distance,
    }
}

fn from(sender: u32, bearing: Real, payload: Payload) -> Received {
    Received {
        sender: RobotId(sender),
        range: 0.3,
        bearing,
        payload,
    }
}

#[derive(Default)]
struct Step<'a> {
    sightings: &'a [Sighting],
    inbox: &'a [Received],
    at: Odometry,
    on_target: bool,
    turn: bool,
}

fn step(m: &mut SwarmLandmarks, r: usize, s: Step<'_>, rng: &mut Rng) -> LandmarkOutputs {
    let inputs = LandmarkInputs {
        sightings: s.sightings,
        inbox: s.inbox,
        odometry: s.at,
        on_target: s.on_target,
        turn: s.turn,
    };
    m.step(r, &inputs, rng)
}

fn rng() -> Rng {
    rng::derive(7, &[rng::stream::CONTROLLER])
}

// ---------------------------------------------------------------------------------------------
// Odometry: the remembered landmark position is the robot's dead reckoning, never the truth.

const START: (Real, Real) = (3.5, 5.0);
const LANDMARK: (Real, Real) = (4.0, 5.2);
const SPEED: Real = 0.1;

/// Drives one robot straight (both wheels at [`SPEED`]) from [`START`], heading +x, for 10 s
/// past a landmark cylinder, feeding the simulator's frames to a landmark node. Returns the
/// remembered position (odometry frame) and the tick of the last sighting.
fn drive_past_landmark(sim: &mut Sim) -> ((Real, Real), u64) {
    let mut marks = swarm(config(), 1, 1);
    let mut c = Scripted::uniform(1, SPEED, SPEED);
    let mut r = rng();
    let mut last = None;
    for k in 0..100u64 {
        sim.step(&mut c);
        let f = sim.sensors();
        let inputs = LandmarkInputs {
            sightings: f.sightings(0),
            inbox: f.inbox(0),
            odometry: f.odometry[0],
            on_target: false,
            turn: false,
        };
        marks.step(0, &inputs, &mut r);
        if !f.sightings(0).is_empty() {
            last = Some(k);
        }
    }
    let last = last.expect("the landmark came into view");
    (marks.remembered(0, 0).expect("remembered"), last)
}

fn landmark_scene() -> Scene {
    Scene::new(10.0, 10.0)
        .cylinder(Vec2::new(LANDMARK.0, LANDMARK.1), 0.05)
        .robot(START.0, START.1, 0.0)
}

#[test]
fn remembered_position_matches_truth_without_odometry_error() {
    // The exact arc: odometry integrates the commanded speeds along it, so with it (and only
    // with it) dead reckoning is exact; ARGoS's model lags a command by a substep (2 mm here).
    let params = SimParams {
        motion: fcmsim::sim::motion::Motion::Arc,
        ..SimParams::default()
    };
    let mut sim = landmark_scene().sim(params);
    let (m, last) = drive_past_landmark(&mut sim);
    // The landmark stays in view until the robot is 0.5 m from it, well past it.
    assert!(last > 50, "last sighting at tick {last}");
    let truth = (LANDMARK.0 - START.0, LANDMARK.1 - START.1);
    let err = ((m.0 - truth.0).powi(2) + (m.1 - truth.1).powi(2)).sqrt();
    // Tolerance: exact odometry and camera, f32 arithmetic over 100 ticks.
    assert!(
        err < 1e-3,
        "remembered {m:?} vs truth {truth:?} (error {err} m)"
    );
}

#[test]
fn remembered_position_drifts_as_the_odometry_factors_predict() {
    let params = SimParams {
        odometry_error: 0.01,
        ..SimParams::default()
    };
    let mut sim = Sim::new(
        landmark_scene().world(),
        params,
        rng::derive(42, &[rng::stream::NOISE]),
    );
    let (kl, kr, kb) = sim.odometry_factors(0);
    assert!((kl, kr, kb) != (1.0, 1.0, 1.0));
    let (m, last) = drive_past_landmark(&mut sim);
    // The frame of tick `last` was sensed after `last` ticks of motion.
    let t = last as f64 * 0.1;
    let b = 0.053;
    let v = SPEED as f64;
    let (tx, ty, tth) = arc(v * kl as f64, v * kr as f64, b * kb as f64, t);
    let (ox, oy, oth) = arc(v, v, b, t);
    // The camera sees the landmark from the true pose; the node places it from the odometry.
    let (lx, ly) = (
        (LANDMARK.0 - START.0) as f64 - tx,
        (LANDMARK.1 - START.1) as f64 - ty,
    );
    let rot = oth - tth;
    let px = ox + rot.cos() * lx - rot.sin() * ly;
    let py = oy + rot.sin() * lx + rot.cos() * ly;
    let err = ((m.0 as f64 - px).powi(2) + (m.1 as f64 - py).powi(2)).sqrt();
    assert!(err < 3e-3, "remembered {m:?} vs predicted ({px}, {py})");
    let truth = ((LANDMARK.0 - START.0) as f64, (LANDMARK.1 - START.1) as f64);
    let drift = ((px - truth.0).powi(2) + (py - truth.1).powi(2)).sqrt();
    assert!(drift > 0.005, "the factors make a visible drift: {drift} m");
}

// ---------------------------------------------------------------------------------------------
// Labelling, relays, override, abandoning.

#[test]
fn first_finder_labels_near_and_far_by_the_threshold() {
    let mut m = swarm(config(), 1, 2);
    let mut r = rng();
    // At the odometry origin, heading +y: landmark 0 1.5 m ahead, landmark 1 2.5 m to the left.
    let seen = [
        sighting(0, 0.0, 1.5),
        sighting(1, std::f32::consts::FRAC_PI_2, 2.5),
    ];
    let out = step(
        &mut m,
        0,
        Step {
            sightings: &seen,
            at: pose(0.0, 0.0, std::f32::consts::FRAC_PI_2),
            ..Step::default()
        },
        &mut r,
    );
    assert!(!out.knows);
    let (x, y) = m.remembered(0, 0).unwrap();
    assert!(x.abs() < 1e-5 && (y - 1.5).abs() < 1e-5, "({x}, {y})");
    let (x, y) = m.remembered(0, 1).unwrap();
    assert!((x + 2.5).abs() < 1e-5 && y.abs() < 1e-5, "({x}, {y})");
    // On the target at the origin, nothing in view: the remembered positions decide.
    let out = step(
        &mut m,
        0,
        Step {
            on_target: true,
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!(m.label(0, 0), Mark::Near);
    assert_eq!(m.label(0, 1), Mark::Far);
    assert!(out.knows);
    assert_eq!((out.mark, out.hop), (Mark::Near, HOPS));
    assert_eq!(out.step, 2.0);
}

/// Robot `r` of `m` steps onto the target (at the odometry origin, nothing in view or heard).
fn arrive(m: &mut SwarmLandmarks, r: usize, rng: &mut Rng) -> LandmarkOutputs {
    step(
        m,
        r,
        Step {
            on_target: true,
            ..Step::default()
        },
        rng,
    )
}

/// Robot 0 of a fresh two-landmark swarm under `review`: it remembers landmark 0 1.5 m ahead
/// of the odometry origin (heading +y) and holds received labels far (landmark 0) and near
/// (landmark 1), then steps onto the target at the origin for the first time.
fn first_find_with_received_labels(review: Review) -> SwarmLandmarks {
    let mut m = swarm(reviewing(review), 1, 2);
    let mut r = rng();
    let heard = [from(
        1,
        0.0,
        encode(Mark::None, false, 0, &[Mark::Far, Mark::Near]),
    )];
    step(
        &mut m,
        0,
        Step {
            sightings: &[sighting(0, 0.0, 1.5)],
            inbox: &heard,
            at: pose(0.0, 0.0, std::f32::consts::FRAC_PI_2),
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!([m.label(0, 0), m.label(0, 1)], [Mark::Far, Mark::Near]);
    arrive(&mut m, 0, &mut r);
    m
}

/// [`config`] with another [`Review`].
fn reviewing(review: Review) -> LandmarkConfig {
    LandmarkConfig { review, ..config() }
}

#[test]
fn each_robot_reviews_its_own_memory_on_its_first_find() {
    // A §4.2, read as each robot (docs/fidelity.md, section 6): the finder's own review updates
    // the received label of the landmark it remembers (far -> near, 1.5 m < 2 m) and keeps the
    // received one of the landmark it does not remember.
    let m = first_find_with_received_labels(Review::Each);
    assert_eq!([m.label(0, 0), m.label(0, 1)], [Mark::Near, Mark::Near]);
    // The former reading: a robot that holds labels (received ones too) never reviews.
    let m = first_find_with_received_labels(Review::First);
    assert_eq!([m.label(0, 0), m.label(0, 1)], [Mark::Far, Mark::Near]);
}

/// Robot 0 under `review` steps onto the target at the origin with nothing remembered, leaves,
/// sees landmark 0 1 m ahead (heading +x), and comes back: its label of landmark 0 after that.
fn empty_first_find_then_a_landmark(review: Review) -> Mark {
    let mut m = swarm(reviewing(review), 1, 1);
    let mut r = rng();
    arrive(&mut m, 0, &mut r);
    assert_eq!(m.label(0, 0), Mark::None);
    step(
        &mut m,
        0,
        Step {
            sightings: &[sighting(0, 0.0, 1.0)],
            at: pose(0.5, 0.0, 0.0),
            ..Step::default()
        },
        &mut r,
    );
    assert!(m.remembered(0, 0).is_some());
    arrive(&mut m, 0, &mut r);
    m.label(0, 0)
}

#[test]
fn each_robot_reviews_once_at_the_first_time_it_finds_the_target() {
    // "at the first time a robot finds the target": a robot that remembered nothing then labels
    // nothing on a later find.
    assert_eq!(empty_first_find_then_a_landmark(Review::Each), Mark::None);
    // The former reading labels on any find while the robot holds no labels (1.5 m: near).
    assert_eq!(empty_first_find_then_a_landmark(Review::First), Mark::Near);
}

#[test]
fn every_finder_labels_under_each_and_only_the_unlabelled_under_first() {
    // Two robots: robot 0 finds the target first and calls with its labels; robot 1 hears it
    // on the way, remembers landmark 0 0.5 m from where it then finds the target, and finds it.
    for (review, want) in [(Review::Each, Mark::Near), (Review::First, Mark::Far)] {
        let mut m = swarm(reviewing(review), 2, 1);
        let mut r = rng();
        // Robot 0 saw landmark 0 3 m from the target: far.
        step(
            &mut m,
            0,
            Step {
                sightings: &[sighting(0, 0.0, 3.0)],
                ..Step::default()
            },
            &mut r,
        );
        let out = arrive(&mut m, 0, &mut r);
        assert_eq!(m.label(0, 0), Mark::Far);
        let heard = [from(
            0,
            0.0,
            out.broadcast.expect("a robot on the target calls"),
        )];
        step(
            &mut m,
            1,
            Step {
                sightings: &[sighting(0, 0.0, 0.5)],
                inbox: &heard,
                ..Step::default()
            },
            &mut r,
        );
        assert_eq!(m.label(1, 0), Mark::Far, "{review:?}: the received label");
        arrive(&mut m, 1, &mut r);
        assert_eq!(m.label(1, 0), want, "{review:?}");
    }
}

/// A description sent by a robot off the target.
fn said(mark: Mark, hop: u8) -> Payload {
    encode(mark, false, hop, &[])
}

/// The call of a robot on the target.
fn call() -> Payload {
    encode(Mark::Near, true, HOPS, &[])
}

/// Robot `r` of `m` takes `mark` with hop-count `hop` from a neighbour (sent at `hop + 1`).
fn hold(m: &mut SwarmLandmarks, r: usize, mark: Mark, hop: u8) {
    step(
        m,
        r,
        Step {
            inbox: &[from(99, 0.0, said(mark, hop + 1))],
            ..Step::default()
        },
        &mut rng(),
    );
    assert_eq!(m.description(r), (mark, hop));
}

fn baseline() -> LandmarkConfig {
    LandmarkConfig {
        record: false,
        ..config()
    }
}

#[test]
fn the_baseline_drops_landmarks_and_keeps_descriptions() {
    // A §5: "all the mechanism except landmark recording and recognition".
    let mut m = swarm(baseline(), 3, 1);
    let mut r = rng();
    let seen = [sighting(0, 0.0, 1.0)];
    step(
        &mut m,
        0,
        Step {
            sightings: &seen,
            ..Step::default()
        },
        &mut r,
    );
    let out = step(
        &mut m,
        0,
        Step {
            on_target: true,
            ..Step::default()
        },
        &mut r,
    );
    // No memory and no labels, but robot 0 describes itself near on the target and says so.
    assert_eq!(m.remembered(0, 0), None);
    assert_eq!(m.label(0, 0), Mark::None);
    assert_eq!(
        (out.mark, out.hop, out.knows, out.step),
        (Mark::Near, HOPS, true, 2.0)
    );
    let sent = out.broadcast.expect("the baseline sends its description");
    assert_eq!(sent.len, 3, "header only: no labels");
    assert!(decode(&sent).unwrap().on_target);
    // Robot 1 hears the call, robot 2 hears robot 1: the relay works as with landmarks.
    let out1 = step(
        &mut m,
        1,
        Step {
            inbox: &[from(0, 0.0, sent)],
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!((out1.mark, out1.hop, out1.step), (Mark::Near, HOPS, 2.0));
    let out2 = step(
        &mut m,
        2,
        Step {
            inbox: &[from(1, 0.0, out1.broadcast.expect("relays"))],
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!((out2.mark, out2.hop), (Mark::Near, HOPS - 1));
    // Received labels and labelled landmarks in view mean nothing to the baseline.
    let labelled = encode(Mark::None, false, 0, &[Mark::Far]);
    let out2 = step(
        &mut m,
        2,
        Step {
            sightings: &seen,
            inbox: &[from(1, 0.0, labelled)],
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!(m.label(2, 0), Mark::None);
    assert_eq!((out2.mark, out2.hop), (Mark::Near, HOPS - 1));
    // The belief rule abandons the description: 2.1 m from where it was got.
    let out2 = step(
        &mut m,
        2,
        Step {
            at: pose(2.1, 0.0, 0.0),
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!((out2.mark, out2.knows, out2.step), (Mark::None, false, 4.0));
    assert_eq!(out2.broadcast, None);
}

#[test]
fn hop_count_drops_by_one_per_relay_over_three_robots() {
    // Robot 0 is on the target; 1 hears 0, 2 hears 1, 3 hears 2.
    let mut m = swarm(config(), 4, 1);
    let mut r = rng();
    let mut out = step(
        &mut m,
        0,
        Step {
            on_target: true,
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!((out.mark, out.hop), (Mark::Near, HOPS));
    let mut hops = vec![out.hop];
    for robot in 1..4 {
        let heard = [from(robot as u32 - 1, 0.0, out.broadcast.expect("sends"))];
        out = step(
            &mut m,
            robot,
            Step {
                inbox: &heard,
                ..Step::default()
            },
            &mut r,
        );
        assert_eq!(out.mark, Mark::Near);
        assert!(out.knows);
        hops.push(out.hop);
    }
    // A §4.3: a direct call from the target gives the highest count; each relay one less.
    assert_eq!(hops, vec![HOPS, HOPS, HOPS - 1, HOPS - 2]);
    // The relayed hop-count travels in the payload.
    let msg = decode(&out.broadcast.unwrap()).unwrap();
    assert_eq!(
        (msg.mark, msg.hop, msg.on_target),
        (Mark::Near, HOPS - 2, false)
    );
}

#[test]
fn descriptions_flow_only_from_higher_to_lower_hop_counts() {
    let mut r = rng();
    let mut m = swarm(config(), 1, 1);
    let at = |x| Step {
        at: pose(x, 0.0, 0.0),
        ..Step::default()
    };
    hold(&mut m, 0, Mark::Near, 3);
    // Equal or lower senders change nothing, not even where the description was got: 1.5 m on,
    // then 0.6 m more, the robot has moved 2.1 m from where it got it and drops it.
    for sent in [3, 2, 0] {
        let out = step(
            &mut m,
            0,
            Step {
                inbox: &[from(1, 0.0, said(Mark::Near, sent))],
                ..at(1.5)
            },
            &mut r,
        );
        assert_eq!((out.mark, out.hop), (Mark::Near, 3), "sent {sent}");
    }
    assert_eq!(step(&mut m, 0, at(2.1), &mut r).mark, Mark::None);
    // A sender one count higher renews it (same count), a higher one raises it.
    hold(&mut m, 0, Mark::Near, 3);
    step(
        &mut m,
        0,
        Step {
            inbox: &[from(1, 0.0, said(Mark::Near, 4))],
            ..at(1.5)
        },
        &mut r,
    );
    assert_eq!(m.description(0), (Mark::Near, 3));
    assert_eq!(
        step(&mut m, 0, at(2.1), &mut r).mark,
        Mark::Near,
        "renewed at 1.5 m"
    );
    step(
        &mut m,
        0,
        Step {
            inbox: &[from(1, 0.0, said(Mark::Near, 9))],
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!(m.description(0), (Mark::Near, 8));
    // A description sent with hop-count 0 reaches no robot without one.
    let mut fresh = swarm(config(), 1, 1);
    let out = step(
        &mut fresh,
        0,
        Step {
            inbox: &[from(1, 0.0, said(Mark::Near, 0))],
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!(out.mark, Mark::None);
}

#[test]
fn a_robot_on_the_target_overrides_and_neglects_everything() {
    for dominate in [Dominate::Near, Dominate::Far] {
        let cfg = LandmarkConfig {
            dominate,
            ..config()
        };
        // A FAR robot at a high count hearing the call (beside a higher FAR message) takes
        // near with the highest count under either dominance, and meets the robot on the target.
        let mut m = swarm(cfg, 3, 1);
        hold(&mut m, 0, Mark::Far, 9);
        step(
            &mut m,
            0,
            Step {
                inbox: &[from(2, 0.0, said(Mark::Far, 12)), from(1, 0.0, call())],
                ..Step::default()
            },
            &mut rng(),
        );
        assert_eq!(m.description(0), (Mark::Near, HOPS), "{dominate:?}");
        assert_eq!(
            m.meetings(),
            [Meeting {
                far: 0,
                near: 1,
                hop: 9,
                kind: MeetingKind::Target
            }]
        );
        // The robot on the target neglects a FAR message and a far landmark in view (both
        // known to it), and the FAR robot's message is a meeting too.
        let mut m = swarm(cfg, 3, 1);
        let labels = encode(Mark::None, false, 0, &[Mark::Far]);
        step(
            &mut m,
            1,
            Step {
                inbox: &[from(9, 0.0, labels)],
                ..Step::default()
            },
            &mut rng(),
        );
        let out = step(
            &mut m,
            1,
            Step {
                sightings: &[sighting(0, 0.0, 0.3)],
                inbox: &[from(0, 0.0, said(Mark::Far, 12))],
                on_target: true,
                ..Step::default()
            },
            &mut rng(),
        );
        assert_eq!((out.mark, out.hop), (Mark::Near, HOPS));
        assert_eq!(
            m.meetings(),
            [Meeting {
                far: 0,
                near: 1,
                hop: 12,
                kind: MeetingKind::Target
            }]
        );
    }
}

#[test]
fn dominance_decides_every_near_far_meeting_at_any_hop_counts() {
    // (receiver's count, sender's count): below, one below, equal, above, far above, and a
    // sender at 0.
    let counts: [(u8, u8); 6] = [(1, 9), (3, 4), (4, 4), (4, 3), (9, 1), (4, 0)];
    for dominate in [Dominate::Near, Dominate::Far] {
        let cfg = LandmarkConfig {
            dominate,
            ..config()
        };
        for (mine, theirs) in counts {
            for (own, other) in [(Mark::Far, Mark::Near), (Mark::Near, Mark::Far)] {
                let mut m = swarm(cfg, 2, 1);
                hold(&mut m, 0, own, mine);
                step(
                    &mut m,
                    0,
                    Step {
                        inbox: &[from(1, 0.0, said(other, theirs))],
                        ..Step::default()
                    },
                    &mut rng(),
                );
                let dominant = match dominate {
                    Dominate::Near => Mark::Near,
                    Dominate::Far => Mark::Far,
                };
                let want = if other == dominant {
                    (other, theirs.saturating_sub(1))
                } else {
                    (own, mine)
                };
                let case = format!("{dominate:?}: {own:?} at {mine} hears {other:?} at {theirs}");
                assert_eq!(m.description(0), want, "{case}");
                // Every such meeting is recorded, with the FAR robot's count.
                let (far, near, hop) = if own == Mark::Far {
                    (0, 1, mine)
                } else {
                    (1, 0, theirs)
                };
                assert_eq!(
                    m.meetings(),
                    [Meeting {
                        far,
                        near,
                        hop,
                        kind: MeetingKind::Robot
                    }],
                    "{case}"
                );
            }
        }
    }
}

#[test]
fn meetings_need_a_near_and_a_far_robot_and_count_per_tick() {
    let mut m = swarm(config(), 3, 1);
    hold(&mut m, 1, Mark::Far, 2);
    let mut r = rng();
    let mut tick = |m: &mut SwarmLandmarks, robot: usize, inbox: &[Received]| {
        step(
            m,
            robot,
            Step {
                inbox,
                ..Step::default()
            },
            &mut r,
        );
        m.meetings().to_vec()
    };
    // No description yet, or the same one: no meeting.
    assert_eq!(tick(&mut m, 0, &[from(2, 0.0, said(Mark::Far, 4))]), []);
    assert_eq!(tick(&mut m, 0, &[from(2, 0.0, said(Mark::Far, 9))]), []);
    assert_eq!(m.description(0), (Mark::Far, 8));
    // While a robot on the target is heard, other robots' descriptions are not considered and
    // make no meeting; the call itself meets robot 0's FAR.
    let heard = tick(
        &mut m,
        0,
        &[from(1, 0.0, said(Mark::Near, 3)), from(2, 0.0, call())],
    );
    assert_eq!(
        heard,
        [Meeting {
            far: 0,
            near: 2,
            hop: 8,
            kind: MeetingKind::Target
        }]
    );
    // Robot 1 after robot 0 is the same tick: robot 0's meeting stays and robot 1's adds on;
    // robot 0 again starts a new tick.
    let before = m.meetings().len();
    tick(&mut m, 1, &[from(0, 0.0, said(Mark::Near, HOPS))]);
    assert_eq!(m.meetings().len(), before + 1, "{:?}", m.meetings());
    assert_eq!(tick(&mut m, 0, &[]), []);
}

#[test]
fn description_is_dropped_after_moving_farther_than_the_belief_threshold() {
    let mut m = swarm(config(), 1, 1);
    let mut r = rng();
    let heard = [from(1, 0.0, encode(Mark::Near, false, 4, &[]))];
    let out = step(
        &mut m,
        0,
        Step {
            inbox: &heard,
            at: pose(1.0, 1.0, 0.0),
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!(out.mark, Mark::Near);
    // 1.9 m from where it was got: kept.
    let out = step(
        &mut m,
        0,
        Step {
            at: pose(2.9, 1.0, 0.0),
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!(out.mark, Mark::Near);
    // 2.1 m: dropped.
    let out = step(
        &mut m,
        0,
        Step {
            at: pose(1.0, 3.1, 0.0),
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!((out.mark, out.knows, out.step), (Mark::None, false, 4.0));
    assert_eq!(out.broadcast, None);
}

#[test]
fn labels_spread_and_labelled_landmarks_in_view_describe_the_robot() {
    let mut m = swarm(config(), 1, 3);
    let mut r = rng();
    let labels = [Mark::Near, Mark::None, Mark::Far];
    let heard = [from(1, 0.0, encode(Mark::None, false, 0, &labels))];
    let out = step(
        &mut m,
        0,
        Step {
            inbox: &heard,
            ..Step::default()
        },
        &mut r,
    );
    assert!(out.knows);
    assert_eq!(out.mark, Mark::None);
    assert_eq!([m.label(0, 0), m.label(0, 1), m.label(0, 2)], labels);
    // A §4.2: shared labels fill in unknown landmarks only; a conflicting one is not taken.
    let other = [from(
        2,
        0.0,
        encode(Mark::None, false, 0, &[Mark::Far, Mark::Near, Mark::Near]),
    )];
    step(
        &mut m,
        0,
        Step {
            inbox: &other,
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!(
        [m.label(0, 0), m.label(0, 1), m.label(0, 2)],
        [Mark::Near, Mark::Near, Mark::Far]
    );
    // A far landmark in view: far with the highest count (A §4.3), over a NEAR description of
    // any count.
    hold(&mut m, 0, Mark::Near, 9);
    let out = step(
        &mut m,
        0,
        Step {
            sightings: &[sighting(2, 0.3, 0.4)],
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!((out.mark, out.hop), (Mark::Far, HOPS));
    // Near and far in view at once: the dominant (near).
    let out = step(
        &mut m,
        0,
        Step {
            sightings: &[sighting(2, 0.3, 0.4), sighting(0, -0.3, 0.45)],
            ..Step::default()
        },
        &mut r,
    );
    assert_eq!((out.mark, out.hop), (Mark::Near, HOPS));
}

// ---------------------------------------------------------------------------------------------
// The heading rule and the message format.

/// One turn of robot 0 of `m` (holding whatever it holds) at odometry heading 3.0 with these
/// inputs: the heading error, and what the rule predicts from the two draws the turn takes,
/// `predict(ran1, ran2)`, before the final wrap.
fn turn_case(
    m: &mut SwarmLandmarks,
    sightings: &[Sighting],
    inbox: &[Received],
    predict: impl Fn(Real, Real) -> Real,
) -> (Real, Real) {
    let mut r = rng::derive(11, &[rng::stream::CONTROLLER]);
    let mut probe = r.clone();
    let ran1: Real = probe.random();
    let ran2: Real = probe.random();
    let out = step(
        m,
        0,
        Step {
            sightings,
            inbox,
            at: pose(0.0, 0.0, 3.0),
            turn: true,
            ..Step::default()
        },
        &mut r,
    );
    (out.error, wrap(predict(ran1, ran2)))
}

/// A NEAR/FAR message from robot `sender` at `range` and `bearing`.
fn near_far(sender: u32, range: Real, bearing: Real, mark: Mark, hop: u8) -> Received {
    Received {
        range,
        ..from(sender, bearing, said(mark, hop))
    }
}

#[test]
fn heading_rule_as_written_on_hand_computed_cases() {
    // theta + Norm[f * Ran1 * theta_landmark + g * (Ran2 + 1) * theta_neighbour] (A §4.4).
    let labelled = |label: Mark| {
        let mut m = swarm(config(), 1, 2);
        let labels = encode(Mark::None, false, 0, &[label, Mark::Far]);
        step(
            &mut m,
            0,
            Step {
                inbox: &[from(9, 0.0, labels)],
                ..Step::default()
            },
            &mut rng(),
        );
        m
    };
    let near_lm = [sighting(0, 1.0, 0.4)];
    let cases: Vec<(&str, (Real, Real))> = vec![
        // f = +1: toward the near landmark by Ran1 of its bearing.
        (
            "near landmark",
            turn_case(&mut labelled(Mark::Near), &near_lm, &[], |r1, _| r1 * 1.0),
        ),
        // f = -1: away from a far landmark; the nearer of two labelled landmarks counts.
        (
            "far landmark",
            turn_case(
                &mut labelled(Mark::Far),
                &[sighting(1, -2.0, 0.9), sighting(0, 1.0, 0.4)],
                &[],
                |r1, _| -r1 * 1.0,
            ),
        ),
        // g = +1: toward the centre of the valid near neighbours. The robot takes near at 2
        // from the two sent at 3 (valid: 3 >= 2); the one sent at 1 is below it and not valid.
        // The centre of (0.3, 0.5 rad) and (0.3, -0.1 rad) lies at bearing 0.2.
        (
            "near neighbours",
            turn_case(
                &mut swarm(config(), 1, 0),
                &[],
                &[
                    near_far(1, 0.3, 0.5, Mark::Near, 3),
                    near_far(2, 0.3, -0.1, Mark::Near, 3),
                    near_far(3, 0.3, -2.0, Mark::Near, 1),
                ],
                |_, r2| (r2 + 1.0) * 0.2,
            ),
        ),
        // Unequal ranges: the centre of (0.2, 0) and (0.4, pi/2) is at atan2(0.4, 0.2).
        (
            "near neighbours, unequal ranges",
            turn_case(
                &mut swarm(config(), 1, 0),
                &[],
                &[
                    near_far(1, 0.2, 0.0, Mark::Near, 3),
                    near_far(2, 0.4, std::f32::consts::FRAC_PI_2, Mark::Near, 3),
                ],
                |_, r2| (r2 + 1.0) * (0.4 as Real).atan2(0.2),
            ),
        ),
        // g = -1: away from far neighbours; Norm wraps a sum beyond pi.
        (
            "far neighbour, wrapped",
            turn_case(
                &mut swarm(config(), 1, 0),
                &[],
                &[near_far(1, 0.3, 2.5, Mark::Far, 3)],
                |_, r2| -(r2 + 1.0) * 2.5,
            ),
        ),
        // Both terms: a near landmark in view (near at HOPS) and a FAR neighbour at HOPS + 1
        // (valid; NEAR dominates, so the robot stays near): Ran1 * 1.0 - (Ran2 + 1) * 0.5.
        (
            "near landmark and far neighbour",
            turn_case(
                &mut labelled(Mark::Near),
                &near_lm,
                &[near_far(1, 0.3, 0.5, Mark::Far, HOPS + 1)],
                |r1, r2| r1 * 1.0 - (r2 + 1.0) * 0.5,
            ),
        ),
        // Near and far valid neighbours: the dominant label's (near) centre guides.
        (
            "near and far neighbours",
            turn_case(
                &mut swarm(config(), 1, 0),
                &[],
                &[
                    near_far(1, 0.3, -0.7, Mark::Far, 4),
                    near_far(2, 0.3, 0.6, Mark::Near, 4),
                ],
                |_, r2| (r2 + 1.0) * 0.6,
            ),
        ),
        // A robot on the target in range: only it guides, whatever else is heard.
        (
            "robot on the target",
            turn_case(
                &mut swarm(config(), 1, 0),
                &[],
                &[
                    near_far(1, 0.3, 1.2, Mark::Near, 9),
                    Received {
                        range: 0.25,
                        ..from(2, -0.4, call())
                    },
                ],
                |_, r2| (r2 + 1.0) * -0.4,
            ),
        ),
        // The baseline: no f term (the landmark means nothing), the g term as above.
        (
            "baseline",
            turn_case(
                &mut swarm(baseline(), 1, 1),
                &near_lm,
                &[near_far(1, 0.3, 0.5, Mark::Near, 3)],
                |_, r2| (r2 + 1.0) * 0.5,
            ),
        ),
    ];
    for (name, (got, want)) in cases {
        assert!(
            (got - want).abs() < 1e-5,
            "{name}: error {got}, rule {want}"
        );
    }
    // Under FAR-dominates, near and far valid neighbours: away from the far one.
    let far_rules = LandmarkConfig {
        dominate: Dominate::Far,
        ..config()
    };
    let (got, want) = turn_case(
        &mut swarm(far_rules, 1, 0),
        &[],
        &[
            near_far(1, 0.3, -0.7, Mark::Far, 4),
            near_far(2, 0.3, 0.6, Mark::Near, 4),
        ],
        |_, r2| -(r2 + 1.0) * -0.7,
    );
    assert!(
        (got - want).abs() < 1e-5,
        "far dominates: {got} against {want}"
    );
}

#[test]
fn heading_rule_turns_toward_near_and_away_from_far() {
    let cases: [(Mark, Option<Mark>, Real, Real); 4] = [
        // (landmark label, neighbour description, error lower bound, upper bound)
        (Mark::Near, None, 0.0, 1.0),
        (Mark::Far, None, -1.0, 0.0),
        (Mark::None, Some(Mark::Near), 0.5, 1.0),
        (Mark::None, Some(Mark::Far), -1.0, -0.5),
    ];
    for (label, neighbour, lo, hi) in cases {
        let mut r = rng();
        for trial in 0..50 {
            let mut m = swarm(config(), 1, 1);
            if label != Mark::None {
                step(
                    &mut m,
                    0,
                    Step {
                        inbox: &[from(9, 0.0, encode(Mark::None, false, 0, &[label]))],
                        ..Step::default()
                    },
                    &mut r,
                );
            }
            let seen = [sighting(0, 1.0, 0.4)];
            let heard = neighbour.map(|d| [from(1, 0.5, encode(d, false, 2, &[]))]);
            let out = step(
                &mut m,
                0,
                Step {
                    sightings: if label != Mark::None { &seen } else { &[] },
                    inbox: heard.as_ref().map_or(&[], |h| h.as_slice()),
                    at: pose(0.0, 0.0, 3.0),
                    turn: true,
                    ..Step::default()
                },
                &mut r,
            );
            assert!(
                (lo..=hi).contains(&out.error),
                "{label:?}/{neighbour:?} trial {trial}: error {}",
                out.error
            );
        }
    }
}

#[test]
fn without_information_a_turn_is_a_uniform_random_turn_on_rising_edges_only() {
    let mut m = swarm(config(), 1, 0);
    let mut r = rng();
    let mut errors = Vec::new();
    for k in 0..400 {
        // The turn input is high on every other pair of ticks: rising edges every 4 ticks.
        let turn = k % 4 < 2;
        let out = step(
            &mut m,
            0,
            Step {
                at: pose(0.0, 0.0, 0.5),
                turn,
                ..Step::default()
            },
            &mut r,
        );
        if k % 4 == 0 {
            errors.push(out.error);
        } else if k % 4 == 1 {
            assert_eq!(out.error, *errors.last().unwrap(), "no new draw while high");
        }
    }
    let lo = errors.iter().cloned().fold(Real::INFINITY, Real::min);
    let hi = errors.iter().cloned().fold(Real::NEG_INFINITY, Real::max);
    assert!(lo < -2.5 && hi > 2.5, "spread [{lo}, {hi}]");
    let mean: Real = errors.iter().sum::<Real>() / errors.len() as Real;
    assert!(mean.abs() < 0.5, "mean {mean}");
}

#[test]
fn messages_fit_the_payload_and_round_trip() {
    let labels: Vec<Mark> = (0..MAX_SHARED_LANDMARKS + 8)
        .map(|i| match i % 3 {
            0 => Mark::Near,
            1 => Mark::Far,
            _ => Mark::None,
        })
        .collect();
    let p = encode(Mark::Far, true, 7, &labels);
    assert!(p.len as usize <= MAX_PAYLOAD);
    let msg = decode(&p).unwrap();
    assert_eq!((msg.mark, msg.on_target, msg.hop), (Mark::Far, true, 7));
    for (l, &want) in labels.iter().enumerate() {
        let got = msg.label(l);
        if l < MAX_SHARED_LANDMARKS {
            assert_eq!(got, want, "landmark {l}");
        } else {
            assert_eq!(got, Mark::None, "landmark {l} is beyond the payload");
        }
    }
    // Empty labels: header only; other tags are not landmark messages.
    assert_eq!(encode(Mark::Near, false, 1, &[]).len, 3);
    assert!(decode(&Payload::from_slice(b"E1234567").unwrap()).is_none());
    assert!(decode(&Payload::from_slice(b"M").unwrap()).is_none());
    assert!((wrap(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
    assert!((wrap(-std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
}

// ---------------------------------------------------------------------------------------------
// Through the pipeline: the shipped controller and worlds.

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(paths: &[PathBuf]) -> check::Checked {
    let mut read = |p: &Path| std::fs::read_to_string(p);
    check::check(paths, &mut read)
}

#[test]
fn shipped_controller_checks_compiles_and_aggregates() {
    let c = load(&[
        root().join("graphs/landmarks.fcm"),
        root().join("worlds/landmarks.world"),
    ]);
    assert!(!c.has_errors());
    let model = c.graph("landmarks", &Overrides::new()).expect("graph");
    let node = model
        .concepts
        .iter()
        .find_map(|k| match &k.kind {
            ConceptKind::Knowledge(fcmsim::check::model::KnowledgeConcept::Landmarks(n)) => {
                Some(*n)
            }
            _ => None,
        })
        .expect("a landmark node");
    assert_eq!((node.config.threshold, node.config.belief), (2.0, 2.0));
    assert!(node.config.record && node.turn.is_some() && node.radio.is_some());
    let plan = compile(&model).expect("compiles");
    assert_eq!(plan.landmarks().count(), 1);

    let world = c.world("open", Some("centre_4"), &Overrides::new());
    let spec = world.expect("world").spec;
    assert_eq!(spec.blobs.iter().filter(|b| b.landmark).count(), 16);
    let map = landmark_of_blob(&spec.blobs);
    assert_eq!(map.iter().flatten().count(), 16);
    let robots = 20;
    // A trial whose finders have seen landmarks on the way (with seed 5, five robots that had
    // seen none aggregate within 203 s, and nothing is labelled).
    let seed = 2;
    let mut sim = fcmsim::sim::testing::trial(&spec, robots, SimParams::default(), seed).unwrap();
    let mut ctl = PlanController::new(
        plan,
        KnowledgeBinding::none().with_world(&spec.blobs),
        robots,
        rng::derive(seed, &[rng::stream::CONTROLLER]),
    );
    let mut ticks = 0;
    while !sim.stop_met(StopRule::Aggregated(5)) && ticks < 30_000 {
        sim.step(&mut ctl);
        ticks += 1;
    }
    assert!(
        sim.stop_met(StopRule::Aggregated(5)),
        "five robots on the target"
    );
    let node = ctl.runtimes::<SwarmLandmarks>().first().unwrap();
    let labelled = (0..robots)
        .filter(|&r| (0..16).any(|l| node.label(r, l) != Mark::None))
        .count();
    assert!(labelled > 0, "labels were made and spread");
}

#[test]
fn baseline_flag_and_dominance_flag_override() {
    let c = load(&[root().join("graphs/landmarks.fcm")]);
    let mut o = Overrides::new();
    o.insert("record".into(), check::Quantity::plain(0.0));
    o.insert("near_wins".into(), check::Quantity::plain(0.0));
    o.insert("threshold".into(), check::Quantity::parse("1.5 m").unwrap());
    let model = c.graph("landmarks", &o).expect("graph");
    let node = model
        .concepts
        .iter()
        .find_map(|k| match &k.kind {
            ConceptKind::Knowledge(fcmsim::check::model::KnowledgeConcept::Landmarks(n)) => {
                Some(*n)
            }
            _ => None,
        })
        .unwrap();
    assert!(!node.config.record);
    assert_eq!(node.config.dominate, Dominate::Far);
    assert_eq!(node.config.threshold, 1.5);
    // Who labels: each robot on its own first find by default, the former reading by name.
    let review = |o: &Overrides| {
        let model = c.graph("landmarks", o).expect("graph");
        model
            .concepts
            .iter()
            .find_map(|k| match &k.kind {
                ConceptKind::Knowledge(fcmsim::check::model::KnowledgeConcept::Landmarks(n)) => {
                    Some(n.config.review)
                }
                _ => None,
            })
            .unwrap()
    };
    assert_eq!(review(&Overrides::new()), Review::Each);
    let mut o = Overrides::new();
    o.insert("own_find".into(), check::Quantity::plain(0.0));
    assert_eq!(review(&o), Review::First);
}

#[test]
fn landmark_node_diagnostics() {
    let dir = std::env::temp_dir().join(format!("fcmsim-landmarks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        ("knowledge m = landmarks() <- cam", "needs inputs"),
        (
            "knowledge m = landmarks(threshold = 2 s) <- cam, pose",
            "must be in",
        ),
        (
            "knowledge m = landmarks(dominate = middle) <- cam, pose",
            "middle",
        ),
        (
            "knowledge m = landmarks(review = second) <- cam, pose",
            "second",
        ),
        (
            "knowledge m = landmarks(colour = 1) <- cam, pose",
            "unknown argument",
        ),
        (
            "knowledge m = landmarks() <- cam, pose -> radio",
            "messages",
        ),
        ("knowledge m = landmarks(hops = 0) <- cam, pose", "hop"),
    ];
    for (i, (line, want)) in cases.iter().enumerate() {
        let p = dir.join(format!("case{i}.fcm"));
        let text = format!(
            "graph g {{\n    sensor cam = camera\n    sensor pose = odometry\n    actuator radio = broadcast\n    actuator left_wheel = wheel(left)\n    {line}\n    marks_unused -> left_wheel : 1 m/s\n}}\n"
        )
        .replace("marks_unused", "m.knows");
        std::fs::write(&p, text).unwrap();
        let c = load(std::slice::from_ref(&p));
        let diags: Vec<String> = match c.graph("g", &Overrides::new()) {
            Ok(_) => c.diagnostics.iter().map(|d| d.message.clone()).collect(),
            Err(d) => c
                .diagnostics
                .iter()
                .chain(&d)
                .map(|d| d.message.clone())
                .collect(),
        };
        assert!(
            diags.iter().any(|m| m.contains(want)),
            "{line}: wanted `{want}` in {diags:?}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn trials_are_a_pure_function_of_the_seed() {
    let c = load(&[
        root().join("graphs/landmarks.fcm"),
        root().join("worlds/landmarks.world"),
    ]);
    let plan = compile(&c.graph("landmarks", &Overrides::new()).unwrap()).unwrap();
    let spec = c
        .world("open", Some("centre_4"), &seven_metres())
        .unwrap()
        .spec;
    let run = || {
        let mut sim = fcmsim::sim::testing::trial(&spec, 10, SimParams::default(), 9).unwrap();
        let mut ctl = PlanController::new(
            plan.clone(),
            KnowledgeBinding::none().with_world(&spec.blobs),
            10,
            rng::derive(9, &[rng::stream::CONTROLLER]),
        );
        for _ in 0..3000 {
            sim.step(&mut ctl);
        }
        let node = ctl.runtimes::<SwarmLandmarks>().first().unwrap();
        (0..10)
            .map(|r| (sim.pose(r).pos, node.description(r)))
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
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

fn overrides(pairs: &[(&str, &str)]) -> Overrides {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), fcmsim::check::Quantity::parse(v).unwrap()))
        .collect()
}

#[test]
fn arena_side_and_landmark_count_are_world_parameters() {
    let c = load(&[root().join("worlds/landmarks.world")]);
    assert!(c.diagnostics.is_empty(), "{:?}", c.diagnostics);
    let params = c.world_parameters("open", Some("centre_4"));
    assert!(params.contains_key("arena_side") && params.contains_key("landmark_count"));
    assert!(params.contains_key("square"), "{params:?}");
    // An overridden side moves the centred square and the count follows its constant.
    for (side, n) in [(7.0f32, 0u32), (13.0, 5), (20.0, 32)] {
        let o = overrides(&[
            ("arena_side", &format!("{side} m")),
            ("landmark_count", &n.to_string()),
        ]);
        let spec = c.world("open", Some("centre_4"), &o).unwrap().spec;
        assert_eq!((spec.size.x, spec.size.y), (side, side));
        assert_eq!(spec.blobs.iter().filter(|b| b.landmark).count(), n as usize);
        assert_eq!(spec.placements.len(), n as usize);
        let lo = (side - 4.0) / 2.0;
        for p in &spec.placements {
            assert_eq!((p.region.min.x, p.region.min.y), (lo, lo));
            assert_eq!((p.region.max.x, p.region.max.y), (lo + 4.0, lo + 4.0));
        }
        // The trial's world places every landmark inside the square.
        let sim = fcmsim::sim::testing::trial(&spec, 10, SimParams::default(), 3).unwrap();
        let landmarks: Vec<_> = sim
            .world()
            .cylinders
            .iter()
            .filter(|cy| spec.blobs[cy.blob.0 as usize].landmark)
            .collect();
        assert_eq!(landmarks.len(), n as usize);
        for cy in landmarks {
            assert!(cy.center.x > lo && cy.center.x < lo + 4.0, "{cy:?}");
            assert!(cy.center.y > lo && cy.center.y < lo + 4.0, "{cy:?}");
        }
    }
    // The corners follow the side too.
    let spec = c
        .world(
            "open",
            Some("corners"),
            &overrides(&[("arena_side", "14 m")]),
        )
        .unwrap()
        .spec;
    let mins: Vec<_> = spec
        .placements
        .iter()
        .map(|p| (p.region.min.x, p.region.min.y))
        .collect();
    assert!(
        mins.contains(&(13.0, 13.0)) && mins.contains(&(0.0, 13.0)),
        "{mins:?}"
    );
}

#[test]
fn bad_overridden_counts_and_sides_are_spanned_diagnostics() {
    let c = load(&[root().join("worlds/landmarks.world")]);
    let text = std::fs::read_to_string(root().join("worlds/landmarks.world")).unwrap();
    let at = |d: &fcmsim::diag::Diagnostic| {
        text[d.primary.span.start as usize..d.primary.span.end as usize].to_string()
    };
    for (layout, pairs, code, spanned) in [
        (
            "centre_4",
            vec![("landmark_count", "2.5")],
            "bad-value",
            "landmark_count",
        ),
        (
            "centre_4",
            vec![("landmark_count", "-3")],
            "bad-value",
            "landmark_count",
        ),
        // Ten landmarks do not split into four corners.
        (
            "corners",
            vec![("landmark_count", "10")],
            "bad-value",
            "landmark_count / 4",
        ),
        (
            "centre_4",
            vec![("landmark_count", "4 m")],
            "unknown-override",
            "",
        ),
    ] {
        let errs = c
            .world("open", Some(layout), &overrides(&pairs))
            .expect_err("a bad override");
        let d = errs
            .iter()
            .find(|d| d.code == code)
            .unwrap_or_else(|| panic!("{errs:?}"));
        assert!(d.help.is_some() || code == "unknown-override", "{d:?}");
        if !spanned.is_empty() {
            assert_eq!(at(d), spanned, "{d:?}");
        }
    }
    // A side smaller than the square puts the square outside the arena.
    let errs = c
        .world(
            "open",
            Some("centre_4"),
            &overrides(&[("arena_side", "3 m")]),
        )
        .expect_err("the square does not fit");
    let d = errs
        .iter()
        .find(|d| d.code == "object-outside-room")
        .expect("outside");
    assert!(at(d).starts_with("landmarks landmark_count in"), "{d:?}");
    assert!(d.help.as_deref().unwrap().contains("(a - s) / 2"));
}
