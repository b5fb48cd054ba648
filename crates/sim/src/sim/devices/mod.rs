//! The e-puck's devices, one file each: a sensor's table row (its name in the language, index,
//! range, unit), its column of the [`SensorFrame`] and its sense pass; an actuator's row.
//!
//! [`with_devices!`](crate::with_devices) is the list. From it this module builds the
//! [`SensorFrame`] (one field per sensor, named after it: `frame.proximity`), its sizing,
//! its heap size and the per-robot sense pass (`SensorFrame::sense`, every sensor in list
//! order), and [`ROWS`]; the `fcmsim` crate builds its device table, its `Device` and
//! `SensorDevice` and `StreamDevice` enums and how a concept reads a sensor or a stream from
//! the same list. A new sensor is a file here, implementing [`Sense`] and [`Reading`] (a
//! stream: [`Sense`], its column [`Items`]), its `mod` line and its line in the list.

use crate::math::{Real, Vec2};
use crate::rng::Rng;
use crate::sim::params::SimParams;
use crate::sim::readings::Payload;
use crate::sim::world::World;

pub mod broadcast;
pub mod camera;
pub mod ground;
pub mod messages;
pub mod odometry;
pub mod on_gateway;
pub mod on_target;
pub mod proximity;
pub mod wheel;
// The proof of CONTRIBUTING.md's sensor recipe (`tests/it/extension.rs` of the `fcmsim`
// crate).
#[cfg(feature = "extension-proof")]
#[path = "../../../../../tests/fixtures/extension/lamp.rs"]
pub mod lamp;
#[cfg(feature = "extension-proof")]
#[path = "../../../../../tests/fixtures/extension/light.rs"]
pub mod light;

/// The devices, in the order of the device table: the sensors with a number for a value
/// (`module: Type`, the type implementing [`Sense`] and [`Reading`]; `module: Type(u8)` when
/// the call takes an index, `proximity(3)`), the streams (`module: Type`, implementing
/// [`Sense`], with a column that implements [`Items`]; their items go to knowledge nodes), then the actuators (`module: Name`, the
/// module's `ROW`). Calls `$callback!` with the list, so that every table is made from this
/// one. Attributes before a sensor's or a stream's line (`#[cfg(...)]`) apply to everything made of
/// it.
#[macro_export]
macro_rules! with_devices {
    ($callback:ident) => {
        $callback! {
            sensors: [
                proximity: Proximity(u8),
                ground: Ground(u8),
                on_target: OnTarget,
                on_gateway: OnGateway,
                #[cfg(feature = "extension-proof")]
                light: Light,
            ],
            streams: [
                camera: Camera,
                messages: Messages,
                odometry: Odometry,
                #[cfg(feature = "extension-proof")]
                lamp: Lamp,
            ],
            actuators: [wheel: Wheel, broadcast: Broadcast],
        }
    };
}

/// The unit of an argument, output or device, as the checker's dimensions spell it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// Dimensionless.
    None,
    /// Metres.
    Length,
    /// Seconds.
    Time,
    /// Metres per second.
    Speed,
    /// Radians.
    Angle,
}

impl Unit {
    /// The SI symbol (empty when dimensionless).
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::None => "",
            Unit::Length => "m",
            Unit::Time => "s",
            Unit::Speed => "m/s",
            Unit::Angle => "rad",
        }
    }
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
pub struct DeviceRow {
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

/// What the controller reads of the sensor frame beyond the readings every controller gets.
///
/// The simulator computes a part only when it is read. Skipping a part changes nothing else:
/// neither draws from the noise stream nor feeds back into motion, so a trial's poses,
/// metrics and every other reading are bit for bit those of a trial that computes everything.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reads {
    /// Dead reckoning ([`SensorFrame::odometry`], [`Sim::odometry`](crate::sim::Sim::odometry)): one `sin_cos` per robot
    /// and tick. Unread, both stay at the start pose.
    pub odometry: bool,
    /// Bearings of sightings and messages ([`Sighting::bearing`](crate::sim::readings::Sighting), [`Received::bearing`](crate::sim::readings::Received)): one
    /// `atan2` per item. Unread, they are 0 (plus bearing noise, which is still drawn).
    pub bearings: bool,
}

