//! Simulation commands: `sim` (one trial) and `render` (a world, optionally with paths).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use crate::check::Checked;
use crate::cli::file_io;
use crate::cli::load::{self, ExperimentFile, choose, graph_name, own_items, world_name};
use crate::cli::outcome::{CmdResult, FAILED, Failure, Format, OK, parse_settings};
use crate::cli::replay::Outputs;
use crate::diag::Span;
use crate::experiment::measure::console_columns;
use crate::experiment::results::ticks_text;
use crate::experiment::schema::{Condition, KnowledgeChoice, Stop};
use crate::experiment::trace::{TickRows, TraceMeta, TraceOptions, TraceSink};
use crate::experiment::trial;
use crate::knowledge::table::Emission;

/// When a single trial stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StopArg {
    /// When the first robot finds the target.
    First,
    /// When every robot has found it.
    All,
    /// When at least `--aggregate` robots are on the target at once.
    Aggregated,
    /// When at least `--aggregate` robots are on the target or within range-and-bearing
    /// range of a robot on it, at once (the landmark method, appendix A's end).
    Gathered,
}

#[derive(Debug, Clone, Args)]
pub struct SimArgs {
    /// The .fcm file with the controller.
    #[arg(required_unless_present = "from")]
    graph: Option<PathBuf>,
    /// The .world file (a world, its layouts and knowledge; imports allowed).
    #[arg(required_unless_present = "from")]
    world: Option<PathBuf>,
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
    /// Trial seed: decimal, or as trials.csv writes it (x382a8d3e3c8e0c0a, or 0x...).
    #[arg(long, default_value_t = 1, value_parser = crate::experiment::runner::parse_seed)]
    seed: u64,
    /// Time cap, seconds.
    #[arg(long, default_value_t = 1000.0)]
    max_time: f64,
    /// Stop rule.
    #[arg(long, value_enum, default_value_t = StopArg::All)]
    stop: StopArg,
    /// Robots that must be at the target at once for `--stop aggregated` or `--stop gathered`.
    #[arg(long, default_value_t = 5)]
    aggregate: u32,
    /// Write one row per robot per tick (pose, wheels, behaviour, rooms, sensors) to this CSV
    /// file, and what ran (graph, world, seed, parameters) to its side-car FILE.json.
    #[arg(long)]
    pub(super) trace: Option<PathBuf>,
    /// Trace these concepts' values too: `all`, or names separated by commas.
    #[arg(long, value_name = "all|NAME,..")]
    trace_concepts: Option<String>,
    /// Trace the knowledge node's belief per room (state) too.
    #[arg(long)]
    trace_belief: bool,
    /// Write a self-contained replay page (open it in a browser, no server needed).
    #[arg(long, value_name = "FILE")]
    pub(super) html: Option<PathBuf>,
    /// Re-check and re-run whenever a source (or the experiment) is saved; with --html, also
    /// serve the page on localhost, where it reloads itself after each run.
    #[arg(long)]
    pub(super) watch: bool,
    /// Port of the --watch page server on 127.0.0.1 (default: any free port).
    #[arg(long, default_value_t = 0, requires = "watch")]
    pub(super) port: u16,
    /// Re-run one trial of an experiment's run folder (with --condition and --trial).
    #[arg(long, value_name = "RUN_DIR", requires_all = ["condition", "trial"], conflicts_with_all = ["graph", "world", "graph_name", "world_name", "layout", "knowledge", "robots", "seed", "max_time", "stop", "overrides"])]
    from: Option<PathBuf>,
    /// The condition to re-run (with --from).
    #[arg(long, requires = "from")]
    condition: Option<String>,
    /// The trial to re-run, 0-based as in trials.csv (with --from).
    #[arg(long, requires = "from")]
    trial: Option<u32>,
    /// The experiment file the run was made from (with --from; default: experiments/NAME.ron
    /// for the run's experiment NAME).
    #[arg(long, requires = "from")]
    experiment: Option<PathBuf>,
    /// Parameter override PATH=VALUE (repeatable), e.g. `avoid.w=-0.4 m/s` or `sim.camera_range=0.335`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    overrides: Vec<String>,
    /// Output format of the results.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
    /// Make the viewer page in memory only (`fcmsim serve`'s replays).
    #[arg(skip)]
    pub(super) page_only: bool,
    /// Print no results table (`fcmsim render --from`).
    #[arg(skip)]
    pub(super) quiet: bool,
}

/// `sim`'s arguments parsed from a list, for a replay.
#[derive(Debug, clap::Parser)]
struct Replay {
    #[command(flatten)]
    sim: SimArgs,
}

