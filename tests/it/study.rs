//! Behaviour tests of the reference study: the shipped graphs and worlds, checked, compiled and
//! run in the simulator.
//!
//! Every source is read from disk (`graphs/`, `worlds/`, `experiments/`, plus the small scenes
//! of `tests/fixtures/study/`), so these tests test what ships. Each property is asserted by a
//! `#[track_caller]` helper: (1) obstacle avoidance keeps the robot off the walls; (2) going to
//! the next room leaves the entrance room; (3) one-to-one estimates follow the rooms and switch
//! the behaviour; (4) learned objects are held at 0.7 and relayed one tick per hop; (5) room
//! sharing resets at gateways and adopts more confident estimates; (6) shipped conditions are
//! pure functions of their seeds. Drives of the whole world use the experiments' IR noise;
//! constructed scenes turn it off (see [`one_to_one_estimates_follow_the_rooms`]).

use std::path::Path;

use fcmsim::check::{self, Checked};

use crate::support::checked;
use fcmsim::compile::PlanController;
use fcmsim::diag::{FileId, RenderOptions, Span, render};
use fcmsim::experiment::schema::{Condition, KnowledgeChoice, Stop};
use fcmsim::experiment::trial::{self, Prepared};
use fcmsim::knowledge::SwarmKnowledge;
use fcmsim::math::{Real, Vec2};
use fcmsim::sim::Sim;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The experiments' IR noise (`sim.proximity_noise` in every `experiments/*.ron`).
const IR_NOISE: &str = "0.05";

/// A condition of the study, as an experiment file would give it.
struct Cond<'a> {
    graph: &'a str,
    layout: Option<&'a str>,
    knowledge: KnowledgeChoice,
    robots: u32,
    start: Option<&'a str>,
    noise: &'a str,
    overrides: Vec<(&'a str, &'a str)>,
}

