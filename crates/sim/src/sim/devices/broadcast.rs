//! `broadcast`: the range-and-bearing emitter, written by the controller into
//! [`ActuatorFrame::broadcast`](crate::sim::frame::ActuatorFrame); delivered next tick by
//! `messages`.

use super::{Class, DeviceRow, Index, Unit};

pub const ROW: DeviceRow = DeviceRow {
    name: "broadcast",
    class: Class::Actuator,
    index: Index::None,
    range: (0.0, 1.0),
    unit: Unit::None,
    doc: "range-and-bearing emitter; a knowledge node sends while it is above 0.5",
};
