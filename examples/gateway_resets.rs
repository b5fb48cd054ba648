//! What the gateway reset does to robots that believe they are in the target room (issue 28,
//! e5; `docs/fidelity.md` section 4): every trial of an e5-like condition run as
//! `fcmsim run` runs it (same seeds), counting per trial, over robots that have not yet found
//! the target:
//!
//! - `ds_R3`: robot-seconds in detailed search inside the target room, and `ds_all` anywhere;
//! - `ends`: ends of a detailed search inside the target room because the estimate left the
//!   target room (a collision escape, after which it resumes, is not one), split by what the
//!   estimate became on that tick: `cleared` (no estimate: the gateway reset), `other`
//!   (another room: an object or a more confident neighbour);
//! - `edges`: rising edges of `on_gateway` while the estimate is the target room, split by
//!   where the robot is once off the paint: `exit` (another room than before the paint) or
//!   `touch` (the same room: it touched the paint and turned back), `in_R3` (the robot was
//!   in the target room before the paint, whatever followed) and `touch_R3` (of those, the
//!   touches).
//!
//! ```text
//! cargo run --release --example gateway_resets -- --graph room_sharing --condition sharing \
//!     [--seed 2026] [--trials 200] [--source graphs/room_sharing.fcm ...] [--set PATH=VALUE ...]
//! ```
//!
//! The condition is e5's (`experiments/e5-room-sharing.ron`): world `four_rooms`, layout
//! `one_to_one`, prior knowledge `one_to_one`, 10 robots, until all found, cap 100000 s, IR
//! noise 0.05; `--condition` is the name the trial seeds derive from (`sharing`,
//! `no-sharing`). Sources default to the repository's `graphs/semantic_search.fcm`,
//! `graphs/room_sharing.fcm` and `worlds/four_rooms.world`. It prints one line per trial and
//! the totals, and checks the first trial's search times against `Prepared::run` of its seed.

use std::path::{Path, PathBuf};

use fcmsim::check;
use fcmsim::experiment::runner::trial_seed;
use fcmsim::experiment::schema::{Condition, KnowledgeChoice, Stop};
use fcmsim::experiment::trial::prepare;

struct Args {
    graph: String,
    condition: String,
    seed: u64,
    trials: u32,
    first: u32,
    sources: Vec<PathBuf>,
    overrides: Vec<(String, String)>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        graph: String::new(),
        condition: String::new(),
        seed: 2026,
        trials: 200,
        first: 0,
        sources: Vec::new(),
        overrides: vec![("sim.proximity_noise".into(), "0.05".into())],
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut v = || it.next().ok_or(format!("{k} needs a value"));
        let num = |s: String| s.parse::<u64>().map_err(|e| format!("{k}: {e}"));
        match k.as_str() {
            "--graph" => a.graph = v()?,
            "--condition" => a.condition = v()?,
            "--seed" => a.seed = num(v()?)?,
            "--trials" => a.trials = num(v()?)? as u32,
            "--first" => a.first = num(v()?)? as u32,
            "--source" => a.sources.push(PathBuf::from(v()?)),
            "--set" => {
                let s = v()?;
                let (p, x) = s.split_once('=').ok_or(format!("--set {s}: PATH=VALUE"))?;
                a.overrides.retain(|(q, _)| q != p);
                a.overrides.push((p.into(), x.into()));
            }
            _ => {
                return Err(format!(
                    "unknown argument `{k}` (see the file's doc comment)"
                ));
            }
        }
    }
    if a.graph.is_empty() || a.condition.is_empty() {
        return Err("give --graph and --condition".into());
    }
    if a.sources.is_empty() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        a.sources = [
            "graphs/semantic_search.fcm",
            "graphs/room_sharing.fcm",
            "worlds/four_rooms.world",
        ]
        .iter()
        .map(|f| root.join(f))
        .collect();
    }
    Ok(a)
}

#[derive(Default, Clone, Copy)]
struct Counts {
    ticks: u64,
    ds_r3: u64,
    ds_all: u64,
    ends: u64,
    cleared: u64,
    other: u64,
    edges: u64,
    exit: u64,
    touch: u64,
    in_r3: u64,
    touch_r3: u64,
}

impl Counts {
    fn add(&mut self, o: &Counts) {
        self.ticks += o.ticks;
        self.ds_r3 += o.ds_r3;
        self.ds_all += o.ds_all;
        self.ends += o.ends;
        self.cleared += o.cleared;
        self.other += o.other;
        self.edges += o.edges;
        self.exit += o.exit;
        self.touch += o.touch;
        self.in_r3 += o.in_r3;
        self.touch_r3 += o.touch_r3;
    }
    fn line(&self) -> String {
        format!(
            "ds_R3 {:.1}% ds_all {:.1}% ends {} cleared {} other {} edges {} exit {} touch {} in_R3 {} touch_R3 {}",
            100.0 * self.ds_r3 as f64 / self.ticks.max(1) as f64,
            100.0 * self.ds_all as f64 / self.ticks.max(1) as f64,
            self.ends,
            self.cleared,
            self.other,
            self.edges,
            self.exit,
            self.touch,
            self.in_r3,
            self.touch_r3
        )
    }
}

const NONE: u16 = u16::MAX;

