//! Semantic landmark labelling (study section 8, item 7): per-robot landmark memory, near/far
//! labels, hop-counted descriptions and the random-walk heading rule, for a whole swarm.
//!
//! One [`SwarmLandmarks`] serves one `landmarks(...)` knowledge concept of one trial. The plan
//! evaluator calls [`SwarmLandmarks::step`] once per robot per tick, in robot order; nothing
//! allocates after [`SwarmLandmarks::new`].
//!
//! Order of events inside one robot's step (all from this tick's inputs; positions are the
//! robot's *odometry* frame, never ground truth). Appendix A of the thesis is the source; each
//! gap it leaves is a `NOTE:` where the choice is made, collected in grammar/README.md.
//!
//! 1. **Recording** (`record`): every landmark in view is remembered at
//!    `odometry position + distance * (cos, sin)(odometry heading + bearing)`; a later sighting
//!    overwrites an earlier one.
//! 2. **Labelling** (`record`, A §4.2: "The semantic description arises at the first time a
//!    robot finds the target. This robot ... reviews all the landmarks in its perception
//!    layer"): a robot labels every landmark it remembers *near* when its remembered position
//!    lies closer than `threshold` to the robot's odometry position, else *far*. Who reviews is
//!    [`Review`] (methods note 41): with `Each` every robot, once, on the first tick it is on
//!    the target, its own labels replacing received ones of the landmarks it remembers; with
//!    `First` a robot on the target that holds no labels yet (it is the first to find the
//!    target, as far as it knows), on every such tick.
//! 3. **Abandoning** (A §4.5): a description is dropped, with its hop-count, once the robot's
//!    odometry position lies farther than `belief` (straight line) from where it got it.
//! 4. **Descriptions** (A §4.2, §4.3). A robot on the target describes itself *near* with the
//!    highest hop-count `hops` and neglects all messages and landmarks. Otherwise, in order:
//!    - a labelled landmark in view (`record`) switches the description to its label with
//!      hop-count `hops` (the dominant label when a near and a far one are both in view);
//!    - a call from a robot on the target overrides everything: *near* with `hops`, and no
//!      other received description is considered this tick;
//!    - each other received description, in inbox order, against the robot's description as
//!      it stands: when one is *near* and the other *far* (a NEAR/FAR meeting), the dominant
//!      description wins whatever the hop-counts (a receiver holding the other one takes it with
//!      the sender's hop-count minus one; one holding the dominant one keeps it); otherwise the
//!      description flows only from a higher hop-count to a lower one: a receiver with none or
//!      the same one takes it, with the sender's hop-count minus one, when the sender's count is
//!      higher than its own (so a description sent with 0 reaches no robot without one).
//!
//!    Received labels (`record`) fill in only landmarks the robot holds no label for.
//! 5. **Turning** (A §4.4, on the rising edge of the `turn` input): the new heading is
//!    `theta + Norm[f * Ran1 * theta_landmark + g * (Ran2 + 1) * theta_neighbour]`. f comes
//!    from the nearest labelled landmark in view (+1 near, -1 far, 0 none; theta_landmark its
//!    bearing). g comes from the valid neighbours, those whose message this tick carries a
//!    description with a hop-count at least the robot's own (after step 4) or comes from the
//!    target: +1 when they are near, -1 when far (the dominant label when both are among them;
//!    only the robots on the target when any is), 0 when there are none; theta_neighbour is the
//!    bearing of the centre of the valid neighbours with that label. Ran1, Ran2 are uniform in
//!    [0, 1) from the controller's generator, Norm wraps to (-pi, pi]. With f = g = 0 (and
//!    always on the target) the turn is a plain random-walk turn, uniform in [-pi, pi).
//! 6. **Outputs**: step length (`near`, `far` or `unclear` seconds by the robot's own
//!    description), the heading error (chosen heading minus odometry heading, wrapped), whether
//!    the robot knows anything (labels or a description), and the message to send.
//!
//! NOTE: `record = false` is the study's baseline, "a searching behaviour that still takes all
//! the mechanism except landmark recording and recognition" (A §5): robots still describe
//! themselves near on the target, relay descriptions with hop-counts, abandon them by the belief
//! rule, choose step lengths by their description and turn by the neighbour term g. Only
//! landmark memory, labelling and recognition are off: no f term, no description from a
//! landmark in view, no labels in messages.

