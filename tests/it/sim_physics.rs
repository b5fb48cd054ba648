//! Simulator physics and sensors in constructed scenes: kinematics, IR, camera, radio,
//! ground, odometry, world building.

use fcmsim::math::{Real, Vec2};
use fcmsim::rng;
use fcmsim::sim::controllers::Scripted;
use fcmsim::sim::frame::{ActuatorFrame, Controller, Payload, RobotId, SensorFrame};
use fcmsim::sim::motion::Motion;
use fcmsim::sim::params::{EPUCK_RADIUS, proximity_response};
use fcmsim::sim::testing::{Scene, four_rooms_spec};
use fcmsim::sim::world_spec::{PaintKind, Rect};
use fcmsim::sim::{PlacementError, Sim, SimParams, World};
use std::f32::consts::{FRAC_PI_2, PI};

use crate::support::kinematics::arc;

/// The e-puck without IR noise, moving along the exact arc: these tests pin the exact
/// kinematics and sensor curves (the default's noise of +-0.05 is the study's, see
/// `SimParams`; the default motion, ARGoS's, is tested in `sim_motion.rs`).
fn noiseless() -> SimParams {
    SimParams {
        proximity_noise: 0.0,
        motion: Motion::Arc,
        ..SimParams::default()
    }
}

fn v(x: Real, y: Real) -> Vec2 {
    Vec2::new(x, y)
}

#[track_caller]
fn assert_close(a: Real, b: Real, tol: Real, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tol {tol})");
}

fn run_ticks(sim: &mut Sim, c: &mut impl Controller, ticks: u64) {
    for _ in 0..ticks {
        sim.step(c);
    }
}

#[test]
fn straight_drive_distance() {
    let mut sim = Scene::new(4.0, 4.0).robot(1.0, 2.0, 0.0).sim(noiseless());
    let mut c = Scripted::uniform(1, 0.1, 0.1);
    run_ticks(&mut sim, &mut c, 50);
    let p = sim.pose(0);
    assert_close(p.pos.x, 1.5, 1e-5, "x after 5 s at 0.1 m/s");
    assert_close(p.pos.y, 2.0, 1e-6, "y");
    assert_close(p.heading, 0.0, 1e-6, "heading");
    assert!((sim.metrics()[0].distance - 0.5).abs() < 1e-5);
}

#[test]
fn wheel_difference_turn_rate() {
    let mut sim = Scene::new(4.0, 4.0).robot(2.0, 2.0, 0.0).sim(noiseless());
    let mut c = Scripted::uniform(1, -0.05, 0.05);
    run_ticks(&mut sim, &mut c, 10);
    let omega = 0.1 / 0.053;
    assert_close(sim.pose(0).heading, omega * 1.0, 1e-5, "heading after 1 s");
    assert!(
        sim.pose(0).pos.distance(v(2.0, 2.0)) < 1e-6,
        "turning in place"
    );
    // Commands beyond full speed are clamped to 0.2 m/s.
    let mut sim = Scene::new(4.0, 4.0).robot(1.0, 2.0, 0.0).sim(noiseless());
    let mut c = Scripted::uniform(1, 5.0, 5.0);
    run_ticks(&mut sim, &mut c, 10);
    assert_close(sim.pose(0).pos.x, 1.2, 1e-5, "clamped speed");
}

