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

use std::ops::{Add, Div, Mul, Sub};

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

/// Robots in a lane group: the per-tick motion pass moves eight robots at once ([`Lane`]).
pub const LANES: usize = 8;

/// One value for each of [`LANES`] robots.
pub type Lanes = [Real; LANES];

/// Eight lanes of `f32` in registers: the operations the motion's lane step needs, each IEEE
/// single precision lane for lane as scalar `f32` is. No operation fuses a multiply and an
/// add, so a lane doing a scalar step's operations in the scalar's order gives the scalar's
/// bits, whichever implementation runs: [`Sse`] (two `wide::f32x4`: SSE on x86-64, NEON on
/// AArch64, plain arrays elsewhere) in [`step_swarm`]'s baseline copy, [`Avx`] (one AVX
/// register) in its AVX2 copy.
pub trait Lane:
    Copy
    + From<Real>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    fn load(a: &Lanes) -> Self;
    fn store(self, a: &mut Lanes);
    /// `|x|` (the sign bit cleared).
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    /// The lanes (bit `k` for lane `k`) where `self <= o`, and where `self < o` (false where
    /// either is NaN).
    fn le(self, o: Self) -> u32;
    fn lt(self, o: Self) -> u32;
    /// `v.clamp(lo, hi)` lane for lane, as the motion's commands are clamped (a value that is
    /// not finite drives at 0): `v < lo` gives `lo`, then `v > hi` gives `hi`, exactly; `lo <=
    /// hi`.
    fn clamp_command(self, lo: Self, hi: Self) -> Self;
    /// Writes lanes `x` and `y` to eight vectors.
    fn store_vectors(x: Self, y: Self, v: &mut [Vec2; LANES]);
}

/// [`Lane`] as two `wide::f32x4` (the baseline copy's lanes).
#[derive(Clone, Copy, Debug)]
pub struct Sse([f32x4; 2]);

