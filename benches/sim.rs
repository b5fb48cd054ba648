//! Simulator throughput: robot-ticks per second with every sensor and the radio in use.
//!
//! `cargo bench --bench sim` prints a summary table (60 simulated seconds per size, memory
//! per robot from buffer capacities), then divan's per-tick timings with item throughput.

use divan::Bencher;
use divan::counter::ItemsCount;
use fcmsim::sim::bench::{BenchFigures, bench_run};
use fcmsim::sim::controllers::Braitenberg;
use fcmsim::sim::testing::{four_rooms_spec, office_grid, trial};
use fcmsim::sim::{Sim, SimParams};

fn print(f: &BenchFigures) {
    println!(
        "{:<14} {:>5} robots {:>6} ticks  {:>7.1} ns/robot-tick (best block {:>6.1})  {:>6.2} M robot-ticks/s  {:>6.0} B/robot  world {} B  {:.1} contact rounds/tick",
        f.world,
        f.robots,
        f.ticks,
        f.ns_per_robot_tick,
        f.best_block_ns_per_robot_tick,
        f.robot_ticks_per_second / 1e6,
        f.bytes_per_robot,
        f.world_bytes,
        f.contact_rounds_per_tick
    );
}

fn sim_for(office: bool, robots: usize) -> Sim {
    let spec = if office {
        office_grid(4, 4, 8.0, 4)
    } else {
        four_rooms_spec()
    };
    trial(&spec, robots, SimParams::default(), 1).expect("placement")
}

fn chatter() -> Braitenberg {
    Braitenberg {
        chatter: true,
        ..Braitenberg::default()
    }
}

/// One tick of 40 robots in the four-room world.
#[divan::bench]
fn four_rooms_40(b: Bencher) {
    let mut sim = sim_for(false, 40);
    let mut c = chatter();
    sim.step(&mut c);
    b.counter(ItemsCount::new(40usize))
        .bench_local(|| sim.step(&mut c));
}

/// One tick of N robots in the 32 x 32 m office world.
#[divan::bench(args = [1, 10, 40, 160, 1000])]
fn office_32m(b: Bencher, robots: usize) {
    let mut sim = sim_for(true, robots);
    let mut c = chatter();
    sim.step(&mut c);
    b.counter(ItemsCount::new(robots))
        .bench_local(|| sim.step(&mut c));
}

fn main() {
    println!("summary (bench_run, Braitenberg with radio chatter, 60 simulated s, one thread):");
    match bench_run(&four_rooms_spec(), 40, 60, 1) {
        Ok(f) => print(&f),
        Err(e) => println!("four_rooms: {e}"),
    }
    let office = office_grid(4, 4, 8.0, 4);
    for n in [1, 10, 40, 160, 1000] {
        match bench_run(&office, n, 60, 1) {
            Ok(f) => print(&f),
            Err(e) => println!("office: {e}"),
        }
    }
    divan::main();
}