#[test]
fn proximity_follows_response_curve() {
    for d in [0.0, 0.002, 0.005, 0.01, 0.02, 0.03, 0.04, 0.047, 0.06] {
        // Wall above the robot: ps2 (+90 deg) looks straight at it.
        let y = 1.0 + EPUCK_RADIUS + d;
        let mut sim = Scene::new(3.0, 3.0)
            .wall(v(0.5, y), v(1.5, y + 0.1))
            .robot(1.0, 1.0, 0.0)
            .sim(noiseless());
        sim.step(&mut Scripted::uniform(1, 0.0, 0.0));
        let p = sim.sensors().proximity(0);
        assert_close(
            p[2],
            proximity_response(d, 0.05),
            2e-4,
            &format!("ps2 at {d} m"),
        );
        assert_eq!(p[5], 0.0, "ps5 sees nothing");
        if d == 0.0 {
            assert_close(p[2], 1.0, 1e-6, "touching");
        }
        if d > 0.05 {
            assert_eq!(p[2], 0.0);
        }
    }
    // A cylinder dead ahead at 1 cm: ps0 and ps7 (+-17 deg) read the same, positive value.
    let mut sim = Scene::new(3.0, 3.0)
        .cylinder(v(1.0 + EPUCK_RADIUS + 0.01 + 0.1, 1.0), 0.1)
        .robot(1.0, 1.0, 0.0)
        .sim(noiseless());
    sim.step(&mut Scripted::uniform(1, 0.0, 0.0));
    let p = sim.sensors().proximity(0);
    assert!(p[0] > 0.3 && (p[0] - p[7]).abs() < 1e-5, "{p:?}");
    // Another robot at the right (-90 deg), surfaces 2 cm apart: ps5 reads the curve at 2 cm.
    let mut sim = Scene::new(3.0, 3.0)
        .robot(1.0, 1.0, 0.0)
        .robot(1.0, 1.0 - 2.0 * EPUCK_RADIUS - 0.02, 0.0)
        .sim(noiseless());
    sim.step(&mut Scripted::uniform(2, 0.0, 0.0));
    assert_close(
        sim.sensors().proximity(0)[5],
        proximity_response(0.02, 0.05),
        2e-4,
        "robot",
    );
}

#[test]
fn proximity_noise_stays_in_range() {
    let params = SimParams {
        proximity_noise: 0.1,
        ..noiseless()
    };
    let mut sim = Scene::new(3.0, 3.0)
        .wall(v(0.5, 1.0 + EPUCK_RADIUS), v(1.5, 1.2))
        .robot(1.0, 1.0, 0.0)
        .sim(params);
    let mut c = Scripted::uniform(1, 0.0, 0.0);
    let mut saw_noise = false;
    for _ in 0..50 {
        sim.step(&mut c);
        let p = sim.sensors().proximity(0);
        assert!(p.iter().all(|x| (0.0..=1.0).contains(x)));
        saw_noise |= p[4] > 0.0 && p[4] < 0.1;
    }
    assert!(saw_noise, "noise reaches a free sensor");
}

#[test]
fn camera_sees_objects_but_not_through_walls() {
    let seen = |scene: Scene| {
        let mut sim = scene.sim(noiseless());
        sim.step(&mut Scripted::uniform(1, 0.0, 0.0));
        sim.sensors().sightings(0).to_vec()
    };
    let base = Scene::new(3.0, 3.0).cylinder(v(1.3, 1.0), 0.1);
    let s = seen(base.clone().robot(1.0, 1.0, FRAC_PI_2));
    assert_eq!(s.len(), 1);
    assert_close(s[0].distance, 0.3, 1e-5, "distance");
    assert_close(
        s[0].bearing,
        -FRAC_PI_2,
        1e-5,
        "bearing (object to the right)",
    );
    let s = seen(
        base.clone()
            .wall(v(1.1, 0.5), v(1.15, 1.5))
            .robot(1.0, 1.0, 0.0),
    );
    assert!(s.is_empty(), "object behind a wall: {s:?}");
    let s = seen(
        Scene::new(3.0, 3.0)
            .cylinder(v(1.51, 1.0), 0.1)
            .robot(1.0, 1.0, 0.0),
    );
    assert!(s.is_empty(), "beyond 0.5 m");
    // Cylinders do not occlude each other.
    let s = seen(base.cylinder(v(1.45, 1.0), 0.05).robot(1.0, 1.0, 0.0));
    assert_eq!(s.len(), 2);
}

/// Robot 0 broadcasts its id byte at the ticks in `send_at`; nobody moves.
struct SendAt(Vec<u64>);

impl Controller for SendAt {
    fn step(&mut self, s: &SensorFrame, out: &mut ActuatorFrame) {
        out.left.fill(0.0);
        out.right.fill(0.0);
        out.broadcast.fill(None);
        if self.0.contains(&s.tick) {
            out.broadcast[0] = Payload::from_slice(&[7, 8]);
        }
    }
}

