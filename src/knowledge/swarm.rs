//! Per-robot knowledge for a whole swarm: beliefs, learning and exchange in flat buffers.
//!
//! One [`SwarmKnowledge`] serves one knowledge concept of one trial. The plan evaluator calls
//! [`SwarmKnowledge::step`] once per robot per tick, in robot order; nothing allocates after
//! [`SwarmKnowledge::new`].
//!
//! Order of events inside one robot's step (all from this tick's inputs):
//!
//! 1. **Gateway** (rising edge of `on_gateway`): ends labelling (section 6), then the node's
//!    [`GatewayRule`] ([`KnowledgeConfig::gateway`]): `End`, the belief becomes uniform ("equal
//!    and low", thesis 6.1.1) and the robot holds no estimate until evidence separates the
//!    states (always for a learning model); `Lower`, the belief becomes uniform and the
//!    estimate stays by the tie rule of step 5 (the default with `exchange estimate`); `Keep`,
//!    nothing.
//! 2. **Finding the target** (the first tick ever that `on_target` holds, learning models
//!    with `learn` only): the robot labels its room Target, its belief becomes certain of the
//!    target state, and every object *in view right now* is labelled.
//! 3. **Inbox**: learned-object messages are merged (union); estimate messages are adopted
//!    when the best one beats the robot's own confidence.
//! 4. **Recognitions**: every object that *came into view* this tick (see below) is labelled
//!    when labelling, then filtered: `P(x) ∝ B(x, o) Σ_x' A(x', x) P(x')`, one update per
//!    object, in the order the camera reports them.
//! 5. **Outputs**: estimate by the tie rule of [`crate::knowledge::hmm::estimate`] (a robot
//!    without an estimate whose belief is uniform keeps none); the message to broadcast.
//!
//! NOTE: a learning robot *knows* (its learning time) from the first object it holds in its
//! target-room list, learned by itself while labelling or received, not from the moment it
//! finds the target: thesis 5.2.2.1, "the first robot finding the target may escape from the
//! Target Room before recognizing an object". While labelling it runs detailed search
//! (`in_target`) even before it knows, as thesis 5.1.1.2 has it carry on searching for objects.
//!
//! NOTE: the gateway reset applies where the thesis detects leaving a room: the learner's
//! "recognizing gateways for timely stop labelling ... when it exits the Target Room" (5.1.1.1)
//! and the estimate exchange, whose fix is "the same as how the robot knows exiting the Target
//! Room in the Chapter 5" (6.1.1). Prior knowledge without exchange (chapter 4) never resets:
//! there only objects change the estimate. A learner's belief *ends* (`End`): without that the
//! two-state learner could never leave its Target belief: with `B = 0.1` in both states for
//! every unlearned object and the symmetric `A`, an unlearned sighting moves `P(Target)` toward
//! 0.5 but never below it, and a uniform belief keeps the last estimate. The sharer's default
//! is `Lower`: 6.1.1 sets only "the confidence of being in each room ... to an equal and low
//! value", so that a robot that left a room does not "compete with the robot holding the
//! correct estimation"; which room it then estimates follows the text's tie rule (4.2.1: "outputs
//! its last estimated state"). `docs/fidelity.md` section 4 weighs the readings.
//!
//! NOTE: "recognised" means *came into view*: a blob class counts once on the tick it
//! appears in the sightings after being absent the previous tick. The camera reports blob
//! classes (colours), and two cylinders of the same class in view together count once;
//! a class that leaves the view and comes back is recognised again. Filtering every tick an
//! object stays in view would make the belief depend on how long a robot dwells near it,
//! which the study's one-update-per-recognition model does not intend.

