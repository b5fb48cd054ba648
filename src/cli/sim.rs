//! Simulation commands: `sim` (one trial) and `render` (a world, optionally with paths).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use crate::check::{self, Checked};
use crate::cli::files;
use crate::cli::{CmdResult, FAILED, Failure, Format, OK};
use crate::diag::Span;
use crate::experiment::results::ticks_text;
use crate::experiment::spec::{Condition, KnowledgeChoice, Stop};
use crate::experiment::trial;
use crate::knowledge::spec::Emission;

/// When a single trial stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StopArg {
    /// When the first robot finds the target.
    First,
    /// When every robot has found it.
    All,
    /// When at least `--aggregate` robots are on the target at once (the landmark method).
    Aggregated,
}

#[derive(Debug, Args)]
pub struct SimArgs {
    /// The .fcm file with the controller.
    graph: PathBuf,
    /// The .world file (a world, its layouts and knowledge; imports allowed).
    world: PathBuf,
    /// The graph to run, when the file has several.
    #[arg(long = "graph")]
    graph_name: Option<String>,
    /// The world to run in, when the file has several.
    #[arg(long = "world")]
    world_name: Option<String>,
    /// The object layout (default: the first layout of the world in the file).
    #[arg(long)]
    layout: Option<String>,
    /// Knowledge table by name (default: none).
    #[arg(long)]
    knowledge: Option<String>,
    /// Swarm size.
    #[arg(long, default_value_t = 1)]
    robots: u32,
    /// Trial seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Time cap, seconds.
    #[arg(long, default_value_t = 1000.0)]
    max_time: f64,
    /// Stop rule.
    #[arg(long, value_enum, default_value_t = StopArg::All)]
    stop: StopArg,
    /// Robots that must be on the target at once for `--stop aggregated`.
    #[arg(long, default_value_t = 5)]
    aggregate: u32,
    /// Write one row per robot per tick (pose, wheels, behaviour, estimate) to this CSV file.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Parameter override PATH=VALUE (repeatable), e.g. `avoid.w=-0.4 m/s` or `sim.camera_range=0.335`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    overrides: Vec<String>,
    /// Output format of the results.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

/// Checks the graph and world files together; prints diagnostics; fails on errors.
fn load(paths: &[PathBuf]) -> Result<Checked, Failure> {
    for p in paths {
        if !p.is_file() {
            return Err(Failure::usage(format!("{}: no such file", p.display())));
        }
    }
    let mut loader = crate::cli::lang::disk_loader();
    let checked = check::check(paths, &mut loader);
    let counts = files::print_diagnostics(
        &checked.diagnostics,
        checked.sources(),
        Format::Human,
        false,
    );
    if counts.errors > 0 {
        return Err(Failure::failed(format!(
            "{} error(s) in the sources",
            counts.errors
        )));
    }
    Ok(checked)
}

/// Names of the items of `kind` defined in the root file `path` (not in its imports).
pub(super) fn own_items(
    checked: &Checked,
    path: &Path,
    pick: impl Fn(&crate::syntax::ast::ItemKind) -> Option<String>,
) -> Vec<String> {
    let name = files::display(&check::session::normalise(path));
    let Some(file) = checked.sources().find(&name) else {
        return Vec::new();
    };
    checked
        .program
        .items(file)
        .iter()
        .filter_map(|i| pick(&i.kind))
        .collect()
}

pub(super) fn choose(
    what: &str,
    given: Option<String>,
    found: Vec<String>,
    file: &Path,
) -> Result<String, Failure> {
    if let Some(g) = given {
        return Ok(g);
    }
    match found.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(Failure::usage(format!(
            "{} defines no {what}",
            files::display(file)
        ))),
        many => Err(Failure::usage(format!(
            "{} defines several {what}s ({}): choose one with --{what}",
            files::display(file),
            many.join(", ")
        ))),
    }
}