/// Ends the program with `message` on stderr (bad input is a message, never a panic).
fn fail(message: impl std::fmt::Display) -> ! {
    eprintln!("gateway_resets: {message}");
    std::process::exit(1)
}

fn main() {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("gateway_resets: {e}");
        std::process::exit(2)
    });
    let mut loader = |p: &Path| std::fs::read_to_string(p);
    let checked = check::check(&a.sources, &mut loader);
    if checked.has_errors() {
        eprintln!("gateway_resets: the sources have errors (run `fcmsim check` on them)");
        std::process::exit(1);
    }
    let condition = Condition {
        name: a.condition.clone(),
        graph: a.graph.clone(),
        world: "four_rooms".into(),
        layout: Some("one_to_one".into()),
        knowledge: KnowledgeChoice::Prior("one_to_one".into()),
        robots: 10,
        start: None,
        stop: Stop::AllFound,
        max_ticks: 1_000_000,
        overrides: a.overrides.iter().cloned().collect(),
        span: Default::default(),
    };
    let p = match prepare(&checked, &condition, condition.span) {
        Ok(p) => p,
        Err(d) => {
            eprintln!(
                "gateway_resets: the condition does not prepare: {:?}",
                d[0].primary
            );
            std::process::exit(1);
        }
    };
    let ds = p
        .plan
        .behaviours
        .iter()
        .position(|b| b == "detailed_search")
        .unwrap_or_else(|| {
            fail(format!(
                "graph `{}` has no `detailed_search` behaviour",
                a.graph
            ))
        }) as u16;
    let Some(k) = p.knowledge.as_ref() else {
        fail(format!("graph `{}` has no knowledge node", a.graph))
    };
    let target_state = k.target as u16;
    let target_name = &k.states[k.target];
    let mut total = Counts::default();
    for trial in a.first..a.first + a.trials {
        let seed = trial_seed(a.seed, &a.condition, trial);
        let (mut sim, mut c) = p
            .start(seed)
            .unwrap_or_else(|e| fail(format!("trial {trial} does not start: {e:?}")));
        let n = sim.robots();
        let r3 = sim
            .world()
            .rooms
            .iter()
            .position(|r| &r.name == target_name)
            .unwrap_or_else(|| {
                fail(format!(
                    "the world has no room `{target_name}`, the target state"
                ))
            }) as u16;
        let mut t = Counts::default();
        let mut was_ds = vec![false; n];
        let mut was_gw = vec![false; n];
        let mut last_room = vec![NONE; n];
        // A gateway edge waiting for the robot to leave the paint: the room before it.
        let mut pending: Vec<Option<u16>> = vec![None; n];
        let mut completed = false;
        while sim.tick() < p.max_ticks {
            let rooms: Vec<u16> = (0..n)
                .map(|r| sim.world().room_at(sim.pose(r).pos).map_or(NONE, |id| id.0))
                .collect();
            let before: Vec<u16> = sim.actuators().estimate.clone();
            sim.step(&mut c);
            let act = sim.actuators();
            let sensors = sim.sensors();
            for r in 0..n {
                let found = sim.metrics()[r].search_tick.is_some();
                let room = rooms[r];
                let gw = sensors.on_gateway[r];
                let is_ds = act.behaviour[r] == ds;
                if !found {
                    t.ticks += 1;
                    t.ds_all += u64::from(is_ds);
                    t.ds_r3 += u64::from(is_ds && room == r3);
                    // An end: detailed search gave way because the estimate left the target
                    // room (not a collision escape, after which detailed search resumes).
                    if was_ds[r] && !is_ds && room == r3 && act.estimate[r] != target_state {
                        t.ends += 1;
                        if act.estimate[r] == NONE {
                            t.cleared += 1;
                        } else {
                            t.other += 1;
                        }
                    }
                    if gw && !was_gw[r] && before[r] == target_state {
                        t.edges += 1;
                        t.in_r3 += u64::from(last_room[r] == r3);
                        pending[r] = Some(last_room[r]);
                    }
                }
                if let Some(from) = pending[r]
                    && !gw
                    && room != NONE
                {
                    if room == from {
                        t.touch += 1;
                        t.touch_r3 += u64::from(from == r3);
                    } else {
                        t.exit += 1;
                    }
                    pending[r] = None;
                }
                if room != NONE && !gw {
                    last_room[r] = room;
                }
                was_ds[r] = is_ds;
                was_gw[r] = gw;
            }
            if sim.stop_met(p.stop) {
                completed = true;
                break;
            }
        }
        let outcome = sim.outcome(completed);
        if trial == a.first {
            // The counting loop steps the trial as the runner does (checked once per call).
            let check = p
                .run(trial, seed)
                .unwrap_or_else(|e| fail(format!("trial {trial} does not run: {e:?}")));
            let same = outcome
                .metrics
                .iter()
                .zip(&check.robots)
                .all(|(x, y)| x.search_tick == y.search_ticks);
            assert!(
                same,
                "trial {trial}: the counting loop differs from Prepared::run"
            );
        }
        println!("trial {trial} seed {seed:#x}: {}", t.line());
        total.add(&t);
    }
    println!(
        "total {} {} trials {}..{} root seed {}: {}",
        a.graph,
        a.condition,
        a.first,
        a.first + a.trials,
        a.seed,
        total.line()
    );
}