use crate::knowledge::hmm::{Hmm, estimate};
use crate::knowledge::message::{self, MAX_LEARNED_OBJECTS, Message};
use crate::knowledge::runtime::{KnowledgeBinding, Sent, SwarmRuntime};
use crate::math::Real;
use crate::nodes::hmm::KnowledgeSlot;
use crate::nodes::slot::{NodeId, Vals, column as node_column};
use crate::nodes::{Exchange, GatewayRule, KnowledgeOutput};
use crate::rng::Rng;
use crate::sim::frame::{Payload, Received, SensorFrame, Sighting};

/// How a knowledge concept behaves, from the graph's `hmm(MODE)` node.
///
/// `learn` and `exchange: Learned` need a learning model (`KnowledgeSpec::learning`); with a
/// prior-knowledge model they are ignored (no labelling, learned-object messages neither
/// sent nor read). `exchange: Estimate` works with either model; with a learning model only
/// robots that know broadcast their estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KnowledgeConfig {
    /// Section 6 labelling after finding the target (needs a learning model).
    pub learn: bool,
    pub exchange: Exchange,
    /// What a gateway does to the belief (`hmm(gateway = ...)`). `None` is the model's
    /// default: `End` for a learning model, `Lower` for a prior model with
    /// `exchange: Estimate`, else `Keep`. A learning model always takes `End`, whatever is
    /// written (the checker refuses any other rule for a learning node).
    pub gateway: Option<GatewayRule>,
}

impl KnowledgeConfig {
    /// The rule this configuration applies with a model that learns (`learning`) or not.
    pub fn gateway_rule(&self, learning: bool) -> GatewayRule {
        match (learning, self.gateway) {
            (true, _) => GatewayRule::End,
            (false, Some(rule)) => rule,
            (false, None) if self.exchange == Exchange::Estimate => GatewayRule::Lower,
            (false, None) => GatewayRule::Keep,
        }
    }
}

/// One robot's inputs for one tick.
#[derive(Clone, Copy, Debug)]
pub struct KnowledgeInputs<'a> {
    pub sightings: &'a [Sighting],
    pub inbox: &'a [Received],
    pub on_target: bool,
    pub on_gateway: bool,
}

/// One robot's outputs for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnowledgeOutputs {
    /// The robot knows and its estimated state is the target state.
    pub in_target: bool,
    /// Belief in the estimated state (0 without a model).
    pub confidence: f32,
    /// Index of the estimated state (`u16::MAX` without a model).
    pub state: u16,
    /// The robot holds knowledge: always for prior knowledge, from finding the target or
    /// receiving learned objects for a learning model, never without a model.
    pub knows: bool,
    /// Message to send this tick.
    pub broadcast: Option<Payload>,
}

impl KnowledgeOutputs {
    /// The outputs of a robot without any model.
    pub const NONE: KnowledgeOutputs = KnowledgeOutputs {
        in_target: false,
        confidence: 0.0,
        state: u16::MAX,
        knows: false,
        broadcast: None,
    };
}

/// All robots' knowledge state.
#[derive(Clone, Debug)]
pub struct SwarmKnowledge {
    config: KnowledgeConfig,
    /// [`KnowledgeConfig::gateway_rule`] for this model.
    gateway: GatewayRule,
    hmm: Option<Hmm>,
    /// `obs_of_blob[blob.0]`: emission column of a blob class, `None` for blobs the knowledge
    /// does not mention (ignored).
    obs_of_blob: Vec<Option<u16>>,
    robots: usize,
    states: usize,
    /// `belief[r * states + x]`.
    belief: Vec<f64>,
    /// Each robot's estimated state, [`NO_ESTIMATE`] while it holds none.
    estimate: Vec<u16>,
    blob_words: usize,
    /// `seen[r * blob_words ..]`: bitset of blob classes in view on the robot's last step.
    seen: Vec<u64>,
    /// Scratch: blob classes in view this step.
    seen_now: Vec<u64>,
    scratch: Vec<f64>,
    obs_words: usize,
    /// `learned[r * obs_words ..]`: bitset of columns with `B(Target, o) = learned`.
    learned: Vec<u64>,
    knows: Vec<bool>,
    labelling: Vec<bool>,
    found: Vec<bool>,
    was_on_gateway: Vec<bool>,
    /// `outgoing[r]`: the learned-objects message of robot `r`'s current list, encoded when
    /// the list last grew (`None`: not encoded since). Lists only grow, so a robot that
    /// relays every tick encodes once per new object, not once per tick.
    outgoing: Vec<Option<Payload>>,
    /// `settled[r]`: the last [`SwarmKnowledge::step_into`] of robot `r` wrote the outputs
    /// of its current state (cleared by [`SwarmKnowledge::set_belief`] and
    /// [`SwarmKnowledge::step`], whose callers hold no such slot).
    settled: Vec<bool>,
}