/// The condition a `sim` or `render` command describes.
#[allow(clippy::too_many_arguments)]
pub(super) fn condition(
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
    if robots > crate::experiment::schema::MAX_ROBOTS {
        return Err(Failure::usage(format!(
            "--robots {robots} is beyond the limit of {}",
            crate::experiment::schema::MAX_ROBOTS
        )));
    }
    if !(max_time.is_finite() && max_time > 0.0) {
        return Err(Failure::usage(
            "--max-time must be a positive number of seconds",
        ));
    }
    let tick = 1.0 / crate::math::TICKS_PER_SECOND as f64;
    if max_time < tick {
        return Err(Failure::usage(format!(
            "--max-time {max_time} is less than one tick ({tick} s): the trial would run no tick at all"
        )));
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
    let map = parse_settings(overrides)?;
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

pub(super) fn prepare(checked: &Checked, c: &Condition) -> Result<trial::Prepared, Failure> {
    // Errors no source line is to blame for (the arguments') point here.
    let anchor = Span::new(
        checked.program.roots.first().copied().unwrap_or_default(),
        0,
        0,
    );
    trial::prepare(checked, c, anchor).map_err(|d| {
        file_io::print_setup_diagnostics(&d, checked.sources(), anchor);
        Failure::failed("the trial cannot be set up")
    })
}

/// A trial ready to run, from the command line's files or from a run folder.
struct Setup {
    prepared: trial::Prepared,
    graph: String,
    world: String,
    layout: Option<String>,
    knowledge: Option<String>,
    stop: String,
    overrides: BTreeMap<String, String>,
    sources: Vec<String>,
    trial: u32,
    seed: u64,
    /// `--from`: the trial's rows of the run's trials.csv, which the re-run must equal.
    expected: Option<(PathBuf, String)>,
}

/// What `--watch` needs from one run: the files to watch and the page to serve.
#[derive(Debug, Default)]
pub(super) struct RunOutput {
    pub watched: Vec<PathBuf>,
    pub page: Option<String>,
    /// In: the previous run's frames, drawn beside this run's on the page. Out: this run's.
    pub frames: Option<crate::report::viewer::Frames>,
    /// Out: what ran, as the page describes it.
    pub meta: Option<TraceMeta>,
}

fn knowledge_label(k: &KnowledgeChoice) -> Option<String> {
    match k {
        KnowledgeChoice::None => None,
        KnowledgeChoice::Prior(n) => Some(format!("{n} (prior)")),
        KnowledgeChoice::Learned(n) => Some(format!("{n} (learned)")),
        KnowledgeChoice::Randomised(n) => Some(format!("{n} (randomised)")),
    }
}

fn stop_label(s: Stop) -> String {
    match s {
        Stop::FirstFound => "first found".into(),
        Stop::AllFound => "all found".into(),
        Stop::Aggregated(k) => format!("{k} aggregated"),
        Stop::Gathered(k) => format!("{k} gathered"),
    }
}

/// The prior tables among the sources that fit `world`: states exactly its rooms, every
/// observation one of its object classes.
fn fitting_tables(checked: &Checked, world: &crate::check::WorldModel) -> Vec<String> {
    let rooms: std::collections::BTreeSet<&str> =
        world.spec.rooms.iter().map(|r| r.name.as_str()).collect();
    let blobs: std::collections::BTreeSet<&str> =
        world.spec.blobs.iter().map(|b| b.name.as_str()).collect();
    checked
        .knowledge_tables()
        .into_iter()
        .filter(|name| match checked.knowledge(name, &Default::default()) {
            Ok(k) => {
                k.learning.is_none()
                    && k.states.len() == rooms.len()
                    && k.states.iter().all(|s| rooms.contains(s.as_str()))
                    && k.observations.iter().all(|o| blobs.contains(o.as_str()))
            }
            Err(_) => false,
        })
        .map(str::to_string)
        .collect()
}

impl SimArgs {
    /// The arguments of `fcmsim sim --from DIR --condition C --trial K [--experiment E]`,
    /// which re-run one trial of a run folder from its seed.
    pub(super) fn replay_of(
        dir: &Path,
        condition: &str,
        trial: u32,
        experiment: Option<&Path>,
    ) -> Result<SimArgs, Failure> {
        let mut args: Vec<String> = vec![
            "sim".into(),
            "--from".into(),
            dir.to_string_lossy().into_owned(),
            "--condition".into(),
            condition.into(),
            "--trial".into(),
            trial.to_string(),
        ];
        if let Some(e) = experiment {
            args.extend(["--experiment".into(), e.to_string_lossy().into_owned()]);
        }
        use clap::Parser;
        Ok(Replay::try_parse_from(&args)
            .map_err(|e| Failure::usage(e.to_string()))?
            .sim)
    }

    /// The source files named on the command line (none with `--from`).
    pub(super) fn roots(&self) -> Vec<PathBuf> {
        [&self.graph, &self.world]
            .into_iter()
            .flatten()
            .cloned()
            .collect()
    }

    /// Runs the trial once (`cli::main` sends `--watch` to [`crate::cli::watch`], which calls
    /// [`SimArgs::run_once`] on every save).
    pub fn run(self) -> CmdResult {
        let mut out = RunOutput::default();
        self.run_once(None, &mut out)
    }

    /// Checks, prepares and runs the trial once; writes the trace and page; prints results.
    /// `reload` is the `--watch` page version. Fills `out` as far as it gets.
    pub(super) fn run_once(&self, reload: Option<u64>, out: &mut RunOutput) -> CmdResult {
        let setup = match &self.from {
            Some(dir) => self.setup_from(dir, out)?,
            None => self.setup_files(out)?,
        };
        let Setup {
            prepared,
            trial,
            seed,
            ..
        } = &setup;
        let (seed, trial) = (*seed, *trial);
        let tracing =
            self.trace.is_some() || self.html.is_some() || reload.is_some() || self.page_only;
        let result = if tracing {
            let mut opts = TraceOptions::default();
            if let Some(list) = &self.trace_concepts {
                opts.concepts =
                    TraceOptions::concepts_named(prepared, list).map_err(Failure::usage)?;
            }
            opts.belief = self.trace_belief;
            // The page shows every concept and the belief whatever the CSV carries.
            let page_opts = TraceOptions::everything(prepared);
            let html = self.html.is_some() || reload.is_some() || self.page_only;
            // NOTE: one recording feeds both outputs: with a page, it has the page's columns
            // (every concept, the belief), of which the CSV takes its own.
            let recorded = if html {
                page_opts.clone()
            } else {
                opts.clone()
            };
            let states = prepared.knowledge.as_ref().map_or(0, |k| k.states.len());
            let mut sink = Sink {
                setup: &setup,
                csv_opts: &opts,
                page_opts: &page_opts,
                csv: self.trace.as_deref(),
                html,
                state: None,
                error: None,
                project: html,
                recorded_concepts: recorded.concepts.len(),
                recorded_states: if recorded.belief { states } else { 0 },
                csv_concepts: opts
                    .concepts
                    .iter()
                    .map(|c| recorded.concepts.iter().position(|r| r == c).unwrap_or(0))
                    .collect(),
                buffers: Default::default(),
            };
            let both = recorded;
            let outcome = crate::experiment::trace::record(prepared, seed, &both, &mut sink)
                .map_err(|e| Failure::failed(e.to_string()))?;
            if let Some(e) = sink.error.take() {
                return Err(e);
            }
            let Some((mut csv_meta, mut csv_out, mut page_meta, mut page_out)) = sink.state else {
                return Err(Failure::failed("the trial recorded nothing"));
            };
            for m in [&mut csv_meta, &mut page_meta] {
                m.ticks = outcome.ticks;
                m.completed = outcome.completed;
            }
            csv_out.finish(&csv_meta)?;
            page_out.finish(&page_meta)?;
            if let Some(frames) = page_out.frames.take() {
                let map = crate::experiment::map::GraphMap::of(&prepared.plan);
                let extras = crate::report::viewer::Extras {
                    map: Some(&map),
                    previous: out.frames.as_ref(),
                };
                let page =
                    crate::report::viewer::html_with(&page_meta, Some(&frames), reload, &extras);
                if let Some(path) = &self.html {
                    file_io::write(path, &page)?;
                    if self.format == Format::Human {
                        eprintln!(
                            "page written to {} ({} KiB, {} frames, one every {} tick{})",
                            file_io::display(path),
                            page.len() / 1024,
                            frames.len(),
                            frames.stride(),
                            if frames.stride() == 1 { "" } else { "s" }
                        );
                    }
                }
                out.page = Some(page);
                out.frames = Some(frames);
                out.meta = Some(page_meta);
            }
            let mut r = prepared.result(trial, seed, &outcome);
            if prepared.plan.landmarks().next().is_some() {
                // Meetings are recorded by `Prepared::run`; re-run untraced for them (same
                // seed, same trial).
                r = prepared
                    .run(trial, seed)
                    .map_err(|e| Failure::failed(e.to_string()))?;
            }
            r
        } else {
            prepared
                .run(trial, seed)
                .map_err(|e| Failure::failed(e.to_string()))?
        };
        self.print(&setup, &result);
        if let Some((csv, expected)) = &setup.expected {
            let got = recorded_text(&result);
            if &got != expected {
                eprintln!(
                    "error: this re-run differs from {}:\n--- run\n{expected}--- re-run\n{got}",
                    file_io::display(csv)
                );
                return Ok(FAILED);
            }
            eprintln!(
                "same results as trial {trial} of `{}` in {}",
                prepared.name,
                file_io::display(csv)
            );
        }
        Ok(OK)
    }

    /// The trial of the graph and world files on the command line.
    fn setup_files(&self, out: &mut RunOutput) -> Result<Setup, Failure> {
        let (Some(graph_path), Some(world_path)) = (&self.graph, &self.world) else {
            return Err(Failure::usage(
                "give a GRAPH and a WORLD file, or --from RUN_DIR",
            ));
        };
        out.watched = vec![graph_path.clone(), world_path.clone()];
        let checked = load::checked_or_fail(&[graph_path.clone(), world_path.clone()])?;
        out.watched = checked
            .sources()
            .files()
            .map(|(_, f)| PathBuf::from(f.name.as_str()))
            .collect();
        let graph = choose(
            "graph",
            "--graph",
            self.graph_name.clone(),
            own_items(&checked, graph_path, graph_name),
            graph_path,
        )?;
        let world = choose(
            "world",
            "--world",
            self.world_name.clone(),
            own_items(&checked, world_path, world_name),
            world_path,
        )?;
        let stop = match self.stop {
            StopArg::First => Stop::FirstFound,
            StopArg::All => Stop::AllFound,
            StopArg::Aggregated => Stop::Aggregated(self.aggregate),
            StopArg::Gathered => Stop::Gathered(self.aggregate),
        };
        let mut cond = condition(
            &checked,
            &graph,
            &world,
            self.layout.clone(),
            self.knowledge.as_deref(),
            self.robots,
            stop,
            self.max_time,
            &self.overrides,
        )?;
        let mut prepared = prepare(&checked, &cond)?;
        let prior_node = prepared.plan.knowledge().any(|(_, k)| !k.learn);
        if prior_node && self.knowledge.is_none() {
            let fits = fitting_tables(&checked, &prepared.world);
            match fits.as_slice() {
                [one] => {
                    eprintln!(
                        "warning: graph `{graph}` has an hmm(prior) node and no --knowledge was given: using `{one}`, the one table that fits world `{world}`"
                    );
                    cond = condition(
                        &checked,
                        &graph,
                        &world,
                        self.layout.clone(),
                        Some(one),
                        self.robots,
                        stop,
                        self.max_time,
                        &self.overrides,
                    )?;
                    prepared = prepare(&checked, &cond)?;
                }
                [] => eprintln!(
                    "warning: graph `{graph}` has an hmm(prior) node but runs without knowledge, and no table in the sources fits world `{world}` (states = its rooms): the node estimates nothing"
                ),
                many => eprintln!(
                    "warning: graph `{graph}` has an hmm(prior) node but runs without knowledge: the node estimates nothing; tables that fit world `{world}`: {} (choose one with --knowledge)",
                    many.join(", ")
                ),
            }
        }
        Ok(Setup {
            prepared,
            graph,
            world,
            layout: cond.layout.clone(),
            knowledge: knowledge_label(&cond.knowledge),
            stop: stop_label(stop),
            overrides: cond.overrides.clone(),
            sources: vec![file_io::display(graph_path), file_io::display(world_path)],
            trial: 0,
            seed: self.seed,
            expected: None,
        })
    }

    /// Trial `--trial` of condition `--condition` of the run in `dir`, as the run made it.
    fn setup_from(&self, dir: &Path, out: &mut RunOutput) -> Result<Setup, Failure> {
        let (Some(cname), Some(trial)) = (&self.condition, self.trial) else {
            return Err(Failure::usage("--from needs --condition and --trial"));
        };
        let stored = dir.join("experiment.ron");
        let file = ExperimentFile::read(&stored)?;
        let info_path = dir.join("run.json");
        let info: serde_json::Value = serde_json::from_str(&file_io::read(&info_path)?)
            .map_err(|e| Failure::usage(format!("{}: {e}", file_io::display(&info_path))))?;
        // NOTE: a number, or text in any form `--seed` takes (a file edited by a tool that
        // keeps 64-bit seeds as text).
        let root_seed = info["seed"]
            .as_u64()
            .or_else(|| {
                info["seed"]
                    .as_str()
                    .and_then(|s| crate::experiment::runner::parse_seed(s).ok())
            })
            .ok_or_else(|| Failure::usage(format!("{}: no seed", file_io::display(&info_path))))?;
        // The definition names its sources relative to where it was run from, which the run
        // folder does not record: find that file, and accept it only if it is unchanged.
        let exp_path = match &self.experiment {
            Some(p) => p.clone(),
            None => {
                let name = file
                    .experiment
                    .as_ref()
                    .map(|e| e.name.clone())
                    .ok_or_else(|| {
                        Failure::usage(format!(
                            "{} is not a valid experiment",
                            file_io::display(&stored)
                        ))
                    })?;
                PathBuf::from("experiments").join(format!("{name}.ron"))
            }
        };
        out.watched = vec![exp_path.clone()];
        if !exp_path.is_file() || file_io::read(&exp_path)? != file.text {
            // The commit the run was made at, when its provenance names one: the file as it
            // was then is the one to give.
            let at = info["provenance"]["commit"]
                .as_str()
                .map(|c| format!(" (the run was made at commit {c})"))
                .unwrap_or_default();
            return Err(Failure::usage(format!(
                "{} {}: the run's definition {} must be re-run from the experiment file it was made from, in the folder its sources are named from{at}; give that file with --experiment FILE, or run the experiment again",
                file_io::display(&exp_path),
                if exp_path.is_file() {
                    "differs from the run's definition"
                } else {
                    "does not exist"
                },
                file_io::display(&stored)
            )));
        }
        // The same text: the stored copy's parse serves, under the experiment file's name.
        let load = file.at(&exp_path).load(&mut load::Reader::default());
        out.watched.extend(
            load.sources
                .files()
                .map(|(_, f)| PathBuf::from(f.name.as_str())),
        );
        let counts =
            file_io::print_diagnostics(&load.diagnostics, &load.sources, Format::Human, false);
        let Some(exp) = load.experiment.filter(|_| counts.errors == 0) else {
            return Err(Failure::failed(format!(
                "{}: errors in the experiment or its sources",
                file_io::display(&exp_path)
            )));
        };
        let Some(index) = exp.conditions.iter().position(|c| &c.name == cname) else {
            let names: Vec<&str> = exp.conditions.iter().map(|c| c.name.as_str()).collect();
            let help = crate::diag::suggest(cname, names.iter().copied())
                .map(|s| format!("did you mean `{s}`?"))
                .unwrap_or_else(|| format!("its conditions: {}", names.join(", ")));
            return Err(Failure::usage(format!(
                "experiment `{}` has no condition `{cname}`; {help}",
                exp.name
            )));
        };
        let cond = &exp.conditions[index];
        let prepared = load.prepared[index].clone();
        let seed = crate::experiment::runner::trial_seed(root_seed, cname, trial);
        let csv = dir.join("trials.csv");
        let expected = if csv.is_file() {
            let mut run = exp.clone();
            run.seed = root_seed;
            run.trials = run.trials.max(trial + 1);
            recorded_trial(dir, &run, cname, trial)?.map(|t| (csv.clone(), recorded_text(&t)))
        } else {
            None
        };
        if expected.is_none() {
            eprintln!(
                "note: trial {trial} of `{cname}` is not in {}; running it anyway",
                file_io::display(&dir.join("trials.csv"))
            );
        }
        Ok(Setup {
            prepared,
            graph: cond.graph.clone(),
            world: cond.world.clone(),
            layout: cond.layout.clone(),
            knowledge: knowledge_label(&cond.knowledge),
            stop: stop_label(cond.stop),
            overrides: cond.overrides.clone(),
            sources: exp
                .sources
                .iter()
                .map(|s| file_io::display(&exp_path.parent().unwrap_or(Path::new("")).join(s)))
                .collect(),
            trial,
            seed,
            expected,
        })
    }

    fn print(&self, setup: &Setup, result: &crate::experiment::results::TrialResult) {
        if self.quiet {
            return;
        }
        let (graph, world, seed) = (&setup.graph, &setup.world, setup.seed);
        match self.format {
            Format::Json => {
                let robots: Vec<_> = result
                    .robots
                    .iter()
                    .map(|r| {
                        let mut row = serde_json::Map::new();
                        row.insert("robot".into(), r.robot.into());
                        for (c, f) in console_columns() {
                            row.insert(c.name.into(), f.json(r));
                        }
                        serde_json::Value::Object(row)
                    })
                    .collect();
                println!(
                    "{}",
                    serde_json::json!({"graph": graph, "world": world, "layout": setup.layout, "seed": seed,
                        "time": crate::experiment::results::ticks_seconds(result.ticks), "censored": result.censored, "robots": robots})
                );
            }
            Format::Human => {
                let from = if setup.expected.is_some() || self.from.is_some() {
                    format!(" (trial {} of `{}`)", setup.trial, setup.prepared.name)
                } else {
                    String::new()
                };
                println!(
                    "{graph} in {world}{}, {} robot{}, seed {}{from}: {} after {} s",
                    setup
                        .layout
                        .as_deref()
                        .map(|l| format!(" ({l})"))
                        .unwrap_or_default(),
                    result.robots.len(),
                    if result.robots.len() == 1 { "" } else { "s" },
                    seed,
                    if result.censored {
                        "time cap reached"
                    } else {
                        "stop rule met"
                    },
                    ticks_text(result.ticks)
                );
                // The measure table's console columns, each as wide as its label.
                let header: String = console_columns()
                    .map(|(c, _)| format!("  {}", c.label))
                    .collect();
                println!("robot{header}");
                for r in &result.robots {
                    let cells: String = console_columns()
                        .map(|(c, f)| format!("  {:>1$}", f.console(r), c.label.len()))
                        .collect();
                    println!("{:>5}{cells}", r.robot);
                }
                if let Some(p) = &self.trace {
                    eprintln!(
                        "trace written to {} (what ran: {})",
                        file_io::display(p),
                        file_io::display(&crate::report::trace_csv::sidecar(p))
                    );
                }
            }
        }
    }
}

/// Receives a recorded trial: opens the CSV and page outputs when the world is placed.
struct Sink<'a> {
    setup: &'a Setup,
    csv_opts: &'a TraceOptions,
    page_opts: &'a TraceOptions,
    csv: Option<&'a Path>,
    html: bool,
    /// (CSV side-car, CSV outputs, page side-car, page outputs).
    state: Option<(TraceMeta, Outputs, TraceMeta, Outputs)>,
    error: Option<Failure>,
    /// Whether the recording has the page's columns, which the CSV takes a part of.
    project: bool,
    /// Concepts and states per robot in the recording.
    recorded_concepts: usize,
    recorded_states: usize,
    /// The CSV's concepts, by position in the recording.
    csv_concepts: Vec<usize>,
    buffers: (Vec<f32>, Vec<f32>),
}

impl Sink<'_> {
    fn meta(&self, world: &crate::sim::World, opts: &TraceOptions) -> TraceMeta {
        let s = self.setup;
        crate::experiment::trace::meta(
            &s.prepared,
            world,
            opts,
            s.sources.clone(),
            &s.graph,
            &s.world,
            s.layout.clone(),
            s.knowledge.clone(),
            s.seed,
            s.stop.clone(),
            s.overrides.clone(),
        )
    }
}