impl<'a> Cond<'a> {
    fn new(graph: &'a str, knowledge: KnowledgeChoice) -> Cond<'a> {
        Cond {
            graph,
            layout: Some("one_to_one"),
            knowledge,
            robots: 1,
            start: None,
            noise: IR_NOISE,
            overrides: Vec::new(),
        }
    }
}

/// Prepares `cond` in the four-room world against `checked`.
#[track_caller]
fn prepare(checked: &Checked, cond: &Cond) -> Prepared {
    let span = Span::new(FileId(0), 0, 0);
    let condition = Condition {
        name: format!("{}-test", cond.graph),
        graph: cond.graph.into(),
        world: "four_rooms".into(),
        layout: cond.layout.map(String::from),
        knowledge: cond.knowledge.clone(),
        robots: cond.robots,
        start: cond.start.map(String::from),
        stop: Stop::AllFound,
        max_ticks: 30_000,
        overrides: std::iter::once(("sim.proximity_noise", cond.noise))
            .chain(cond.overrides.iter().copied())
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
        span,
    };
    match trial::prepare(checked, &condition, span) {
        Ok(p) => p,
        Err(e) => {
            let text: Vec<String> = e
                .iter()
                .map(|d| render(d, checked.sources(), RenderOptions::default()))
                .collect();
            panic!("condition does not prepare:\n{}", text.join("\n"));
        }
    }
}

#[track_caller]
fn start(p: &Prepared, seed: u64) -> (Sim, PlanController) {
    p.start(seed)
        .unwrap_or_else(|e| panic!("seed {seed}: placement failed: {e}"))
}

/// Distance from `p` to the nearest wall box of the world, m (0 inside a box).
fn wall_distance(sim: &Sim, p: Vec2) -> Real {
    sim.world()
        .walls
        .iter()
        .map(|b| {
            let q = Vec2::new(p.x.clamp(b.mins.x, b.maxs.x), p.y.clamp(b.mins.y, b.maxs.y));
            (p - q).length()
        })
        .fold(Real::INFINITY, Real::min)
}

// -------------------------------------------------------------------------------------------
// 1. Obstacle avoidance keeps the robot off the walls.

/// Wall contact of one drive.
#[derive(Debug)]
struct Contact {
    /// Deepest overlap of the body with a wall box, m (0: none).
    worst_overlap: Real,
    /// Ticks whose centre was closer than radius + 1 mm to a wall.
    ticks: u64,
    /// Longest run of consecutive such ticks.
    longest: u64,
    total: u64,
}

fn drive_contact(p: &Prepared, seed: u64, ticks: u64) -> Contact {
    let (mut sim, mut c) = start(p, seed);
    let radius = sim.params().robot_radius;
    let mut out = Contact {
        worst_overlap: 0.0,
        ticks: 0,
        longest: 0,
        total: ticks,
    };
    let mut run = 0;
    for _ in 0..ticks {
        sim.step(&mut c);
        let d = wall_distance(&sim, sim.positions()[0]);
        out.worst_overlap = out.worst_overlap.max(radius - d);
        if d < radius + 0.001 {
            out.ticks += 1;
            run += 1;
            out.longest = out.longest.max(run);
        } else {
            run = 0;
        }
    }
    out
}

/// Asserts that in every seed the robot never overlaps a wall by more than 0.1 mm, is in
/// contact (centre closer than radius + 1 mm) in at most `max_fraction` of the ticks, and
/// never for longer than `max_stretch` seconds in a row.
#[track_caller]
fn assert_off_the_walls(
    p: &Prepared,
    seeds: &[u64],
    ticks: u64,
    max_fraction: f64,
    max_stretch: f64,
) {
    for &seed in seeds {
        let c = drive_contact(p, seed, ticks);
        let fraction = c.ticks as f64 / c.total as f64;
        let stretch = c.longest as f64 / 10.0;
        assert!(
            c.worst_overlap <= 1e-4,
            "seed {seed}: body overlaps a wall by {} m",
            c.worst_overlap
        );
        assert!(
            fraction <= max_fraction && stretch <= max_stretch,
            "seed {seed}: in contact with a wall {:.2}% of {ticks} ticks (bound {:.2}%), \
             longest {stretch} s (bound {max_stretch} s)",
            100.0 * fraction,
            100.0 * max_fraction
        );
    }
}

/// The no-knowledge robot (go to the next room + collision avoidance) drives 10 minutes in the
/// four-room world of experiment 1 without pressing against a wall.
///
/// Measured (seeds 1..=6, 6000 ticks): 3 to 8 ticks of contact (at most 0.13%), longest
/// 0.4 s. The bounds, 1% of the ticks and 3 s in a row, leave room for tuning and still fail
/// a robot without avoidance (`avoid.w = 0`: contact 57 to 60% of the ticks, stretches of
/// 65 to 70 s), which the test checks too, so the measure itself can fail.
#[test]
fn obstacle_avoidance_keeps_off_the_walls() {
    let checked = checked(&["graphs/semantic_search.fcm", "worlds/four_rooms.world"]);
    let p = prepare(&checked, &Cond::new("no_knowledge", KnowledgeChoice::None));
    assert_off_the_walls(&p, &[1, 2, 3, 4], 6000, 0.01, 3.0);

    // The control: the same robot with its avoidance weight at 0 must fail the measure.
    let mut cond = Cond::new("no_knowledge", KnowledgeChoice::None);
    cond.overrides = vec![("avoid.w", "0 m/s")];
    let blind = prepare(&checked, &cond);
    let c = drive_contact(&blind, 1, 6000);
    assert!(
        c.ticks as f64 / c.total as f64 > 0.2 && c.longest > 300,
        "without avoidance the robot should press against walls: {c:?}"
    );
}

// -------------------------------------------------------------------------------------------
// 2. Going to the next room leaves the entrance room.

/// Tick at which the robot first stands in a room other than its start room (`None`: not
/// before `cap`).
fn leave_time(p: &Prepared, seed: u64, cap: u64) -> Option<u64> {
    let (mut sim, mut c) = start(p, seed);
    let first = sim.world().room_at(sim.positions()[0]);
    while sim.tick() < cap {
        sim.step(&mut c);
        if let Some(&(t, r)) = sim.metrics()[0].rooms.last()
            && Some(r) != first
        {
            return Some(u64::from(t));
        }
    }
    None
}

/// Asserts that of `seeds`, at least `share` leave R1 within `within` s, the median within
/// `median` s, and every one within `cap` s.
#[track_caller]
fn assert_leaves_r1(
    p: &Prepared,
    seeds: std::ops::Range<u64>,
    share: f64,
    within: f64,
    median: f64,
    cap: f64,
) {
    let mut times: Vec<f64> = Vec::new();
    for seed in seeds.clone() {
        let (sim, _) = start(p, seed);
        let r1 = sim.world().rooms.iter().position(|r| r.name == "R1");
        let room = sim
            .world()
            .room_at(sim.positions()[0])
            .map(|r| r.0 as usize);
        assert_eq!(room, r1, "seed {seed}: the robot does not start in R1");
        match leave_time(p, seed, (cap * 10.0) as u64) {
            Some(t) => times.push(t as f64 / 10.0),
            None => panic!("seed {seed}: still in R1 after {cap} s"),
        }
    }
    times.sort_by(f64::total_cmp);
    let n = times.len();
    let inside = times.iter().filter(|&&t| t <= within).count();
    let med = times[n / 2];
    assert!(
        inside as f64 >= share * n as f64 && med <= median,
        "{inside} of {n} seeds left R1 within {within} s (bound {:.0}%), median {med} s \
         (bound {median} s); times {times:?}",
        100.0 * share
    );
}

/// A go-to-next-room robot leaves the entrance room, with the experiments' IR noise.
///
/// NOTE: the noise (+-0.05 on every reading, `sim.proximity_noise` in every experiment) is the
/// only source of randomness of a robot that walks straight and turns away from walls; it
/// makes the heading wander a little every tick. Without it the motion is deterministic
/// billiards: measured over 400 seeds, 179 robots stay in R1 for all of 3000 s (near-periodic
/// orbits); with it every one leaves. Measured with the noise, 400 seeds: median 184 s,
/// 90% within 642 s, 95% within 863 s, slowest 2064 s; seeds 0..100: median 207 s, 95%
/// within 863 s, slowest 1542 s. Bounds: 95% within 900 s, median within 300 s, all within
/// 3000 s (the experiments' cap).
#[test]
fn go_to_next_room_leaves_the_entrance_room() {
    let checked = checked(&["graphs/semantic_search.fcm", "worlds/four_rooms.world"]);
    let p = prepare(&checked, &Cond::new("no_knowledge", KnowledgeChoice::None));
    assert_leaves_r1(&p, 0..100, 0.95, 900.0, 300.0, 3000.0);
}

// -------------------------------------------------------------------------------------------
// Constructed scenes: robots put at chosen poses and beliefs in the shipped world.

/// Knowledge slot of the study's graphs (each has one Room Confidence node).
const ROOM: usize = 0;

/// Index of top-level behaviour `name` in the plan (what traces record).
#[track_caller]
fn behaviour(p: &Prepared, name: &str) -> u16 {
    p.plan
        .behaviours
        .iter()
        .position(|b| b == name)
        .unwrap_or_else(|| panic!("no behaviour `{name}` in {:?}", p.plan.behaviours)) as u16
}

/// Index of state (room) `name` of the condition's knowledge.
#[track_caller]
fn state(p: &Prepared, name: &str) -> usize {
    let k = p.knowledge.as_ref().expect("the condition has knowledge");
    k.states
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state `{name}` in {:?}", k.states))
}

/// Index of observation (object class) `name` of the condition's knowledge.
#[track_caller]
fn observation(p: &Prepared, name: &str) -> usize {
    let k = p.knowledge.as_ref().expect("the condition has knowledge");
    k.observations
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no observation `{name}` in {:?}", k.observations))
}

/// Puts robot `r` at `(x, y)` facing `heading` (rad).
fn place(sim: &mut Sim, r: usize, x: Real, y: Real, heading: Real) {
    sim.set_pose(
        r,
        fcmsim::sim::Pose {
            pos: Vec2::new(x, y),
            heading,
        },
    );
}

/// Sets robot `r`'s belief (the knowledge node's accessor).
#[track_caller]
fn set_belief(c: &mut PlanController, r: usize, belief: &[f64]) {
    c.runtimes_mut::<SwarmKnowledge>()
        .get_mut(ROOM)
        .expect("the graph has a knowledge node")
        .set_belief(r, belief);
}

fn belief(c: &PlanController, r: usize) -> Vec<f64> {
    c.runtimes::<SwarmKnowledge>()
        .get(ROOM)
        .expect("knowledge node")
        .belief(r)
        .to_vec()
}

/// Steps once and returns robot 0's trace row.
fn step_row(sim: &mut Sim, c: &mut PlanController) -> fcmsim::sim::TraceRow {
    let mut row = None;
    sim.step_traced(c, &mut |t| {
        if t.robot.0 == 0 {
            row = Some(*t);
        }
    });
    row.expect("robot 0 has a trace row")
}

// -------------------------------------------------------------------------------------------
// 3. One-to-one knowledge, in the simulator.

/// One robot of `p` (semantic_search, one-to-one knowledge, noiseless IR) starts at
/// `(x, y, heading)` believing `believed` with certainty and drives itself until the camera
/// first reports an object. Asserts: until then its estimate stays `believed` and behaviour
/// `before` drives; on that tick it stands in room `inside`, its belief is exactly one forward
/// update of the previous one with the seen object, its estimate (actuator frame and trace
/// row) is `estimate` and behaviour `after` drives; the estimate holds while the object stays
/// in view (one update per recognition).
#[track_caller]
#[allow(clippy::too_many_arguments)]
fn assert_sighting(
    p: &Prepared,
    (x, y, heading): (Real, Real, Real),
    believed: &str,
    inside: &str,
    seen: &str,
    estimate: &str,
    before: &str,
    after: &str,
) {
    let (mut sim, mut c) = start(p, 1);
    place(&mut sim, 0, x, y, heading);
    let mut certain = vec![0.0; 4];
    certain[state(p, believed)] = 1.0;
    set_belief(&mut c, 0, &certain);
    let (believed_i, estimate_i) = (state(p, believed) as u16, state(p, estimate) as u16);
    let (before_b, after_b) = (behaviour(p, before), behaviour(p, after));
    let hmm = c
        .runtimes::<SwarmKnowledge>()
        .get(ROOM)
        .unwrap()
        .hmm()
        .unwrap()
        .clone();
    for tick in 0..150 {
        let prior = belief(&c, 0);
        let row = step_row(&mut sim, &mut c);
        let sightings = sim.sensors().sightings(0);
        if sightings.is_empty() {
            assert_eq!(
                (row.estimate, row.behaviour),
                (believed_i, before_b),
                "tick {tick}: before any sighting the estimate is {believed} and {before} drives"
            );
            continue;
        }
        let names: Vec<&str> = sightings
            .iter()
            .map(|s| sim.world().blobs[s.blob.0 as usize].name.as_str())
            .collect();
        assert_eq!(names, [seen], "tick {tick}: the camera sees {names:?}");
        let room = sim.metrics()[0]
            .room_at_tick(tick)
            .map(|r| sim.world().rooms[r.0 as usize].name.clone());
        assert_eq!(
            room.as_deref(),
            Some(inside),
            "tick {tick}: first sighting from {room:?}"
        );
        let mut expected = prior.clone();
        let mut scratch = vec![0.0; 4];
        hmm.update(&mut expected, &mut scratch, observation(p, seen));
        let now = belief(&c, 0);
        for (a, b) in now.iter().zip(&expected) {
            assert!(
                (a - b).abs() < 1e-12,
                "tick {tick}: belief {now:?}, one update gives {expected:?}"
            );
        }
        assert_eq!(
            sim.actuators().estimate[0],
            estimate_i,
            "tick {tick}: actuator estimate, belief {now:?}"
        );
        assert_eq!(
            (row.estimate, row.behaviour),
            (estimate_i, after_b),
            "tick {tick}: after seeing {seen} (belief {now:?}) the estimate is {estimate} and {after} drives"
        );
        // Still in view: no second update.
        for later in tick + 1..tick + 4 {
            let row = step_row(&mut sim, &mut c);
            assert!(
                !sim.sensors().sightings(0).is_empty(),
                "tick {later}: {seen} left the view"
            );
            assert_eq!(
                belief(&c, 0),
                now,
                "tick {later}: an object in view counts once"
            );
            assert_eq!(
                (row.estimate, row.behaviour),
                (estimate_i, after_b),
                "tick {later}"
            );
        }
        return;
    }
    panic!(
        "the robot never saw an object; it ended at {:?}",
        sim.pose(0)
    );
}

/// With the one-to-one prior, one object of an adjacent room moves the estimate there in one
/// update (A(j, i) = 0.15, B(i, Oi) = 0.7 against 0.7 * 0.1 for staying), and with it the
/// selection between detailed search (in the target room R3) and going to the next room; one
/// object of the diagonal room does not (A = 0.01).
///
/// The scenes (tests/fixtures/study/scenes.world) put single objects just past two gateways;
/// the robot drives itself through the gateway. NOTE: IR noise is off here: the scenes test
/// the knowledge path, and the noise's heading wander would make the fixed geometry (pass a
/// 1 m gateway, see an object 0.4 m to the side) succeed or fail by chance.
#[test]
fn one_to_one_estimates_follow_the_rooms() {
    let checked = checked(&[
        "graphs/semantic_search.fcm",
        "worlds/four_rooms.world",
        "tests/fixtures/study/scenes.world",
    ]);
    let mut cond = Cond::new(
        "semantic_search",
        KnowledgeChoice::Prior("one_to_one".into()),
    );
    cond.layout = Some("crossings");
    cond.noise = "0";
    let p = prepare(&checked, &cond);
    let north = std::f32::consts::FRAC_PI_2;
    // Believing the target room R3, in R3 below the R2-R3 gateway: detailed search until the O2
    // past the gateway, then R2 and going to the next room.
    assert_sighting(
        &p,
        (7.5, 4.7, north),
        "R3",
        "R2",
        "O2",
        "R2",
        "detailed_search",
        "go_to_next_room",
    );
    // Believing R4, in R4 west of the R3-R4 gateway: into R3, the O3 there makes it R3 and
    // starts the detailed search.
    assert_sighting(
        &p,
        (4.3, 2.5, 0.0),
        "R4",
        "R3",
        "O3",
        "R3",
        "go_to_next_room",
        "detailed_search",
    );
    // Believing R1 on the same path: O3 is the diagonal room's object; one sighting leaves R1.
    assert_sighting(
        &p,
        (4.3, 2.5, 0.0),
        "R1",
        "R3",
        "O3",
        "R1",
        "go_to_next_room",
        "go_to_next_room",
    );
}

// -------------------------------------------------------------------------------------------
// 4. Learning and relaying (learning_search).

/// The learned columns of robot `r`.
fn learned(c: &PlanController, r: usize) -> Vec<usize> {
    c.runtimes::<SwarmKnowledge>()
        .get(ROOM)
        .expect("knowledge node")
        .learned(r)
        .collect()
}

/// Robot A finds the target with an O3 in view and later sees an O4; B (within
/// range-and-bearing range of A) and C (within range of B only) go to the next room. Asserts
/// for every tick: A's entries are 0.7 exactly for the objects it learned (0.1 for the rest
/// and for NonTarget); B holds A's entries of the previous tick whenever it hears A (one tick
/// after they were sent); C never hears A, and holds B's entries of the previous tick.
#[track_caller]
fn assert_relay(p: &Prepared) {
    let (mut sim, mut c) = start(p, 1);
    let (a, b, cc) = (0, 1, 2);
    let east = 0.0;
    place(&mut sim, a, 7.45, 2.5, east); // ground sensors 3 cm ahead: on the target
    place(&mut sim, b, 7.2, 2.7, east); // 0.32 m from A
    place(&mut sim, cc, 6.9, 2.9, east); // 0.36 m from B, 0.68 m from A
    let target = state(p, "Target");
    let non_target = state(p, "NonTarget");
    let (o3, o4) = (observation(p, "O3"), observation(p, "O4"));
    let objects = p.knowledge.as_ref().unwrap().observations.len();
    let rab = sim.params().rab_range;
    let mut prev: Vec<Vec<usize>> = vec![Vec::new(); 3];
    let mut first: [Option<u64>; 3] = [None; 3];
    let mut o4_first: [Option<u64>; 3] = [None; 3];
    let mut seen_by_a: Vec<usize> = Vec::new();
    for tick in 0..35 {
        sim.step(&mut c);
        let pos = sim.positions();
        assert!(
            (pos[cc] - pos[a]).length() > rab
                && (pos[b] - pos[a]).length() < rab
                && (pos[cc] - pos[b]).length() < rab,
            "tick {tick}: the robots drifted out of the relay geometry: {pos:?}"
        );
        for s in sim.sensors().sightings(a) {
            let name = &sim.world().blobs[s.blob.0 as usize].name;
            seen_by_a.push(observation(p, name));
        }
        let node = c.runtimes::<SwarmKnowledge>().get(ROOM).unwrap();
        let now: Vec<Vec<usize>> = (0..3).map(|r| learned(&c, r)).collect();
        // A: learned only what it saw since finding the target; 0.7 for exactly those.
        for o in 0..objects {
            let e = node.emission(a, target, o);
            let want = if now[a].contains(&o) { 0.7 } else { 0.1 };
            assert!(
                (e - want).abs() < 1e-12,
                "tick {tick}: A's B(Target, {o}) = {e}, want {want}"
            );
            assert!(
                (node.emission(a, non_target, o) - 0.1).abs() < 1e-12,
                "tick {tick}"
            );
            if now[a].contains(&o) {
                assert!(
                    seen_by_a.contains(&o),
                    "tick {tick}: A learned {o} without seeing it"
                );
            }
        }
        // B and C: the relay.
        let heard = |r: usize, from: usize| {
            sim.sensors()
                .inbox(r)
                .iter()
                .any(|m| m.sender.0 as usize == from)
        };
        assert!(!heard(cc, a), "tick {tick}: C hears A directly");
        if heard(b, a) {
            assert_eq!(
                now[b], prev[a],
                "tick {tick}: B holds what A sent last tick"
            );
        }
        if heard(cc, b) {
            assert_eq!(
                now[cc], prev[b],
                "tick {tick}: C holds what B sent last tick"
            );
        }
        for r in 0..3 {
            if first[r].is_none() && !now[r].is_empty() {
                first[r] = Some(tick);
            }
            if o4_first[r].is_none() && now[r].contains(&o4) {
                o4_first[r] = Some(tick);
            }
            if r != a {
                for o in &now[r] {
                    assert!(
                        (node.emission(r, target, *o) - 0.7).abs() < 1e-12,
                        "tick {tick}: robot {r}"
                    );
                }
            }
        }
        prev = now;
    }
    let m = sim.metrics();
    assert_eq!(
        m[a].search_tick,
        Some(0),
        "A finds the target on the first tick"
    );
    assert_eq!(
        first,
        [Some(0), Some(1), Some(2)],
        "A learns O3 at once, B and C a tick apart each"
    );
    assert_eq!(
        prev[a],
        vec![o3.min(o4), o3.max(o4)],
        "A learned the O3 and, later, the O4"
    );
    let t = o4_first[a].expect("A saw the O4");
    assert!(t > 0, "the O4 is out of view when A finds the target");
    assert_eq!(
        o4_first,
        [Some(t), Some(t + 1), Some(t + 2)],
        "the O4 is relayed a tick per hop"
    );
    assert_eq!(
        m.iter().map(|m| m.learn_tick).collect::<Vec<_>>(),
        [Some(0), Some(1), Some(2)],
        "learning times"
    );
    assert!(
        m[b].search_tick.is_none() && m[cc].search_tick.is_none(),
        "only A was on the target"
    );
}

/// Section 6 in the simulator: learning on finding the target, sharing, relaying.
///
/// The target is put at (7.5 m, 2.5 m) in R3 and the objects of the `near_target` scene next
/// to it; IR noise is off (see the one-to-one test).
#[test]
fn learned_objects_are_relayed_hop_by_hop() {
    let checked = checked(&[
        "graphs/learning_search.fcm",
        "worlds/four_rooms.world",
        "worlds/learning.world",
        "tests/fixtures/study/scenes.world",
    ]);
    let mut cond = Cond::new(
        "learning_search",
        KnowledgeChoice::Learned("learned".into()),
    );
    cond.layout = Some("near_target");
    cond.robots = 3;
    cond.start = Some("R3");
    cond.noise = "0";
    let mut p = prepare(&checked, &cond);
    let target = p
        .world
        .spec
        .target
        .as_mut()
        .expect("four_rooms has a target");
    target.place = fcmsim::sim::world_spec::TargetPlace::At(Vec2::new(7.5, 2.5));
    assert_relay(&p);
}

// -------------------------------------------------------------------------------------------
// 5. Room-estimate sharing (room_sharing).

/// One robot of `p` certain of R1 drives east from (4.3, 7.5) through the R1-R2 gateway
/// (no objects in the world). Asserts: its belief stays certain until the tick its ground
/// sensors first reach the gateway paint; on that tick it is uniform, the estimate stays R1
/// (ties keep the previous estimate) and the broadcast says (R1, 0.25); on later ticks on the
/// paint it stays uniform.
#[track_caller]
fn assert_gateway_reset(p: &Prepared) {
    use fcmsim::knowledge::message::decode;
    let (mut sim, mut c) = start(p, 1);
    place(&mut sim, 0, 4.3, 7.5, 0.0);
    let r1 = state(p, "R1");
    let mut certain = vec![0.0; 4];
    certain[r1] = 1.0;
    for tick in 0..100 {
        sim.step(&mut c);
        if !sim.sensors().on_gateway[0] {
            assert_eq!(belief(&c, 0), certain, "tick {tick}: before the gateway");
            continue;
        }
        assert_eq!(
            belief(&c, 0),
            [0.25; 4],
            "tick {tick}: on the gateway paint"
        );
        // "Equal and low" (thesis 6.1.1), and the estimate by the tie rule (4.2.1: "outputs its
        // last estimated state"; the graph's `gateway = lower`): R1 stays, sent at 0.25.
        assert_eq!(
            sim.actuators().estimate[0],
            r1 as u16,
            "tick {tick}: the last estimate after the reset"
        );
        let sent = sim.actuators().broadcast[0].as_ref().map(decode);
        assert_eq!(
            sent,
            Some(Some(fcmsim::knowledge::message::Message::Estimate {
                state: r1 as u16,
                confidence: 0.25
            })),
            "tick {tick}: the estimate is sent at the low confidence"
        );
        for later in tick + 1..tick + 5 {
            sim.step(&mut c);
            assert!(
                sim.sensors().on_gateway[0],
                "tick {later}: still on the paint"
            );
            assert_eq!(
                belief(&c, 0),
                [0.25; 4],
                "tick {later}: one reset, no updates"
            );
        }
        return;
    }
    panic!(
        "the robot never reached the gateway; it ended at {:?}",
        sim.pose(0)
    );
}

/// Two robots of `p` side by side in R1, driving north: X is 0.85 sure of R3, Y 0.4 sure of
/// R1. Returns Y's (belief, estimate, behaviour) and X's belief after each of the first two
/// ticks.
type Shared = Vec<(Vec<f64>, u16, u16, Vec<f64>)>;
fn share_scene(p: &Prepared) -> Shared {
    let (mut sim, mut c) = start(p, 1);
    let (x, y) = (0, 1);
    let north = std::f32::consts::FRAC_PI_2;
    place(&mut sim, x, 2.0, 7.0, north);
    place(&mut sim, y, 2.3, 7.0, north);
    let mut bx = vec![0.05; 4];
    bx[state(p, "R3")] = 0.85;
    let mut by = vec![0.2; 4];
    by[state(p, "R1")] = 0.4;
    set_belief(&mut c, x, &bx);
    set_belief(&mut c, y, &by);
    (0..2)
        .map(|_| {
            sim.step(&mut c);
            let a = sim.actuators();
            (belief(&c, y), a.estimate[y], a.behaviour[y], belief(&c, x))
        })
        .collect()
}

#[track_caller]
fn assert_close(got: &[f64], want: &[f64], what: &str) {
    assert!(
        got.len() == want.len() && got.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-6),
        "{what}: {got:?}, want {want:?}"
    );
}

