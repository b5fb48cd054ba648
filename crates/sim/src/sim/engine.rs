//! One simulated trial: sense, control, move, resolve contacts, deliver messages; per tick.
//!
//! Pipeline of [`Sim::step`] (tick `k`):
//! 1. re-bin robots in the uniform grid;
//! 2. sense every robot (proximity rays, ground, camera, messages broadcast at tick `k - 1`,
//!    odometry) into the shared [`SensorFrame`]; update search-time and room metrics;
//! 3. call the controller once for the swarm;
//! 4. clamp wheel commands, move the bodies (scaled geometry; the exact arc, or ARGoS's
//!    differential steering, [`crate::sim::motion`]) and integrate odometry (nominal
//!    geometry);
//! 5. resolve contacts by position projection (the ARGoS model also loses the velocity into
//!    a contact);
//! 6. keep this tick's broadcasts for delivery at tick `k + 1`.

use rand::RngExt;

use crate::math::{Real, Vec2};
use crate::rng::Rng;
pub use crate::sim::devices::Reads;
use crate::sim::devices::proximity::{Reach, reach_lists};
use crate::sim::devices::{Here, Near, Scratch, Sensed};
use crate::sim::frame::{ActuatorFrame, Controller, Odometry, Payload, RobotId, SensorFrame};
use crate::sim::grid::{GridDims, RobotGrid};
use crate::sim::metrics::RobotMetrics;
use crate::sim::motion::{
    BodyVelocity, Drive, LANES, Lanes, Motion, MotionLanes, absorb_contact, arc, clamp_lanes,
    step_lanes, wrap_angle,
};
use crate::sim::params::SimParams;
use crate::sim::world::{Pose, World};
use crate::sim::world_spec::{Rect, RoomId};

/// When [`Sim::run`] ends a trial (besides the tick cap).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopRule {
    /// As soon as one robot has found the target.
    FirstFound,
    /// When every robot has found the target at least once.
    AllFound,
    /// When at least `k` robots have a ground sensor on the target in the same tick.
    Aggregated(u32),
    /// When at least `k` robots form an aggregation in direct connection with the target in
    /// the same tick: the robots with a ground sensor on the target, and every robot within
    /// range-and-bearing range ([`SimParams::rab_range`], centre to centre, walls not
    /// considered) of one of them. Appendix A's terminal condition, "at least 5 robots
    /// forming an aggregation with direct connection to the target" (A §5), read with its
    /// §4.3: robots aggregate on "a direct call for aggregation from a robot inside target
    /// area", so the aggregation is the robots on the target and those in direct radio
    /// contact with them.
    Gathered(u32),
}

/// How a trial ended.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialOutcome {
    /// Ticks simulated.
    pub ticks: u64,
    /// Whether the stop rule was met (false: the tick cap was hit, the trial is censored).
    pub completed: bool,
    pub metrics: Vec<RobotMetrics>,
    pub ticks_per_second: u32,
}

impl TrialOutcome {
    /// Trial duration, s.
    pub fn seconds(&self) -> f64 {
        self.ticks as f64 / self.ticks_per_second as f64
    }
}

/// One trace row: a robot's state at the start of a tick and what it commanded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRow {
    pub tick: u64,
    pub robot: RobotId,
    /// Position, m, and heading, rad, when sensing.
    pub x: Real,
    pub y: Real,
    pub heading: Real,
    /// Commanded wheel speeds after clamping, m/s.
    pub left: Real,
    pub right: Real,
    pub behaviour: u16,
    pub estimate: u16,
}

/// Robot-robot overlap at which contact resolution stops iterating, m.
const CONTACT_SLOP: Real = 1e-5;
/// Share of a pair's separation taken by a robot pressed against a wall or cylinder.
const PINNED_SHARE: Real = 0.2;
/// Centre inside a box or a cylinder at exactly its centre: push direction used.
const FALLBACK_NORMAL: Vec2 = Vec2::new(1.0, 0.0);

/// A running trial.
pub struct Sim {
    world: World,
    params: SimParams,
    noise: Rng,
    tick: u64,
    n: usize,
    pos: Vec<Vec2>,
    /// Unit heading vectors `(cos, sin)` of the true headings: the state the motion turns
    /// and the sensors read (the angle is derived when asked for, [`Sim::pose`]).
    dir: Vec<Vec2>,
    prev_pos: Vec<Vec2>,
    /// The motion's per-robot state in groups of [`LANES`] robots (the last group padded):
    /// the true geometry's factors, and with [`Motion::Argos`] each body's velocity (carried
    /// across ticks) and its position after the motion step, before contacts.
    lanes: Vec<MotionLanes>,
    drive: Drive,
    odo: Vec<Odometry>,
    outbox: Vec<Option<Payload>>,
    /// How many of `outbox` are `Some` (counted as the outbox is filled).
    senders: usize,
    sensors: SensorFrame,
    act: ActuatorFrame,
    grid: RobotGrid,
    /// Whether the robot grid has the static grid's cells (see `Sim::new`).
    shared_cells: bool,
    /// Per cell of the static grid, the walls and cylinders within IR reach of it.
    reach: Reach,
    /// Robot pairs close enough to touch by the end of the tick, `(i, j)` with `i < j`, in
    /// ascending order.
    pairs: Vec<(u32, u32)>,
    metrics: Vec<RobotMetrics>,
    was_gateway: Vec<bool>,
    /// Contact resolution's per-robot marks, each the stamp of the tick or round it was set
    /// in (so that nothing is cleared per tick): pressed against static geometry this tick
    /// (`pinned`, the tick's stamp `tick + 1`), moved by contacts this tick (`touched`), in the
    /// current round's list of robots to project out of static geometry (`listed`, the
    /// round's number, `contact_rounds`).
    pinned: Vec<u64>,
    touched: Vec<u64>,
    listed: Vec<u64>,
    /// The current contact round's robots to project out of static geometry (the first
    /// round's listed by the motion pass), and the robots contacts moved this tick (whose
    /// velocity into the contact goes, and whose step is measured again).
    visit: Vec<u32>,
    touched_list: Vec<u32>,
    /// The length of each robot's step this tick, m (the distance metric).
    steps: Vec<Real>,
    /// Robots that saw no wall or cylinder within IR reach when sensing this tick (see
    /// `resolve_contacts`).
    clear: Vec<bool>,
    last_room: Vec<Option<RoomId>>,
    /// The corners of each robot's `last_room`'s rectangle ([`NO_ROOM`]'s without one), so
    /// that the metrics pass tests it without looking the room up (two columns, so that it
    /// tests 8 robots at a time).
    last_min: Vec<Vec2>,
    last_max: Vec<Vec2>,
    /// The robots near the one being sensed, and those of them close to it (the neighbour
    /// pass's lists, reused, a slot per robot; see [`Here`]).
    near: Vec<Near>,
    close: Vec<Near>,
    /// The sensors' working memory.
    scratch: Box<Scratch>,
    contact_rounds: u64,
    reads: Reads,
    /// Robots that have found the target (`search_tick` set) and robots on it this tick,
    /// counted when sensing, so that the stop rules cost nothing per robot.
    found_count: usize,
    on_target_count: usize,
    /// Which robots had a ground sensor on the target this tick (for [`StopRule::Gathered`]).
    on_target: Vec<bool>,
}

