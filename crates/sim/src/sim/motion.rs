//! How the e-puck's body moves in one tick: the exact arc, or ARGoS 3's dynamics2d
//! differential steering ([`Motion`], `sim.motion`).
//!
//! The study ran in ARGoS 3 (3.0.0-beta56) with its 2D dynamics engine. There the wheels do
//! not place the body on an arc: they set the velocity of a kinematic "control body", and two
//! force-limited joints drag the robot's body toward that velocity during the engine's
//! substeps, so the body lags its commands by a few hundredths of a second and walks along the
//! heading it had when the tick began. [`argos_step`] is that step, operation for operation;
//! the exact arc is `integrate_dir` in `engine.rs`. Measured against ARGoS itself (issue 28,
//! finding 6; `docs/motion-model.md`), the arc leaves walls at a shallower angle and stops
//! farther from them, which changes how often a straight walker changes rooms.
//!
//! Every source reference below is to ARGoS 3.0.0-beta56 (`ilpincy/argos3`, tag
//! `3.0.0-beta56`); `dynamics2d/` stands for `src/plugins/simulator/physics_engines/dynamics2d/`
//! and `chipmunk/` for its bundled `chipmunk-physics/` (Chipmunk 6).

use std::ops::{Add, Mul};

use wide::f32x4;

use crate::math::{Real, Vec2};

/// The e-puck's motion model (`sim.motion`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Motion {
    /// The exact arc of a differential drive: each tick the body turns by `w dt` and moves
    /// along the chord of the arc at the commanded speeds, with no inertia (today's default:
    /// the committed results were made with it).
    #[default]
    Arc,
    /// ARGoS 3 dynamics2d differential steering: body velocity carried across ticks, moved
    /// toward the commanded velocity by force- and torque-limited joints in substeps
    /// ([`argos_step`]).
    Argos,
}

impl Motion {
    /// Every model's name as `sim.motion` takes it, in value order (`arc` is 0, `argos` 1:
    /// parameter listings and side-cars hold the number).
    pub const NAMES: [&'static str; 2] = ["arc", "argos"];

    /// The model's name.
    pub fn name(self) -> &'static str {
        Motion::NAMES[self as usize]
    }
    /// The model of a name, or of its number as a parameter value (0 or 1).
    pub fn from_value(value: f64) -> Option<Motion> {
        match value {
            0.0 => Some(Motion::Arc),
            1.0 => Some(Motion::Argos),
            _ => None,
        }
    }
    /// The model called `name`.
    pub fn named(name: &str) -> Option<Motion> {
        match name {
            "arc" => Some(Motion::Arc),
            "argos" => Some(Motion::Argos),
            _ => None,
        }
    }
}

/// The part of a robot's state the ARGoS model carries from tick to tick: its body's linear
/// velocity (world frame, m/s) and angular velocity (rad/s). At rest at the start of a trial,
/// as an ARGoS body is when created.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyVelocity {
    pub v: Vec2,
    pub w: Real,
}

/// The constants of the ARGoS model, from [`crate::sim::SimParams`] (defaults and sources
/// there).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// Substeps per tick, at least 1.
    pub substeps: u32,
    /// Length of a substep, s: `h = dt / substeps`.
    pub h: Real,
    /// Largest change of the linear velocity in one substep, m/s: `F h / m`.
    pub dv: Real,
    /// Largest change of the angular velocity in one substep, rad/s: `T h / I`.
    pub dw: Real,
    /// `dv * dv`, once.
    pub dv2: Real,
    /// `substeps - 1` (at least 1 substep), the substeps left after the first.
    pub rest: Real,
}

impl Drive {
    /// The drive of `params` for ticks of `dt` s.
    pub fn new(params: &crate::sim::SimParams, dt: Real) -> Drive {
        let substeps = params.motion_substeps.max(1);
        let h = dt / substeps as Real;
        let dv = params.max_drive_force * h / params.body_mass;
        Drive {
            substeps,
            h,
            dv,
            dw: params.max_drive_torque * h / params.body_inertia,
            dv2: dv * dv,
            rest: (substeps - 1) as Real,
        }
    }
}