impl TraceSink for Sink<'_> {
    fn begin(&mut self, world: &crate::sim::World) {
        let csv_meta = self.meta(world, self.csv_opts);
        let page_meta = self.meta(world, self.page_opts);
        match (
            Outputs::open(&csv_meta, self.csv, false),
            Outputs::open(&page_meta, None, self.html),
        ) {
            (Ok(c), Ok(p)) => self.state = Some((csv_meta, c, page_meta, p)),
            (Err(e), _) | (_, Err(e)) => self.error = Some(e),
        }
    }

    fn tick(&mut self, rows: &TickRows) {
        let Some((csv_meta, csv, _, page)) = &mut self.state else {
            return;
        };
        page.push(rows);
        if !self.project {
            csv.push(rows);
            return;
        }
        // The recording carries every concept and the belief (for the page): the CSV takes
        // the columns it was asked for.
        let n = rows.rows.len();
        let (nc, nb) = (self.recorded_concepts, self.recorded_states);
        let (concepts, belief) = &mut self.buffers;
        concepts.clear();
        belief.clear();
        for r in 0..n {
            concepts.extend(self.csv_concepts.iter().map(|&k| rows.concepts[r * nc + k]));
            if csv_meta.belief {
                belief.extend_from_slice(&rows.belief[r * nb..(r + 1) * nb]);
            }
        }
        csv.push(&TickRows {
            rows: rows.rows,
            concepts,
            belief,
            texts: rows.texts,
        });
    }
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The .world file (not with --trace or --from: a trace or run records its world).
    #[arg(required_unless_present_any = ["trace", "from"], conflicts_with_all = ["trace", "from"])]
    world: Option<PathBuf>,
    /// The world to draw, when the file has several.
    #[arg(long = "world")]
    world_name: Option<String>,
    /// The object layout (default: the first layout of the world in the file).
    #[arg(long)]
    layout: Option<String>,
    /// Seed of the placement (objects, target, robots), as in `fcmsim sim`.
    #[arg(long, default_value_t = 1, value_parser = crate::experiment::runner::parse_seed)]
    seed: u64,
    /// Robots to place.
    #[arg(long, default_value_t = 1)]
    robots: u32,
    /// A trace from `fcmsim sim --trace`: draws its world and each robot's path.
    #[arg(long, conflicts_with_all = ["world_name", "layout", "seed", "robots", "html", "from"])]
    trace: Option<PathBuf>,
    /// A trial of an experiment's run folder (with --condition, --trial and --gif), re-run
    /// from its seed as `fcmsim sim --from` does, and checked against its trials.csv row.
    #[arg(long, value_name = "RUN_DIR", requires_all = ["condition", "trial", "gif"], conflicts_with_all = ["world_name", "layout", "seed", "robots", "html"])]
    from: Option<PathBuf>,
    /// The condition of the trial (with --from).
    #[arg(long, requires = "from")]
    condition: Option<String>,
    /// The trial, 0-based as in trials.csv (with --from).
    #[arg(long, requires = "from")]
    trial: Option<u32>,
    /// The experiment file the run was made from (with --from; default:
    /// experiments/NAME.ron for the run's experiment NAME).
    #[arg(long, requires = "from")]
    experiment: Option<PathBuf>,
    /// The SVG file to write.
    #[arg(short, long, required_unless_present_any = ["html", "gif"])]
    output: Option<PathBuf>,
    /// Also (or instead) write the world as a viewer page.
    #[arg(long, value_name = "FILE")]
    html: Option<PathBuf>,
    /// With --trace or --from: write the trial as an animated GIF, drawn as the viewer page
    /// draws it (headless: no display or browser needed).
    #[arg(long, value_name = "FILE")]
    gif: Option<PathBuf>,
    /// GIF: first second of the trial to show (default: its start).
    #[arg(long, requires = "gif")]
    start: Option<f64>,
    /// GIF: last second of the trial to show (default: its end).
    #[arg(long, requires = "gif")]
    end: Option<f64>,
    /// GIF: trial seconds per second of animation.
    #[arg(long, default_value_t = 10.0, requires = "gif")]
    speed: f64,
    /// GIF: frames per second.
    #[arg(long, default_value_t = 10, requires = "gif")]
    fps: u32,
    /// GIF: width in pixels (the height follows the arena).
    #[arg(long, default_value_t = 640, requires = "gif")]
    width: u32,
    /// GIF: no robot numbers.
    #[arg(long, requires = "gif")]
    no_numbers: bool,
    /// GIF: no trails.
    #[arg(long, requires = "gif")]
    no_trails: bool,
    /// GIF: no text (room names, time, legend); robot numbers are --no-numbers.
    #[arg(long, requires = "gif")]
    no_labels: bool,
}

