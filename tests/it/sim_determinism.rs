//! Determinism: a fixed 600 s, 20-robot four-room trial (a Braitenberg controller; with each
//! motion model) and a 300 s ten-robot trial of the whole pipeline (the shipped room-sharing
//! controller, messages every tick, IR noise) match stored digests, and two runs match bit
//! for bit.

use fcmsim::sim::controllers::Braitenberg;
use fcmsim::sim::motion::Motion;
use fcmsim::sim::testing::{four_rooms_spec, trial};
use fcmsim::sim::world_spec::{RoomId, TargetPlace};
use fcmsim::sim::{SimParams, StopRule, TrialOutcome};

/// FNV-1a, 64 bit, and the number of bytes hashed (stored beside the digest, so a change of
/// what is hashed is told apart from a change of the results).
struct Fnv(u64, u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325, 0)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
        self.1 += b.len() as u64;
    }
    fn u64(&mut self, x: u64) {
        self.bytes(&x.to_le_bytes());
    }
}

/// Runs the fixed trial with `motion`; returns the digest (and bytes hashed) of final poses,
/// odometry and metrics.
fn run_fixed(motion: Motion) -> ((u64, u64), TrialOutcome) {
    let spec = four_rooms_spec();
    // The spec as the test documents it: 10 x 10 m, four rooms, 1 m black gateways, 16
    // objects, red target in R3, start in R1.
    assert_eq!(spec.size.x, 10.0);
    assert_eq!(spec.rooms.len(), 4);
    assert_eq!(spec.paint.len(), 4);
    assert_eq!(spec.placements.iter().map(|p| p.count).sum::<u32>(), 16);
    let t = spec.target.expect("target");
    assert_eq!(t.rgb, [255, 0, 0]);
    assert_eq!(t.place, TargetPlace::Within(spec.rooms[2].rect));
    assert_eq!(spec.start, spec.rooms[0].rect);
    let params = SimParams {
        proximity_noise: 0.02,
        rab_drop: 0.1,
        odometry_error: 0.02,
        motion,
        ..SimParams::default()
    };
    let mut sim = trial(&spec, 20, params, 2024).expect("placement");
    let mut c = Braitenberg {
        chatter: true,
        ..Braitenberg::default()
    };
    // A cap of 600 s; the rule (every robot found) is unlikely to end it earlier.
    let out = sim.run(&mut c, StopRule::AllFound, 6000);
    let mut h = Fnv::new();
    h.u64(out.ticks);
    h.u64(out.completed as u64);
    for r in 0..sim.robots() {
        let p = sim.pose(r);
        h.u64(p.pos.x.to_bits() as u64);
        h.u64(p.pos.y.to_bits() as u64);
        h.u64(p.heading.to_bits() as u64);
        let o = sim.odometry(r);
        h.u64(o.x.to_bits() as u64 ^ ((o.y.to_bits() as u64) << 32));
        let m = &out.metrics[r];
        h.u64(m.search_tick.unwrap_or(u64::MAX));
        h.u64(m.learn_tick.unwrap_or(u64::MAX));
        h.u64(m.gateway_crossings as u64);
        h.u64(m.distance.to_bits());
        for &(tick, RoomId(room)) in &m.rooms {
            h.u64(tick as u64);
            h.u64(room as u64);
        }
    }
    ((h.0, h.1), out)
}

#[test]
fn four_rooms_600s_matches_stored_digest() {
    fixed_trial_matches(Motion::Arc, STORED_DIGEST);
}

#[test]
fn four_rooms_600s_argos_motion_matches_stored_digest() {
    fixed_trial_matches(Motion::Argos, STORED_ARGOS_DIGEST);
}

fn fixed_trial_matches(motion: Motion, stored: (u64, u64)) {
    let (a, out) = run_fixed(motion);
    let (b, out2) = run_fixed(motion);
    assert_eq!(a, b, "two runs differ");
    assert_eq!(out, out2);
    // The swarm moved and explored: sanity on the metrics the digest covers.
    assert!(out.metrics.iter().all(|m| m.distance > 1.0));
    assert!(out.metrics.iter().any(|m| m.gateway_crossings > 0));
    assert!(out.metrics.iter().any(|m| m.rooms.len() > 1));
    let found = out
        .metrics
        .iter()
        .filter(|m| m.search_tick.is_some())
        .count();
    eprintln!(
        "digest {:#018x} of {} bytes; ticks {}; found {found}/20",
        a.0, a.1, out.ticks
    );
    assert_eq!(
        a, stored,
        "digest changed: simulation results differ from the stored run ({motion:?} motion)"
    );
}

/// Digest of `run_fixed` and the number of bytes it hashed. The transcendental functions come
/// from the pure-Rust `libm` crate (`fcmsim::math`), so the value is the same on every
/// platform; update it deliberately, when results are meant to change.
const STORED_DIGEST: (u64, u64) = (0x4398_2040_ecc5_a942, 2208);
/// [`STORED_DIGEST`] for `sim.motion = argos` (ARGoS's differential steering).
const STORED_ARGOS_DIGEST: (u64, u64) = (0x0eb2_6ecf_7394_4398, 2528);