/// One tick of ARGoS 3's dynamics2d differential steering for a body at `p` with unit
/// heading `dir` and body velocity `body` (updated), wheel speeds `vl`, `vr` (m/s) and wheel
/// distance `base` (m), in `drive.substeps` substeps of `drive.h`; returns the new position
/// and unit heading.
///
/// What ARGoS does, per tick (`dynamics2d/dynamics2d_engine.cpp:102-121`, `Update`):
/// 1. The e-puck model sets the target velocity once, before the substeps
///    (`dynamics2d_engine.cpp:106`; `robots/e-puck/simulator/dynamics2d_epuck_model.cpp:89-99`,
///    both wheels 0 sets the target to 0): `w = (vr - vl) / b` and `v (cos a, sin a)` with
///    `v = (vl + vr) / 2` along the body's angle `a` at the start of the tick
///    (`dynamics2d/dynamics2d_differentialsteering_control.cpp:47-51`).
/// 2. Then `iterations` substeps of `h = dt / iterations` (`dynamics2d_engine.cpp:109-114`;
///    default 10, `src/core/simulator/physics_engine/physics_engine.cpp:179,191`), each one
///    `cpSpaceStep` (`chipmunk/src/cpSpaceStep.c:340-450`): first the positions move with
///    the current velocities (`cpSpaceStep.c:363-368`, `cpBody.c:240-249`: `p += v h`,
///    `a += w h`), then the joints move the velocities (`cpSpaceStep.c:402-431`). The linear
///    joint is a pivot between body and control body with `maxBias = 0` and
///    `maxForce = F` (`dynamics2d/dynamics2d_velocity_control.cpp:56-63`); its accumulated
///    impulse is clamped to length `F h` (`chipmunk/src/constraints/cpPivotJoint.c:41,72`,
///    `chipmunk/include/constraints/util.h:30`), so with the control body's infinite mass
///    the velocity moves toward the target by at most `F h / m` (warm starting and the
///    solver's iterations change only how that clamp is reached). The angular joint, a gear
///    joint with `maxForce = T` (`dynamics2d_velocity_control.cpp:65-72`,
///    `chipmunk/src/constraints/cpGearJoint.c:42,68`), moves `w` toward its target by at
///    most `T h / I`. Space damping is 1 and gravity 0 (`chipmunk/src/cpSpace.c:89-92`), so
///    nothing else changes a free body's velocity.
/// 3. The body's velocity is kept for the next tick.
///
/// So the first substep still runs the previous tick's velocity, and the linear velocity
/// (world frame) does not turn with the body within a tick. With the e-puck's constants
/// (`F h / m` = 0.0375 m/s, `T h / I` = 15.3 rad/s per 10 ms substep) the angular velocity
/// reaches its target in one substep and the linear one in up to 11.
///
/// NOTE: the substeps touch only this robot's state. Once a velocity reaches its target it
/// stays there for the rest of the tick, so the remaining substeps are one multiply (the
/// sum of the velocities over the substeps is what moves the body). The heading turns once
/// per tick, by `h` times the sum of the angular velocities (one rotation, no `sin_cos` of a
/// full angle, renormalised as in the arc). Contacts are the engine's: see `Sim::step`.
#[inline]
pub fn argos_step(
    p: Vec2,
    dir: Vec2,
    body: &mut BodyVelocity,
    vl: Real,
    vr: Real,
    base: Real,
    drive: &Drive,
) -> (Vec2, Vec2) {
    let (n, h) = (drive.substeps, drive.h);
    let target_v = dir * (0.5 * (vl + vr));
    let target_w = (vr - vl) / base;
    // NOTE: both loops below have their first substep taken out (`drive.substeps` is at
    // least 1): in most ticks the velocity reaches its target there, and the substeps left
    // are then `drive.rest`, not converted from the count each time. The operations are the
    // loop's, in its order.
    // Linear: sum of the velocities the substeps move with.
    let mut v = body.v;
    let mut sum_v = Vec2::ZERO;
    sum_v += v;
    let d = target_v - v;
    let d2 = d.length_squared();
    if d2 <= drive.dv2 {
        v = target_v;
        sum_v += target_v * drive.rest;
    } else {
        v += d * (drive.dv / d2.sqrt());
        let mut k = 1;
        while k < n {
            sum_v += v;
            k += 1;
            let d = target_v - v;
            let d2 = d.length_squared();
            if d2 <= drive.dv2 {
                v = target_v;
                sum_v += target_v * (n - k) as Real;
                break;
            }
            v += d * (drive.dv / d2.sqrt());
        }
    }
    // Angular, the same with a scalar.
    let mut w = body.w;
    let mut sum_w: Real = 0.0;
    sum_w += w;
    let d = target_w - w;
    if d.abs() <= drive.dw {
        w = target_w;
        sum_w += target_w * drive.rest;
    } else {
        w += drive.dw.copysign(d);
        let mut k = 1;
        while k < n {
            sum_w += w;
            k += 1;
            let d = target_w - w;
            if d.abs() <= drive.dw {
                w = target_w;
                sum_w += target_w * (n - k) as Real;
                break;
            }
            w += drive.dw.copysign(d);
        }
    }
    *body = BodyVelocity { v, w };
    let (s, c) = turn_sin_cos(sum_w * h);
    let d = rotate(dir, c, s);
    (p + sum_v * h, d * (1.5 - 0.5 * d.length_squared()))
}

