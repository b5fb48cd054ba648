//! The device table: every sensor and actuator a concept can bind, built from the simulator's
//! device files (`crates/sim/src/sim/devices/`, one per device: its row with the name in the
//! language, index, range, unit and doc, its frame column and its sense pass) and their list
//! ([`fcmsim_sim::with_devices!`]), and how a concept reads a value from the sensor frame.
//!
//! The checker resolves `sensor x = proximity(3)` through [`device_by_name`] and
//! [`Device::bind`], the plan display names a binding through [`Binding::name`], the
//! compiler validates indices against [`Index`], and the evaluator reads values through
//! [`SensorDevice::read`] and [`SensorDevice::read_swarm`]: a new sensor adds a
//! [`SensorDevice`] variant and its arms here (the compiler lists them).

use crate::math::Real;
use crate::sim::devices::DeviceRow;
use crate::sim::frame::{GROUND_COUNT, PROXIMITY_COUNT, SensorFrame};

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

pub use crate::sim::devices::{Class, Index};

/// Builds [`Device`] and [`DEVICES`] from the simulator's device list
/// ([`fcmsim_sim::with_devices!`]): one variant and one row per device file.
macro_rules! device_table {
    (
        sensors: [$($s:ident: $S:ident),* $(,)?],
        actuators: [$($a:ident: $A:ident),* $(,)?] $(,)?
    ) => {
        /// Every device, in the order of [`DEVICES`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Device {
            $($S,)*
            $($A,)*
        }

        /// The device table, in the order of [`Device`] (and of the checker's list of known
        /// names): the rows of the simulator's device files.
        pub const DEVICES: &[DeviceSpec] = &[
            $(DeviceSpec { device: Device::$S, row: &crate::sim::devices::$s::ROW },)*
            $(DeviceSpec { device: Device::$A, row: &crate::sim::devices::$a::ROW },)*
        ];
    };
}

fcmsim_sim::with_devices!(device_table);

/// One row of the device table: a device and its row ([`DeviceRow`]: name, class, index,
/// range, unit, doc), which the spec derefs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceSpec {
    pub device: Device,
    pub row: &'static DeviceRow,
}

impl std::ops::Deref for DeviceSpec {
    type Target = DeviceRow;
    fn deref(&self) -> &DeviceRow {
        self.row
    }
}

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
            StreamDevice::Camera => f.camera.count(r) as Real,
            StreamDevice::Messages => f.messages.count(r) as Real,
            StreamDevice::Odometry => 0.0,
        }
    }

    /// Every robot's value of the stream into `out` (one per robot), as [`Self::read`]: a
    /// pass over the offsets without a bounds check per robot.
    #[inline(always)]
    pub fn read_swarm(self, f: &SensorFrame, out: &mut [Real]) {
        let offsets = match self {
            StreamDevice::Camera => &f.camera.offsets,
            StreamDevice::Messages => &f.messages.offsets,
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
