//! The device table: every sensor and actuator a concept can bind, declared once (its name
//! in the language, its index, range, unit and how its value is read from the sensor frame).
//!
//! The checker resolves `sensor x = proximity(3)` through [`device_by_name`] and
//! [`Device::bind`], the plan display names a binding through [`Binding::name`], the
//! compiler validates indices against [`Index`], and the evaluator reads values through
//! [`SensorDevice::read`] and [`SensorDevice::read_swarm`]: adding a device is one variant
//! of [`Device`], one row of [`DEVICES`] and one arm in each `read`.

use crate::math::Real;
use crate::nodes::Unit;
use crate::sim::frame::{GROUND_COUNT, PROXIMITY_COUNT, SensorFrame};
use crate::sim::params::EPUCK_MAX_WHEEL_SPEED;

/// Sensor devices with a numeric value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorDevice {
    Proximity(u8),
    Ground(u8),
    OnTarget,
    OnGateway,
}

/// Sensor devices that deliver a stream (consumed only by knowledge concepts).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StreamDevice {
    Camera,
    Messages,
    Odometry,
}

/// A wheel's side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

/// Every device, in the order of [`DEVICES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Device {
    Proximity,
    Ground,
    OnTarget,
    OnGateway,
    Camera,
    Messages,
    Odometry,
    Wheel,
    Broadcast,
}

/// What a device is to a concept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// A number read every tick (`sensor x = proximity(0)`).
    Sensor,
    /// A stream of items, read by knowledge nodes; its value is the item count.
    Stream,
    /// Driven by incoming edges (`actuator x = wheel(left)`).
    Actuator,
}

/// The argument a device call takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Index {
    /// `on_target`.
    None,
    /// `proximity(i)` with `i` in `0..count`.
    Count(u8),
    /// `wheel(left)` or `wheel(right)`.
    Side,
}

/// One row of the device table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceSpec {
    pub device: Device,
    /// The call name in the language.
    pub name: &'static str,
    pub class: Class,
    pub index: Index,
    /// The value range of a concept bound to the device (SI units).
    pub range: (Real, Real),
    pub unit: Unit,
    /// One line for documentation: what the value is.
    pub doc: &'static str,
}

/// The device table, in the order of [`Device`] (and of the checker's list of known names).
pub const DEVICES: &[DeviceSpec] = &[
    DeviceSpec {
        device: Device::Proximity,
        name: "proximity",
        class: Class::Sensor,
        index: Index::Count(PROXIMITY_COUNT as u8),
        range: (0.0, 1.0),
        unit: Unit::None,
        doc: "IR proximity sensor ps0..ps7, 0 far to 1 touching, clamped to the concept's range",
    },
    DeviceSpec {
        device: Device::Ground,
        name: "ground",
        class: Class::Sensor,
        index: Index::Count(GROUND_COUNT as u8),
        range: (0.0, 1.0),
        unit: Unit::None,
        doc: "grey level under ground sensor 0..2, clamped to the concept's range",
    },
    DeviceSpec {
        device: Device::OnTarget,
        name: "on_target",
        class: Class::Sensor,
        index: Index::None,
        range: (0.0, 1.0),
        unit: Unit::None,
        doc: "1 while any ground sensor is over the target disk",
    },
    DeviceSpec {
        device: Device::OnGateway,
        name: "on_gateway",
        class: Class::Sensor,
        index: Index::None,
        range: (0.0, 1.0),
        unit: Unit::None,
        doc: "1 while any ground sensor is over gateway paint",
    },
    DeviceSpec {
        device: Device::Camera,
        name: "camera",
        class: Class::Stream,
        index: Index::None,
        range: (0.0, 1.0),
        unit: Unit::None,
        doc: "the blobs in view; value: how many this tick",
    },
    DeviceSpec {
        device: Device::Messages,
        name: "messages",
        class: Class::Stream,
        index: Index::None,
        range: (0.0, 1.0),
        unit: Unit::None,
        doc: "range-and-bearing messages received; value: how many this tick",
    },
    DeviceSpec {
        device: Device::Odometry,
        name: "odometry",
        class: Class::Stream,
        index: Index::None,
        range: (0.0, 1.0),
        unit: Unit::None,
        doc: "dead-reckoned pose; value: 0",
    },
    DeviceSpec {
        device: Device::Wheel,
        name: "wheel",
        class: Class::Actuator,
        index: Index::Side,
        range: (-EPUCK_MAX_WHEEL_SPEED, EPUCK_MAX_WHEEL_SPEED),
        unit: Unit::Speed,
        doc: "wheel speed, m/s",
    },
    DeviceSpec {
        device: Device::Broadcast,
        name: "broadcast",
        class: Class::Actuator,
        index: Index::None,
        range: (0.0, 1.0),
        unit: Unit::None,
        doc: "range-and-bearing emitter; a knowledge node sends while it is above 0.5",
    },
];