use crate::knowledge::events::NodeEvent;
use crate::knowledge::runtime::{KnowledgeBinding, Sent, SwarmRuntime};
use crate::math::{self, Real};
/// How a landmark concept behaves (the catalogue's, from the graph's `landmarks(...)` call).
pub use crate::nodes::LandmarkConfig;
use crate::nodes::landmarks::LandmarkSlot;
use crate::nodes::slot::Vals;
use crate::nodes::{Dominate, LandmarkOutput, Review};
use crate::rng::Rng;
use crate::sim::Reads;
use crate::sim::frame::{MAX_PAYLOAD, Odometry, Payload, Received, SensorFrame, Sighting};
use crate::sim::world_spec::BlobSpec;
use rand::RngExt;
use std::f32::consts::PI;

/// First byte of a landmark message.
pub const TAG_LANDMARKS: u8 = b'M';
/// Bytes before the labels: tag, flags, hop-count.
const HEADER: usize = 3;
/// Most landmarks whose labels fit in one message (2 bits each).
pub const MAX_SHARED_LANDMARKS: usize = (MAX_PAYLOAD - HEADER) * 4;

/// A near/far label or description.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Mark {
    #[default]
    None = 0,
    Near = 1,
    Far = 2,
}

impl Mark {
    fn from_bits(b: u8) -> Mark {
        match b & 3 {
            1 => Mark::Near,
            2 => Mark::Far,
            _ => Mark::None,
        }
    }
    /// +1 near, -1 far, 0 none (the heading rule's f and g).
    pub fn sign(self) -> Real {
        match self {
            Mark::None => 0.0,
            Mark::Near => 1.0,
            Mark::Far => -1.0,
        }
    }
}

/// One robot's inputs for one tick.
#[derive(Clone, Copy, Debug)]
pub struct LandmarkInputs<'a> {
    pub sightings: &'a [Sighting],
    pub inbox: &'a [Received],
    pub odometry: Odometry,
    pub on_target: bool,
    /// The turn input (rising edge: choose a new heading).
    pub turn: bool,
}

/// One robot's outputs for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkOutputs {
    /// Step length by the robot's description, s.
    pub step: Real,
    /// Chosen heading minus odometry heading, wrapped to (-pi, pi], rad.
    pub error: Real,
    /// The robot holds labels or a description.
    pub knows: bool,
    /// The robot's own description.
    pub mark: Mark,
    pub hop: u8,
    /// Message to send this tick.
    pub broadcast: Option<Payload>,
}

impl LandmarkOutputs {
    /// The outputs before the first step.
    pub const NONE: LandmarkOutputs = LandmarkOutputs {
        step: 0.0,
        error: 0.0,
        knows: false,
        mark: Mark::None,
        hop: 0,
        broadcast: None,
    };
}

/// A decoded landmark message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkMessage {
    pub mark: Mark,
    pub on_target: bool,
    pub hop: u8,
    labels: [u8; MAX_PAYLOAD - HEADER],
    label_bytes: u8,
}

impl LandmarkMessage {
    /// The sender's label of landmark `l`.
    pub fn label(&self, l: usize) -> Mark {
        if l / 4 >= self.label_bytes as usize {
            return Mark::None;
        }
        Mark::from_bits(self.labels[l / 4] >> (2 * (l % 4)))
    }
}

