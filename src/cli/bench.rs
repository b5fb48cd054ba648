//! `fcmsim bench`: simulation speed of the full pipeline (a compiled graph with its knowledge
//! and the full sensor suite), per robot-tick, on one thread.
//!
//! Either a built-in workload (`--preset`; its sources are built into the binary, so the
//! command works from any folder) or any graph and world (`--graph FILE --world FILE`, checked
//! and set up exactly as `fcmsim sim` does, with the same diagnostics). Trials are started as
//! an experiment starts them ([`trial::Prepared::start_for_results`]), so the figure is the
//! one `fcmsim run` pays per robot-tick.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};

use crate::check;
use crate::cli::file_io;
use crate::cli::load::{self, graph_name, own_items, world_name};
use crate::cli::outcome::{CmdResult, Failure, Format, OK, parse_settings};
use crate::cli::sim::{condition, prepare};
use crate::diag::Span;
use crate::experiment::schema::{Condition, KnowledgeChoice, Stop};
use crate::experiment::trial;

const SOURCES: &[(&str, &str)] = &[
    (
        "graphs/semantic_search.fcm",
        include_str!("../../graphs/semantic_search.fcm"),
    ),
    (
        "graphs/learning_search.fcm",
        include_str!("../../graphs/learning_search.fcm"),
    ),
    (
        "graphs/behaviours.fcm",
        include_str!("../../graphs/behaviours.fcm"),
    ),
    (
        "worlds/four_rooms.world",
        include_str!("../../worlds/four_rooms.world"),
    ),
    (
        "worlds/learning.world",
        include_str!("../../worlds/learning.world"),
    ),
];

/// A built-in workload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// The study's four rooms (10 x 10 m), one-to-one layout, semantic search with prior
    /// knowledge (no messages; IR noise 0.05, the simulator's default and the experiments').
    FourRooms,
    /// A 32 x 32 m office of 4 x 4 rooms (8 m each, 4 objects per room), semantic search
    /// without a knowledge table.
    Office,
    /// The study's learning swarm (experiment e4): four rooms, learning search with the
    /// `learned` model, IR noise 0.05; robots that know relay their objects every tick.
    LearningSwarm,
}

impl Preset {
    fn describe(self) -> &'static str {
        match self {
            Preset::FourRooms => "four_rooms (10 x 10 m), semantic_search, prior one_to_one",
            Preset::Office => "office (32 x 32 m, 16 rooms), semantic_search, no knowledge",
            Preset::LearningSwarm => {
                "four_rooms (10 x 10 m), learning_search, learned (e4: relaying, IR noise 0.05)"
            }
        }
    }
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Swarm size.
    #[arg(long, default_value_t = 40)]
    robots: u32,
    /// Simulated seconds (the first tick, which grows buffers, is not timed). Default 600;
    /// 6000 for the learning swarm, whose robots relay only once they know (at 600 s few do).
    #[arg(long)]
    seconds: Option<u32>,
    /// Built-in workload, when no --graph and --world are given.
    #[arg(long, value_enum, alias = "arena", default_value_t = Preset::FourRooms)]
    preset: Preset,
    /// The .fcm file with the controller to measure (with --world).
    #[arg(
        long,
        value_name = "FILE",
        requires = "world",
        conflicts_with = "preset"
    )]
    graph: Option<PathBuf>,
    /// The .world file to measure in (with --graph).
    #[arg(long, value_name = "FILE", requires = "graph")]
    world: Option<PathBuf>,
    /// The graph to run, when the graph file has several.
    #[arg(long, requires = "graph")]
    graph_name: Option<String>,
    /// The world to run in, when the world file has several.
    #[arg(long, requires = "world")]
    world_name: Option<String>,
    /// The object layout (default: the world's first).
    #[arg(long, requires = "world")]
    layout: Option<String>,
    /// Knowledge table by name (default: none).
    #[arg(long, requires = "graph")]
    knowledge: Option<String>,
    /// Override a constant or a simulator parameter, as in an experiment (`sim.NAME=VALUE`,
    /// `avoid.w=-0.4 m/s`); repeatable; with a preset too.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    overrides: Vec<String>,
    /// Seed of the trial (placement, noise, controller).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Runs of the same trial; the figures are those of the median run (the fastest one is
    /// printed too). Several runs make the figure robust to a busy machine.
    #[arg(long, default_value_t = 1)]
    repeat: u32,
    /// Output format (json keys: workload, robots, ticks, wall_s, robot_ticks_per_s,
    /// ns_per_robot_tick, repeats, best_ns_per_robot_tick, sim_bytes_per_robot,
    /// messages_per_robot_tick, cpu_s, cpu_ns_per_robot_tick, best_cpu_ns_per_robot_tick;
    /// the CPU keys are null where the platform has no per-thread CPU clock).
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