impl RenderArgs {
    pub fn run(self) -> CmdResult {
        if let (Some(trace), Some(out)) = (&self.trace, &self.gif) {
            return self.gif(trace, out);
        }
        if let (Some(dir), Some(out)) = (&self.from, &self.gif) {
            return self.gif_from(dir, out);
        }
        if self.gif.is_some() {
            return Err(Failure::usage(
                "--gif draws a trial: give --trace FILE, or --from RUN_DIR --condition C --trial K",
            ));
        }
        let (scene, paths, meta) = match (&self.trace, &self.world) {
            (Some(trace), _) => {
                let mut paths: Vec<crate::report::render::Path> = Vec::new();
                let meta = crate::cli::replay::read_trace(trace, &mut |t: &TickRows| {
                    paths.resize(t.rows.len(), Vec::new());
                    for (p, r) in paths.iter_mut().zip(t.rows) {
                        p.push((r.x, r.y));
                    }
                })?;
                (meta.scene.clone(), paths, None)
            }
            (None, Some(path)) => {
                let (scene, meta) = self.world_scene(path)?;
                (scene, Vec::new(), Some(meta))
            }
            (None, None) => return Err(Failure::usage("give a WORLD file or --trace FILE")),
        };
        if let Some(out) = &self.output {
            file_io::write(out, &crate::report::render::world_svg(&scene, &paths))?;
            eprintln!("wrote {}", file_io::display(out));
        }
        if let (Some(out), Some(meta)) = (&self.html, &meta) {
            file_io::write(out, &crate::report::viewer::html(meta, None, None))?;
            eprintln!("wrote {}", file_io::display(out));
        }
        Ok(OK)
    }

