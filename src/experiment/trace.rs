//! Recording a trial tick by tick for people: names instead of indices, the sensors, the
//! knowledge and the concept values of every robot, and the world as placed.
//!
//! The recorder drives the same [`Sim::step`] loop as [`Prepared::run`] and only reads the
//! simulator and the controller between steps, so a recorded trial is exactly the trial an
//! experiment runs with that seed (a test checks it). Untraced runs never come here: the cost
//! of tracing is paid by traced runs only. No IO: rows go to a caller's sink (the CSV writer,
//! the viewer's frame store), one tick at a time, in reused buffers.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::compile::PlanController;
use crate::compile::plan::NodeId;
use crate::experiment::trial::Prepared;
use crate::knowledge::SwarmKnowledge;
use crate::knowledge::landmarks::{self, Mark, SwarmLandmarks};
use crate::knowledge::message::{self, Message};
use crate::sim::frame::Payload;
use crate::sim::frame::{GROUND_COUNT, PROXIMITY_COUNT};
use crate::sim::world_spec::{PaintKind, PaintShape};
use crate::sim::{PlacementError, Sim, TrialOutcome, World};

/// Marker of trace side-car files; `replay` and `render` refuse files without it.
pub const FORMAT: &str = "fcmsim-trace";
/// Version of the trace layout (columns and side-car); bumped on any change.
/// 2: the `sent_message`, `heard_messages` and `knowledge` text columns, and the side-car's
/// `observations` and `landmarks`.
pub const FORMAT_VERSION: u32 = 2;
/// Index meaning "none" in the categorical fields of a [`Row`].
pub const NONE: u16 = u16::MAX;

/// One robot at one tick: its pose when sensing, what it sensed, what it commanded.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Row {
    pub tick: u64,
    pub robot: u32,
    /// Position, m, and heading, rad, when sensing (before this tick's motion).
    pub x: f32,
    pub y: f32,
    pub heading: f32,
    /// Commanded wheel speeds after clamping, m/s.
    pub left: f32,
    pub right: f32,
    /// Index into [`TraceMeta::behaviours`] of the behaviour driving the wheels, or [`NONE`].
    pub behaviour: u16,
    /// Index into [`TraceMeta::states`] of the first knowledge node's estimate, or [`NONE`].
    pub estimate: u16,
    /// Index into the scene's rooms of the room the robot is in, or [`NONE`] (on a border).
    pub room: u16,
    /// Whether the robot has found the target (this tick or before).
    pub found: bool,
    /// Whether the robot holds knowledge (learned, relayed or prior).
    pub knows: bool,
    /// Proximity readings ps0..ps7, 0..1.
    pub ir: [f32; PROXIMITY_COUNT],
    /// Ground readings (grey level), 0..1.
    pub ground: [f32; GROUND_COUNT],
    /// Objects the camera sees: bit `b` set for blob class `b` (classes 0..31).
    pub sees: u32,
    /// Whether the robot broadcast a message this tick.
    pub sent: bool,
    /// Messages received this tick.
    pub heard: u16,
}

/// What one robot sent, heard and holds at one tick, in words: the messages decoded with the
/// trial's names ([`Vocabulary`]). Empty strings when there is nothing to say.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Texts {
    /// The message it broadcast this tick (`estimate R3 (0.82)`, `learned O1 O4`,
    /// `near, hop 2; labels L1 near`).
    pub sent: String,
    /// The messages it received this tick, `robot 4: ...`, joined by ` | `.
    pub heard: String,
    /// What it holds: learned or relayed objects (`learned O1 O4`, `labelling`), landmark
    /// descriptions and labels (`near, hop 2; labels L1 near, L2 far; remembers L1 L2`).
    pub knowledge: String,
}

/// The names a [`Texts`] is written with: the knowledge table's states and observation
/// columns, and the world's landmark classes in landmark order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Vocabulary {
    pub states: Vec<String>,
    pub observations: Vec<String>,
    pub landmarks: Vec<String>,
}

impl Vocabulary {
    /// The names of `prepared`'s trial in `world`.
    pub fn of(prepared: &Prepared, world: &World) -> Vocabulary {
        let (states, observations) = prepared
            .knowledge
            .as_ref()
            .map(|k| (k.states.clone(), k.observations.clone()))
            .unwrap_or_default();
        Vocabulary {
            states,
            observations,
            landmarks: world
                .blobs
                .iter()
                .filter(|b| b.landmark)
                .map(|b| b.name.clone())
                .collect(),
        }
    }