impl Reads {
    /// Everything (the default: a controller that may read any part).
    pub const ALL: Reads = Reads {
        odometry: true,
        bearings: true,
    };
}

/// Another robot near the one sensing ([`Here::near`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Near {
    /// Its index.
    pub j: usize,
    /// Centre to centre, m, and its square.
    pub d: Vec2,
    pub d2: Real,
}

/// What a sense pass reads of robot `r` and its surroundings this tick.
pub struct Here<'a> {
    pub r: usize,
    pub tick: u64,
    /// True position, m, and unit heading `(cos, sin)`.
    pub pos: Vec2,
    pub dir: Vec2,
    /// The static grid's lists for the robot's cell: walls, cylinders and floor paint near
    /// it (every one within the sensors' reach).
    pub walls: &'a [u32],
    pub cylinders: &'a [u32],
    pub paint: &'a [u32],
    /// Of those, the walls and cylinders an IR ray from the cell may reach, as values
    /// ([`proximity::reach_lists`]).
    pub reach_walls: &'a [parry2d::bounding_volume::Aabb],
    pub reach_cylinders: &'a [proximity::ReachCylinder],
    /// The other robots within IR reach of its body or contact range, and within the radio's
    /// range when anybody broadcast on the last tick, in the grid's order of visiting (an
    /// order of cells, not of robots).
    pub near: &'a [Near],
    /// Those of `near` within IR reach of its body or contact range, in the same order.
    pub close: &'a [Near],
    /// Every robot's position and last tick's broadcast.
    pub positions: &'a [Vec2],
    pub outbox: &'a [Option<Payload>],
    /// Whether anybody broadcast on the last tick.
    pub radio: bool,
    /// Every robot's dead-reckoned pose.
    pub odometry: &'a [crate::sim::readings::Odometry],
    pub world: &'a World,
    pub params: &'a SimParams,
    pub reads: Reads,
}

impl Here<'_> {
    /// Vector `d` (world frame) in the robot's frame.
    #[inline(always)]
    pub fn local(&self, d: Vec2) -> Vec2 {
        crate::sim::motion::rotate(d, self.dir.x, -self.dir.y)
    }
    /// Vector `v` (robot frame) in the world frame.
    #[inline(always)]
    pub fn world_of(&self, v: Vec2) -> Vec2 {
        crate::sim::motion::rotate(v, self.dir.x, self.dir.y)
    }
    /// The bearing of `d` (world frame) in the robot's frame, rad; 0 unless bearings are read
    /// ([`Reads::bearings`]).
    #[inline(always)]
    pub fn bearing(&self, d: Vec2) -> Real {
        if self.reads.bearings {
            let local = self.local(d);
            crate::math::atan2(local.y, local.x)
        } else {
            0.0
        }
    }
    /// Whether a wall near the robot cuts the segment from it to `pos + d` (line of sight).
    #[inline]
    pub fn blocked(&self, d: Vec2) -> bool {
        use parry2d::query::{Ray, RayCast};
        let p = self.pos;
        let q = p + d;
        let (lo, hi) = (p.min(q), p.max(q));
        let seg = Ray::new(p, d);
        self.walls.iter().any(|&w| {
            let b = &self.world.walls[w as usize];
            // Cheap box-overlap rejection before the exact ray test.
            b.mins.x <= hi.x
                && b.mins.y <= hi.y
                && b.maxs.x >= lo.x
                && b.maxs.y >= lo.y
                && b.intersects_local_ray(&seg, 1.0)
        })
    }
}

/// What sense passes tell the simulator and later passes about robot `r` this tick.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sensed {
    /// A ground sensor is over the target disk / over gateway paint (set by `ground`).
    pub on_target: bool,
    pub on_gateway: bool,
    /// No wall or cylinder within IR reach (set by `proximity`; contact resolution skips
    /// such robots; false is always safe).
    pub clear: bool,
}