/// Per tick: robot 1's inbox, as (tick, sender, range, bearing, payload).
fn heard(scene: Scene, send_at: Vec<u64>, ticks: u64) -> Vec<(u64, RobotId, Real, Real, Vec<u8>)> {
    let mut sim = scene.sim(noiseless());
    let mut c = SendAt(send_at);
    let mut out = Vec::new();
    for _ in 0..ticks {
        sim.step(&mut c);
        let s = sim.sensors();
        for m in s.inbox(1) {
            out.push((
                s.tick,
                m.sender,
                m.range,
                m.bearing,
                m.payload.as_slice().to_vec(),
            ));
        }
    }
    out
}

#[test]
fn radio_range_latency_and_walls() {
    let pair = |dx: Real| {
        Scene::new(3.0, 3.0)
            .robot(1.0, 1.0, 0.0)
            .robot(1.0 + dx, 1.0, 0.0)
    };
    let h = heard(pair(0.49), vec![3], 8);
    assert_eq!(h.len(), 1, "{h:?}");
    let (tick, sender, range, bearing, payload) = &h[0];
    assert_eq!(*tick, 4, "sent at tick 3, received at tick 4");
    assert_eq!(*sender, RobotId(0));
    assert_close(*range, 0.49, 1e-5, "range");
    assert_close(bearing.abs(), PI, 1e-5, "sender behind");
    assert_eq!(payload, &vec![7, 8]);
    assert!(
        heard(pair(0.51), vec![3], 8).is_empty(),
        "0.51 m is out of range"
    );
    let walled = pair(0.4).wall(v(1.2, 0.5), v(1.25, 1.5));
    assert!(heard(walled, vec![3], 8).is_empty(), "a wall blocks");
    // Drop probability 1 loses everything.
    let mut sim = pair(0.3).sim(SimParams {
        rab_drop: 1.0,
        ..noiseless()
    });
    let mut c = SendAt((0..5).collect());
    for _ in 0..5 {
        sim.step(&mut c);
        assert!(sim.sensors().inbox(1).is_empty());
    }
}

#[test]
fn ground_reads_black_red_white() {
    let scene = Scene::new(4.0, 4.0)
        .paint(
            Rect {
                min: v(0.9, 0.9),
                max: v(1.1, 1.1),
            },
            0.0,
            PaintKind::Gateway,
        )
        .target(v(3.0, 3.0), 0.1);
    let mut sim = scene
        .clone()
        .robot(1.0 - 0.03, 1.0, 0.0) // ground sensors at x = 1.0, over black
        .robot(3.0 - 0.03, 3.0, 0.0) // over the red disk
        .robot(2.0, 2.0, 0.0) // white floor
        .sim(noiseless());
    sim.step(&mut Scripted::uniform(3, 0.0, 0.0));
    let s = sim.sensors();
    assert_eq!(s.ground(0), &[0.0, 0.0, 0.0]);
    assert!(s.on_gateway[0] && !s.on_target[0]);
    for g in s.ground(1) {
        assert_close(*g, 0.299, 1e-6, "red");
    }
    assert!(s.on_target[1] && !s.on_gateway[1]);
    assert_eq!(s.ground(2), &[1.0, 1.0, 1.0]);
    assert!(!s.on_target[2] && !s.on_gateway[2]);
    assert_eq!(sim.metrics()[1].search_tick, Some(0));
    assert_eq!(sim.metrics()[0].search_tick, None);
    // A robot half over the edge: the side sensor facing the paint reads black only.
    let mut sim = scene
        .robot(1.1 - 0.03 + 0.0, 1.1 - 0.0045, 0.0)
        .sim(noiseless());
    sim.step(&mut Scripted::uniform(1, 0.0, 0.0));
    assert_eq!(sim.sensors().ground(0), &[0.0, 0.0, 1.0]);
}