/// Encodes a description and labels (`labels[l]` for landmark `l`; labels of landmarks at
/// [`MAX_SHARED_LANDMARKS`] or beyond are not sent). Trailing empty label bytes are left out.
///
/// Layout: `b'M'`; flags (bits 0-1 the description, bit 2 on the target); the hop-count;
/// then 2 bits per landmark, least significant first (0 unknown, 1 near, 2 far).
pub fn encode(mark: Mark, on_target: bool, hop: u8, labels: &[Mark]) -> Payload {
    let mut bytes = [0u8; MAX_PAYLOAD];
    bytes[0] = TAG_LANDMARKS;
    bytes[1] = mark as u8 | (on_target as u8) << 2;
    bytes[2] = hop;
    let mut used = HEADER;
    for (l, &m) in labels.iter().enumerate().take(MAX_SHARED_LANDMARKS) {
        if m != Mark::None {
            bytes[HEADER + l / 4] |= (m as u8) << (2 * (l % 4));
            used = used.max(HEADER + l / 4 + 1);
        }
    }
    Payload {
        len: used as u8,
        bytes,
    }
}

/// Decodes a landmark message; `None` for anything else (other tags, short payloads).
pub fn decode(payload: &Payload) -> Option<LandmarkMessage> {
    let data = payload.bytes.get(..payload.len as usize)?;
    if data.len() < HEADER || data[0] != TAG_LANDMARKS {
        return None;
    }
    let mut labels = [0u8; MAX_PAYLOAD - HEADER];
    let rest = &data[HEADER..];
    labels[..rest.len()].copy_from_slice(rest);
    Some(LandmarkMessage {
        mark: Mark::from_bits(data[1]),
        on_target: data[1] & 4 != 0,
        hop: data[2],
        labels,
        label_bytes: rest.len() as u8,
    })
}

/// Wraps an angle to (-pi, pi].
pub fn wrap(a: Real) -> Real {
    let mut x = a % (2.0 * PI);
    if x > PI {
        x -= 2.0 * PI;
    } else if x <= -PI {
        x += 2.0 * PI;
    }
    x
}

/// The meetings a landmark node records (its events, defined with the other events).
pub use crate::knowledge::events::{Meeting, MeetingKind};

/// All robots' landmark state.
#[derive(Clone, Debug)]
pub struct SwarmLandmarks {
    config: LandmarkConfig,
    /// `landmark_of_blob[blob.0]`: landmark index of a blob class, `None` for objects.
    landmark_of_blob: Vec<Option<u16>>,
    landmarks: usize,
    /// `memory[r * landmarks + l]`: remembered odometry position of landmark `l`.
    memory: Vec<Option<(Real, Real)>>,
    /// `labels[r * landmarks + l]`.
    labels: Vec<Mark>,
    has_labels: Vec<bool>,
    /// The robot has been on the target (its own first find is behind it).
    found: Vec<bool>,
    mark: Vec<Mark>,
    hop: Vec<u8>,
    /// Odometry position where the description was got.
    origin: Vec<(Real, Real)>,
    /// Chosen heading (odometry frame).
    heading: Vec<Real>,
    turned: Vec<bool>,
    was_turning: Vec<bool>,
    /// Meetings of the current tick (cleared when robot order starts again).
    meetings: Vec<Meeting>,
    /// The robot stepped last, to see a new tick begin.
    last_robot: Option<usize>,
}

impl SwarmLandmarks {
    /// Landmark state for `robots` robots; `landmark_of_blob` maps blob classes to landmark
    /// indices (from the world's `landmark` blobs, in order).
    pub fn new(
        config: LandmarkConfig,
        landmark_of_blob: Vec<Option<u16>>,
        robots: usize,
    ) -> SwarmLandmarks {
        let landmarks = landmark_of_blob
            .iter()
            .flatten()
            .map(|&l| l as usize + 1)
            .max()
            .unwrap_or(0);
        SwarmLandmarks {
            config,
            landmark_of_blob,
            landmarks,
            memory: vec![None; robots * landmarks],
            labels: vec![Mark::None; robots * landmarks],
            has_labels: vec![false; robots],
            found: vec![false; robots],
            mark: vec![Mark::None; robots],
            hop: vec![0; robots],
            origin: vec![(0.0, 0.0); robots],
            heading: vec![0.0; robots],
            turned: vec![false; robots],
            was_turning: vec![false; robots],
            // NOTE: room for a few meetings per robot per tick up front; the buffer is cleared,
            // never shrunk, so it allocates at most until it reaches its high-water mark.
            meetings: Vec::with_capacity(4 * robots),
            last_robot: None,
        }
    }