/// A rectangle that contains no point (`Sim::last_min`, `last_max` of a robot not yet in a
/// room).
const NO_ROOM: Rect = Rect {
    min: Vec2::splat(Real::INFINITY),
    max: Vec2::splat(Real::NEG_INFINITY),
};

/// How far apart two robots' centres can be at the start of a tick and still touch by its
/// end (twice the radius, both robots' largest step twice over, and a margin), m.
fn contact_range(params: &SimParams) -> Real {
    let max_step = params.max_wheel_speed * (1.0 + params.odometry_error) * params.tick_seconds();
    2.0 * params.robot_radius + 4.0 * max_step + 0.02
}

/// The range of the neighbour pass apart from messages: contact pairs and robots an IR ray
/// can reach (centre to centre), m.
fn near_range(params: &SimParams) -> Real {
    contact_range(params).max(2.0 * params.robot_radius + params.proximity_range)
}

/// Advances a differential-drive pose, heading as an angle, by one tick along the exact arc
/// ([`arc`]; dead reckoning, one `sin_cos`; the true motion is [`integrate_dir`]).
#[inline]
fn integrate(p: Vec2, th: Real, vl: Real, vr: Real, base: Real, dt: Real) -> (Vec2, Real) {
    let (half, chord) = arc(vl, vr, base, dt);
    let (s, c) = crate::math::sin_cos(th + half);
    (
        Vec2::new(p.x + chord * c, p.y + chord * s),
        wrap_angle(th + 2.0 * half),
    )
}

/// The unit vector `(cos a, sin a)`.
#[inline]
fn unit(a: Real) -> Vec2 {
    let (s, c) = crate::math::sin_cos(a);
    Vec2::new(c, s)
}

/// The angle of a unit vector, rad in [-pi, pi).
#[inline]
fn angle_of(d: Vec2) -> Real {
    wrap_angle(crate::math::atan2(d.y, d.x))
}

impl Sim {
    /// A trial over `world` (its start poses give the swarm size), drawing sensor noise and
    /// per-robot odometry factors from `noise` (the trial's noise stream).
    pub fn new(mut world: World, params: SimParams, mut noise: Rng) -> Sim {
        let needed = params
            .camera_range
            .max(params.rab_range)
            .max(params.robot_radius + params.proximity_range)
            + 0.05;
        if world.index.margin < needed {
            world.reindex_for(&params);
        }
        let n = world.starts.len();
        let base = params.wheel_distance;
        let mut lanes = vec![MotionLanes::new(base); n.div_ceil(LANES)];
        // Factors stay positive: e is capped at 0.9.
        let e = params.odometry_error.min(0.9);
        if e > 0.0 {
            for r in 0..n {
                let (m, k) = (&mut lanes[r / LANES], r % LANES);
                m.k_left[k] = 1.0 + e * (2.0 * noise.random::<Real>() - 1.0);
                m.k_right[k] = 1.0 + e * (2.0 * noise.random::<Real>() - 1.0);
                m.k_base[k] = 1.0 + e * (2.0 * noise.random::<Real>() - 1.0);
                m.base[k] = base * m.k_base[k];
            }
        }
        // NOTE: the robot grid serves the neighbour pass: messages (within the radio range),
        // IR candidates and contact pairs (nearer). Cells at least that range keep every
        // neighbour within the 3 x 3 block around a robot. When the static grid's cells are
        // large enough (the e-puck's ranges), the robot grid takes its cells, so the cell a
        // robot is binned into also indexes the static lists (one cell computation per
        // robot and tick). Otherwise (a longer radio range) cells of the range, or larger
        // for sparse swarms in large arenas (about 8 cells per robot: a full rebuild and
        // moves across rows cost O(cells)). The choice changes no result: the neighbour
        // pass's outputs are put in canonical order (see `sense`).
        let range = near_range(&params).max(params.rab_range);
        let static_dims = world.index.dims;
        let dims = if range <= static_dims.cell {
            static_dims
        } else {
            let area = world.size.x.max(range) * world.size.y.max(range);
            let cell = range.max((area / (8.0 * n.max(1) as Real)).sqrt());
            GridDims::new(Vec2::ZERO, world.size, cell)
        };
        let shared_cells = dims == static_dims;
        let sensors = SensorFrame::new(n);
        Sim {
            lanes,
            drive: Drive::new(&params, params.tick_seconds()),
            pos: world.starts.iter().map(|s| s.pos).collect(),
            dir: world.starts.iter().map(|s| unit(s.heading)).collect(),
            prev_pos: vec![Vec2::ZERO; n],
            odo: vec![Odometry::default(); n],
            outbox: vec![None; n],
            senders: 0,
            sensors,
            act: ActuatorFrame::new(n),
            grid: RobotGrid::new(dims, n),
            shared_cells,
            reach: reach_lists(&world, &params),
            pairs: Vec::with_capacity(n * 4),
            metrics: vec![RobotMetrics::new(params.ticks_per_second); n],
            was_gateway: vec![false; n],
            pinned: vec![0; n],
            touched: vec![0; n],
            listed: vec![0; n],
            visit: Vec::with_capacity(n),
            touched_list: Vec::with_capacity(n),
            steps: vec![0.0; n],
            clear: vec![false; n],
            last_room: vec![None; n],
            last_min: vec![NO_ROOM.min; n],
            last_max: vec![NO_ROOM.max; n],
            near: vec![Near::default(); n],
            close: vec![Near::default(); n],
            scratch: Box::default(),
            world,
            params,
            noise,
            tick: 0,
            n,
            contact_rounds: 0,
            reads: Reads::ALL,
            found_count: 0,
            on_target_count: 0,
            on_target: vec![false; n],
        }
    }

