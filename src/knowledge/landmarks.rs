//! Semantic landmark labelling (study section 8, item 7): per-robot landmark memory, near/far
//! labels, hop-counted descriptions and the random-walk heading rule, for a whole swarm.
//!
//! One [`SwarmLandmarks`] serves one `landmarks(...)` knowledge concept of one trial. The plan
//! evaluator calls [`SwarmLandmarks::step`] once per robot per tick, in robot order; nothing
//! allocates after [`SwarmLandmarks::new`].
//!
//! Order of events inside one robot's step (all from this tick's inputs; positions are the
//! robot's *odometry* frame, never ground truth):
//!
//! 1. **Recording** (`record`): every landmark in view is remembered at
//!    `odometry position + distance * (cos, sin)(odometry heading + bearing)`; a later sighting
//!    overwrites an earlier one.
//! 2. **Labelling**: a robot on the target that holds no labels yet (it is the first to find
//!    the target, as far as it knows) labels every landmark it remembers *near* when its
//!    remembered position lies closer than `threshold` to the robot's odometry position, else
//!    *far*.
//! 3. **Abandoning**: a description is dropped once the robot's odometry position lies
//!    farther than `belief` (straight line) from where it got the description.
//! 4. **Descriptions**: a robot on the target describes itself *near* with hop-count `hops`.
//!    Otherwise candidates are, in this order: labelled landmarks in view (near or far, the
//!    dominant one when both are in view; hop-count `hops - 1`), then each received
//!    description (hop-count one less than sent; one sent with 0 is not relayed). One sent by
//!    a robot on the target overrides everything and arrives as *near* with `hops - 1`; while
//!    one is in the inbox, no other received description is considered. A
//!    candidate replaces the robot's description when its hop-count is higher, or equal with
//!    the dominant description against the other one; an equal-count candidate with the same
//!    description refreshes where the description was got. Received labels are merged: an
//!    unknown landmark takes the sender's label, a conflict resolves to the dominant label.
//! 5. **Turning** (on the rising edge of the `turn` input): the new heading is
//!    `theta + Norm[f * Ran1 * theta_landmark + g * (Ran2 + 1) * theta_neighbour]`, f from
//!    the nearest labelled landmark in view (+1 near, -1 far, 0 none; theta_landmark its
//!    bearing), g from the received description with the highest hop-count this tick (+1 near,
//!    -1 far, 0 none; theta_neighbour the sender's bearing), Ran1, Ran2 uniform in [0, 1) from
//!    the controller's generator, Norm wrapping to (-pi, pi]. With f = g = 0 the turn is a
//!    plain random-walk turn, uniform in [-pi, pi).
//! 6. **Outputs**: step length (`near`, `far` or `unclear` seconds by the robot's own
//!    description), the heading error (chosen heading minus odometry heading, wrapped), whether
//!    the robot knows anything (labels or a description), and the message to send.
//!
//! NOTE: `record = false` is the study's random-walk baseline: nothing is remembered, labelled,
//! sent or read, so every turn is a plain random-walk turn and the step is `unclear`.

use crate::math::Real;
use crate::nodes::Dominate;
use crate::rng::Rng;
use crate::sim::frame::{MAX_PAYLOAD, Odometry, Payload, Received, Sighting};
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

/// How a landmark concept behaves, from the graph's `landmarks(...)` call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkConfig {
    /// Labelling distance, m: a remembered landmark closer than this to the target is near.
    pub threshold: Real,
    /// A description is abandoned beyond this distance from where it was got, m.
    pub belief: Real,
    pub dominate: Dominate,
    /// Remember landmarks (false: the random-walk baseline).
    pub record: bool,
    /// Hop-count of a robot on the target.
    pub hops: u8,
    /// Step lengths, s.
    pub near_step: Real,
    pub far_step: Real,
    pub unclear_step: Real,
    /// Send descriptions and labels.
    pub share: bool,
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

/// Which kind of NEAR/FAR meeting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum MeetingKind {
    /// The receiver's hop-count equals the sender's *relayed* count (the sender's minus one):
    /// exactly the tie of step 4 that `dominate` resolves (the dominant mark replaces the other).
    Tie,
    /// Both robots hold the same hop-count. Each hears the other's description one count lower
    /// than its own, so neither adopts it and `dominate` plays no part.
    Equal,
}

impl MeetingKind {
    pub fn name(self) -> &'static str {
        match self {
            MeetingKind::Tie => "tie",
            MeetingKind::Equal => "equal",
        }
    }
}

