//! `messages`: the range-and-bearing messages robots broadcast on the last tick, received
//! within [`SimParams::rab_range`](crate::sim::SimParams) (centre to centre) unless a wall
//! cuts the line; by sender, with the optional loss and range and bearing noise.

use rand::RngExt;

use super::{Class, DeviceRow, Here, Index, Sense, Sensed, Stream, StreamRows, Unit};
use crate::math::Real;
use crate::rng::Rng;
use crate::sim::readings::{Received, RobotId};

pub const ROW: DeviceRow = DeviceRow {
    name: "messages",
    class: Class::Stream,
    index: Index::None,
    range: (0.0, 1.0),
    unit: Unit::None,
    doc: "range-and-bearing messages received; value: how many this tick",
};

pub struct Messages;

impl Sense for Messages {
    type Column = Stream<Received>;
    type Rows<'a> = StreamRows<'a, Received>;
    type Scratch = ();

    fn column(robots: usize) -> Stream<Received> {
        Stream::new(robots, 8)
    }

    #[inline(always)]
    fn rows(column: &mut Stream<Received>, robots: usize) -> StreamRows<'_, Received> {
        StreamRows::new(column, robots)
    }

    /// Receives the messages of the robots near, in range, that broadcast, unless a wall cuts
    /// the line; orders them and applies loss and noise (a link pass, so that its noise is
    /// drawn before the other sensors' of the robot).
    #[inline(always)]
    fn link(
        here: &Here,
        _out: &mut Sensed,
        noise: &mut Rng,
        _scratch: &mut (),
        rows: &mut StreamRows<Received>,
    ) {
        if !here.radio {
            rows.end(here.r);
            return;
        }
        let inbox = &mut *rows.items;
        let params = here.params;
        let start = inbox.len();
        let rab2 = params.rab_range * params.rab_range;
        for nb in here.near {
            if nb.d2 < rab2
                && let Some(payload) = here.outbox[nb.j]
                && !here.blocked(nb.d)
            {
                inbox.push(Received {
                    sender: RobotId(nb.j as u32),
                    range: nb.d2.sqrt(),
                    bearing: here.bearing(nb.d),
                    payload,
                });
            }
        }
        // Deterministic order: by sender (the grid visits robots by cell); then loss and
        // noise drawn in that order.
        let new = &mut inbox[start..];
        if new.len() > 1 {
            new.sort_unstable_by_key(|m| m.sender);
        }
        let rab_noise =
            params.rab_drop > 0.0 || params.rab_range_noise > 0.0 || params.rab_bearing_noise > 0.0;
        if rab_noise {
            let mut keep = start;
            for i in start..inbox.len() {
                if params.rab_drop > 0.0 && noise.random_bool(params.rab_drop.min(1.0)) {
                    continue;
                }
                let mut m = inbox[i];
                if params.rab_range_noise > 0.0 {
                    let u = 2.0 * noise.random::<Real>() - 1.0;
                    m.range = (m.range + params.rab_range_noise * u).max(0.0);
                }
                if params.rab_bearing_noise > 0.0 {
                    let u = 2.0 * noise.random::<Real>() - 1.0;
                    m.bearing =
                        crate::sim::motion::wrap_angle(m.bearing + params.rab_bearing_noise * u);
                }
                inbox[keep] = m;
                keep += 1;
            }
            inbox.truncate(keep);
        }
        rows.end(here.r);
    }
}