/// The estimate of a robot that holds none: at the start with a uniform initial belief, and
/// after a gateway reset until evidence separates the states.
const NO_ESTIMATE: u16 = u16::MAX;

fn bit(words: &[u64], i: usize) -> bool {
    words[i / 64] & (1 << (i % 64)) != 0
}

fn set_bit(words: &mut [u64], i: usize) {
    words[i / 64] |= 1 << (i % 64);
}

impl SwarmKnowledge {
    /// Knowledge for `robots` robots. `hmm: None` (or a model with no states) gives robots
    /// without knowledge. Every robot starts at the model's initial belief, its estimate the
    /// first state of highest initial belief.
    pub fn new(
        config: KnowledgeConfig,
        hmm: Option<Hmm>,
        obs_of_blob: Vec<Option<u16>>,
        robots: usize,
    ) -> Self {
        let hmm = hmm.filter(|h| h.states() > 0);
        let states = hmm.as_ref().map_or(0, Hmm::states);
        let observations = hmm.as_ref().map_or(0, Hmm::observations);
        let mut belief = Vec::with_capacity(robots * states);
        let mut first = NO_ESTIMATE;
        if let Some(h) = &hmm {
            let init = h.initial();
            // A uniform initial belief (a learner's, or a table without `initial`) names no
            // state, so the robot starts without an estimate.
            if init.iter().any(|&b| b != init[0]) {
                first = 0;
                for (i, &b) in init.iter().enumerate() {
                    if b > init[first as usize] {
                        first = i as u16;
                    }
                }
            }
            for _ in 0..robots {
                belief.extend_from_slice(init);
            }
        }
        let blob_words = obs_of_blob.len().div_ceil(64);
        let obs_words = observations.div_ceil(64);
        let prior = hmm.as_ref().is_some_and(|h| h.learning().is_none());
        let gateway = config.gateway_rule(hmm.as_ref().is_some_and(|h| h.learning().is_some()));
        SwarmKnowledge {
            config,
            gateway,
            hmm,
            obs_of_blob,
            robots,
            states,
            belief,
            estimate: vec![first; robots],
            blob_words,
            seen: vec![0; robots * blob_words],
            seen_now: vec![0; blob_words],
            scratch: vec![0.0; states],
            obs_words,
            learned: vec![0; robots * obs_words],
            knows: vec![prior; robots],
            labelling: vec![false; robots],
            found: vec![false; robots],
            was_on_gateway: vec![false; robots],
            outgoing: vec![None; robots],
            settled: vec![false; robots],
        }
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.robots
    }
    /// What a gateway does to this node's belief.
    pub fn gateway(&self) -> GatewayRule {
        self.gateway
    }
    /// The model, if any.
    pub fn hmm(&self) -> Option<&Hmm> {
        self.hmm.as_ref()
    }
    /// Robot `robot`'s belief over states (empty without a model or for an unknown robot).
    pub fn belief(&self, robot: usize) -> &[f64] {
        if robot < self.robots {
            &self.belief[robot * self.states..(robot + 1) * self.states]
        } else {
            &[]
        }
    }
    /// Robot `robot`'s emission entry `B(state, observation)` (0 when out of range).
    pub fn emission(&self, robot: usize, state: usize, observation: usize) -> f64 {
        match &self.hmm {
            Some(h)
                if robot < self.robots && state < self.states && observation < h.observations() =>
            {
                match h.learning() {
                    Some(l) if state == h.target() && bit(self.learned_of(robot), observation) => {
                        l.learned
                    }
                    _ => h.emission(state, observation),
                }
            }
            _ => 0.0,
        }
    }
    /// Whether robot `robot` is labelling (found the target and has not crossed a gateway).
    pub fn labelling(&self, robot: usize) -> bool {
        self.labelling.get(robot).copied().unwrap_or(false)
    }
    /// The observation columns robot `robot` has learned, ascending.
    pub fn learned(&self, robot: usize) -> impl Iterator<Item = usize> + '_ {
        let observations = if robot < self.robots {
            self.hmm.as_ref().map_or(0, Hmm::observations)
        } else {
            0
        };
        (0..observations).filter(move |&o| bit(self.learned_of(robot), o))
    }

    fn learned_of(&self, robot: usize) -> &[u64] {
        &self.learned[robot * self.obs_words..(robot + 1) * self.obs_words]
    }

    /// Overwrites robot `robot`'s belief (normalised; uniform if `belief` sums to 0 or is not
    /// finite; ignored when the length does not match). For experiments that start robots
    /// elsewhere than the model's initial state, and for tests.
    pub fn set_belief(&mut self, robot: usize, belief: &[f64]) {
        if robot < self.robots && belief.len() == self.states {
            let b = &mut self.belief[robot * self.states..(robot + 1) * self.states];
            for (d, &s) in b.iter_mut().zip(belief) {
                *d = if s.is_finite() && s > 0.0 { s } else { 0.0 };
            }
            crate::knowledge::hmm::normalise_or_uniform(b);
            self.settled[robot] = false;
        }
    }

    /// Steps robot `robot` by one tick. An unknown robot index gives [`KnowledgeOutputs::NONE`].
    pub fn step(
        &mut self,
        robot: usize,
        input: &KnowledgeInputs,
        rng: &mut Rng,
    ) -> KnowledgeOutputs {
        let mut out = KnowledgeOutputs::NONE;
        self.step_into(robot, input, rng, &mut out);
        // `out` does not outlive this call, so the next step computes the outputs again.
        if let Some(s) = self.settled.get_mut(robot) {
            *s = false;
        }
        out
    }

    /// [`SwarmKnowledge::step`], writing the outputs into `out` (the plan evaluator's slot).
    ///
    /// `out` must be the robot's own slot: what the previous `step_into` of this robot wrote
    /// into it (anything before the robot's first step). A step that changes nothing the
    /// outputs are computed from leaves it as it is.
    ///
    /// NOTE: most robot-ticks change nothing (no new object in view, an inbox with nothing
    /// new, no gateway): the outputs are then those of the last step. Step 5 on an unchanged
    /// state is a fixed point: the estimate it stored is among the maxima of the same belief
    /// (or the robot holds none and the belief is still uniform), so [`estimate`] keeps it
    /// and draws nothing; the learned-objects message is the one it encoded. So the step
    /// skips it then, with the same results and the same draws (in the learning swarm's first
    /// 1000 s seven calls in ten take that return, which halves the step's average cost).
    pub fn step_into(
        &mut self,
        robot: usize,
        input: &KnowledgeInputs,
        rng: &mut Rng,
        out: &mut KnowledgeOutputs,
    ) {
        let heard = !input.sightings.is_empty() || !input.inbox.is_empty();
        let (on_target, on_gateway) = (input.on_target, input.on_gateway);
        self.step_with(robot, heard, (on_target, on_gateway), || *input, rng, out);
    }

    /// [`SwarmKnowledge::step_into`] with the inputs built only when the tick is not quiet:
    /// `heard` says whether anything is in view or in the inbox, `flags` are the inputs'
    /// `(on_target, on_gateway)`, and `input` builds the rest.
    ///
    /// NOTE: the plan evaluator steps every robot so: a quiet tick (seven calls in ten on
    /// the learning swarm's first 1000 s, see `step_into`) then skips building the inputs
    /// and the call that takes them.
    #[inline(always)]
    pub fn step_with<'a>(
        &mut self,
        robot: usize,
        heard: bool,
        (on_target, on_gateway): (bool, bool),
        input: impl FnOnce() -> KnowledgeInputs<'a>,
        rng: &mut Rng,
        out: &mut KnowledgeOutputs,
    ) {
        if robot >= self.robots {
            *out = KnowledgeOutputs::NONE;
        } else if !self.step_quiet(robot, heard, on_target, on_gateway) {
            self.step_eventful(robot, &input(), rng, out);
        }
    }

    /// The common tick of [`SwarmKnowledge::step_into`], decided before anything else is
    /// read: nothing in view or received (`heard` false), no gateway edge, not standing on
    /// a target not yet found (which would not be an event when the node does not learn:
    /// that case takes the long way). Only the bookkeeping of the view and the gateway moves
    /// on, and the outputs stay as they are. Returns whether the tick was quiet; if not,
    /// nothing was changed and the tick is [`SwarmKnowledge::step_eventful`]'s.
    #[inline(always)]
    fn step_quiet(&mut self, robot: usize, heard: bool, on_target: bool, on_gateway: bool) -> bool {
        let quiet = !heard
            && robot < self.robots
            && self.settled[robot]
            && (!on_gateway || self.was_on_gateway[robot])
            && (!on_target || self.found[robot]);
        if quiet {
            self.was_on_gateway[robot] = on_gateway;
            let w = self.blob_words;
            if let Some(seen) = self.seen.get_mut(robot * w..(robot + 1) * w) {
                copy_words(seen, None);
            }
        }
        quiet
    }

    /// [`SwarmKnowledge::step_into`] of a tick that [`SwarmKnowledge::step_quiet`] found
    /// not quiet (`robot` is in range).
    fn step_eventful(
        &mut self,
        robot: usize,
        input: &KnowledgeInputs,
        rng: &mut Rng,
        out: &mut KnowledgeOutputs,
    ) {
        // Track what is in view even without a model, so the bookkeeping is uniform.
        copy_words(&mut self.seen_now, None);
        for s in input.sightings {
            let b = s.blob.0 as usize;
            if b < self.obs_of_blob.len() {
                set_bit(&mut self.seen_now, b);
            }
        }
        let gateway_edge = input.on_gateway && !self.was_on_gateway[robot];
        self.was_on_gateway[robot] = input.on_gateway;
        let Some(hmm) = &self.hmm else {
            self.remember_seen(robot);
            *out = KnowledgeOutputs::NONE;
            // Without a model the outputs are always NONE and a quiet tick's bookkeeping is
            // this one's (an empty view remembered, the gateway flag moved on): later quiet
            // ticks may take the short way.
            self.settled[robot] = true;
            return;
        };
        let n = self.states;
        let ow = self.obs_words;
        let learning = hmm.learning().map(|l| (l.initial, l.learned));
        let target = hmm.target();
        let learns = self.config.learn && learning.is_some();
        let shares_learned = self.config.exchange == Exchange::Learned && learning.is_some();
        let belief = &mut self.belief[robot * n..(robot + 1) * n];
        let learned = &mut self.learned[robot * ow..(robot + 1) * ow];
        let seen = &mut self.seen[robot * self.blob_words..(robot + 1) * self.blob_words];

        // Whether anything the outputs are computed from changed (first step, `set_belief`).
        let mut changed = !self.settled[robot];

        // 1. Gateway.
        if gateway_edge {
            changed = true;
            self.labelling[robot] = false;
            match self.gateway {
                GatewayRule::End => {
                    belief.fill(1.0 / n as f64);
                    self.estimate[robot] = NO_ESTIMATE;
                }
                // Step 5's tie rule keeps the estimate: every state is among the maxima.
                GatewayRule::Lower => belief.fill(1.0 / n as f64),
                GatewayRule::Keep => {}
            }
        }

        // 2. Finding the target.
        if learns && input.on_target && !self.found[robot] {
            changed = true;
            self.found[robot] = true;
            self.labelling[robot] = true;
            // NOTE: standing on the target is certain evidence of being in the target room.
            belief.fill(0.0);
            belief[target] = 1.0;
            for s in input.sightings {
                if let Some(o) = column(&self.obs_of_blob, s, hmm.observations()) {
                    if !bit(learned, o) {
                        set_bit(learned, o);
                        self.outgoing[robot] = None;
                    }
                    self.knows[robot] = true;
                }
            }
        }

        // 3. Inbox.
        let mut best: Option<(u16, f32)> = None;
        for m in input.inbox {
            match message::decode(&m.payload) {
                Some(Message::Learned(set)) if shares_learned => {
                    // Word by word: the set's columns below `observations` are merged.
                    let words = set.words();
                    let observations = hmm.observations();
                    let mut any = false;
                    for (w, (&incoming, own)) in words.iter().zip(learned.iter_mut()).enumerate() {
                        let below = observations.saturating_sub(w * 64);
                        let mask = if below >= 64 {
                            u64::MAX
                        } else {
                            (1u64 << below) - 1
                        };
                        let incoming = incoming & mask;
                        any |= incoming != 0;
                        if incoming & !*own != 0 {
                            *own |= incoming;
                            self.outgoing[robot] = None;
                            changed = true;
                        }
                    }
                    if any && !self.knows[robot] {
                        self.knows[robot] = true;
                        changed = true;
                    }
                }
                // The first of equally confident messages wins (inbox order).
                Some(Message::Estimate { state, confidence })
                    if self.config.exchange == Exchange::Estimate
                        && (state as usize) < n
                        && best.is_none_or(|(_, c)| confidence > c) =>
                {
                    best = Some((state, confidence));
                }
                _ => {}
            }
        }
        if let Some((state, confidence)) = best {
            let own = belief.iter().copied().fold(0.0, f64::max);
            if f64::from(confidence) > own {
                adopt(belief, state as usize, f64::from(confidence));
                changed = true;
            }
        }

        // 4. Recognitions. `seen` is last tick's view; a class is marked in it once handled,
        // so a second cylinder of the same class this tick is not a second recognition.
        for s in input.sightings {
            let b = s.blob.0 as usize;
            if b >= self.obs_of_blob.len() || bit(seen, b) {
                continue;
            }
            set_bit(seen, b);
            let Some(o) = column(&self.obs_of_blob, s, hmm.observations()) else {
                continue;
            };
            changed = true;
            if self.labelling[robot] {
                if !bit(learned, o) {
                    set_bit(learned, o);
                    self.outgoing[robot] = None;
                }
                self.knows[robot] = true;
            }
            let learned_now: &[u64] = learned;
            hmm.update_with(belief, &mut self.scratch, |x| match learning {
                Some((_, value)) if x == target && bit(learned_now, o) => value.max(0.0),
                _ => hmm.emission(x, o),
            });
        }

        // 5. Outputs.
        if !changed {
            self.remember_seen(robot);
            return;
        }
        // NOTE: an estimate index is stored as `u16`; beyond that step 5 may not be a fixed
        // point, so such a model computes it every tick.
        self.settled[robot] = n < NO_ESTIMATE as usize;
        let previous = self.estimate[robot];
        let (state, confidence) =
            if previous == NO_ESTIMATE && belief.iter().all(|&b| b == belief[0]) {
                (NO_ESTIMATE as usize, belief[0])
            } else {
                estimate(belief, previous as usize, rng)
            };
        self.estimate[robot] = state as u16;
        let knows = self.knows[robot];
        let labelling = self.labelling[robot];
        let broadcast = match self.config.exchange {
            Exchange::Learned if shares_learned && knows && learned.iter().any(|&w| w != 0) => {
                match self.outgoing[robot] {
                    Some(payload) => Some(payload),
                    None => {
                        let observations = hmm.observations().min(MAX_LEARNED_OBJECTS);
                        let (payload, _dropped) =
                            message::encode_learned((0..observations).filter(|&o| bit(learned, o)));
                        self.outgoing[robot] = Some(payload);
                        Some(payload)
                    }
                }
            }
            Exchange::Estimate if knows && state != NO_ESTIMATE as usize => {
                Some(message::encode_estimate(state as u16, confidence as f32))
            }
            _ => None,
        };
        self.remember_seen(robot);
        *out = KnowledgeOutputs {
            in_target: (knows || labelling) && state == target,
            confidence: confidence as f32,
            state: state as u16,
            knows,
            broadcast,
        };
    }

    fn remember_seen(&mut self, robot: usize) {
        let w = self.blob_words;
        copy_words(
            &mut self.seen[robot * w..(robot + 1) * w],
            Some(&self.seen_now),
        );
    }
}