    /// The NEAR/FAR meetings of the last tick (every robot's step since robot order last
    /// started again), in the order they happened; see [`Meeting`].
    pub fn meetings(&self) -> &[Meeting] {
        &self.meetings
    }

    /// The configuration.
    pub fn config(&self) -> &LandmarkConfig {
        &self.config
    }

    /// Robot `r`'s label of landmark `l`.
    pub fn label(&self, r: usize, l: usize) -> Mark {
        if l >= self.landmarks {
            return Mark::None;
        }
        self.labels[r * self.landmarks + l]
    }

    /// Robot `r`'s remembered position of landmark `l` (odometry frame).
    pub fn remembered(&self, r: usize, l: usize) -> Option<(Real, Real)> {
        if l >= self.landmarks {
            return None;
        }
        self.memory[r * self.landmarks + l]
    }

    /// Robot `r`'s description and its hop-count.
    pub fn description(&self, r: usize) -> (Mark, u8) {
        (self.mark[r], self.hop[r])
    }

    fn landmark(&self, s: &Sighting) -> Option<usize> {
        self.landmark_of_blob
            .get(s.blob.0 as usize)
            .copied()
            .flatten()
            .map(|l| l as usize)
            .filter(|&l| l < self.landmarks)
    }

    /// The dominant of two conflicting marks.
    fn dominant(&self) -> Mark {
        match self.config.dominate {
            Dominate::Near => Mark::Near,
            Dominate::Far => Mark::Far,
        }
    }

    /// Robot `r` takes a description, got at odometry position `at`.
    fn take(&mut self, r: usize, mark: Mark, hop: u8, at: (Real, Real)) {
        self.mark[r] = mark;
        self.hop[r] = hop;
        self.origin[r] = at;
    }

    fn meet(&mut self, far: u32, near: u32, hop: u8, kind: MeetingKind) {
        self.meetings.push(Meeting {
            far,
            near,
            hop,
            kind,
        });
    }

    /// The heading rule's g and theta_neighbour for robot `r` (module docs, step 5), from this
    /// tick's inbox after the robot's description is updated.
    fn neighbour_term(&self, r: usize, inbox: &[Received], target_heard: bool) -> (Real, Real) {
        let own = self.hop[r];
        // Per label: the sum of the valid neighbours' positions (robot frame) and their number.
        let mut near = (0.0, 0.0, 0u32);
        let mut far = (0.0, 0.0, 0u32);
        for m in inbox {
            let Some(msg) = decode(&m.payload) else {
                continue;
            };
            // NOTE: A §4.3: "Robots only take their neighbours with higher (or equal) hop-count
            // as efficient aggregating or dispersing targets", compared with the robot's own
            // count as it stands after this tick's messages (none counts as 0). A robot on the
            // target "holds the higher priority call for aggregation than any other
            // circumstances": while one is heard, only robots on the target are valid.
            let valid = if target_heard {
                msg.on_target
            } else {
                msg.hop >= own
            };
            let acc: &mut (Real, Real, u32) = match msg.mark {
                Mark::Near if valid => &mut near,
                Mark::Far if valid => &mut far,
                _ => continue,
            };
            acc.0 += m.range * math::cos(m.bearing);
            acc.1 += m.range * math::sin(m.bearing);
            acc.2 += 1;
        }
        // NOTE: A §4.4 gives g for "Neighbour labelled Near" or "Far" in range, not for both at
        // once: then the dominant label's neighbours guide the turn, as the dominance rule
        // decides between NEAR and FAR robots (A §6.6).
        let mark = match (near.2 > 0, far.2 > 0) {
            (true, true) => self.dominant(),
            (true, false) => Mark::Near,
            (false, true) => Mark::Far,
            (false, false) => return (0.0, 0.0),
        };
        // NOTE: theta_neighbour is the bearing of "the centre of valid neighbour robots" with
        // that label (A §4.4): the mean of their range-and-bearing positions in the robot's
        // frame (0 when they balance out exactly).
        let (x, y, _) = if mark == Mark::Near { near } else { far };
        (mark.sign(), math::atan2(y, x))
    }

