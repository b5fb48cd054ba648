//! `camera`: the blobs (on top of cylinders) the omnidirectional camera sees, within
//! [`SimParams::camera_range`](crate::sim::SimParams) of the robot's centre. Walls occlude;
//! cylinders and robots do not (the blobs sit above other bodies, as seen by the e-puck's
//! upward camera).

use super::{Class, DeviceRow, Here, Index, Sense, Sensed, Stream, StreamRows, Unit};
use crate::rng::Rng;
use crate::sim::readings::Sighting;

pub const ROW: DeviceRow = DeviceRow {
    name: "camera",
    class: Class::Stream,
    index: Index::None,
    range: (0.0, 1.0),
    unit: Unit::None,
    doc: "the blobs in view; value: how many this tick",
};

pub struct Camera;

impl Sense for Camera {
    type Column = Stream<Sighting>;
    type Rows<'a> = StreamRows<'a, Sighting>;
    type Scratch = ();

    fn column(robots: usize) -> Stream<Sighting> {
        Stream::new(robots, 8)
    }

    #[inline(always)]
    fn rows(column: &mut Stream<Sighting>, robots: usize) -> StreamRows<'_, Sighting> {
        StreamRows::new(column, robots)
    }

    #[inline(always)]
    fn sense(
        here: &Here,
        _out: &mut Sensed,
        _noise: &mut Rng,
        _scratch: &mut (),
        rows: &mut StreamRows<Sighting>,
    ) {
        let cam2 = here.params.camera_range * here.params.camera_range;
        for &k in here.cylinders {
            let cy = &here.world.cylinders[k as usize];
            let d = cy.center - here.pos;
            let d2 = d.length_squared();
            if d2 > cam2 {
                continue;
            }
            if !here.blocked(d) {
                rows.items.push(Sighting {
                    blob: cy.blob,
                    bearing: here.bearing(d),
                    distance: d2.sqrt(),
                });
            }
        }
        rows.end(here.r);
    }
}
