//! `wheel(left)`, `wheel(right)`: the wheels' linear speeds, written by the controller into
//! [`ActuatorFrame::left`](crate::sim::frame::ActuatorFrame) and `right`.

use super::{Class, DeviceRow, Index, Unit};
use crate::sim::params::EPUCK_MAX_WHEEL_SPEED;

pub const ROW: DeviceRow = DeviceRow {
    name: "wheel",
    class: Class::Actuator,
    index: Index::Side,
    range: (-EPUCK_MAX_WHEEL_SPEED, EPUCK_MAX_WHEEL_SPEED),
    unit: Unit::Speed,
    doc: "wheel speed, m/s",
};
