//! The world as the simulator receives it: plain geometry, no names to resolve, no units.
//!
//! A `WorldSpec` is produced by `compile::world` from a checked `.world` file (and a layout),
//! and turned into a live `World` per trial by the simulator, which draws every random
//! placement (objects, target, robot poses) from the trial's world stream.
//! All lengths are metres; the origin is the arena's bottom-left corner, x to the right,
//! y up; angles are radians, counter-clockwise from +x.

use crate::math::{Real, Vec2};

/// An axis-aligned rectangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Bottom-left corner.
    pub min: Vec2,
    /// Top-right corner.
    pub max: Vec2,
}

impl Rect {
    /// The rectangle with bottom-left corner `min` and size `size`.
    pub fn from_corner_size(min: Vec2, size: Vec2) -> Rect {
        Rect {
            min,
            max: min + size,
        }
    }
    /// Width and height.
    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }
    /// Whether `p` lies inside or on the boundary.
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
}

/// Identifier of an object class (a coloured blob); several cylinders may share one.
/// Index into `WorldSpec::blobs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BlobId(pub u16);

/// Identifier of a room; index into `WorldSpec::rooms`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RoomId(pub u16);

/// A named room, kept as ground truth for metrics (room over time) and placement.
#[derive(Clone, Debug, PartialEq)]
pub struct RoomSpec {
    pub name: String,
    pub rect: Rect,
}

/// A blob class: its name in the source (`O1`, `L7`) and display colour (sRGB).
#[derive(Clone, Debug, PartialEq)]
pub struct BlobSpec {
    pub name: String,
    pub rgb: [u8; 3],
    /// Landmarks are unique cylinders for the landmark method; objects are HMM observations.
    pub landmark: bool,
}

/// What a patch of floor means to the controllers' derived detectors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaintKind {
    /// Decorative or plain paint: only its grey level matters.
    Plain,
    /// A gateway floor (black by default): `on_gateway` fires over it.
    Gateway,
    /// The target disk: `on_target` fires over it, and search time is measured on it.
    Target,
}

/// Shape of a floor patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PaintShape {
    Disk { center: Vec2, radius: Real },
    Rect(Rect),
}

/// A floor patch. Unpainted floor is white (grey 1.0); later patches lie on top of earlier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Paint {
    pub shape: PaintShape,
    /// Grey level (0.299 R + 0.587 G + 0.114 B) / 255: white 1.0, red about 0.3, black 0.0.
    pub grey: Real,
    pub rgb: [u8; 3],
    pub kind: PaintKind,
}

/// A cylinder at a fixed position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderSpec {
    pub center: Vec2,
    pub radius: Real,
    pub blob: BlobId,
}

/// `count` cylinders of class `blob` placed uniformly at random inside `region`, at least
/// `clearance` (m) from walls, gateways' floor, the target, and each other.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub blob: BlobId,
    pub count: u32,
    pub region: Rect,
    pub radius: Real,
    pub clearance: Real,
}

/// Where the target disk goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetPlace {
    /// Centre fixed.
    At(Vec2),
    /// Centre uniform at random inside the rectangle (kept `radius` + clearance from walls).
    Within(Rect),
}

/// The target floor disk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetSpec {
    pub place: TargetPlace,
    pub radius: Real,
    pub grey: Real,
    pub rgb: [u8; 3],
}

/// Everything the simulator needs to build a trial's world.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldSpec {
    pub name: String,
    /// Arena width and height; the arena is closed by boundary walls.
    pub size: Vec2,
    /// Solid axis-aligned boxes: room walls (with gateway gaps cut out), arena boundary, extra boxes.
    pub walls: Vec<Rect>,
    pub rooms: Vec<RoomSpec>,
    pub blobs: Vec<BlobSpec>,
    /// Floor paint other than the target (gateways, decoration).
    pub paint: Vec<Paint>,
    pub cylinders: Vec<CylinderSpec>,
    pub placements: Vec<Placement>,
    pub target: Option<TargetSpec>,
    /// Robots start at random collision-free poses (uniform heading) inside this region.
    pub start: Rect,
}
