//! The simulation loop allocates nothing per tick once its buffers have grown.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use fcmsim::sim::SimParams;
use fcmsim::sim::controllers::Braitenberg;
use fcmsim::sim::testing::{four_rooms_spec, trial};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    let before = ALLOCS.load(Ordering::Relaxed);
    let mut rows = 0u64;
    for _ in 0..500 {
        sim.step_traced(&mut c, &mut |_| rows += 1);
    }
    let after = ALLOCS.load(Ordering::Relaxed);
    assert_eq!(rows, 500 * 40);
    assert_eq!(after - before, 0, "allocations during 500 ticks");
}