    /// Steps robot `r` by one tick.
    pub fn step(
        &mut self,
        r: usize,
        inputs: &LandmarkInputs<'_>,
        rng: &mut Rng,
    ) -> LandmarkOutputs {
        let c = self.config;
        let o = inputs.odometry;
        let at = (o.x, o.y);
        let base = r * self.landmarks;
        // Robots are stepped in order once per tick: a robot index not above the last one
        // starts a new tick.
        if self.last_robot.is_none_or(|last| r <= last) {
            self.meetings.clear();
        }
        self.last_robot = Some(r);
        // 1. Recording.
        if c.record {
            for s in inputs.sightings {
                if let Some(l) = self.landmark(s) {
                    let a = o.heading + s.bearing;
                    self.memory[base + l] = Some((
                        o.x + s.distance * math::cos(a),
                        o.y + s.distance * math::sin(a),
                    ));
                }
            }
        }
        // 2. Labelling: each robot on its own first find, or only a robot holding no labels.
        let review = inputs.on_target
            && match c.review {
                Review::Each => !self.found[r],
                Review::First => !self.has_labels[r],
            };
        self.found[r] |= inputs.on_target;
        if c.record && review {
            for l in 0..self.landmarks {
                if let Some((x, y)) = self.memory[base + l] {
                    let d = ((x - o.x) * (x - o.x) + (y - o.y) * (y - o.y)).sqrt();
                    self.labels[base + l] = if d < c.threshold {
                        Mark::Near
                    } else {
                        Mark::Far
                    };
                    self.has_labels[r] = true;
                }
            }
        }
        // 3. Abandoning.
        if self.mark[r] != Mark::None {
            let (x, y) = self.origin[r];
            if ((x - o.x) * (x - o.x) + (y - o.y) * (y - o.y)).sqrt() > c.belief {
                self.mark[r] = Mark::None;
                self.hop[r] = 0;
            }
        }
        // 4. Descriptions: the target, landmarks in view, then messages.
        let me = r as u32;
        let mut near_in_view = false;
        let mut far_in_view = false;
        // The nearest labelled landmark in view: its mark and bearing (heading rule).
        let mut nearest: Option<(Real, Mark, Real)> = None;
        if c.record && !inputs.on_target {
            for s in inputs.sightings {
                let Some(l) = self.landmark(s) else { continue };
                let m = self.labels[base + l];
                match m {
                    Mark::Near => near_in_view = true,
                    Mark::Far => far_in_view = true,
                    Mark::None => continue,
                }
                if nearest.is_none_or(|(d, _, _)| s.distance < d) {
                    nearest = Some((s.distance, m, s.bearing));
                }
            }
        }
        if inputs.on_target {
            // A §4.3: the robot inside the target area holds the highest priority and neglects
            // all messages from neighbour robots and landmarks.
            self.take(r, Mark::Near, c.hops, at);
        } else {
            // NOTE: A §4.2: "When robot meets landmark with the label of near, it switches the
            // description ... to near, otherwise switches to far", and A §4.3 counts detecting
            // a known landmark among the circumstances that give the highest hop-count: the
            // switch is unconditional, with `hops`. A near and a far landmark in view at once
            // (the text is silent) give the dominant label.
            let seen = match (near_in_view, far_in_view) {
                (true, true) => self.dominant(),
                (true, false) => Mark::Near,
                (false, true) => Mark::Far,
                (false, false) => Mark::None,
            };
            if seen != Mark::None {
                self.take(r, seen, c.hops, at);
            }
        }
        let on_target_msg = |m: &Received| decode(&m.payload).is_some_and(|msg| msg.on_target);
        let target_heard = !inputs.on_target && inputs.inbox.iter().any(on_target_msg);
        if target_heard {
            // A §4.3: "a direct call for aggregation from a robot inside target area" gives the
            // highest hop-count, above any other circumstance: near with `hops`, and no other
            // received description is considered this tick.
            // NOTE: the call decides under either dominance rule; A §6.6's rule is for robots
            // that meet off the target.
            if self.mark[r] == Mark::Far {
                for m in inputs.inbox.iter().filter(|m| on_target_msg(m)) {
                    self.meet(me, m.sender.0, self.hop[r], MeetingKind::Target);
                }
            }
            self.take(r, Mark::Near, c.hops, at);
        }
        for m in inputs.inbox {
            let Some(msg) = decode(&m.payload) else {
                continue;
            };
            if c.record {
                // NOTE: A §4.2: "Descriptions of landmarks being shared directly are used if one
                // of the robots does not hold the relevant landmark information": a received
                // label fills in an unknown landmark and never replaces one the robot holds.
                for l in 0..self.landmarks.min(MAX_SHARED_LANDMARKS) {
                    let theirs = msg.label(l);
                    let mine = &mut self.labels[base + l];
                    if theirs != Mark::None && *mine == Mark::None {
                        *mine = theirs;
                        self.has_labels[r] = true;
                    }
                }
            }
            if inputs.on_target {
                // Neglected, but a FAR robot met this one on the target.
                if msg.mark == Mark::Far && !msg.on_target {
                    self.meet(m.sender.0, me, msg.hop, MeetingKind::Target);
                }
                continue;
            }
            if target_heard || msg.mark == Mark::None {
                continue;
            }
            let own = self.mark[r];
            if own != Mark::None && own != msg.mark {
                // A §6.6: "when the NEAR robots meet the FAR robots", the dominant ones decide,
                // whatever the hop-counts.
                // NOTE: the receiver that takes the dominant description takes the sender's
                // hop-count minus one, as for any relay (A §4.3, Fig. 4); one sent with 0
                // arrives with 0.
                let (far, near, hop) = if own == Mark::Far {
                    (me, m.sender.0, self.hop[r])
                } else {
                    (m.sender.0, me, msg.hop)
                };
                self.meet(far, near, hop, MeetingKind::Robot);
                if msg.mark == self.dominant() {
                    self.take(r, msg.mark, msg.hop.saturating_sub(1), at);
                }
            } else if msg.hop > self.hop[r] {
                // A §4.3: "the message flow only sources from high hop-count robots to the low
                // ones"; the relayed count is one less (Fig. 4).
                // NOTE: a sender one count above the receiver relays at the receiver's own
                // count; for the same description that renews where it was got.
                self.take(r, msg.mark, msg.hop - 1, at);
            }
        }
        // 5. Turning.
        if inputs.turn && !self.was_turning[r] {
            let (f, theta_l) = nearest.map_or((0.0, 0.0), |(_, m, b)| (m.sign(), b));
            let (g, theta_n) = if inputs.on_target {
                (0.0, 0.0)
            } else {
                self.neighbour_term(r, inputs.inbox, target_heard)
            };
            let delta = if f == 0.0 && g == 0.0 {
                PI * (2.0 * rng.random::<Real>() - 1.0)
            } else {
                let ran1: Real = rng.random();
                let ran2: Real = rng.random();
                wrap(f * ran1 * theta_l + g * (ran2 + 1.0) * theta_n)
            };
            self.heading[r] = wrap(o.heading + delta);
            self.turned[r] = true;
        }
        self.was_turning[r] = inputs.turn;
        // 6. Outputs.
        let mark = self.mark[r];
        let knows = self.has_labels[r] || mark != Mark::None;
        let labels: &[Mark] = if c.record {
            &self.labels[base..base + self.landmarks]
        } else {
            &[]
        };
        let broadcast =
            (c.share && knows).then(|| encode(mark, inputs.on_target, self.hop[r], labels));
        LandmarkOutputs {
            step: match mark {
                Mark::Near => c.near_step,
                Mark::Far => c.far_step,
                Mark::None => c.unclear_step,
            },
            error: if self.turned[r] {
                wrap(self.heading[r] - o.heading)
            } else {
                0.0
            },
            knows,
            mark,
            hop: self.hop[r],
            broadcast,
        }
    }
}