/// Removes from `body`'s linear velocity the part that points against `push`, the
/// displacement contact resolution gave the body this tick: a contact in ARGoS is inelastic
/// (`robots/e-puck/simulator/dynamics2d_epuck_model.cpp:63`, elasticity 0), so a body pressed
/// against a wall or another robot ends the step with no velocity into it. (Friction along
/// the contact, `u = 0.7` at line 64, is not modelled.)
#[inline]
pub fn absorb_contact(body: &mut BodyVelocity, push: Vec2) {
    let p2 = push.length_squared();
    let into = body.v.dot(push);
    if p2 > 0.0 && into < 0.0 {
        body.v -= push * (into / p2);
    }
}

/// Robots in a lane group: the per-tick motion pass moves four robots at once ([`Lanes`]).
pub const LANES: usize = 4;

/// One value for each of four robots, a lane each (`wide`'s portable SIMD: SSE on x86-64,
/// NEON on AArch64, plain arrays elsewhere). Lane arithmetic is IEEE single precision, as
/// scalar `f32` is, and no code here fuses a multiply and an add, so a lane doing a scalar
/// step's operations in the scalar's order gives the scalar's bits.
pub type Lanes = f32x4;

/// The motion state of four robots, robot `LANES * g + k` in lane `k` of group `g` (the
/// last group padded with robots at rest): the factors of each robot's true geometry, and
/// with [`Motion::Argos`] each body's velocity ([`BodyVelocity`], carried across ticks) and
/// its position after this tick's motion step, before contacts (see [`absorb_contact`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLanes {
    /// True wheel diameter factors (left, right) and wheelbase factor.
    pub k_left: [Real; LANES],
    pub k_right: [Real; LANES],
    pub k_base: [Real; LANES],
    /// The true wheelbase, m: the nominal one times `k_base`.
    pub base: [Real; LANES],
    pub vx: [Real; LANES],
    pub vy: [Real; LANES],
    pub w: [Real; LANES],
    pub fx: [Real; LANES],
    pub fy: [Real; LANES],
}

impl MotionLanes {
    /// Four robots at rest with the nominal geometry (wheelbase `base`).
    pub fn new(base: Real) -> MotionLanes {
        MotionLanes {
            k_left: [1.0; LANES],
            k_right: [1.0; LANES],
            k_base: [1.0; LANES],
            base: [base; LANES],
            vx: [0.0; LANES],
            vy: [0.0; LANES],
            w: [0.0; LANES],
            fx: [0.0; LANES],
            fy: [0.0; LANES],
        }
    }
    /// Lane `k`'s body velocity.
    #[inline]
    pub fn velocity(&self, k: usize) -> BodyVelocity {
        BodyVelocity {
            v: Vec2::new(self.vx[k], self.vy[k]),
            w: self.w[k],
        }
    }
    /// Sets lane `k`'s body velocity.
    #[inline]
    pub fn set_velocity(&mut self, k: usize, b: BodyVelocity) {
        (self.vx[k], self.vy[k], self.w[k]) = (b.v.x, b.v.y, b.w);
    }
    /// Lane `k`'s position after the motion step, before contacts.
    #[inline]
    pub fn free_pos(&self, k: usize) -> Vec2 {
        Vec2::new(self.fx[k], self.fy[k])
    }
}

/// The `x` and `y` of four vectors, a lane each.
#[inline(always)]
pub fn lanes_of(v: &[Vec2; LANES]) -> (Lanes, Lanes) {
    // (Two loads of two vectors each, then four interleavings: `[x0 x2 y0 y2]` and
    // `[x1 x3 y1 y3]`, then the `x` and the `y`.)
    let a = Lanes::new([v[0].x, v[0].y, v[1].x, v[1].y]);
    let b = Lanes::new([v[2].x, v[2].y, v[3].x, v[3].y]);
    let (lo, hi) = (a.unpack_lo(b), a.unpack_hi(b));
    (lo.unpack_lo(hi), lo.unpack_hi(hi))
}

/// Writes lanes `x` and `y` to four vectors.
#[inline(always)]
pub fn store_lanes(x: Lanes, y: Lanes, v: &mut [Vec2; LANES]) {
    let (lo, hi) = (x.unpack_lo(y).to_array(), x.unpack_hi(y).to_array());
    *v = [
        Vec2::new(lo[0], lo[1]),
        Vec2::new(lo[2], lo[3]),
        Vec2::new(hi[0], hi[1]),
        Vec2::new(hi[2], hi[3]),
    ];
}