    /// The GIF options, or why they are wrong.
    fn gif_options(&self) -> Result<crate::report::animation::GifOptions, Failure> {
        if !(self.speed.is_finite() && self.speed > 0.0) || self.fps == 0 {
            return Err(Failure::usage("--speed and --fps must be positive"));
        }
        for (flag, v) in [("--start", self.start), ("--end", self.end)] {
            if v.is_some_and(|v| !(v.is_finite() && v >= 0.0)) {
                return Err(Failure::usage(format!(
                    "{flag} must be a time in seconds, 0 or more"
                )));
            }
        }
        if let (Some(a), Some(b)) = (self.start, self.end)
            && b < a
        {
            return Err(Failure::usage(format!("--end {b} is before --start {a}")));
        }
        Ok(crate::report::animation::GifOptions {
            width: self.width,
            start: self.start,
            end: self.end,
            speed: self.speed,
            fps: self.fps,
            numbers: !self.no_numbers,
            trails: !self.no_trails,
            labels: !self.no_labels,
        })
    }

    /// Encodes and writes the GIF of `frames` (and the SVG of its paths when asked).
    fn write_gif(
        &self,
        meta: &TraceMeta,
        frames: &crate::report::viewer::Frames,
        paths: &[crate::report::render::Path],
        out: &Path,
        opts: &crate::report::animation::GifOptions,
    ) -> CmdResult {
        let bytes = crate::report::animation::gif(meta, frames, opts)
            .map_err(|e| Failure::usage(format!("--gif: {e}")))?;
        std::fs::write(out, &bytes)
            .map_err(|e| Failure::usage(format!("cannot write {}: {e}", file_io::display(out))))?;
        eprintln!(
            "wrote {} ({} KiB, {} frames)",
            file_io::display(out),
            bytes.len() / 1024,
            crate::report::animation::schedule(meta, frames.ticks(), opts).len()
        );
        if let Some(svg) = &self.output {
            file_io::write(svg, &crate::report::render::world_svg(&meta.scene, paths))?;
            eprintln!("wrote {}", file_io::display(svg));
        }
        Ok(OK)
    }

