//! `fcmsim bench`: simulation speed of the full pipeline (the study's semantic-search graph,
//! compiled, with the HMM node and the full sensor suite) in the four-room world.
//!
//! The sources are built into the binary, so the command works from any folder.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};

use crate::check;
use crate::cli::base::{CmdResult, Failure, Format, OK};
use crate::cli::files;
use crate::cli::load;
use crate::diag::Span;
use crate::experiment::spec::{Condition, KnowledgeChoice, Stop};
use crate::experiment::trial;

const SOURCES: &[(&str, &str)] = &[
    (
        "graphs/semantic_search.fcm",
        include_str!("../../graphs/semantic_search.fcm"),
    ),
    (
        "graphs/behaviours.fcm",
        include_str!("../../graphs/behaviours.fcm"),
    ),
    (
        "worlds/four_rooms.world",
        include_str!("../../worlds/four_rooms.world"),
    ),
];

/// Which arena to measure in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Arena {
    /// The study's four rooms (10 x 10 m), one-to-one layout, prior knowledge.
    FourRooms,
    /// A 32 x 32 m office of 4 x 4 rooms (8 m each, 4 objects per room), no knowledge table.
    Office,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Swarm size.
    #[arg(long, default_value_t = 40)]
    robots: u32,
    /// Simulated seconds (the first tick, which grows buffers, is not timed).
    #[arg(long, default_value_t = 600)]
    seconds: u32,
    /// Arena.
    #[arg(long, value_enum, default_value_t = Arena::FourRooms)]
    arena: Arena,
    /// Seed of the placement.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Runs of the same trial; the figures are those of the median run (the fastest one is
    /// printed too). Several runs make the figure robust to a busy machine.
    #[arg(long, default_value_t = 1)]
    repeat: u32,
    /// Output format (json keys: robots, ticks, wall_s, robot_ticks_per_s, ns_per_robot_tick).
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

impl BenchArgs {
    pub fn run(self) -> CmdResult {
        if self.robots == 0 || self.seconds == 0 || self.repeat == 0 {
            return Err(Failure::usage(
                "--robots, --seconds and --repeat must be at least 1",
            ));
        }
        let roots = [
            PathBuf::from("graphs/semantic_search.fcm"),
            PathBuf::from("worlds/four_rooms.world"),
        ];
        let checked = load::builtin(SOURCES, &roots);
        if checked.has_errors() {
            files::print_diagnostics(
                &checked.diagnostics,
                checked.sources(),
                Format::Human,
                false,
            );
            return Err(Failure::failed(
                "the built-in benchmark sources have errors",
            ));
        }
        let ticks = self.seconds as u64 * crate::math::TICKS_PER_SECOND as u64;
        let condition = Condition {
            name: "bench".into(),
            graph: "semantic_search".into(),
            world: "four_rooms".into(),
            layout: Some("one_to_one".into()),
            knowledge: KnowledgeChoice::Prior("one_to_one".into()),
            robots: self.robots,
            start: None,
            stop: Stop::AllFound,
            max_ticks: ticks,
            overrides: Default::default(),
            span: Span::default(),
        };
        let mut prepared = trial::prepare(&checked, &condition, Span::default()).map_err(|d| {
            files::print_diagnostics(&d, checked.sources(), Format::Human, false);
            Failure::failed("the benchmark cannot be set up")
        })?;
        let world_name = match self.arena {
            Arena::FourRooms => "four_rooms (10 x 10 m)".to_string(),
            Arena::Office => {
                prepared.world = check::WorldModel {
                    spec: crate::sim::testing::office_grid(4, 4, 8.0, 4),
                    random: Vec::new(),
                };
                prepared.knowledge = None;
                "office (32 x 32 m, 16 rooms)".to_string()
            }
        };
        let mut walls = Vec::with_capacity(self.repeat as usize);
        let mut bytes = 0.0;
        for _ in 0..self.repeat {
            let (mut sim, mut controller) = prepared
                .start(self.seed)
                .map_err(|e| Failure::failed(e.to_string()))?;
            // One warm-up tick grows the variable-length buffers before timing.
            sim.step(&mut controller);
            let t0 = Instant::now();
            for _ in 1..ticks {
                sim.step(&mut controller);
            }
            walls.push(t0.elapsed().as_secs_f64());
            bytes = sim.heap_bytes() as f64 / self.robots as f64;
        }
        walls.sort_by(f64::total_cmp);
        let wall = walls[walls.len() / 2];
        let robot_ticks = (ticks - 1) * self.robots as u64;
        let ns_of = |w: f64| w * 1e9 / robot_ticks.max(1) as f64;
        let per_s = robot_ticks as f64 / wall.max(1e-12);
        let ns = ns_of(wall);
        let best = ns_of(walls[0]);
        match self.format {
            Format::Json => println!(
                "{}",
                serde_json::json!({
                    "world": world_name, "robots": self.robots, "ticks": ticks, "wall_s": wall,
                    "robot_ticks_per_s": per_s, "ns_per_robot_tick": ns,
                    "repeats": self.repeat, "best_ns_per_robot_tick": best,
                    "sim_bytes_per_robot": bytes,
                })
            ),
            Format::Human => {
                println!("world               {world_name}");
                println!("controller          semantic_search (compiled), full sensor suite");
                println!("robots              {}", self.robots);
                println!("ticks               {ticks}");
                let runs = if self.repeat > 1 {
                    format!(" (median of {} runs)", self.repeat)
                } else {
                    String::new()
                };
                println!("wall time           {wall:.3} s{runs}");
                println!("robot-ticks per s   {:.3} million", per_s / 1e6);
                println!("ns per robot-tick   {ns:.1}");
                if self.repeat > 1 {
                    println!("fastest run         {best:.1} ns per robot-tick");
                }
                println!("sim memory / robot  {bytes:.0} bytes");
            }
        }
        Ok(OK)
    }
}