/// `v.clamp(lo, hi)` lane for lane, as the motion's commands are clamped (a value that is not
/// finite drives at 0): `v < lo` gives `lo`, then `v > hi` gives `hi`, exactly; `lo <= hi`.
#[inline(always)]
pub fn clamp_lanes(v: Lanes, lo: Lanes, hi: Lanes) -> Lanes {
    // NOTE: SSE's `maxps(a, b)` is `a > b ? a : b` and `minps(a, b)` is `a < b ? a : b`,
    // whatever the signs of zeros and NaNs: the scalar comparisons, one instruction each.
    // Elsewhere the comparisons and selections themselves.
    #[cfg(target_arch = "x86_64")]
    let w = hi.fast_min(lo.fast_max(v));
    #[cfg(not(target_arch = "x86_64"))]
    let w = {
        let w = v.simd_lt(lo).select(lo, v);
        w.simd_gt(hi).select(hi, w)
    };
    // (Finite: |v| below infinity; a false lane is 0.0, its bits all zero.)
    w & v.abs().simd_lt(Lanes::splat(Real::INFINITY))
}

/// One tick of motion model `ARGOS` ([`argos_step`] if true, else the exact arc,
/// [`integrate_dir`]) for four robots: positions `p` and headings `d` (updated), their
/// state `m` (updated), wheel speeds `vl`, `vr` (m/s, before the robots' factors); ticks of
/// `dt` s. Returns the positions before and after, `(x, y)` lanes each.
///
/// NOTE: each lane does the scalar step's operations in its order where the velocities
/// reach their targets in the first substep (ARGoS) and the turn is within
/// [`turn_sin_cos`]'s polynomials, which is almost every robot-tick; a lane where one of
/// them does not (or a value is not finite) is stepped again by the scalar step itself, from
/// the same inputs ([`step_slow_lanes`]). Either way a lane's bits are the scalar step's.
#[inline(always)]
pub fn step_lanes<const ARGOS: bool>(
    p: &mut [Vec2; LANES],
    d: &mut [Vec2; LANES],
    m: &mut MotionLanes,
    vl: Lanes,
    vr: Lanes,
    dt: Real,
    drive: &Drive,
) -> [Lanes; 4] {
    let k = Lanes::splat;
    let ((px, py), (dx, dy)) = (lanes_of(p), lanes_of(d));
    let vl = vl * Lanes::new(m.k_left);
    let vr = vr * Lanes::new(m.k_right);
    let base = Lanes::new(m.base);
    let (qx, qy, ex, ey, fast, v) = if ARGOS {
        let (vx, vy, w) = (Lanes::new(m.vx), Lanes::new(m.vy), Lanes::new(m.w));
        let target_s = k(0.5) * (vl + vr);
        let (tvx, tvy) = (dx * target_s, dy * target_s);
        let target_w = (vr - vl) / base;
        // The first substep moves with the old velocity, the rest with the target.
        let (ddx, ddy) = (tvx - vx, tvy - vy);
        let d2 = ddx * ddx + ddy * ddy;
        let rest = k(drive.rest);
        let sx = (Lanes::ZERO + vx) + tvx * rest;
        let sy = (Lanes::ZERO + vy) + tvy * rest;
        let sw = (Lanes::ZERO + w) + target_w * rest;
        let h = k(drive.h);
        let x = sw * h;
        let fast = d2.simd_le(k(drive.dv2))
            & (target_w - w).abs().simd_le(k(drive.dw))
            & x.abs().simd_le(k(std::f32::consts::FRAC_PI_4));
        let (s, c) = turn_poly(x);
        let nx = dx * c - dy * s;
        let ny = dx * s + dy * c;
        let norm = k(1.5) - k(0.5) * (nx * nx + ny * ny);
        let (qx, qy) = (px + sx * h, py + sy * h);
        let v = [vx, vy, w, tvx, tvy, target_w];
        (qx, qy, nx * norm, ny * norm, fast, v)
    } else {
        let dtl = k(dt);
        let v = k(0.5) * (vl + vr);
        let w = (vr - vl) / base;
        let half = k(0.5) * w * dtl;
        let x2 = half * half;
        let sinc = k(1.0) - x2 / k(6.0) * (k(1.0) - x2 / k(20.0) * (k(1.0) - x2 / k(42.0)));
        let chord = v * dtl * sinc;
        let fast = half.abs().simd_le(k(std::f32::consts::FRAC_PI_4));
        let (s, c) = turn_poly(half);
        let mx = dx * c - dy * s;
        let my = dx * s + dy * c;
        let nx = mx * c - my * s;
        let ny = mx * s + my * c;
        let norm = k(1.5) - k(0.5) * (nx * nx + ny * ny);
        let (qx, qy) = (px + chord * mx, py + chord * my);
        (qx, qy, nx * norm, ny * norm, fast, [Lanes::ZERO; 6])
    };
    store_lanes(qx, qy, p);
    store_lanes(ex, ey, d);
    let [vx, vy, w, tvx, tvy, tw] = v;
    if ARGOS {
        (m.vx, m.vy, m.w) = (tvx.to_array(), tvy.to_array(), tw.to_array());
    }
    let slow = !fast.to_bitmask() & ((1 << LANES) - 1);
    let (qx, qy) = if slow == 0 {
        (qx, qy)
    } else {
        let old = [px, py, dx, dy, vx, vy, w].map(Lanes::to_array);
        step_slow_lanes::<ARGOS>(p, d, m, old, [vl, vr].map(Lanes::to_array), slow, dt, drive)
    };
    if ARGOS {
        (m.fx, m.fy) = (qx.to_array(), qy.to_array());
    }
    [px, py, qx, qy]
}