/// Section 7 in the simulator: a gateway resets the belief; a robot adopts a more confident
/// estimate it hears (and not a less confident one), which switches it to detailed search when
/// the estimate is the target room. The same scene with semantic_search (no sharing) is the
/// control: nothing is adopted. IR noise is off (see the one-to-one test).
#[test]
fn room_sharing_resets_and_adopts() {
    let checked = checked(&[
        "graphs/semantic_search.fcm",
        "graphs/room_sharing.fcm",
        "worlds/four_rooms.world",
    ]);
    let cond = |graph, robots| {
        let mut c = Cond::new(graph, KnowledgeChoice::Prior("one_to_one".into()));
        c.layout = None;
        c.noise = "0";
        c.robots = robots;
        c
    };
    let sharing = prepare(&checked, &cond("room_sharing", 1));
    assert_gateway_reset(&sharing);

    let sharing = prepare(&checked, &cond("room_sharing", 2));
    let (r1, r3) = (state(&sharing, "R1"), state(&sharing, "R3"));
    let mut bx = vec![0.05; 4];
    bx[r3] = 0.85;
    let mut by = vec![0.2; 4];
    by[r1] = 0.4;
    let ticks = share_scene(&sharing);
    // Tick 0: nothing was sent before; Y goes to the next room believing R1.
    assert_close(&ticks[0].0, &by, "Y after tick 0");
    assert_eq!(
        (ticks[0].1, ticks[0].2),
        (r1 as u16, behaviour(&sharing, "go_to_next_room")),
        "Y on tick 0"
    );
    // Tick 1: Y heard X's (R3, 0.85) and adopted it; X heard (R1, 0.4) and kept its own.
    assert_close(&ticks[1].0, &bx, "Y after hearing X");
    assert_eq!(
        (ticks[1].1, ticks[1].2),
        (r3 as u16, behaviour(&sharing, "detailed_search")),
        "Y believes the target room and searches it"
    );
    assert_close(&ticks[1].3, &bx, "X after hearing Y");

    let control = prepare(&checked, &cond("semantic_search", 2));
    let ticks = share_scene(&control);
    assert_close(&ticks[1].0, &by, "without sharing, Y keeps its belief");
    assert_eq!(ticks[1].1, r1 as u16, "without sharing, Y keeps R1");
}