#[test]
fn gateway_crossings_rooms_and_learning_time() {
    let mut sim = Scene::new(4.0, 2.0)
        .rooms(&[
            (
                "L",
                Rect {
                    min: v(0.0, 0.0),
                    max: v(2.0, 2.0),
                },
            ),
            (
                "R",
                Rect {
                    min: v(2.0, 0.0),
                    max: v(4.0, 2.0),
                },
            ),
        ])
        .paint(
            Rect {
                min: v(1.9, 0.0),
                max: v(2.1, 2.0),
            },
            0.0,
            PaintKind::Gateway,
        )
        .robot(1.5, 1.0, 0.0)
        .sim(noiseless());
    let mut c = Scripted::uniform(1, 0.2, 0.2);
    c.knows_from[0] = Some(7);
    run_ticks(&mut sim, &mut c, 50);
    let m = &sim.metrics()[0];
    assert_eq!(m.gateway_crossings, 1);
    assert_eq!(m.learn_tick, Some(7));
    assert_eq!(m.learn_seconds(), Some(0.7));
    assert_eq!(m.rooms.len(), 2);
    assert_eq!(m.rooms[0], (0, fcmsim::sim::world_spec::RoomId(0)));
    // The centre reaches x = 2.0 after 0.5 m, i.e. 25 ticks.
    assert_eq!(m.rooms[1].1, fcmsim::sim::world_spec::RoomId(1));
    assert!((25..=26).contains(&m.rooms[1].0), "{:?}", m.rooms);
}

#[test]
fn robots_stop_at_walls_and_each_other() {
    let mut sim = Scene::new(3.0, 3.0)
        .wall(v(1.5, 0.0), v(1.6, 3.0))
        .robot(1.0, 1.0, 0.0)
        .robot(1.0, 2.0, 0.0)
        .robot(1.2, 2.0, PI)
        .sim(noiseless());
    let mut c = Scripted::uniform(3, 0.2, 0.2);
    run_ticks(&mut sim, &mut c, 60);
    assert!(
        sim.pose(0).pos.x <= 1.5 - EPUCK_RADIUS + 1e-5,
        "{:?}",
        sim.pose(0)
    );
    assert!(sim.pose(0).pos.x > 1.5 - EPUCK_RADIUS - 1e-3);
    let gap = sim.pose(1).pos.distance(sim.pose(2).pos);
    assert!(
        gap >= 2.0 * EPUCK_RADIUS - 1e-4,
        "head-on robots overlap: {gap}"
    );
}

fn to_start_frame(sim: &Sim, start: fcmsim::sim::Pose, r: usize) -> (Vec2, Real) {
    let p = sim.pose(r);
    let (s, c) = start.heading.sin_cos();
    let d = p.pos - start.pos;
    let local = Vec2::new(d.x * c + d.y * s, -d.x * s + d.y * c);
    let mut th = p.heading - start.heading;
    th = (th + PI).rem_euclid(2.0 * PI) - PI;
    (local, th)
}

#[test]
fn odometry_exact_without_error() {
    let scene = Scene::new(6.0, 6.0).robot(3.0, 3.0, 0.7);
    let start = scene.world().starts[0];
    let mut sim = scene.sim(noiseless());
    let mut c = Scripted::uniform(1, 0.1, 0.15);
    run_ticks(&mut sim, &mut c, 200);
    let (local, th) = to_start_frame(&sim, start, 0);
    let o = sim.odometry(0);
    assert!(
        Vec2::new(o.x, o.y).distance(local) < 1e-4,
        "{o:?} vs {local:?}"
    );
    let dth = ((o.heading - th + PI).rem_euclid(2.0 * PI) - PI).abs();
    assert!(dth < 1e-4, "heading {} vs {th}", o.heading);
}

