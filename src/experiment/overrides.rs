//! The checks of an override's value (`sim.NAME = 0.1`, `concept.weight = 2`), and setting
//! a simulator parameter from one: below the experiment file's lowering, which judges every
//! override by them, and the trial, which applies them.

use crate::check::Quantity;
use crate::check::lints::experiment::{BAD_OVERRIDE, PARAMETER_RANGE};
use crate::diag::{Diagnostic, Span};
use crate::sim::SimParams;

/// Why a `sim.NAME` override cannot be applied.
#[derive(Debug, Clone, PartialEq)]
pub enum SimParamError {
    /// No simulator parameter has this name (message with a did-you-mean).
    Unknown(String),
    /// The value has a unit of another dimension than the parameter's.
    Unit(String),
    /// The parameter exists but is fixed, or the value is outside its range
    /// ([`crate::sim::params::PARAMS`]), not finite, or beyond f32.
    Range(String),
}

impl SimParamError {
    pub fn message(&self) -> &str {
        match self {
            SimParamError::Unknown(m) | SimParamError::Unit(m) | SimParamError::Range(m) => m,
        }
    }
    /// The diagnostic at `span`: `bad-override` for an unknown name, `parameter-range`
    /// for a value its parameter cannot take.
    pub fn at(&self, span: Span) -> Diagnostic {
        match self {
            SimParamError::Unknown(m) | SimParamError::Unit(m) => BAD_OVERRIDE.at(span, m.clone()),
            SimParamError::Range(m) => PARAMETER_RANGE.at(span, m.clone()),
        }
    }
}

/// The smallest value a parameter that must be positive can take, and why: below it, what
/// the parameter controls no longer happens in the simulation (a robot whose top speed moves
/// it less per tick than an f32 position in a 10 m arena resolves never moves).
fn physical_minimum(name: &str) -> Option<(f64, &'static str)> {
    match name {
        "max_wheel_speed" => Some((
            1e-4,
            "slower, a robot moves less than 0.01 mm per tick, about what a position in a 10 m arena resolves, and stands still",
        )),
        _ => None,
    }
}

/// Checks that simulator parameter `name` (without the `sim.` prefix) can be set to `value`
/// (SI units): it exists, is settable, and `value` is within its range in
/// [`crate::sim::params::PARAMS`].
pub fn check_sim_parameter(name: &str, q: Quantity) -> Result<(), SimParamError> {
    let value = q.value;
    use crate::sim::params::{PARAMS, ParamInfo};
    let Some(info) = ParamInfo::named(name) else {
        let names = PARAMS.iter().filter(|p| p.settable).map(|p| p.name);
        let help = crate::diag::suggest(name, names)
            .map(|s| format!(" (did you mean `sim.{s}`?)"))
            .unwrap_or_default();
        return Err(SimParamError::Unknown(format!(
            "unknown simulator parameter `sim.{name}`{help}"
        )));
    };
    if !info.settable {
        return Err(SimParamError::Range(format!(
            "`sim.{name}` is fixed ({}) and cannot be set",
            info.range
        )));
    }
    let want = match info.unit {
        "m" => crate::check::Dim::LENGTH,
        "m/s" => crate::check::Dim::SPEED,
        "rad" => crate::check::Dim::ANGLE,
        _ => crate::check::Dim::NONE,
    };
    // A plain number is taken in the parameter's SI unit.
    if !q.dim.is_none() && q.dim != want {
        return Err(SimParamError::Unit(format!(
            "`sim.{name}` is in {}, not {}",
            info.unit, q.dim
        )));
    }
    // NOTE: the simulator holds every parameter as f32: a value that is not a normal f32 (a
    // subnormal like 1e-46, which f32 keeps inexactly or as 0) would run another value than
    // the one written, and a parameter that must be positive would silently become 0.
    let held = value as f32;
    if value != 0.0 && value.is_finite() && value.abs() <= f32::MAX as f64 && !held.is_normal() {
        return Err(SimParamError::Range(format!(
            "`sim.{name}` = {value:e} is too small for the simulator, which holds parameters as f32 numbers: the smallest it holds exactly is {:e}; write 0 for none",
            f32::MIN_POSITIVE
        )));
    }
    if let Some((min, why)) = physical_minimum(name)
        && value < min
        && info.allows(value)
    {
        return Err(SimParamError::Range(format!(
            "`sim.{name}` = {value:e} {} is below its physical minimum of {min:e} {}: {why}",
            info.unit, info.unit
        )));
    }
    if !info.allows(value) {
        let unit = match info.unit {
            u @ ("m" | "m/s" | "rad") => format!(" {u}"),
            _ => String::new(),
        };
        let mut m = format!(
            "`sim.{name}` must be in {}{unit}, not {value}",
            info.bounds_text()
        );
        if value > info.max && info.max <= 1.0 && value / 100.0 <= info.max && value >= 1.0 {
            m.push_str(&format!(
                " (a percentage? write {} for {value}%)",
                value / 100.0
            ));
        }
        return Err(SimParamError::Range(m));
    }
    Ok(())
}