    /// `--from DIR --condition C --trial K --gif F`: the trial re-run from its seed (as
    /// `fcmsim sim --from` does, and checked against the run's trials.csv), as an animation.
    fn gif_from(&self, dir: &Path, out: &Path) -> CmdResult {
        let opts = self.gif_options()?;
        let (Some(condition), Some(trial)) = (&self.condition, self.trial) else {
            return Err(Failure::usage("--from needs --condition and --trial"));
        };
        if !dir.join("run.json").is_file() {
            return Err(Failure::usage(format!(
                "{} is not a run folder: it has no run.json (`fcmsim run EXPERIMENT` writes one)",
                file_io::display(dir)
            )));
        }
        let mut sim = SimArgs::replay_of(dir, condition, trial, self.experiment.as_deref())?;
        sim.page_only = true;
        sim.quiet = true;
        let mut run = RunOutput::default();
        let code = sim.run_once(None, &mut run)?;
        if code != OK {
            return Ok(code);
        }
        let (Some(meta), Some(frames)) = (run.meta, run.frames) else {
            return Err(Failure::failed("the trial recorded nothing"));
        };
        let n = frames.robots();
        let paths: Vec<crate::report::render::Path> = (0..n)
            .map(|r| frames.rows().chunks(n).map(|f| (f[r].x, f[r].y)).collect())
            .collect();
        self.write_gif(&meta, &frames, &paths, out, &opts)
    }