#[test]
fn odometry_drifts_as_predicted_with_systematic_error() {
    let params = SimParams {
        odometry_error: 0.05,
        ..noiseless()
    };
    let scene = Scene::new(10.0, 10.0).robot(5.0, 5.0, 0.0);
    let start = scene.world().starts[0];
    let mut sim = Sim::new(
        scene.world(),
        params,
        rng::derive(42, &[rng::stream::NOISE]),
    );
    let (kl, kr, kb) = sim.odometry_factors(0);
    assert!((kl, kr, kb) != (1.0, 1.0, 1.0));
    for k in [kl, kr, kb] {
        assert!((0.95..=1.05).contains(&k), "{k}");
    }
    let (vl, vr) = (0.1, 0.12);
    let mut c = Scripted::uniform(1, vl, vr);
    run_ticks(&mut sim, &mut c, 300);
    let t = 30.0;
    let b = 0.053;
    let (tx, ty, tth) = arc(
        vl as f64 * kl as f64,
        vr as f64 * kr as f64,
        b * kb as f64,
        t,
    );
    let (ox, oy, oth) = arc(vl as f64, vr as f64, b, t);
    let (local, _) = to_start_frame(&sim, start, 0);
    assert!(
        (local.x as f64 - tx).abs() < 2e-3 && (local.y as f64 - ty).abs() < 2e-3,
        "truth {local:?} vs predicted ({tx}, {ty})"
    );
    let o = sim.odometry(0);
    assert!((o.x as f64 - ox).abs() < 2e-3 && (o.y as f64 - oy).abs() < 2e-3);
    let drift = ((tx - ox).powi(2) + (ty - oy).powi(2)).sqrt();
    let seen = Vec2::new(o.x, o.y).distance(local) as f64;
    assert!(drift > 0.01, "factors make a visible drift: {drift}");
    assert!(
        (seen - drift).abs() < 3e-3,
        "drift {seen} vs predicted {drift}"
    );
    let _ = (tth, oth);
}

#[test]
fn four_rooms_placement_respects_rules() {
    let spec = four_rooms_spec();
    let mut wrng = rng::derive(3, &[rng::stream::WORLD]);
    let world = World::build(&spec, 40, &mut wrng).expect("fits");
    assert_eq!(world.starts.len(), 40);
    assert_eq!(world.cylinders.len(), 16);
    let t = world.target.expect("target");
    assert_eq!(
        world.room_at(t.center),
        Some(fcmsim::sim::world_spec::RoomId(2))
    );
    for (i, c) in world.cylinders.iter().enumerate() {
        let room = world.room_at(c.center).expect("in a room");
        assert_eq!(room.0, c.blob.0, "object O{} in its room", c.blob.0 + 1);
        for w in &world.walls {
            let q = c.center.clamp(w.mins, w.maxs);
            assert!(q.distance(c.center) >= c.radius + 0.05 - 1e-5);
        }
        for d in &world.cylinders[i + 1..] {
            assert!(d.center.distance(c.center) >= c.radius + d.radius + 0.05 - 1e-5);
        }
        assert!(c.center.distance(t.center) >= t.radius + c.radius + 0.05 - 1e-5);
    }
    for (i, s) in world.starts.iter().enumerate() {
        assert_eq!(
            world.room_at(s.pos),
            Some(fcmsim::sim::world_spec::RoomId(0))
        );
        for o in &world.starts[i + 1..] {
            assert!(o.pos.distance(s.pos) >= 2.0 * EPUCK_RADIUS);
        }
    }
    // Same seed, same world.
    let mut again = rng::derive(3, &[rng::stream::WORLD]);
    let w2 = World::build(&spec, 40, &mut again).unwrap();
    assert_eq!(w2.starts, world.starts);
    assert_eq!(w2.cylinders, world.cylinders);
}

#[test]
fn placement_error_says_what_did_not_fit() {
    let mut spec = four_rooms_spec();
    spec.start = Rect {
        min: v(1.0, 6.0),
        max: v(1.3, 6.3),
    };
    let mut wrng = rng::derive(1, &[rng::stream::WORLD]);
    let err = World::build(&spec, 50, &mut wrng).unwrap_err();
    match &err {
        PlacementError::Robots {
            placed, requested, ..
        } => {
            assert_eq!(*requested, 50);
            assert!(*placed > 0 && *placed < 50, "{placed}");
        }
        e => panic!("unexpected {e:?}"),
    }
    assert!(err.to_string().contains("of 50"), "{err}");
    let mut spec = four_rooms_spec();
    spec.placements[0].count = 2000;
    let err = World::build(&spec, 1, &mut wrng).unwrap_err();
    assert!(
        matches!(err, PlacementError::Objects { ref blob, requested: 2000, .. } if blob == "O1")
    );
}