/// The `hmm` kind's runtime: one [`SwarmKnowledge`] per `knowledge x = hmm(...)` node.
impl SwarmRuntime for SwarmKnowledge {
    type Slot = KnowledgeSlot;
    type Outputs = KnowledgeOutputs;
    const NONE: KnowledgeOutputs = KnowledgeOutputs::NONE;

    fn bind(slot: &KnowledgeSlot, binding: &KnowledgeBinding, robots: usize) -> SwarmKnowledge {
        let config = KnowledgeConfig {
            learn: slot.learn,
            exchange: slot.exchange,
            gateway: slot.gateway,
        };
        SwarmKnowledge::new(
            config,
            binding.hmm.clone(),
            binding.obs_of_blob.clone(),
            robots,
        )
    }

    /// An unbound flag falls back to the raw sensor; without a `messages` input the inbox
    /// is empty.
    #[inline(always)]
    fn step<V: Vals + ?Sized>(
        &mut self,
        slot: &KnowledgeSlot,
        frame: &SensorFrame,
        r: usize,
        vals: &V,
        rng: &mut Rng,
        out: &mut KnowledgeOutputs,
    ) {
        let flag = |n: Option<NodeId>, raw: &[bool]| match n {
            Some(n) => vals.at(n) > 0.5,
            None => raw[r],
        };
        let inputs = KnowledgeInputs {
            sightings: frame.sightings(r),
            inbox: if slot.messages.is_some() {
                frame.inbox(r)
            } else {
                &[]
            },
            on_target: flag(slot.on_target, &frame.on_target),
            on_gateway: flag(slot.on_gateway, &frame.on_gateway),
        };
        // Written in place: returning the outputs by value costs a stalled copy.
        self.step_into(r, &inputs, rng, out);
    }