// -------------------------------------------------------------------------------------------
// 6. Determinism across the pipeline.

/// The conditions of a shipped experiment, loaded as `fcmsim run` loads them: the experiment
/// validated, its sources (relative to the experiment file) checked from disk, every condition
/// prepared. Returns the experiment's root seed too.
#[track_caller]
fn experiment(file: &str) -> (u64, Vec<Prepared>) {
    let path = Path::new(ROOT).join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
    let (exp, diags) = fcmsim::experiment::schema::parse_experiment(FileId(0), &text);
    let exp = exp.unwrap_or_else(|| panic!("{file} does not validate: {diags:?}"));
    let dir = path.parent().expect("experiments/ is a folder");
    let sources: Vec<String> = exp
        .sources
        .iter()
        .map(|s| {
            let p = check::session::normalise(&dir.join(s));
            p.strip_prefix(ROOT)
                .expect("sources inside the crate")
                .display()
                .to_string()
        })
        .collect();
    let sources: Vec<&str> = sources.iter().map(String::as_str).collect();
    let checked = checked(&sources);
    let prepared = exp
        .conditions
        .iter()
        .map(|c| {
            trial::prepare(&checked, c, c.span)
                .unwrap_or_else(|e| panic!("{file}: condition `{}`: {e:?}", c.name))
        })
        .collect();
    (exp.seed, prepared)
}

