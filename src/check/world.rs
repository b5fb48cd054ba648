//! Worlds and layouts: resolved geometry, its lints, and lowering to [`WorldSpec`].
//!
//! Split along its seams: this file holds the resolved forms (`*Ir`) and the lowering;
//! `validate` the world and layout lints; `geometry` the lints judged on the lowered
//! spec with the simulator's placement rules (arena limit, target and start placement,
//! gateways no robot passes, unreachable target rooms); `walls` the wall and gateway
//! geometry.
//!
//! Defaults (all lengths in metres):
//! - wall thickness 0.05 m (`walls`);
//! - arena boundary walls lie *inside* the arena (`[0, t]` along each side), so the floor is
//!   exactly `arena` wide; room edges on the boundary add nothing;
//! - every other room edge becomes a wall of thickness `t` centred on the edge, extended by
//!   `t / 2` at both ends so corners close; edges shared by two rooms become one wall;
//! - a gateway cuts a gap of its `width` centred on the shared part of the two rooms' edge;
//!   its floor is painted black (grey 0.0, [`PaintKind::Gateway`]) over the gap, across the
//!   wall thickness plus [`GATEWAY_PAINT_MARGIN`] on each side so a ground sensor crossing it
//!   sees black for a few ticks;
//! - the target is red (grey 0.299), radius 0.1 m; `target in R` gives the simulator R
//!   shrunk by half a wall and [`TARGET_CLEARANCE`] as the region the disk must lie in (the
//!   simulator keeps the centre a radius inside it);
//! - `start in R` is R shrunk by half a wall; without `start`, robots start in the first room
//!   (the study's entrance room R1), or anywhere in the arena when there are no rooms;
//!   `start at (x, y)` without a size is the square of side 2 (robot radius + 0.1 mm) around
//!   the point, so the simulator (which keeps a centre its radius inside the region) puts
//!   the one robot at the point;
//! - arenas are at most [`ARENA_SIDE_LIMIT`] a side (`arena-too-large`);
//! - layout objects: radius 0.1 m, clearance 0.05 m; `R: n O` places n cylinders of class O
//!   uniformly in R shrunk by half a wall (the simulator keeps the clearance);
//! - blob colours come from [`PALETTE`] in order of first appearance (objects first, then
//!   landmarks `L1..Ln`), cycling after 16; the camera reports blob ids, so colours only
//!   matter for drawing.

use crate::diag::{Diagnostic, Severity, Span};
use crate::math::{Real, Vec2};
use crate::sim::world_spec::{
    BlobId, BlobSpec, CylinderSpec, Paint, PaintKind, PaintShape, Placement, Rect, RoomSpec,
    TargetPlace, TargetSpec, WorldSpec,
};

use super::lints::{names, world as lint};

mod geometry;
mod validate;
mod walls;

pub use geometry::ARENA_SIDE_LIMIT;
use geometry::*;
use validate::*;
pub use validate::{SharedEdge, lint_layout, lint_world, robot_capacity, shared_edge};
use walls::*;

/// Default wall thickness (m).
pub const DEFAULT_WALL: Real = 0.05;
/// Default gateway width (m), the study leaves it open.
pub const DEFAULT_GATEWAY_WIDTH: Real = 1.0;
/// Gateway paint reaches this far beyond each face of the wall (m).
pub const GATEWAY_PAINT_MARGIN: Real = 0.1;
/// Default target radius (m).
pub const DEFAULT_TARGET_RADIUS: Real = 0.1;
/// Distance kept between the target disk and the walls of its room (m).
pub const TARGET_CLEARANCE: Real = 0.05;
/// Default object cylinder radius (m).
pub const DEFAULT_OBJECT_RADIUS: Real = 0.1;
/// Default clearance between objects and walls, gateways, target and each other (m).
pub const DEFAULT_OBJECT_CLEARANCE: Real = 0.05;
/// e-puck body radius (m), for the start-region capacity estimate.
pub const ROBOT_RADIUS: Real = 0.035;