    /// [`SwarmRuntime::step`] for every robot, with the node's bindings resolved once: the
    /// same inputs, calls and outputs.
    #[inline(always)]
    fn step_column(
        &mut self,
        slot: &KnowledgeSlot,
        frame: &SensorFrame,
        values: &[Real],
        outs: &mut [KnowledgeOutputs],
        col: &mut [Real],
        rng: &mut Rng,
    ) {
        let robots = col.len();
        let node_col = |n: NodeId| node_column(values, n.0 as usize, robots);
        let (on_target, on_gateway) = (slot.on_target.map(node_col), slot.on_gateway.map(node_col));
        let flag = |col: Option<&[Real]>, raw: &[bool], r: usize| match col {
            Some(c) => c[r] > 0.5,
            None => raw[r],
        };
        let messages = slot.messages.is_some();
        for (r, (o, kv)) in col.iter_mut().zip(outs).enumerate() {
            let sightings = frame.sightings(r);
            let inbox = if messages { frame.inbox(r) } else { &[] };
            let on_target = flag(on_target, &frame.on_target, r);
            let on_gateway = flag(on_gateway, &frame.on_gateway, r);
            let heard = !sightings.is_empty() || !inbox.is_empty();
            let inputs = || KnowledgeInputs {
                sightings,
                inbox,
                on_target,
                on_gateway,
            };
            self.step_with(r, heard, (on_target, on_gateway), inputs, rng, kv);
            *o = kv.confidence;
        }
    }