/// A sensor: its column of the frame and how it fills it.
///
/// Passes run robot by robot: for each robot every sensor's [`Sense::link`], then every
/// sensor's [`Sense::sense`], in list order. Noise is drawn from the trial's one noise stream
/// in that order, so the order is part of the results.
///
/// The passes write the column through its [`Sense::Rows`], cut once per tick to the
/// swarm's robots: robot `r`'s part is `rows[r]` of a slice whose length is the robot count
/// (see [`per_robot`], [`StreamRows`]), so the compiler proves every robot's index in
/// bounds instead of checking it per robot and column.
pub trait Sense {
    /// Its column in the [`SensorFrame`] (for every robot).
    type Column: Column;
    /// The column as one tick's passes write it ([`Sense::rows`]).
    type Rows<'a>;
    /// Working memory kept across robots and ticks (`()` for none), so that a pass that needs
    /// buffers neither allocates nor clears them per robot.
    type Scratch: Default;
    /// The column for `robots` robots, as it reads before the first tick.
    fn column(robots: usize) -> Self::Column;
    /// Once per tick, before the robots are sensed: the column's rows for the first
    /// `robots` robots (a column holds at least that many).
    fn rows(column: &mut Self::Column, robots: usize) -> Self::Rows<'_>;
    /// The first pass (what arrives from other robots).
    #[inline(always)]
    fn link(
        _here: &Here,
        _out: &mut Sensed,
        _noise: &mut Rng,
        _scratch: &mut Self::Scratch,
        _rows: &mut Self::Rows<'_>,
    ) {
    }
    /// The second pass.
    #[inline(always)]
    fn sense(
        _here: &Here,
        _out: &mut Sensed,
        _noise: &mut Rng,
        _scratch: &mut Self::Scratch,
        _rows: &mut Self::Rows<'_>,
    ) {
    }
}

/// The rows of a robot-major column of `K` values per robot, for the first `robots` robots:
/// robot `r`'s values are `rows[r]` (`column[r * K..(r + 1) * K]`). Panics when the column
/// holds fewer.
///
/// NOTE: `<[T]>::as_chunks_mut` is this, from Rust 1.88 on (the crate's MSRV is 1.85).
#[inline(always)]
pub fn per_robot<T, const K: usize>(column: &mut [T], robots: usize) -> &mut [[T; K]] {
    let len = robots
        .checked_mul(K)
        .expect("a column of robots x K values");
    let column = &mut column[..len];
    // SAFETY: `[T; K]` is `K` consecutive `T`s (same alignment, no padding), and `column`
    // is `robots * K` consecutive `T`s, borrowed mutably for as long as the result is: the
    // result covers exactly `column`'s memory, as `robots` arrays of `K`.
    unsafe { std::slice::from_raw_parts_mut(column.as_mut_ptr().cast::<[T; K]>(), robots) }
}

/// A [`Stream`]'s rows for one tick's passes: robot `r` pushes its items onto `items` and
/// then sets `ends[r]` to `items.len()` (the stream's `offsets[r + 1]`).
pub struct StreamRows<'a, T> {
    pub ends: &'a mut [u32],
    pub items: &'a mut Vec<T>,
}

impl<'a, T> StreamRows<'a, T> {
    /// The rows of `stream` for the first `robots` robots, its items cleared (a new tick).
    #[inline(always)]
    pub fn new(stream: &'a mut Stream<T>, robots: usize) -> StreamRows<'a, T> {
        stream.items.clear();
        StreamRows {
            ends: &mut stream.offsets[1..][..robots],
            items: &mut stream.items,
        }
    }
    /// Closes robot `r`'s items (those pushed since the last robot's).
    #[inline(always)]
    pub fn end(&mut self, r: usize) {
        self.ends[r] = self.items.len() as u32;
    }
}

/// A sensor with a number for a value: how a concept bound to it reads its column.
pub trait Reading: Sense {
    /// Robot `r`'s value of the sensor's `index` (0 for a sensor without one), `lo..hi`
    /// the concept's range (analogue readings are clamped to it; flags are 0 or 1).
    fn read(column: &Self::Column, r: usize, index: u8, lo: Real, hi: Real) -> Real;

