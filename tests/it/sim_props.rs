//! Property test: random wheel commands never push robots into obstacles or each other, and
//! never produce a non-finite number.

use fcmsim::math::{Real, Vec2};
use fcmsim::rng;
use fcmsim::sim::Sim;
use fcmsim::sim::controllers::RandomWheels;
use fcmsim::sim::params::EPUCK_RADIUS;
use fcmsim::sim::testing::Scene;
use fcmsim::sim::{SimParams, World};
use proptest::prelude::*;

/// Allowed penetration into walls and cylinders, m (float rounding of the projection).
const STATIC_TOL: Real = 1e-5;
/// Allowed robot-robot overlap after contact resolution, m (24 random cases passed at this bound).
const ROBOT_TOL: Real = 1e-4;

fn scene(robots: usize) -> World {
    let mut s = Scene::new(2.0, 2.0)
        .wall(Vec2::new(0.9, 0.4), Vec2::new(1.1, 1.2))
        .wall(Vec2::new(0.2, 1.5), Vec2::new(0.6, 1.55))
        .cylinder(Vec2::new(0.4, 0.5), 0.1)
        .cylinder(Vec2::new(1.5, 1.5), 0.15);
    for i in 0..robots {
        let x = 0.15 + 0.1 * (i % 6) as Real;
        let y = 0.9 + 0.1 * (i / 6) as Real;
        s = s.robot(x, y, i as Real);
    }
    s.world()
}

#[track_caller]
fn check(sim: &Sim, tick: u64) {
    let w = sim.world();
    let pos = sim.positions();
    for (i, p) in pos.iter().enumerate() {
        assert!(
            p.is_finite()
                && sim.directions()[i].is_finite()
                && (sim.directions()[i].length() - 1.0).abs() < 1e-5,
            "non-finite at tick {tick}"
        );
        let o = sim.odometry(i);
        assert!(o.x.is_finite() && o.y.is_finite() && o.heading.is_finite());
        for b in &w.walls {
            let q = p.clamp(b.mins, b.maxs);
            let d = q.distance(*p);
            assert!(
                d >= EPUCK_RADIUS - STATIC_TOL,
                "robot {i} in wall {b:?} by {} at tick {tick}",
                EPUCK_RADIUS - d
            );
        }
        for c in &w.cylinders {
            let d = c.center.distance(*p);
            assert!(
                d >= EPUCK_RADIUS + c.radius - STATIC_TOL,
                "robot {i} in cylinder at {tick}"
            );
        }
        for (j, q) in pos.iter().enumerate().skip(i + 1) {
            let d = p.distance(*q);
            assert!(
                d >= 2.0 * EPUCK_RADIUS - ROBOT_TOL,
                "robots {i},{j} overlap by {} at tick {tick}",
                2.0 * EPUCK_RADIUS - d
            );
        }
    }
    for x in &sim.sensors().proximity {
        assert!(x.is_finite() && (0.0..=1.0).contains(x));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    #[test]
    fn random_wheels_never_overlap(seed in any::<u64>(), robots in 2usize..18, hold in 1u32..20) {
        let mut sim = Sim::new(scene(robots), SimParams::default(), rng::derive(seed, &[2]));
        let mut c = RandomWheels::new(robots, hold, 0.3, rng::derive(seed, &[3]));
        for t in 0..10_000 {
            sim.step(&mut c);
            check(&sim, t);
        }
    }
}
