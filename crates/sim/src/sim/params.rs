//! Physical and sensor parameters of the simulated e-puck, with the reference study's defaults.

use crate::math::{Real, TICKS_PER_SECOND};
pub use crate::sim::motion::Motion;

/// E-puck body radius, m.
pub const EPUCK_RADIUS: Real = 0.035;
/// E-puck wheel distance (axle length), m.
pub const EPUCK_WHEEL_DISTANCE: Real = 0.053;
/// E-puck full wheel speed, m/s.
pub const EPUCK_MAX_WHEEL_SPEED: Real = 0.2;
/// Proximity sensor angles ps0..ps7 in the robot frame, degrees, counter-clockwise.
pub const PROXIMITY_ANGLES_DEG: [Real; 8] = [17.0, 50.0, 90.0, 150.0, -150.0, -90.0, -50.0, -17.0];
/// E-puck body mass in ARGoS 3, kg (`robots/e-puck/simulator/dynamics2d_epuck_model.cpp:16`).
pub const EPUCK_MASS: Real = 0.4;
/// E-puck body moment of inertia in ARGoS 3, kg m^2: `cpMomentForCircle(0.4, 0, 0.035 +
/// 0.035)` (`dynamics2d_epuck_model.cpp:47-51`), `m r^2 / 2` of a 0.07 m disc
/// (`chipmunk/src/chipmunk.c:71-74`): ARGoS passes the diameter where the radius belongs.
pub const EPUCK_INERTIA: Real = 9.8e-4;
/// Largest force and torque of the e-puck's differential steering joints in ARGoS 3, N and
/// N m (`dynamics2d_epuck_model.cpp:22-23`).
pub const EPUCK_MAX_FORCE: Real = 1.5;
pub const EPUCK_MAX_TORQUE: Real = 1.5;
/// Physics substeps per tick of ARGoS 3's engines by default (`iterations`,
/// `src/core/simulator/physics_engine/physics_engine.cpp:179`).
pub const ARGOS_SUBSTEPS: u32 = 10;
/// Ground sensor positions in the robot frame (x forward, y left), m.
pub const GROUND_SENSORS: [[Real; 2]; 3] = [[0.03, -0.009], [0.03, 0.0], [0.03, 0.009]];

/// Farthest a ground sensor sits from the robot centre, rounded up, m: floor paint is
/// binned with this margin, so the paint of a robot's own cell covers all three sensors.
pub const GROUND_REACH: Real = 0.05;

/// One simulator parameter as `fcmsim params` lists it.
#[derive(Clone, Copy, Debug)]
pub struct ParamInfo {
    pub name: &'static str,
    pub unit: &'static str,
    /// Valid values, as text (`bounds_text` of `min`/`max`, a unit test checks it).
    pub range: &'static str,
    /// Smallest valid value; excluded when `min_exclusive` (`> 0`).
    pub min: f64,
    pub min_exclusive: bool,
    /// Largest valid value (included). Every bound is finite and well inside f32, so a value
    /// in range is exactly what the simulator's f32 field holds, never infinite.
    pub max: f64,
    pub meaning: &'static str,
    /// Whether `--set sim.NAME=VALUE` (and experiment overrides) can change it.
    pub settable: bool,
    /// The field's value as a number ([`ParamValue::value`]).
    get: fn(&SimParams) -> f64,
    /// Writes a number into the field ([`ParamValue::assign`]).
    set: fn(&mut SimParams, f64),
}

/// A parameter field's type as a number: how [`all_params`] reads it and
/// [`ParamInfo::assign`] writes it.
pub trait ParamValue {
    /// The value as listed (an `f32` through its shortest decimal, so 0.05 reads 0.05 and not
    /// 0.05000000074505806 in side-cars and listings; a name as its index).
    fn value(&self) -> f64;
    /// Sets the value from a number in the parameter's range.
    fn assign(&mut self, v: f64);
}

impl ParamValue for Real {
    fn value(&self) -> f64 {
        self.to_string().parse::<f64>().unwrap_or(*self as f64)
    }
    fn assign(&mut self, v: f64) {
        *self = v as Real;
    }
}

impl ParamValue for f64 {
    fn value(&self) -> f64 {
        *self
    }
    fn assign(&mut self, v: f64) {
        *self = v;
    }
}

impl ParamValue for u32 {
    fn value(&self) -> f64 {
        *self as f64
    }
    fn assign(&mut self, v: f64) {
        *self = v as u32;
    }
}

