//! The device table: every sensor and actuator a concept can bind, built from the simulator's
//! device files (`crates/sim/src/sim/devices/`, one per device: its row with the name in the
//! language, index, range, unit and doc, its frame column and its sense pass) and their list
//! ([`fcmsim_sim::with_devices!`]), and how a concept reads a value from the sensor frame.
//!
//! The checker resolves `sensor x = proximity(3)` through [`device_by_name`] and
//! [`Device::bind`], the plan display names a binding through [`Binding::name`], the
//! compiler validates indices against [`Index`], and the evaluator reads values through
//! [`SensorDevice::read`] and [`SensorDevice::read_swarm`] (a stream's item count through
//! [`StreamDevice::read`] and [`StreamDevice::read_swarm`]). [`Device`], [`DEVICES`],
//! [`SensorDevice`], [`StreamDevice`] and every `match` over the sensors and streams here
//! are made from the list: a new sensor or stream writes nothing here.

use crate::math::Real;
use crate::sim::devices::{DeviceRow, Items, Reading};
use crate::sim::frame::SensorFrame;

/// A wheel's side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

pub use crate::sim::devices::{Class, Index};

/// `$then`, with `$_ty` dropped: lets a sensor's optional index type of the list stand for
/// its index in a pattern or an expression.
macro_rules! index {
    ($_ty:ty, $then:tt) => {
        $then
    };
}

/// Builds [`Device`], [`DEVICES`], [`SensorDevice`] (one variant per sensor, holding its
/// index if its call takes one) and [`StreamDevice`] (one per stream), the arms of
/// [`Device::bind`] and [`Binding::device`] for the sensors and streams, and how a concept
/// reads each one ([`SensorDevice::read`], [`SensorDevice::read_swarm`]: its file's
/// [`Reading`]; [`StreamDevice::read`], [`StreamDevice::read_swarm`]: its column's [`Items`]),
/// from the simulator's device list ([`fcmsim_sim::with_devices!`]).
macro_rules! device_table {
    (
        sensors: [$($(#[$m:meta])* $s:ident: $S:ident $(($i:ty))?),* $(,)?],
        streams: [$($(#[$tm:meta])* $t:ident: $T:ident),* $(,)?],
        actuators: [$($a:ident: $A:ident),* $(,)?] $(,)?
    ) => {
        /// Every device, in the order of [`DEVICES`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Device {
            $($(#[$m])* $S,)*
            $($(#[$tm])* $T,)*
            $($A,)*
        }

        /// The device table, in the order of [`Device`] (and of the checker's list of known
        /// names): the rows of the simulator's device files.
        pub const DEVICES: &[DeviceSpec] = &[
            $($(#[$m])* DeviceSpec { device: Device::$S, row: &crate::sim::devices::$s::ROW },)*
            $($(#[$tm])* DeviceSpec { device: Device::$T, row: &crate::sim::devices::$t::ROW },)*
            $(DeviceSpec { device: Device::$A, row: &crate::sim::devices::$a::ROW },)*
        ];

        impl Device {
            /// The binding of this device with `index` (an index for [`Index::Count`]
            /// devices, 0 left / 1 right for the wheel, ignored otherwise).
            pub fn bind(self, index: u8) -> Binding {
                match self {
                    $($(#[$m])* Device::$S => Binding::Sensor(SensorDevice::$S $((index!($i, index)))?),)*
                    $($(#[$tm])* Device::$T => Binding::Stream(StreamDevice::$T),)*
                    Device::Wheel => Binding::Wheel(if index == 0 { Side::Left } else { Side::Right }),
                    Device::Broadcast => Binding::Broadcast,
                }
            }
        }

        /// Sensor devices with a numeric value, with their index (`proximity(3)`).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum SensorDevice {
            $($(#[$m])* $S $(($i))?,)*
        }

        /// Sensor devices that deliver a stream (consumed only by knowledge concepts).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum StreamDevice {
            $($(#[$tm])* $T,)*
        }

        impl StreamDevice {
            /// The stream's device.
            fn device(self) -> Device {
                match self {
                    $($(#[$tm])* StreamDevice::$T => Device::$T,)*
                }
            }

            /// Robot `r`'s value of the stream: the number of items this tick (its column's
            /// [`Items`]; 0 for odometry).
            #[inline(always)]
            pub fn read(self, f: &SensorFrame, r: usize) -> Real {
                match self {
                    $($(#[$tm])* StreamDevice::$T => Items::items(&f.$t, r),)*
                }
            }

            /// Every robot's value of the stream into `out` (one per robot), as
            /// [`Self::read`]: a pass over its column.
            #[inline(always)]
            pub fn read_swarm(self, f: &SensorFrame, out: &mut [Real]) {
                match self {
                    $($(#[$tm])* StreamDevice::$T => Items::items_swarm(&f.$t, out),)*
                }
            }
        }

        impl SensorDevice {
            /// The sensor's device and its index, if its call takes one.
            fn device(self) -> (Device, Option<u8>) {
                match self {
                    $($(#[$m])* SensorDevice::$S $((index!($i, i)))? => {
                        (Device::$S, None $(.or(Some(index!($i, i))))?)
                    })*
                }
            }


            /// Robot `r`'s value of the device, `lo..hi` the concept's range (analogue
            /// readings are clamped to it; flags are 0 or 1).
            #[inline(always)]
            pub fn read(self, f: &SensorFrame, r: usize, lo: Real, hi: Real) -> Real {
                match self {
                    $($(#[$m])* SensorDevice::$S $((index!($i, k)))? => {
                        let index = 0 $(+ index!($i, k))?;
                        <crate::sim::devices::$s::$S as Reading>::read(&f.$s, r, index, lo, hi)
                    })*
                }
            }

            /// Every robot's value of the device into `out` (one per robot), as
            /// [`Self::read`]: its file's pass over its column.
            #[inline(always)]
            pub fn read_swarm(self, f: &SensorFrame, lo: Real, hi: Real, out: &mut [Real]) {
                match self {
                    $($(#[$m])* SensorDevice::$S $((index!($i, k)))? => {
                        let index = 0 $(+ index!($i, k))?;
                        <crate::sim::devices::$s::$S as Reading>::read_swarm(&f.$s, index, lo, hi, out)
                    })*
                }
            }
        }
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
            Binding::Sensor(sensor) => sensor.device(),
            Binding::Stream(stream) => (stream.device(), None),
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