#[track_caller]
fn condition_of<'a>(prepared: &'a [Prepared], name: &str) -> &'a Prepared {
    prepared
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no condition `{name}`"))
}

fn traced(p: &Prepared, seed: u64) -> (Vec<fcmsim::sim::TraceRow>, fcmsim::sim::TrialOutcome) {
    let mut rows = Vec::new();
    let outcome = p
        .run_traced(seed, &mut |r| rows.push(*r))
        .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    (rows, outcome)
}

/// Asserts that trials `trials` of `condition` in `file` are pure functions of their seeds:
/// run twice (two loads of the experiment) they give identical traces, tick by tick and robot
/// by robot; run in ascending order, in descending order and on two threads they give identical
/// results; and the trials differ from each other (the comparison is not vacuous). `cap`
/// shortens the condition's time cap (ticks), to keep the test quick.
#[track_caller]
fn assert_deterministic(
    file: &str,
    condition: &str,
    trials: std::ops::Range<u32>,
    cap: Option<u64>,
) {
    use fcmsim::experiment::runner::{Job, run_parallel, trial_seed};
    let (seed, first) = experiment(file);
    let (seed2, second) = experiment(file);
    assert_eq!(seed, seed2);
    let (mut p, mut q) = (
        condition_of(&first, condition).clone(),
        condition_of(&second, condition).clone(),
    );
    if let Some(cap) = cap {
        p.max_ticks = cap;
        q.max_ticks = cap;
    }
    let (p, q) = (&p, &q);
    let seed_of = |k: u32| trial_seed(seed, condition, k);

    let k = trials.start;
    let (rows_p, out_p) = traced(p, seed_of(k));
    let (rows_q, out_q) = traced(q, seed_of(k));
    assert_eq!(rows_p.len(), rows_q.len(), "trial {k}: trace lengths");
    if let Some(i) = (0..rows_p.len()).find(|&i| rows_p[i] != rows_q[i]) {
        panic!(
            "trial {k}: traces differ first at row {i}: {:?} vs {:?}",
            rows_p[i], rows_q[i]
        );
    }
    assert_eq!(out_p, out_q, "trial {k}: outcomes");

    let run = |p: &Prepared, k: u32| p.run(k, seed_of(k)).unwrap_or_else(|e| panic!("{e}"));
    let ascending: Vec<_> = trials.clone().map(|k| run(p, k)).collect();
    let mut descending: Vec<_> = trials.clone().rev().map(|k| run(q, k)).collect();
    descending.reverse();
    assert_eq!(
        ascending, descending,
        "results depend on the trials run before"
    );
    let jobs: Vec<Job> = trials
        .clone()
        .map(|trial| Job {
            condition: 0,
            trial,
        })
        .collect();
    let parallel = std::sync::Mutex::new(Vec::new());
    run_parallel(
        &jobs,
        2,
        |j| run(p, j.trial),
        |_, r| parallel.lock().unwrap().push(r),
    )
    .expect("a thread pool");
    let mut parallel = parallel.into_inner().unwrap();
    parallel.sort_by_key(|r| r.trial);
    assert_eq!(ascending, parallel, "results depend on threads");
    assert_eq!(
        ascending[0].ticks, out_p.ticks,
        "a traced trial and a plain one are the same trial"
    );
    assert!(
        ascending.windows(2).any(|w| w[0].robots != w[1].robots),
        "every trial gave the same result: {ascending:?}"
    );
}