impl Device {
    /// The device's row of [`DEVICES`].
    pub fn spec(self) -> &'static DeviceSpec {
        &DEVICES[self as usize]
    }

    /// The binding of this device with `index` (an index for [`Index::Count`] devices, 0
    /// left / 1 right for the wheel, ignored otherwise).
    pub fn bind(self, index: u8) -> Binding {
        match self {
            Device::Proximity => Binding::Sensor(SensorDevice::Proximity(index)),
            Device::Ground => Binding::Sensor(SensorDevice::Ground(index)),
            Device::OnTarget => Binding::Sensor(SensorDevice::OnTarget),
            Device::OnGateway => Binding::Sensor(SensorDevice::OnGateway),
            Device::Camera => Binding::Stream(StreamDevice::Camera),
            Device::Messages => Binding::Stream(StreamDevice::Messages),
            Device::Odometry => Binding::Stream(StreamDevice::Odometry),
            Device::Wheel => Binding::Wheel(if index == 0 { Side::Left } else { Side::Right }),
            Device::Broadcast => Binding::Broadcast,
        }
    }
}

/// The device spec named `name` in the language.
pub fn device_by_name(name: &str) -> Option<&'static DeviceSpec> {
    DEVICES.iter().find(|d| d.name == name)
}

/// A concept's device: a device and its index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binding {
    Sensor(SensorDevice),
    Stream(StreamDevice),
    Wheel(Side),
    Broadcast,
}

impl Binding {
    /// The device bound and its index (wheel: 0 left, 1 right).
    pub fn device(self) -> (Device, Option<u8>) {
        match self {
            Binding::Sensor(SensorDevice::Proximity(i)) => (Device::Proximity, Some(i)),
            Binding::Sensor(SensorDevice::Ground(i)) => (Device::Ground, Some(i)),
            Binding::Sensor(SensorDevice::OnTarget) => (Device::OnTarget, None),
            Binding::Sensor(SensorDevice::OnGateway) => (Device::OnGateway, None),
            Binding::Stream(StreamDevice::Camera) => (Device::Camera, None),
            Binding::Stream(StreamDevice::Messages) => (Device::Messages, None),
            Binding::Stream(StreamDevice::Odometry) => (Device::Odometry, None),
            Binding::Wheel(Side::Left) => (Device::Wheel, Some(0)),
            Binding::Wheel(Side::Right) => (Device::Wheel, Some(1)),
            Binding::Broadcast => (Device::Broadcast, None),
        }
    }

    /// The binding as written in the language: `proximity(3)`, `wheel(left)`, `camera`.
    pub fn name(self) -> String {
        let (d, i) = self.device();
        let spec = d.spec();
        match (spec.index, i) {
            (Index::Side, Some(0)) => format!("{}(left)", spec.name),
            (Index::Side, _) => format!("{}(right)", spec.name),
            (Index::Count(_), Some(i)) => format!("{}({i})", spec.name),
            _ => spec.name.to_string(),
        }
    }

    /// Whether the index is within the device's count (a model built by hand may hold any).
    pub fn is_valid(self) -> bool {
        match self.device() {
            (d, Some(i)) => match d.spec().index {
                Index::Count(n) => i < n,
                _ => true,
            },
            _ => true,
        }
    }
}