    /// Limits the sensor work to what the controller reads (see [`Reads`]); from the next step.
    pub fn set_reads(&mut self, reads: Reads) {
        self.reads = reads;
    }
    /// What the simulator computes for the controller.
    pub fn reads(&self) -> Reads {
        self.reads
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.n
    }
    /// Ticks simulated so far (the tick the next step will be).
    pub fn tick(&self) -> u64 {
        self.tick
    }
    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }
    /// Robot `r`'s true pose.
    pub fn pose(&self, r: usize) -> Pose {
        Pose {
            pos: self.pos[r],
            heading: angle_of(self.dir[r]),
        }
    }
    /// True positions, m.
    pub fn positions(&self) -> &[Vec2] {
        &self.pos
    }
    /// True unit heading vectors `(cos, sin)`.
    pub fn directions(&self) -> &[Vec2] {
        &self.dir
    }
    /// Robot `r`'s dead-reckoned pose, in the robot's start frame (origin at its start
    /// position, x along its start heading); the start pose when odometry is not read
    /// ([`Reads::odometry`]).
    pub fn odometry(&self, r: usize) -> Odometry {
        self.odo[r]
    }
    /// Robot `r`'s true (left, right, wheelbase) factors.
    pub fn odometry_factors(&self, r: usize) -> (Real, Real, Real) {
        let (m, k) = (&self.lanes[r / LANES], r % LANES);
        (m.k_left[k], m.k_right[k], m.k_base[k])
    }
    /// The frame sensed on the last step.
    pub fn sensors(&self) -> &SensorFrame {
        &self.sensors
    }
    /// The commands of the last step.
    pub fn actuators(&self) -> &ActuatorFrame {
        &self.act
    }
    /// Metrics so far.
    pub fn metrics(&self) -> &[RobotMetrics] {
        &self.metrics
    }
    /// Contact-resolution rounds run so far, summed over ticks (a cost diagnostic).
    pub fn contact_rounds(&self) -> u64 {
        self.contact_rounds
    }
    /// Places robot `r` (tests and scene set-up); odometry is not touched.
    pub fn set_pose(&mut self, r: usize, pose: Pose) {
        self.pos[r] = pose.pos;
        self.dir[r] = unit(wrap_angle(pose.heading));
        self.lanes[r / LANES].set_velocity(r % LANES, BodyVelocity::default());
    }

    /// Heap bytes held by the trial's per-robot buffers (excluding the world).
    pub fn heap_bytes(&self) -> usize {
        let s = &self.sensors;
        let a = &self.act;
        let v = |cap: usize, sz: usize| cap * sz;
        let metrics: usize = self
            .metrics
            .iter()
            .map(|m| m.rooms.capacity() * size_of::<(u32, RoomId)>())
            .sum();
        v(self.pos.capacity(), 8)
            + v(self.dir.capacity(), 8)
            + v(self.prev_pos.capacity(), 8)
            + v(self.lanes.capacity(), size_of::<MotionLanes>())
            + v(self.odo.capacity(), size_of::<Odometry>())
            + v(self.outbox.capacity(), size_of::<Option<Payload>>())
            + s.heap_bytes()
            + v(a.left.capacity() + a.right.capacity(), 4)
            + v(a.broadcast.capacity(), size_of::<Option<Payload>>())
            + a.knows.capacity()
            + v(a.behaviour.capacity() + a.estimate.capacity(), 2)
            + v(
                self.near.capacity() + self.close.capacity(),
                size_of::<Near>(),
            )
            + self.grid.heap_bytes()
            + self.reach.heap_bytes()
            + v(self.pairs.capacity(), 8)
            + v(self.metrics.capacity(), size_of::<RobotMetrics>())
            + metrics
            + self.was_gateway.capacity() * 4
            + v(
                self.pinned.capacity() + self.touched.capacity() + self.listed.capacity(),
                8,
            )
            + v(
                self.visit.capacity() + self.touched_list.capacity() + self.steps.capacity(),
                4,
            )
            + v(self.last_room.capacity(), size_of::<Option<RoomId>>())
            + v(
                self.last_min.capacity() + self.last_max.capacity(),
                size_of::<Vec2>(),
            )
            + self.on_target.capacity()
    }

    /// Simulates one tick with controller `c`.
    pub fn step<C: Controller>(&mut self, c: &mut C) {
        self.step_impl::<C, _, false>(c, &mut |_: &TraceRow| {});
    }

    /// Simulates one tick and reports one [`TraceRow`] per robot to `sink` (robot order).
    pub fn step_traced<C: Controller>(&mut self, c: &mut C, sink: &mut impl FnMut(&TraceRow)) {
        self.step_impl::<C, _, true>(c, sink);
    }

    /// Steps until `stop` holds or `max_ticks` ticks have been simulated in total.
    pub fn run<C: Controller>(
        &mut self,
        c: &mut C,
        stop: StopRule,
        max_ticks: u64,
    ) -> TrialOutcome {
        let mut completed = false;
        while self.tick < max_ticks {
            self.step(c);
            if self.stop_met(stop) {
                completed = true;
                break;
            }
        }
        self.outcome(completed)
    }

    /// The outcome so far.
    pub fn outcome(&self, completed: bool) -> TrialOutcome {
        TrialOutcome {
            ticks: self.tick,
            completed,
            metrics: self.metrics.clone(),
            ticks_per_second: self.params.ticks_per_second,
        }
    }

    /// Whether `stop` holds after the last step.
    pub fn stop_met(&self, stop: StopRule) -> bool {
        match stop {
            StopRule::FirstFound => self.found_count > 0,
            StopRule::AllFound => self.found_count == self.n,
            StopRule::Aggregated(k) => self.on_target_count >= k as usize,
            StopRule::Gathered(k) => self.gathered(k as usize),
        }
    }

    /// Whether at least `k` robots are on the target or within range-and-bearing range of a
    /// robot on it ([`StopRule::Gathered`]), at the positions the sensors read this tick.
    fn gathered(&self, k: usize) -> bool {
        if self.on_target_count == 0 {
            return k == 0;
        }
        if self.on_target_count >= k {
            return true;
        }
        let n = self.n;
        let (pos, on) = (&self.prev_pos[..n], &self.on_target[..n]);
        let rab2 = self.params.rab_range * self.params.rab_range;
        let linked =
            |j: usize| on[j] || (0..n).any(|i| on[i] && (pos[i] - pos[j]).length_squared() < rab2);
        (0..n).filter(|&j| linked(j)).take(k).count() >= k
    }

    fn step_impl<C: Controller, S: FnMut(&TraceRow), const TRACE: bool>(
        &mut self,
        c: &mut C,
        sink: &mut S,
    ) {
        // NOTE: one robot has no neighbours: no grid, no neighbour pass (see `sense`).
        if self.n > 1 {
            self.grid.rebuild(&self.pos);
        }
        self.sense();
        c.step(&self.sensors, &mut self.act);
        // NOTE: the motion model is chosen once per tick, so that the per-robot loops have no
        // branch on it and index the ARGoS state (empty for the arc) without a bounds check.
        if self.params.motion == Motion::Argos {
            self.move_robots::<S, TRACE, true>(sink);
        } else {
            self.move_robots::<S, TRACE, false>(sink);
        }
        self.tick += 1;
    }

    /// The motion half of [`Sim::step_impl`]: the commands' clamp and counters, the moves of
    /// motion model `ARGOS` (ARGoS's substeps, or the exact arc), the contacts, and the
    /// distance metric.
    ///
    /// NOTE: two passes over the robots: the bookkeeping one robot at a time (counters, trace
    /// rows, odometry, messages), then the motion [`LANES`] robots at a time
    /// ([`argos_step_lanes`], [`arc_step_lanes`]: the commands clamped and scaled, the step,
    /// lane for lane the scalar step's bits).
    #[inline(always)]
    fn move_robots<S: FnMut(&TraceRow), const TRACE: bool, const ARGOS: bool>(
        &mut self,
        sink: &mut S,
    ) {
        let tick = self.tick;
        let max = self.params.max_wheel_speed;
        let dt = self.params.tick_seconds();
        let base = self.params.wheel_distance;
        // NOTE: every per-robot array cut to `n` first, so that the loops index them without
        // a bounds check each.
        let n = self.n;
        let odometry = self.reads.odometry;
        let act = &self.act;
        let (left, right, knows) = (&act.left[..n], &act.right[..n], &act.knows[..n]);
        let (behaviour, estimate, broadcast) =
            (&act.behaviour[..n], &act.estimate[..n], &act.broadcast[..n]);
        // `f32::clamp`'s check of its bounds, once (the same panic, before the loop).
        let lo = -max;
        assert!(lo <= max, "max_wheel_speed {max} is not a speed");
        // (`v.clamp(-max, max)`'s two comparisons for a finite `v`, with its bounds checked
        // above.)
        let clamp = |v: Real| {
            if v.is_finite() {
                let v = if v < lo { lo } else { v };
                if v > max { max } else { v }
            } else {
                0.0
            }
        };
        let (pos, dir) = (&self.pos[..n], &self.dir[..n]);
        let (odo, outbox, metrics) = (
            &mut self.odo[..n],
            &mut self.outbox[..n],
            &mut self.metrics[..n],
        );
        // NOTE: the outbox holds as many messages as robots broadcast last tick (`senders`):
        // without any, only the new broadcasts need copying (most graphs never broadcast).
        let held = self.senders > 0;
        let mut senders = 0;
        for r in 0..n {
            if knows[r] && metrics[r].learn_tick.is_none() {
                metrics[r].learn_tick = Some(tick);
            }
            metrics[r].count_behaviour(behaviour[r]);
            if TRACE {
                sink(&TraceRow {
                    tick,
                    robot: RobotId(r as u32),
                    x: pos[r].x,
                    y: pos[r].y,
                    heading: angle_of(dir[r]),
                    left: clamp(left[r]),
                    right: clamp(right[r]),
                    behaviour: behaviour[r],
                    estimate: estimate[r],
                });
            }
            let b = &broadcast[r];
            if b.is_some() || (held && outbox[r].is_some()) {
                outbox[r] = *b;
            }
            senders += b.is_some() as usize;
        }
        self.senders = senders;
        // NOTE: dead reckoning integrates the commands with the nominal geometry (the true
        // motion below scales them). Encoders count commanded wheel turns, so contacts (wheel
        // slip) also make odometry drift.
        if odometry {
            for r in 0..n {
                let (vl, vr) = (clamp(left[r]), clamp(right[r]));
                let o = odo[r];
                let (q, oth) = integrate(Vec2::new(o.x, o.y), o.heading, vl, vr, base, dt);
                odo[r] = Odometry {
                    x: q.x,
                    y: q.y,
                    heading: oth,
                };
            }
        }

        // NOTE: the true motion uses the robot's scaled geometry (wheel diameters and
        // wheelbase times their factors).
        let (pos, dir, prev_pos) = (
            &mut self.pos[..n],
            &mut self.dir[..n],
            &mut self.prev_pos[..n],
        );
        let (lo, max) = (Lanes::splat(lo), Lanes::splat(max));
        let free2 = Lanes::splat(free_move2(&self.params));
        let drive = &self.drive;
        let (clear, steps) = (&self.clear[..n], &mut self.steps[..n]);
        // The first contact round's robots (see `resolve_contacts`): those that sensed static
        // geometry near them, and those that moved far.
        let visit = &mut self.visit;
        visit.clear();
        let lanes = |s: &[Real]| Lanes::new(s.try_into().unwrap());
        let first = n / LANES * LANES;
        let (full, tail) = self.lanes.split_at_mut(first / LANES);
        for (g, ((((m, (p, d)), q), (l, r)), (c, st))) in full
            .iter_mut()
            .zip(pos.chunks_exact_mut(LANES).zip(dir.chunks_exact_mut(LANES)))
            .zip(prev_pos.chunks_exact_mut(LANES))
            .zip(left.chunks_exact(LANES).zip(right.chunks_exact(LANES)))
            .zip(clear.chunks_exact(LANES).zip(steps.chunks_exact_mut(LANES)))
            .enumerate()
        {
            let p: &mut [Vec2; LANES] = p.try_into().unwrap();
            q.copy_from_slice(p);
            let (vl, vr) = (
                clamp_lanes(lanes(l), lo, max),
                clamp_lanes(lanes(r), lo, max),
            );
            let moved = step_lanes::<ARGOS>(p, d.try_into().unwrap(), m, vl, vr, dt, drive);
            let near = step_lengths(moved, free2, st.try_into().unwrap())
                | near_static(c.try_into().unwrap());
            if near != 0 {
                push_lanes(visit, g * LANES, near);
            }
        }
        // The last robots (fewer than `LANES`) in lanes padded with robots at rest.
        let rest = n - first;
        if let Some(m) = tail.first_mut()
            && rest > 0
        {
            let (mut p, mut d) = ([Vec2::ZERO; LANES], [Vec2::X; LANES]);
            let (mut l, mut r) = ([0.0; LANES], [0.0; LANES]);
            let (mut c, mut st) = ([true; LANES], [0.0; LANES]);
            for i in 0..rest {
                (p[i], d[i]) = (pos[first + i], dir[first + i]);
                (l[i], r[i]) = (left[first + i], right[first + i]);
                c[i] = clear[first + i];
            }
            let (vl, vr) = (
                clamp_lanes(Lanes::new(l), lo, max),
                clamp_lanes(Lanes::new(r), lo, max),
            );
            let moved = step_lanes::<ARGOS>(&mut p, &mut d, m, vl, vr, dt, drive);
            let near = step_lengths(moved, free2, &mut st) | near_static(&c);
            for i in 0..rest {
                prev_pos[first + i] = pos[first + i];
                (pos[first + i], dir[first + i]) = (p[i], d[i]);
                steps[first + i] = st[i];
            }
            push_lanes(visit, first, near & ((1 << rest) - 1));
        }

        self.resolve_contacts();
        // The robots contacts moved: the velocity into the contact is lost (ARGoS), and the
        // step is measured again.
        for &r in &self.touched_list {
            let r = r as usize;
            if ARGOS {
                let b = &mut self.lanes[r / LANES];
                let mut v = b.velocity(r % LANES);
                absorb_contact(&mut v, self.pos[r] - b.free_pos(r % LANES));
                b.set_velocity(r % LANES, v);
            }
            self.steps[r] = (self.pos[r] - self.prev_pos[r]).length();
        }
        for (m, s) in self.metrics.iter_mut().zip(&self.steps) {
            m.distance += *s as f64;
        }
    }

    /// Fills the sensor frame for every robot and updates the sensed metrics.
    fn sense(&mut self) {
        if self.n == 1 {
            self.sense_with::<true>();
        } else {
            self.sense_with::<false>();
        }
    }

    /// [`Sim::sense`]; `SOLO`: the swarm is one robot, which has no neighbours (no robot grid
    /// and no neighbour pass; a separate copy of the loop, so the branch costs the swarm's
    /// loop nothing).
    ///
    /// NOTE: per robot, the neighbour pass lists the robots near it (for the sensors) and its
    /// contact pairs, then every sensor senses it ([`SensorFrame::sense`], the devices'
    /// files), then the metrics read the ground flags.
    fn sense_with<const SOLO: bool>(&mut self) {
        let Sim {
            world,
            params,
            noise,
            tick,
            n,
            pos,
            dir,
            odo,
            outbox,
            senders,
            sensors,
            grid,
            pairs,
            near,
            close,
            scratch,
            metrics,
            was_gateway,
            last_room,
            last_min,
            last_max,
            clear,
            reads,
            shared_cells,
            reach,
            found_count,
            on_target_count,
            on_target: on_target_of,
            ..
        } = self;
        let tick = *tick;
        let radio = *senders > 0;
        // Pairs farther apart than this at the start of a tick cannot touch by its end.
        let contact = contact_range(params);
        let contact2 = contact * contact;
        // The neighbour lists' ranges: IR reach (robot bodies) and contact pairs (`close`), and
        // the radio's range when anybody broadcast (`near`). (The same expressions as the
        // sensors' own tests, so that the lists hold every robot they test, to the last bit.)
        let robot_reach = params.robot_radius + params.proximity_range + params.robot_radius;
        let close2 = (robot_reach * robot_reach).max(contact2);
        let keep2 = if radio {
            close2.max(params.rab_range * params.rab_range)
        } else {
            close2
        };
        let index = &world.index;
        sensors.tick = tick;
        pairs.clear();
        // NOTE: every per-robot array cut to `n` first, so that the loop indexes them by `r`
        // without a bounds check each.
        let n = *n;
        let mut rows = sensors.rows(n);
        let (pos, dir, odo, outbox) = (&pos[..n], &dir[..n], &odo[..n], &outbox[..n]);
        let (metrics, was_gateway) = (&mut metrics[..n], &mut was_gateway[..n]);
        let (last_room, clear) = (&mut last_room[..n], &mut clear[..n]);
        let on_target_of = &mut on_target_of[..n];
        // NOTE: the grid was rebuilt from these positions at the start of the step (not for
        // one robot, `SOLO`, which has no neighbours). Every pair of robots within `keep2` is
        // found once, before the loop ([`RobotGrid::find_links`]); in the loop a robot reads
        // its run of the links, the robots near it in the order the 3 x 3 block around it
        // lists them (by row of cells, then by cell, then by robot).
        if !SOLO {
            grid.find_links(pos, keep2);
        }
        // (Views: the grids' slices held as values across the loop.)
        let cells = index.cells.view();
        let reach = reach.view();
        let robots = grid.view();
        let links = if SOLO { &[] } else { robots.links() };
        let mut next_link = 0;
        // (The noise stream in a local, stored after the loop, so that its state is not
        // reloaded and stored through `self` at every robot.)
        let mut rng = noise.clone();
        // (Flags read once, not at every robot.)
        let (shared_cells, reads) = (*shared_cells && !SOLO, *reads);
        for r in 0..n {
            let p = pos[r];
            let cell = if shared_cells {
                robots.cell(r)
            } else {
                index.dims.index(p)
            };

            // Neighbours: the robots near `r`, and its contact pairs.
            // NOTE: `near` and `close` hold a slot for every robot (at most `n - 1` are near),
            // so the lists are filled without a capacity check per robot. Without a radio
            // every robot near is close.
            let (mut n_near, mut n_close) = (0, 0);
            // (Most robots have no robot near: one test.)
            if links.get(next_link).is_some_and(|l| l.r as usize == r) {
                while let Some(link) = links.get(next_link)
                    && link.r as usize == r
                {
                    next_link += 1;
                    let j = link.j as usize;
                    let d = pos[j] - p;
                    let d2 = d.length_squared();
                    // (Always true: the pair's squared distance, the same bits either way.)
                    if d2 < keep2 {
                        let nb = Near { j, d, d2 };
                        near[n_near] = nb;
                        n_near += 1;
                        if radio && d2 < close2 {
                            close[n_close] = nb;
                            n_close += 1;
                        }
                    }
                }
                // NOTE: the grid visits robots by cell; contact pairs are put in order of the
                // other robot (and messages by sender), so no result depends on the grid's
                // cells.
                let close = if radio {
                    &close[..n_close]
                } else {
                    &near[..n_near]
                };
                let pairs_start = pairs.len();
                for nb in close {
                    if nb.j > r && nb.d2 < contact2 {
                        pairs.push((r as u32, nb.j as u32));
                    }
                }
                let new_pairs = &mut pairs[pairs_start..];
                if new_pairs.len() > 1 {
                    new_pairs.sort_unstable();
                }
            }
            let near = &near[..n_near];
            let close = if radio { &close[..n_close] } else { near };

            let [walls, cylinders, paint] = cells.get(cell);
            let (reach_walls, reach_cylinders) = reach.get(cell);
            let here = Here {
                r,
                tick,
                pos: p,
                dir: dir[r],
                walls,
                cylinders,
                paint,
                reach_walls,
                reach_cylinders,
                near,
                close,
                positions: pos,
                outbox,
                radio,
                odometry: odo,
                world,
                params,
                reads,
            };
            let mut sensed = Sensed::default();
            rows.sense(&here, &mut sensed, &mut rng, scratch);
            clear[r] = sensed.clear;
        }
        *noise = rng;
        // Metrics seen from the sensor readings: a pass of its own over the ground flags
        // (the `on_target` and `on_gateway` columns hold every robot's `Sensed` flags).
        let (on_target, on_gateway) = (&sensors.on_target[..n], &sensors.on_gateway[..n]);
        on_target_of.copy_from_slice(on_target);
        *on_target_count = on_target.iter().filter(|&&t| t).count();
        *found_count += sensed_metrics(
            tick,
            world,
            pos,
            on_target,
            on_gateway,
            SensedMetrics {
                metrics,
                was_gateway,
                last_room,
                last_min,
                last_max,
            },
        );
    }

    /// Separates overlapping bodies by position projection.
    ///
    /// NOTE: each round (until nothing overlaps by more than `CONTACT_SLOP` and no robot
    /// touched static geometry, at most `contact_iterations` rounds) first separates every
    /// overlapping robot pair along the centre line (Gauss-Seidel, pairs in ascending order;
    /// split evenly, or mostly on the free robot when the other has been pushed by a wall or
    /// cylinder this tick), then projects every robot out of walls and cylinders. Static
    /// obstacles go last, so after the step no robot overlaps a wall or cylinder (up to float
    /// rounding, about 1e-6 m) unless two static bodies leave it less room than its diameter.
    /// Robot-robot overlap is removed up to `CONTACT_SLOP` except in jams that need more
    /// rounds than the cap (see the property test for the bound measured under random
    /// driving).
    fn resolve_contacts(&mut self) {
        let r0 = self.params.robot_radius;
        let two_r2 = (2.0 * r0) * (2.0 * r0);
        let free2 = free_move2(&self.params);
        let n = self.n;
        let stamp = self.tick + 1;
        let Sim {
            world,
            params,
            pos,
            prev_pos,
            clear,
            pairs,
            pinned,
            touched,
            listed,
            visit,
            touched_list,
            contact_rounds,
            ..
        } = self;
        let (pos, prev_pos, clear) = (&mut pos[..n], &prev_pos[..n], &clear[..n]);
        let (pinned, touched, listed) = (&mut pinned[..n], &mut touched[..n], &mut listed[..n]);
        touched_list.clear();
        let mut touch = |r: usize, touched_list: &mut Vec<u32>| {
            if touched[r] != stamp {
                touched[r] = stamp;
                touched_list.push(r as u32);
            }
        };
        // NOTE: a robot that saw no wall or cylinder within IR reach (`r0 + proximity_range`)
        // when sensing, and has moved less than `proximity_range` since (less a margin for
        // rounding), is still more than `r0` from all of them: projecting it would leave it
        // where it is, so it is skipped. Results are the same as projecting every robot. So
        // the first round visits the robots that sensed static geometry near them, those that
        // moved far in the motion step (the motion pass lists both in `visit`) and those the
        // round's pairs move; later rounds the robots their pairs move (every other robot's
        // projection would not move it). Each robot is visited at most once a round
        // (`listed`).
        for _ in 0..params.contact_iterations.max(1) {
            *contact_rounds += 1;
            let round = *contact_rounds;
            for &r in visit.iter() {
                listed[r as usize] = round;
            }
            let mut worst: Real = 0.0;
            for &(i, j) in pairs.iter() {
                let (i, j) = (i as usize, j as usize);
                let d = pos[j] - pos[i];
                let d2 = d.length_squared();
                if d2 < two_r2 {
                    let dist = d2.sqrt();
                    let nrm = if dist > 1e-9 {
                        d / dist
                    } else {
                        FALLBACK_NORMAL
                    };
                    let push = 2.0 * r0 - dist;
                    worst = worst.max(push);
                    // A robot pressed against static geometry yields less (it acts as a
                    // heavier body), so crowds flow away from walls; it still yields a
                    // little, so a robot wedged between two pinned ones can get free.
                    let share_i = match (pinned[i] == stamp, pinned[j] == stamp) {
                        (true, false) => PINNED_SHARE,
                        (false, true) => 1.0 - PINNED_SHARE,
                        _ => 0.5,
                    };
                    pos[i] -= nrm * (push * share_i);
                    pos[j] += nrm * (push * (1.0 - share_i));
                    for k in [i, j] {
                        if listed[k] != round {
                            listed[k] = round;
                            visit.push(k as u32);
                        }
                        touch(k, touched_list);
                    }
                }
            }
            let mut pushed = false;
            for &r in visit.iter() {
                let r = r as usize;
                if clear[r] && (pos[r] - prev_pos[r]).length_squared() < free2 {
                    continue;
                }
                let p = project_out_static(world, pos[r], r0);
                if p != pos[r] {
                    pinned[r] = stamp;
                    pos[r] = p;
                    pushed = true;
                    touch(r, touched_list);
                }
            }
            if worst <= CONTACT_SLOP && !pushed {
                break;
            }
            visit.clear();
        }
    }
}