/// A change of the stored digests is a new simulation version: `run --resume` and `merge`
/// tell builds apart by it (`fcmsim::experiment::provenance::SIMULATION`).
#[test]
fn the_simulation_version_names_the_stored_digests() {
    assert_eq!(
        fcmsim::experiment::provenance::SIMULATION,
        format!("{:016x}-{:016x}", STORED_DIGEST.0, STORED_SWARM_DIGEST.0),
        "update SIMULATION in src/experiment/provenance.rs with the new digests"
    );
}

/// The whole pipeline on a swarm that talks: the shipped `room_sharing` controller (prior
/// knowledge, room estimates broadcast every tick and adopted), ten robots in the four-room
/// world, IR noise 0.05, for 300 s. Hashes every robot's final pose, odometry, belief and
/// metrics, so the plan, the knowledge node, range-and-bearing and the noise streams are all
/// under the digest.
fn run_swarm() -> (u64, u64) {
    use fcmsim::diag::{FileId, Span};
    use fcmsim::experiment::schema::{Condition, KnowledgeChoice, Stop};

    let checked = crate::support::checked(&["graphs/room_sharing.fcm", "worlds/four_rooms.world"]);
    let span = Span::new(FileId(0), 0, 0);
    let condition = Condition {
        name: "digest-sharing".into(),
        graph: "room_sharing".into(),
        world: "four_rooms".into(),
        layout: Some("one_to_one".into()),
        knowledge: KnowledgeChoice::Prior("one_to_one".into()),
        robots: 10,
        start: None,
        stop: Stop::AllFound,
        max_ticks: 3000,
        overrides: [("sim.proximity_noise".to_string(), "0.05".to_string())].into(),
        span,
    };
    let p = fcmsim::experiment::trial::prepare(&checked, &condition, span)
        .unwrap_or_else(|_| panic!("the condition prepares"));
    let (mut sim, mut c) = p.start(77).expect("placement");
    let mut sent = 0u64;
    while sim.tick() < 3000 {
        sim.step(&mut c);
        sent += sim
            .actuators()
            .broadcast
            .iter()
            .filter(|b| b.is_some())
            .count() as u64;
    }
    assert!(sent > 10 * 2000, "the robots talk: {sent} messages");
    let mut h = Fnv::new();
    h.u64(sent);
    for r in 0..sim.robots() {
        let pose = sim.pose(r);
        h.u64(pose.pos.x.to_bits() as u64);
        h.u64(pose.pos.y.to_bits() as u64);
        h.u64(pose.heading.to_bits() as u64);
        let o = sim.odometry(r);
        h.u64(o.x.to_bits() as u64 ^ ((o.y.to_bits() as u64) << 32));
        for b in c
            .runtimes::<fcmsim::knowledge::SwarmKnowledge>()
            .first()
            .expect("a knowledge node")
            .belief(r)
        {
            h.u64(b.to_bits());
        }
        let m = &sim.metrics()[r];
        h.u64(m.search_tick.unwrap_or(u64::MAX));
        h.u64(m.gateway_crossings as u64);
        h.u64(m.distance.to_bits());
        for &(tick, RoomId(room)) in &m.rooms {
            h.u64(tick as u64);
            h.u64(room as u64);
        }
    }
    (h.0, h.1)
}

#[test]
fn sharing_swarm_300s_matches_stored_digest() {
    let a = run_swarm();
    assert_eq!(a, run_swarm(), "two runs differ");
    eprintln!("digest {:#018x} of {} bytes", a.0, a.1);
    assert_eq!(
        a, STORED_SWARM_DIGEST,
        "digest changed: the pipeline's results differ from the stored run"
    );
}

/// Digest of `run_swarm` and the bytes it hashed (portable, as [`STORED_DIGEST`]). Moved by
/// the sharer's gateway rule `lower` (issue 28, e5; it was 0xd60f_0ba5_97b5_c076 with `end`).
const STORED_SWARM_DIGEST: (u64, u64) = (0x1ce2_0c6f_4f5d_5cbe, 1304);

/// The robot grid's cells change no result. A swarm that sends no messages does not depend
/// on the radio range, but the range picks the grid: at 0.5 m the robots share the static
/// grid's 0.5 m cells, at 2 m and 7 m they get coarser cells of their own (other neighbour
/// visiting orders). The three trials must agree bit for bit.
#[test]
fn robot_grid_cells_change_no_result() {
    let spec = four_rooms_spec();
    let run = |rab_range: f32| {
        let params = SimParams {
            rab_range,
            proximity_noise: 0.05,
            ..SimParams::default()
        };
        let mut sim = trial(&spec, 80, params, 99).expect("placement");
        // No avoidance: the robots drive into walls and each other and jam.
        let mut c = Braitenberg {
            weight: 0.0,
            corner: 10.0,
            ..Braitenberg::default()
        };
        let out = sim.run(&mut c, StopRule::AllFound, 1500);
        let poses: Vec<_> = (0..sim.robots()).map(|r| sim.pose(r)).collect();
        (out, poses, sim.contact_rounds())
    };
    let shared = run(0.5);
    // The swarm is crowded enough for contacts to matter.
    assert!(shared.2 > 1500, "contact rounds {}", shared.2);
    assert!(shared.0.metrics.iter().any(|m| m.rooms.len() > 1));
    for range in [2.0, 7.0] {
        let other = run(range);
        assert_eq!(shared.1, other.1, "radio range {range}: poses");
        assert_eq!(shared.0, other.0, "radio range {range}: outcome");
    }
}