/// A 4 x 4 m arena with the target 0.5 m ahead of robot 0 (0.3 m to its edge) and robot 1
/// facing away from it.
fn crossing_scene() -> Scene {
    Scene::new(4.0, 4.0)
        .target(v(1.5, 1.0), 0.1)
        .robot(1.0, 1.0, 0.0)
        .robot(1.0, 3.0, PI)
}

#[test]
fn run_stops_by_rule_and_reports_censoring() {
    use fcmsim::sim::StopRule;
    // Robot 0 drives onto the target 0.3 m ahead, robot 1 drives away from it.
    let scene = crossing_scene();
    let mut c = Scripted::uniform(2, 0.1, 0.1);
    let mut sim = scene.sim(noiseless());
    let out = sim.run(&mut c, StopRule::FirstFound, 1000);
    assert!(out.completed);
    // Ground sensors are 3 cm ahead; the disk edge is at 1.4 m: 0.37 m at 0.01 m per tick.
    assert_eq!(out.metrics[0].search_tick, Some(out.ticks - 1));
    assert!(
        (36..=38).contains(&out.metrics[0].search_tick.unwrap()),
        "{out:?}"
    );
    assert_eq!(
        out.metrics[0].search_seconds(),
        Some(out.metrics[0].search_tick.unwrap() as f64 / 10.0)
    );
    assert_eq!(out.metrics[1].search_tick, None);
    let mut sim = scene.sim(noiseless());
    let out = sim.run(&mut c, StopRule::AllFound, 200);
    assert!(
        !out.completed,
        "robot 1 never finds it: censored at the cap"
    );
    assert_eq!(out.ticks, 200);
    assert_eq!(out.seconds(), 20.0);
    let mut sim = scene.sim(noiseless());
    let mut stop = Scripted::uniform(2, 0.1, 0.1);
    let out = sim.run(&mut stop, StopRule::Aggregated(1), 1000);
    assert!(out.completed && out.ticks < 50);
    let mut sim = scene.sim(noiseless());
    assert!(!sim.run(&mut stop, StopRule::Aggregated(2), 300).completed);
}

#[test]
fn stop_rules_agree_with_the_frame_and_metrics_every_tick() {
    use fcmsim::sim::StopRule;
    // Robot 0 drives across the target and off it again; robot 1 never reaches it.
    let scene = crossing_scene();
    let mut c = Scripted::uniform(2, 0.1, 0.1);
    let mut sim = scene.sim(noiseless());
    let (mut on, mut off_again) = (false, false);
    for _ in 0..120 {
        sim.step(&mut c);
        let on_now = sim.sensors().on_target.iter().filter(|&&b| b).count();
        let found = sim
            .metrics()
            .iter()
            .filter(|m| m.search_tick.is_some())
            .count();
        assert_eq!(sim.stop_met(StopRule::Aggregated(1)), on_now >= 1);
        assert!(sim.stop_met(StopRule::Aggregated(0)));
        assert_eq!(sim.stop_met(StopRule::FirstFound), found >= 1);
        assert_eq!(sim.stop_met(StopRule::AllFound), found == 2);
        on |= on_now > 0;
        off_again |= on && on_now == 0;
    }
    assert!(on && off_again, "the robot crossed the disk");
}