/// The per-robot metrics [`sensed_metrics`] updates.
struct SensedMetrics<'a> {
    metrics: &'a mut [RobotMetrics],
    was_gateway: &'a mut [bool],
    last_room: &'a mut [Option<RoomId>],
    last_min: &'a mut [Vec2],
    last_max: &'a mut [Vec2],
}

/// Robots [`sensed_metrics`] tests as one.
const METRICS_GROUP: usize = 8;

/// The metrics seen from tick `tick`'s ground flags (`on_target`, `on_gateway`, one per
/// robot) and positions: the search time, the gateway runs and crossings, the room history.
/// Returns how many robots found the target for the first time.
///
/// NOTE: a robot off the target and the gateway on this tick and the last, inside its last
/// room's rectangle, changes nothing, and that is most robots on most ticks. So the pass
/// tests [`METRICS_GROUP`] robots at a time ([`busy`]: the flags `|`-ed as bytes, the
/// rectangles' comparisons as vectors), and only the robots of a busy group are tested one
/// by one and updated ([`sensed_metrics_of`]), in robot order (each robot's metrics are its
/// own, so the order changes nothing).
#[inline(never)]
fn sensed_metrics(
    tick: u64,
    world: &World,
    pos: &[Vec2],
    on_target: &[bool],
    on_gateway: &[bool],
    m: SensedMetrics,
) -> usize {
    const G: usize = METRICS_GROUP;
    let SensedMetrics {
        metrics,
        was_gateway,
        last_room,
        last_min,
        last_max,
    } = m;
    let n = pos.len();
    let (on_target, on_gateway) = (&on_target[..n], &on_gateway[..n]);
    let (metrics, was_gateway) = (&mut metrics[..n], &mut was_gateway[..n]);
    let (last_room, last_min, last_max) =
        (&mut last_room[..n], &mut last_min[..n], &mut last_max[..n]);
    let mut cols = SensedMetrics {
        metrics,
        was_gateway,
        last_room,
        last_min,
        last_max,
    };
    let mut found = 0;
    let mut first = 0;
    while first < n {
        // (A whole group tested as one; the robots after the last whole group one by one.)
        let end = if first + G <= n { first + G } else { n };
        if end - first == G {
            let group = first..end;
            let (p, lo, hi) = (
                &pos[group.clone()],
                &cols.last_min[group.clone()],
                &cols.last_max[group.clone()],
            );
            let (t, g, w) = (
                &on_target[group.clone()],
                &on_gateway[group.clone()],
                &cols.was_gateway[group],
            );
            if !busy::<G>(
                p.try_into().unwrap(),
                lo.try_into().unwrap(),
                hi.try_into().unwrap(),
                [
                    t.try_into().unwrap(),
                    g.try_into().unwrap(),
                    w.try_into().unwrap(),
                ],
            ) {
                first = end;
                continue;
            }
        }
        for r in first..end {
            let flags = [[on_target[r]], [on_gateway[r]], [cols.was_gateway[r]]];
            if busy::<1>(
                &[pos[r]],
                &[cols.last_min[r]],
                &[cols.last_max[r]],
                [&flags[0], &flags[1], &flags[2]],
            ) {
                found += sensed_metrics_of(
                    r,
                    tick,
                    world,
                    pos[r],
                    (on_target[r], on_gateway[r]),
                    &mut cols,
                );
            }
        }
        first = end;
    }
    found
}