    #[inline(always)]
    fn value(out: &KnowledgeOutputs) -> Real {
        out.confidence
    }

    #[inline(always)]
    fn output(out: &KnowledgeOutputs, output: u32) -> Real {
        knowledge_output(out, KnowledgeOutput::ALL[output as usize])
    }

    /// The output is matched once per column: `knowledge_output` in each arm, so each loop
    /// is its own small pass.
    #[inline(always)]
    fn output_column(outs: &[KnowledgeOutputs], output: u32, col: &mut [Real]) {
        macro_rules! each {
            ($o:path) => {
                for (o, k) in col.iter_mut().zip(outs) {
                    *o = knowledge_output(k, $o);
                }
            };
        }
        match KnowledgeOutput::ALL[output as usize] {
            KnowledgeOutput::InTarget => each!(KnowledgeOutput::InTarget),
            KnowledgeOutput::Confidence => each!(KnowledgeOutput::Confidence),
            KnowledgeOutput::State => each!(KnowledgeOutput::State),
            KnowledgeOutput::Knows => each!(KnowledgeOutput::Knows),
        }
    }

    #[inline(always)]
    fn sent(out: &KnowledgeOutputs) -> Sent {
        Sent {
            knows: out.knows,
            estimate: out.state,
            broadcast: out.broadcast,
        }
    }
}