    /// `--gif`: the trace's frames as an animation (and the SVG too when asked).
    fn gif(&self, trace: &Path, out: &Path) -> CmdResult {
        let opts = self.gif_options()?;
        let meta = crate::cli::replay::read_meta(trace)?;
        let mut frames = crate::report::viewer::Frames::new(&meta);
        let mut paths: Vec<crate::report::render::Path> = Vec::new();
        crate::cli::replay::read_trace(trace, &mut |t: &TickRows| {
            frames.push(t);
            paths.resize(t.rows.len(), Vec::new());
            for (p, r) in paths.iter_mut().zip(t.rows) {
                p.push((r.x, r.y));
            }
        })?;
        frames.finish();
        self.write_gif(&meta, &frames, &paths, out, &opts)
    }

    /// The placed world of `path` (as `fcmsim sim` places it with the same seed), with a
    /// side-car describing it for the page.
    fn world_scene(
        &self,
        path: &Path,
    ) -> Result<(crate::experiment::trace::Scene, TraceMeta), Failure> {
        let checked = load::checked_or_fail(std::slice::from_ref(&path.to_path_buf()))?;
        let world = choose(
            "world",
            "--world",
            self.world_name.clone(),
            own_items(&checked, path, world_name),
            path,
        )?;
        let layout = self
            .layout
            .clone()
            .or_else(|| checked.layouts(&world).first().map(|s| s.to_string()));
        let model = checked
            .world(&world, layout.as_deref(), &Default::default())
            .map_err(|d| {
                file_io::print_diagnostics(&d, checked.sources(), Format::Human, false);
                Failure::failed(format!("world `{world}` has errors"))
            })?;
        let mut rng = crate::rng::derive(self.seed, &[crate::rng::stream::WORLD]);
        let spec = model.for_trial(&mut rng);
        let params = crate::sim::SimParams::default();
        let placed = crate::sim::World::build_with(&spec, self.robots as usize, &params, &mut rng)
            .map_err(|e| Failure::failed(e.to_string()))?;
        let scene = crate::experiment::trace::Scene::of(&placed, params.robot_radius);
        let meta = TraceMeta {
            format: crate::experiment::trace::FORMAT.into(),
            format_version: crate::experiment::trace::FORMAT_VERSION,
            fcmsim: env!("CARGO_PKG_VERSION").into(),
            sources: vec![file_io::display(path)],
            graph: String::new(),
            world,
            layout,
            knowledge: None,
            seed: self.seed,
            robots: self.robots,
            stop: String::new(),
            max_ticks: 0,
            ticks_per_second: params.ticks_per_second,
            params: crate::sim::params::all_params(&params)
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
            overrides: BTreeMap::new(),
            behaviours: Vec::new(),
            states: Vec::new(),
            concepts: Vec::new(),
            belief: false,
            observations: Vec::new(),
            scene: scene.clone(),
            ticks: 0,
            completed: false,
        };
        Ok((scene, meta))
    }
}

