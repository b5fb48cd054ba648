//! One trial end to end: a condition is prepared once (graph checked and compiled, world and
//! knowledge resolved, overrides applied), then each trial builds its world, knowledge and
//! controller from its own seed and runs the simulator.
//!
//! `fcmsim run`, `fcmsim sim` and `fcmsim bench` all go through [`Prepared`], so a single
//! trial from the command line is exactly a trial of an experiment.

use std::collections::BTreeMap;

use crate::check::lints::experiment::{
    BAD_OVERRIDE, COMPILE_ERROR, PARAMETER_RANGE, STOP_UNREACHABLE,
};
use crate::check::lints::names::{UNKNOWN_NAME, WRONG_KIND};
use crate::check::{Checked, Overrides};
use crate::compile::KnowledgeBinding;
use crate::compile::eval::{NodeEvent, Runtimes};
use crate::compile::{Plan, PlanController};
use crate::diag::{Diagnostic, Span};
pub use crate::experiment::overrides::{
    OverrideFault, SimParamError, check_override_value, check_sim_parameter, override_fault,
    override_help, parse_override, set_sim_parameter,
};
use crate::experiment::results::{MeetingKind, MeetingResult, RobotResult, TrialResult};
use crate::experiment::schema::{Anchors, Condition, KnowledgeChoice, Stop};
use crate::knowledge::Hmm;
use crate::knowledge::table::KnowledgeSpec;
use crate::rng::{self, stream};
use crate::sim::{PlacementError, Reads, Sim, SimParams, StopRule, TraceRow, TrialOutcome, World};

/// A condition ready to run: everything that does not depend on the trial's seed.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub name: String,
    pub plan: Plan,
    pub world: crate::check::WorldModel,
    /// The knowledge table, bound to the world's objects.
    pub knowledge: Option<KnowledgeSpec>,
    pub params: SimParams,
    pub robots: usize,
    pub stop: StopRule,
    pub max_ticks: u64,
}

/// Why a trial could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrialError {
    #[error("trial {trial} of `{condition}`: {source}")]
    Placement {
        condition: String,
        trial: u32,
        #[source]
        source: PlacementError,
    },
}

/// Converts a condition's stop rule.
pub fn stop_rule(stop: Stop) -> StopRule {
    match stop {
        Stop::FirstFound => StopRule::FirstFound,
        Stop::AllFound => StopRule::AllFound,
        Stop::Aggregated(k) => StopRule::Aggregated(k),
        Stop::Gathered(k) => StopRule::Gathered(k),
    }
}

/// Prepares `condition` against the checked sources. `at` is where problems are reported
/// when they have no span of their own (the condition's name in the experiment file).
pub fn prepare(
    checked: &Checked,
    condition: &Condition,
    at: Span,
) -> Result<Prepared, Vec<Diagnostic>> {
    prepare_at(checked, condition, &Anchors::only(at))
}