/// Tolerance for comparing coordinates (m).
const EPS: Real = 1e-4;

/// Display colours of blobs, distinct at a glance (sRGB).
pub const PALETTE: [[u8; 3]; 16] = [
    [230, 25, 75],
    [60, 180, 75],
    [0, 130, 200],
    [255, 225, 25],
    [245, 130, 48],
    [145, 30, 180],
    [70, 240, 240],
    [240, 50, 230],
    [210, 245, 60],
    [250, 190, 212],
    [0, 128, 128],
    [220, 190, 255],
    [170, 110, 40],
    [128, 0, 0],
    [170, 255, 195],
    [0, 0, 128],
];

/// Named colours for paint and targets.
pub const COLOURS: [(&str, [u8; 3]); 10] = [
    ("red", [255, 0, 0]),
    ("green", [0, 255, 0]),
    ("blue", [0, 0, 255]),
    ("black", [0, 0, 0]),
    ("white", [255, 255, 255]),
    ("grey", [128, 128, 128]),
    ("gray", [128, 128, 128]),
    ("yellow", [255, 255, 0]),
    ("cyan", [0, 255, 255]),
    ("magenta", [255, 0, 255]),
];

/// sRGB of a colour name.
pub fn colour(name: &str) -> Option<[u8; 3]> {
    COLOURS.iter().find(|(n, _)| *n == name).map(|(_, c)| *c)
}

/// Grey level a ground sensor reads: (0.299 R + 0.587 G + 0.114 B) / 255.
pub fn grey(rgb: [u8; 3]) -> Real {
    (0.299 * rgb[0] as Real + 0.587 * rgb[1] as Real + 0.114 * rgb[2] as Real) / 255.0
}