    /// Every robot's value into `out` (one per robot), as [`Reading::read`]: a pass over
    /// the column, for the feedforward evaluator.
    fn read_swarm(column: &Self::Column, index: u8, lo: Real, hi: Real, out: &mut [Real]);
}

/// A stream's column (items for knowledge nodes): how a concept bound to the stream reads
/// it, the number of robot `r`'s items this tick. A [`Stream`] is one; a stream whose column
/// is a [`Stream`] writes nothing for it.
pub trait Items: Column {
    /// Robot `r`'s item count.
    fn items(&self, r: usize) -> Real;

    /// Every robot's item count into `out` (one per robot), as [`Items::items`]: a pass over
    /// the column, for the feedforward evaluator.
    fn items_swarm(&self, out: &mut [Real]);
}

/// `x` clamped to `lo..hi` (`lo` when `x` is NaN).
#[inline(always)]
pub fn clamp(x: Real, lo: Real, hi: Real) -> Real {
    let x = if x > lo { x } else { lo };
    if x < hi { x } else { hi }
}

/// `out[r] = flag[r]` as 0 or 1 (a flag sensor's [`Reading::read_swarm`]: a plain pass over
/// its column, where a loop over `read` would keep a bounds check per robot).
#[inline(always)]
pub fn flags(flag: &[bool], out: &mut [Real]) {
    for (o, &b) in out.iter_mut().zip(flag) {
        *o = b as u8 as Real;
    }
}

/// A frame column's heap size.
pub trait Column {
    fn heap_bytes(&self) -> usize;
}

impl<T> Column for Vec<T> {
    fn heap_bytes(&self) -> usize {
        self.capacity() * size_of::<T>()
    }
}

/// A variable-length stream of items per robot, CSR-style: robot `r`'s items are
/// `items[offsets[r]..offsets[r + 1]]`.
#[derive(Clone, Debug)]
pub struct Stream<T> {
    pub offsets: Vec<u32>,
    pub items: Vec<T>,
}

impl<T> Default for Stream<T> {
    fn default() -> Self {
        Stream {
            offsets: vec![0],
            items: Vec::new(),
        }
    }
}

impl<T> Stream<T> {
    /// An empty stream for `robots` robots, with room for `per_robot` items each.
    pub fn new(robots: usize, per_robot: usize) -> Stream<T> {
        Stream {
            offsets: vec![0; robots + 1],
            items: Vec::with_capacity(robots * per_robot),
        }
    }
    /// Robot `r`'s items.
    #[inline]
    pub fn of(&self, r: usize) -> &[T] {
        &self.items[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }
    /// Robot `r`'s item count.
    #[inline]
    pub fn count(&self, r: usize) -> u32 {
        self.offsets[r + 1] - self.offsets[r]
    }
}

impl<T> Items for Stream<T> {
    #[inline(always)]
    fn items(&self, r: usize) -> Real {
        self.count(r) as Real
    }