/// The condition a `sim` or `render` command describes.
#[allow(clippy::too_many_arguments)]
fn condition(
    checked: &Checked,
    graph: &str,
    world: &str,
    layout: Option<String>,
    knowledge: Option<&str>,
    robots: u32,
    stop: Stop,
    max_time: f64,
    overrides: &[String],
) -> Result<Condition, Failure> {
    if robots == 0 {
        return Err(Failure::usage("--robots must be at least 1"));
    }
    if !(max_time.is_finite() && max_time > 0.0) {
        return Err(Failure::usage(
            "--max-time must be a positive number of seconds",
        ));
    }
    let layout = layout.or_else(|| checked.layouts(world).first().map(|s| s.to_string()));
    let knowledge = match knowledge {
        None => KnowledgeChoice::None,
        Some(name) => match checked.knowledge(name, &Default::default()) {
            Ok(k) if k.learning.is_some() => KnowledgeChoice::Learned(name.into()),
            Ok(k) if matches!(k.emission, Emission::Uniform { .. }) => {
                KnowledgeChoice::Randomised(name.into())
            }
            _ => KnowledgeChoice::Prior(name.into()),
        },
    };
    let mut map = BTreeMap::new();
    for o in overrides {
        let (k, v) = o.split_once('=').ok_or_else(|| {
            Failure::usage(format!(
                "--set `{o}`: expected PATH=VALUE, e.g. avoid.w=-0.4 m/s"
            ))
        })?;
        map.insert(k.trim().to_string(), v.trim().to_string());
    }
    Ok(Condition {
        name: "sim".into(),
        graph: graph.into(),
        world: world.into(),
        layout,
        knowledge,
        robots,
        start: None,
        stop,
        max_ticks: (max_time * crate::math::TICKS_PER_SECOND as f64).round() as u64,
        overrides: map,
        span: Span::default(),
    })
}

fn prepare(checked: &Checked, c: &Condition) -> Result<trial::Prepared, Failure> {
    // Errors no source line is to blame for (the arguments') point here.
    let anchor = Span::new(
        checked.program.roots.first().copied().unwrap_or_default(),
        0,
        0,
    );
    trial::prepare(checked, c, anchor).map_err(|d| {
        files::print_setup_diagnostics(&d, checked.sources(), anchor);
        Failure::failed("the trial cannot be set up")
    })
}

impl SimArgs {
    pub fn run(self) -> CmdResult {
        let checked = load(&[self.graph.clone(), self.world.clone()])?;
        let graph = choose(
            "graph",
            self.graph_name,
            own_items(&checked, &self.graph, graph_name),
            &self.graph,
        )?;
        let world = choose(
            "world",
            self.world_name,
            own_items(&checked, &self.world, world_name),
            &self.world,
        )?;
        let stop = match self.stop {
            StopArg::First => Stop::FirstFound,
            StopArg::All => Stop::AllFound,
            StopArg::Aggregated => Stop::Aggregated(self.aggregate),
        };
        let cond = condition(
            &checked,
            &graph,
            &world,
            self.layout,
            self.knowledge.as_deref(),
            self.robots,
            stop,
            self.max_time,
            &self.overrides,
        )?;
        let prepared = prepare(&checked, &cond)?;
        let outcome = match &self.trace {
            None => {
                let (mut sim, mut c) = prepared
                    .start(self.seed)
                    .map_err(|e| Failure::failed(e.to_string()))?;
                sim.run(&mut c, prepared.stop, prepared.max_ticks)
            }
            Some(path) => {
                let file = std::fs::File::create(path).map_err(|e| {
                    Failure::usage(format!("cannot create {}: {e}", path.display()))
                })?;
                let mut w = std::io::BufWriter::new(file);
                let mut io_error = None;
                let _ = writeln!(w, "tick,robot,x,y,heading,left,right,behaviour,estimate");
                let outcome = prepared
                    .run_traced(self.seed, &mut |r: &crate::sim::TraceRow| {
                        let opt = |v: u16| {
                            if v == u16::MAX {
                                String::new()
                            } else {
                                v.to_string()
                            }
                        };
                        if let Err(e) = writeln!(
                            w,
                            "{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{},{}",
                            r.tick,
                            r.robot.0,
                            r.x,
                            r.y,
                            r.heading,
                            r.left,
                            r.right,
                            opt(r.behaviour),
                            opt(r.estimate)
                        ) {
                            io_error.get_or_insert(e);
                        }
                    })
                    .map_err(|e| Failure::failed(e.to_string()))?;
                if let Some(e) = io_error.or_else(|| w.flush().err()) {
                    return Err(Failure::usage(format!(
                        "cannot write {}: {e}",
                        path.display()
                    )));
                }
                outcome
            }
        };
        let result = prepared.result(0, self.seed, &outcome);
        match self.format {
            Format::Json => {
                let robots: Vec<_> = result
                    .robots
                    .iter()
                    .map(|r| {
                        serde_json::json!({
                            "robot": r.robot,
                            "search_time": r.search_ticks.map(crate::experiment::results::ticks_seconds),
                            "learning_time": r.learning_ticks.map(crate::experiment::results::ticks_seconds),
                            "room_changes": r.room_changes,
                            "distance": r.distance,
                        })
                    })
                    .collect();
                println!(
                    "{}",
                    serde_json::json!({"graph": graph, "world": world, "layout": cond.layout, "seed": self.seed,
                        "time": crate::experiment::results::ticks_seconds(result.ticks), "censored": result.censored, "robots": robots})
                );
            }
            Format::Human => {
                println!(
                    "{graph} in {world}{}, {} robot{}, seed {}: {} after {} s",
                    cond.layout
                        .as_deref()
                        .map(|l| format!(" ({l})"))
                        .unwrap_or_default(),
                    result.robots.len(),
                    if result.robots.len() == 1 { "" } else { "s" },
                    self.seed,
                    if result.censored {
                        "time cap reached"
                    } else {
                        "stop rule met"
                    },
                    ticks_text(result.ticks)
                );
                println!("robot  search time (s)  learning time (s)  room changes  distance (m)");
                for r in &result.robots {
                    let t = |v: Option<u64>| v.map(ticks_text).unwrap_or_else(|| "-".into());
                    println!(
                        "{:>5}  {:>15}  {:>17}  {:>12}  {:>12.2}",
                        r.robot,
                        t(r.search_ticks),
                        t(r.learning_ticks),
                        r.room_changes,
                        r.distance
                    );
                }
                if let Some(p) = &self.trace {
                    eprintln!("trace written to {}", files::display(p));
                }
            }
        }
        Ok(if result.censored { FAILED } else { OK })
    }
}

