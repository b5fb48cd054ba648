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
use multiversion::multiversion;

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
    /// `seen[w * robots + r]`: word `w` of the bitset of blob classes in view on robot `r`'s
    /// last step, word-major so that the column step clears the quiet robots' views one word
    /// column at a time.
    seen: Vec<u64>,
    /// Scratch: blob classes in view this step.
    seen_now: Vec<u64>,
    /// Scratch: the robot's `seen` words, marked as step 4 handles them.
    seen_old: Vec<u64>,
    /// Bitset of the blob classes that have an emission column (what a sighting's
    /// `column` finds): a class outside it is never recognised.
    known: Vec<u64>,
    /// Scratch of the column step: `quiet[r]`, robot `r`'s tick is quiet.
    quiet: Vec<bool>,
    /// The model's columns among the two words of a learned-objects message (what step 3
    /// merges of each word).
    message_mask: [u64; 2],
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
        let mut known = vec![0; blob_words];
        for (b, o) in obs_of_blob.iter().enumerate() {
            if o.is_some_and(|o| usize::from(o) < observations) {
                set_bit(&mut known, b);
            }
        }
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
            seen: vec![0; robots * blob_words],
            seen_now: vec![0; blob_words],
            seen_old: vec![0; blob_words],
            known,
            quiet: vec![false; robots],
            message_mask: [0, 1].map(|w: usize| {
                let below = observations.saturating_sub(w * 64);
                if below >= 64 {
                    u64::MAX
                } else {
                    (1u64 << below) - 1
                }
            }),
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
            let input = input();
            if !self.step_unchanged(robot, &input) {
                self.step_eventful(robot, &input, rng, out);
            }
        }
    }

    /// [`SwarmKnowledge::step_with`] as it was before [`SwarmKnowledge::step_unchanged`]:
    /// every tick that is not quiet takes the long way. The unit tests compare the two.
    #[cfg(test)]
    fn step_with_reference<'a>(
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
            let robots = self.robots;
            for word in self.seen.chunks_exact_mut(robots) {
                word[robot] = 0;
            }
        }
        quiet
    }

    /// A tick that is not quiet but changes nothing the outputs are computed from, decided
    /// and taken without the long way: the robot's outputs are settled, there is no gateway
    /// edge, it is not finding the target, no class that came into view has an emission
    /// column (no recognition), and no message of the inbox adds a learned object, makes
    /// the robot know, or beats its confidence (step 3 of [`SwarmKnowledge::step_eventful`],
    /// read without changing anything). Then only the view and the gateway flag move on, as
    /// the long way's unchanged tick does; returns whether it was such a tick (if not,
    /// nothing was changed).
    ///
    /// NOTE: most ticks that are not quiet are these (in the learning swarm, robots that
    /// know relay every tick, and an object stays in view for many ticks), and the long way
    /// pays its set-up for nothing on each.
    #[inline(always)]
    fn step_unchanged(&mut self, robot: usize, input: &KnowledgeInputs) -> bool {
        let Some(hmm) = &self.hmm else {
            return false;
        };
        let learning = hmm.learning().is_some();
        if !self.settled[robot]
            || (input.on_gateway && !self.was_on_gateway[robot])
            || (self.config.learn && learning && input.on_target && !self.found[robot])
        {
            return false;
        }
        // The view, in registers: a world of more than 128 classes takes the long way.
        let robots = self.robots;
        let words = self.known.len();
        if words > 2 {
            return false;
        }
        let classes = self.obs_of_blob.len();
        let mut now = [0u64; 2];
        for s in input.sightings {
            let b = s.blob.0 as usize;
            if b < classes {
                // `b < 128`: its word is 0 or 1.
                now[(b / 64) & 1] |= 1 << (b % 64);
            }
        }
        // A class that came into view and has a column is a recognition.
        for (i, (&now, &known)) in now.iter().zip(&self.known).enumerate() {
            if now & !self.seen[i * robots + robot] & known != 0 {
                return false;
            }
        }
        // The inbox, as step 3 reads it.
        let shares_learned = self.config.exchange == Exchange::Learned && learning;
        let estimates = self.config.exchange == Exchange::Estimate;
        if shares_learned || estimates {
            let n = self.states;
            let ow = self.obs_words;
            let learned = &self.learned[robot * ow..(robot + 1) * ow];
            // The set's two words against the robot's list; a word the list does not have
            // has a mask of 0 (the model has no columns there).
            let own = [0, 1].map(|w| learned.get(w).copied().unwrap_or(0));
            let mask = self.message_mask;
            let mut any = false;
            let mut best: Option<(u16, f32)> = None;
            for m in input.inbox {
                match message::decode(&m.payload) {
                    Some(Message::Learned(set)) if shares_learned => {
                        let words = set.words();
                        let incoming = [words[0] & mask[0], words[1] & mask[1]];
                        any |= incoming != [0, 0];
                        if (incoming[0] & !own[0]) | (incoming[1] & !own[1]) != 0 {
                            return false;
                        }
                    }
                    Some(Message::Estimate { state, confidence })
                        if estimates
                            && (state as usize) < n
                            && best.is_none_or(|(_, c)| confidence > c) =>
                    {
                        best = Some((state, confidence));
                    }
                    _ => {}
                }
            }
            if any && !self.knows[robot] {
                return false;
            }
            if let Some((_, confidence)) = best {
                let belief = &self.belief[robot * n..(robot + 1) * n];
                let own = belief.iter().copied().fold(0.0, f64::max);
                if f64::from(confidence) > own {
                    return false;
                }
            }
        }
        self.was_on_gateway[robot] = input.on_gateway;
        for (i, &now) in now[..words].iter().enumerate() {
            self.seen[i * robots + robot] = now;
        }
        true
    }

    /// Phase 1 of the column step ([`SwarmRuntime::step_column`]): decides every robot's
    /// quiet tick as [`SwarmKnowledge::step_quiet`] does, robot by robot, into `quiet`, and
    /// does the quiet robots' bookkeeping (the gateway flag, then their views cleared one
    /// word column at a time). `cam` and `inbox` are the frame's stream offsets (at least
    /// `robots + 1` each; the camera's again when the node reads no messages); `on_target`
    /// and `on_gateway` hold robot `r`'s flags.
    #[inline(always)]
    fn mark_quiet<T: Flag, G: Flag>(
        &mut self,
        (cam, inbox): (&[u32], &[u32]),
        on_target: &[T],
        on_gateway: &[G],
    ) {
        let robots = self.robots;
        quiet_pass(
            (&cam[..robots], &cam[1..=robots]),
            (&inbox[..robots], &inbox[1..=robots]),
            (&on_target[..robots], &on_gateway[..robots]),
            (&self.settled[..robots], &self.found[..robots]),
            &mut self.was_on_gateway[..robots],
            &mut self.quiet[..robots],
        );
        clear_quiet_views(&self.quiet[..robots], &mut self.seen);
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
        let robots = self.robots;
        for (i, s) in self.seen_old.iter_mut().enumerate() {
            *s = self.seen[i * robots + robot];
        }
        let seen = &mut self.seen_old[..];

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

    /// The column step robot by robot: every robot's [`SwarmKnowledge::step_with`] in
    /// turn (with `REFERENCE`, the tests' `step_with_reference`), reading the node-major
    /// `values`.
    fn step_robots<const REFERENCE: bool>(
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
            let flags = (on_target, on_gateway);
            #[cfg(test)]
            if REFERENCE {
                self.step_with_reference(r, heard, flags, inputs, rng, kv);
                *o = kv.confidence;
                continue;
            }
            self.step_with(r, heard, flags, inputs, rng, kv);
            *o = kv.confidence;
        }
    }

    #[inline(always)]
    fn remember_seen(&mut self, robot: usize) {
        let robots = self.robots;
        for (i, &s) in self.seen_now.iter().enumerate() {
            self.seen[i * robots + robot] = s;
        }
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
    /// same inputs, steps and outputs, in two passes. The first decides which robots' ticks
    /// are quiet and does their bookkeeping (`mark_quiet`: no call per robot, the flags'
    /// sources matched once); the second steps the others in robot order, so the draws are
    /// those of stepping every robot in turn. Then the node's column.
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
        if robots == 0 || robots != self.robots || outs.len() != robots {
            // Not a column of this swarm: robot by robot.
            self.step_robots::<false>(slot, frame, values, outs, col, rng);
            return;
        }
        let node_col = |n: NodeId| node_column(values, n.0 as usize, robots);
        let (on_target, on_gateway) = (slot.on_target.map(node_col), slot.on_gateway.map(node_col));
        let messages = slot.messages.is_some();
        let cam = &frame.camera.offsets[..];
        let offsets = (
            cam,
            if messages {
                &frame.messages.offsets[..]
            } else {
                cam
            },
        );
        let (raw_t, raw_g) = (&frame.on_target[..], &frame.on_gateway[..]);
        match (on_target, on_gateway) {
            (Some(t), Some(g)) => self.mark_quiet(offsets, t, g),
            (Some(t), None) => self.mark_quiet(offsets, t, raw_g),
            (None, Some(g)) => self.mark_quiet(offsets, raw_t, g),
            (None, None) => self.mark_quiet(offsets, raw_t, raw_g),
        }
        let flag = |col: Option<&[Real]>, raw: &[bool], r: usize| match col {
            Some(c) => c[r] > 0.5,
            None => raw[r],
        };
        for (r, kv) in outs.iter_mut().enumerate() {
            if self.quiet[r] {
                continue;
            }
            let inputs = KnowledgeInputs {
                sightings: frame.sightings(r),
                inbox: if messages { frame.inbox(r) } else { &[] },
                on_target: flag(on_target, &frame.on_target, r),
                on_gateway: flag(on_gateway, &frame.on_gateway, r),
            };
            if !self.step_unchanged(r, &inputs) {
                self.step_eventful(r, &inputs, rng, kv);
            }
        }
        for (o, kv) in col.iter_mut().zip(outs.iter()) {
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

/// A flag input of the column step: a bound concept's value (`> 0.5`) or the frame's raw
/// sensor.
trait Flag: Copy {
    fn on(self) -> bool;
}

impl Flag for Real {
    #[inline(always)]
    fn on(self) -> bool {
        self > 0.5
    }
}

impl Flag for bool {
    #[inline(always)]
    fn on(self) -> bool {
        self
    }
}

/// [`SwarmKnowledge::mark_quiet`]'s loop over the robots, every slice `robots` long: robot
/// `r` is quiet when its camera and inbox runs are empty, its outputs settled, it is not on
/// a gateway it was not on, and not on a target it has not found; a quiet robot's gateway
/// flag moves on. A function of its own, so that the compiler knows the slices it writes
/// overlap none it reads (inlined, the vectorised loop checked that at run time). With an
/// AVX2 copy, dispatched at run time (integer operations and comparisons only, so both copies
/// give the same bits; a unit test compares them): eight robots a step instead of four.
#[multiversion(targets("x86_64+avx2"))]
fn quiet_pass<T: Flag, G: Flag>(
    cams: (&[u32], &[u32]),
    inboxes: (&[u32], &[u32]),
    flags: (&[T], &[G]),
    state: (&[bool], &[bool]),
    was: &mut [bool],
    quiet: &mut [bool],
) {
    quiet_pass_body(cams, inboxes, flags, state, was, quiet);
}

/// [`quiet_pass`]'s loop, inlined into each of its copies.
#[inline(always)]
fn quiet_pass_body<T: Flag, G: Flag>(
    (cam0, cam1): (&[u32], &[u32]),
    (in0, in1): (&[u32], &[u32]),
    (on_target, on_gateway): (&[T], &[G]),
    (settled, found): (&[bool], &[bool]),
    was: &mut [bool],
    quiet: &mut [bool],
) {
    let robots = quiet.len();
    let (cam0, cam1, in0, in1) = (
        &cam0[..robots],
        &cam1[..robots],
        &in0[..robots],
        &in1[..robots],
    );
    let (on_target, on_gateway) = (&on_target[..robots], &on_gateway[..robots]);
    let (settled, found, was) = (&settled[..robots], &found[..robots], &mut was[..robots]);
    for r in 0..robots {
        let heard = (cam0[r] != cam1[r]) | (in0[r] != in1[r]);
        let (t, g) = (on_target[r].on(), on_gateway[r].on());
        let q = !heard & settled[r] & (!g | was[r]) & (!t | found[r]);
        was[r] = if q { g } else { was[r] };
        quiet[r] = q;
    }
}

/// Clears the quiet robots' views: `seen` is word-major, `quiet.len()` robots a word.
#[inline(never)]
fn clear_quiet_views(quiet: &[bool], seen: &mut [u64]) {
    for word in seen.chunks_exact_mut(quiet.len()) {
        for (s, &q) in word.iter_mut().zip(quiet) {
            if q {
                *s = 0;
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::knowledge::table::{Emission, KnowledgeSpec, Learning};
    use crate::nodes::slot::Strided;
    use crate::sim::frame::{Received, RobotId};
    use crate::sim::world_spec::BlobId;
    use nalgebra::DMatrix;
    use rand::RngExt;

    /// The study's four-room prior (as `compile::builder::four_rooms_prior`, which this
    /// layer may not import): object O`i` only in room R`i`, initial R1, target R3.
    fn four_rooms_prior() -> KnowledgeSpec {
        KnowledgeSpec {
            name: "prior".into(),
            states: ["R1", "R2", "R3", "R4"].map(String::from).to_vec(),
            observations: ["O1", "O2", "O3", "O4"].map(String::from).to_vec(),
            transition: DMatrix::from_row_slice(
                4,
                4,
                &[
                    0.70, 0.15, 0.01, 0.15, //
                    0.15, 0.70, 0.15, 0.01, //
                    0.01, 0.15, 0.70, 0.15, //
                    0.15, 0.01, 0.15, 0.70,
                ],
            ),
            emission: Emission::Table(DMatrix::from_fn(
                4,
                4,
                |s, o| {
                    if s == o { 0.7 } else { 0.1 }
                },
            )),
            initial: vec![1.0, 0.0, 0.0, 0.0],
            target: 2,
            learning: None,
        }
    }

    fn learning_spec(objects: usize) -> KnowledgeSpec {
        KnowledgeSpec {
            name: "learned".into(),
            states: vec!["Target".into(), "NonTarget".into()],
            observations: (1..=objects).map(|i| format!("O{i}")).collect(),
            transition: DMatrix::from_row_slice(2, 2, &[0.7, 0.3, 0.3, 0.7]),
            emission: Emission::Table(DMatrix::zeros(2, 0)),
            initial: vec![0.0, 1.0],
            target: 0,
            learning: Some(Learning {
                initial: 0.1,
                learned: 0.7,
            }),
        }
    }

    /// One scenario: a model (or none), the node's configuration and bindings, and the
    /// world's blob classes (`obs_of_blob`).
    struct Case {
        spec: Option<KnowledgeSpec>,
        observations: usize,
        obs_of_blob: Vec<Option<u16>>,
        slot: KnowledgeSlot,
    }

    fn slot(learn: bool, exchange: Exchange, bound: (bool, bool), messages: bool) -> KnowledgeSlot {
        KnowledgeSlot {
            learn,
            exchange,
            gateway: None,
            sightings: NodeId(2),
            on_target: bound.0.then_some(NodeId(0)),
            on_gateway: bound.1.then_some(NodeId(1)),
            messages: messages.then_some(NodeId(3)),
            radio: None,
        }
    }

    fn cases() -> Vec<Case> {
        // Blobs 0..4 are the prior's objects, 4 has no column, 5 a column beyond the model's.
        let prior_blobs = vec![Some(0), Some(1), Some(2), Some(3), None, Some(9)];
        // 70 classes: two words of view, every third without a column.
        let wide: Vec<Option<u16>> = (0..70u16).map(|b| (b % 3 != 2).then_some(b % 12)).collect();
        vec![
            Case {
                spec: Some(four_rooms_prior()),
                observations: 4,
                obs_of_blob: prior_blobs.clone(),
                slot: slot(false, Exchange::None, (false, false), false),
            },
            Case {
                spec: Some(learning_spec(8)),
                observations: 8,
                obs_of_blob: (0..10).map(|b| (b < 9).then_some(b)).collect(),
                slot: slot(true, Exchange::Learned, (true, true), true),
            },
            Case {
                spec: Some(four_rooms_prior()),
                observations: 4,
                obs_of_blob: prior_blobs.clone(),
                slot: slot(false, Exchange::Estimate, (true, false), true),
            },
            Case {
                spec: Some(learning_spec(12)),
                observations: 12,
                obs_of_blob: wide,
                slot: slot(true, Exchange::Estimate, (false, true), true),
            },
            Case {
                spec: Some(learning_spec(8)),
                observations: 8,
                obs_of_blob: (0..8).map(Some).collect(),
                slot: slot(false, Exchange::Learned, (false, false), true),
            },
            // 150 classes: three words, beyond the short way's view.
            Case {
                spec: Some(learning_spec(12)),
                observations: 12,
                obs_of_blob: (0..150u16).map(|b| Some(b % 13)).collect(),
                slot: slot(true, Exchange::Learned, (true, false), true),
            },
            Case {
                spec: None,
                observations: 0,
                obs_of_blob: prior_blobs,
                slot: slot(false, Exchange::None, (true, true), true),
            },
        ]
    }

    fn runtime(case: &Case, robots: usize) -> SwarmKnowledge {
        let hmm = case
            .spec
            .as_ref()
            .map(|s| Hmm::from_spec(s, case.observations, &mut crate::rng::derive(5, &[1])));
        let config = KnowledgeConfig {
            learn: case.slot.learn,
            exchange: case.slot.exchange,
            gateway: case.slot.gateway,
        };
        SwarmKnowledge::new(config, hmm, case.obs_of_blob.clone(), robots)
    }

    /// Everything a step changes, with the beliefs as bits.
    fn state(k: &SwarmKnowledge) -> String {
        let belief: Vec<u64> = k.belief.iter().map(|b| b.to_bits()).collect();
        format!(
            "{belief:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
            k.estimate,
            k.seen,
            k.learned,
            k.knows,
            k.labelling,
            k.found,
            k.was_on_gateway,
            k.outgoing,
            k.settled
        )
    }

    fn outputs(outs: &[KnowledgeOutputs]) -> String {
        let bits: Vec<_> = outs
            .iter()
            .map(|o| {
                (
                    o.in_target,
                    o.confidence.to_bits(),
                    o.state,
                    o.knows,
                    o.broadcast,
                )
            })
            .collect();
        format!("{bits:?}")
    }

    /// A random tick's frame and bound flag columns: views that mostly persist from tick to
    /// tick (`views`), sometimes an inbox of learned sets, estimates and malformed payloads,
    /// flags that mostly persist too.
    fn frame(
        case: &Case,
        robots: usize,
        g: &mut Rng,
        views: &mut [Vec<u16>],
        flags: &mut [(bool, bool)],
        values: &mut [Real],
    ) -> SensorFrame {
        let mut f = SensorFrame::new(robots);
        let classes = case.obs_of_blob.len() as u16;
        f.camera.items.clear();
        f.messages.items.clear();
        f.camera.offsets = vec![0];
        f.messages.offsets = vec![0];
        for r in 0..robots {
            if g.random_range(0.0..1.0) < 0.15 {
                let n = g.random_range(0..3usize);
                views[r] = (0..n).map(|_| g.random_range(0..classes)).collect();
            }
            for &b in &views[r] {
                f.camera.items.push(Sighting {
                    blob: BlobId(b),
                    bearing: 0.0,
                    distance: 0.3,
                });
            }
            f.camera.offsets.push(f.camera.items.len() as u32);
            if g.random_range(0.0..1.0) < 0.4 {
                for _ in 0..g.random_range(1..4usize) {
                    let payload = match g.random_range(0..6u32) {
                        0..3 => {
                            let k = g.random_range(0..3usize);
                            let objects = case.observations + 2;
                            let set: Vec<usize> =
                                (0..k).map(|_| g.random_range(0..objects)).collect();
                            message::encode_learned(set).0
                        }
                        3 | 4 => {
                            let states = case.spec.as_ref().map_or(1, |s| s.states.len());
                            message::encode_estimate(
                                g.random_range(0..states as u16 + 1),
                                g.random_range(0.0..1.2),
                            )
                        }
                        _ => {
                            let mut bytes = [0u8; 16];
                            g.fill(&mut bytes[..]);
                            Payload {
                                len: g.random_range(0..17u8),
                                bytes,
                            }
                        }
                    };
                    f.messages.items.push(Received {
                        sender: RobotId(0),
                        range: 0.2,
                        bearing: 0.0,
                        payload,
                    });
                }
            }
            f.messages.offsets.push(f.messages.items.len() as u32);
            let (t, w) = &mut flags[r];
            if g.random_range(0.0..1.0) < 0.03 {
                *t = !*t;
            }
            if g.random_range(0.0..1.0) < 0.08 {
                *w = !*w;
            }
            f.on_target[r] = *t;
            f.on_gateway[r] = *w;
            // The bound columns read other values than the raw flags.
            values[r] = if *t ^ (r % 5 == 0) { 1.0 } else { 0.0 };
            values[robots + r] = if *w ^ (r % 7 == 0) { 0.75 } else { 0.25 };
        }
        f
    }

    /// The quiet pass's dispatched copy (AVX2 on a machine that has it) and its loop as the
    /// baseline compiles it give the same bits, on every length up to 70 robots (vector
    /// bodies and remainders) with flags of both sources.
    #[test]
    fn the_quiet_pass_copies_agree_bit_for_bit() {
        let mut g = crate::rng::derive(4, &[2]);
        for robots in 0..70usize {
            let mut b = || {
                (0..robots)
                    .map(|_| g.random_range(0..4u32) == 0)
                    .collect::<Vec<_>>()
            };
            let (settled, found, was, raw) = (b(), b(), b(), b());
            let mut offsets = || {
                let mut o = vec![0u32];
                for _ in 0..robots {
                    let last = *o.last().unwrap();
                    o.push(last + u32::from(g.random_range(0..3u32) == 0));
                }
                o
            };
            let (cam, inbox) = (offsets(), offsets());
            let values: Vec<Real> = (0..robots).map(|_| g.random_range(0.0..1.0)).collect();
            let cams = (&cam[..robots], &cam[1..]);
            let inboxes = (&inbox[..robots], &inbox[1..]);
            let (mut was_a, mut was_b) = (was.clone(), was.clone());
            let (mut quiet_a, mut quiet_b) = (vec![false; robots], vec![true; robots]);
            let state = (&settled[..], &found[..]);
            quiet_pass(
                cams,
                inboxes,
                (&values[..], &raw[..]),
                state,
                &mut was_a,
                &mut quiet_a,
            );
            quiet_pass_body(
                cams,
                inboxes,
                (&values[..], &raw[..]),
                state,
                &mut was_b,
                &mut quiet_b,
            );
            assert_eq!((&was_a, &quiet_a), (&was_b, &quiet_b), "{robots} robots");
            // Robot by robot, as `step_quiet` decides.
            for r in 0..robots {
                let heard = cam[r] != cam[r + 1] || inbox[r] != inbox[r + 1];
                let (t, w) = (values[r] > 0.5, raw[r]);
                let q = !heard && settled[r] && (!w || was[r]) && (!t || found[r]);
                assert_eq!(quiet_a[r], q, "{robots} robots, robot {r}");
                assert_eq!(
                    was_a[r],
                    if q { w } else { was[r] },
                    "{robots} robots, robot {r}"
                );
            }
        }
    }

    /// The column step (two passes, the quiet robots' bookkeeping before the others' steps,
    /// ticks that change nothing taken short) and the per-robot step ([`SwarmRuntime::step`],
    /// which takes the same short way) against the step as it was, robot by robot with every
    /// tick that is not quiet the long way: the same outputs, column, state and draws, bit
    /// for bit, over random ticks of every kind of configuration.
    #[test]
    fn the_column_step_is_the_reference_step_bit_for_bit() {
        let robots = 13;
        for (c, case) in cases().iter().enumerate() {
            let mut column = runtime(case, robots);
            let mut reference = column.clone();
            let mut by_robot = column.clone();
            let mut rngs = [0, 1, 2].map(|_| crate::rng::derive(9, &[c as u64]));
            let mut outs = [0, 1, 2].map(|_| vec![KnowledgeOutputs::NONE; robots]);
            let mut cols = [0, 1, 2].map(|_| vec![0.0; robots]);
            let mut g = crate::rng::derive(77, &[c as u64]);
            let mut views = vec![Vec::new(); robots];
            let mut flags = vec![(false, false); robots];
            let mut values = vec![0.0; 4 * robots];
            let mut eventful = 0;
            for tick in 0..3000 {
                let f = frame(case, robots, &mut g, &mut views, &mut flags, &mut values);
                if tick == 1500 {
                    for k in [&mut column, &mut reference, &mut by_robot] {
                        k.set_belief(3, &[0.5, 0.5, 0.0, 0.0][..k.states]);
                    }
                }
                let slot = &case.slot;
                let [o0, o1, o2] = &mut outs;
                let [c0, c1, c2] = &mut cols;
                let [r0, r1, r2] = &mut rngs;
                column.step_column(slot, &f, &values, o0, c0, r0);
                reference.step_robots::<true>(slot, &f, &values, o1, c1, r1);
                for r in 0..robots {
                    let vals = Strided {
                        values: &values,
                        robots,
                        r,
                    };
                    SwarmRuntime::step(&mut by_robot, slot, &f, r, &vals, r2, &mut o2[r]);
                    c2[r] = o2[r].confidence;
                }
                eventful += reference.quiet.len() - column.quiet.iter().filter(|&&q| q).count();
                let want = (state(&reference), outputs(o1), c1.clone());
                assert_eq!(
                    (state(&column), outputs(o0), c0.clone()),
                    want,
                    "case {c}, tick {tick}: the column step"
                );
                assert_eq!(
                    (state(&by_robot), outputs(o2), c2.clone()),
                    want,
                    "case {c}, tick {tick}: the per-robot step"
                );
            }
            let draws = rngs.map(|mut r| r.random::<u64>());
            assert_eq!(draws[0], draws[1], "case {c}: draws");
            assert_eq!(draws[2], draws[1], "case {c}: draws");
            // Both kinds of tick happened.
            assert!(
                eventful > 1000 && eventful < 3000 * robots - 1000,
                "case {c}: {eventful}"
            );
        }
    }
}