    /// A pass over the offsets without a bounds check per robot.
    #[inline(always)]
    fn items_swarm(&self, out: &mut [Real]) {
        for (o, w) in out.iter_mut().zip(self.offsets.windows(2)) {
            *o = (w[1] - w[0]) as Real;
        }
    }
}

impl<T> Column for Stream<T> {
    fn heap_bytes(&self) -> usize {
        self.offsets.capacity() * 4 + self.items.capacity() * size_of::<T>()
    }
}

macro_rules! sensor_frame {
    (
        sensors: [$($(#[$m:meta])* $s:ident: $S:ident $(($i:ty))?),* $(,)?],
        streams: [$($(#[$tm:meta])* $t:ident: $T:ident),* $(,)?],
        actuators: [$($a:ident: $A:ident),* $(,)?] $(,)?
    ) => {
        /// What every robot senses this tick: one column per sensor ([`with_devices!`]
        /// (crate::with_devices)), named after it, robot-major.
        #[derive(Clone, Debug)]
        pub struct SensorFrame {
            pub robots: usize,
            /// Current tick (0 on the first step).
            pub tick: u64,
            $(
                $(#[$m])*
                #[doc = concat!("The `", stringify!($s), "` sensor's column ([`", stringify!($s), "`]).")]
                pub $s: <$s::$S as Sense>::Column,
            )*
            $(
                $(#[$tm])*
                #[doc = concat!("The `", stringify!($t), "` stream's column ([`", stringify!($t), "`]).")]
                pub $t: <$t::$T as Sense>::Column,
            )*
        }

        impl SensorFrame {
            /// A frame for `robots` robots, as it reads before the first tick.
            pub fn new(robots: usize) -> SensorFrame {
                SensorFrame {
                    robots,
                    tick: 0,
                    $($(#[$m])* $s: <$s::$S as Sense>::column(robots),)*
                    $($(#[$tm])* $t: <$t::$T as Sense>::column(robots),)*
                }
            }
            /// Heap bytes held by the columns.
            pub fn heap_bytes(&self) -> usize {
                let mut bytes = 0;
                $($(#[$m])* { bytes += Column::heap_bytes(&self.$s); })*
                $($(#[$tm])* { bytes += Column::heap_bytes(&self.$t); })*
                bytes
            }
            /// Every sensor's [`Sense::rows`], for one tick's passes over the first `robots`
            /// robots.
            #[inline(always)]
            pub(crate) fn rows(&mut self, robots: usize) -> FrameRows<'_> {
                FrameRows {
                    $($(#[$m])* $s: <$s::$S as Sense>::rows(&mut self.$s, robots),)*
                    $($(#[$tm])* $t: <$t::$T as Sense>::rows(&mut self.$t, robots),)*
                }
            }
        }

        /// Every sensor's [`Sense::Rows`] for one tick ([`SensorFrame::rows`]).
        pub(crate) struct FrameRows<'a> {
            $($(#[$m])* $s: <$s::$S as Sense>::Rows<'a>,)*
            $($(#[$tm])* $t: <$t::$T as Sense>::Rows<'a>,)*
        }

        impl FrameRows<'_> {
            /// Senses one robot: every sensor's [`Sense::link`], then every [`Sense::sense`].
            #[inline(always)]
            pub(crate) fn sense(
                &mut self,
                here: &Here,
                out: &mut Sensed,
                noise: &mut Rng,
                scratch: &mut Scratch,
            ) {
                $($(#[$m])* <$s::$S as Sense>::link(here, out, noise, &mut scratch.$s, &mut self.$s);)*
                $($(#[$tm])* <$t::$T as Sense>::link(here, out, noise, &mut scratch.$t, &mut self.$t);)*
                $($(#[$m])* <$s::$S as Sense>::sense(here, out, noise, &mut scratch.$s, &mut self.$s);)*
                $($(#[$tm])* <$t::$T as Sense>::sense(here, out, noise, &mut scratch.$t, &mut self.$t);)*
            }
        }

        /// Every sensor's [`Sense::Scratch`].
        #[derive(Default)]
        pub(crate) struct Scratch {
            $($(#[$m])* $s: <$s::$S as Sense>::Scratch,)*
            $($(#[$tm])* $t: <$t::$T as Sense>::Scratch,)*
        }

        /// Every device's row, sensors, streams then actuators, in list order.
        pub const ROWS: &[DeviceRow] = &[$($(#[$m])* $s::ROW,)* $($(#[$tm])* $t::ROW,)* $($a::ROW,)*];
    };
}

crate::with_devices!(sensor_frame);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_robot_rows_are_the_columns_chunks() {
        let mut column: Vec<u32> = (0..30).collect();
        let rows = per_robot::<u32, 3>(&mut column, 9);
        assert_eq!(rows.len(), 9);
        assert_eq!(rows[4], [12, 13, 14]);
        rows[8] = [0; 3];
        assert_eq!(&column[24..], &[0, 0, 0, 27, 28, 29]);
        assert!(std::panic::catch_unwind(|| per_robot::<u32, 8>(&mut [0; 15], 2).len()).is_err());
    }

    #[test]
    fn names_are_unique() {
        let mut names: Vec<_> = ROWS.iter().map(|r| r.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), ROWS.len());
    }
}