pub(super) fn graph_name(k: &crate::syntax::ast::ItemKind) -> Option<String> {
    match k {
        crate::syntax::ast::ItemKind::Graph(g) => Some(g.name.name.clone()),
        _ => None,
    }
}

pub(super) fn world_name(k: &crate::syntax::ast::ItemKind) -> Option<String> {
    match k {
        crate::syntax::ast::ItemKind::World(w) => Some(w.name.name.clone()),
        _ => None,
    }
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The .world file.
    world: PathBuf,
    /// The world to draw, when the file has several.
    #[arg(long = "world")]
    world_name: Option<String>,
    /// The object layout (default: the first layout of the world in the file).
    #[arg(long)]
    layout: Option<String>,
    /// Seed of the placement (objects, target, robots), as in `fcmsim sim`.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Robots to place.
    #[arg(long, default_value_t = 1)]
    robots: u32,
    /// A trace from `fcmsim sim --trace`: draws each robot's path.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// The SVG file to write.
    #[arg(short, long)]
    output: PathBuf,
}

/// Reads a trace CSV into one path per robot.
fn read_trace(path: &Path) -> Result<(Vec<crate::report::render::Path>, u32), Failure> {
    let text = files::read(path)?;
    let mut paths: Vec<crate::report::render::Path> = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || {
            Failure::usage(format!(
                "{}:{}: not a trace row (tick,robot,x,y,...)",
                files::display(path),
                i + 1
            ))
        };
        if f.len() < 4 {
            return Err(bad());
        }
        let robot: usize = f[1].parse().map_err(|_| bad())?;
        let x: f32 = f[2].parse().map_err(|_| bad())?;
        let y: f32 = f[3].parse().map_err(|_| bad())?;
        if robot >= 100_000 {
            return Err(bad());
        }
        if paths.len() <= robot {
            paths.resize(robot + 1, Vec::new());
        }
        paths[robot].push((x, y));
    }
    let n = paths.len() as u32;
    Ok((paths, n))
}

impl RenderArgs {
    pub fn run(self) -> CmdResult {
        let checked = load(std::slice::from_ref(&self.world))?;
        let world = choose(
            "world",
            self.world_name,
            own_items(&checked, &self.world, world_name),
            &self.world,
        )?;
        let layout = self
            .layout
            .or_else(|| checked.layouts(&world).first().map(|s| s.to_string()));
        let model = checked
            .world(&world, layout.as_deref(), &Default::default())
            .map_err(|d| {
                files::print_diagnostics(&d, checked.sources(), Format::Human, false);
                Failure::failed(format!("world `{world}` has errors"))
            })?;
        let (paths, traced) = match &self.trace {
            Some(p) => read_trace(p)?,
            None => (Vec::new(), 0),
        };
        let robots = if traced > 0 {
            traced as usize
        } else {
            self.robots as usize
        };
        let mut rng = crate::rng::derive(self.seed, &[crate::rng::stream::WORLD]);
        let spec = model.for_trial(&mut rng);
        let placed = crate::sim::World::build(&spec, robots, &mut rng)
            .map_err(|e| Failure::failed(e.to_string()))?;
        files::write(
            &self.output,
            &crate::report::render::world_svg(&placed, &paths),
        )?;
        eprintln!("wrote {}", files::display(&self.output));
        Ok(OK)
    }
}
