//! The simulation loop allocates nothing per tick once its buffers have grown.

use fcmsim::sim::SimParams;
use fcmsim::sim::controllers::Braitenberg;
use fcmsim::sim::testing::{four_rooms_spec, trial};

use crate::counting::allocations;

#[test]
fn steps_do_not_allocate_after_warm_up() {
    let params = SimParams {
        proximity_noise: 0.05,
        rab_drop: 0.2,
        rab_range_noise: 0.01,
        rab_bearing_noise: 0.05,
        odometry_error: 0.05,
        ..SimParams::default()
    };
    let mut sim = trial(&four_rooms_spec(), 40, params, 9).expect("placement");
    let mut c = Braitenberg {
        chatter: true,
        ..Braitenberg::default()
    };
    for _ in 0..5 {
        sim.step(&mut c);
    }
    let before = allocations();
    let mut rows = 0u64;
    for _ in 0..500 {
        sim.step_traced(&mut c, &mut |_| rows += 1);
    }
    let after = allocations();
    assert_eq!(rows, 500 * 40);
    assert_eq!(after - before, 0, "allocations during 500 ticks");
}