/// Whether any of `K` robots at `p` has metrics to update: a flag set (on the target, on the
/// gateway, on the gateway on the last tick) or a position outside its last room's
/// rectangle (`min`, `max`; a NaN coordinate is outside).
///
/// NOTE: `|` and `&` rather than `||` and `&&`, so that the `K` robots' comparisons are
/// vector operations without a branch each.
#[inline(always)]
fn busy<const K: usize>(
    p: &[Vec2; K],
    min: &[Vec2; K],
    max: &[Vec2; K],
    flags: [&[bool; K]; 3],
) -> bool {
    let mut busy = false;
    for k in 0..K {
        let inside = (p[k].x >= min[k].x)
            & (p[k].y >= min[k].y)
            & (p[k].x <= max[k].x)
            & (p[k].y <= max[k].y);
        busy |= flags[0][k] | flags[1][k] | flags[2][k] | !inside;
    }
    busy
}

/// [`sensed_metrics`] of robot `r` at `p`; 1 when it found the target for the first time.
#[inline(never)]
fn sensed_metrics_of(
    r: usize,
    tick: u64,
    world: &World,
    p: Vec2,
    (on_target, on_gateway): (bool, bool),
    cols: &mut SensedMetrics,
) -> usize {
    let SensedMetrics {
        metrics,
        was_gateway,
        last_room,
        last_min,
        last_max,
    } = cols;
    let mut found = 0;
    let m = &mut metrics[r];
    if on_target && m.search_tick.is_none() {
        m.search_tick = Some(tick);
        found += 1;
    }
    // NOTE: off the gateway on this tick and the last, the run is 0 already (it starts at 0
    // and every tick off the gateway ends with it at 0) and nothing else changes: only a
    // robot on the gateway now or just before does any work.
    if on_gateway || was_gateway[r] {
        if on_gateway && !was_gateway[r] && tick > 0 {
            m.gateway_crossings += 1;
        }
        if on_gateway {
            m.gateway_run += 1;
            m.longest_gateway_ticks = m.longest_gateway_ticks.max(m.gateway_run);
        } else {
            m.gateway_run = 0;
        }
        was_gateway[r] = on_gateway;
    }
    // NOTE: while the robot is inside its last room's rectangle (`NO_ROOM` contains no
    // point) its room is the last one: nothing changes. Else the room it is in.
    // (`Rect::contains`, its four comparisons without a branch each.)
    if !(p.cmpge(last_min[r]) & p.cmple(last_max[r])).all()
        && let Some(id) = world.room_at(p)
        && last_room[r] != Some(id)
    {
        m.rooms.push((tick.min(u32::MAX as u64) as u32, id));
        last_room[r] = Some(id);
        let rect = world.rooms[id.0 as usize].rect;
        (last_min[r], last_max[r]) = (rect.min, rect.max);
    }
    found
}