/// The rows of `cname` trial `trial` in the run folder `dir` (of the experiment `run`, with the
/// run's seed), read as `report` reads them: `trials.csv` in its current or its former format,
/// with the trial's behaviour times; `None` if the folder does not hold the trial.
fn recorded_trial(
    dir: &Path,
    run: &crate::experiment::schema::Experiment,
    cname: &str,
    trial: u32,
) -> Result<Option<crate::experiment::results::TrialResult>, Failure> {
    use crate::experiment::csvio::{self, Expect};
    let prefix = format!("{},{trial},", csvio::field(cname));
    let rows_of = |path: &Path| -> Result<Option<String>, Failure> {
        if !path.is_file() {
            return Ok(None);
        }
        let text = file_io::read(path)?;
        let mut lines = text.lines();
        let head = lines.next().unwrap_or("");
        let rows: String = lines
            .filter(|l| l.starts_with(&prefix))
            .map(|l| format!("{l}\n"))
            .collect();
        Ok(Some(format!("{head}\n{rows}")))
    };
    let expect = Expect {
        experiment: run,
        shard: None,
    };
    let csv = dir.join("trials.csv");
    let refuse = |path: &Path, e: csvio::CsvError| {
        Failure::usage(format!("{}: {e}", file_io::display(path)))
    };
    let Some(text) = rows_of(&csv)? else {
        return Ok(None);
    };
    let mut found =
        csvio::read_trials(&text, &file_io::display(&csv), expect).map_err(|e| refuse(&csv, e))?;
    let behaviours = dir.join(crate::experiment::measure::BEHAVIOUR_FILE);
    if !found.legacy
        && let Some(text) = rows_of(&behaviours)?
    {
        csvio::read_behaviours(&text, &file_io::display(&behaviours), expect, &mut found)
            .map_err(|e| refuse(&behaviours, e))?;
    }
    Ok(found.trials.into_values().next())
}

/// A trial's rows as a run writes them (`trials.csv`, then `behaviour_time.csv`), to compare.
fn recorded_text(t: &crate::experiment::results::TrialResult) -> String {
    format!("{}{}", t.to_csv(), t.behaviours_csv())
}