/// Experiment 1's prior condition (one robot, knowledge) and experiment 5's sharing condition
/// (ten robots exchanging estimates), as shipped.
#[test]
fn shipped_conditions_are_deterministic() {
    assert_deterministic("experiments/e1-prior-knowledge.ron", "prior", 0..4, None);
    assert_deterministic(
        "experiments/e5-room-sharing.ron",
        "sharing",
        0..2,
        Some(3000),
    );
}

/// A robot in detailed search walks out of the target room when its walk takes it there: the
/// thesis has no mechanism that keeps it in (issue 15: the shipped back-off that did so trapped
/// robots on the gateway floor). It keeps its R3 estimate until an R2 object changes it.
#[test]
fn detailed_search_may_walk_out_of_the_target_room() {
    let checked = checked(&["graphs/semantic_search.fcm", "worlds/four_rooms.world"]);
    let north = std::f32::consts::FRAC_PI_2;
    let mut cond = Cond::new(
        "semantic_search",
        KnowledgeChoice::Prior("one_to_one".into()),
    );
    cond.layout = None;
    cond.noise = "0";
    let p = prepare(&checked, &cond);
    let (mut sim, mut c) = start(&p, 1);
    // In R3, 0.5 m below the R2-R3 gateway, heading straight at it, believing R3; the walk
    // phase (4 s, 0.8 m) carries it through the gateway.
    place(&mut sim, 0, 7.5, 4.5, north);
    let mut certain = vec![0.0; 4];
    certain[state(&p, "R3")] = 1.0;
    set_belief(&mut c, 0, &certain);
    let search = behaviour(&p, "detailed_search");
    let mut crossed = false;
    for _ in 0..40 {
        let row = step_row(&mut sim, &mut c);
        assert_eq!(
            row.behaviour, search,
            "no object seen: detailed search throughout"
        );
        crossed |= sim.pose(0).pos.y > 5.15;
    }
    assert!(crossed, "the robot walked through the gateway into R2");
}