/// The lanes of [`step_lanes`] where the lane step does not apply (bit `k` of `slow` for
/// lane `k`), stepped by the scalar step from the inputs `old` (`[px, py, dx, dy, vx, vy,
/// w]`, the velocities those before the step) and `[vl, vr]` (with the robots' factors):
/// their positions, headings and velocities replaced in `p`, `d` and `m`. Returns the new
/// positions.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn step_slow_lanes<const ARGOS: bool>(
    p: &mut [Vec2; LANES],
    d: &mut [Vec2; LANES],
    m: &mut MotionLanes,
    [px, py, dx, dy, vx, vy, w]: [[Real; LANES]; 7],
    [vl, vr]: [[Real; LANES]; 2],
    mut slow: u32,
    dt: Real,
    drive: &Drive,
) -> (Lanes, Lanes) {
    while slow != 0 {
        let l = slow.trailing_zeros() as usize;
        slow &= slow - 1;
        let (q, e) = (Vec2::new(px[l], py[l]), Vec2::new(dx[l], dy[l]));
        (p[l], d[l]) = if ARGOS {
            let mut b = BodyVelocity {
                v: Vec2::new(vx[l], vy[l]),
                w: w[l],
            };
            let step = argos_step(q, e, &mut b, vl[l], vr[l], m.base[l], drive);
            m.set_velocity(l, b);
            step
        } else {
            integrate_dir(q, e, vl[l], vr[l], m.base[l], dt)
        };
    }
    lanes_of(p)
}

/// One tick of a differential drive along the exact arc: half the turn, rad, and the length
/// of the arc's chord, m.
///
/// NOTE: the displacement is the chord, `v dt sinc(w dt / 2)` along the mid heading; sinc is
/// a Taylor polynomial (error below 1e-8 relative for |w dt| < 1).
#[inline]
pub(crate) fn arc(vl: Real, vr: Real, base: Real, dt: Real) -> (Real, Real) {
    let v = 0.5 * (vl + vr);
    let w = (vr - vl) / base;
    let half = 0.5 * w * dt;
    let x2 = half * half;
    let sinc = 1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0));
    (half, v * dt * sinc)
}

/// Advances a differential-drive pose, position and unit heading vector, by one tick along
/// the exact arc ([`Motion::Arc`]).
///
/// NOTE: the chord of [`arc`] along the mid heading, with the heading kept as a unit vector:
/// the mid heading is the vector turned by half the tick's angle, the new heading that
/// turned again, so a step costs two small rotations and no `sin_cos` of a full angle (the
/// sensors read the vector as it is). One Newton step for `1 / |d|` keeps the vector's length
/// at 1 within `f32` rounding, however many ticks a trial runs.
#[inline]
pub(crate) fn integrate_dir(
    p: Vec2,
    dir: Vec2,
    vl: Real,
    vr: Real,
    base: Real,
    dt: Real,
) -> (Vec2, Vec2) {
    let (half, chord) = arc(vl, vr, base, dt);
    let (s, c) = turn_sin_cos(half);
    let mid = rotate(dir, c, s);
    let d = rotate(mid, c, s);
    (
        Vec2::new(p.x + chord * mid.x, p.y + chord * mid.y),
        d * (1.5 - 0.5 * d.length_squared()),
    )
}

/// `a` wrapped into [-pi, pi), rad.
#[inline]
pub(crate) fn wrap_angle(a: Real) -> Real {
    use std::f32::consts::{PI, TAU};
    if (-PI..PI).contains(&a) {
        a
    } else {
        a - TAU * ((a + PI) / TAU).floor()
    }
}

/// `v` rotated by the angle whose cosine and sine are `c`, `s`.
#[inline]
pub(crate) fn rotate(v: Vec2, c: Real, s: Real) -> Vec2 {
    Vec2::new(v.x * c - v.y * s, v.x * s + v.y * c)
}

