//! One trial end to end: a condition is prepared once (graph checked and compiled, world and
//! knowledge resolved, overrides applied), then each trial builds its world, knowledge and
//! controller from its own seed and runs the simulator.
//!
//! `fcmsim run`, `fcmsim sim` and `fcmsim bench` all go through [`Prepared`], so a single
//! trial from the command line is exactly a trial of an experiment.

use std::collections::BTreeMap;

use crate::check::lints::experiment::{BAD_OVERRIDE, COMPILE_ERROR};
use crate::check::{Checked, Overrides, Quantity};
use crate::compile::eval::NodeEvent;
use crate::compile::hmm_slot::KnowledgeBinding;
use crate::compile::landmark_slot;
use crate::compile::{Plan, PlanController};
use crate::diag::{Diagnostic, Span};
use crate::experiment::results::{MeetingKind, MeetingResult, RobotResult, TrialResult};
use crate::experiment::spec::{Condition, KnowledgeChoice, Stop};
use crate::knowledge::Hmm;
use crate::knowledge::spec::KnowledgeSpec;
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

/// The simulator parameters an override path `sim.NAME` can set, with their meaning.
pub const SIM_PARAMETERS: &[(&str, &str)] = &[
    (
        "sim.proximity_range",
        "proximity range beyond the body surface, m",
    ),
    (
        "sim.proximity_noise",
        "half-width of uniform proximity noise, reading units",
    ),
    ("sim.camera_range", "camera range, m"),
    ("sim.rab_range", "range-and-bearing range, m"),
    (
        "sim.rab_drop",
        "probability that a message is lost on one link",
    ),
    (
        "sim.rab_range_noise",
        "half-width of uniform range noise, m",
    ),
    (
        "sim.rab_bearing_noise",
        "half-width of uniform bearing noise, rad",
    ),
    (
        "sim.odometry_error",
        "systematic odometry error factor e (factors in [1-e, 1+e])",
    ),
    ("sim.max_wheel_speed", "largest wheel speed, m/s"),
];

/// Sets simulator parameter `name` (without the `sim.` prefix) to `value` (SI units).
pub fn set_sim_parameter(params: &mut SimParams, name: &str, value: f64) -> Result<(), String> {
    let v = value as f32;
    let nonneg = |x: f64| {
        if x.is_finite() && x >= 0.0 {
            Ok(())
        } else {
            Err(format!(
                "`sim.{name}` must be a finite number >= 0, not {x}"
            ))
        }
    };
    nonneg(value)?;
    match name {
        "proximity_range" => params.proximity_range = v,
        "proximity_noise" => params.proximity_noise = v,
        "camera_range" => params.camera_range = v,
        "rab_range" => params.rab_range = v,
        "rab_drop" if value <= 1.0 => params.rab_drop = value,
        "rab_drop" => return Err(format!("`sim.rab_drop` is a probability, not {value}")),
        "rab_range_noise" => params.rab_range_noise = v,
        "rab_bearing_noise" => params.rab_bearing_noise = v,
        "odometry_error" if value < 1.0 => params.odometry_error = v,
        "odometry_error" => {
            return Err(format!("`sim.odometry_error` must be below 1, not {value}"));
        }
        "max_wheel_speed" if value > 0.0 => params.max_wheel_speed = v,
        "max_wheel_speed" => return Err("`sim.max_wheel_speed` must be positive".into()),
        _ => {
            let names = SIM_PARAMETERS.iter().map(|(n, _)| &n[4..]);
            let help = crate::diag::suggest(name, names)
                .map(|s| format!(" (did you mean `sim.{s}`?)"))
                .unwrap_or_default();
            return Err(format!("unknown simulator parameter `sim.{name}`{help}"));
        }
    }
    Ok(())
}

/// Converts a condition's stop rule.
pub fn stop_rule(stop: Stop) -> StopRule {
    match stop {
        Stop::FirstFound => StopRule::FirstFound,
        Stop::AllFound => StopRule::AllFound,
        Stop::Aggregated(k) => StopRule::Aggregated(k),
    }
}