/// Checks a value any override may take: finite, and within f32 (the simulator and the plan
/// hold values as f32, where `1e39` is infinite). The message names `path`.
pub fn check_override_value(path: &str, q: Quantity) -> Result<(), String> {
    if !q.value.is_finite() {
        Err(format!("override `{path}` is not a finite number"))
    } else if q.value.abs() > f32::MAX as f64 {
        Err(format!(
            "override `{path}` = {:e} is beyond f32 (largest about 3.4e38): the simulator would hold infinity",
            q.value
        ))
    } else {
        Ok(())
    }
}

/// What is wrong with the quantity `q` given to override `path`, if anything.
#[derive(Debug)]
pub enum OverrideFault {
    /// Not finite, or beyond f32 ([`check_override_value`]'s message).
    Value(String),
    /// A `sim.` path that is not a settable parameter, or a value outside its range.
    Sim(SimParamError),
}

/// The checks every override's quantity passes, in order: [`check_override_value`], then
/// for a `sim.` path [`check_sim_parameter`]. The experiment file's check and its draft
/// (which leaves out the overrides that fail) both judge by this.
pub fn override_fault(path: &str, q: Quantity) -> Option<OverrideFault> {
    if let Err(e) = check_override_value(path, q) {
        return Some(OverrideFault::Value(e));
    }
    let name = path.strip_prefix("sim.")?;
    check_sim_parameter(name, q).err().map(OverrideFault::Sim)
}

/// Parses an override as written (`--set`, an experiment's `overrides`): a number with an
/// optional unit (`-0.4 m/s`), or, for a `sim.` parameter that takes a name (`sim.motion`),
/// one of its names, held as the name's number.
pub fn parse_override(path: &str, text: &str) -> Result<Quantity, String> {
    use crate::sim::params::{CHOICE_UNIT, ParamInfo, choice_value};
    let Some(name) = path.strip_prefix("sim.") else {
        return Quantity::parse(text);
    };
    match ParamInfo::named(name) {
        Some(info) if info.unit == CHOICE_UNIT => choice_value(name, text)
            .map(Quantity::plain)
            .ok_or_else(|| format!("`{path}` is one of {}, not `{}`", info.range, text.trim())),
        _ => Quantity::parse(text),
    }
}

/// How to write a value of override `path`, for a help line.
pub fn override_help(path: &str) -> String {
    use crate::sim::params::{CHOICE_UNIT, ParamInfo};
    match path.strip_prefix("sim.").and_then(ParamInfo::named) {
        Some(info) if info.unit == CHOICE_UNIT => format!("write one of {}", info.range),
        _ => "write a number, optionally with a unit: \"-0.4 m/s\", \"2 m\", \"0.5\"".into(),
    }
}

/// Sets simulator parameter `name` (without the `sim.` prefix) to `value` (SI units), after
/// [`check_sim_parameter`].
pub fn set_sim_parameter(
    params: &mut SimParams,
    name: &str,
    q: Quantity,
) -> Result<(), SimParamError> {
    check_sim_parameter(name, q)?;
    // `check_sim_parameter` found the parameter and found it settable.
    if let Some(info) = crate::sim::params::ParamInfo::named(name) {
        info.assign(params, q.value);
    }
    Ok(())
}