impl BenchArgs {
    pub fn run(self) -> CmdResult {
        if self.robots == 0 || self.seconds == Some(0) || self.repeat == 0 {
            return Err(Failure::usage(
                "--robots, --seconds and --repeat must be at least 1",
            ));
        }
        let (prepared, workload) = match (&self.graph, &self.world) {
            (Some(g), Some(w)) => self.files(g, w)?,
            _ => self.built_in()?,
        };
        let ticks = prepared.max_ticks.max(1);
        let mut walls = Vec::with_capacity(self.repeat as usize);
        let mut cpus = Vec::with_capacity(self.repeat as usize);
        let mut bytes = 0.0;
        let mut messages = 0u64;
        for _ in 0..self.repeat {
            let (mut sim, mut controller) = prepared
                .start_for_results(self.seed)
                .map_err(|e| Failure::failed(e.to_string()))?;
            // One warm-up tick grows the variable-length buffers before timing.
            sim.step(&mut controller);
            let (t0, c0) = (Instant::now(), thread_cpu_seconds());
            for _ in 1..ticks {
                sim.step(&mut controller);
            }
            walls.push(t0.elapsed().as_secs_f64());
            if let (Some(c0), Some(c1)) = (c0, thread_cpu_seconds()) {
                cpus.push(c1 - c0);
            }
            bytes = sim.heap_bytes() as f64 / self.robots as f64;
            // Messages delivered on the last tick: the radio load at the end of the run.
            messages = sim.sensors().messages.items.len() as u64;
        }
        walls.sort_by(f64::total_cmp);
        cpus.sort_by(f64::total_cmp);
        let wall = walls[walls.len() / 2];
        // Every run has a CPU time or none does (the clock exists or not).
        let cpu = cpus.get(cpus.len() / 2).copied();
        let robot_ticks = (ticks - 1) * self.robots as u64;
        let ns_of = |w: f64| w * 1e9 / robot_ticks.max(1) as f64;
        let per_s = robot_ticks as f64 / wall.max(1e-12);
        let ns = ns_of(wall);
        let best = ns_of(walls[0]);
        let (cpu_ns, best_cpu_ns) = (cpu.map(ns_of), cpus.first().copied().map(ns_of));
        let per_robot = messages as f64 / self.robots as f64;
        match self.format {
            Format::Json => println!(
                "{}",
                serde_json::json!({
                    "workload": workload, "robots": self.robots, "ticks": ticks, "wall_s": wall,
                    "robot_ticks_per_s": per_s, "ns_per_robot_tick": ns,
                    "repeats": self.repeat, "best_ns_per_robot_tick": best,
                    "sim_bytes_per_robot": bytes, "messages_per_robot_tick": per_robot,
                    "cpu_s": cpu, "cpu_ns_per_robot_tick": cpu_ns,
                    "best_cpu_ns_per_robot_tick": best_cpu_ns,
                })
            ),
            Format::Human => {
                println!("workload            {workload}");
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
                if let (Some(cpu), Some(cpu_ns), Some(best_cpu_ns)) = (cpu, cpu_ns, best_cpu_ns) {
                    println!("CPU time            {cpu:.3} s{runs}");
                    println!("CPU ns / robot-tick {cpu_ns:.1}");
                    if self.repeat > 1 {
                        println!("least CPU run       {best_cpu_ns:.1} ns per robot-tick");
                    }
                }
                println!("messages / robot    {per_robot:.2} received on the last tick");
                println!("sim memory / robot  {bytes:.0} bytes");
            }
        }
        Ok(OK)
    }