    fn name<'a>(names: &'a [String], i: usize, fallback: &'a str) -> Cow<'a, str> {
        match names.get(i) {
            Some(s) => Cow::Borrowed(s),
            None => Cow::Owned(format!("{fallback}{i}")),
        }
    }

    /// Appends `payload` decoded: a knowledge message (learned objects, a room estimate), a
    /// landmark message, or its bytes in hex when neither decodes.
    pub fn describe(&self, payload: &Payload, out: &mut String) {
        if let Some(m) = message::decode(payload) {
            match m {
                Message::Learned(set) => {
                    out.push_str("learned");
                    if set.is_empty() {
                        out.push_str(" nothing");
                    }
                    for o in set.iter() {
                        let _ = write!(out, " {}", Self::name(&self.observations, o, "o"));
                    }
                }
                Message::Estimate { state, confidence } => {
                    let _ = write!(
                        out,
                        "estimate {} ({confidence:.2})",
                        Self::name(&self.states, state as usize, "s")
                    );
                }
            }
        } else if let Some(m) = landmarks::decode(payload) {
            self.describe_landmarks(m.mark, m.hop, m.on_target, |l| m.label(l), out);
        } else {
            out.push_str("bytes");
            for b in payload.bytes.iter().take(payload.len as usize) {
                let _ = write!(out, " {b:02x}");
            }
        }
    }

    /// `near, hop 2, on the target; labels L1 near, L2 far`.
    fn describe_landmarks(
        &self,
        mark: Mark,
        hop: u8,
        on_target: bool,
        label: impl Fn(usize) -> Mark,
        out: &mut String,
    ) {
        let _ = write!(out, "{}, hop {hop}", mark_name(mark));
        if on_target {
            out.push_str(", on the target");
        }
        let mut first = true;
        for l in 0..self.landmarks.len() {
            let m = label(l);
            if m != Mark::None {
                out.push_str(if first { "; labels " } else { ", " });
                first = false;
                let _ = write!(out, "{} {}", self.landmarks[l], mark_name(m));
            }
        }
    }
}

fn mark_name(m: Mark) -> &'static str {
    match m {
        Mark::None => "no description",
        Mark::Near => "near",
        Mark::Far => "far",
    }
}

/// A rectangle, m: `[x0, y0, x1, y1]`.
pub type Rect4 = [f32; 4];

/// A room of the placed world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneRoom {
    pub name: String,
    pub rect: Rect4,
}

/// A floor patch: a rectangle or a disk (`[cx, cy, r]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenePaint {
    /// `plain`, `gateway` or `target`.
    pub kind: String,
    pub rgb: [u8; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rect: Option<Rect4>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disk: Option<[f32; 3]>,
}

/// A cylinder: centre, radius, blob class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneCylinder {
    pub x: f32,
    pub y: f32,
    pub r: f32,
    pub blob: u16,
}

/// An object class with its colour.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneBlob {
    pub name: String,
    pub rgb: [u8; 3],
    pub landmark: bool,
}

/// The world of a trial as placed: what the viewer and `render` draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub name: String,
    pub width: f32,
    pub height: f32,
    pub rooms: Vec<SceneRoom>,
    /// Solid boxes inside (or bordering) the arena.
    pub walls: Vec<Rect4>,
    pub paint: Vec<ScenePaint>,
    pub cylinders: Vec<SceneCylinder>,
    pub blobs: Vec<SceneBlob>,
    /// The target disk `[cx, cy, r]`, if any.
    pub target: Option<[f32; 3]>,
    /// Start poses `[x, y, heading]`.
    pub starts: Vec<[f32; 3]>,
    pub robot_radius: f32,
}