/// Prepares `condition` against the checked sources. `at` is where problems are reported
/// when they have no span of their own (the condition's name in the experiment file).
pub fn prepare(
    checked: &Checked,
    condition: &Condition,
    at: Span,
) -> Result<Prepared, Vec<Diagnostic>> {
    let mut errors = Vec::new();
    let mut overrides = Overrides::new();
    let mut params = SimParams::default();
    for (path, text) in &condition.overrides {
        match Quantity::parse(text) {
            Err(e) => errors.push(
                BAD_OVERRIDE
                    .at(at, format!("override `{path}` = `{text}`: {e}"))
                    .with_help(
                        "write a number, optionally with a unit: \"-0.4 m/s\", \"2 m\", \"0.5\"",
                    ),
            ),
            Ok(q) => {
                if let Some(name) = path.strip_prefix("sim.") {
                    if let Err(e) = set_sim_parameter(&mut params, name, q.value) {
                        errors.push(BAD_OVERRIDE.at(at, e));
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
    let model = checked.graph(&condition.graph, &graph_overrides);
    let world = checked.world(
        &condition.world,
        condition.layout.as_deref(),
        &world_overrides,
    );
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
                let mut d = Diagnostic::error(
                    "unknown-name",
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
                        matches!(k.emission, crate::knowledge::spec::Emission::Uniform { .. })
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
                        Diagnostic::error("wrong-kind", at, format!("knowledge `{name}` is not {what}"))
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
        };
        let mut controller = PlanController::new(
            self.plan.clone(),
            binding,
            self.robots,
            rng::derive(seed, &[stream::CONTROLLER]),
        );
        if !self.plan.landmarks.is_empty() {
            controller.set_landmarks(&landmark_slot::landmark_of_blob(&spec.blobs));
        }
        let sim = Sim::new(
            world,
            self.params.clone(),
            rng::derive(seed, &[stream::NOISE]),
        );
        Ok((sim, controller))
    }

    /// What the plan reads of the sensor frame beyond what every plan gets: odometry and
    /// bearings are read by landmark nodes only (no sensor device reads them).
    pub fn reads(&self) -> Reads {
        let landmarks = !self.plan.landmarks.is_empty();
        Reads {
            odometry: landmarks,
            bearings: landmarks,
        }
    }

    /// [`Prepared::start`] for a run whose product is the trial's results and the controller's
    /// outputs, not the frame: the simulator skips the sensor parts the plan does not read
    /// ([`Prepared::reads`]). The trial is bit for bit the one [`Prepared::start`] makes; only
    /// the unread parts of the frame and [`Sim::odometry`] differ.
    pub fn start_for_results(&self, seed: u64) -> Result<(Sim, PlanController), PlacementError> {
        let (mut sim, controller) = self.start(seed)?;
        sim.set_reads(self.reads());
        Ok((sim, controller))
    }

    /// Runs one trial to its stop rule or time cap. With a landmark node in the plan, the
    /// trial's NEAR/FAR meetings are recorded too (see [`Meetings`]).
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
        for NodeEvent::Meeting(m) in controller.events() {
            // NOTE: two robots in range usually hear each other both ways: one meeting.
            let pair = (m.far, m.near, m.kind);
            if self.current.contains(&pair) {
                continue;
            }
            self.current.push(pair);
            if self.previous.binary_search(&pair).is_ok() {
                continue;
            }
            let distance = |r: u32| match target {
                Some(c) => (sim.pose(r as usize).pos - c).length() as f64,
                None => f64::NAN,
            };
            self.found.push(MeetingResult {
                tick,
                kind: m.kind,
                far_robot: m.far,
                near_robot: m.near,
                hop: m.hop,
                far_distance: distance(m.far),
                near_distance: distance(m.near),
            });
        }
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