/// The value of one output of a knowledge node.
#[inline(always)]
fn knowledge_output(k: &KnowledgeOutputs, output: KnowledgeOutput) -> Real {
    match output {
        KnowledgeOutput::InTarget => k.in_target as u8 as Real,
        KnowledgeOutput::Confidence => k.confidence,
        KnowledgeOutput::State => {
            if k.state == u16::MAX {
                0.0
            } else {
                k.state as Real
            }
        }
        KnowledgeOutput::Knows => k.knows as u8 as Real,
    }
}

/// Copies `src` into `dst` (same length), or zeroes `dst` when `src` is `None`.
///
/// NOTE: a world has few blob words (0 or 1 for the study's), and `copy_from_slice` or
/// `fill` on such short runtime-length slices become calls to `memcpy`/`memset` that cost
/// more than the rest of the step; short lengths are stored directly.
#[inline(always)]
fn copy_words(dst: &mut [u64], src: Option<&[u64]>) {
    let word = |i: usize| src.map_or(0, |s| s[i]);
    match dst {
        [] => {}
        [a] => *a = word(0),
        [a, b] => {
            *a = word(0);
            *b = word(1);
        }
        _ => match src {
            Some(s) => dst.copy_from_slice(s),
            None => dst.fill(0),
        },
    }
}

/// The emission column of a sighting, if the knowledge mentions its blob.
fn column(obs_of_blob: &[Option<u16>], s: &Sighting, observations: usize) -> Option<usize> {
    obs_of_blob
        .get(s.blob.0 as usize)
        .copied()
        .flatten()
        .map(usize::from)
        .filter(|&o| o < observations)
}

/// Section 7 adoption: `confidence` on `state`, the rest spread equally over the others.
fn adopt(belief: &mut [f64], state: usize, confidence: f64) {
    let n = belief.len();
    if n == 1 {
        belief[0] = 1.0;
        return;
    }
    let rest = (1.0 - confidence) / (n - 1) as f64;
    belief.fill(rest);
    belief[state] = confidence;
}