impl Scene {
    /// The scene of a placed world (boundary boxes clipped to a thin frame).
    pub fn of(world: &World, robot_radius: f32) -> Scene {
        let (w, h) = (world.size.x, world.size.y);
        let walls = world
            .walls
            .iter()
            .filter_map(|b| {
                let (x0, y0) = (b.mins.x.max(-0.05), b.mins.y.max(-0.05));
                let (x1, y1) = (b.maxs.x.min(w + 0.05), b.maxs.y.min(h + 0.05));
                (x1 > x0 && y1 > y0).then_some([x0, y0, x1, y1])
            })
            .collect();
        let paint = world
            .paint
            .iter()
            .map(|p| {
                let kind = match p.kind {
                    PaintKind::Plain => "plain",
                    PaintKind::Gateway => "gateway",
                    PaintKind::Target => "target",
                };
                let (rect, disk) = match p.shape {
                    PaintShape::Rect(r) => (Some([r.min.x, r.min.y, r.max.x, r.max.y]), None),
                    PaintShape::Disk { center, radius } => {
                        (None, Some([center.x, center.y, radius]))
                    }
                };
                ScenePaint {
                    kind: kind.into(),
                    rgb: p.rgb,
                    rect,
                    disk,
                }
            })
            .collect();
        Scene {
            name: world.name.clone(),
            width: w,
            height: h,
            rooms: world
                .rooms
                .iter()
                .map(|r| SceneRoom {
                    name: r.name.clone(),
                    rect: [r.rect.min.x, r.rect.min.y, r.rect.max.x, r.rect.max.y],
                })
                .collect(),
            walls,
            paint,
            cylinders: world
                .cylinders
                .iter()
                .map(|c| SceneCylinder {
                    x: c.center.x,
                    y: c.center.y,
                    r: c.radius,
                    blob: c.blob.0,
                })
                .collect(),
            blobs: world
                .blobs
                .iter()
                .map(|b| SceneBlob {
                    name: b.name.clone(),
                    rgb: b.rgb,
                    landmark: b.landmark,
                })
                .collect(),
            target: world
                .target
                .as_ref()
                .map(|t| [t.center.x, t.center.y, t.radius]),
            starts: world
                .starts
                .iter()
                .map(|p| [p.pos.x, p.pos.y, p.heading])
                .collect(),
            robot_radius,
        }
    }
}

/// Everything a trace file's rows do not repeat: what ran, with which settings, in which
/// world. Stored as the side-car `TRACE.json` of a CSV trace and inside viewer pages.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceMeta {
    /// Always [`FORMAT`].
    pub format: String,
    pub format_version: u32,
    /// The fcmsim version that wrote the trace.
    pub fcmsim: String,
    /// The source files, as given.
    pub sources: Vec<String>,
    pub graph: String,
    pub world: String,
    pub layout: Option<String>,
    /// Knowledge table and how it is used (`prior`, `learned`, `randomised`), if any.
    pub knowledge: Option<String>,
    pub seed: u64,
    pub robots: u32,
    pub stop: String,
    pub max_ticks: u64,
    pub ticks_per_second: u32,
    /// Every simulator parameter, by name (see `fcmsim params`).
    pub params: BTreeMap<String, f64>,
    /// The `--set` overrides in force.
    pub overrides: BTreeMap<String, String>,
    /// Behaviour names (the graph's top-level selection labels), by index.
    pub behaviours: Vec<String>,
    /// The knowledge table's states (the estimate's and the belief's names), by index.
    pub states: Vec<String>,
    /// Concepts with a value column, in column order.
    pub concepts: Vec<String>,
    /// Whether the rows carry the belief per state.
    pub belief: bool,
    /// The knowledge table's observation columns (the names learned-object messages use).
    #[serde(default)]
    pub observations: Vec<String>,
    pub scene: Scene,
    /// Ticks simulated and whether the stop rule was met (filled in when the trial ends).
    pub ticks: u64,
    pub completed: bool,
}

/// Which optional values to record.
#[derive(Clone, Debug, Default)]
pub struct TraceOptions {
    /// Plan nodes whose values to record, in column order.
    pub concepts: Vec<NodeId>,
    /// Record the first knowledge node's belief per state.
    pub belief: bool,
}

impl TraceOptions {
    /// Every concept of `plan` and the belief: what the viewer shows.
    pub fn everything(prepared: &Prepared) -> TraceOptions {
        TraceOptions {
            concepts: (0..prepared.plan.len() as u32).map(NodeId).collect(),
            belief: prepared.knowledge.is_some(),
        }
    }

    /// The concepts named in `list` (comma-separated node names, or `all`).
    pub fn concepts_named(prepared: &Prepared, list: &str) -> Result<Vec<NodeId>, String> {
        if list.trim() == "all" {
            return Ok((0..prepared.plan.len() as u32).map(NodeId).collect());
        }
        let names = || prepared.plan.info.iter().map(|i| i.name.as_str());
        list.split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|name| {
                prepared.plan.find(name).ok_or_else(|| {
                    let help = crate::diag::suggest(name, names())
                        .map(|s| format!(" (did you mean `{s}`?)"))
                        .unwrap_or_else(|| {
                            let all: Vec<&str> = names().collect();
                            format!(" (its concepts: {})", all.join(", "))
                        });
                    format!(
                        "--trace-concepts: graph `{}` has no concept `{name}`{help}",
                        prepared.plan.name
                    )
                })
            })
            .collect()
    }
}