/// Landmark index of every blob class: the world's `landmark` blobs numbered in order
/// (`L1` is 0), `None` for objects.
pub fn landmark_of_blob(blobs: &[BlobSpec]) -> Vec<Option<u16>> {
    let mut next = 0u16;
    blobs
        .iter()
        .map(|b| {
            b.landmark.then(|| {
                next = next.saturating_add(1);
                next - 1
            })
        })
        .collect()
}

/// The `landmarks` kind's runtime: one [`SwarmLandmarks`] per `knowledge x = landmarks(...)`
/// node, reading blob classes through the bound world's [`landmark_of_blob`] (no world
/// bound: no blob is a landmark).
impl SwarmRuntime for SwarmLandmarks {
    type Slot = LandmarkSlot;
    type Outputs = LandmarkOutputs;
    const NONE: LandmarkOutputs = LandmarkOutputs::NONE;
    const RECORDS_EVENTS: bool = true;
    /// Odometry (where landmarks and descriptions were got) and the bearings of sightings
    /// and messages.
    const READS: Reads = Reads::ALL;

    fn bind(slot: &LandmarkSlot, binding: &KnowledgeBinding, robots: usize) -> SwarmLandmarks {
        SwarmLandmarks::new(slot.config, landmark_of_blob(&binding.blobs), robots)
    }