    /// A preset's condition over the built-in sources.
    fn built_in(&self) -> Result<(trial::Prepared, String), Failure> {
        let (graph, knowledge, mut overrides) = match self.preset {
            Preset::FourRooms | Preset::Office => (
                "semantic_search",
                KnowledgeChoice::Prior("one_to_one".into()),
                BTreeMap::new(),
            ),
            Preset::LearningSwarm => (
                "learning_search",
                KnowledgeChoice::Learned("learned".into()),
                // As in experiments/e4-learning-swarms.ron.
                [("sim.proximity_noise".to_string(), "0.05".to_string())].into(),
            ),
        };
        overrides.extend(parse_settings(&self.overrides)?);
        let roots = [
            PathBuf::from(format!("graphs/{graph}.fcm")),
            PathBuf::from("worlds/four_rooms.world"),
            PathBuf::from("worlds/learning.world"),
        ];
        let checked = load::builtin(SOURCES, &roots);
        if checked.has_errors() {
            file_io::print_diagnostics(
                &checked.diagnostics,
                checked.sources(),
                Format::Human,
                false,
            );
            return Err(Failure::failed(
                "the built-in benchmark sources have errors",
            ));
        }
        let condition = Condition {
            name: "bench".into(),
            graph: graph.into(),
            world: "four_rooms".into(),
            layout: Some("one_to_one".into()),
            knowledge,
            robots: self.robots,
            start: None,
            stop: Stop::AllFound,
            max_ticks: self.ticks(),
            overrides,
            span: Span::default(),
        };
        let mut prepared = prepare(&checked, &condition)?;
        if self.preset == Preset::Office {
            prepared.world = check::WorldModel {
                spec: crate::sim::testing::office_grid(4, 4, 8.0, 4),
                random: Vec::new(),
            };
            prepared.knowledge = None;
        }
        let mut workload = self.preset.describe().to_string();
        for o in &self.overrides {
            workload.push_str(&format!(", {o}"));
        }
        Ok((prepared, workload))
    }

    /// The condition of `--graph FILE --world FILE`, as `fcmsim sim` builds it.
    fn files(&self, g: &Path, w: &Path) -> Result<(trial::Prepared, String), Failure> {
        let checked = load::checked_or_fail(&[g.to_path_buf(), w.to_path_buf()])?;
        let graph = load::choose(
            "graph",
            "--graph-name",
            self.graph_name.clone(),
            own_items(&checked, g, graph_name),
            g,
        )?;
        let world = load::choose(
            "world",
            "--world-name",
            self.world_name.clone(),
            own_items(&checked, w, world_name),
            w,
        )?;
        let cond = condition(
            &checked,
            &graph,
            &world,
            self.layout.clone(),
            self.knowledge.as_deref(),
            self.robots,
            Stop::AllFound,
            self.seconds() as f64,
            &self.overrides,
        )?;
        let prepared = prepare(&checked, &cond)?;
        if self.knowledge.is_none() && prepared.plan.knowledge().any(|(_, k)| !k.learn) {
            eprintln!(
                "warning: graph `{graph}` has an hmm(prior) node and no --knowledge was given: the node estimates nothing"
            );
        }
        let mut workload = format!("{world} ({}), {graph}", file_io::display(w));
        if let Some(k) = &self.knowledge {
            workload.push_str(&format!(", knowledge {k}"));
        }
        for o in &self.overrides {
            workload.push_str(&format!(", {o}"));
        }
        Ok((prepared, workload))
    }

    fn seconds(&self) -> u32 {
        let preset = self.graph.is_none() && self.preset == Preset::LearningSwarm;
        self.seconds.unwrap_or(if preset { 6000 } else { 600 })
    }

    fn ticks(&self) -> u64 {
        self.seconds() as u64 * crate::math::TICKS_PER_SECOND as u64
    }
}

/// CPU time of the calling thread, in seconds; `None` where the platform has no such clock.
///
/// NOTE: the wall time of the stepping loop also counts the time the thread waited while
/// other processes of the machine ran; its CPU time does not. On an idle machine the two
/// agree. Neither sees a virtual machine's host giving the core to other guests (measured
/// here: CPU time equal to wall time in runs 50% slower than others of the same binary), so
/// on a VM compare binaries in interleaved rounds, or count instructions.
#[cfg(unix)]
fn thread_cpu_seconds() -> Option<f64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `clock_gettime` writes one `timespec` through a valid pointer to a local and
    // reads nothing else; a failure returns -1 and leaves `ts` unread.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}

#[cfg(not(unix))]
fn thread_cpu_seconds() -> Option<f64> {
    None
}