/// One tick of every robot, handed to a [`record`] sink. `concepts` and `belief` are
/// row-major: robot `r`'s values are `concepts[r * meta.concepts.len()..][..len]`; `texts`
/// has one entry per robot.
pub struct TickRows<'a> {
    pub rows: &'a [Row],
    pub concepts: &'a [f32],
    pub belief: &'a [f32],
    pub texts: &'a [Texts],
}

/// The side-car of a trial about to be recorded (outcome fields still empty).
#[allow(clippy::too_many_arguments)]
pub fn meta(
    prepared: &Prepared,
    world: &World,
    opts: &TraceOptions,
    sources: Vec<String>,
    graph: &str,
    world_name: &str,
    layout: Option<String>,
    knowledge: Option<String>,
    seed: u64,
    stop: String,
    overrides: BTreeMap<String, String>,
) -> TraceMeta {
    TraceMeta {
        format: FORMAT.into(),
        format_version: FORMAT_VERSION,
        fcmsim: env!("CARGO_PKG_VERSION").into(),
        sources,
        graph: graph.into(),
        world: world_name.into(),
        layout,
        knowledge,
        seed,
        robots: prepared.robots as u32,
        stop,
        max_ticks: prepared.max_ticks,
        ticks_per_second: prepared.params.ticks_per_second,
        params: crate::sim::params::all_params(&prepared.params)
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        overrides,
        behaviours: prepared.plan.behaviours.clone(),
        states: prepared
            .knowledge
            .as_ref()
            .map(|k| k.states.clone())
            .unwrap_or_default(),
        concepts: opts
            .concepts
            .iter()
            .map(|&n| prepared.plan.name(n).to_string())
            .collect(),
        belief: opts.belief && prepared.knowledge.is_some(),
        observations: prepared
            .knowledge
            .as_ref()
            .map(|k| k.observations.clone())
            .unwrap_or_default(),
        scene: Scene::of(world, prepared.params.robot_radius),
        ticks: 0,
        completed: false,
    }
}

/// What receives a recorded trial: the placed world first, then every tick.
pub trait TraceSink {
    fn begin(&mut self, world: &World);
    fn tick(&mut self, rows: &TickRows);
}

/// Builds the trial of `seed`, hands its placed world to `sink`, then runs it to its stop rule
/// or cap, giving every tick's rows to `sink`.
pub fn record(
    prepared: &Prepared,
    seed: u64,
    opts: &TraceOptions,
    sink: &mut dyn TraceSink,
) -> Result<TrialOutcome, PlacementError> {
    let (mut sim, mut controller) = prepared.start(seed)?;
    sink.begin(sim.world());
    let n = sim.robots();
    let nc = opts.concepts.len();
    let states = prepared.knowledge.as_ref().map_or(0, |k| k.states.len());
    let nb = if opts.belief { states } else { 0 };
    let mut rows = vec![Row::default(); n];
    let mut concepts = vec![0.0f32; n * nc];
    let mut belief = vec![0.0f32; n * nb];
    let mut texts = vec![Texts::default(); n];
    let words = Vocabulary::of(prepared, sim.world());
    let mut completed = false;
    while sim.tick() < prepared.max_ticks {
        let tick = sim.tick();
        for (r, row) in rows.iter_mut().enumerate() {
            let p = sim.pose(r);
            row.tick = tick;
            row.robot = r as u32;
            row.x = p.pos.x;
            row.y = p.pos.y;
            row.heading = p.heading;
            row.room = sim.world().room_at(p.pos).map_or(NONE, |id| id.0);
        }
        sim.step(&mut controller);
        fill(
            &sim,
            &controller,
            opts,
            nb,
            &mut rows,
            &mut concepts,
            &mut belief,
        );
        describe(&sim, &controller, &words, &mut texts);
        sink.tick(&TickRows {
            rows: &rows,
            concepts: &concepts,
            belief: &belief,
            texts: &texts,
        });
        if sim.stop_met(prepared.stop) {
            completed = true;
            break;
        }
    }
    Ok(sim.outcome(completed))
}