impl SensorDevice {
    /// Robot `r`'s value of the device, `lo..hi` the concept's range (analogue readings are
    /// clamped to it; flags are 0 or 1).
    #[inline(always)]
    pub fn read(self, f: &SensorFrame, r: usize, lo: Real, hi: Real) -> Real {
        match self {
            SensorDevice::Proximity(k) => {
                clamp(f.proximity[r * PROXIMITY_COUNT + k as usize], lo, hi)
            }
            SensorDevice::Ground(k) => clamp(f.ground[r * GROUND_COUNT + k as usize], lo, hi),
            SensorDevice::OnTarget => f.on_target[r] as u8 as Real,
            SensorDevice::OnGateway => f.on_gateway[r] as u8 as Real,
        }
    }

    /// Every robot's value of the device into `out` (one per robot), as [`Self::read`].
    ///
    /// NOTE: the analogue arrays are robot-major in the frame; walking them in chunks keeps
    /// the loop free of index arithmetic so that it vectorises.
    #[inline(always)]
    pub fn read_swarm(self, f: &SensorFrame, lo: Real, hi: Real, out: &mut [Real]) {
        match self {
            SensorDevice::Proximity(k) => {
                for (o, p) in out
                    .iter_mut()
                    .zip(f.proximity.chunks_exact(PROXIMITY_COUNT))
                {
                    *o = clamp(p[k as usize], lo, hi);
                }
            }
            SensorDevice::Ground(k) => {
                for (o, g) in out.iter_mut().zip(f.ground.chunks_exact(GROUND_COUNT)) {
                    *o = clamp(g[k as usize], lo, hi);
                }
            }
            // The flags as plain passes over their column (a loop over `read` keeps its
            // match and a bounds check per robot).
            SensorDevice::OnTarget => flags(&f.on_target, out),
            SensorDevice::OnGateway => flags(&f.on_gateway, out),
        }
    }
}

/// `out[r] = flag[r]` as 0 or 1, as [`SensorDevice::read`] gives it.
#[inline(always)]
fn flags(flag: &[bool], out: &mut [Real]) {
    for (o, &b) in out.iter_mut().zip(flag) {
        *o = b as u8 as Real;
    }
}

impl StreamDevice {
    /// Robot `r`'s value of the stream: the number of items this tick (0 for odometry).
    #[inline(always)]
    pub fn read(self, f: &SensorFrame, r: usize) -> Real {
        match self {
            StreamDevice::Camera => (f.sighting_offsets[r + 1] - f.sighting_offsets[r]) as Real,
            StreamDevice::Messages => (f.inbox_offsets[r + 1] - f.inbox_offsets[r]) as Real,
            StreamDevice::Odometry => 0.0,
        }
    }

    /// Every robot's value of the stream into `out` (one per robot), as [`Self::read`]: a
    /// pass over the offsets without a bounds check per robot.
    #[inline(always)]
    pub fn read_swarm(self, f: &SensorFrame, out: &mut [Real]) {
        let offsets = match self {
            StreamDevice::Camera => &f.sighting_offsets,
            StreamDevice::Messages => &f.inbox_offsets,
            StreamDevice::Odometry => {
                out.fill(0.0);
                return;
            }
        };
        for (o, w) in out.iter_mut().zip(offsets.windows(2)) {
            *o = (w[1] - w[0]) as Real;
        }
    }
}

#[inline(always)]
fn clamp(x: Real, lo: Real, hi: Real) -> Real {
    let x = if x > lo { x } else { lo };
    if x < hi { x } else { hi }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_enum_order_and_names_are_unique() {
        for (i, d) in DEVICES.iter().enumerate() {
            assert_eq!(d.device as usize, i, "{} is out of order", d.name);
            assert_eq!(device_by_name(d.name).map(|x| x.device), Some(d.device));
        }
    }

    #[test]
    fn bindings_round_trip_through_their_device() {
        for d in DEVICES {
            let counts = match d.index {
                Index::Count(n) => n,
                Index::Side => 2,
                Index::None => 1,
            };
            for i in 0..counts {
                let b = d.device.bind(i);
                assert!(b.is_valid());
                assert_eq!(b.device().0, d.device);
                assert!(b.name().starts_with(d.name));
            }
        }
        assert!(!Binding::Sensor(SensorDevice::Proximity(8)).is_valid());
        assert_eq!(Binding::Wheel(Side::Left).name(), "wheel(left)");
        assert_eq!(Binding::Sensor(SensorDevice::Ground(2)).name(), "ground(2)");
    }
}
