//! `ground(i)`: the grey level of the floor under the e-puck's three ground sensors
//! ([`GROUND_SENSORS`]), 1 white; it also tells whether one is over the target or gateway
//! paint ([`Sensed`], read by `on_target` and `on_gateway`).

use super::{Class, DeviceRow, Here, Index, Reading, Sense, Sensed, Unit, clamp, per_robot};
use crate::math::{Real, Vec2};
use crate::rng::Rng;
use crate::sim::params::GROUND_SENSORS;
use crate::sim::world_spec::PaintKind;

/// Number of ground sensors.
pub const GROUND_COUNT: usize = 3;

pub const ROW: DeviceRow = DeviceRow {
    name: "ground",
    class: Class::Sensor,
    index: Index::Count(GROUND_COUNT as u8),
    range: (0.0, 1.0),
    unit: Unit::None,
    doc: "grey level under ground sensor 0..2, clamped to the concept's range",
};

pub struct Ground;

impl Sense for Ground {
    /// `ground[r * GROUND_COUNT + i]`: grey level under ground sensor `i` in [0, 1].
    type Column = Vec<Real>;
    type Rows<'a> = &'a mut [[Real; GROUND_COUNT]];
    type Scratch = ();

    fn column(robots: usize) -> Vec<Real> {
        vec![1.0; robots * GROUND_COUNT]
    }

    #[inline(always)]
    fn rows(column: &mut Vec<Real>, robots: usize) -> &mut [[Real; GROUND_COUNT]] {
        per_robot(column, robots)
    }

    #[inline(always)]
    fn sense(
        here: &Here,
        out: &mut Sensed,
        _noise: &mut Rng,
        _scratch: &mut (),
        rows: &mut &mut [[Real; GROUND_COUNT]],
    ) {
        let ground = &mut rows[here.r];
        let (mut on_target, mut on_gateway) = (false, false);
        if here.paint.is_empty() {
            // No paint within the ground sensors' reach of this cell: white floor.
            ground.fill(1.0);
        } else {
            for (grey, off) in ground.iter_mut().zip(&GROUND_SENSORS) {
                let q = here.pos + here.world_of(Vec2::new(off[0], off[1]));
                *grey = match here.world.paint_among(here.paint, q) {
                    Some(i) => {
                        let paint = &here.world.paint[i];
                        on_target |= paint.kind == PaintKind::Target;
                        on_gateway |= paint.kind == PaintKind::Gateway;
                        paint.grey
                    }
                    None => 1.0,
                };
            }
        }
        out.on_target = on_target;
        out.on_gateway = on_gateway;
    }
}

impl Reading for Ground {
    #[inline(always)]
    fn read(column: &Vec<Real>, r: usize, k: u8, lo: Real, hi: Real) -> Real {
        clamp(column[r * GROUND_COUNT + k as usize], lo, hi)
    }

    #[inline(always)]
    fn read_swarm(column: &Vec<Real>, k: u8, lo: Real, hi: Real, out: &mut [Real]) {
        for (o, g) in out.iter_mut().zip(column.chunks_exact(GROUND_COUNT)) {
            *o = clamp(g[k as usize], lo, hi);
        }
    }
}