/// Writes what every robot sent, heard and holds after the step into `texts` (buffers
/// reused: no allocation once they have grown).
fn describe(sim: &Sim, controller: &PlanController, words: &Vocabulary, texts: &mut [Texts]) {
    let sensors = sim.sensors();
    let act = sim.actuators();
    let knowledge = controller.runtimes::<SwarmKnowledge>().first();
    let marks = controller.runtimes::<SwarmLandmarks>().first();
    for (r, t) in texts.iter_mut().enumerate() {
        t.sent.clear();
        t.heard.clear();
        t.knowledge.clear();
        if let Some(p) = &act.broadcast[r] {
            words.describe(p, &mut t.sent);
        }
        for (i, m) in sensors.inbox(r).iter().enumerate() {
            if i > 0 {
                t.heard.push_str(" | ");
            }
            let _ = write!(t.heard, "robot {}: ", m.sender.0);
            words.describe(&m.payload, &mut t.heard);
        }
        if let Some(k) = knowledge.filter(|k| k.hmm().is_some_and(|h| h.learning().is_some())) {
            t.knowledge.push_str("learned");
            let mut any = false;
            for o in k.learned(r) {
                any = true;
                let _ = write!(
                    t.knowledge,
                    " {}",
                    Vocabulary::name(&words.observations, o, "o")
                );
            }
            if !any {
                t.knowledge.push_str(" nothing");
            }
            if k.labelling(r) {
                t.knowledge.push_str(" (labelling)");
            }
        }
        if let Some(lm) = marks {
            if !t.knowledge.is_empty() {
                t.knowledge.push_str("; ");
            }
            let (mark, hop) = lm.description(r);
            words.describe_landmarks(mark, hop, false, |l| lm.label(r, l), &mut t.knowledge);
            let mut first = true;
            for (l, name) in words.landmarks.iter().enumerate() {
                if lm.remembered(r, l).is_some() {
                    t.knowledge
                        .push_str(if first { "; remembers " } else { " " });
                    first = false;
                    t.knowledge.push_str(name);
                }
            }
        }
    }
}

/// Fills what the step sensed and commanded into `rows` (poses are already there).
fn fill(
    sim: &Sim,
    controller: &PlanController,
    opts: &TraceOptions,
    nb: usize,
    rows: &mut [Row],
    concepts: &mut [f32],
    belief: &mut [f32],
) {
    let sensors = sim.sensors();
    let act = sim.actuators();
    let max = sim.params().max_wheel_speed;
    let clamp = |v: f32| {
        if v.is_finite() {
            v.clamp(-max, max)
        } else {
            0.0
        }
    };
    let state = controller.state();
    let knowledge = controller.runtimes::<SwarmKnowledge>().first();
    let nc = opts.concepts.len();
    for (r, row) in rows.iter_mut().enumerate() {
        row.left = clamp(act.left[r]);
        row.right = clamp(act.right[r]);
        row.behaviour = act.behaviour[r];
        row.estimate = act.estimate[r];
        row.found = sim.metrics()[r].search_tick.is_some();
        row.knows = act.knows[r];
        row.ir.copy_from_slice(sensors.proximity(r));
        row.ground.copy_from_slice(sensors.ground(r));
        row.sees = sensors
            .sightings(r)
            .iter()
            .filter(|s| s.blob.0 < 32)
            .fold(0, |m, s| m | 1 << s.blob.0);
        row.sent = act.broadcast[r].is_some();
        row.heard = sensors.inbox(r).len().min(u16::MAX as usize) as u16;
        for (k, &node) in opts.concepts.iter().enumerate() {
            concepts[r * nc + k] = state.value(r, node);
        }
        if let Some(kn) = knowledge {
            for (k, &b) in kn.belief(r).iter().take(nb).enumerate() {
                belief[r * nb + k] = b as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words() -> Vocabulary {
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
        Vocabulary {
            states: names(&["R1", "R2"]),
            observations: names(&["O1", "O2", "O3"]),
            landmarks: names(&["L1", "L2", "L3"]),
        }
    }

    fn said(p: &Payload) -> String {
        let mut s = String::new();
        words().describe(p, &mut s);
        s
    }

    #[test]
    fn every_message_kind_is_described_with_the_trials_names() {
        assert_eq!(said(&message::encode_learned([2, 0]).0), "learned O1 O3");
        assert_eq!(said(&message::encode_learned([]).0), "learned nothing");
        assert_eq!(
            said(&message::encode_estimate(1, 0.824)),
            "estimate R2 (0.82)"
        );
        // Indices beyond the names (a table of another world) still say something.
        assert_eq!(
            said(&message::encode_estimate(7, 1.0)),
            "estimate s7 (1.00)"
        );
        let labels = [Mark::Far, Mark::None, Mark::Near];
        assert_eq!(
            said(&landmarks::encode(Mark::Near, true, 3, &labels)),
            "near, hop 3, on the target; labels L1 far, L3 near"
        );
        let odd = Payload::from_slice(&[0x51, 0x07]).unwrap();
        assert_eq!(said(&odd), "bytes 51 07");
    }
}
