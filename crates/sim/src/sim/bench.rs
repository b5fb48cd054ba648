//! Throughput measurement of the simulator (used by `benches/sim.rs` and `fcmsim bench`).

use std::time::Instant;

use crate::sim::controllers::Braitenberg;
use crate::sim::params::SimParams;
use crate::sim::testing::trial;
use crate::sim::world::PlacementError;
use crate::sim::world_spec::WorldSpec;

/// Ticks per timed block for the best-block figure.
pub const BLOCK_TICKS: u64 = 10;

/// Figures of one benchmark run.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchFigures {
    pub world: String,
    pub robots: usize,
    pub ticks: u64,
    /// Wall-clock time of the stepping loop, s (world building excluded).
    pub elapsed: f64,
    pub robot_ticks_per_second: f64,
    pub ns_per_robot_tick: f64,
    /// The same, over the fastest block of [`BLOCK_TICKS`] ticks (robust to preemption on
    /// a loaded machine), ns.
    pub best_block_ns_per_robot_tick: f64,
    /// Heap bytes of the trial's per-robot buffers divided by the robot count.
    pub bytes_per_robot: f64,
    /// Heap bytes of the static world (walls, cylinders, paint, grid lists).
    pub world_bytes: usize,
    /// Mean contact-resolution rounds per tick.
    pub contact_rounds_per_tick: f64,
}

/// Runs `robots` robots with the chattering [`Braitenberg`] controller (every sensor and the
/// radio in use) for `seconds` simulated seconds in `spec`, seed `seed`, on this thread.
pub fn bench_run(
    spec: &WorldSpec,
    robots: usize,
    seconds: u32,
    seed: u64,
) -> Result<BenchFigures, PlacementError> {
    let params = SimParams::default();
    let ticks = seconds as u64 * params.ticks_per_second as u64;
    let mut sim = trial(spec, robots, params, seed)?;
    let mut c = Braitenberg {
        chatter: true,
        ..Braitenberg::default()
    };
    // One warm-up tick grows the variable-length buffers before timing.
    sim.step(&mut c);
    let t0 = Instant::now();
    let mut best = f64::INFINITY;
    let mut done = 1;
    while done < ticks {
        let block = BLOCK_TICKS.min(ticks - done);
        let b0 = Instant::now();
        for _ in 0..block {
            sim.step(&mut c);
        }
        best = best.min(b0.elapsed().as_secs_f64() * 1e9 / (block * robots.max(1) as u64) as f64);
        done += block;
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let rt = (ticks.saturating_sub(1) * robots as u64) as f64;
    Ok(BenchFigures {
        world: spec.name.clone(),
        robots,
        ticks,
        elapsed,
        robot_ticks_per_second: rt / elapsed.max(1e-12),
        ns_per_robot_tick: elapsed * 1e9 / rt.max(1.0),
        best_block_ns_per_robot_tick: best,
        bytes_per_robot: sim.heap_bytes() as f64 / robots.max(1) as f64,
        world_bytes: sim.world().heap_bytes(),
        contact_rounds_per_tick: sim.contact_rounds() as f64 / ticks.max(1) as f64,
    })
}
