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
        let x2 = x * x;
        let s = x + x
            * x2
            * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362880.0))));
        let c = 1.0
            + x2 * (-0.5
                + x2 * (1.0 / 24.0
                    + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0 + x2 * (-1.0 / 3628800.0)))));
        (s, c)
    } else {
        crate::math::sin_cos(x)
    }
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