#[derive(Clone, Debug, PartialEq)]
pub struct RoomIr {
    pub name: String,
    pub rect: Rect,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct GatewayIr {
    /// Indices into [`WorldIr::rooms`].
    pub a: usize,
    pub b: usize,
    pub width: Real,
    pub rgb: [u8; 3],
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Where {
    /// Index into [`WorldIr::rooms`].
    Room(usize),
    At(Vec2),
}

#[derive(Clone, Debug, PartialEq)]
pub struct TargetIr {
    pub place: Where,
    pub radius: Real,
    pub rgb: [u8; 3],
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StartIr {
    Default,
    /// `start anywhere`: the whole arena inside the boundary walls.
    Anywhere,
    Room(usize),
    Rect(Rect, Span),
}

/// A world with names resolved and quantities in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldIr {
    pub name: String,
    pub span: Span,
    /// The `arena` statement, or the world's name when the rooms imply the arena.
    pub arena_span: Span,
    pub size: Vec2,
    pub wall: Real,
    pub rooms: Vec<RoomIr>,
    pub gateways: Vec<GatewayIr>,
    pub boxes: Vec<(Rect, Span)>,
    pub target: Option<TargetIr>,
    pub start: StartIr,
    /// The `start` statement, if there is one.
    pub start_span: Option<Span>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct CountIr {
    pub room: usize,
    pub object: String,
    pub count: u32,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FixedIr {
    pub object: String,
    pub at: Vec2,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct LandmarksIr {
    pub count: u32,
    pub region: Rect,
    pub radius: Real,
    pub span: Span,
}

/// `R: n random of A, B, ...`: n objects in room R, each of a class drawn per trial.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomIr {
    pub room: usize,
    pub count: u32,
    pub of: Vec<String>,
    pub span: Span,
}

/// A layout with names resolved against its world.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutIr {
    pub name: String,
    pub span: Span,
    pub radius: Real,
    pub clearance: Real,
    pub counts: Vec<CountIr>,
    pub fixed: Vec<FixedIr>,
    pub random: Vec<RandomIr>,
    /// `landmarks` lines in order; their landmarks are numbered on across lines (`L1`..).
    pub landmarks: Vec<LandmarksIr>,
    /// Object classes in order of first appearance in the source.
    pub classes: Vec<String>,
}

impl LayoutIr {
    /// Object class names in order of first appearance: [`LayoutIr::classes`], then any
    /// class only the placements name.
    pub fn objects(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        let names = self.classes.iter().map(String::as_str).chain(
            self.counts
                .iter()
                .map(|c| c.object.as_str())
                .chain(self.fixed.iter().map(|f| f.object.as_str()))
                .chain(
                    self.random
                        .iter()
                        .flat_map(|r| r.of.iter().map(String::as_str)),
                ),
        );
        for n in names {
            if !out.contains(&n) {
                out.push(n);
            }
        }
        out
    }
}

/// Objects whose class is drawn per trial: `count` cylinders in `region`, each of a class
/// chosen uniformly from `choices`.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomPlacement {
    pub choices: Vec<BlobId>,
    pub count: u32,
    pub region: Rect,
    pub radius: Real,
    pub clearance: Real,
}

/// A lowered world and layout: the fixed [`WorldSpec`] plus placements whose object class is
/// drawn per trial (`R: 4 random of O1, O2`), which the simulator's spec cannot express.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldModel {
    pub spec: WorldSpec,
    pub random: Vec<RandomPlacement>,
}

impl WorldModel {
    /// The world of one trial: each random object's class drawn from `rng` (use the trial's
    /// world stream) in declaration order, then added to the placements. Without random
    /// placements this is the spec unchanged and `rng` is not touched.
    pub fn for_trial(&self, rng: &mut crate::rng::Rng) -> WorldSpec {
        use rand::RngExt;
        let mut spec = self.spec.clone();
        for r in self.random.iter().filter(|r| !r.choices.is_empty()) {
            let mut counts = vec![0u32; r.choices.len()];
            for _ in 0..r.count {
                counts[rng.random_range(0..r.choices.len())] += 1;
            }
            for (blob, count) in r.choices.iter().zip(counts) {
                if count > 0 {
                    spec.placements.push(Placement {
                        blob: *blob,
                        count,
                        region: r.region,
                        radius: r.radius,
                        clearance: r.clearance,
                    });
                }
            }
        }
        spec
    }
}

/// Lowers a (lint-clean) world and one of its layouts to what the simulator builds.
pub fn lower(w: &WorldIr, layout: Option<&LayoutIr>) -> WorldModel {
    let (sx, sy, t) = (w.size.x, w.size.y, w.wall);
    let mut walls = vec![
        Rect::from_corner_size(Vec2::new(0.0, 0.0), Vec2::new(sx, t)),
        Rect::from_corner_size(Vec2::new(0.0, sy - t), Vec2::new(sx, t)),
        Rect::from_corner_size(Vec2::new(0.0, 0.0), Vec2::new(t, sy)),
        Rect::from_corner_size(Vec2::new(sx - t, 0.0), Vec2::new(t, sy)),
    ];
    let (inner, paint) = room_walls(w);
    walls.extend(inner);
    walls.extend(w.boxes.iter().map(|(r, _)| *r));
    let room_floor = |i: usize| shrink(w.rooms[i].rect, t / 2.0);
    let target = w.target.as_ref().map(|tg| TargetSpec {
        place: match tg.place {
            Where::At(p) => TargetPlace::At(p),
            // NOTE: the simulator keeps the centre `radius` inside the region, so the region
            // is the room's floor less the clearance, not less the radius too.
            Where::Room(i) => {
                TargetPlace::Within(shrink(w.rooms[i].rect, t / 2.0 + TARGET_CLEARANCE))
            }
        },
        radius: tg.radius,
        grey: grey(tg.rgb),
        rgb: tg.rgb,
    });
    let start = match w.start {
        StartIr::Room(i) => room_floor(i),
        // NOTE: `start at (x, y)` (no size) is a point: the region a robot's centre kept
        // its radius inside may only be that point (within 0.1 mm, so that rounding cannot
        // empty it).
        StartIr::Rect(r, _) if r.size() == Vec2::ZERO => Rect {
            min: r.min - Vec2::splat(ROBOT_RADIUS + EPS),
            max: r.min + Vec2::splat(ROBOT_RADIUS + EPS),
        },
        StartIr::Rect(r, _) => r,
        StartIr::Default if !w.rooms.is_empty() => room_floor(0),
        StartIr::Default | StartIr::Anywhere => {
            shrink(Rect::from_corner_size(Vec2::ZERO, w.size), t)
        }
    };
    let mut blobs: Vec<BlobSpec> = Vec::new();
    let mut placements = Vec::new();
    let mut cylinders = Vec::new();
    let mut random = Vec::new();
    if let Some(l) = layout {
        for name in l.objects() {
            blobs.push(BlobSpec {
                name: name.to_string(),
                rgb: PALETTE[blobs.len() % PALETTE.len()],
                landmark: false,
            });
        }
        let blob = |name: &str, blobs: &[BlobSpec]| {
            BlobId(blobs.iter().position(|b| b.name == name).unwrap_or(0) as u16)
        };
        for c in &l.counts {
            placements.push(Placement {
                blob: blob(&c.object, &blobs),
                count: c.count,
                region: room_floor(c.room),
                radius: l.radius,
                clearance: l.clearance,
            });
        }
        for r in &l.random {
            random.push(RandomPlacement {
                choices: r.of.iter().map(|o| blob(o, &blobs)).collect(),
                count: r.count,
                region: room_floor(r.room),
                radius: l.radius,
                clearance: l.clearance,
            });
        }
        for f in &l.fixed {
            cylinders.push(CylinderSpec {
                center: f.at,
                radius: l.radius,
                blob: blob(&f.object, &blobs),
            });
        }
        let mut next = 0;
        for lm in &l.landmarks {
            for _ in 0..lm.count {
                next += 1;
                let k = next;
                let id = BlobId(blobs.len() as u16);
                blobs.push(BlobSpec {
                    name: format!("L{k}"),
                    rgb: PALETTE[blobs.len() % PALETTE.len()],
                    landmark: true,
                });
                placements.push(Placement {
                    blob: id,
                    count: 1,
                    region: lm.region,
                    radius: lm.radius,
                    clearance: l.clearance,
                });
            }
        }
    }
    let spec = WorldSpec {
        name: w.name.clone(),
        size: w.size,
        walls,
        rooms: w
            .rooms
            .iter()
            .map(|r| RoomSpec {
                name: r.name.clone(),
                rect: r.rect,
            })
            .collect(),
        blobs,
        paint,
        cylinders,
        placements,
        target,
        start,
    };
    WorldModel { spec, random }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::FileId;

    fn sp() -> Span {
        Span::new(FileId(0), 0, 1)
    }

    fn four_rooms() -> WorldIr {
        let room = |name: &str, x: Real, y: Real| RoomIr {
            name: name.into(),
            rect: Rect::from_corner_size(Vec2::new(x, y), Vec2::new(5.0, 5.0)),
            span: sp(),
        };
        let gw = |a, b| GatewayIr {
            a,
            b,
            width: 1.0,
            rgb: [0, 0, 0],
            span: sp(),
        };
        WorldIr {
            name: "four_rooms".into(),
            span: sp(),
            arena_span: sp(),
            size: Vec2::new(10.0, 10.0),
            wall: 0.05,
            rooms: vec![
                room("R1", 0.0, 5.0),
                room("R2", 5.0, 5.0),
                room("R3", 5.0, 0.0),
                room("R4", 0.0, 0.0),
            ],
            gateways: vec![gw(0, 1), gw(1, 2), gw(2, 3), gw(3, 0)],
            boxes: vec![],
            target: Some(TargetIr {
                place: Where::Room(2),
                radius: 0.1,
                rgb: [255, 0, 0],
                span: sp(),
            }),
            start: StartIr::Room(0),
            start_span: Some(sp()),
        }
    }

    #[test]
    fn four_rooms_walls_are_deduplicated_and_cut() {
        let w = four_rooms();
        let mut diags = Vec::new();
        lint_world(&w, &mut diags);
        assert!(diags.is_empty(), "{diags:?}");
        let spec = lower(&w, None).spec;
        // 4 boundary walls; the two interior lines x = 5 and y = 5, each cut by two gateways
        // into three pieces.
        assert_eq!(spec.walls.len(), 4 + 3 + 3, "{:?}", spec.walls);
        let vertical: Vec<_> = spec.walls[4..]
            .iter()
            .filter(|r| (r.min.x - 4.975).abs() < 1e-4)
            .collect();
        assert_eq!(vertical.len(), 3);
        // The gap between R2 (top) and R3 (bottom) is centred at x = 7.5 on y = 5.
        let paint = spec
            .paint
            .iter()
            .find_map(|p| match p.shape {
                PaintShape::Rect(r) if r.min.x > 6.0 && r.min.y > 4.0 => Some(r),
                _ => None,
            })
            .unwrap();
        assert!((paint.min.x - 7.0).abs() < 1e-4 && (paint.max.x - 8.0).abs() < 1e-4);
        assert!((paint.min.y - (5.0 - 0.025 - 0.1)).abs() < 1e-4);
        assert_eq!(spec.paint.len(), 4);
        assert!(
            spec.paint
                .iter()
                .all(|p| p.kind == PaintKind::Gateway && p.grey == 0.0)
        );
        let t = spec.target.unwrap();
        assert!((t.grey - 0.299).abs() < 1e-3);
        match t.place {
            TargetPlace::Within(r) => assert!((r.min.x - (5.0 + 0.025 + 0.05)).abs() < 1e-4),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn geometry_lints_fire() {
        let mut w = four_rooms();
        w.rooms[1].rect.min.x = 4.0;
        w.gateways.push(GatewayIr {
            a: 0,
            b: 2,
            width: 1.0,
            rgb: [0, 0, 0],
            span: sp(),
        });
        let mut d = Vec::new();
        lint_world(&w, &mut d);
        let codes: Vec<_> = d.iter().map(|d| d.code).collect();
        assert!(codes.contains(&"overlapping-rooms"), "{codes:?}");
        assert!(codes.contains(&"gateway-not-adjacent"), "{codes:?}");
    }

    #[test]
    fn layouts_are_placed_and_crowding_is_estimated() {
        let w = four_rooms();
        let layout = LayoutIr {
            name: "l".into(),
            span: sp(),
            radius: 0.1,
            clearance: 0.05,
            counts: vec![CountIr {
                room: 0,
                object: "O1".into(),
                count: 4,
                span: sp(),
            }],
            fixed: vec![FixedIr {
                object: "O9".into(),
                at: Vec2::new(2.0, 3.0),
                span: sp(),
            }],
            landmarks: vec![LandmarksIr {
                count: 3,
                region: Rect::from_corner_size(Vec2::new(3.0, 3.0), Vec2::new(4.0, 4.0)),
                radius: 0.1,
                span: sp(),
            }],
            random: vec![],
            classes: vec![],
        };
        let mut d = Vec::new();
        lint_layout(&w, &layout, &mut d);
        assert!(d.is_empty(), "{d:?}");
        let spec = lower(&w, Some(&layout)).spec;
        let names: Vec<_> = spec.blobs.iter().map(|b| b.name.as_str()).collect();
        assert_eq!(names, ["O1", "O9", "L1", "L2", "L3"]);
        assert_eq!(spec.placements.len(), 4);
        assert_eq!(spec.cylinders[0].blob, BlobId(1));
        let crowded = LayoutIr {
            counts: vec![CountIr {
                room: 0,
                object: "O1".into(),
                count: 2000,
                span: sp(),
            }],
            ..layout
        };
        let mut d = Vec::new();
        lint_layout(&w, &crowded, &mut d);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].code, "overcrowded");
    }
}