/// `(sin x, cos x)` of one tick's half turn: Taylor polynomials for |x| <= pi/4 (errors
/// below 2e-9 and 1e-10, under the rounding of `f32`), libm's `sincosf` beyond (a turn of
/// more than 15 rad/s, which only large odometry-error factors allow).
#[inline]
pub(crate) fn turn_sin_cos(x: Real) -> (Real, Real) {
    if x.abs() <= std::f32::consts::FRAC_PI_4 {
        turn_poly(x)
    } else {
        crate::math::sin_cos(x)
    }
}

/// [`turn_sin_cos`]'s polynomials (for |x| <= pi/4), for one value or a lane of each: the
/// same operations in the same order whatever `T`, so a lane gives the scalar's bits.
#[inline(always)]
fn turn_poly<T>(x: T) -> (T, T)
where
    T: Copy + From<Real> + Add<Output = T> + Mul<Output = T>,
{
    let k = T::from;
    let x2 = x * x;
    let s = x + x
        * x2
        * (k(-1.0 / 6.0)
            + x2 * (k(1.0 / 120.0) + x2 * (k(-1.0 / 5040.0) + x2 * k(1.0 / 362880.0))));
    let c = k(1.0)
        + x2 * (k(-0.5)
            + x2 * (k(1.0 / 24.0)
                + x2 * (k(-1.0 / 720.0) + x2 * (k(1.0 / 40320.0) + x2 * k(-1.0 / 3628800.0)))));
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimParams;

    fn drive() -> Drive {
        Drive::new(&SimParams::default(), 0.1)
    }

    #[test]
    fn drive_constants_are_the_epucks() {
        let d = drive();
        assert_eq!(d.substeps, 10);
        assert!((d.dv - 0.0375).abs() < 1e-7, "{}", d.dv);
        assert!((d.dw - 15.306122).abs() < 1e-4, "{}", d.dw);
    }

    #[test]
    fn a_body_at_rest_accelerates_by_the_force_limit() {
        // From rest to 0.2 m/s straight ahead: velocities 0, 0.0375, ..., 0.1875, then 0.2
        // for the last 4 substeps; the first substep moves with the old velocity (0).
        let mut b = BodyVelocity::default();
        let (p, d) = argos_step(Vec2::ZERO, Vec2::X, &mut b, 0.2, 0.2, 0.053, &drive());
        let want = 0.01 * (0.0375 * (1.0 + 2.0 + 3.0 + 4.0 + 5.0) + 4.0 * 0.2);
        assert!((p.x - want).abs() < 1e-6, "{} vs {want}", p.x);
        assert_eq!(p.y, 0.0);
        assert_eq!(d, Vec2::X);
        assert_eq!(b.v, Vec2::new(0.2, 0.0));
        // At speed: the next tick moves 2 cm.
        let (q, _) = argos_step(p, d, &mut b, 0.2, 0.2, 0.053, &drive());
        assert!((q.x - p.x - 0.02).abs() < 1e-6);
    }

    #[test]
    fn the_first_substep_runs_the_previous_turn_and_velocity_stays_in_the_world_frame() {
        // A body driving straight at speed is commanded to spin in place: the first substep
        // still moves it 2 mm forward and does not turn it; the rest turn at w = 0.4 / b.
        let mut b = BodyVelocity {
            v: Vec2::new(0.2, 0.0),
            w: 0.0,
        };
        let (p, d) = argos_step(Vec2::ZERO, Vec2::X, &mut b, -0.2, 0.2, 0.053, &drive());
        let w = 0.4 / 0.053;
        let turn = crate::math::atan2(d.y, d.x);
        assert!((turn - 0.09 * w).abs() < 1e-5, "{turn}");
        // Linear: 0.2, 0.1625, ..., down to 0 by the 6th substep, all along +x.
        assert!(p.y.abs() < 1e-9 && p.x > 0.005, "{p:?}");
        assert_eq!(b.v, Vec2::ZERO);
        assert!((b.w - w).abs() < 1e-5);
    }

    /// [`argos_step`] as its loops were before their first substep was taken out.
    fn argos_step_loops(
        p: Vec2,
        dir: Vec2,
        body: &mut BodyVelocity,
        vl: Real,
        vr: Real,
        base: Real,
        drive: &Drive,
    ) -> (Vec2, Vec2) {
        let (n, h) = (drive.substeps, drive.h);
        let target_v = dir * (0.5 * (vl + vr));
        let target_w = (vr - vl) / base;
        let mut v = body.v;
        let mut sum_v = Vec2::ZERO;
        let dv2 = drive.dv * drive.dv;
        let mut k = 0;
        while k < n {
            sum_v += v;
            k += 1;
            let d = target_v - v;
            let d2 = d.length_squared();
            if d2 <= dv2 {
                v = target_v;
                sum_v += target_v * (n - k) as Real;
                break;
            }
            v += d * (drive.dv / d2.sqrt());
        }
        let mut w = body.w;
        let mut sum_w: Real = 0.0;
        let mut k = 0;
        while k < n {
            sum_w += w;
            k += 1;
            let d = target_w - w;
            if d.abs() <= drive.dw {
                w = target_w;
                sum_w += target_w * (n - k) as Real;
                break;
            }
            w += drive.dw.copysign(d);
        }
        *body = BodyVelocity { v, w };
        let (s, c) = turn_sin_cos(sum_w * h);
        let d = rotate(dir, c, s);
        (p + sum_v * h, d * (1.5 - 0.5 * d.length_squared()))
    }

    #[test]
    fn the_peeled_substeps_are_the_loops_bit_for_bit() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut unit = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as Real / (1u64 << 24) as Real * 2.0 - 1.0
        };
        for substeps in [1, 2, 10] {
            let params = SimParams {
                motion_substeps: substeps,
                ..SimParams::default()
            };
            let drive = Drive::new(&params, 0.1);
            let (mut b1, mut b2) = (BodyVelocity::default(), BodyVelocity::default());
            let (mut p1, mut d1) = (Vec2::ZERO, Vec2::X);
            let (mut p2, mut d2) = (p1, d1);
            let (mut l, mut r): (Real, Real) = (0.0, 0.0);
            for i in 0..20_000 {
                // Commands that jump (several substeps to reach them), then hold for a few
                // ticks (the velocity at its target), sometimes zero (a signed zero target).
                if i % 4 == 0 {
                    (l, r) = match (i / 4) % 4 {
                        0 | 1 => (0.2 * unit(), 0.2 * unit()),
                        2 => (0.0, -0.0),
                        _ => (0.2, 0.2 * unit()),
                    };
                }
                (p1, d1) = argos_step(p1, d1, &mut b1, l, r, 0.053, &drive);
                (p2, d2) = argos_step_loops(p2, d2, &mut b2, l, r, 0.053, &drive);
                let bits = |v: Vec2| (v.x.to_bits(), v.y.to_bits());
                assert_eq!((bits(p1), bits(d1)), (bits(p2), bits(d2)), "tick {i}");
                assert_eq!((bits(b1.v), b1.w.to_bits()), (bits(b2.v), b2.w.to_bits()));
            }
        }
    }

    /// Commands that exercise every path of the lane steps: jumps (several substeps to reach
    /// them), holds, signed zeros, turns past the polynomials' range and values that are not
    /// finite.
    fn command(i: u32, lane: usize, unit: &mut impl FnMut() -> Real) -> (Real, Real) {
        match (i / 4 + lane as u32) % 9 {
            0 | 1 => (0.2 * unit(), 0.2 * unit()),
            2 => (0.0, -0.0),
            3 => (-0.0, 0.0),
            4 => (0.2, 0.2 * unit()),
            5 => (30.0 * unit(), -30.0 * unit()),
            6 => (Real::NAN, 0.1),
            7 => (Real::INFINITY, Real::NEG_INFINITY),
            _ => (0.2 * unit(), 0.2),
        }
    }

    fn xorshift() -> impl FnMut() -> Real {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as Real / (1u64 << 24) as Real * 2.0 - 1.0
        }
    }

    fn lanes_against_scalar<const ARGOS: bool>(max: Real, substeps: u32) {
        let params = SimParams {
            motion_substeps: substeps,
            ..SimParams::default()
        };
        let (dt, drive) = (0.1, Drive::new(&params, 0.1));
        let mut unit = xorshift();
        let mut m = MotionLanes::new(0.053);
        for k in 0..LANES {
            m.k_left[k] = 1.0 + 0.3 * unit();
            m.k_right[k] = 1.0 + 0.3 * unit();
            m.k_base[k] = 1.0 + 0.3 * unit();
            m.base[k] = 0.053 * m.k_base[k];
        }
        let (mut p, mut d) = ([Vec2::ZERO; LANES], [Vec2::X; LANES]);
        let (mut sp, mut sd) = (p, d);
        let mut sb = [BodyVelocity::default(); LANES];
        let clamp = |v: Real| {
            if v.is_finite() {
                v.clamp(-max, max)
            } else {
                0.0
            }
        };
        let bits = |v: Vec2| (v.x.to_bits(), v.y.to_bits());
        let mut commands = [(0.0, 0.0); LANES];
        for i in 0..20_000 {
            if i % 4 == 0 {
                for (k, c) in commands.iter_mut().enumerate() {
                    *c = command(i, k, &mut unit);
                }
            }
            let l = Lanes::new(commands.map(|c| c.0));
            let r = Lanes::new(commands.map(|c| c.1));
            let (lo, hi) = (Lanes::splat(-max), Lanes::splat(max));
            let (vl, vr) = (clamp_lanes(l, lo, hi), clamp_lanes(r, lo, hi));
            let [px, py, qx, qy] = step_lanes::<ARGOS>(&mut p, &mut d, &mut m, vl, vr, dt, &drive);
            for k in 0..LANES {
                let (cl, cr) = (clamp(commands[k].0), clamp(commands[k].1));
                assert_eq!(vl.as_array()[k].to_bits(), cl.to_bits(), "tick {i}");
                assert_eq!(vr.as_array()[k].to_bits(), cr.to_bits(), "tick {i}");
                let (vl, vr) = (cl * m.k_left[k], cr * m.k_right[k]);
                let old = sp[k];
                (sp[k], sd[k]) = if ARGOS {
                    argos_step(
                        sp[k],
                        sd[k],
                        &mut sb[k],
                        vl,
                        vr,
                        0.053 * m.k_base[k],
                        &drive,
                    )
                } else {
                    integrate_dir(sp[k], sd[k], vl, vr, 0.053 * m.k_base[k], dt)
                };
                assert_eq!(
                    (bits(p[k]), bits(d[k])),
                    (bits(sp[k]), bits(sd[k])),
                    "tick {i}"
                );
                assert_eq!(
                    bits(Vec2::new(px.as_array()[k], py.as_array()[k])),
                    bits(old)
                );
                assert_eq!(
                    bits(Vec2::new(qx.as_array()[k], qy.as_array()[k])),
                    bits(sp[k])
                );
                if ARGOS {
                    let b = m.velocity(k);
                    assert_eq!(
                        (bits(b.v), b.w.to_bits()),
                        (bits(sb[k].v), sb[k].w.to_bits())
                    );
                    assert_eq!(bits(m.free_pos(k)), bits(sp[k]));
                }
            }
            // Robots that run away or are no longer finite start again.
            for k in 0..LANES {
                if !(sp[k].is_finite() && sd[k].is_finite()) || sp[k].length() > 1e3 {
                    (p[k], d[k], sp[k], sd[k]) = (Vec2::ZERO, Vec2::Y, Vec2::ZERO, Vec2::Y);
                    sb[k] = BodyVelocity::default();
                    m.set_velocity(k, sb[k]);
                }
            }
        }
    }

    #[test]
    fn the_lane_steps_are_the_scalar_steps_bit_for_bit() {
        for substeps in [1, 2, 10] {
            lanes_against_scalar::<true>(0.2, substeps);
        }
        lanes_against_scalar::<false>(0.2, 10);
        // A speed bound past the polynomials' range, and a bound of zero (signed zeros).
        lanes_against_scalar::<true>(40.0, 10);
        lanes_against_scalar::<false>(40.0, 10);
        lanes_against_scalar::<true>(0.0, 10);
        lanes_against_scalar::<false>(0.0, 10);
    }

    #[test]
    fn heading_stays_a_unit_vector() {
        let mut b = BodyVelocity::default();
        let (mut p, mut d) = (Vec2::ZERO, Vec2::X);
        for i in 0..100_000 {
            let (l, r) = if i % 7 < 3 { (0.2, -0.13) } else { (0.05, 0.2) };
            (p, d) = argos_step(p, d, &mut b, l, r, 0.053, &drive());
        }
        assert!((d.length() - 1.0).abs() < 1e-6, "{}", d.length());
        assert!(p.is_finite());
    }

    #[test]
    fn contacts_absorb_only_velocity_into_the_contact() {
        let mut b = BodyVelocity {
            v: Vec2::new(0.1, -0.2),
            w: 1.0,
        };
        absorb_contact(&mut b, Vec2::new(0.0, 0.001));
        assert!((b.v - Vec2::new(0.1, 0.0)).length() < 1e-7, "{:?}", b.v);
        absorb_contact(&mut b, Vec2::new(-0.002, 0.0));
        assert!(b.v.length() < 1e-7, "{:?}", b.v);
        assert_eq!(b.w, 1.0);
        let mut c = BodyVelocity {
            v: Vec2::new(0.1, 0.0),
            w: 0.0,
        };
        absorb_contact(&mut c, Vec2::new(0.001, 0.0));
        absorb_contact(&mut c, Vec2::ZERO);
        assert_eq!(c.v, Vec2::new(0.1, 0.0));
    }
}