impl ParamValue for Motion {
    fn value(&self) -> f64 {
        *self as u8 as f64
    }
    fn assign(&mut self, v: f64) {
        *self = Motion::from_value(v).unwrap_or_default();
    }
}

/// Declares [`SimParams`] (fields, documentation, `Default`) and [`PARAMS`] (one row per
/// field, in field order, with accessors) from one list: a parameter is named once.
macro_rules! sim_params {
    ($(
        $(#[$doc:meta])*
        $field:ident: $ty:ty = $default:expr => { $($key:ident: $val:expr),* $(,)? },
    )*) => {
        /// Parameters of one simulated trial. `Default` gives the reference study's e-puck.
        #[derive(Clone, Debug, PartialEq)]
        pub struct SimParams {
            $($(#[$doc])* pub $field: $ty,)*
        }

        impl Default for SimParams {
            fn default() -> SimParams {
                SimParams {
                    $($field: $default,)*
                }
            }
        }

        /// Every simulator parameter, in [`SimParams`] field order.
        pub const PARAMS: &[ParamInfo] = &[$(
            ParamInfo {
                name: stringify!($field),
                $($key: $val,)*
                get: |p| ParamValue::value(&p.$field),
                set: |p, v| ParamValue::assign(&mut p.$field, v),
            },
        )*];
    };
}

sim_params! {
/// Body radius, m. Default 0.035.
robot_radius: Real = EPUCK_RADIUS => {
    unit: "m",
    range: "> 0, <= 1",
    min: 0.0,
    min_exclusive: true,
    max: 1.0,
    meaning: "e-puck body radius",
    settable: false,
},
/// Nominal wheel distance, m. Default 0.053.
wheel_distance: Real = EPUCK_WHEEL_DISTANCE => {
    unit: "m",
    range: "> 0, <= 1",
    min: 0.0,
    min_exclusive: true,
    max: 1.0,
    meaning: "nominal wheel distance (axle length)",
    settable: false,
},
/// Largest wheel speed magnitude, m/s; commands are clamped to +-this. Default 0.2.
max_wheel_speed: Real = EPUCK_MAX_WHEEL_SPEED => {
    unit: "m/s",
    range: "> 0, <= 0.2",
    min: 0.0,
    min_exclusive: true,
    max: 0.2,
    meaning: "largest wheel speed, at most the e-puck's; commands are clamped to +-this",
    settable: true,
},
/// Simulation ticks per second, 1/s. Default 10.
ticks_per_second: u32 = TICKS_PER_SECOND => {
    unit: "1/s",
    range: "10 (fixed)",
    min: 10.0,
    min_exclusive: false,
    max: 10.0,
    meaning: "simulation ticks per second",
    settable: false,
},
/// Proximity range beyond the body surface, m: readings are 0 farther away. Default 0.05.
proximity_range: Real = 0.05 => {
    unit: "m",
    range: "0..0.06",
    min: 0.0,
    min_exclusive: false,
    max: 0.06,
    meaning: "IR range beyond the body surface; readings are 0 farther away (the IR curve rises again beyond 0.062 m)",
    settable: true,
},
/// Half-width of the uniform noise added to every proximity reading (then clamped to
/// [0, 1]), reading units. Default 0.05, the study's experiments' (without it a robot that
/// walks straight and turns away from walls settles into near-periodic orbits).
proximity_noise: Real = 0.05 => {
    unit: "reading",
    range: "0..1",
    min: 0.0,
    min_exclusive: false,
    max: 1.0,
    meaning: "half-width of uniform noise on every IR reading (65536 levels, then clamped to 0..1); 0 = off",
    settable: true,
},
/// Camera range, m, centre of the robot to centre of the cylinder; walls occlude, other
/// cylinders and robots do not. Default 0.5.
camera_range: Real = 0.5 => {
    unit: "m",
    range: "0..1000",
    min: 0.0,
    min_exclusive: false,
    max: 1000.0,
    meaning: "camera range, robot centre to cylinder centre; walls occlude",
    settable: true,
},
/// Range-and-bearing range, m, centre to centre; links are blocked by walls only (not by
/// cylinders or robots). Default 0.5.
rab_range: Real = 0.5 => {
    unit: "m",
    range: "0..1000",
    min: 0.0,
    min_exclusive: false,
    max: 1000.0,
    meaning: "range-and-bearing range, centre to centre; walls block",
    settable: true,
},
/// Probability that one message is lost on one link, 0..1. Default 0 (off).
rab_drop: f64 = 0.0 => {
    unit: "probability",
    range: "0..1",
    min: 0.0,
    min_exclusive: false,
    max: 1.0,
    meaning: "chance that one message is lost on one link",
    settable: true,
},
/// Half-width of the uniform noise on received range, m. Default 0 (off).
rab_range_noise: Real = 0.0 => {
    unit: "m",
    range: "0..1000",
    min: 0.0,
    min_exclusive: false,
    max: 1000.0,
    meaning: "half-width of uniform noise on received range",
    settable: true,
},
/// Half-width of the uniform noise on received bearing, rad. Default 0 (off).
rab_bearing_noise: Real = 0.0 => {
    unit: "rad",
    range: "0..3.141592653589793",
    min: 0.0,
    min_exclusive: false,
    max: std::f64::consts::PI,
    meaning: "half-width of uniform noise on received bearing",
    settable: true,
},
/// Systematic odometry error e: each robot's left and right wheel diameter factors and
/// wheelbase factor are drawn uniformly in [1 - e, 1 + e] (e capped at 0.9), dimensionless.
/// Default 0 (off).
odometry_error: Real = 0.0 => {
    unit: "factor",
    range: "0..0.9",
    min: 0.0,
    min_exclusive: false,
    max: 0.9,
    meaning: "systematic odometry error e: wheel and wheelbase factors drawn in [1-e, 1+e]",
    settable: true,
},
/// Most rounds of contact projection per tick (rounds stop early once nothing
/// overlaps). Default 32.
contact_iterations: u32 = 32 => {
    unit: "rounds",
    range: "1..1000",
    min: 1.0,
    min_exclusive: false,
    max: 1000.0,
    meaning: "most rounds of contact projection per tick",
    settable: false,
},
/// How the e-puck's body moves ([`crate::sim::motion`]): [`Motion::Argos`] (the default),
/// ARGoS 3's dynamics2d differential steering with the constants below, which matches
/// ARGoS's walker and is the simulator the study ran in (issue 28, `docs/motion-model.md`),
/// or [`Motion::Arc`], the exact arc of a differential drive without inertia (the default
/// until issue 28; `sim.motion = arc` reproduces results made before).
motion: Motion = Motion::Argos => {
    unit: "model",
    range: "arc, argos",
    min: 0.0,
    min_exclusive: false,
    max: 1.0,
    meaning: "e-puck motion model: arc (exact arc, 0) or argos (ARGoS 3 dynamics2d differential steering, 1)",
    settable: true,
},
/// ARGoS model: body mass, kg. Default 0.4 ([`EPUCK_MASS`]).
body_mass: Real = EPUCK_MASS => {
    unit: "kg",
    range: "> 0, <= 100",
    min: 0.0,
    min_exclusive: true,
    max: 100.0,
    meaning: "argos motion: body mass (ARGoS's e-puck)",
    settable: false,
},
/// ARGoS model: body moment of inertia, kg m^2. Default 9.8e-4 ([`EPUCK_INERTIA`]).
body_inertia: Real = EPUCK_INERTIA => {
    unit: "kg m^2",
    range: "> 0, <= 100",
    min: 0.0,
    min_exclusive: true,
    max: 100.0,
    meaning: "argos motion: body moment of inertia (ARGoS's e-puck)",
    settable: false,
},
/// ARGoS model: largest force of the linear steering joint, N (ARGoS's
/// `<dynamics2d><differential_steering max_force=...>`). Default 1.5.
max_drive_force: Real = EPUCK_MAX_FORCE => {
    unit: "N",
    range: "> 0, <= 1000",
    min: 0.0,
    min_exclusive: true,
    max: 1000.0,
    meaning: "argos motion: largest force of the steering joint (ARGoS's max_force)",
    settable: true,
},
/// ARGoS model: largest torque of the angular steering joint, N m (`max_torque`).
/// Default 1.5.
max_drive_torque: Real = EPUCK_MAX_TORQUE => {
    unit: "N m",
    range: "> 0, <= 1000",
    min: 0.0,
    min_exclusive: true,
    max: 1000.0,
    meaning: "argos motion: largest torque of the steering joint (ARGoS's max_torque)",
    settable: true,
},
/// ARGoS model: physics substeps per tick (the engine's `iterations`). Default 10.
motion_substeps: u32 = ARGOS_SUBSTEPS => {
    unit: "substeps",
    range: "1..1000",
    min: 1.0,
    min_exclusive: false,
    max: 1000.0,
    meaning: "argos motion: physics substeps per tick (ARGoS's iterations)",
    settable: false,
},}

/// The value of every parameter of `p`, in [`PARAMS`] order.
pub fn all_params(p: &SimParams) -> Vec<(&'static str, f64)> {
    PARAMS.iter().map(|i| (i.name, (i.get)(p))).collect()
}

/// The unit of a parameter that takes a name (`sim.motion`): its value is the name's index
/// in [`Motion::NAMES`].
pub const CHOICE_UNIT: &str = "model";

/// The value of parameter `name` written as `text`, when the parameter takes a name and
/// `text` is one (`motion`, `argos` -> 1).
pub fn choice_value(name: &str, text: &str) -> Option<f64> {
    let info = ParamInfo::named(name)?;
    (info.unit == CHOICE_UNIT)
        .then(|| Motion::named(text.trim()))
        .flatten()
        .map(|m| m as u8 as f64)
}

impl ParamInfo {
    /// This parameter's value in `p`, as [`all_params`] lists it.
    pub fn value(&self, p: &SimParams) -> f64 {
        (self.get)(p)
    }
    /// Sets this parameter of `p` to `value`, which the caller has checked against the
    /// range ([`ParamInfo::allows`]) and [`ParamInfo::settable`].
    pub fn assign(&self, p: &mut SimParams, value: f64) {
        (self.set)(p, value)
    }
    /// The parameter of this name (without the `sim.` prefix).
    pub fn named(name: &str) -> Option<&'static ParamInfo> {
        PARAMS.iter().find(|p| p.name == name)
    }
    /// Whether `value` is in this parameter's range (false for NaN and infinities).
    pub fn allows(&self, value: f64) -> bool {
        let above = if self.min_exclusive {
            value > self.min
        } else {
            value >= self.min
        };
        above && value <= self.max && (self.unit != CHOICE_UNIT || value.fract() == 0.0)
    }
    /// The range as `min..max` or `> min, <= max`, for messages.
    pub fn bounds_text(&self) -> String {
        if self.unit == CHOICE_UNIT {
            Motion::NAMES.join(", ")
        } else if self.min_exclusive {
            format!("> {}, <= {}", self.min, self.max)
        } else if self.min == self.max {
            format!("{} (fixed)", self.min)
        } else {
            format!("{}..{}", self.min, self.max)
        }
    }
}

impl SimParams {
    /// Duration of one tick, s.
    pub fn tick_seconds(&self) -> Real {
        1.0 / self.ticks_per_second as Real
    }
    /// Converts ticks to seconds.
    pub fn seconds(&self, ticks: u64) -> f64 {
        ticks as f64 / self.ticks_per_second as f64
    }
}

/// The study's IR response: reading for a free distance `d` (m) between the body surface and
/// the obstacle along the ray, `298.701 d^2 - 36.8961 d + 1.08212` clamped to [0, 1], and 0
/// beyond `range` (0.05 m by default).
#[inline]
pub fn proximity_response(d: Real, range: Real) -> Real {
    if d > range {
        return 0.0;
    }
    let d = d.max(0.0);
    (298.701 * d * d - 36.8961 * d + 1.08212).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn response_curve_endpoints() {
        assert_eq!(proximity_response(0.0, 0.05), 1.0);
        assert_eq!(proximity_response(0.06, 0.05), 0.0);
        let r = proximity_response(0.01, 0.05);
        assert!((r - (0.0298701 - 0.368961 + 1.08212)).abs() < 1e-5, "{r}");
    }

    #[test]
    fn every_parameter_is_listed_once() {
        let all = all_params(&SimParams::default());
        assert_eq!(all.len(), PARAMS.len());
        let mut names: Vec<_> = PARAMS.iter().map(|p| p.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), PARAMS.len());
        assert_eq!(all[5], ("proximity_noise", 0.05));
    }

    #[test]
    fn ranges_hold_the_defaults_and_agree_with_their_text() {
        for ((name, value), info) in all_params(&SimParams::default()).into_iter().zip(PARAMS) {
            assert!(info.allows(value), "default of {name} outside its range");
            assert!(info.min.is_finite() && info.max.is_finite() && info.min <= info.max);
            assert!(info.max < f32::MAX as f64, "{name}");
            assert_eq!(info.range, info.bounds_text(), "{name}");
        }
        assert!(!PARAMS[2].allows(f64::NAN));
        assert!(!PARAMS[2].allows(0.0));
        assert!(PARAMS[2].allows(0.2));
        assert!(!PARAMS[2].allows(0.25));
    }

    #[test]
    fn ground_sensors_lie_within_their_reach() {
        for [x, y] in GROUND_SENSORS {
            assert!((x * x + y * y).sqrt() < GROUND_REACH, "{x}, {y}");
        }
    }
}
