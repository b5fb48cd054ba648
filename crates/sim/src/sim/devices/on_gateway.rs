//! `on_gateway`: 1 while a ground sensor is over gateway paint (from `ground`'s pass).

use super::{Class, DeviceRow, Here, Index, Reading, Sense, Sensed, Unit, flags};
use crate::math::Real;
use crate::rng::Rng;

pub const ROW: DeviceRow = DeviceRow {
    name: "on_gateway",
    class: Class::Sensor,
    index: Index::None,
    range: (0.0, 1.0),
    unit: Unit::None,
    doc: "1 while any ground sensor is over gateway paint",
};

pub struct OnGateway;

impl Sense for OnGateway {
    type Column = Vec<bool>;
    type Rows<'a> = &'a mut [bool];
    type Scratch = ();

    fn column(robots: usize) -> Vec<bool> {
        vec![false; robots]
    }

    #[inline(always)]
    fn rows(column: &mut Vec<bool>, robots: usize) -> &mut [bool] {
        &mut column[..robots]
    }

    #[inline(always)]
    fn sense(
        here: &Here,
        out: &mut Sensed,
        _noise: &mut Rng,
        _scratch: &mut (),
        rows: &mut &mut [bool],
    ) {
        rows[here.r] = out.on_gateway;
    }
}

impl Reading for OnGateway {
    #[inline(always)]
    fn read(column: &Vec<bool>, r: usize, _: u8, _: Real, _: Real) -> Real {
        column[r] as u8 as Real
    }

    #[inline(always)]
    fn read_swarm(column: &Vec<bool>, _: u8, _: Real, _: Real, out: &mut [Real]) {
        flags(column, out);
    }
}