#[test]
fn gathered_counts_robots_on_the_target_and_in_radio_range_of_one() {
    use fcmsim::sim::StopRule;
    // Robot 0 stands on the target; robot 1 is 0.4 m from it (within the 0.5 m radio range),
    // robot 2 0.4 m beyond robot 1 (in range of robot 1 only), robot 3 far away.
    let scene = Scene::new(4.0, 4.0)
        .target(v(1.5, 1.0), 0.1)
        .robot(1.47, 1.0, 0.0)
        .robot(1.47, 1.4, 0.0)
        .robot(1.47, 1.8, 0.0)
        .robot(3.5, 3.5, 0.0);
    assert_eq!(SimParams::default().rab_range, 0.5);
    let mut still = Scripted::uniform(4, 0.0, 0.0);
    let mut sim = scene.sim(noiseless());
    sim.step(&mut still);
    assert_eq!(sim.sensors().on_target, vec![true, false, false, false]);
    assert!(sim.stop_met(StopRule::Gathered(1)));
    assert!(sim.stop_met(StopRule::Gathered(2)));
    assert!(
        !sim.stop_met(StopRule::Gathered(3)),
        "robot 2 hears robot 1 only"
    );
    assert!(!sim.stop_met(StopRule::Aggregated(2)));
    // Nobody on the target: nothing is gathered, however close the robots stand.
    let scene = Scene::new(4.0, 4.0)
        .target(v(3.0, 3.0), 0.1)
        .robot(1.0, 1.0, 0.0)
        .robot(1.0, 1.2, 0.0);
    let mut still = Scripted::uniform(2, 0.0, 0.0);
    let mut sim = scene.sim(noiseless());
    sim.step(&mut still);
    assert!(!sim.stop_met(StopRule::Gathered(1)));
    assert!(sim.stop_met(StopRule::Gathered(0)));
    let out = sim.run(&mut still, StopRule::Gathered(1), 50);
    assert!(!out.completed && out.ticks == 50);
}

#[test]
fn trace_rows_report_pose_and_commands() {
    let mut sim = Scene::new(4.0, 4.0)
        .robot(1.0, 1.0, 0.5)
        .robot(2.0, 2.0, -0.5)
        .sim(noiseless());
    let mut c = Scripted::uniform(2, 0.05, 9.0);
    let mut rows = Vec::new();
    sim.step_traced(&mut c, &mut |r| rows.push(*r));
    sim.step_traced(&mut c, &mut |r| rows.push(*r));
    assert_eq!(rows.len(), 4);
    assert_eq!((rows[0].tick, rows[0].robot), (0, RobotId(0)));
    assert_eq!((rows[3].tick, rows[3].robot), (1, RobotId(1)));
    assert_eq!((rows[1].x, rows[1].y, rows[1].heading), (2.0, 2.0, -0.5));
    assert_eq!(
        (rows[0].left, rows[0].right),
        (0.05, 0.2),
        "clamped command"
    );
    assert!(rows[2].x != 1.0, "second tick shows the moved pose");
}

#[test]
fn radio_noise_stays_within_bounds() {
    let mut sim = Scene::new(3.0, 3.0)
        .robot(1.0, 1.0, 0.0)
        .robot(1.3, 1.0, 0.0)
        .sim(SimParams {
            rab_range_noise: 0.01,
            rab_bearing_noise: 0.1,
            ..noiseless()
        });
    let mut c = SendAt((0..40).collect());
    let mut ranges = Vec::new();
    for _ in 0..40 {
        sim.step(&mut c);
        for m in sim.sensors().inbox(1) {
            assert!((m.range - 0.3).abs() <= 0.01 + 1e-6, "{}", m.range);
            assert!(PI - m.bearing.abs() <= 0.1 + 1e-5, "{}", m.bearing);
            ranges.push(m.range);
        }
    }
    assert_eq!(ranges.len(), 39);
    assert!(
        ranges.iter().any(|r| (r - 0.3).abs() > 1e-4),
        "noise is applied"
    );
}

#[test]
fn thousand_robots_in_the_office_world() {
    use fcmsim::sim::controllers::Braitenberg;
    use fcmsim::sim::testing::{office_grid, trial};
    let spec = office_grid(4, 4, 8.0, 4);
    assert_eq!((spec.size.x, spec.size.y), (32.0, 32.0));
    let mut sim = trial(&spec, 1000, SimParams::default(), 5).expect("1000 robots fit");
    let mut c = Braitenberg::default();
    run_ticks(&mut sim, &mut c, 20);
    let pos = sim.positions();
    assert!(
        pos.iter()
            .all(|p| p.x > 0.0 && p.x < 32.0 && p.y > 0.0 && p.y < 32.0)
    );
    assert_eq!(sim.world().cylinders.len(), 64);
}