/// [`prepare`] for a condition of an experiment file: a problem that an override or the
/// layout causes in a `.fcm`/`.world` file is reported at the `.ron` key that set it
/// ([`Anchors`]), with the place in the other file as a related label.
pub fn prepare_at(
    checked: &Checked,
    condition: &Condition,
    anchors: &Anchors,
) -> Result<Prepared, Vec<Diagnostic>> {
    let at = anchors.condition;
    let mut errors = Vec::new();
    let mut overrides = Overrides::new();
    let mut params = SimParams::default();
    for (path, text) in &condition.overrides {
        match parse_override(path, text) {
            Err(e) => errors.push(
                BAD_OVERRIDE
                    .at(at, format!("override `{path}` = `{text}`: {e}"))
                    .with_help(override_help(path)),
            ),
            Ok(q) if check_override_value(path, q).is_err() => {
                if let Err(e) = check_override_value(path, q) {
                    errors.push(PARAMETER_RANGE.at(at, e));
                }
            }
            Ok(q) => {
                if let Some(name) = path.strip_prefix("sim.") {
                    if let Err(e) = set_sim_parameter(&mut params, name, q) {
                        errors.push(e.at(at));
                    }
                } else {
                    overrides.insert(path.clone(), q);
                }
            }
        }
    }
    // NOTE: an override applies to whichever item uses it (graph constants and instance
    // parameters, or world constants); an override none of them uses is an error.
    let (graph_overrides, world_overrides) = split_overrides(checked, condition, &overrides);
    let model = checked
        .graph(&condition.graph, &graph_overrides)
        .map_err(|e| {
            let paths: Vec<&String> = graph_overrides.keys().collect();
            place(checked, e, anchors, &paths, false)
        });
    let world = checked
        .world(
            &condition.world,
            condition.layout.as_deref(),
            &world_overrides,
        )
        .map_err(|e| {
            let paths: Vec<&String> = world_overrides.keys().collect();
            place(checked, e, anchors, &paths, true)
        });
    // A world error under overrides may come from an overridden value, which has no span of
    // its own in the world file: say which overrides were in force.
    let world = world.map_err(|errs| {
        if world_overrides.is_empty() {
            return errs;
        }
        let list: Vec<String> = world_overrides
            .keys()
            .map(|k| format!("{k} = {}", condition.overrides[k]))
            .collect();
        let note = format!(
            "condition `{}` overrides {} in this world",
            condition.name,
            list.join(", ")
        );
        errs.into_iter()
            .map(|mut d| {
                d.help = Some(match d.help.take() {
                    Some(h) => format!("{h}; {note}"),
                    None => note.clone(),
                });
                d
            })
            .collect()
    });
    let (model, mut world) = match (model, world) {
        (Ok(m), Ok(w)) => (m, w),
        (m, w) => {
            errors.extend(m.err().unwrap_or_default());
            errors.extend(w.err().unwrap_or_default());
            return Err(relocate(errors, at));
        }
    };
    if let Some(room) = &condition.start {
        match world.spec.rooms.iter().find(|r| &r.name == room) {
            Some(r) => world.spec.start = r.rect,
            None => {
                let names = world.spec.rooms.iter().map(|r| r.name.as_str());
                let mut d = UNKNOWN_NAME.at(
                    at,
                    format!(
                        "world `{}` has no room `{room}` to start in",
                        condition.world
                    ),
                );
                if let Some(s) = crate::diag::suggest(room, names) {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
                errors.push(d);
            }
        }
    }
    // A stop rule no trial can meet (experiment files report it where it is written).
    if let Some((rule, k)) = condition.stop.gathering()
        && k > condition.robots
    {
        let place = if rule == "Gathered" { "at" } else { "on" };
        errors.push(
            STOP_UNREACHABLE
                .at(
                    at,
                    format!(
                        "the trial stops when {k} robots are {place} the target at once, but it has {}",
                        condition.robots
                    ),
                )
                .with_help(format!("use at least {k} robots or a smaller aggregate")),
        );
    }
    // More robots than the start region holds is known before any trial runs: say so here,
    // with the region's capacity, rather than as a placement failure in trial 0.
    let capacity = crate::check::world::robot_capacity(world.spec.start);
    if condition.robots > capacity {
        errors.push(
            Diagnostic::error(
                "overcrowded",
                at,
                format!(
                    "{} robots do not fit in the start region of `{}` (about {capacity} fit)",
                    condition.robots, condition.world
                ),
            )
            .with_help("use fewer robots, a larger `start` region, or `start anywhere`"),
        );
    }
    let knowledge = match condition.knowledge.table() {
        None => None,
        Some(name) => match checked.knowledge(name, &Overrides::new()) {
            Ok(k) => {
                let kind_ok = match &condition.knowledge {
                    KnowledgeChoice::Learned(_) => k.learning.is_some(),
                    KnowledgeChoice::Randomised(_) => {
                        matches!(
                            k.emission,
                            crate::knowledge::table::Emission::Uniform { .. }
                        )
                    }
                    _ => k.learning.is_none(),
                };
                if !kind_ok {
                    let what = match &condition.knowledge {
                        KnowledgeChoice::Learned(_) => "a learning model (with `learning`)",
                        KnowledgeChoice::Randomised(_) => {
                            "a randomised table (`emission uniform(lo, hi)`)"
                        }
                        _ => "a prior table (not a learning model)",
                    };
                    errors.push(
                        WRONG_KIND.at(at, format!("knowledge `{name}` is not {what}"))
                            .with_help("use Prior(..) for tables, Randomised(..) for uniform emissions, Learned(..) for learning models"),
                    );
                }
                // A table written for another world must match this one's rooms and
                // objects by name.
                errors.extend(checked.knowledge_world(name, &condition.world, at));
                Some(crate::check::knowledge::bind_to_world(&k, &world.spec))
            }
            Err(e) => {
                errors.extend(e);
                None
            }
        },
    };
    let plan = match crate::compile::compile(&model) {
        Ok(p) => Some(p),
        Err(e) => {
            errors.push(COMPILE_ERROR.at(
                at,
                format!("graph `{}` does not compile: {e}", condition.graph),
            ));
            None
        }
    };
    let plan = match plan {
        Some(plan) if errors.is_empty() => plan,
        _ => return Err(relocate(errors, at)),
    };
    Ok(Prepared {
        name: condition.name.clone(),
        plan,
        world,
        knowledge,
        params,
        robots: condition.robots as usize,
        stop: stop_rule(condition.stop),
        max_ticks: condition.max_ticks,
    })
}

/// Moves the errors that a condition's settings caused in a source file to the `.ron` key
/// that set them: the override whose path (or last segment) the diagnostic names or spans,
/// else the only override in force, else the `overrides` key; for a world without
/// overrides, the layout. The source location stays, as a related label and in the help.
fn place(
    checked: &Checked,
    diags: Vec<Diagnostic>,
    anchors: &Anchors,
    paths: &[&String],
    world: bool,
) -> Vec<Diagnostic> {
    let sources = checked.sources();
    let ron = anchors.condition.file;
    diags
        .into_iter()
        .map(|mut d| {
            let span = d.primary.span;
            if span.file == ron || span.is_empty() {
                return d;
            }
            let file = sources.get(span.file);
            let under = file
                .text
                .get(span.start as usize..span.end as usize)
                .unwrap_or("");
            let names = |p: &str| {
                let last = p.rsplit('.').next().unwrap_or(p);
                d.message.contains(&format!("`{p}`")) || under == p || under == last
            };
            let named: Vec<&String> = paths.iter().copied().filter(|p| names(p)).collect();
            let anchor = match (&named[..], paths) {
                ([one], _) | ([], [one]) => anchors.overrides.get(one.as_str()).copied(),
                // Nothing was overridden: a world's problem is its layout's; a graph's is
                // not the experiment's to place.
                ([], []) if world => anchors.layout,
                ([], []) => None,
                _ => anchors.overrides_key,
            };
            let Some(anchor) = anchor else {
                return d;
            };
            let (line, col) = sources.line_col(span.file, span.start);
            let place = format!("{}:{line}:{col}", file.name);
            let used = if d.primary.message.is_empty() {
                "used here, from the experiment".to_string()
            } else {
                d.primary.message.clone()
            };
            d.secondary.insert(
                0,
                crate::diag::Label {
                    span,
                    message: used.clone(),
                },
            );
            d.primary = crate::diag::Label {
                span: anchor,
                message: if paths.is_empty() {
                    "this layout".into()
                } else {
                    "set here".into()
                },
            };
            let note = format!("{place}: {used}");
            d.help = Some(match d.help.take() {
                Some(h) => format!("{h}; {note}"),
                None => note,
            });
            d
        })
        .collect()
}

/// Adds `d` to `diags` unless the same problem is there already (same code, message and
/// place, as an error in `defaults` is for every condition that inherits it); the related
/// labels of a repeat join the first.
pub fn merge(diags: &mut Vec<Diagnostic>, d: Diagnostic) {
    match diags
        .iter_mut()
        .find(|o| o.code == d.code && o.message == d.message && o.primary.span == d.primary.span)
    {
        Some(o) => {
            for l in d.secondary {
                if !o.secondary.contains(&l) {
                    o.secondary.push(l);
                }
            }
        }
        None => diags.push(d),
    }
}

/// Splits overrides between the graph and the world by the parameters each declares
/// ([`Checked::parameters`], [`Checked::world_parameters`]): a constant both use goes to both;
/// a path neither knows goes to the graph, whose resolution reports it as `unknown-override`
/// with a did-you-mean.
fn split_overrides(
    checked: &Checked,
    condition: &Condition,
    all: &Overrides,
) -> (Overrides, Overrides) {
    let in_graph = checked.parameters(&condition.graph);
    let in_world = checked.world_parameters(&condition.world, condition.layout.as_deref());
    let mut graph = Overrides::new();
    let mut world = Overrides::new();
    for (path, q) in all {
        if in_world.contains_key(path) {
            world.insert(path.clone(), *q);
        }
        if in_graph.contains_key(path) || !in_world.contains_key(path) {
            graph.insert(path.clone(), *q);
        }
    }
    (graph, world)
}

/// Diagnostics produced without a span of their own (empty span at offset 0 of some file) are
/// moved to the condition that asked for them.
fn relocate(diags: Vec<Diagnostic>, at: Span) -> Vec<Diagnostic> {
    diags
        .into_iter()
        .map(|mut d| {
            if d.primary.span.is_empty() && d.primary.span.start == 0 {
                d.primary.span = at;
            }
            d
        })
        .collect()
}

impl Prepared {
    /// Builds the trial's world and controller from `seed` (stream derivation in [`crate::rng`]).
    pub fn start(&self, seed: u64) -> Result<(Sim, PlanController), PlacementError> {
        let mut world_rng = rng::derive(seed, &[stream::WORLD]);
        let spec = self.world.for_trial(&mut world_rng);
        let world = World::build_with(&spec, self.robots, &self.params, &mut world_rng)?;
        let binding = match &self.knowledge {
            None => KnowledgeBinding::none(),
            Some(k) => {
                let mut krng = rng::derive(seed, &[stream::KNOWLEDGE]);
                let hmm = Hmm::from_spec(k, k.observations.len(), &mut krng);
                let index: BTreeMap<&str, u16> = k
                    .observations
                    .iter()
                    .enumerate()
                    .map(|(i, o)| (o.as_str(), i as u16))
                    .collect();
                let obs_of_blob = spec
                    .blobs
                    .iter()
                    .map(|b| index.get(b.name.as_str()).copied())
                    .collect();
                KnowledgeBinding::new(Some(hmm), obs_of_blob)
            }
        }
        .with_world(&spec.blobs);
        let controller = PlanController::new(
            self.plan.clone(),
            binding,
            self.robots,
            rng::derive(seed, &[stream::CONTROLLER]),
        );
        let sim = Sim::new(
            world,
            self.params.clone(),
            rng::derive(seed, &[stream::NOISE]),
        );
        Ok((sim, controller))
    }

    /// What the plan reads of the sensor frame beyond what every plan gets: odometry and
    /// bearings are read by knowledge nodes only (no sensor device reads them), those whose
    /// runtime says so (`SwarmRuntime::READS`: the landmark nodes).
    pub fn reads(&self) -> Reads {
        Runtimes::reads(&self.plan)
    }

    /// [`Prepared::start`] for a run whose product is the trial's results and the controller's
    /// outputs, not the frame: the simulator skips the sensor parts the plan does not read
    /// ([`Prepared::reads`]), and the controller the nodes its tick does not read
    /// ([`PlanController::skip_unread`]). The trial is bit for bit the one [`Prepared::start`]
    /// makes; only the unread parts of the frame, [`Sim::odometry`] and the unread nodes'
    /// values differ.
    pub fn start_for_results(&self, seed: u64) -> Result<(Sim, PlanController), PlacementError> {
        let (mut sim, mut controller) = self.start(seed)?;
        sim.set_reads(self.reads());
        controller.skip_unread();
        Ok((sim, controller))
    }

    /// Runs one trial to its stop rule or time cap. With a landmark node in the plan, the
    /// trial's NEAR/FAR meetings are recorded too (see `Meetings`).
    pub fn run(&self, trial: u32, seed: u64) -> Result<TrialResult, TrialError> {
        let (mut sim, mut controller) =
            self.start_for_results(seed)
                .map_err(|source| TrialError::Placement {
                    condition: self.name.clone(),
                    trial,
                    source,
                })?;
        // NOTE: the same loop as `Sim::run`, with the nodes' events read between ticks when
        // some node records them; reading only reads state, so the trial itself is exactly
        // what `Sim::run` would make.
        let mut meetings = controller.records_events().then(Meetings::default);
        let mut completed = false;
        while sim.tick() < self.max_ticks {
            sim.step(&mut controller);
            if let Some(m) = &mut meetings {
                m.observe(&sim, &controller);
            }
            if sim.stop_met(self.stop) {
                completed = true;
                break;
            }
        }
        let mut result = self.result(trial, seed, &sim.outcome(completed));
        result.meetings = meetings.map(|m| m.found);
        Ok(result)
    }

    /// Runs one trial, handing every robot's state of every tick to `sink`.
    pub fn run_traced(
        &self,
        seed: u64,
        sink: &mut impl FnMut(&TraceRow),
    ) -> Result<TrialOutcome, PlacementError> {
        let (mut sim, mut controller) = self.start(seed)?;
        while sim.tick() < self.max_ticks && !sim.stop_met(self.stop) {
            sim.step_traced(&mut controller, sink);
        }
        Ok(sim.outcome(sim.stop_met(self.stop)))
    }

    /// The trial's results from the simulator's outcome.
    pub fn result(&self, trial: u32, seed: u64, outcome: &TrialOutcome) -> TrialResult {
        TrialResult {
            condition: self.name.clone(),
            trial,
            seed,
            ticks: outcome.ticks,
            censored: !outcome.completed,
            robots: outcome
                .metrics
                .iter()
                .enumerate()
                .map(|(i, m)| RobotResult {
                    robot: i as u32,
                    search_ticks: m.search_tick,
                    learning_ticks: m.learn_tick,
                    room_changes: m.rooms.len().saturating_sub(1) as u32,
                    distance: m.distance,
                    max_room_changes_100s: m
                        .max_room_changes_within(100 * u64::from(m.ticks_per_second)),
                    longest_gateway_ticks: u64::from(m.longest_gateway_ticks),
                    behaviour_ticks: behaviour_ticks(&self.plan.behaviours, m),
                })
                .collect(),
            meetings: None,
        }
    }
}

/// The NEAR/FAR meetings of one trial, gathered tick by tick from the landmark nodes.
///
/// A pair of robots in conflict (of one kind) on consecutive ticks is one meeting, at its first
/// tick: a FAR robot that keeps a far landmark in view next to a NEAR neighbour is in conflict
/// every tick they stay in range (the landmark switches it back to far each tick), and that is
/// one encounter, not one per tick. The
/// distances are ground truth (the simulator's poses and the target disk's centre at the end of
/// the meeting's first tick), which the controllers never see.
#[derive(Debug, Default)]
struct Meetings {
    found: Vec<MeetingResult>,
    /// (far, near, kind) in conflict on the previous tick and on this one, sorted.
    previous: Vec<(u32, u32, MeetingKind)>,
    current: Vec<(u32, u32, MeetingKind)>,
}

impl Meetings {
    fn observe(&mut self, sim: &Sim, controller: &PlanController) {
        self.current.clear();
        let tick = sim.tick().saturating_sub(1);
        let target = sim.world().target.as_ref().map(|t| t.center);
        let (current, previous, found) = (&mut self.current, &self.previous, &mut self.found);
        controller.events(|event| {
            let NodeEvent::Meeting(m) = event;
            // NOTE: two robots in range usually hear each other both ways: one meeting.
            let pair = (m.far, m.near, m.kind);
            if current.contains(&pair) {
                return;
            }
            current.push(pair);
            if previous.binary_search(&pair).is_ok() {
                return;
            }
            let distance = |r: u32| match target {
                Some(c) => (sim.pose(r as usize).pos - c).length() as f64,
                None => f64::NAN,
            };
            found.push(MeetingResult {
                tick,
                kind: m.kind,
                far_robot: m.far,
                near_robot: m.near,
                hop: m.hop,
                far_distance: distance(m.far),
                near_distance: distance(m.near),
            });
        });
        self.current.sort_unstable();
        std::mem::swap(&mut self.previous, &mut self.current);
    }
}

/// A robot's behaviour time by name, in the plan's behaviour order, zeros left out; ticks with
/// no behaviour (or one beyond the counted slots) as `none`.
fn behaviour_ticks(names: &[String], m: &crate::sim::metrics::RobotMetrics) -> Vec<(String, u64)> {
    use crate::sim::metrics::BEHAVIOUR_SLOTS;
    let counted = names.len().min(BEHAVIOUR_SLOTS - 1);
    let mut out: Vec<(String, u64)> = names[..counted]
        .iter()
        .zip(&m.behaviour_ticks)
        .filter(|(_, t)| **t > 0)
        .map(|(n, t)| (n.clone(), u64::from(*t)))
        .collect();
    let rest: u64 = m.behaviour_ticks[counted..]
        .iter()
        .map(|&t| u64::from(t))
        .sum();
    if rest > 0 {
        out.push(("none".to_string(), rest));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::Quantity;
    use crate::sim::params::{PARAMS, all_params};

    #[test]
    fn every_settable_parameter_is_set_and_every_other_refused() {
        for info in PARAMS {
            let mut p = SimParams::default();
            let value = info.max;
            let r = set_sim_parameter(&mut p, info.name, Quantity::plain(value));
            if info.settable {
                assert_eq!(r, Ok(()), "{}", info.name);
                let (_, got) = all_params(&p)
                    .into_iter()
                    .find(|(n, _)| *n == info.name)
                    .unwrap();
                // f32 fields hold the nearest f32 (`all_params` reads its shortest decimal).
                assert!(
                    (got - value).abs() <= 1e-6 * value.abs(),
                    "{} was not set: {got}",
                    info.name
                );
            } else {
                assert!(matches!(r, Err(SimParamError::Range(_))), "{}", info.name);
            }
        }
    }

    #[test]
    fn the_motion_model_is_set_by_name() {
        use crate::sim::motion::Motion;
        let q = parse_override("sim.motion", " arc").unwrap();
        let mut p = SimParams::default();
        assert_eq!(p.motion, Motion::Argos);
        set_sim_parameter(&mut p, "motion", q).unwrap();
        assert_eq!(p.motion, Motion::Arc);
        set_sim_parameter(
            &mut p,
            "motion",
            parse_override("sim.motion", "argos").unwrap(),
        )
        .unwrap();
        assert_eq!(p.motion, Motion::Argos);
        for bad in ["fast", "1", "0.5", ""] {
            let e = parse_override("sim.motion", bad).unwrap_err();
            assert!(e.contains("one of arc, argos"), "{e}");
        }
        // A number is the name's index (as side-cars hold it); no other number is a model.
        let e = set_sim_parameter(&mut p, "motion", Quantity::plain(0.5)).unwrap_err();
        assert!(matches!(e, SimParamError::Range(_)), "{e:?}");
        assert_eq!(parse_override("avoid.w", "-0.4 m/s").unwrap().value, -0.4);
    }

    #[test]
    fn out_of_range_values_are_refused() {
        let mut p = SimParams::default();
        for (name, v) in [
            ("proximity_noise", 5.0),
            ("rab_drop", 1.5),
            ("rab_drop", -0.1),
            ("max_wheel_speed", 0.5),
            ("max_wheel_speed", 0.0),
            ("camera_range", 1e39),
            ("camera_range", f64::NAN),
            ("odometry_error", 0.95),
        ] {
            let e = set_sim_parameter(&mut p, name, Quantity::plain(v)).unwrap_err();
            assert!(matches!(e, SimParamError::Range(_)), "{name} = {v}");
        }
        assert_eq!(p, SimParams::default(), "nothing was set");
        let e = set_sim_parameter(&mut p, "proximity_noise", Quantity::plain(5.0)).unwrap_err();
        assert!(e.message().contains("write 0.05 for 5%"), "{}", e.message());
        let e = set_sim_parameter(&mut p, "proximty_noise", Quantity::plain(0.1)).unwrap_err();
        assert!(e.message().contains("did you mean `sim.proximity_noise`"));
        let e = set_sim_parameter(&mut p, "camera_range", Quantity::parse("2 s").unwrap());
        assert!(matches!(e, Err(SimParamError::Unit(_))), "{e:?}");
        set_sim_parameter(&mut p, "camera_range", Quantity::parse("50 cm").unwrap()).unwrap();
        assert_eq!(p.camera_range, 0.5);
    }
}