/// The square of how far a robot that sensed no static geometry within IR reach can move
/// and still be sure to touch none (`proximity_range` less a margin for rounding), m^2.
fn free_move2(params: &SimParams) -> Real {
    let free = (params.proximity_range - 1e-3).max(0.0);
    free * free
}

/// The lengths of the steps `moved` (`[x, y]` lanes before, then after) into `lengths`
/// (`(p - q).length()` for each); returns the lanes whose step is at least the square root
/// of `free2` (bit `k` for lane `k`; see [`free_move2`]).
#[inline(always)]
fn step_lengths([px, py, qx, qy]: [Lanes; 4], free2: Lanes, lengths: &mut [Real; LANES]) -> u32 {
    let (x, y) = (qx - px, qy - py);
    let d2 = x * x + y * y;
    *lengths = d2.sqrt().to_array();
    !d2.simd_lt(free2).to_bitmask() & ((1 << LANES) - 1)
}

/// The lanes (bit `k` for lane `k`) of the robots that sensed static geometry near them (not
/// `clear`).
#[inline(always)]
fn near_static(clear: &[bool; LANES]) -> u32 {
    let mut bits = 0;
    for (k, &c) in clear.iter().enumerate() {
        bits |= u32::from(!c) << k;
    }
    bits
}

/// Appends to `list` robot `first + k` for every bit `k` of `lanes`.
#[inline]
fn push_lanes(list: &mut Vec<u32>, first: usize, mut lanes: u32) {
    while lanes != 0 {
        list.push((first + lanes.trailing_zeros() as usize) as u32);
        lanes &= lanes - 1;
    }
}