impl Sse {
    #[inline(always)]
    fn zip(self, o: Sse, f: impl Fn(f32x4, f32x4) -> f32x4) -> Sse {
        Sse([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }
}

macro_rules! sse_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Sse {
            type Output = Sse;
            #[inline(always)]
            fn $f(self, o: Sse) -> Sse {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}
sse_op!(Add, add, +);
sse_op!(Sub, sub, -);
sse_op!(Mul, mul, *);
sse_op!(Div, div, /);

impl From<Real> for Sse {
    #[inline(always)]
    fn from(x: Real) -> Sse {
        Sse([f32x4::splat(x); 2])
    }
}

impl Lane for Sse {
    #[inline(always)]
    fn load(a: &Lanes) -> Sse {
        Sse([
            f32x4::new([a[0], a[1], a[2], a[3]]),
            f32x4::new([a[4], a[5], a[6], a[7]]),
        ])
    }
    #[inline(always)]
    fn store(self, a: &mut Lanes) {
        let (lo, hi) = (self.0[0].to_array(), self.0[1].to_array());
        *a = [lo[0], lo[1], lo[2], lo[3], hi[0], hi[1], hi[2], hi[3]];
    }
    #[inline(always)]
    fn abs(self) -> Sse {
        Sse(self.0.map(f32x4::abs))
    }
    #[inline(always)]
    fn sqrt(self) -> Sse {
        Sse(self.0.map(f32x4::sqrt))
    }
    #[inline(always)]
    fn le(self, o: Sse) -> u32 {
        self.0[0].simd_le(o.0[0]).to_bitmask() | self.0[1].simd_le(o.0[1]).to_bitmask() << 4
    }
    #[inline(always)]
    fn lt(self, o: Sse) -> u32 {
        self.0[0].simd_lt(o.0[0]).to_bitmask() | self.0[1].simd_lt(o.0[1]).to_bitmask() << 4
    }
    #[inline(always)]
    fn clamp_command(self, lo: Sse, hi: Sse) -> Sse {
        let clamp = |v: f32x4, lo: f32x4, hi: f32x4| {
            // NOTE: SSE's `maxps(a, b)` is `a > b ? a : b` and `minps(a, b)` is `a < b ? a :
            // b`, whatever the signs of zeros and NaNs: the scalar comparisons, one
            // instruction each. Elsewhere the comparisons and selections themselves.
            #[cfg(target_arch = "x86_64")]
            let w = hi.fast_min(lo.fast_max(v));
            #[cfg(not(target_arch = "x86_64"))]
            let w = {
                let w = v.simd_lt(lo).select(lo, v);
                w.simd_gt(hi).select(hi, w)
            };
            // (Finite: |v| below infinity; a false lane is 0.0, its bits all zero.)
            w & v.abs().simd_lt(f32x4::splat(Real::INFINITY))
        };
        Sse([
            clamp(self.0[0], lo.0[0], hi.0[0]),
            clamp(self.0[1], lo.0[1], hi.0[1]),
        ])
    }
    #[inline(always)]
    fn store_vectors(x: Sse, y: Sse, v: &mut [Vec2; LANES]) {
        for h in 0..2 {
            let (x, y) = (x.0[h], y.0[h]);
            let (lo, hi) = (x.unpack_lo(y).to_array(), x.unpack_hi(y).to_array());
            v[4 * h] = Vec2::new(lo[0], lo[1]);
            v[4 * h + 1] = Vec2::new(lo[2], lo[3]);
            v[4 * h + 2] = Vec2::new(hi[0], hi[1]);
            v[4 * h + 3] = Vec2::new(hi[2], hi[3]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx::Avx;

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    use super::{LANES, Lane, Lanes};
    use crate::math::{Real, Vec2};

    /// [`Lane`] as one AVX register (the AVX2 copy's lanes).
    ///
    /// NOTE: its operations are AVX instructions. They are used only inside
    /// [`super::step_swarm`]'s AVX2 copy, which runs only where the CPU has AVX2 (the
    /// dispatcher checks it), and they are always inlined there; that is what makes each
    /// `unsafe` below sound. (Tests build them in functions with AVX2 enabled too.)
    #[derive(Clone, Copy, Debug)]
    pub struct Avx(__m256);

    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for Avx {
                type Output = Avx;
                #[inline(always)]
                fn $f(self, o: Avx) -> Avx {
                    // SAFETY: see `Avx`.
                    Avx(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_ps);
    avx_op!(Sub, sub, _mm256_sub_ps);
    avx_op!(Mul, mul, _mm256_mul_ps);
    avx_op!(Div, div, _mm256_div_ps);

    impl From<Real> for Avx {
        #[inline(always)]
        fn from(x: Real) -> Avx {
            // SAFETY: see `Avx`.
            Avx(unsafe { _mm256_set1_ps(x) })
        }
    }

    impl Lane for Avx {
        #[inline(always)]
        fn load(a: &Lanes) -> Avx {
            // SAFETY: see `Avx`; `a` holds 8 values.
            Avx(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, a: &mut Lanes) {
            // SAFETY: see `Avx`; `a` holds 8 values.
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn abs(self) -> Avx {
            // SAFETY: see `Avx`.
            Avx(unsafe { _mm256_and_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX))) })
        }
        #[inline(always)]
        fn sqrt(self) -> Avx {
            // SAFETY: see `Avx`.
            Avx(unsafe { _mm256_sqrt_ps(self.0) })
        }
        #[inline(always)]
        fn le(self, o: Avx) -> u32 {
            // SAFETY: see `Avx`. (Ordered: false where either is NaN, as SSE's `cmpleps`.)
            unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(self.0, o.0)) as u32 }
        }
        #[inline(always)]
        fn lt(self, o: Avx) -> u32 {
            // SAFETY: see `Avx`.
            unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0)) as u32 }
        }
        #[inline(always)]
        fn clamp_command(self, lo: Avx, hi: Avx) -> Avx {
            // SAFETY: see `Avx`. `vmaxps` and `vminps` are SSE's `maxps` and `minps` lane for
            // lane (see `Sse`), and the mask keeps the finite lanes.
            unsafe {
                let w = _mm256_min_ps(hi.0, _mm256_max_ps(lo.0, self.0));
                let inf = _mm256_set1_ps(Real::INFINITY);
                let finite = _mm256_cmp_ps::<_CMP_LT_OQ>(self.abs().0, inf);
                Avx(_mm256_and_ps(w, finite))
            }
        }
        #[inline(always)]
        fn store_vectors(x: Avx, y: Avx, v: &mut [Vec2; LANES]) {
            // SAFETY: see `Avx`; `v` holds 16 values (`Vec2` is two `f32`, `repr(C)`).
            unsafe {
                // `[x0 y0 x1 y1 | x4 y4 x5 y5]` and `[x2 y2 x3 y3 | x6 y6 x7 y7]`, then
                // their low halves and their high halves.
                let (lo, hi) = (_mm256_unpacklo_ps(x.0, y.0), _mm256_unpackhi_ps(x.0, y.0));
                let p = v.as_mut_ptr().cast::<f32>();
                _mm256_storeu_ps(p, _mm256_permute2f128_ps::<0x20>(lo, hi));
                _mm256_storeu_ps(p.add(8), _mm256_permute2f128_ps::<0x31>(lo, hi));
            }
        }
    }
}

/// All lanes set (bit `k` for lane `k`).
const ALL_LANES: u32 = (1 << LANES) - 1;

/// The motion state of eight robots, robot `LANES * g + k` in lane `k` of group `g` (the
/// last group padded with robots at rest at the origin): the factors of each robot's true
/// geometry, its position and heading (kept here across ticks, so that the motion pass
/// loads them as lanes; the engine's per-robot arrays are written from them), and with
/// [`Motion::Argos`] each body's velocity ([`BodyVelocity`], carried across ticks).
///
/// NOTE: the position here is the one after the motion step, before contacts, until the
/// engine has resolved the tick's contacts and copied the positions they moved back in (see
/// [`absorb_contact`], which needs the position before contacts).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct MotionLanes {
    /// True wheel diameter factors (left, right) and wheelbase factor.
    pub k_left: Lanes,
    pub k_right: Lanes,
    pub k_base: Lanes,
    /// The true wheelbase, m: the nominal one times `k_base`.
    pub base: Lanes,
    pub px: Lanes,
    pub py: Lanes,
    pub dx: Lanes,
    pub dy: Lanes,
    pub vx: Lanes,
    pub vy: Lanes,
    pub w: Lanes,
}

impl MotionLanes {
    /// Eight robots at rest at the origin, heading along x, with the nominal geometry
    /// (wheelbase `base`).
    pub fn new(base: Real) -> MotionLanes {
        MotionLanes {
            k_left: [1.0; LANES],
            k_right: [1.0; LANES],
            k_base: [1.0; LANES],
            base: [base; LANES],
            px: [0.0; LANES],
            py: [0.0; LANES],
            dx: [1.0; LANES],
            dy: [0.0; LANES],
            vx: [0.0; LANES],
            vy: [0.0; LANES],
            w: [0.0; LANES],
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
    /// Lane `k`'s position.
    #[inline]
    pub fn pos(&self, k: usize) -> Vec2 {
        Vec2::new(self.px[k], self.py[k])
    }
    /// Sets lane `k`'s position.
    #[inline]
    pub fn set_pos(&mut self, k: usize, p: Vec2) {
        (self.px[k], self.py[k]) = (p.x, p.y);
    }
    /// Lane `k`'s unit heading.
    #[inline]
    pub fn dir(&self, k: usize) -> Vec2 {
        Vec2::new(self.dx[k], self.dy[k])
    }
    /// Sets lane `k`'s unit heading.
    #[inline]
    pub fn set_dir(&mut self, k: usize, d: Vec2) {
        (self.dx[k], self.dy[k]) = (d.x, d.y);
    }
}

/// What [`step_swarm`] needs besides the robots: the commands' bounds, the tick, the drive
/// and the free move (see `free_move2` in the engine).
#[derive(Clone, Copy, Debug)]
pub struct StepConstants {
    /// The commands' bounds, m/s: `-max_wheel_speed` and `max_wheel_speed`.
    pub lo: Real,
    pub hi: Real,
    /// The tick, s.
    pub dt: Real,
    /// The square of the step below which a robot that sensed no static geometry cannot
    /// touch any, m^2.
    pub free2: Real,
    pub drive: Drive,
}

/// The per-robot arrays [`step_swarm`] reads and writes (each at least as long as the swarm).
pub struct Swarm<'a> {
    /// The motion state, [`LANES`] robots a group (`robots.div_ceil(LANES)` groups).
    pub lanes: &'a mut [MotionLanes],
    /// The commands, m/s, before the clamp and the robots' factors.
    pub left: &'a [Real],
    pub right: &'a [Real],
    /// Whether the robot sensed no wall or cylinder within IR reach this tick.
    pub clear: &'a [bool],
    /// Written: the positions and headings after the step, the positions before it, and
    /// the steps' lengths, m.
    pub pos: &'a mut [Vec2],
    pub dir: &'a mut [Vec2],
    pub prev_pos: &'a mut [Vec2],
    pub steps: &'a mut [Real],
}

/// One tick of motion model `ARGOS` ([`argos_step`] if true, else the exact arc,
/// [`integrate_dir`]) for the first `robots` robots of `s`, [`LANES`] at a time: the
/// commands clamped to `k.lo..=k.hi` (not finite: 0) and scaled by the robots' factors, the
/// step, and the step's length. Appends to `visit` (cleared first) the robots that sensed
/// static geometry (not `clear`) or stepped at least the square root of `k.free2`: contact
/// resolution's first round (see `Sim::resolve_contacts`).
///
/// NOTE: dispatched at run time (`multiversion`) to a copy built for AVX2 where the CPU has
/// it, with [`Avx`] lanes (one instruction per operation on eight robots), and to the
/// baseline copy with [`Sse`] lanes (two) elsewhere. Both do each lane's operations in the
/// scalar step's order and neither has the `fma` feature, so the bits do not depend on the
/// copy (a unit test runs both against the scalar step).
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn step_swarm<const ARGOS: bool>(
    s: Swarm<'_>,
    robots: usize,
    k: &StepConstants,
    visit: &mut Vec<u32>,
) {
    multiversion::target::match_target! {
        "x86_64+avx2" => step_swarm_lanes::<Avx, ARGOS>(s, robots, k, visit),
        _ => step_swarm_lanes::<Sse, ARGOS>(s, robots, k, visit),
    }
}

/// [`step_swarm`]'s body with lanes `L` (inlined into each of its copies).
#[inline(always)]
fn step_swarm_lanes<L: Lane, const ARGOS: bool>(
    s: Swarm<'_>,
    n: usize,
    k: &StepConstants,
    visit: &mut Vec<u32>,
) {
    visit.clear();
    let Swarm {
        lanes,
        left,
        right,
        clear,
        pos,
        dir,
        prev_pos,
        steps,
    } = s;
    let (left, right, clear) = (&left[..n], &right[..n], &clear[..n]);
    let (pos, dir, prev_pos, steps) = (
        &mut pos[..n],
        &mut dir[..n],
        &mut prev_pos[..n],
        &mut steps[..n],
    );
    let first = n / LANES * LANES;
    let (full, tail) = lanes[..n.div_ceil(LANES)].split_at_mut(first / LANES);
    for (g, ((((m, (p, d)), q), (l, r)), (c, st))) in full
        .iter_mut()
        .zip(pos.chunks_exact_mut(LANES).zip(dir.chunks_exact_mut(LANES)))
        .zip(prev_pos.chunks_exact_mut(LANES))
        .zip(left.chunks_exact(LANES).zip(right.chunks_exact(LANES)))
        .zip(clear.chunks_exact(LANES).zip(steps.chunks_exact_mut(LANES)))
        .enumerate()
    {
        let near = step_group::<L, ARGOS>(
            m,
            [l, r].map(|s| s.try_into().unwrap()),
            c.try_into().unwrap(),
            [p, d, q].map(|s| s.try_into().unwrap()),
            st.try_into().unwrap(),
            k,
        );
        if near != 0 {
            push_lanes(visit, g * LANES, near);
        }
    }
    // The last robots (fewer than `LANES`) in lanes padded with robots at rest (commands 0).
    let rest = n - first;
    if let Some(m) = tail.first_mut()
        && rest > 0
    {
        let (mut l, mut r) = ([0.0; LANES], [0.0; LANES]);
        let (mut c, mut st) = ([true; LANES], [0.0; LANES]);
        let [mut p, mut d, mut q] = [[Vec2::ZERO; LANES]; 3];
        // (Loops, not `copy_from_slice`: a copy of a length not known when compiling is a
        // call of `memcpy`.)
        for i in 0..rest {
            (l[i], r[i], c[i]) = (left[first + i], right[first + i], clear[first + i]);
        }
        let near = step_group::<L, ARGOS>(m, [&l, &r], &c, [&mut p, &mut d, &mut q], &mut st, k);
        for i in 0..rest {
            (pos[first + i], dir[first + i]) = (p[i], d[i]);
            (prev_pos[first + i], steps[first + i]) = (q[i], st[i]);
        }
        push_lanes(visit, first, near & ((1 << rest) - 1));
    }
}

/// One group of [`step_swarm_lanes`]: the commands `[left, right]` clamped and scaled, the
/// step of `m`, its positions and headings written to `[pos, dir]` and the positions before
/// it to `prev`, the steps' lengths to `lengths`; returns the lanes for contacts' first round.
#[inline(always)]
fn step_group<L: Lane, const ARGOS: bool>(
    m: &mut MotionLanes,
    [l, r]: [&Lanes; 2],
    clear: &[bool; LANES],
    [pos, dir, prev]: [&mut [Vec2; LANES]; 3],
    lengths: &mut Lanes,
    k: &StepConstants,
) -> u32 {
    let (lo, hi) = (L::from(k.lo), L::from(k.hi));
    let vl = L::load(l).clamp_command(lo, hi);
    let vr = L::load(r).clamp_command(lo, hi);
    let [px, py, qx, qy] = step_lanes::<L, ARGOS>(m, vl, vr, k.dt, &k.drive);
    L::store_vectors(px, py, prev);
    L::store_vectors(qx, qy, pos);
    L::store_vectors(L::load(&m.dx), L::load(&m.dy), dir);
    let (x, y) = (qx - px, qy - py);
    let d2 = x * x + y * y;
    d2.sqrt().store(lengths);
    (!d2.lt(L::from(k.free2)) & ALL_LANES) | near_static(clear)
}

/// The lanes (bit `k` for lane `k`) of the robots that sensed static geometry near them (not
/// `clear`).
#[inline(always)]
fn near_static(clear: &[bool; LANES]) -> u32 {
    // Byte `k` is 1 for lane `k`: the multiply moves byte `k`'s bit to bit `56 + k`, with no
    // two terms at the same bit (so no carries).
    let not_clear = !u64::from_le_bytes(clear.map(u8::from)) & 0x0101_0101_0101_0101;
    (not_clear.wrapping_mul(0x0102_0408_1020_4080) >> 56) as u32
}

/// Appends to `list` robot `first + k` for every bit `k` of `lanes`.
#[inline]
fn push_lanes(list: &mut Vec<u32>, first: usize, mut lanes: u32) {
    while lanes != 0 {
        list.push((first + lanes.trailing_zeros() as usize) as u32);
        lanes &= lanes - 1;
    }
}

/// One tick of motion model `ARGOS` ([`argos_step`] if true, else the exact arc,
/// [`integrate_dir`]) for eight robots: their positions, headings and velocities in `m`
/// (updated), wheel speeds `vl`, `vr` (m/s, before the robots' factors); ticks of `dt` s.
/// Returns the positions before and after, `(x, y)` lanes each.
///
/// NOTE: each lane does the scalar step's operations in its order where the velocities
/// reach their targets in the first substep (ARGoS) and the turn is within
/// [`turn_sin_cos`]'s polynomials, which is almost every robot-tick; a lane where one of
/// them does not (or a value is not finite) is stepped again by the scalar step itself, from
/// the same inputs ([`step_slow_lanes`]). Either way a lane's bits are the scalar step's.
#[inline(always)]
pub fn step_lanes<L: Lane, const ARGOS: bool>(
    m: &mut MotionLanes,
    vl: L,
    vr: L,
    dt: Real,
    drive: &Drive,
) -> [L; 4] {
    let k = L::from;
    let (px, py, dx, dy) = (
        L::load(&m.px),
        L::load(&m.py),
        L::load(&m.dx),
        L::load(&m.dy),
    );
    let vl = vl * L::load(&m.k_left);
    let vr = vr * L::load(&m.k_right);
    let base = L::load(&m.base);
    let zero = k(0.0);
    let (qx, qy, fast, [vx, vy, w]) = if ARGOS {
        let (vx, vy, w) = (L::load(&m.vx), L::load(&m.vy), L::load(&m.w));
        let target_s = k(0.5) * (vl + vr);
        let (tvx, tvy) = (dx * target_s, dy * target_s);
        let target_w = (vr - vl) / base;
        // The first substep moves with the old velocity, the rest with the target.
        let (ddx, ddy) = (tvx - vx, tvy - vy);
        let d2 = ddx * ddx + ddy * ddy;
        let rest = k(drive.rest);
        let sx = (zero + vx) + tvx * rest;
        let sy = (zero + vy) + tvy * rest;
        let sw = (zero + w) + target_w * rest;
        let h = k(drive.h);
        let x = sw * h;
        let fast = d2.le(k(drive.dv2))
            & (target_w - w).abs().le(k(drive.dw))
            & x.abs().le(k(std::f32::consts::FRAC_PI_4));
        let (s, c) = turn_poly(x);
        let nx = dx * c - dy * s;
        let ny = dx * s + dy * c;
        let norm = k(1.5) - k(0.5) * (nx * nx + ny * ny);
        let (qx, qy) = (px + sx * h, py + sy * h);
        (nx * norm).store(&mut m.dx);
        (ny * norm).store(&mut m.dy);
        tvx.store(&mut m.vx);
        tvy.store(&mut m.vy);
        target_w.store(&mut m.w);
        (qx, qy, fast, [vx, vy, w])
    } else {
        let dtl = k(dt);
        let v = k(0.5) * (vl + vr);
        let w = (vr - vl) / base;
        let half = k(0.5) * w * dtl;
        let x2 = half * half;
        let sinc = k(1.0) - x2 / k(6.0) * (k(1.0) - x2 / k(20.0) * (k(1.0) - x2 / k(42.0)));
        let chord = v * dtl * sinc;
        let fast = half.abs().le(k(std::f32::consts::FRAC_PI_4));
        let (s, c) = turn_poly(half);
        let mx = dx * c - dy * s;
        let my = dx * s + dy * c;
        let nx = mx * c - my * s;
        let ny = mx * s + my * c;
        let norm = k(1.5) - k(0.5) * (nx * nx + ny * ny);
        let (qx, qy) = (px + chord * mx, py + chord * my);
        (nx * norm).store(&mut m.dx);
        (ny * norm).store(&mut m.dy);
        (qx, qy, fast, [zero; 3])
    };
    qx.store(&mut m.px);
    qy.store(&mut m.py);
    if fast != ALL_LANES {
        let mut old = [[0.0; LANES]; 9];
        for (o, l) in old.iter_mut().zip([px, py, dx, dy, vx, vy, w, vl, vr]) {
            l.store(o);
        }
        step_slow_lanes::<ARGOS>(m, &old, !fast & ALL_LANES, dt, drive);
        return [px, py, L::load(&m.px), L::load(&m.py)];
    }
    [px, py, qx, qy]
}

/// The lanes of [`step_lanes`] where the lane step does not apply (bit `k` of `slow` for
/// lane `k`), stepped by the scalar step from the inputs `old` (`[px, py, dx, dy, vx, vy,
/// w, vl, vr]`: the state before the step, the velocities those before it with
/// [`Motion::Argos`], and the wheel speeds with the robots' factors): their positions,
/// headings and velocities replaced in `m`.
#[cold]
#[inline(never)]
fn step_slow_lanes<const ARGOS: bool>(
    m: &mut MotionLanes,
    [px, py, dx, dy, vx, vy, w, vl, vr]: &[Lanes; 9],
    mut slow: u32,
    dt: Real,
    drive: &Drive,
) {
    while slow != 0 {
        let l = slow.trailing_zeros() as usize;
        slow &= slow - 1;
        let (q, e) = (Vec2::new(px[l], py[l]), Vec2::new(dx[l], dy[l]));
        let (p, d) = if ARGOS {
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
        m.set_pos(l, p);
        m.set_dir(l, d);
    }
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

    /// The baseline copy of [`step_swarm`] (as `multiversion` builds it for a CPU without
    /// AVX2: the same body in a function without target features).
    fn step_swarm_baseline<const ARGOS: bool>(
        s: Swarm<'_>,
        robots: usize,
        k: &StepConstants,
        visit: &mut Vec<u32>,
    ) {
        step_swarm_lanes::<Sse, ARGOS>(s, robots, k, visit);
    }

    /// The swarm state [`step_swarm`] works on.
    #[derive(Clone, PartialEq, Debug)]
    struct State {
        lanes: Vec<MotionLanes>,
        pos: Vec<Vec2>,
        dir: Vec<Vec2>,
        prev_pos: Vec<Vec2>,
        steps: Vec<Real>,
        visit: Vec<u32>,
    }

    impl State {
        fn step<const ARGOS: bool>(
            &mut self,
            left: &[Real],
            right: &[Real],
            clear: &[bool],
            k: &StepConstants,
            dispatched: bool,
        ) {
            let s = Swarm {
                lanes: &mut self.lanes,
                left,
                right,
                clear,
                pos: &mut self.pos,
                dir: &mut self.dir,
                prev_pos: &mut self.prev_pos,
                steps: &mut self.steps,
            };
            let n = left.len();
            if dispatched {
                step_swarm::<ARGOS>(s, n, k, &mut self.visit);
            } else {
                step_swarm_baseline::<ARGOS>(s, n, k, &mut self.visit);
            }
        }
        /// Every value's bits, in a fixed order.
        fn bits(&self) -> Vec<u32> {
            let mut b = Vec::new();
            for m in &self.lanes {
                for l in [
                    m.k_left, m.k_right, m.k_base, m.base, m.px, m.py, m.dx, m.dy, m.vx, m.vy, m.w,
                ] {
                    b.extend(l.map(Real::to_bits));
                }
            }
            for v in [&self.pos, &self.dir, &self.prev_pos] {
                b.extend(v.iter().flat_map(|v| [v.x.to_bits(), v.y.to_bits()]));
            }
            b.extend(self.steps.iter().map(|s| s.to_bits()));
            b.push(u32::MAX);
            b.extend(&self.visit);
            b
        }
    }

    /// Runs `robots` robots (a full group or more and a padded one) through [`step_swarm`]'s
    /// two copies and the scalar step with commands bounded by `max`, and compares every bit.
    fn lanes_against_scalar<const ARGOS: bool>(max: Real, substeps: u32, robots: usize) {
        let params = SimParams {
            motion_substeps: substeps,
            ..SimParams::default()
        };
        let k = StepConstants {
            lo: -max,
            hi: max,
            dt: 0.1,
            free2: 0.01 * 0.01,
            drive: Drive::new(&params, 0.1),
        };
        let mut unit = xorshift();
        let mut base = State {
            lanes: vec![MotionLanes::new(0.053); robots.div_ceil(LANES)],
            pos: vec![Vec2::ZERO; robots],
            dir: vec![Vec2::X; robots],
            prev_pos: vec![Vec2::ZERO; robots],
            steps: vec![0.0; robots],
            visit: Vec::new(),
        };
        for r in 0..robots {
            let (m, l) = (&mut base.lanes[r / LANES], r % LANES);
            m.k_left[l] = 1.0 + 0.3 * unit();
            m.k_right[l] = 1.0 + 0.3 * unit();
            m.k_base[l] = 1.0 + 0.3 * unit();
            m.base[l] = 0.053 * m.k_base[l];
        }
        let mut dispatched = base.clone();
        let (mut sp, mut sd) = (vec![Vec2::ZERO; robots], vec![Vec2::X; robots]);
        let mut sb = vec![BodyVelocity::default(); robots];
        let clamp = |v: Real| {
            if v.is_finite() {
                v.clamp(-max, max)
            } else {
                0.0
            }
        };
        let bits = |v: Vec2| (v.x.to_bits(), v.y.to_bits());
        let mut commands = vec![(0.0, 0.0); robots];
        let mut clear = vec![true; robots];
        for i in 0..3_000 {
            if i % 4 == 0 {
                for (r, c) in commands.iter_mut().enumerate() {
                    *c = command(i, r, &mut unit);
                }
            }
            for c in &mut clear {
                *c = unit() > -0.5;
            }
            let left: Vec<Real> = commands.iter().map(|c| c.0).collect();
            let right: Vec<Real> = commands.iter().map(|c| c.1).collect();
            base.step::<ARGOS>(&left, &right, &clear, &k, false);
            dispatched.step::<ARGOS>(&left, &right, &clear, &k, true);
            assert!(
                base.bits() == dispatched.bits(),
                "tick {i}: the copies differ"
            );
            let mut visit = Vec::new();
            for r in 0..robots {
                let (m, l) = (&base.lanes[r / LANES], r % LANES);
                let (cl, cr) = (clamp(commands[r].0), clamp(commands[r].1));
                let (vl, vr) = (cl * m.k_left[l], cr * m.k_right[l]);
                let old = sp[r];
                (sp[r], sd[r]) = if ARGOS {
                    let b = 0.053 * m.k_base[l];
                    argos_step(sp[r], sd[r], &mut sb[r], vl, vr, b, &k.drive)
                } else {
                    integrate_dir(sp[r], sd[r], vl, vr, 0.053 * m.k_base[l], k.dt)
                };
                let want = (bits(sp[r]), bits(sd[r]));
                assert_eq!((bits(base.pos[r]), bits(base.dir[r])), want, "tick {i}");
                assert_eq!((bits(m.pos(l)), bits(m.dir(l))), want, "tick {i}");
                assert_eq!(bits(base.prev_pos[r]), bits(old), "tick {i}");
                let step = (sp[r] - old).length();
                assert_eq!(base.steps[r].to_bits(), step.to_bits(), "tick {i}");
                if !clear[r] || (sp[r] - old).length_squared() >= k.free2 {
                    visit.push(r as u32);
                }
                if ARGOS {
                    let b = m.velocity(l);
                    assert_eq!(
                        (bits(b.v), b.w.to_bits()),
                        (bits(sb[r].v), sb[r].w.to_bits()),
                        "tick {i}"
                    );
                }
            }
            assert_eq!(base.visit, visit, "tick {i}");
            // Robots that run away or are no longer finite start again.
            for r in 0..robots {
                if !(sp[r].is_finite() && sd[r].is_finite()) || sp[r].length() > 1e3 {
                    (sp[r], sd[r], sb[r]) = (Vec2::ZERO, Vec2::Y, BodyVelocity::default());
                    for s in [&mut base, &mut dispatched] {
                        let (m, l) = (&mut s.lanes[r / LANES], r % LANES);
                        m.set_pos(l, Vec2::ZERO);
                        m.set_dir(l, Vec2::Y);
                        m.set_velocity(l, sb[r]);
                    }
                }
            }
        }
    }

    #[test]
    fn the_lane_steps_are_the_scalar_steps_bit_for_bit() {
        // Both copies of `step_swarm` are compared; on x86-64 the dispatched one is the AVX2
        // copy where the CPU has AVX2.
        #[cfg(target_arch = "x86_64")]
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 here: the dispatched copy is the baseline");
        }
        for substeps in [1, 2, 10] {
            lanes_against_scalar::<true>(0.2, substeps, 19);
        }
        lanes_against_scalar::<false>(0.2, 10, 19);
        // One full group, no tail; a tail alone.
        lanes_against_scalar::<true>(0.2, 10, 8);
        lanes_against_scalar::<false>(0.2, 10, 5);
        // A speed bound past the polynomials' range, and a bound of zero (signed zeros).
        lanes_against_scalar::<true>(40.0, 10, 19);
        lanes_against_scalar::<false>(40.0, 10, 19);
        lanes_against_scalar::<true>(0.0, 10, 19);
        lanes_against_scalar::<false>(0.0, 10, 19);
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