    /// A bound `on_target` reads its concept, an unbound one the raw sensor; the turn input
    /// reads its concept (never, when unbound); odometry and sightings come from the frame.
    #[inline(always)]
    fn step<V: Vals + ?Sized>(
        &mut self,
        slot: &LandmarkSlot,
        frame: &SensorFrame,
        r: usize,
        vals: &V,
        rng: &mut Rng,
        out: &mut LandmarkOutputs,
    ) {
        let inputs = LandmarkInputs {
            sightings: frame.sightings(r),
            inbox: if slot.messages.is_some() {
                frame.inbox(r)
            } else {
                &[]
            },
            odometry: frame.odometry.get(r).copied().unwrap_or_default(),
            on_target: match slot.on_target {
                Some(n) => vals.at(n) > 0.5,
                None => frame.on_target[r],
            },
            turn: slot.turn.is_some_and(|n| vals.at(n) > 0.5),
        };
        *out = SwarmLandmarks::step(self, r, &inputs, rng);
    }

    #[inline(always)]
    fn value(out: &LandmarkOutputs) -> Real {
        out.step
    }

    #[inline(always)]
    fn output(m: &LandmarkOutputs, output: u32) -> Real {
        match LandmarkOutput::ALL[output as usize] {
            LandmarkOutput::Step => m.step,
            LandmarkOutput::Error => m.error,
            LandmarkOutput::Knows => m.knows as u8 as Real,
            LandmarkOutput::Near => (m.mark == Mark::Near) as u8 as Real,
            LandmarkOutput::Far => (m.mark == Mark::Far) as u8 as Real,
        }
    }

    #[inline(always)]
    fn sent(out: &LandmarkOutputs) -> Sent {
        Sent {
            knows: out.knows,
            estimate: u16::MAX,
            broadcast: out.broadcast,
        }
    }

    /// Its NEAR/FAR meetings ([`SwarmLandmarks::meetings`]).
    #[inline]
    fn events<'s>(&'s self, f: &mut impl FnMut(NodeEvent<'s>)) {
        for m in self.meetings() {
            f(NodeEvent::Meeting(m));
        }
    }
}