/// Moves a disc of radius `r` centred at `p` out of every wall and cylinder near it.
fn project_out_static(world: &World, mut p: Vec2, r: Real) -> Vec2 {
    if !p.is_finite() {
        return p;
    }
    let cell = world.index.dims.index(p);
    for &w in world.index.walls.get(cell) {
        let b = &world.walls[w as usize];
        let q = p.clamp(b.mins, b.maxs);
        let d = p - q;
        let d2 = d.length_squared();
        if d2 >= r * r {
            continue;
        }
        if d2 > 0.0 {
            p = q + d * (r / d2.sqrt());
        } else {
            // Centre inside the box: leave through the nearest face.
            let faces = [
                p.x - b.mins.x,
                b.maxs.x - p.x,
                p.y - b.mins.y,
                b.maxs.y - p.y,
            ];
            let mut best = 0;
            for (k, f) in faces.iter().enumerate() {
                if *f < faces[best] {
                    best = k;
                }
            }
            match best {
                0 => p.x = b.mins.x - r,
                1 => p.x = b.maxs.x + r,
                2 => p.y = b.mins.y - r,
                _ => p.y = b.maxs.y + r,
            }
        }
    }
    for &k in world.index.cylinders.get(cell) {
        let cy = &world.cylinders[k as usize];
        let d = p - cy.center;
        let lim = cy.radius + r;
        let d2 = d.length_squared();
        if d2 < lim * lim {
            let dist = d2.sqrt();
            let nrm = if dist > 1e-9 {
                d / dist
            } else {
                FALLBACK_NORMAL
            };
            p = cy.center + nrm * lim;
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::motion::{integrate_dir, turn_sin_cos};

    #[test]
    fn integrate_matches_arc() {
        // Pure rotation in place.
        let (p, th) = integrate(Vec2::ZERO, 0.0, -0.1, 0.1, 0.053, 0.1);
        assert!(p.length() < 1e-7);
        assert!((th - 0.2 / 0.053 * 0.1).abs() < 1e-6);
        // Arc: radius R = v / w.
        let (vl, vr, b) = (0.1, 0.2, 0.053);
        let v = 0.15;
        let w = 0.1 / b;
        let (p, _) = integrate(Vec2::ZERO, 0.0, vl, vr, b, 0.1);
        let ex = v / w * (w * 0.1).sin();
        let ey = v / w * (1.0 - (w * 0.1).cos());
        assert!(
            (p.x - ex).abs() < 1e-6 && (p.y - ey).abs() < 1e-6,
            "{p:?} vs {ex},{ey}"
        );
    }

    #[test]
    fn turn_sin_cos_matches_libm() {
        // Through the polynomial's range and past it (libm there).
        let mut worst: f64 = 0.0;
        for k in -20_000..=20_000 {
            let x = k as Real * 1e-4;
            let (s, c) = turn_sin_cos(x);
            let (xs, xc) = (f64::from(x).sin(), f64::from(x).cos());
            worst = worst
                .max((f64::from(s) - xs).abs())
                .max((f64::from(c) - xc).abs());
        }
        // Within a few units of f32 rounding (6e-8 near 1).
        assert!(worst < 2e-7, "{worst}");
    }

    #[test]
    fn heading_vector_follows_the_angle() {
        // The same commands integrated with the heading as an angle and as a vector: after
        // 100000 ticks of mixed turning the two stay within rounding of each other, and the
        // vector keeps unit length (measured: 1.8e-5 rad and 2.5e-5 m apart).
        let mut rng = crate::rng::derive(11, &[3]);
        let (mut pa, mut th) = (Vec2::ZERO, 0.3);
        let (mut pv, mut d) = (Vec2::ZERO, unit(0.3));
        for _ in 0..100_000 {
            let vl = 0.2 * (2.0 * rng.random::<Real>() - 1.0);
            let vr = 0.2 * (2.0 * rng.random::<Real>() - 1.0);
            (pa, th) = integrate(pa, th, vl, vr, 0.053, 0.1);
            (pv, d) = integrate_dir(pv, d, vl, vr, 0.053, 0.1);
            assert!((d.length() - 1.0).abs() < 1e-6, "{d:?}");
        }
        let turn = wrap_angle(angle_of(d) - th).abs();
        assert!(turn < 2e-4, "heading apart by {turn} rad");
        assert!(pa.distance(pv) < 1e-3, "{pa:?} vs {pv:?}");
        // One tick from the same state agrees to rounding.
        let (p1, t1) = integrate(Vec2::ZERO, 1.0, 0.05, 0.2, 0.053, 0.1);
        let (q1, d1) = integrate_dir(Vec2::ZERO, unit(1.0), 0.05, 0.2, 0.053, 0.1);
        assert!(p1.distance(q1) < 1e-7 && (angle_of(d1) - t1).abs() < 1e-6);
    }

    #[test]
    fn the_metrics_pass_is_the_per_robot_update_bit_for_bit() {
        // `sensed_metrics` against the update the sense loop made robot by robot (kept here
        // as it was): random ground flags and positions (inside rooms, in the doorways,
        // outside the arena, NaN) over many ticks, every metric and the per-robot state
        // compared after each tick.
        let params = SimParams::default();
        let spec = crate::sim::testing::four_rooms_spec();
        let n = 13;
        let mut world_rng = crate::rng::derive(5, &[crate::rng::stream::WORLD]);
        let world = World::build_with(&spec, n, &params, &mut world_rng).unwrap();
        let mut rng = crate::rng::derive(5, &[21]);
        let fresh = || {
            (
                vec![RobotMetrics::new(10); n],
                vec![false; n],
                vec![None; n],
                vec![NO_ROOM.min; n],
                vec![NO_ROOM.max; n],
            )
        };
        let (mut m_a, mut g_a, mut room_a, mut min_a, mut max_a) = fresh();
        let (mut m_b, mut g_b, mut room_b, _, _) = fresh();
        let mut rect_b = vec![NO_ROOM; n];
        let mut pos: Vec<Vec2> = world.starts.iter().map(|s| s.pos).collect();
        let (mut found_a, mut found_b) = (0, 0);
        for tick in 0..3000u64 {
            let flag = |rng: &mut Rng, p: f64| rng.random_bool(p);
            let on_target: Vec<bool> = (0..n).map(|_| flag(&mut rng, 0.05)).collect();
            let on_gateway: Vec<bool> = (0..n).map(|_| flag(&mut rng, 0.2)).collect();
            for p in pos.iter_mut() {
                match rng.random_range(0..40) {
                    0 => *p = Vec2::new(rng.random::<Real>() * 10.0, rng.random::<Real>() * 10.0),
                    1 => *p = Vec2::new(5.0, 2.5),
                    2 => *p = Vec2::new(-1.0, 11.0),
                    3 => *p = Vec2::new(Real::NAN, 1.0),
                    _ => {
                        *p +=
                            Vec2::new(rng.random::<Real>() - 0.5, rng.random::<Real>() - 0.5) * 0.3
                    }
                }
            }
            found_a += sensed_metrics(
                tick,
                &world,
                &pos,
                &on_target,
                &on_gateway,
                SensedMetrics {
                    metrics: &mut m_a,
                    was_gateway: &mut g_a,
                    last_room: &mut room_a,
                    last_min: &mut min_a,
                    last_max: &mut max_a,
                },
            );
            for r in 0..n {
                let (p, on_target, on_gateway) = (pos[r], on_target[r], on_gateway[r]);
                let m = &mut m_b[r];
                if on_target && m.search_tick.is_none() {
                    m.search_tick = Some(tick);
                    found_b += 1;
                }
                if on_gateway || g_b[r] {
                    if on_gateway && !g_b[r] && tick > 0 {
                        m.gateway_crossings += 1;
                    }
                    if on_gateway {
                        m.gateway_run += 1;
                        m.longest_gateway_ticks = m.longest_gateway_ticks.max(m.gateway_run);
                    } else {
                        m.gateway_run = 0;
                    }
                    g_b[r] = on_gateway;
                }
                let rect = &rect_b[r];
                if !(p.cmpge(rect.min) & p.cmple(rect.max)).all()
                    && let Some(id) = world.room_at(p)
                    && room_b[r] != Some(id)
                {
                    m.rooms.push((tick.min(u32::MAX as u64) as u32, id));
                    room_b[r] = Some(id);
                    rect_b[r] = world.rooms[id.0 as usize].rect;
                }
            }
            assert_eq!(found_a, found_b, "tick {tick}");
            assert_eq!(m_a, m_b, "tick {tick}");
            let rect_a: Vec<Rect> = (0..n)
                .map(|r| Rect {
                    min: min_a[r],
                    max: max_a[r],
                })
                .collect();
            assert_eq!(
                (&g_a, &room_a, &rect_a),
                (&g_b, &room_b, &rect_b),
                "tick {tick}"
            );
        }
        let changes: usize = m_a.iter().map(|m| m.rooms.len()).sum();
        let crossings: u32 = m_a.iter().map(|m| m.gateway_crossings).sum();
        assert!(
            found_a == n && changes > 300 && crossings > 1000,
            "{found_a} {changes} {crossings}"
        );
    }

    #[test]
    fn wrap_angle_range() {
        for a in [-10.0, -3.2, 0.0, 3.2, 10.0, 100.0] {
            let w = wrap_angle(a);
            assert!(
                (-std::f32::consts::PI..std::f32::consts::PI).contains(&w),
                "{a} -> {w}"
            );
            assert!(((a - w) / std::f32::consts::TAU).fract().abs() < 1e-4);
        }
    }
}