/// A NEAR/FAR meeting: robot `far`, holding a *far* description, and robot `near`, holding a
/// *near* one, hear each other over range-and-bearing with hop-counts that compare as `kind`
/// says (the receiver's is `hop`). Recorded when the receiver processes the sender's message
/// (step 4), before the offer is applied; neither robot is on the target and no robot on the
/// target was heard that tick (its description overrides everything, with no tie). Two
/// labelled landmarks in view are not a meeting: they involve no second robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Meeting {
    pub far: u32,
    pub near: u32,
    pub hop: u8,
    pub kind: MeetingKind,
}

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

    /// Offers robot `r` a description; see the module docs for the rule.
    fn offer(&mut self, r: usize, mark: Mark, hop: u8, overrides: bool, at: (Real, Real)) {
        if mark == Mark::None {
            return;
        }
        let own = self.mark[r];
        let adopt = overrides
            || own == Mark::None
            || hop > self.hop[r]
            || (hop == self.hop[r] && mark != own && mark == self.dominant());
        if adopt || (hop == self.hop[r] && mark == own) {
            self.mark[r] = mark;
            self.hop[r] = hop;
            self.origin[r] = at;
        }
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
                    self.memory[base + l] =
                        Some((o.x + s.distance * a.cos(), o.y + s.distance * a.sin()));
                }
            }
        }
        // 2. Labelling by the first finder.
        if c.record && inputs.on_target && !self.has_labels[r] {
            for l in 0..self.landmarks {
                if let Some((x, y)) = self.memory[base + l] {
                    let d = ((x - o.x).powi(2) + (y - o.y).powi(2)).sqrt();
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
            if ((x - o.x).powi(2) + (y - o.y).powi(2)).sqrt() > c.belief {
                self.mark[r] = Mark::None;
                self.hop[r] = 0;
            }
        }
        // 4. Descriptions: the target, landmarks in view, then messages.
        let mut near_in_view = false;
        let mut far_in_view = false;
        // The nearest labelled landmark in view: its mark and bearing (heading rule).
        let mut nearest: Option<(Real, Mark, Real)> = None;
        if c.record {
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
        if inputs.on_target && c.record {
            self.mark[r] = Mark::Near;
            self.hop[r] = c.hops;
            self.origin[r] = at;
        } else {
            let seen = match (near_in_view, far_in_view) {
                (true, true) => self.dominant(),
                (true, false) => Mark::Near,
                (false, true) => Mark::Far,
                (false, false) => Mark::None,
            };
            self.offer(r, seen, c.hops.saturating_sub(1), false, at);
        }
        // The neighbour of highest hop-count this tick: its mark and bearing.
        let mut best: Option<(u8, Mark, Real)> = None;
        if c.record {
            // NOTE: a robot on the target overrides all, whatever order the messages came in:
            // with one in the inbox no other description is considered this tick.
            let target_heard = inputs
                .inbox
                .iter()
                .any(|m| decode(&m.payload).is_some_and(|msg| msg.on_target));
            for m in inputs.inbox {
                let Some(msg) = decode(&m.payload) else {
                    continue;
                };
                for l in 0..self.landmarks.min(MAX_SHARED_LANDMARKS) {
                    let theirs = msg.label(l);
                    let mine = &mut self.labels[base + l];
                    if theirs != Mark::None && *mine != theirs {
                        *mine = if *mine == Mark::None {
                            theirs
                        } else {
                            match c.dominate {
                                Dominate::Near => Mark::Near,
                                Dominate::Far => Mark::Far,
                            }
                        };
                        self.has_labels[r] = true;
                    }
                }
                // A robot on the target counts above any hop-count.
                let rank = if msg.on_target { u8::MAX } else { msg.hop };
                if msg.mark != Mark::None && best.is_none_or(|(h, _, _)| rank > h) {
                    best = Some((rank, msg.mark, m.bearing));
                }
                if inputs.on_target {
                    continue;
                }
                if msg.on_target {
                    self.offer(r, Mark::Near, c.hops.saturating_sub(1), true, at);
                } else if !target_heard {
                    let own = self.mark[r];
                    let kind = if msg.hop == self.hop[r] {
                        Some(MeetingKind::Equal)
                    } else if msg.hop > 0 && msg.hop - 1 == self.hop[r] {
                        Some(MeetingKind::Tie)
                    } else {
                        None
                    };
                    if let Some(kind) = kind
                        && own != Mark::None
                        && msg.mark != Mark::None
                        && msg.mark != own
                    {
                        let (me, them) = (r as u32, m.sender.0);
                        let (far, near) = if own == Mark::Far {
                            (me, them)
                        } else {
                            (them, me)
                        };
                        self.meetings.push(Meeting {
                            far,
                            near,
                            hop: self.hop[r],
                            kind,
                        });
                    }
                    if msg.hop > 0 {
                        self.offer(r, msg.mark, msg.hop - 1, false, at);
                    }
                }
            }
        }
        // 5. Turning.
        if inputs.turn && !self.was_turning[r] {
            let (f, theta_l) = nearest.map_or((0.0, 0.0), |(_, m, b)| (m.sign(), b));
            let (g, theta_n) = best.map_or((0.0, 0.0), |(_, m, b)| (m.sign(), b));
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
        let broadcast = (c.share && c.record && knows).then(|| {
            encode(
                mark,
                inputs.on_target,
                self.hop[r],
                &self.labels[base..base + self.landmarks],
            )
        });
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