/// Issue 15, trap 1: the shipped `back_off` arc (radius 0.08 m) circled inside the 0.25 m deep
/// black gateway strip for the rest of a trial. Every shipped four-room controller, started at
/// any pose on any gateway strip (a grid of centres over each strip, 8 headings), believing it is
/// in the target room or not, must be off the strip within 8 s (walking the strip's whole 1 m
/// length takes 5 s) and never sit on it again for 30 s (the sanity section's "more than 30 s
/// at a stretch on gateway paint") in the next 60 s.
///
/// NOTE: a robot in detailed search that comes back does linger on the strip by chance (one
/// random direction per turn, issue 28: a 4 s walk along the 1 m strip after a slow turn),
/// 8 s at the longest over these poses, and up to 14 s per trial in e1-e3 (200 trials, three
/// seeds), as it did with per-tick turns (13 s); a trap never leaves. So the bound on a
/// return is the sanity section's, not the 8 s of the first exit.
#[test]
fn no_shipped_controller_is_trapped_on_a_gateway_strip() {
    let checked = checked(&[
        "graphs/semantic_search.fcm",
        "graphs/learning_search.fcm",
        "graphs/room_sharing.fcm",
        "worlds/four_rooms.world",
        "worlds/learning.world",
    ]);
    let prior = || KnowledgeChoice::Prior("one_to_one".into());
    let conditions = [
        ("semantic_search", prior(), Some("R3")),
        ("semantic_search", prior(), Some("R1")),
        ("room_sharing", prior(), Some("R3")),
        (
            "learning_search",
            KnowledgeChoice::Learned("learned".into()),
            Some("Target"),
        ),
        ("no_knowledge", KnowledgeChoice::None, None),
    ];
    let mut poses = 0;
    let mut worst_back = 0;
    for (graph, knowledge, believed) in conditions {
        let mut cond = Cond::new(graph, knowledge);
        cond.layout = None;
        let p = prepare(&checked, &cond);
        let (probe, _) = start(&p, 1);
        let strips: Vec<_> = probe
            .world()
            .paint
            .iter()
            .filter(|paint| paint.kind == fcmsim::sim::world_spec::PaintKind::Gateway)
            .filter_map(|paint| match paint.shape {
                fcmsim::sim::world_spec::PaintShape::Rect(r) => Some(r),
                _ => None,
            })
            .collect();
        assert_eq!(strips.len(), 4, "four gateway strips");
        for (s, strip) in strips.iter().enumerate() {
            for (i, fx) in [0.2, 0.5, 0.8].into_iter().enumerate() {
                for (j, fy) in [0.2, 0.5, 0.8].into_iter().enumerate() {
                    for h in 0..8 {
                        let x = strip.min.x + fx * (strip.max.x - strip.min.x);
                        let y = strip.min.y + fy * (strip.max.y - strip.min.y);
                        let heading = h as Real * std::f32::consts::FRAC_PI_4;
                        let seed = (s * 100 + i * 10 + j) as u64 * 8 + h;
                        let (mut sim, mut c) = start(&p, seed);
                        place(&mut sim, 0, x, y, heading);
                        if let Some(b) = believed {
                            let k = p.knowledge.as_ref().expect("knowledge");
                            let mut certain = vec![0.0; k.states.len()];
                            certain[state(&p, b)] = 1.0;
                            set_belief(&mut c, 0, &certain);
                        }
                        let on = |sim: &Sim| strip.contains(sim.pose(0).pos);
                        let mut left_at = None;
                        let mut longest_back = 0;
                        let mut run = 0;
                        for tick in 0..600u64 {
                            step_row(&mut sim, &mut c);
                            if on(&sim) {
                                run += 1;
                                if left_at.is_some() {
                                    longest_back = longest_back.max(run);
                                }
                            } else {
                                run = 0;
                                left_at.get_or_insert(tick);
                            }
                        }
                        poses += 1;
                        assert!(
                            left_at.is_some_and(|t| t < 80),
                            "{graph} believing {believed:?}: from ({x:.2}, {y:.2}) heading \
                             {heading:.2} still on the strip after 8 s (left at {left_at:?})"
                        );
                        worst_back = worst_back.max(longest_back);
                        assert!(
                            longest_back < 300,
                            "{graph} believing {believed:?}: from ({x:.2}, {y:.2}) heading \
                             {heading:.2} came back and sat {longest_back} ticks on the strip"
                        );
                    }
                }
            }
        }
    }
    assert_eq!(poses, 5 * 4 * 9 * 8);
    eprintln!("longest return to a strip: {worst_back} ticks");
}
